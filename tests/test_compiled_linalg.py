"""The compiled dense LU (railhopf.compiled.linalg) against LAPACK (scipy/numpy)."""

import numpy as np
import pytest
from scipy.linalg import lu_factor as lapack_lu_factor

from railhopf.compiled.linalg import lu_factor, lu_solve, solve


def _matrix(n, seed, sparse=False):
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    if sparse:  # a Jacobian-like pattern: most entries zero, small diagonal, so rows must be swapped
        M[rng.random((n, n)) < 0.8] = 0.0
        M += np.diag(1e-3 * rng.standard_normal(n)) + np.eye(n, k=1) + np.eye(n, k=-1)
    return M


@pytest.mark.parametrize("n, sparse", [(2, False), (6, False), (30, True), (66, True)])
def test_factors_are_lapacks_getrf(n, sparse):
    M = _matrix(n, n, sparse)
    A = M.copy()
    piv = np.empty(n, np.int64)
    lu_factor(A, piv)
    lu_ref, piv_ref = lapack_lu_factor(M)
    np.testing.assert_array_equal(piv, piv_ref)          # the same pivot at every step
    np.testing.assert_allclose(A, lu_ref, rtol=0, atol=1e-12 * np.abs(lu_ref).max())


@pytest.mark.parametrize("n, sparse", [(6, False), (30, True), (66, True)])
def test_one_factorisation_solves_several_right_hand_sides(n, sparse):
    M = _matrix(n, 100 + n, sparse)
    A = M.copy()
    piv = np.empty(n, np.int64)
    lu_factor(A, piv)
    assert np.any(piv != np.arange(n))                    # rows were swapped: the case that matters
    rng = np.random.default_rng(n)
    for _ in range(3):
        r = rng.standard_normal(n)
        x = r.copy()
        lu_solve(A, piv, x)
        ref = np.linalg.solve(M, r)
        # backward stable: the error is the condition number times rounding
        tol = 1e-13 * np.linalg.cond(M) * np.abs(ref).max()
        np.testing.assert_allclose(x, ref, rtol=0, atol=tol)
        np.testing.assert_allclose(solve(M, r), x, rtol=0, atol=0)   # solve is the two halves


def test_solve_leaves_its_arguments_alone_and_a_singular_matrix_gives_non_finite():
    M = _matrix(5, 3)
    r = np.arange(5.0)
    M0, r0 = M.copy(), r.copy()
    solve(M, r)
    np.testing.assert_array_equal(M, M0)
    np.testing.assert_array_equal(r, r0)
    M[:, 2] = 0.0
    assert not np.all(np.isfinite(solve(M, r)))
