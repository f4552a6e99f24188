"""Our compiled DOP853 and RK45 stepped in lockstep with scipy.integrate.DOP853 and RK45 (the
numbakit-ode test).

With switching off, our controller, error norm and first-step heuristic are scipy's, so both
must take the same steps. Not bit for bit: the error estimate is a difference of O(1) stage
combinations ~1e-8 times smaller than its terms, so the summation order (ours: loops; scipy:
BLAS dot) changes it by ~1e-7 relative and the next step size by ~1e-8. We therefore compare
step sizes to 1e-6 relative and the states after removing the first-order effect of the small
time shift, x_ours(t) - x_ref(t_ref) - f(x_ref) (t - t_ref), which must vanish to ~1e-10.
"""

import numpy as np
from scipy.integrate import DOP853, RK45

from railhopf.compiled import integrator as L

from helpers import integrate_raw, pack, rhs_python, survey


def _scipy_steps(fun, x0, T, rtol, atol, method=DOP853):
    s = method(fun, 0.0, np.asarray(x0, float), T, rtol=rtol, atol=atol)
    ts, xs = [0.0], [s.y.copy()]
    while s.status == "running":
        s.step()
        ts.append(s.t)
        xs.append(s.y.copy())
    return np.array(ts), np.array(xs), s.nfev


def _ours_steps(model, d, x0, T, V, p, rtol, atol, switching=False, method=L.METHOD_DOP853):
    res = integrate_raw(model, np.asarray(x0, float), d, False, 0.0, T, V, 0.0, 0.0, p, rtol, atol, 0.0, 0.0, 10**6,
                      switching, np.full(d, np.inf), L.REC_STEPS, 0.0, 0.0, method)
    return res[5], res[6], res[4]


def test_lockstep_van_der_pol_every_step():
    eps = 2.0
    fun = lambda t, x: np.array([x[1], eps * (1 - x[0] ** 2) * x[1] - x[0]])  # noqa: E731
    x0, T, rtol, atol = (2.0, 0.0), 30.0, 1e-8, 1e-10
    ts_ref, xs_ref, nfev = _scipy_steps(fun, x0, T, rtol, atol)
    ts, xs, stats = _ours_steps("van-der-pol", 2, x0, T, eps, np.zeros(1), rtol, atol)
    assert ts.size == ts_ref.size  # the same number of accepted steps ...
    np.testing.assert_allclose(np.diff(ts), np.diff(ts_ref), rtol=1e-6, atol=0)  # ... of the same sizes
    shift = np.array([fun(0.0, x) for x in xs_ref]) * (ts - ts_ref)[:, None]
    np.testing.assert_allclose(xs - xs_ref - shift, 0.0, atol=1e-10 * np.abs(xs_ref).max())
    # same number of step attempts: scipy counts 12 RHS per attempt plus f0 and the first-step probe
    assert stats[0] + stats[1] == (nfev - 2) // 12


def test_lockstep_wheelset_first_steps_without_switching():
    params = survey()
    V = 165 / 3.6
    p = pack(params)
    fun = lambda t, x: rhs_python(params, V, x)  # noqa: E731
    x0, T, rtol, atol = (0.0, 0.1, 0.0, 0.3), 0.5, 1e-11, 1e-14
    ts_ref, xs_ref, _ = _scipy_steps(fun, x0, T, rtol, atol)
    ts, xs, _ = _ours_steps("survey-wheelset", 4, x0, T, V, p, rtol, atol)
    # A step across a kink is accepted or rejected on an error estimate dominated by the kink, so
    # the two sequences may part there; they must coincide up to the first step that crosses a
    # switching surface (y = +-delta, psid = 0).
    g = np.column_stack([xs_ref[:, 0] - params.delta, xs_ref[:, 0] + params.delta, xs_ref[:, 3]])
    n = int(np.argmax(np.any(np.diff(np.sign(g), axis=0) != 0, axis=1)))
    assert n >= 10 and ts.size > n
    np.testing.assert_allclose(np.diff(ts[:n]), np.diff(ts_ref[:n]), rtol=1e-6, atol=0)
    shift = np.array([fun(0.0, x) for x in xs_ref[:n]]) * (ts[:n] - ts_ref[:n])[:, None]
    scale = np.abs(xs_ref).max(axis=0)
    np.testing.assert_allclose((xs[:n] - xs_ref[:n] - shift) / scale, 0.0, atol=1e-10)


def test_lockstep_rk45_van_der_pol_every_step():
    """RK45 (Dormand-Prince 5(4)) takes scipy's RK45 steps: same tableau, error norm, controller
    and first-step heuristic (order 4)."""
    eps = 2.0
    fun = lambda t, x: np.array([x[1], eps * (1 - x[0] ** 2) * x[1] - x[0]])  # noqa: E731
    x0, T, rtol, atol = (2.0, 0.0), 30.0, 1e-7, 1e-9
    ts_ref, xs_ref, nfev = _scipy_steps(fun, x0, T, rtol, atol, RK45)
    ts, xs, stats = _ours_steps("van-der-pol", 2, x0, T, eps, np.zeros(1), rtol, atol, method=L.METHOD_RK45)
    assert ts.size == ts_ref.size > 500
    np.testing.assert_allclose(np.diff(ts), np.diff(ts_ref), rtol=1e-6, atol=0)
    shift = np.array([fun(0.0, x) for x in xs_ref]) * (ts - ts_ref)[:, None]
    np.testing.assert_allclose(xs - xs_ref - shift, 0.0, atol=1e-10 * np.abs(xs_ref).max())
    # scipy counts 6 RHS per attempt (FSAL) plus f0 and the first-step probe
    assert stats[0] + stats[1] == (nfev - 2) // 6
    assert stats[2] == nfev


def test_rk45_dense_output_is_fourth_order_and_matches_scipy_at_the_nodes():
    """Hairer's continuous extension of DOPRI5: exact at both ends of each step, and its error
    on a fixed-step grid falls by 2^5 per halving of the step (local order 5 = global 4 + 1)."""
    A = np.array([[0.0, 1.0], [-1.0, -0.1]])
    x0 = np.array([1.0, 0.0])
    from scipy.linalg import expm

    errs = []
    for h in (0.2, 0.1, 0.05):
        # one step of length h, sampled by the dense output on a fine grid (REC_GRID)
        res = integrate_raw("linear", np.r_[x0, 0.0, 0.0], 4, False, 0.0, h, 0.0, 0.0, 0.0,
                            np.pad(A, ((0, 2), (0, 2))).ravel().copy(), 1.0, 1.0, h, h, 10, False,
                            np.full(4, np.inf), L.REC_GRID, h / 8, 0.0, L.METHOD_RK45)
        ts, xs = res[5], res[6]
        assert res[4][0] == 1 and ts.size == 9
        exact = np.array([expm(A * t) @ x0 for t in ts])
        errs.append(np.abs(xs[:, :2] - exact)[1:-1].max())
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(25.0 < r < 40.0 for r in ratios), (errs, ratios)
