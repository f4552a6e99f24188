"""Continuation of the survey2012 hunting cycles against independent references: the linear
critical speed, scipy brute-force simulation of the plain-Python model, and our own two starts."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import railhopf as rh
from railhopf import linear
from railhopf.continuation import (
    ContinuationOptions,
    continue_hunting,
    cycle_problem,
    stability_map,
)

from helpers import rhs_python, survey

VMIN, VMAX = 100 / 3.6, 260 / 3.6


@pytest.fixture(scope="module")
def branch():
    return continue_hunting(survey(), vmin=VMIN, vmax=VMAX)


def brute_force_cycle(params, speed, y0=0.012, t_end=4.0):
    """Simulate the plain-Python model with scipy DOP853 (rtol 1e-11) from a flange-touching
    disturbance and measure the settled cycle: max|y| at the extrema (events yd = 0) and the
    period between the last two maxima."""
    ev = lambda t, x: x[1]  # noqa: E731
    sol = solve_ivp(lambda t, x: rhs_python(params, speed, x), (0, t_end), [y0, 0, 0, 0], method="DOP853",
                    rtol=1e-11, atol=1e-13, events=ev)
    te, ye = sol.t_events[0], sol.y_events[0]
    maxima = [(t, y[0]) for t, y in zip(te, ye) if y[0] > 0]
    (t1, _), (t2, y2) = maxima[-2], maxima[-1]
    mins = [abs(y[0]) for y in ye[-4:] if y[0] < 0]
    return max(y2, max(mins)), t2 - t1


def test_hopf_point_is_the_linear_critical_speed(branch):
    vc = linear.critical_speed(survey(), vmin=VMIN, vmax=VMAX)
    assert branch.hopf.value == pytest.approx(vc.critical_speed_ms, abs=1e-8)  # both Brent, xtol <= 1e-9
    assert branch.hopf.frequency_hz == pytest.approx(vc.frequency_hz, rel=1e-9)
    assert branch.hopf.value * 3.6 == pytest.approx(160.0, abs=1e-3)  # the survey's calibration


def test_branch_starts_at_hopf_subcritical_with_fold_below(branch):
    assert branch.status.ok, branch.message
    assert branch.hopf_type == "subcritical"
    assert branch.hopf.first_cycle_stable is False
    # the first cycle has amplitude 0.05 delta; the subcritical branch leaves the Hopf point
    # linearly (the v|v| damper term), so its speed is within ~0.5 km/h of 160 km/h
    assert branch.values[0] < branch.hopf.value
    assert branch.speed_kmh[0] == pytest.approx(160.0, abs=0.5)
    assert branch.max_abs_lateral_m[0] == pytest.approx(0.05 * 0.0091, rel=1e-6)
    # the branch reaches the requested end exactly
    assert branch.speed_kmh[-1] == pytest.approx(260.0, abs=1e-6)
    folds = branch.folds
    assert len(folds) == 1 and folds[0].status.ok
    assert folds[0].speed_kmh < 160.0
    assert branch.nonlinear_critical_speed_kmh == pytest.approx(folds[0].speed_kmh, abs=1e-9)
    # the small cycles are unstable, the large ones beyond the fold stable
    k = int(np.argmin(branch.values))
    assert not branch.stable[:k].any() and branch.stable[k + 1:].all()
    # the fold's multiplier crossing +1 is not mistaken for a branch point (the wheelset is
    # symmetric, so branch points are looked for), nor is anything else found
    assert {s.kind for s in branch.special_points} == {"fold", "grazing"}


def test_grazing_located_where_max_y_crosses_delta(branch):
    gz = branch.grazing
    assert len(gz) == 1 and gz[0].status.ok
    assert gz[0].max_abs_lateral_m == pytest.approx(0.0091, abs=1e-10)  # Illinois on max|y| - delta
    # consistent with the neighbours on the branch: max|y| < delta before, > delta after
    k = gz[0].index
    assert branch.max_abs_lateral_m[k] < 0.0091 < branch.max_abs_lateral_m[k + 1]


def test_floquet_trivial_multiplier(branch):
    # the issue asks for ~1e-8; the flows run at rtol 1e-10 over ~90 steps with 6 switches, so
    # the monodromy is good to a few 1e-9 (measured 3e-9): 1e-7 leaves a margin for other CPUs
    assert branch.trivial_error.max() < 1e-7, branch.trivial_error.max()
    # the branch's stability agrees with the moduli of the nontrivial multipliers
    mods = np.abs(branch.floquet_multipliers[:, 1:])
    np.testing.assert_array_equal(branch.stable, mods.max(axis=1) < 1)


@pytest.mark.slow
def test_stable_cycles_match_brute_force_simulation(branch):
    params = survey()
    for kmh in (180.0, 240.0):
        amp_bf, period_bf = brute_force_cycle(params, kmh / 3.6)
        amps = branch.interpolate_amplitude(kmh / 3.6, stable_only=True)
        assert amps.size == 1
        # the cycle exactly at this speed: continue in V to it (the branch point nearest)
        k = int(np.argmin(np.abs(branch.speed_kmh - kmh) + 1e9 * (~branch.stable)))
        from railhopf.continuation import cycle_at

        pt, why = cycle_at(cycle_problem(params), kmh / 3.6, branch.x0[k], branch.period_s[k], ContinuationOptions())
        assert pt is not None, why
        assert pt.floquet.stable
        # issue: max|y| within 0.5 %, period within 0.1 %. After 4 s (~20 periods, nontrivial
        # multipliers <= 0.4) the transient has decayed far below that.
        assert pt.max_abs_y() == pytest.approx(amp_bf, rel=5e-3)
        assert pt.period() == pytest.approx(period_bf, rel=1e-3)
        # and the branch's linear interpolation between its cycles is close to it as well
        assert amps[0] == pytest.approx(pt.max_abs_y(), rel=5e-3)


def test_fold_consistent_with_down_sweep_hysteresis(branch):
    """Below the fold every disturbance dies out; just above it the flange-touching cycle survives."""
    params = survey()
    vf = branch.folds[0].value
    amp_above, _ = brute_force_cycle(params, vf + 0.3 / 3.6, y0=branch.folds[0].max_abs_lateral_m * 1.05, t_end=3.0)
    assert amp_above > 0.0091
    # 2 km/h below the fold the flange-touching start decays, slowly (the ghost of the fold):
    # max|y| over each second keeps falling and is below delta / 2 after 6 s
    sol = solve_ivp(lambda t, x: rhs_python(params, vf - 2.0 / 3.6, x), (0, 6.0),
                    [branch.folds[0].max_abs_lateral_m * 1.05, 0, 0, 0], method="DOP853", rtol=1e-10, atol=1e-13)
    per_second = [np.abs(sol.y[0][(sol.t > t - 1) & (sol.t <= t)]).max() for t in range(1, 7)]
    assert np.all(np.diff(per_second) < 0)
    assert per_second[-1] < 0.5 * 0.0091


def test_start_from_simulation_lands_on_the_same_branch(branch):
    br2 = continue_hunting(survey(), vmin=VMIN, vmax=VMAX, start="simulation", start_value=200 / 3.6)
    assert br2.status.ok, br2.message
    assert br2.start == "simulation"
    # same fold and grazing, located independently on the two runs
    assert len(br2.folds) == 1 and len(br2.grazing) == 1
    # grazing is located on max|y| - delta (no derivative involved): to the Newton tolerance
    assert br2.grazing[0].value == pytest.approx(branch.grazing[0].value, rel=1e-9)
    # the fold is located on the tangent (dV/ds = 0), from different bracketing cycles in the two
    # runs; the Illinois iteration stops at an arclength bracket of 1e-10: 1e-9 relative
    assert br2.folds[0].value == pytest.approx(branch.folds[0].value, rel=1e-9)
    # the simulated cycle at 200 km/h lies on the Hopf-started branch (interpolation between
    # branch cycles spaced up to ~15 km/h apart: 0.5 %)
    k = int(np.argmin(np.abs(br2.speed_kmh - 200.0)))
    assert br2.speed_kmh[k] == pytest.approx(200.0, abs=1e-9)
    assert branch.interpolate_amplitude(200 / 3.6, stable_only=True)[0] == pytest.approx(br2.max_abs_lateral_m[k], rel=5e-3)
    # going down it followed the branch back to the Hopf point
    assert br2.hopf_type == "subcritical"
    assert br2.max_abs_lateral_m[0] < 0.1 * 0.0091


def test_continuation_in_kx_starts_at_the_calibrated_hopf_value():
    """At the speed where survey2012 is critical, the Hopf point in Kx is survey2012's Kx
    (found by ``linear.calibrate``, an independent Brent search on the critical speed)."""
    params = survey()
    speed = linear.critical_speed(params).critical_speed_ms
    cal = linear.calibrate(params, "Kx", speed)
    br = continue_hunting(params, vmin=0.6e6, vmax=1.5e6, param="Kx", speed=speed)
    assert br.hopf.status.ok
    assert br.hopf.value == pytest.approx(cal.value, rel=1e-7)
    assert br.status.ok, br.message
    assert br.values.size > 5 and br.trivial_error.max() < 1e-7
    # at fixed speed the cycles exist up to a fold in Kx above the Hopf value (subcritical)
    assert br.hopf_type == "subcritical"
    assert len(br.folds) == 1 and br.folds[0].value > cal.value


def test_stability_map_hopf_curve_matches_linear_critical_speed():
    params = survey()
    vals = np.array([0.8e6, 1.2e6])
    m = stability_map(params, "Kx", vals, vmin=50 / 3.6, vmax=300 / 3.6)
    assert m.status.ok
    for v, vc in zip(vals, m.hopf_speed_ms):
        ref = linear.critical_speed(params.replace(Kx=float(v)), vmin=50 / 3.6, vmax=300 / 3.6)
        assert vc == pytest.approx(ref.critical_speed_ms, abs=1e-7)
    # subcritical everywhere here: a bistable band between the two curves
    assert np.all(m.nonlinear_critical_speed_ms < m.hopf_speed_ms)
    assert m.region(0, 0.5 * (m.nonlinear_critical_speed_ms[0] + m.hopf_speed_ms[0])) == "bistable"
    assert m.region(0, 0.9 * m.nonlinear_critical_speed_ms[0]) == "stable"
    assert m.region(0, 1.01 * m.hopf_speed_ms[0]) == "hunting"


def test_bad_input_raises_with_the_argument_named():
    with pytest.raises(rh.errors.ParameterError, match="param='Kxx'.*Kx"):
        cycle_problem(survey(), "Kxx", speed=40.0)
    with pytest.raises(ValueError, match="vmin"):
        continue_hunting(survey(), vmin=60.0, vmax=50.0)
    with pytest.raises(ValueError, match="start_value"):
        continue_hunting(survey(), vmin=30.0, vmax=60.0, start="simulation", start_value=80.0)


def test_no_saltation_needed_monodromy_equals_finite_differences(branch, standin_flow):
    """The vector field is continuous at |y| = delta and psid = 0 (only its Jacobian jumps), so
    the monodromy matrix is the plain solution of the variational equations, integrated piece by
    piece: it must equal central finite differences of the flow map, and give the trivial
    multiplier 1. Uses the scipy stand-in (events at the switching surfaces, DOP853) as an
    integrator independent of the compiled one."""
    from railhopf.continuation import cycle_at, floquet_multipliers

    pr = cycle_problem(survey())
    k = int(np.argmin(np.abs(branch.speed_kmh - 200.0)))
    # the cycle at exactly 200 km/h (not whichever branch cycle is nearest: the stand-in's
    # restart at the y-extremum event that a +-h perturbation of yd0 moves to t = 0+ or leaves
    # out costs some cycles (measured: the one at 201.33 km/h) 7e-5 of |Phi| in the finite
    # differences of that column, independently of the monodromy under test)
    pt, why = cycle_at(pr, 200 / 3.6, branch.x0[k], branch.period_s[k], ContinuationOptions())
    assert pt is not None, why
    x0, T, V = pt.z[:4], pt.z[4], pt.z[5]
    out = standin_flow(pr.model, x0, T, V, pr.p, 1e-11, 1e-13, 1e-4, T / 8, 10**6, True, True)
    assert out[9] >= 4  # the cycle crosses y = +-delta and psid = 0 (out[9]: n_switch)
    Phi = out[2]
    fd = np.empty((4, 4))
    for j in range(4):
        h = 1e-5 * pr.x_scale[j]
        e = np.zeros(4)
        e[j] = h
        xp = standin_flow(pr.model, x0 + e, T, V, pr.p, 1e-12, 1e-14, 1e-4, T / 8, 10**6, True, False)[1]
        xm = standin_flow(pr.model, x0 - e, T, V, pr.p, 1e-12, 1e-14, 1e-4, T / 8, 10**6, True, False)[1]
        fd[:, j] = (xp - xm) / (2 * h)
    # central differences: truncation ~h^2 |phi'''| ~ 1e-10, plus the flows' error (rtol 1e-12, and
    # event times) over 2h ~ 1e-7 of |Phi|: measured 1.4e-8 (with h = 1e-6 the error term
    # dominates and varies from cycle to cycle, 1e-7..7e-5)
    np.testing.assert_allclose(Phi, fd, atol=1e-6 * np.abs(Phi).max())
    assert floquet_multipliers(Phi).trivial_error < 1e-8


def test_a_problem_carries_its_own_flow(branch, standin_flow):
    """CycleProblem.flow: a problem's shooting flows go through its own kernel, and a problem
    without one keeps the compiled engine's (no process-wide state). The two integrators give
    the same end state of a branch cycle to their tolerances (rtol 1e-10)."""
    from railhopf.continuation.shooting import IntegratorSettings, evaluate

    calls = []

    def counted(*args):
        calls.append(args[2])
        return standin_flow(*args)

    pr = cycle_problem(survey())
    k = int(np.argmin(np.abs(branch.speed_kmh - 200.0)))
    z = np.concatenate([branch.x0[k], [branch.period_s[k], branch.values[k]]])
    st = IntegratorSettings()
    own = evaluate(pr.with_flow(counted), z, st, jacobian=False)
    compiled = evaluate(pr, z, st, jacobian=False)
    assert own.ok and compiled.ok
    assert calls == [z[4]]  # one flow over the period, by the problem's kernel only
    assert np.abs((own.xT - compiled.xT) / pr.x_scale).max() < 1e-6


def test_simulation_start_below_the_fold_is_not_found_with_the_reason(branch):
    """Below the fold no cycle exists: the simulation decays, and the result says so (status,
    message) instead of returning a branch."""
    br = continue_hunting(survey(), vmin=VMIN, vmax=VMAX, start="simulation", start_value=140 / 3.6)
    assert br.status is rh.results.Status.NOT_FOUND
    assert "decayed" in br.message
    assert br.values.size == 0 and np.isnan(br.nonlinear_critical_speed_kmh)
    assert br.hopf.status.ok  # the equilibrium analysis is still reported


def test_equilibrium_branch_matches_the_linear_analysis():
    """The equilibrium branch's eigenvalues (continuation's own Jacobian at x = 0) are those of
    railhopf.linear.eigen, and its stability changes at the Hopf point."""
    from railhopf.continuation import equilibrium_branch

    params = survey()
    speeds = np.linspace(120, 200, 9) / 3.6
    eq = equilibrium_branch(cycle_problem(params), speeds)
    ref = linear.eigen(params, speeds)
    for a, b in zip(eq.eigenvalues, ref.eigenvalues):
        np.testing.assert_allclose(np.sort_complex(a), np.sort_complex(b), rtol=1e-10, atol=1e-9)
    np.testing.assert_array_equal(eq.stable, speeds < eq.hopf.value)


def test_random_parameter_sets_give_a_branch_or_a_reason():
    """Around survey2012 (every value scaled by 0.5..2): each run returns a status with its
    reason (never an exception), its Hopf point is the linear critical speed, and a subcritical
    branch's lowest speed lies below the Hopf point."""
    from helpers import random_params

    rng = np.random.default_rng(3)
    for _ in range(4):
        p = random_params(rng)
        br = continue_hunting(p, vmin=20 / 3.6, vmax=400 / 3.6)
        assert br.status.ok, br.message
        assert br.message
        vc = linear.critical_speed(p, vmin=20 / 3.6, vmax=400 / 3.6)
        assert br.hopf.value == pytest.approx(vc.critical_speed_ms, abs=1e-7)
        if br.hopf_type == "subcritical":
            assert br.nonlinear_critical_speed_ms < br.hopf.value
        # single shooting stays accurate on these branches (multipliers capped at 1e4)
        assert br.trivial_error.max() < 1e-5


