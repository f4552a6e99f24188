"""The flow kernel ``_loop.flow`` (used by shooting/continuation) against exact solutions.

* SYS_LINEAR: x(T) = expm(A T) x0 and Phi = expm(A T) (scipy.linalg.expm, independent).
* SYS_HOPF: the Bernoulli closed form of r' = r (mu + c1 r^2), theta' = omega, and its
  derivatives with respect to x0 and mu by central differences of the closed form.
* Wheelset: Phi and dx/dV against central differences of the flow itself, on a run that crosses
  the flange and damper surfaces (the flow is C^1 because the field is continuous).
"""

import numpy as np
import pytest
from scipy.linalg import expm

from railhopf.compiled import integrator as L

from helpers import flow_raw, hopf_normal_form, integrate_raw, pack, survey


def _flow(model, x0, T, V, p, rtol=1e-12, atol=1e-14, switching=True, variational=True):
    res = flow_raw(model, np.asarray(x0, float), T, V, p, rtol, atol, 0.0, 0.0, 10**6, switching, variational)
    return tuple(res)[:10]  # without the tail statistics of the other tracked components


def test_flow_linear_matches_expm():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 4))
    A -= 0.5 * np.eye(4)
    x0 = rng.normal(size=4)
    T = 1.7
    st, xT, Phi, dxdV, ymax, ymin, *_ = _flow("linear", x0, T, 0.0, A.ravel().copy())
    E = expm(A * T)
    assert st == L.ST_SUCCESS
    # rtol 1e-12 per step over ~100 steps: 1e-9 relative to the solution scale is generous
    scale = np.abs(E).max()
    np.testing.assert_allclose(Phi, E, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(xT, E @ x0, rtol=0, atol=1e-9 * np.abs(E @ x0).max())
    np.testing.assert_array_equal(dxdV, 0.0)  # df/dV = 0 for the linear test system


def _hopf_exact(x0, t, mu, omega, c1):
    r0 = np.hypot(*x0)
    th0 = np.arctan2(x0[1], x0[0])
    u = (1 / r0**2 + c1 / mu) * np.exp(-2 * mu * t) - c1 / mu
    r = 1 / np.sqrt(u)
    th = th0 + omega * t
    return np.array([r * np.cos(th), r * np.sin(th)])


def test_flow_hopf_matches_closed_form_and_its_derivatives():
    omega, c1, mu = 2 * np.pi, -1.0, 0.3
    p = hopf_normal_form(omega=omega, c1=c1, c2=0.0, d1=0.0)
    x0 = np.array([0.2, -0.1])
    T = 3.3
    st, xT, Phi, dxdV, ymax, ymin, *_ = _flow("hopf-normal-form", x0, T, mu, p)
    assert st == L.ST_SUCCESS
    # closed form evaluated in double precision: 1e-11 absolute on an O(0.5) state
    np.testing.assert_allclose(xT, _hopf_exact(x0, T, mu, omega, c1), atol=1e-11)
    eps = 1e-6  # central differences of a smooth closed form: error ~ eps^2 ~ 1e-12 + rounding 1e-10
    Phi_fd = np.column_stack([
        (_hopf_exact(x0 + eps * e, T, mu, omega, c1) - _hopf_exact(x0 - eps * e, T, mu, omega, c1)) / (2 * eps)
        for e in np.eye(2)])
    np.testing.assert_allclose(Phi, Phi_fd, atol=1e-8)
    dmu = (_hopf_exact(x0, T, mu + eps, omega, c1) - _hopf_exact(x0, T, mu - eps, omega, c1)) / (2 * eps)
    np.testing.assert_allclose(dxdV, dmu, atol=1e-8)
    # max/min of x0 over [0, T]: the closed form on a fine grid refined by golden search bounds it
    ts = np.linspace(0, T, 200001)
    xs = _hopf_exact(x0, ts, mu, omega, c1)[0]
    assert ymax >= xs.max() - 1e-12 and ymax - xs.max() < 1e-9  # grid spacing 1.6e-5 s: max error ~1e-9
    assert ymin <= xs.min() + 1e-12 and xs.min() - ymin < 1e-9


@pytest.mark.parametrize("speed_kmh, x0", [(170.0, (0.02, 0.0, 0.0, 0.0)), (150.0, (0.012, 0.05, -0.004, 0.1))])
def test_flow_wheelset_variational_matches_finite_differences(speed_kmh, x0):
    params = survey()
    p = pack(params)
    V = speed_kmh / 3.6
    x0 = np.array(x0)
    T = 0.6  # about three hunting periods: several flange contacts and damper sign changes
    st, xT, Phi, dxdV, ymax, ymin, na, nr, nf, nsw = _flow("survey-wheelset", x0, T, V, p)
    assert st == L.ST_SUCCESS and nsw >= 4
    scales = np.array([1e-2, 0.3, 1e-2, 0.3])  # state scale (m, m/s, rad, rad/s)
    cols = []
    for j in range(4):
        e = np.zeros(4)
        e[j] = 1e-6 * scales[j]
        xp = _flow("survey-wheelset", x0 + e, T, V, p, variational=False)[1]
        xm = _flow("survey-wheelset", x0 - e, T, V, p, variational=False)[1]
        cols.append((xp - xm) / (2 * e[j]))
    Phi_fd = np.column_stack(cols)
    # central differences across Jacobian kinks: O(eps) error, ~1e-6 of the entries' scale
    np.testing.assert_allclose(Phi, Phi_fd, rtol=1e-4, atol=1e-5 * np.abs(Phi).max())
    dV = 1e-5
    xp = _flow("survey-wheelset", x0, T, V + dV, p, variational=False)[1]
    xm = _flow("survey-wheelset", x0, T, V - dV, p, variational=False)[1]
    np.testing.assert_allclose(dxdV, (xp - xm) / (2 * dV), rtol=1e-4, atol=1e-5 * np.abs(dxdV).max())


def test_flow_extremes_endpoints_and_interior():
    p = pack(survey())
    x0 = np.array([0.005, 0.1, 0.0, 0.0])
    # over 2 ms y only increases: the extremes are the endpoints, returned exactly
    st, xT, _, _, ymax, ymin, *_ = _flow("survey-wheelset", x0, 0.002, 45.0, p, variational=False)
    assert xT[0] > x0[0]
    assert ymin == x0[0] and ymax == xT[0]
    # over 0.5 s there are interior extremes: compare with a 1 us sampling of the dense output
    # of an independent run (sampling misses the peak by <= ydd dt^2 / 8 ~ 1e-11 m)
    T = 0.5
    st, xT, _, _, ymax, ymin, *_ = _flow("survey-wheelset", x0, T, 45.0, p, variational=False)
    res = integrate_raw("survey-wheelset", x0.copy(), 4, False, 0.0, T, 45.0, 0.0, 0.0, p, 1e-12, 1e-14, 0.0, 0.0,
                      10**6, True, np.full(4, np.inf), L.REC_GRID, 1e-6, 0.0, L.METHOD_DOP853)
    ys = res[6][:, 0]
    assert ys.size == 500001
    assert 0.0 <= ymax - ys.max() < 1e-10 and 0.0 <= ys.min() - ymin < 1e-10


def test_flow_reports_failures_as_status_codes():
    p = pack(survey())
    x0 = np.array([0.02, 0.0, 0.0, 0.0])
    assert flow_raw("survey-wheelset", x0, 1.0, 0.0, p, 1e-9, 1e-12, 0.0, 0.0, 10**5, True, True)[0] == L.ST_BAD_SPEED
    res = flow_raw("survey-wheelset", x0, 1.0, 45.0, p, 1e-9, 1e-12, 0.0, 0.0, 5, True, True)
    assert res[0] == L.ST_MAX_STEPS and res[6] == 5
    from railhopf.results import Status
    from railhopf.simulation import status_from_code
    assert status_from_code(L.ST_MAX_STEPS) is Status.MAX_STEPS and status_from_code(L.ST_SUCCESS).ok
