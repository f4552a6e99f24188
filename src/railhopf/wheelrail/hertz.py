"""Hertz's elliptical contact: semi-axes, approach and peak pressure from relative curvatures and load.

For two bodies of the same elastic material (E, nu) with relative principal curvatures A (along
the rail, x) and B (across it, in the contact plane), both > 0, and normal force N (Johnson,
Contact Mechanics, 1985, section 4.2, eqs. 4.39-4.42): with e^2 = 1 - (minor/major)^2,
K(e), E(e) the complete elliptic integrals of the first and second kind (parameter m = e^2) and
1/E* = 2 (1 - nu^2) / E,

    (B'/A') = ((major/minor)^2 E(e) - K(e)) / (K(e) - E(e))      (A' <= B': A' along the major axis)
    major^3 = 3 N (K(e) - E(e)) / (2 pi E* e^2 A')
    approach q = 3 N K(e) / (2 pi major E*),    p0 = 3 N / (2 pi a b).

The ratio equation is monotone in e and solved by bisection in m = e^2 (60 halvings: m to 1e-18),
vectorised over all points. A circle (A = B) is the limit e -> 0, taken exactly.

A point with A <= 0 or B <= 0 (a conformal or concave contact, outside Hertz's theory) gets NaN
semi-axes: the caller reports it.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.special import ellipe, ellipk


def _ratio(m):
    """(major/minor)^2 E - K over K - E as a function of m = e^2 (>= 1, increasing)."""
    k = ellipk(m)
    e = ellipe(m)
    return (e / (1.0 - m) - k) / (k - e)


def hertz_ellipse(A, B, normal_force, young_modulus=2.1e11, poisson_ratio=0.28):
    """Semi-axes along (a) and across (b) the rail, approach and peak pressure of a Hertz contact.

    Parameters
    ----------
    A, B : array
        Relative curvatures along and across the rail [1/m] (half the sums of the two bodies'
        principal curvatures), > 0 for a Hertz contact.
    normal_force : array or float
        Normal force N [N], > 0.
    young_modulus : float
        E [Pa] of both bodies (default 2.1e11, steel).
    poisson_ratio : float
        nu [-] of both bodies (default 0.28, the Manchester benchmark's).

    Returns
    -------
    a, b, approach, p0 : arrays [m, m, m, Pa]
        NaN where A <= 0 or B <= 0 or N <= 0.
    """
    A = np.atleast_1d(np.asarray(A, dtype=float))
    B = np.atleast_1d(np.asarray(B, dtype=float))
    N = np.broadcast_to(np.asarray(normal_force, dtype=float), A.shape).astype(float)
    estar = young_modulus / (2.0 * (1.0 - poisson_ratio**2))
    good = (A > 0) & (B > 0) & (N > 0) & np.isfinite(A) & np.isfinite(B)
    lo_c = np.where(good, np.minimum(A, B), 1.0)
    hi_c = np.where(good, np.maximum(A, B), 1.0)
    target = hi_c / lo_c
    circle = target <= 1.0 + 1e-12
    m_lo = np.zeros_like(target)
    m_hi = np.full_like(target, 1.0 - 1e-15)
    for _ in range(60):
        mid = 0.5 * (m_lo + m_hi)
        with np.errstate(invalid="ignore", divide="ignore"):
            big = _ratio(mid) > target
        m_hi = np.where(big, mid, m_hi)
        m_lo = np.where(big, m_lo, mid)
    m = np.where(circle, 0.0, 0.5 * (m_lo + m_hi))
    k = ellipk(m)
    # (K - E) / e^2 -> pi / 4 as e -> 0
    with np.errstate(invalid="ignore", divide="ignore"):
        k_minus_e_over_m = np.where(m > 1e-8, (k - ellipe(m)) / np.where(m > 0, m, 1.0), math.pi / 4.0 * (1 + 3 * m / 8))
    major = np.cbrt(3.0 * N * k_minus_e_over_m / (2.0 * math.pi * estar * lo_c))
    minor = major * np.sqrt(1.0 - m)
    approach = 3.0 * N * k / (2.0 * math.pi * major * estar)
    # the major axis lies along the direction of the smaller relative curvature
    a = np.where(A <= B, major, minor)
    b = np.where(A <= B, minor, major)
    p0 = 3.0 * N / (2.0 * math.pi * a * b)
    nan = ~good
    for arr in (a, b, approach, p0):
        arr[nan] = np.nan
    return a, b, approach, p0


__all__ = ["hertz_ellipse"]