def test_a_stiff_flange_stop_says_where_and_what_was_not_tried():
    """With Kr = 1e10 N/m the branch turns at the flange within ~1e-9 m of amplitude, below what
    the integrator resolves (docs/continuation.md): without the bridge from the far side the run
    stops there, and the message names the place and the remedies. The cycles below grazing do
    not touch the flange, so the place is the grazing point of any Kr: 156.531057 km/h,
    max|y| = delta (Kr = 1e7 branch above)."""
    import re

    br = continue_hunting(survey().replace(Kr=1e10), vmin=60 / 3.6, vmax=300 / 3.6,
                          options=ContinuationOptions(bridge_grazing=False))
    assert br.status is rh.results.Status.STEP_TOO_SMALL
    m = re.search(r"at ([0-9.]+) km/h \(max\|y\| = ([0-9.e-]+)", br.message)
    assert m, br.message
    # printed with 7 significant digits (km/h) and 6 (m): their last digit
    assert float(m.group(1)) == pytest.approx(156.531057, abs=1e-4)
    assert float(m.group(2)) == pytest.approx(0.0091, abs=1e-6)
    assert "grazing" in br.message and "not tried" in br.message and "rtol" in br.message
    assert br.values.size > 3  # the branch computed so far is returned


@pytest.mark.slow
def test_stiff_flange_kr_1e8_branch_completes_to_300_kmh(branch):
    """Kr = 1e8 N/m (7x survey2012's): the branch from the Hopf point reaches 300 km/h (it used
    to stop at 159.8 km/h with step_too_small), with grazing and the fold located. Independent
    checks: below grazing the cycles do not touch the flange, so the grazing point is survey2012's
    for any Kr; a stiffer flange turns the branch closer to grazing, so the fold lies between
    survey2012's fold and the grazing point."""
    from railhopf.continuation import ContinuationOptions

    br = continue_hunting(survey().replace(Kr=1e8), vmin=60 / 3.6, vmax=300 / 3.6,
                          options=ContinuationOptions(rtol=1e-12, atol=1e-14))
    assert br.status.ok, br.message
    assert br.speed_kmh[-1] == pytest.approx(300.0, abs=1e-6)
    assert len(br.grazing) == 1 and br.grazing[0].status.ok
    assert len(br.folds) == 1 and br.folds[0].status.ok
    # grazing located on max|y| - delta to the Newton tolerance on both branches: 1e-9 relative
    assert br.grazing[0].value == pytest.approx(branch.grazing[0].value, rel=1e-9)
    assert branch.folds[0].value < br.folds[0].value < br.grazing[0].value
    assert br.trivial_error.max() < 1e-6  # the brief's bound for stiff contacts (measured 1.7e-9)
    assert br.stats["shooting"] == "single"


