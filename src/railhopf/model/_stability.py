"""Compiled linear-stability kernels: spectral abscissa of A(V), critical-speed search, grids.

A(V) is the Jacobian at the centred equilibrium x = 0, where the flange dead zone is inactive
and the damper slope is C1 (``_kernels.wheelset_jac`` at x = 0).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from . import _kernels as K


@njit(cache=True)
def linear_matrix(V, p):
    A = np.empty((4, 4))
    x0 = np.zeros(4)
    K.wheelset_jac(x0, V, p, A)
    return A


@njit(cache=True)
def spectral_abscissa(V, p):
    """Largest real part of the eigenvalues of A(V) [1/s]."""
    ev = np.linalg.eigvals(linear_matrix(V, p).astype(np.complex128))
    m = -np.inf
    for k in range(ev.shape[0]):
        if ev[k].real > m:
            m = ev[k].real
    return m


@njit(cache=True)
def char_poly(A):
    """Coefficients (a1, a2, a3, a4) of det(sI - A) = s^4 + a1 s^3 + a2 s^2 + a3 s + a4
    (Faddeev-LeVerrier)."""
    n = 4
    M = np.eye(n)
    c = np.zeros(n + 1)
    c[0] = 1.0
    AM = np.empty((n, n))
    for k in range(1, n + 1):
        # AM = A @ M
        for i in range(n):
            for j in range(n):
                s = 0.0
                for l in range(n):
                    s += A[i, l] * M[l, j]
                AM[i, j] = s
        tr = 0.0
        for i in range(n):
            tr += AM[i, i]
        c[k] = -tr / k
        for i in range(n):
            for j in range(n):
                M[i, j] = AM[i, j]
            M[i, i] += c[k]
    return c[1], c[2], c[3], c[4]


@njit(cache=True)
def hurwitz_unstable(V, p):
    """True when A(V) has an eigenvalue with Re >= 0 (Routh-Hurwitz on the quartic).

    For a real quartic with positive coefficients all roots lie in Re < 0 exactly when the
    Hurwitz determinant D3 = a1 a2 a3 - a1^2 a4 - a3^2 is positive. Costs ~100 flops, against
    a LAPACK call for the eigenvalues: used to scan, the eigenvalues then refine.
    """
    a1, a2, a3, a4 = char_poly(linear_matrix(V, p))
    if a1 <= 0.0 or a2 <= 0.0 or a3 <= 0.0 or a4 <= 0.0:
        return True
    return a1 * a2 * a3 - a1 * a1 * a4 - a3 * a3 <= 0.0


@njit(cache=True)
def _brent(p, a, b, fa, fb, xtol, maxiter):
    """Brent's root of spectral_abscissa(V) on [a, b] with fa*fb < 0. Returns (root, iterations)."""
    c, fc = a, fa
    d = e = b - a
    for it in range(maxiter):
        if fb * fc > 0.0:
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 2.0 * 2.220446049250313e-16 * abs(b) + 0.5 * xtol
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b, it
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:
                pp = 2.0 * m * s
                q = 1.0 - s
            else:
                q = fa / fc
                r = fb / fc
                pp = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if pp > 0.0:
                q = -q
            else:
                pp = -pp
            if 2.0 * pp < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e = d
                d = pp / q
            else:
                d = m
                e = m
        else:
            d = m
            e = m
        a, fa = b, fb
        if abs(d) > tol:
            b += d
        else:
            b += tol if m > 0 else -tol
        fb = spectral_abscissa(b, p)
    return b, maxiter


@njit(cache=True)
def _refine(p, a, b, xtol):
    """Root of the spectral abscissa in [a, b], where the Hurwitz test changed between a and b."""
    fa = spectral_abscissa(a, p)
    fb = spectral_abscissa(b, p)
    if fa == 0.0:
        return a, 0
    if fb == 0.0 or fa * fb > 0.0:
        # the two tests disagree only within rounding of a zero: the end point is the root
        return b, 0
    return _brent(p, a, b, fa, fb, xtol, 200)


@njit(cache=True)
def critical_speed_search(p, vmin, vmax, n_grid, xtol):
    """Lowest V in [vmin, vmax] where the spectral abscissa crosses zero upwards.

    The grid is scanned with the Routh-Hurwitz test; each stability change is refined by Brent's
    method on the spectral abscissa (eigenvalues), so the root is that of max Re(eig A(V)).

    Returns (code, v_crit, v_restab, iterations) with code 0 = found, 1 = stable over the whole
    range, 2 = unstable over the whole range, 3 = unstable at vmin but restabilises (v_crit nan).
    v_restab is the next downward crossing above v_crit (nan if none in range).
    """
    h = (vmax - vmin) / (n_grid - 1)
    v_prev = vmin
    u_prev = hurwitz_unstable(v_prev, p)
    v_crit = np.nan
    v_restab = np.nan
    iters = 0
    start_unstable = u_prev
    found = False
    for k in range(1, n_grid):
        v = vmin + k * h
        u = hurwitz_unstable(v, p)
        if not found:
            if (not u_prev) and u:
                v_crit, it = _refine(p, v_prev, v, xtol)
                iters += it
                found = True
            elif start_unstable and u_prev and (not u) and np.isnan(v_restab):
                v_restab, it = _refine(p, v_prev, v, xtol)
                iters += it
        else:
            if u_prev and not u:
                v_restab, it = _refine(p, v_prev, v, xtol)
                iters += it
                break
        v_prev = v
        u_prev = u
    if found:
        return 0, v_crit, v_restab, iters
    if start_unstable:
        if np.isnan(v_restab):
            return 2, v_crit, v_restab, iters
        return 3, v_crit, v_restab, iters
    return 1, v_crit, v_restab, iters


@njit(cache=True, parallel=True)
def critical_speed_batch(P, vmin, vmax, n_grid, xtol):
    """Critical speed [m/s] for each packed parameter row of P (nan where none in range)."""
    n = P.shape[0]
    out = np.empty(n)
    codes = np.empty(n, dtype=np.int64)
    for k in prange(n):
        code, vc, vr, it = critical_speed_search(P[k], vmin, vmax, n_grid, xtol)
        out[k] = vc
        codes[k] = code
    return out, codes
