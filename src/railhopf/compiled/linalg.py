"""Compiled helpers of the continuation layer (float64 arrays only, no objects, no I/O).

``solve(M, r)``: the bordered Newton systems are (d+2) x (d+2) (6 x 6 for the wheelset) and
are solved a few hundred times per branch; numpy's general solver spends ~15 us a call in
argument checks and dispatch, this Gaussian elimination with partial pivoting ~1 us.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy")
def solve(M, r):
    """x with M x = r for a small dense square M (partial pivoting); M and r are not modified.
    A zero pivot gives inf/nan in x (the caller checks finiteness)."""
    n = M.shape[0]
    A = M.copy()
    x = r.copy()
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            x[k], x[p] = x[p], x[k]
        piv = A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
                x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, n):
            s -= A[k, j] * x[j]
        x[k] = s / A[k, k]
    return x


__all__ = ["solve"]