def test_stiff_flange_kr_1e9_symmetry_breaking_pitchfork_and_the_asymmetric_cycles(branch):
    """Kr = 1e9 N/m: the branch completes to 300 km/h (the integrator now resolves flange touches
    of a few 1e-5 s), and its flange-contact cycles lose their symmetry y(t + T/2) = -y(t) in a
    pitchfork of cycles just above the fold and regain it near 160 km/h: a real multiplier crosses
    +1 twice while the speed increases (no fold). Independent check: a brute-force simulation at
    159.5 km/h settles on an asymmetric cycle (max y != -min y), the one on the switched branch."""
    from railhopf.continuation import switch_branch
    from railhopf.simulation import steady_state

    p = survey().replace(Kr=1e9)
    br = continue_hunting(p, vmin=60 / 3.6, vmax=300 / 3.6)
    assert br.status.ok, br.message
    assert br.speed_kmh[-1] == pytest.approx(300.0, abs=1e-6)
    assert len(br.grazing) == 1 and len(br.folds) == 1
    assert br.grazing[0].value == pytest.approx(branch.grazing[0].value, rel=1e-9)  # Kr-independent
    assert br.trivial_error.max() < 1e-6
    bps = br.branch_points
    assert len(bps) == 2 and all(s.status.ok and s.symmetry == "spatio-temporal" for s in bps)
    assert 156.54 < bps[0].speed_kmh < 156.57 and 160.0 < bps[1].speed_kmh < 160.1
    # both are pitchforks of the half-period map: a multiplier exactly at +1, no fold between. It
    # is reported as nu^2 of the located cycle's half-period map (measured 6e-11, 4e-10; from the
    # full monodromy it was 2.2e-7 off)
    assert all(abs(s.multiplier - 1.0) < 1e-8 for s in bps)

    nb = switch_branch(br, bps[1], vmin=150 / 3.6, vmax=165 / 3.6)
    assert nb.status.ok and nb.stats["end"] == "symmetric", nb.message
    # the asymmetric cycles connect the two branch points
    assert nb.speed_kmh.min() == pytest.approx(bps[0].speed_kmh, abs=0.01)
    asym = nb.lateral_max_m + nb.lateral_min_m
    assert np.all(np.abs(asym[1:-1]) > 1e-7)

    ss = steady_state(p, rh.kmh_to_ms(159.5), (2 * 0.0091, 0, 0, 0), 30.0)
    assert ss.status.ok and ss.lateral_max_m + ss.lateral_min_m > 5e-5  # asymmetric
    # the stable asymmetric cycles at 159.5 km/h on the branch (interpolated linearly between
    # neighbours ~0.5 km/h apart: ~1e-6 m) equal the simulated one
    mirror = nb.lateral_max_m + nb.lateral_min_m > 0  # the half that leans like the simulated cycle
    v, ymax, ymin = nb.speed_kmh, np.where(mirror, nb.lateral_max_m, -nb.lateral_min_m), np.where(mirror, nb.lateral_min_m, -nb.lateral_max_m)
    k = [j for j in range(v.size - 1) if (v[j] - 159.5) * (v[j + 1] - 159.5) <= 0 and nb.stable[j]]
    assert k, "no stable asymmetric cycle at 159.5 km/h on the branch"
    j = k[0]
    s = (159.5 - v[j]) / (v[j + 1] - v[j])
    assert ymax[j] + s * (ymax[j + 1] - ymax[j]) == pytest.approx(ss.lateral_max_m, abs=2e-6)
    assert ymin[j] + s * (ymin[j + 1] - ymin[j]) == pytest.approx(ss.lateral_min_m, abs=2e-6)


