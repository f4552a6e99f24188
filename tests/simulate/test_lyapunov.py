"""Lyapunov exponents against known values: the Lorenz attractor (largest 0.9056, and the sum of
all three equal to the constant trace of its Jacobian), a stable equilibrium (the spectral
abscissa of its Jacobian) and a stable hunting cycle (0: the direction along the flow)."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

import railhopf as rh
from railhopf.simulation.lyapunov import lyapunov_exponents

from helpers import survey

SIGMA, RHO, BETA = 10.0, 28.0, 8.0 / 3.0


@njit(cache=True)
def lorenz_rhs(x, V, p, out):
    out[0] = p[0] * (x[1] - x[0])
    out[1] = x[0] * (p[1] - x[2]) - x[1]
    out[2] = x[0] * x[1] - p[2] * x[2]


@njit(cache=True)
def lorenz_jac(x, V, p, out):
    out[0, 0] = -p[0]
    out[0, 1] = p[0]
    out[0, 2] = 0.0
    out[1, 0] = p[1] - x[2]
    out[1, 1] = -1.0
    out[1, 2] = -x[0]
    out[2, 0] = x[1]
    out[2, 1] = x[0]
    out[2, 2] = -p[2]


@njit(cache=True)
def lorenz_dfdV(x, V, p, out):
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0


LORENZ = rh.Model(
    name="test-lorenz", description="Lorenz system (V unused)",
    states=(rh.State("x", "-"), rh.State("y", "-"), rh.State("z", "-")),
    parameters=(rh.Parameter("sigma", "-", "positive", "", SIGMA), rh.Parameter("rho", "-", "positive", "", RHO),
                rh.Parameter("beta", "-", "positive", "", BETA)),
    kernels=rh.Kernels(lorenz_rhs, lorenz_jac, lorenz_dfdV),
    pack=lambda q: np.array([q.sigma, q.rho, q.beta]), speed_positive=False,
    presets={"default": "[params]\n"}, default_preset="default",
)
rh.register_model(LORENZ, replace=True)


def test_lorenz_largest_exponent_and_the_sum_of_all_three():
    p = rh.load_preset(model="test-lorenz")
    res = lyapunov_exponents(p, 0.0, (1.0, 1.0, 1.0), 400.0, n_exponents=3, renormalisation_interval=0.5,
                             transient=20.0, rtol=1e-10, atol=1e-12)
    assert res.status.ok, res.message
    # 0.9056 (Sprott, Chaos and Time-Series Analysis, 2003); a 400 s average fluctuates by ~0.01
    assert res.largest_per_s == pytest.approx(0.9056, abs=0.03)
    assert abs(res.exponents_per_s[1]) < 0.02  # the neutral direction along the flow
    # the exponents sum to the time average of trace J = -(sigma + 1 + beta), a constant: exact
    # but for the integration error of the log-volume (rtol 1e-10)
    assert res.exponents_per_s.sum() == pytest.approx(-(SIGMA + 1 + BETA), rel=1e-6)


def test_stable_equilibrium_gives_the_spectral_abscissa():
    """At x = 0 the flow is linear, Phi = expm(A t), and the leading pair of eigenvalues of A is
    complex (the hunting mode): on its invariant plane areas scale exactly as e^{2 Re(lambda) t},
    so the sum of the two largest exponents converges to 2 Re(lambda) without the oscillation
    that a single tangent vector shows (only the initial projection decays, as 1/T)."""
    p = survey()
    V = rh.kmh_to_ms(140.0)
    res = lyapunov_exponents(p, V, (0.0, 0.0, 0.0, 0.0), 40.0, n_exponents=2, renormalisation_interval=0.5)
    assert res.status.ok
    assert res.exponents_per_s.mean() == pytest.approx(rh.spectral_abscissa(p, V), rel=2e-3)


def test_stable_hunting_cycle_has_largest_exponent_zero():
    """On a stable limit cycle (200 km/h) the largest exponent is that of the flow direction, 0;
    the next is negative. Averaged over a whole number of periods, the flow direction returns to
    itself, so the estimate is 0 but for the decay of the transient (1e-3 over 60 periods)."""
    from railhopf.simulation import steady_state

    p = survey()
    V = rh.kmh_to_ms(200.0)
    ss = steady_state(p, V, (0.012, 0.0, 0.0, 0.0), 20.0)
    period = 1.0 / ss.frequency_hz
    res = lyapunov_exponents(p, V, ss.final_state, 60 * period, n_exponents=2, renormalisation_interval=2 * period)
    assert res.status.ok
    assert abs(res.largest_per_s) < 1e-3
    assert res.exponents_per_s[1] < -1.0


def test_bad_input_is_refused_naming_the_value():
    p = survey()
    with pytest.raises(rh.ParameterError, match="n_exponents=5 must be an integer from 1 to 4"):
        lyapunov_exponents(p, 40.0, (0.01, 0, 0, 0), 1.0, n_exponents=5)
    with pytest.raises(rh.ParameterError, match="renormalisation_interval=0 s"):
        lyapunov_exponents(p, 40.0, (0.01, 0, 0, 0), 1.0, renormalisation_interval=0)


# --- the largest exponent from one tangent vector, and from two nearby trajectories ------------------
def test_tangent_and_separation_find_the_lorenz_exponent():
    p = rh.load_preset(model="test-lorenz")
    for method, kw in (("tangent", {}), ("separation", {"separation": 1e-7})):
        res = lyapunov_exponents(p, 0.0, (1.0, 1.0, 1.0), 400.0, renormalisation_interval=0.5, transient=20.0,
                                 rtol=1e-10, atol=1e-12, method=method, **kw)
        assert res.status.ok and res.method == method, res.message
        # 0.9056 (Sprott 2003); the 400 s average fluctuates by ~0.01, as the variational one's
        assert res.largest_per_s == pytest.approx(0.9056, abs=0.03), method
        assert res.history.shape == (800, 1) and res.history_t_s[-1] == pytest.approx(400.0)


#: the Cooperrider bogie (dytsi) on its chaotic attractor at 137 m/s (docs/findings/
#: vehicle-continuation.md): a flange-free 5.4 mm motion, 40 s after a cycle carried up from 130 m/s
BOGIE_137 = (
    0.007733298791593809, 0.06760546376582442, 3.7458888650814825e-07, 0.00020287898532458923,
    0.0007206358210857814, 0.11054322992217075, 1.4565187858706334e-06, 1.578128298080845e-06,
    0.00025930851164725373, -0.014159790866251102, 0.003502092839844176, -0.09789333938769615,
    1.0981961793404828e-06, -0.00020749569757438438, 9.839776879938954e-06, -0.0010979574322773184,
    -0.18432245671497355, -0.0021652646774856237, -0.08169089718073431, 0.003516981315319069,
    -0.06610679591411421, 8.20528754981985e-07, -0.00023339313521351937, 1.0588813755601085e-05,
    0.00023461735383800274, -0.17213788095960622, -0.0015893743301109578, -0.08740760880636887,
)


@pytest.mark.parametrize("pair", ["METHOD_DOP853", "METHOD_RK45"], ids=["DOP853", "RK45"])
def test_tangent_vector_grows_as_the_variational_matrix_applied_to_it(pair):
    """One interval of the tangent method against the full variational flow: from the same state
    and the same vector, log |Phi v|_w (Phi by the compiled integrator's variational equations, J
    exact) and the tangent method's log growth (J v by a difference quotient, its own DOP853 or
    RK45 loop) on the bogie's chaotic attractor, where the vector grows e^2-fold in 0.5 s."""
    from railhopf.compiled import integrator as L
    from railhopf.compiled.engines import engine
    from railhopf.models import get_model, load_preset
    from railhopf.simulation.lyapunov import _start_direction, _tangent_lyapunov

    p = load_preset("dytsi", model=get_model("cooperrider-bogie"))
    m = p.model
    x, V, T, rtol, atol = np.array(BOGIE_137), 137.0, 0.5, 1e-10, 1e-13
    w = m.x_scale(p)[0]
    v0 = _start_direction(m.dim, w)
    v0 /= np.linalg.norm(v0 / w)
    eng = engine(m)
    fl = L.Flow._make(eng.loop.flow(*eng.args, x, T, V, m.pack(p), rtol, atol, 0.0, 0.0, 10_000_000, True, True))
    u = fl.Phi @ v0
    st, k, xT, vT, logs, *_ = _tangent_lyapunov(m.pointers[0], x, v0.copy(), w, V, m.pack(p), T, 1, rtol, atol,
                                                10_000_000, getattr(L, pair))
    assert st == L.ST_SUCCESS and k == 1
    assert np.log(np.linalg.norm(u / w)) > 1.5   # a strongly growing direction: a test with teeth
    # measured 3.8e-5 (1e-8 relative from the difference quotient; the rest is the two integrators'
    # trajectories, 1e-8 of the scales apart after 0.5 s of chaos): 2e-4 is 4e-4 1/s on the exponent
    assert logs[0] == pytest.approx(np.log(np.linalg.norm(u / w)), abs=2e-4)
    np.testing.assert_allclose(vT / w, u / np.linalg.norm(u / w) / w, atol=1e-3)   # the same direction
    np.testing.assert_allclose(xT / w, fl.xT / w, atol=1e-6)


def test_tangent_method_refuses_more_than_one_exponent_and_unknown_methods():
    p = survey()
    with pytest.raises(rh.ParameterError, match="largest exponent only"):
        lyapunov_exponents(p, 40.0, (0.01, 0, 0, 0), 1.0, n_exponents=2, method="tangent")
    with pytest.raises(rh.ParameterError, match="did you mean 'tangent'"):
        lyapunov_exponents(p, 40.0, (0.01, 0, 0, 0), 1.0, method="tangnet")
    with pytest.raises(rh.ParameterError, match="separation=0"):
        lyapunov_exponents(p, 40.0, (0.01, 0, 0, 0), 1.0, method="separation", separation=0)
    with pytest.raises(rh.ParameterError, match="did you mean 'RK45'"):
        lyapunov_exponents(p, 40.0, (0.01, 0, 0, 0), 1.0, method="tangent", pair="RK54")
    with pytest.raises(rh.ParameterError, match="only the 'tangent' method"):
        lyapunov_exponents(p, 40.0, (0.01, 0, 0, 0), 1.0, method="variational", pair="RK45")
