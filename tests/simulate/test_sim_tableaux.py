"""The DOP853 tableau, the dense output and the kernel assumptions of the switching logic."""

import numpy as np
from scipy.linalg import expm

from railhopf.compiled import integrator as L
from railhopf.compiled import tableaux as T

from helpers import integrate_raw, survey


def test_tableau_row_sums_and_order_conditions():
    # c_i = sum_j a_ij for every stage, including the three dense-output stages (exact rationals
    # printed to 30 digits: rounding 1e-15)
    np.testing.assert_allclose(T.A.sum(axis=1), T.C, atol=2e-15)
    # quadrature conditions of an order-8 method: sum b_i c_i^(k-1) = 1/k, k = 1..8
    for k in range(1, 9):
        assert abs(np.dot(T.B, T.C[:12] ** (k - 1)) - 1.0 / k) < 1e-14
    # the error estimators are differences of consistent formulas: their weights sum to zero
    assert abs(T.E5.sum()) < 1e-14 and abs(T.E3.sum()) < 1e-14


def test_rk45_tableau_order_conditions():
    """Dormand-Prince 5(4): consistent rows, the quadrature conditions of order 5 for the
    solution and of order 4 for the embedded one (b - e), the error weights and the dense
    output's correction summing to zero."""
    c = T.RK45_C
    np.testing.assert_allclose(T.RK45_A.sum(axis=1), c, atol=2e-15)
    b = np.r_[T.RK45_B, 0.0]
    for k in range(1, 6):
        assert abs(np.dot(b, c ** (k - 1)) - 1.0 / k) < 1e-14
    bhat = b - T.RK45_E
    for k in range(1, 5):
        assert abs(np.dot(bhat, c ** (k - 1)) - 1.0 / k) < 1e-14
    assert abs(np.dot(bhat, c ** 4) - 1.0 / 5) > 1e-4  # and only of order 4: the estimate is not zero
    assert abs(T.RK45_E.sum()) < 1e-15 and abs(T.RK45_D.sum()) < 1e-13


def test_dense_output_matches_matrix_exponential():
    """Samples on a 1 ms grid come from the 7th-order interpolant; x' = A x is known exactly."""
    rng = np.random.default_rng(7)
    A = rng.normal(size=(4, 4)) - 0.3 * np.eye(4)
    x0 = rng.normal(size=4)
    res = integrate_raw("linear", x0.copy(), 4, False, 0.0, 2.0, 0.0, 0.0, 0.0, A.ravel().copy(), 1e-12, 1e-14,
                      0.0, 0.0, 10**6, True, np.full(4, np.inf), L.REC_GRID, 1e-3, 0.0, L.METHOD_DOP853)
    ts, xs = res[5], res[6]
    assert ts.size == 2001 and res[4][0] < 500  # far fewer steps than samples: most come from the interpolant
    exact = np.array([expm(A * t) @ x0 for t in ts])
    # interpolation error O(h^8) with h ~ 5 ms plus the global error ~1e-11: 1e-9 of the scale
    np.testing.assert_allclose(xs, exact, atol=1e-9 * np.abs(exact).max())


def test_switching_functions_are_unit_slope_in_one_component():
    """The integrator assumes g_k(x) = x[c_k] - const (c_k = Surface.component); check it on the
    wheelset kernel."""
    params = survey()
    model = params.model
    p = model.pack(params)
    x = np.array([0.003, 0.1, -0.002, 0.05])
    g0 = np.empty(3)
    g1 = np.empty(3)
    model.kernels.switch_values(x, p, g0)
    for k in range(model.n_surfaces):
        c = model.surfaces[k].component
        for j in range(4):
            xe = x.copy()
            xe[j] += 1e-3
            model.kernels.switch_values(xe, p, g1)
            expected = 1e-3 if j == c else 0.0
            assert abs((g1[k] - g0[k]) - expected) < 1e-15