def test_half_period_equations_give_the_same_branch_and_the_pitchforks_a_long_step_skips(branch):
    """ContinuationOptions(symmetric=True) follows the symmetric cycles on their half-period
    equations (a second discretisation of the same cycles): survey2012's fold and grazing point
    equal the full-period branch's to 1e-9. With Kr = 1e9 it finds the two pitchforks of the
    full-period branch at the same speeds, and two more, 194.9 and 198.6 km/h, between which the
    symmetric cycle is unstable (a real multiplier 1.18 at 197.6 km/h): the full-period run steps
    from 189 to 203 km/h over both (an even number of sign changes). Independent check: brute
    force settles on an asymmetric cycle at 196.7 km/h (y_max + y_min = -6.1e-6 m after 30 s) and a
    symmetric one at 190 km/h."""
    from railhopf.simulation import steady_state

    sym = ContinuationOptions(symmetric=True)
    half = continue_hunting(survey(), vmin=VMIN, vmax=VMAX, options=sym)
    assert half.status.ok and half.stats["equations"] == "half-period", half.message
    assert {s.kind for s in half.special_points} == {"fold", "grazing"}
    assert half.folds[0].value == pytest.approx(branch.folds[0].value, rel=1e-9)
    assert half.grazing[0].value == pytest.approx(branch.grazing[0].value, rel=1e-9)
    # the monodromy is H^2 at the last iterate, whose exact update (< newton_tol) is not applied:
    # the trivial multiplier is off by up to 2.4e-8 (full-period branch: 1.5e-9)
    assert half.trivial_error.max() < 1e-7

    p = survey().replace(Kr=1e9)
    full = continue_hunting(p, vmin=60 / 3.6, vmax=300 / 3.6)
    br = continue_hunting(p, vmin=60 / 3.6, vmax=300 / 3.6, options=sym)
    assert br.status.ok and br.speed_kmh[-1] == pytest.approx(300.0, abs=1e-6), br.message
    assert br.folds[0].value == pytest.approx(full.folds[0].value, rel=1e-9)
    bps = br.branch_points
    assert len(bps) == 4 and len(full.branch_points) == 2
    assert all(s.status.ok and s.symmetry == "spatio-temporal" for s in bps)
    # the multiplier through +1 as nu^2 of the half-period map's eigenvalue at -1 (measured
    # within 1e-9 of 1; the full monodromy's multiplier nearest +1 there was off by 2.2e-7)
    assert all(abs(s.multiplier - 1.0) < 1e-8 for s in bps)
    for a, b in zip(bps[:2], full.branch_points):
        assert a.value == pytest.approx(b.value, rel=1e-8)
    assert 194.0 < bps[2].speed_kmh < 196.7 < bps[3].speed_kmh < 199.0
    inside = (br.speed_kmh > bps[2].speed_kmh) & (br.speed_kmh < bps[3].speed_kmh)
    assert inside.any() and np.all(br.floquet_multipliers[inside, 1].real > 1.0)
    for v_kmh, leans in ((196.7, True), (190.0, False)):
        ss = steady_state(p, rh.kmh_to_ms(v_kmh), (2 * 0.0091, 0, 0, 0), 30.0)
        assert ss.status.ok
        assert (abs(ss.lateral_max_m + ss.lateral_min_m) > 3e-6) is leans, (v_kmh, ss.lateral_max_m, ss.lateral_min_m)


