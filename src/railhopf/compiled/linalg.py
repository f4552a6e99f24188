"""Compiled dense linear algebra (float64 arrays only, no objects, no I/O).

``solve(M, r)``: the bordered Newton systems of the continuation layer are (d+2) x (d+2) (6 x 6
for the wheelset) and are solved a few hundred times per branch; numpy's general solver spends
~15 us a call in argument checks and dispatch, this Gaussian elimination with partial pivoting
~1 us. ``lu_factor``/``lu_solve`` are its two halves, for a matrix that is factorised once and
solved with several right-hand sides (a linearly implicit step's stages). Zero multipliers are
skipped, so a sparse matrix (a vehicle's Jacobian is 7-13 % full) costs what its fill-in costs.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def lu_factor(A, piv):
    """A <- its LU factors in place (partial pivoting, rows swapped whole: LAPACK's getrf layout,
    unit lower factor below the diagonal); piv[k] the row swapped with row k at step k. A zero
    pivot gives inf/nan in the factors (the caller checks finiteness)."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
        pv = A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] / pv
            A[i, k] = f
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]


@njit(cache=True, error_model="numpy")
def lu_solve(A, piv, x):
    """x <- M^-1 x from lu_factor's A and piv. Every row swap comes first: the factors are in the
    final row order, so swapping and eliminating step by step would mix two orders."""
    n = A.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            x[k], x[p] = x[p], x[k]
    for k in range(n):
        xk = x[k]
        if xk != 0.0:
            for i in range(k + 1, n):
                x[i] -= A[i, k] * xk
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, n):
            s -= A[k, j] * x[j]
        x[k] = s / A[k, k]


@njit(cache=True, error_model="numpy")
def solve(M, r):
    """x with M x = r for a small dense square M (partial pivoting); M and r are not modified.
    A zero pivot gives inf/nan in x (the caller checks finiteness)."""
    A = M.copy()
    x = r.copy()
    piv = np.empty(M.shape[0], np.int64)
    lu_factor(A, piv)
    lu_solve(A, piv, x)
    return x


__all__ = ["lu_factor", "lu_solve", "solve"]
