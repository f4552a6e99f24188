"""Kalker's linear creep coefficients c11, c22, c23 from his table (interpolated, not a fit).

Kalker's exact linear theory (J. J. Kalker, On the rolling contact of two elastic bodies in the
presence of dry friction, thesis, Delft 1967; the table as reprinted in Kalker, Three-dimensional
elastic bodies in rolling contact, Kluwer 1990, and in Garg & Dukkipati, Dynamics of Railway
Vehicle Systems, 1984, table 5.1) gives c11, c22, c23 for Poisson's ratios 0, 0.25, 0.5 at
g = a/b = 0.1 ... 1 and b/a = 1 ... 0.1 (a along the rolling direction). Between the rows we
interpolate with a shape-preserving cubic in the table's own axis t (t = a/b for a <= b,
t = 2 - b/a beyond: one monotone axis from 0.1 to 1.9), and quadratically in nu through the three
columns (the table's nu dependence is smooth and slightly curved). Outside 0.1 <= a/b <= 10 the
ends are held and the caller is told (``outside``).

The forces are F_x = -G a b c11 xi_x, F_y = -G a b (c22 xi_y + sqrt(ab) c23 xi_sp), as in
``railhopf.models.vehicle`` (the RSGEO columns).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import PchipInterpolator

# rows: a/b = 0.1 ... 0.9, then b/a = 1.0 ... 0.1; columns nu = 0, 0.25, 0.5
_T = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9])
_C11 = np.array([
    [2.51, 3.31, 4.85], [2.59, 3.37, 4.81], [2.68, 3.44, 4.80], [2.78, 3.53, 4.82], [2.88, 3.62, 4.83],
    [2.98, 3.72, 4.91], [3.09, 3.81, 4.97], [3.19, 3.91, 5.05], [3.29, 4.01, 5.12], [3.40, 4.12, 5.20],
    [3.51, 4.22, 5.30], [3.65, 4.36, 5.42], [3.82, 4.54, 5.58], [4.06, 4.78, 5.80], [4.37, 5.10, 6.11],
    [4.84, 5.57, 6.57], [5.57, 6.34, 7.34], [6.96, 7.78, 8.82], [10.7, 11.7, 12.9],
])
_C22 = np.array([
    [2.51, 2.52, 2.53], [2.59, 2.63, 2.66], [2.68, 2.75, 2.81], [2.78, 2.88, 2.98], [2.88, 3.01, 3.14],
    [2.98, 3.14, 3.31], [3.09, 3.28, 3.48], [3.19, 3.41, 3.65], [3.29, 3.54, 3.82], [3.40, 3.67, 3.98],
    [3.51, 3.81, 4.16], [3.65, 3.99, 4.39], [3.82, 4.21, 4.67], [4.06, 4.50, 5.03], [4.37, 4.90, 5.53],
    [4.84, 5.48, 6.25], [5.57, 6.40, 7.38], [6.96, 8.14, 9.62], [10.7, 12.8, 16.0],
])
_C23 = np.array([
    [0.334, 0.473, 0.731], [0.483, 0.603, 0.809], [0.607, 0.715, 0.889], [0.720, 0.823, 0.977],
    [0.827, 0.929, 1.07], [0.930, 1.03, 1.18], [1.03, 1.14, 1.29], [1.13, 1.25, 1.40], [1.23, 1.36, 1.51],
    [1.33, 1.47, 1.63], [1.44, 1.59, 1.77], [1.58, 1.75, 1.94], [1.76, 1.95, 2.18], [2.01, 2.23, 2.50],
    [2.35, 2.62, 2.96], [2.88, 3.24, 3.70], [3.79, 4.32, 5.01], [5.72, 6.63, 7.89], [12.2, 14.6, 18.0],
])
_NU = np.array([0.0, 0.25, 0.5])


def _axis(a, b):
    g = a / b
    return np.where(g <= 1.0, g, 2.0 - 1.0 / g)


def _nu_weights(nu):
    """Quadratic Lagrange weights through nu = 0, 0.25, 0.5."""
    x0, x1, x2 = _NU
    w0 = (nu - x1) * (nu - x2) / ((x0 - x1) * (x0 - x2))
    w1 = (nu - x0) * (nu - x2) / ((x1 - x0) * (x1 - x2))
    w2 = (nu - x0) * (nu - x1) / ((x2 - x0) * (x2 - x1))
    return np.array([w0, w1, w2])


def kalker_coefficients(a, b, poisson_ratio=0.28):
    """c11, c22, c23 [-] for semi-axes a (along the rail) and b (across) [m] and Poisson's ratio.

    Returns
    -------
    c11, c22, c23 : arrays
    outside : bool array
        True where a/b is outside Kalker's table (0.1 ... 10): the end row is used there.
        NaN in, NaN out.
    """
    a = np.atleast_1d(np.asarray(a, dtype=float))
    b = np.atleast_1d(np.asarray(b, dtype=float))
    with np.errstate(invalid="ignore", divide="ignore"):
        t = _axis(a, b)
    outside = np.isfinite(t) & ((t < _T[0]) | (t > _T[-1]))
    tc = np.clip(t, _T[0], _T[-1])
    w = _nu_weights(float(poisson_ratio))
    res = []
    for table in (_C11, _C22, _C23):
        col = table @ w
        res.append(PchipInterpolator(_T, col)(tc))
    return res[0], res[1], res[2], outside


__all__ = ["kalker_coefficients"]