def test_full_period_view_of_a_symmetric_cycle_equals_the_full_flow(branch):
    """The half-period corrector's full-period evaluation (monodromy H^2, d x(T)/dV and the
    extremes by the symmetry) against one variational flow over the whole period, on a
    flange-contact cycle of the branch (the flange's tracked extremes count there)."""
    from railhopf.continuation.halfperiod import full_period_eval, half_eval
    from railhopf.continuation.palc import settings_of
    from railhopf.continuation.shooting import evaluate

    problem, options = branch.context
    settings = settings_of(options)
    k = int(np.argmax(branch.max_abs_lateral_m))
    z = np.concatenate([branch.x0[k], [branch.period_s[k], branch.values[k]]])
    assert branch.max_abs_lateral_m[k] > 0.0091
    ev = evaluate(problem, z, settings, jacobian=True)
    half = full_period_eval(problem, z, half_eval(problem, z, settings, True))
    assert half.ok and ev.ok
    # both integrate the variational equations to the state's tolerance (rtol 1e-10)
    np.testing.assert_allclose(half.monodromy, ev.monodromy, atol=1e-8 * np.abs(ev.monodromy).max())
    np.testing.assert_allclose(half.jacobian, ev.jacobian, atol=1e-8 * np.abs(ev.jacobian).max())
    assert np.abs((half.xT - ev.xT) / problem.x_scale).max() < 1e-8  # measured 4e-10 m/s on yd
    # the extremes of the second half are the first half's mirror images to the cycle's own
    # symmetry (measured 1.9e-12 m of 22 mm)
    assert half.y_max == pytest.approx(ev.y_max, rel=1e-9) and half.y_min == pytest.approx(ev.y_min, rel=1e-9)
    np.testing.assert_allclose(half.tail, ev.tail, rtol=1e-9)


