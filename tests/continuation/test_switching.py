"""Branch points, period doubling and Neimark-Sacker points of cycles, end to end, on the
reference systems whose cycles and multipliers are known in closed form
(railhopf.models.reference): detection, location, branch switching, the new branch.

Tolerances: the integrator runs at rtol 1e-10 and the points are located to 1e-10 in scaled
arclength (the parameter scale is 0.2), so a located parameter value is good to ~1e-10 and a
multiplier at it to ~1e-9; 1e-8 leaves a decade. The cycles of a branch are Newton solutions to
a scaled update of 1e-9, so states and periods on it are compared at 1e-8.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import railhopf as rh
from railhopf.continuation import ContinuationOptions, continue_cycles, cycle_problem, switch_branch
from railhopf.continuation.palc import settings_of
from railhopf.continuation.switching import cycle_symmetry, pitchfork_direction
from railhopf.errors import ParameterError

T0 = 2 * math.pi  # period of the base cycles (omega = 1)


def _branch(model, vmin=-0.4, vmax=0.3, **values):
    p = rh.load_preset(model=model)
    if values:
        p = p.replace(**values)
    return continue_cycles(cycle_problem(p), vmin=vmin, vmax=vmax, start="cycle", start_value=-0.3,
                           x0=[1.0, 0.0, 0.0])


def _pitchfork_py(t, x, mu, b=0.5, d=0.5, k=0.5):
    """The cycle-pitchfork field in plain Python (independent of the compiled kernels)."""
    x1, x2, u = x
    g = 1.0 - x1 * x1 - x2 * x2 - b * u * u
    w = 1.0 + d * u * u
    return [g * x1 + w * x2 + k * u, -w * x1 + g * x2, u * (mu - u * u)]


@pytest.fixture(scope="module")
def pitchfork():
    br = _branch("cycle-pitchfork", vmax=0.2)
    return br, switch_branch(br, br.branch_points[0])


def test_pitchfork_of_cycles_detected_and_located_at_mu_0(pitchfork):
    br, _ = pitchfork
    assert br.status.ok, br.message
    # the symmetric cycle r = 1, u = 0 at every mu: multipliers exp(-2 T) (radial), exp(mu T) (u)
    np.testing.assert_allclose(br.period_s, T0, rtol=1e-8)
    mult = np.sort(np.abs(br.floquet_multipliers[:, 1:]), axis=1)
    exact = np.sort(np.column_stack([np.full(br.values.size, math.exp(-2 * T0)), np.exp(br.values * T0)]), axis=1)
    np.testing.assert_allclose(mult, exact, rtol=1e-7, atol=1e-12)
    assert [s.kind for s in br.special_points] == ["branch_point"]
    bp = br.branch_points[0]
    assert bp.status.ok
    assert bp.value == pytest.approx(0.0, abs=1e-8)
    assert abs(bp.multiplier - 1.0) < 1e-8
    # x(t + T/2) = -x(t) on the symmetric cycle: the railway case (S = -I, hunting on straight track)
    assert bp.symmetry == "spatio-temporal"
    d = br.to_dict()["branch_points"][0]
    assert d["symmetry"] == "spatio-temporal" and d["multiplier_abs"] == pytest.approx(1.0, abs=1e-8)


def test_pitchfork_switch_follows_the_asymmetric_cycles(pitchfork):
    _, nb = pitchfork
    assert nb.status.ok, nb.message
    assert nb.start == "branch_point" and nb.stats["symmetry"] == "spatio-temporal"
    # the restricted system (H + I, phase) is singular at the branch point
    assert nb.stats["direction_sigma"] < 1e-8
    mu = nb.values
    assert np.all(mu > 0) and mu[-1] == pytest.approx(0.2, abs=1e-12)
    # u' = u (mu - u^2) does not depend on x1, x2: u = +-sqrt(mu) exactly on the asymmetric cycles
    np.testing.assert_allclose(np.abs(nb.x0[:, 2]), np.sqrt(mu), atol=1e-8)
    assert np.all(np.sign(nb.x0[:, 2]) == np.sign(nb.x0[0, 2]))  # one half, followed throughout
    # the u direction is decoupled at first order too: its multiplier is exp(-2 mu T) exactly
    mult = nb.floquet_multipliers[:, 1:].real
    expected = np.exp(-2 * mu * nb.period_s)
    got = mult[np.arange(mu.size), np.argmin(np.abs(mult - expected[:, None]), axis=1)]
    np.testing.assert_allclose(got, expected, rtol=1e-7)
    assert nb.stable.all() and np.all(nb.trivial_error < 1e-7)
    # the cycles are no longer symmetric
    problem = nb.context[0]
    z = np.concatenate([nb.x0[-1], [nb.period_s[-1], mu[-1]]])
    assert cycle_symmetry(problem, z, settings_of(nb.context[1]))[0] == "none"


def test_asymmetric_cycle_equals_brute_force_simulation(pitchfork):
    """At mu = 0.2 the asymmetric cycle is stable (multipliers exp(-2 T (1 - b mu)), exp(-2 mu T)):
    a long scipy simulation from a point off it settles on it (the slowest transient decays
    like exp(-0.4 t): 1e-35 after 200)."""
    _, nb = pitchfork
    sol = solve_ivp(_pitchfork_py, (0.0, 200.0), [1.0, 0.0, 0.3], args=(0.2,), method="DOP853", rtol=1e-12,
                    atol=1e-12, dense_output=True, events=lambda t, x, mu: x[1])
    ev = sol.t_events[0]
    up = ev[np.array([sol.sol(t)[0] > 0 for t in ev])]  # x2 = 0 at the maximum side of x1
    period = up[-1] - up[-2]
    tt = np.linspace(up[-2], up[-1], 20001)
    x1 = sol.sol(tt)[0]
    # the integrator's tolerance 1e-12 over 200 time units: the period to ~1e-9
    assert nb.period_s[-1] == pytest.approx(period, rel=1e-8)
    # max|x1| sampled at dt = 3e-4: the sampling error is ~|x1''| dt^2 / 8 ~ 1e-8
    assert nb.max_abs_lateral_m[-1] == pytest.approx(np.abs(x1).max(), abs=1e-7)
    assert abs(nb.x0[-1, 2]) == pytest.approx(abs(sol.y[2, -1]), abs=1e-9)


def test_pitchfork_without_coupling_matches_the_closed_form():
    """k = 0: on the asymmetric cycles u = sqrt(mu), r^2 = 1 - b mu, T = 2 pi / (omega + d mu)."""
    br = _branch("cycle-pitchfork", vmax=0.2, k=0.0)
    nb = switch_branch(br, br.branch_points[0])
    assert nb.status.ok, nb.message
    mu = nb.values
    np.testing.assert_allclose(nb.period_s, 2 * math.pi / (1.0 + 0.5 * mu), rtol=1e-8)
    np.testing.assert_allclose(nb.max_abs_lateral_m, np.sqrt(1.0 - 0.5 * mu), atol=1e-8)
    np.testing.assert_allclose(np.abs(nb.x0[:, 2]), np.sqrt(mu), atol=1e-8)


def test_pointwise_symmetry_gives_the_same_direction():
    """With k = 0 the reflection u -> -u is a symmetry too, and the symmetric cycle lies in its fixed
    space (S x(t) = x(t)): the pointwise case. The direction found from it is the u axis, as
    from the spatio-temporal symmetry S = -I."""
    p = rh.load_preset(model="cycle-pitchfork").replace(k=0.0)
    pw = dataclasses.replace(p.model, name="cycle-pitchfork-pointwise", symmetry=(1.0, 1.0, -1.0))
    s = settings_of(ContinuationOptions())
    z = np.array([1.0, 0.0, 0.0, T0, 0.0])  # the symmetric cycle at the branch point mu = 0
    for params, kind in ((p, "spatio-temporal"), (rh.load_preset(model=pw).replace(k=0.0), "pointwise")):
        v, found, sigma = pitchfork_direction(cycle_problem(params), z, s)
        assert found == kind
        assert sigma < 1e-8
        np.testing.assert_allclose(np.abs(v[:3]) / np.linalg.norm(v[:3]), [0.0, 0.0, 1.0], atol=1e-8)


def test_period_doubling_located_switched_and_the_doubled_branch_followed():
    br = _branch("cycle-period-doubling")
    assert br.status.ok, br.message
    # multipliers of the cycle on the Moebius band: -exp(mu T) and -exp(-T), exactly
    mult = np.sort(br.floquet_multipliers[:, 1:].real, axis=1)
    exact = np.sort(np.column_stack([-np.exp(br.values * T0), np.full(br.values.size, -math.exp(-T0))]), axis=1)
    np.testing.assert_allclose(mult, exact, rtol=1e-8)
    assert [s.kind for s in br.special_points] == ["period_doubling"]
    pd = br.period_doubling[0]
    assert pd.status.ok and pd.value == pytest.approx(0.0, abs=1e-8)
    assert abs(pd.multiplier + 1.0) < 1e-8
    assert br.to_dict()["period_doubling"][0]["multiplier_re"] == pytest.approx(-1.0, abs=1e-8)

    nb = switch_branch(br, pd)
    assert nb.status.ok, nb.message and nb.start == "period_doubling"
    mu = nb.values
    assert np.all(mu > 0) and mu[-1] == pytest.approx(0.3, abs=1e-12)
    # the new branch has twice the period at the bifurcation (and all along: theta' = omega)
    assert nb.period_s[0] / pd.period_s == pytest.approx(2.0, abs=1e-8)
    np.testing.assert_allclose(nb.period_s, 2 * T0, rtol=1e-8)
    # the doubled cycle p = sqrt(mu): it starts at x = (1 +- sqrt(mu), 0, 0)
    np.testing.assert_allclose(np.abs(nb.x0[:, 0] - 1.0), np.sqrt(mu), atol=1e-8)
    np.testing.assert_allclose(nb.x0[:, 2], 0.0, atol=1e-8)
    # its multipliers over 2T: exp(-4 mu T) and exp(-2 T); stable
    m = np.sort(nb.floquet_multipliers[:, 1:].real, axis=1)
    exact = np.sort(np.column_stack([np.exp(-4 * mu * T0), np.full(mu.size, math.exp(-2 * T0))]), axis=1)
    np.testing.assert_allclose(m, exact, rtol=1e-6, atol=1e-12)
    assert nb.stable.all() and np.all(nb.trivial_error < 1e-7)

    # independent integrator: scipy from the last doubled cycle's start comes back after 2T, not T
    from railhopf.models.reference import CYCLE_PERIOD_DOUBLING as M

    p = rh.load_preset(model="cycle-period-doubling")

    def f(t, x):
        return M.rhs(p, mu[-1], x)

    sol = solve_ivp(f, (0.0, 2 * T0), nb.x0[-1], method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert np.abs(sol.y[:, -1] - nb.x0[-1]).max() < 1e-8
    half = sol.sol(T0)
    assert np.abs(half - nb.x0[-1]).max() == pytest.approx(2 * math.sqrt(mu[-1]), rel=1e-6)


@pytest.mark.parametrize("beta", [0.3, 0.7])
def test_neimark_sacker_located_with_its_torus_frequency(beta):
    br = _branch("cycle-torus", beta=beta)
    assert br.status.ok, br.message
    # transverse multipliers exp((mu +- i beta) T)
    mult = br.floquet_multipliers[:, 1:]
    np.testing.assert_allclose(np.abs(mult), np.repeat(np.exp(br.values * T0)[:, None], 2, axis=1), rtol=1e-8)
    np.testing.assert_allclose(np.sort(np.angle(mult), axis=1)[:, 1], abs(math.remainder(beta * T0, 2 * math.pi)),
                               atol=1e-8)
    assert [s.kind for s in br.special_points] == ["neimark_sacker"]
    ns = br.neimark_sacker[0]
    assert ns.status.ok and ns.value == pytest.approx(0.0, abs=1e-8)
    assert abs(ns.multiplier) == pytest.approx(1.0, abs=1e-8)
    # the rotation per period beta T is seen modulo a revolution and up to its sign (the pair
    # e^{+-i beta T}): for beta T = 4.4 > pi the torus frequency is (2 pi - beta T) / (2 pi T)
    rot = beta * T0 % (2 * math.pi)
    expected = min(rot, 2 * math.pi - rot) / (2 * math.pi * T0)
    assert ns.torus_frequency_hz == pytest.approx(expected, rel=1e-8)
    assert br.to_dict()["neimark_sacker"][0]["torus_frequency_hz"] == pytest.approx(expected, rel=1e-8)


def test_a_pickled_branch_can_still_be_switched(pitchfork):
    """Results cross process boundaries (runners): the branch keeps its problem, whose compiled
    engine is rebuilt after unpickling."""
    import pickle

    br, nb = pitchfork
    again = pickle.loads(pickle.dumps(br))
    nb2 = switch_branch(again, again.branch_points[0])
    np.testing.assert_array_equal(nb2.values, nb.values)


def test_bad_input_is_a_clear_value_error(pitchfork):
    br, nb = pitchfork
    p = rh.load_preset(model="cycle-torus")
    with pytest.raises(ParameterError, match="needs x0"):
        continue_cycles(cycle_problem(p), vmin=-0.4, vmax=0.3, start="cycle", start_value=-0.3)
    with pytest.raises(ParameterError, match="period=-1"):
        continue_cycles(cycle_problem(p), vmin=-0.4, vmax=0.3, start="cycle", start_value=-0.3, x0=[1, 0, 0],
                        period=-1.0)
    bp = br.branch_points[0]
    with pytest.raises(ParameterError, match="point.kind='neimark_sacker'"):
        switch_branch(br, dataclasses.replace(bp, kind="neimark_sacker"))
    with pytest.raises(ParameterError, match="only bracketed"):
        switch_branch(br, dataclasses.replace(bp, status=rh.Status.BRACKETED))
    with pytest.raises(ParameterError, match="vmax"):
        switch_branch(br, bp, vmax=-0.1)


def test_rossler_period_doubling_agrees_with_brute_force_simulation():
    """The first period doubling of the Roessler system (a = b = 0.2), which nothing builds in: the
    located point is bracketed by long simulations (period 1 at c_pd - 0.05, period 2 at
    c_pd + 0.05), and the cycles there equal the simulated attractors."""
    from railhopf.continuation import cycle_at
    from railhopf.simulation import simulate

    p = rh.load_preset(model="rossler")
    br = continue_cycles(cycle_problem(p), vmin=2.0, vmax=3.2, start="simulation", start_value=2.5)
    assert br.status.ok, br.message
    assert [s.kind for s in br.special_points] == ["period_doubling"]
    pd = br.period_doubling[0]
    assert pd.status.ok and abs(pd.multiplier + 1.0) < 1e-8
    assert pd.value == pytest.approx(2.83, abs=0.01)  # the value usually quoted for a = b = 0.2
    assert br.stable[br.values < pd.value].all() and not br.stable[br.values > pd.value].any()

    def maxima(c):
        # 4000 s = ~700 periods: the slowest transient (multiplier ~ -0.96 at 0.05 from the point)
        # has decayed by ~1e-11 (0.965^700)
        tr = simulate(p, c, (1.0, 1.0, 0.0), 4000.0)
        assert tr.status.ok
        e, t = tr.lateral_extrema_m, tr.lateral_extrema_t_s
        return e[e > 0][-8:], t[e > 0][-8:]

    below, _ = maxima(pd.value - 0.05)
    assert np.ptp(below) < 1e-6  # period 1: every maximum of y the same
    k = int(np.argmin(np.abs(br.values - (pd.value - 0.05))))
    cyc, why = cycle_at(cycle_problem(p), pd.value - 0.05, br.x0[k], br.period_s[k], br.context[1])
    assert cyc is not None, why
    assert cyc.ev.y_max == pytest.approx(below.mean(), abs=1e-6)

    above, t_above = maxima(pd.value + 0.05)
    assert abs(above[0] - above[1]) > 0.1 and np.ptp(above[::2]) < 1e-6  # period 2: two maxima alternate
    nb = switch_branch(br, pd, vmax=pd.value + 0.05)
    assert nb.status.ok, nb.message
    assert nb.period_s[0] / pd.period_s == pytest.approx(2.0, abs=1e-3)  # one step (ds = 0.05) from the point
    assert nb.values[-1] == pytest.approx(pd.value + 0.05, abs=1e-12) and nb.stable[-1]
    assert nb.lateral_max_m[-1] == pytest.approx(above.max(), abs=1e-6)
    assert nb.period_s[-1] == pytest.approx(t_above[-1] - t_above[-3], rel=1e-6)


def test_symmetric_cycles_followed_on_their_half_period_equations():
    """ContinuationOptions(symmetric=True): the cycle-pitchfork's symmetric cycles (u = 0, r = 1,
    T = 2 pi) on S phi(T/2) - x0 = 0. Their half-period map H = S dphi(T/2)/dx0 has the
    eigenvalues 1 (the phase direction), e^{-T} (radial: r' = (1 - r^2) r decays at rate 2 over
    T/2, and S undoes the half turn) and -e^{mu T/2} (u' = mu u, with S = -I): the branch goes
    through mu = 0, where -e^{mu T/2} crosses -1, and the pitchfork is located there by H's own
    test; the switch from it gives the asymmetric cycles u = +-sqrt(mu)."""
    from railhopf.continuation.floquet import symmetry_breaking_test
    from railhopf.continuation.po import HalfPeriod

    p = rh.load_preset(model="cycle-pitchfork")
    problem = cycle_problem(p)
    opts = ContinuationOptions(symmetric=True)
    br = continue_cycles(problem, vmin=-0.4, vmax=0.2, start="cycle", start_value=-0.3, x0=[1.0, 0.0, 0.0],
                         options=opts)
    assert br.status.ok, br.message
    assert br.stats["equations"] == "half-period"
    assert br.values.min() == pytest.approx(-0.4, abs=1e-12) and br.values.max() == pytest.approx(0.2, abs=1e-12)
    np.testing.assert_allclose(br.x0[:, 2], 0.0, atol=1e-10)
    np.testing.assert_allclose(br.period_s, T0, rtol=1e-9)
    assert [s.kind for s in br.special_points] == ["branch_point"]
    bp = br.branch_points[0]
    assert bp.status.ok and bp.value == pytest.approx(0.0, abs=1e-8) and bp.symmetry == "spatio-temporal"
    assert abs(bp.multiplier - 1.0) < 1e-8

    c = np.zeros(5)
    c[-1] = 1.0
    for mu in (-0.1, 0.1):
        res = HalfPeriod(problem, settings_of(opts)).solve([1.0, 0.0, 0.0, T0, mu], c, mu)
        assert res.converged, res.reason
        eta = np.sort(np.linalg.eigvals(res.disc_ev.half_map).real)
        np.testing.assert_allclose(eta, np.sort([-math.exp(mu * T0 / 2), math.exp(-T0), 1.0]), rtol=1e-8, atol=1e-12)
        # prod (eta + 1) = 2 (1 + e^{-T}) (1 - e^{mu T/2}): the sign of -mu
        assert symmetry_breaking_test(res.disc_ev.half_map) == pytest.approx(
            2 * (1 + math.exp(-T0)) * (1 - math.exp(mu * T0 / 2)), rel=1e-7)

    nb = switch_branch(br, bp)
    assert nb.status.ok, nb.message
    np.testing.assert_allclose(np.abs(nb.x0[:, 2]), np.sqrt(nb.values), atol=1e-8)


def test_symmetric_option_on_a_model_without_symmetry_says_so():
    p = rh.load_preset(model="cycle-torus").replace(beta=0.3)
    br = continue_cycles(cycle_problem(p), vmin=-0.4, vmax=0.3, start="cycle", start_value=-0.3, x0=[1.0, 0.0, 0.0],
                         options=ContinuationOptions(symmetric=True))
    assert br.status.ok and br.stats["equations"] == "full-period"
    assert "declares no symmetry: followed on the full-period equations" in br.message
    assert [s.kind for s in br.special_points] == ["neimark_sacker"]