def test_stiff_flange_kr_1e10_bridged_across_grazing_to_300_kmh(branch):
    """Kr = 1e10 N/m: the branch from the Hopf point stops at the grazing point (its turn there
    lies within the integrator's projection window); the continuation bridges it from a cycle
    simulated on the flange-contact branch and completes to 300 km/h. Independent values: the
    grazing cycle does not touch the flange, so its speed is that of the default Kr; a
    brute-force simulation at 250 km/h settles on the branch's stable cycle there."""
    from railhopf.simulation import steady_state

    p = survey().replace(Kr=1e10)
    br = continue_hunting(p, vmin=60 / 3.6, vmax=300 / 3.6)
    assert br.status.ok, br.message
    assert "bridged the grazing point" in br.message
    assert br.speed_kmh[-1] == pytest.approx(300.0, abs=1e-6)
    assert len(br.grazing) == 1 and br.grazing[0].status.ok
    assert br.grazing[0].value == pytest.approx(branch.grazing[0].value, rel=1e-9)
    # the fold lies in the gap between the two sides, which starts at grazing (Kr = 1e9 puts the
    # fold 1e-9 relative from grazing). The flows there are erratic (above), so where in the gap
    # the corrector lands depends on the CPU's floating point: bracketed with its lower end at
    # grazing (gap 1.2e-7 relative) on one machine, located 7.7e-9 relative below grazing in a
    # 1.3e-8 interval on an AVX-512 one; either way within the widest gap measured
    (fold,) = br.folds
    lo, hi = fold.interval
    g = br.grazing[0].value
    assert fold.value == pytest.approx(g, rel=1.2e-7) and lo <= g * (1 + 1e-9) and 0 < hi - lo < 1e-4 / 3.6
    assert br.nonlinear_critical_speed_kmh == pytest.approx(br.grazing[0].speed_kmh, rel=1e-7)
    # the trivial multiplier is exactly 1 on a periodic orbit; the brief's bound for stiff
    # contacts (measured 1.0e-7: rtol 1e-10 amplified by multipliers up to ~20). It was 1.2e-3 on
    # a cycle near the second grazing at 296.00 km/h, accepted by the corrector at a false noise
    # floor, 2e-6 ... 7e-6 on cycles within the Newton tolerance of the orbit, and 5e-6 on one
    # whose flow stepped across the exit of a 1.8e-9 m flange touch
    assert br.trivial_error.max() < 1e-6
    # (from y = 2 delta a 1e10 N/m flange throws the wheelset off: start inside the clearance)
    ss = steady_state(p, rh.kmh_to_ms(250.0), (0.006, 0, 0, 0), 20.0)
    assert ss.status.ok
    (amp,) = br.interpolate_amplitude(rh.kmh_to_ms(250.0), stable_only=True)
    assert amp == pytest.approx(max(ss.lateral_max_m, -ss.lateral_min_m), abs=2e-6)


def test_progress_reports_every_accepted_cycle(branch):
    """The progress callback sees each cycle as it is accepted: numbered 1, 2, ... and at the
    parameter values and amplitudes the branch then returns."""
    calls = []
    br = continue_hunting(survey(), vmin=VMIN, vmax=VMAX, progress=lambda n, lam, a: calls.append((n, lam, a)))
    assert [c[0] for c in calls] == list(range(1, len(calls) + 1))
    reported = {round(c[1], 12): c[2] for c in calls}
    amp = np.maximum(np.abs(br.lateral_max_m), np.abs(br.lateral_min_m))
    inner = list(zip(br.values[1:-1], amp[1:-1]))  # the branch's first cycle is the start, not a step
    assert len(inner) >= 10
    for v, a in inner:
        assert reported[round(float(v), 12)] == pytest.approx(a, rel=1e-12)
    np.testing.assert_array_equal(br.values, branch.values)


def test_max_folds_stops_just_past_the_fold(branch):
    """max_folds=1: the run from the Hopf point ends right after the branch turns, and the fold
    it located is the full branch's (the branch up to there is the same computation)."""
    br = continue_hunting(survey(), vmin=VMIN, vmax=VMAX, options=ContinuationOptions(max_folds=1))
    assert br.status.ok and br.stats["end"] == "fold_limit", br.message
    assert "stopped just past the fold" in br.message
    (fold,) = br.folds
    assert fold.value == pytest.approx(branch.folds[0].value, rel=1e-9)
    assert br.values.size < branch.values.size
    # the fold lies between the last two cycles: the run stopped at the first turn
    assert fold.index == br.values.size - 2


@pytest.mark.parametrize("field,value", [("max_folds", 0), ("max_folds", 1.5), ("quasi_newton_restarts", -1),
                                         ("bridge_grazing", "yes"), ("trivial_tol", 0.0),
                                         ("symmetric", "yes"), ("symmetric", 1)])
def test_new_options_reject_bad_values_by_name(field, value):
    with pytest.raises(rh.errors.ParameterError, match=field):
        ContinuationOptions(**{field: value})


def test_ramp_start_carries_the_hunting_cycle_down():
    """start='simulation' with ramp_from: the hunting simulated at 200 km/h and carried to
    160 km/h by a 10 km/h/s ramp gives the stable cycle there, the same orbit (to Newton's
    tolerance) as the simulation started at 160 km/h from the flange-touching disturbance; below
    the fold (150 km/h) the carried motion dies out, a status with the reason, not a cycle."""
    from railhopf.continuation import ContinuationOptions, cycle_from_simulation, cycle_problem

    p = survey()
    br = continue_hunting(p, vmin=158 / 3.6, vmax=170 / 3.6, start="simulation", start_value=160 / 3.6,
                          ramp_from=200 / 3.6, ramp_rate=10 / 3.6)
    assert br.status.ok and "carried from 200 km/h (55.5556 m/s) to 160 km/h (44.4444 m/s)" in br.message
    assert br.provenance.options["ramp_from"] == pytest.approx(200 / 3.6)
    k = int(np.argmin(np.abs(br.speed_kmh - 160.0)))
    assert br.speed_kmh[k] == pytest.approx(160.0, abs=1e-9) and br.stable[k]
    pt, why = cycle_from_simulation(cycle_problem(p), 160 / 3.6, ContinuationOptions())
    assert pt is not None, why
    assert br.lateral_max_m[k] == pytest.approx(pt.ev.y_max, abs=1e-9)
    assert br.lateral_min_m[k] == pytest.approx(pt.ev.y_min, abs=1e-9)
    below = continue_hunting(p, vmin=140 / 3.6, vmax=170 / 3.6, start="simulation", start_value=150 / 3.6,
                             ramp_from=200 / 3.6, ramp_rate=10 / 3.6)
    assert below.status is rh.Status.NOT_FOUND
    assert "after the ramp from 200 km/h (55.5556 m/s): the simulation decayed to the equilibrium" in below.message


@pytest.mark.parametrize("kw, match", [
    (dict(start="hopf"), "only with start='simulation'"),
    (dict(ramp_rate=0.0), "ramp_rate=0.0"),
    (dict(ramp_rate=float("nan")), "ramp_rate=nan"),
    (dict(ramp_from=-1.0), "ramp_from=-1.0"),
    (dict(ramp_from=160 / 3.6), "other than start_value"),
    (dict(ramp_rate=1e-4), "allowed: up to 3600 s"),
])
def test_ramp_start_refuses_bad_input(kw, match):
    args = dict(vmin=158 / 3.6, vmax=170 / 3.6, start="simulation", start_value=160 / 3.6, ramp_from=200 / 3.6,
                ramp_rate=10 / 3.6)
    args.update(kw)
    with pytest.raises(rh.ParameterError, match=match):
        continue_hunting(survey(), **args)


def test_soft_flange_kr_1e6_has_no_hunting_cycle_to_reach_300_kmh():
    """Kr = 1e6 N/m: the soft flange lets the stable cycles grow past the model's limit |y| = 0.1 m
    (beyond which a simulation reports divergence: derailment) near 185 km/h, where the branch
    stops and says so; the cycles beyond (a second fold near 195.6 km/h at ~150 mm) are not
    motion the model describes. Independent checks by brute force: a simulation from the last
    cycle on the branch stays on it (stable, within the limit), and at 200, 250 and 300 km/h no
    bounded motion exists: every run from 0.1 mm up to twice the flange clearance derails within
    3 s, where at Kr = 1e7 the same run at 250 km/h settles on that branch's 29.6 mm cycle."""
    from railhopf.simulation import simulate

    p = survey().replace(Kr=1e6)
    br = continue_hunting(p, vmin=60 / 3.6, vmax=300 / 3.6)
    assert br.status.ok and "limit on y (|y| = 0.1 m)" in br.message, br.message
    assert [round(f.speed_kmh, 4) for f in br.folds] == [156.5236]
    assert br.max_abs_lateral_m.max() <= 0.1 < br.max_abs_lateral_m.max() + 0.01  # the last cycle is one step short of it
    assert 184.0 < br.speed_kmh[-1] < 186.0 and br.stable[-1]
    assert br.trivial_error.max() < 1e-6
    tr = simulate(p, float(br.values[-1]), br.x0[-1], 5.0)
    assert tr.status.ok
    assert np.abs(tr.states[tr.t_s > 4.0, 0]).max() == pytest.approx(br.max_abs_lateral_m[-1], rel=1e-4)
    delta = p.model.grazing_level(p)
    for v_kmh in (200.0, 250.0, 300.0):
        for y0 in (1e-4, 5e-3, delta, 2 * delta):
            tr = simulate(p, v_kmh / 3.6, p.model.lateral_state(y0), 30.0)
            assert tr.status.code == "diverged" and tr.t_end_s < 3.0, (v_kmh, y0, tr.status, tr.t_end_s)
    tr = simulate(survey().replace(Kr=1e7), 250 / 3.6, p.model.lateral_state(2 * delta), 30.0)
    assert tr.status.ok
    tail = tr.t_s > 25.0
    assert np.abs(tr.states[tail, 0]).max() == pytest.approx(29.563e-3, rel=1e-3)
