"""The Cooperrider bogie and car through the engines: linear critical speed against the onset of
growth in simulation, the curve's quasi-static equilibrium, the CLI's vehicle options."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from railhopf.cli import app
from railhopf.linear import critical_speed
from railhopf.models import get_model
from railhopf.models.params import load_preset
from railhopf.simulation import IntegratorOptions, simulate


@pytest.fixture(scope="module")
def bogie():
    m = get_model("cooperrider-bogie")
    return m, load_preset("dytsi", model=m)


def _growth_rate(traj, t_from: float) -> float:
    """Slope of log |extrema of y| against time after t_from [1/s] (the hunting mode's real part)."""
    t, v = traj.lateral_extrema_t_s, np.abs(traj.lateral_extrema_m)
    sel = t > t_from
    return float(np.polyfit(t[sel], np.log(v[sel]), 1)[0])


def test_linear_critical_speed_brackets_the_onset_of_growth(bogie):
    """Below Vc by 0.5 m/s a small disturbance decays, above it grows, at the rate Re(lambda) of
    the critical eigenvalue there (to 25 %: the second hunting mode, of the other axle, is close
    in frequency and still beats in the envelope of y)."""
    from railhopf.linear import linear_matrix

    m, p = bogie
    r = critical_speed(p, vmin=80, vmax=140)
    # 109.178 m/s on the splined table (108.96 on the PCHIP one: the speed moves with the
    # interpolant's slopes at y = 0, see the car's test against DYTSI below)
    assert r.status.ok and r.critical_speed_ms == pytest.approx(109.18, abs=0.01)
    opts = IntegratorOptions(rtol=1e-8, atol=1e-12)
    for dv in (-0.5, 0.5):
        V = r.critical_speed_ms + dv
        tr = simulate(p, V, m.equilibrium_state(p, V) + m.lateral_state(1e-5), 16.0, options=opts)
        rate = _growth_rate(tr, 4.0)
        lam = np.linalg.eigvals(linear_matrix(p, V))
        hunting = lam[np.argmin(np.abs(lam - r.eigenvalue))]
        assert np.sign(rate) == np.sign(dv)
        assert rate == pytest.approx(hunting.real, rel=0.25)


def test_car_linear_critical_speed_equals_dytsi():
    """DYTSI's own eigenvalue analysis of its Cooperrider car (straight track) gives 109.01 m/s
    (benchmarks/dytsi_reference.json); railhopf's, on the table splined as DYTSI splines it,
    109.0064 m/s. On the PCHIP table the same car gives 108.793 m/s: PCHIP's node slopes
    (harmonic means of the secants) differ from the spline's on the slightly rough tread data;
    the rolling radius's slope at y = 0, the equivalent conicity, is 0.34 % larger, and Vc
    follows it."""
    car = load_preset("dytsi", model="cooperrider-car")
    r = critical_speed(car, vmin=80, vmax=140)
    assert r.status.ok and r.critical_speed_ms == pytest.approx(109.01, abs=0.01)
    pchip = _with_interpolation(car, "pchip")
    r2 = critical_speed(pchip, vmin=80, vmax=140)
    assert r2.critical_speed_ms == pytest.approx(108.793, abs=0.01)


def _dytsi_runs(key: str) -> dict:
    """DYTSI's recorded max|y| per speed [m/s]: the up-sweep's ``runs`` or the ``down_sweep``."""
    ref = json.loads((Path(__file__).resolve().parents[3] / "benchmarks" / "dytsi_reference.json").read_text())
    runs = ref["runs"] if key == "runs" else ref[key]["runs"]
    return {r["speed_ms"]: r["max_abs_y_m"] for r in runs}  # the key of DYTSI's recorded file


def _dytsi_protocol_run(p, v: float, x0):
    """One speed of DYTSI's bifurcation input, railhopf's side: 10.01 s at DYTSI's tolerances
    (DOP853, rel 1e-6 / abs 1e-8), 0.01 s samples; (max|y| of the leading wheelset over the last
    2 s, the final state)."""
    tr = simulate(p, v, x0, 10.01, options=IntegratorOptions(rtol=1e-6, atol=1e-8, save_dt=0.01))
    assert tr.status.ok, v
    tail = tr.t_s >= tr.t_s.max() - 2.0 - 1e-9
    return float(np.abs(tr.states[tail, p.model.lateral_index]).max()), tr.final_state


def test_car_up_sweep_equals_dytsi_run_for_run():
    """DYTSI's published straight-track bifurcation input, run by DYTSI itself (its numbers in
    benchmarks/dytsi_reference.json): 10.01 s per speed from a 1e-4 m lateral offset of the leading
    wheelset, GSL BDF at abs 1e-8 / rel 1e-6, max|y| of that wheelset over the last 2 s of the
    0.01 s samples. railhopf at the same tolerances (DOP853) from its equilibrium plus the same
    offset: decaying (96, 104 m/s), growing (110, 116 m/s) and grown cycles (122, 130 m/s) within
    3e-4 relative (measured: at most 3e-5, and -1.2e-4 at 130 m/s; the table is splined as DYTSI
    splines it, so what is left is the two solvers' tolerance over a 10 s transient)."""
    ref = _dytsi_runs("runs")
    p = load_preset("dytsi", model="cooperrider-car")
    m = p.model
    for v in (96.0, 104.0, 110.0, 116.0, 122.0, 130.0):
        y, _ = _dytsi_protocol_run(p, v, m.equilibrium_state(p, v) + m.lateral_state(1e-4))
        assert y == pytest.approx(ref[v], rel=3e-4), v


def _recorded(section: str) -> dict:
    """A section of the car's recorded start states (data/car_states.json, written by
    record_car_states.py beside this file, which says how each was reached)."""
    return json.loads((Path(__file__).resolve().parent / "data" / "car_states.json").read_text())[section]


def test_car_down_sweep_equals_dytsi_and_collapses_where_it_does():
    """DYTSI's down-sweep of the car (its numbers in benchmarks/dytsi_reference.json): from the
    1e-4 m offset at 130 m/s, then 2 m/s steps down, each 10.01 s from the previous final state,
    max|y| of the leading wheelset over the last 2 s. railhopf the same way (DOP853 at DYTSI's
    tolerances), the whole sweep recorded once (record_car_states.py, 39 speeds) and checked here
    in four stretches that start from the recorded state entering them: 130 m/s from the offset
    and 100-98 m/s, periodic hunting, within 5e-4 relative (measured over the whole sweep 3.7e-4
    from 130 to 68 m/s); 68-66 m/s, where the hunting turns non-periodic near the flange, and
    56 m/s, within 5e-4 and 5e-3 (measured 2.8e-3 over 66-56 m/s); at 54 m/s the hunting is gone
    in both (~28 um and decaying; the two within 5 %, measured 1.3 %): the car's nonlinear
    critical speed by brute force, 55 +- 1 m/s, in both codes."""
    ref = _dytsi_runs("down_sweep")
    entry = {float(v): np.array(x) for v, x in _recorded("down_sweep")["entry_states"].items()}
    p = load_preset("dytsi", model="cooperrider-car")
    m = p.model
    stretches = {130.0: m.equilibrium_state(p, 130.0) + m.lateral_state(1e-4), **entry}
    checked = []
    for v0, x in stretches.items():
        for v in (v0, v0 - 2.0) if v0 < 130.0 else (v0,):
            y, x = _dytsi_protocol_run(p, v, x)
            if v >= 68.0:
                assert y == pytest.approx(ref[v], rel=5e-4), v
            elif v >= 56.0:
                assert y > 8e-3 and y == pytest.approx(ref[v], rel=5e-3), v
            else:
                assert y < 1e-4 and ref[v] < 1e-4 and y == pytest.approx(ref[v], rel=0.05), v
            checked.append(v)
    assert checked == [130.0, 100.0, 98.0, 68.0, 66.0, 56.0, 54.0]


def _with_interpolation(params, interpolation: str):
    """The same vehicle and parameters with the contact tables interpolated otherwise."""
    from importlib import resources

    from railhopf.models.vehicle.builder import vehicle_from_text

    ref = resources.files("railhopf.models.vehicle") / "vehicles" / "cooperrider_car.toml"
    text = ref.read_text().replace('interpolation = "spline"', f'interpolation = "{interpolation}"')
    return load_preset("dytsi", model=vehicle_from_text(text, "cooperrider_car (pchip)"))


def test_curve_equilibrium_is_quasi_static_curving(bogie):
    """In a 1600 m curve at the balance speed (no cant deficiency) the wheelsets run towards the
    outer rail (+y) and yaw radially (leading and trailing axle opposite); f = 0 there."""
    m, p0 = bogie
    p = p0.replace(curve_radius=1600.0, cant=0.0734)
    V = np.sqrt(9.81 * 1600.0 * np.tan(0.0734))
    x = m.equilibrium_state(p, V)
    assert np.abs(m.rhs(p, V, x)).max() < 1e-8
    y1, y2 = x[m.state_index("ws1.y")], x[m.state_index("ws2.y")]
    assert 1e-3 < y1 < 8.8e-3 and 1e-3 < y2 < 8.8e-3      # outwards, before flange contact
    assert np.sign(x[m.state_index("ws1.psi")]) != np.sign(x[m.state_index("ws2.psi")])
    assert not np.allclose(x, m.equilibrium_state(p0, V), atol=1e-6)


def test_cli_critical_speed_and_track_options():
    runner = CliRunner()
    res = runner.invoke(app, ["critical-speed", "--model", "cooperrider-bogie", "--preset", "dytsi", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["critical_speed_ms"] == pytest.approx(109.18, abs=0.01) and d["frequency_hz"] > 4
    res = runner.invoke(app, ["critical-speed", "--model", "cooperrider-bogie", "--radius", "1600", "--cant",
                              "0.0734", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["provenance"]["params"]["curve_radius"] == 1600.0
    res = runner.invoke(app, ["critical-speed", "--radius", "1600"])
    assert res.exit_code == 2 and "has no track" in res.output
    res = runner.invoke(app, ["critical-speed", "--model", "cooperrider-bogie", "--radius", "-5"])
    assert res.exit_code == 2 and "--radius" in res.output


def test_cli_simulate_vehicle_channels_and_y0():
    runner = CliRunner()
    res = runner.invoke(app, ["simulate", "--model", "cooperrider-bogie", "--speed", "100", "--unit", "ms",
                              "--duration", "0.5", "--y0", "2e-4", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["x0"][get_model("cooperrider-bogie").state_index("ws1.y")] == 2e-4
    assert set(d["channels"]) == set(get_model("cooperrider-bogie").state_names)
    assert d["channels"]["ws1.y"]["max_abs"] == pytest.approx(d["max_abs_lateral_m"])
    assert d["channels"]["ws1.y"]["unit"] == "m"


def test_derailment_ends_the_run_as_diverged(bogie):
    m, p = bogie
    x0 = m.lateral_state(0.0169)
    x0[m.state_index("ws1.yd")] = 1.0      # thrown against the flange
    tr = simulate(p, 60.0, x0, 1.0)
    assert tr.status.code == "diverged" and "ws1.y" in tr.message


def test_bogie_branch_starts_at_the_linear_critical_speed(bogie):
    """Continuation on a vehicle: the branch leaves the Hopf point that the linear analysis finds,
    with the hunting period 2 pi / omega there, and (supercritical) its cycles grow as the
    speed rises (the brute-force up-sweep of docs/benchmarks.md shows the same: small stable
    cycles just above Vc)."""
    from railhopf.continuation import continue_hunting
    from railhopf.continuation.options import ContinuationOptions
    from railhopf.models.vehicle.builder import CONTINUATION_DEFAULTS

    m, p = bogie
    lin = critical_speed(p, vmin=80, vmax=140)
    br = continue_hunting(p, vmin=80, vmax=140, start="hopf", options=ContinuationOptions(**{**CONTINUATION_DEFAULTS,
                                                                             "max_points": 4}))
    assert br.hopf.value == pytest.approx(lin.critical_speed_ms, rel=1e-6)
    assert br.hopf_type == "supercritical"
    assert br.period_s[0] == pytest.approx(2 * np.pi / br.hopf.omega_rad_s, rel=1e-2)
    v, a = br.values, br.lateral_max_m
    assert np.all(np.diff(v) > 0) and np.all(np.diff(a) > 0)
    assert br.stable[0]


@pytest.mark.slow
def test_car_hunting_cycle_at_100_ms_equals_dytsi_down_sweep():
    """The continuation's simulation start on the car (every wheelset displaced by 10 mm, into
    flange contact) lands on the large hunting cycle at 100 m/s, which Newton then solves as a
    periodic orbit: its max|ws1.y| equals DYTSI's down-sweep value at 100 m/s (5.3307 mm,
    benchmarks/dytsi_reference.json, reached there from the 130 m/s cycle) within the 0.15 %
    that the two codes' down-sweeps agree to.

    Its Floquet multipliers: the lateral motion is stable, but the frames' pitch modes, undamped
    in the DYTSI input (D3 = D4 = D5 = 0, 7.93 Hz), sit near a 3:2 resonance with the 5.32 Hz
    hunting and are parametrically excited: two pairs at angle ~ +-176 deg with |mu| = 1.00118
    and 1.00096 (frame 2, frame 1), the same to 1e-7 at rtol 1e-8 ... 1e-11, so a property of
    the model, not of the integration (growth 0.1 % per period: ~160 s to e-fold, beyond a 10 s
    simulation per speed). The trivial multiplier is good to ~1e-4 at rtol 1e-8: the variational
    equations are not in the error norm. Measured on this cycle: 1.3e-4 from the simulation
    start, 4.7e-5 from the PCHIP cycle as the start, 2.2e-5 at rtol 1e-10; on the PCHIP table
    (a C1 interpolant: J(x) kinks at each of its nodes, one per 1e-5 m, ~2e4 node crossings per
    period) 1.2e-4 and 9.2e-4 on two machines (rounding changes the steps), the same amplitude to
    5e-8 and pitch pairs to 1e-6."""
    from railhopf.continuation import cycle_from_simulation, cycle_problem
    from railhopf.continuation.options import ContinuationOptions
    from railhopf.models.vehicle.builder import CONTINUATION_DEFAULTS

    p = load_preset("dytsi", model="cooperrider-car")
    pr = cycle_problem(p, "V")
    pt, why = cycle_from_simulation(pr, 100.0, ContinuationOptions(**CONTINUATION_DEFAULTS))
    assert pt is not None, why
    assert pt.max_abs_y() == pytest.approx(0.005330717484, rel=1.5e-3)
    assert 1 / pt.period() == pytest.approx(5.32, abs=0.02)  # the simulated hunting frequency
    fl = pt.floquet
    assert fl.trivial_error < 5e-4
    mu = fl.multipliers[np.argsort(-np.abs(fl.multipliers))]
    assert np.all((np.abs(mu[:4]) > 1.0) & (np.abs(mu[:4]) < 1.002))
    assert np.all(np.abs(np.angle(mu[:4])) > 3.0)  # near -1: parametric resonance of the pitch
    # pitch components dominate their eigenvectors
    w, vecs = np.linalg.eig(pt.ev.monodromy)
    chi = [i for i, n in enumerate(p.model.state_names) if ".chi" in n]
    for k in np.argsort(-np.abs(w))[:4]:
        v = np.abs(vecs[:, k] / pr.x_scale)
        assert v[chi].max() == pytest.approx(v.max())
    # the rest: the trivial multiplier, then the car body's sway at 0.990
    assert abs(mu[4] - 1.0) < 5e-4 and np.abs(mu[5]) < 0.995
    # the hunting cycle of the symmetric car is spatio-temporally symmetric, x(t + T/2) = S x(t),
    # to its accuracy (measured 3.8e-6 of the scales at rtol 1e-8, above the survey's 1e-6)
    from railhopf.continuation.palc import settings_of
    from railhopf.continuation.switching import cycle_symmetry

    kind, _ = cycle_symmetry(pr, pt.z, settings_of(ContinuationOptions(**CONTINUATION_DEFAULTS)))
    assert kind == "spatio-temporal"


def test_car_hunting_loses_its_symmetry_below_77_ms():
    """Carried down by a speed ramp from the 100 m/s cycle (the way a down-sweep carries it), the
    car's hunting at 70 m/s leans to one side: max ws1.y = 8.032 mm, min = -7.565 mm
    (docs/findings/vehicle-continuation.md: symmetric to 77 m/s, asymmetric from ~74 m/s). The test
    starts from the state that path reaches (record_car_states.py: 20 s at 100 m/s from every
    wheelset at 8 mm, a 30 s ramp down, 20 s at 70 m/s). Two methods: the steady state of a further
    simulation and the periodic orbit that Newton solves from it (shooting on the variational flow)
    have the same extremes to 0.05 mm (measured 1.5e-6 m; the simulated extremes still depend on the
    path by ~5e-6 m: 8.0372 mm after a stepped down-sweep), the simulated frequency (4.8575 Hz), and
    the orbit is not mapped onto its mirror image by the half-period shift, unlike the 100 m/s cycle
    above. (The start matters: from 10 mm at 100 m/s, ``carried_state``'s default, the ramp arrives
    at non-periodic motion leaning the other way, 7.59 / -8.04 mm with Poincaré maxima spread over
    0.055 mm for 80 s: a second attractor, from which Newton finds no orbit.)"""
    from railhopf.continuation import cycle_from_simulation, cycle_problem
    from railhopf.continuation.options import ContinuationOptions
    from railhopf.continuation.palc import settings_of
    from railhopf.continuation.switching import cycle_symmetry
    from railhopf.models.vehicle.builder import CONTINUATION_DEFAULTS
    from railhopf.simulation import steady_state

    p = load_preset("dytsi", model="cooperrider-car")
    rec = _recorded("asymmetric_70")
    x = np.array(rec["state"])
    ss = steady_state(p, 70.0, x, 4.0, tail_fraction=1.0)
    assert ss.status.ok
    assert ss.lateral_max_m + ss.lateral_min_m > 3e-4  # symmetric hunting has y_max = -y_min
    # the recorded state is on the attractor already: 20 periods of transient, not 300
    opts = ContinuationOptions(**{**CONTINUATION_DEFAULTS, "transient_periods": 20.0})
    pr = cycle_problem(p, "V")
    pt, why = cycle_from_simulation(pr, 70.0, opts, x)
    assert pt is not None, why
    assert pt.ev.y_max == pytest.approx(ss.lateral_max_m, abs=5e-5)
    assert pt.ev.y_min == pytest.approx(ss.lateral_min_m, abs=5e-5)
    assert 1 / pt.period() == pytest.approx(4.857, abs=0.01)  # the simulated frequency
    kind, _ = cycle_symmetry(pr, pt.z, settings_of(opts))
    assert kind == "none"


def test_curve_critical_speed_reports_the_mode_that_crosses():
    """In the 1600 m curve the frames' undamped pitch modes (7.93 Hz) sit at Re ~ -1e-4 1/s, as
    close to zero as the hunting mode at its crossing: the frequency reported is that of the mode
    that is unstable just above the critical speed (the largest real part at Vc + 0.05 m/s), and
    a start 'unstable or neutral' at the lowest speeds is not reported as a restabilisation."""
    from railhopf.linear import linear_matrix

    p = load_preset("dytsi", model="cooperrider-car").replace(curve_radius=1600.0, cant=0.0734)
    r = critical_speed(p)
    assert r.status.ok
    w = np.linalg.eigvals(linear_matrix(p, r.critical_speed_ms + 0.05))
    k = int(np.argmax(w.real))
    assert w[k].real > 0
    assert r.frequency_hz == pytest.approx(abs(w[k].imag) / (2 * np.pi), rel=1e-2)
    assert abs(r.frequency_hz - 7.93) > 1.0
    assert np.isnan(r.restabilising_speed_ms)
    assert r.stats.get("stable_from_ms", 0.0) < r.critical_speed_ms


def test_curve_equilibrium_found_at_every_speed_and_vc_independent_of_the_range():
    """Newton from x = 0 used to fail at isolated speeds in the curve (26.25 m/s), and a failure
    reads as a lost equilibrium: the critical speed then depended on the search grid. Every
    speed of a 0.05 m/s grid now converges (|f| at rounding) and three ranges give one Vc."""
    p = load_preset("dytsi", model="cooperrider-car").replace(curve_radius=1600.0, cant=0.0734)
    m, P = p.model, p.model.pack(p)
    f = np.empty(m.dim)
    for V in np.arange(15.0, 60.0, 0.05):
        ok, x = m.equilibrium_packed(V, P)
        assert ok, V
        m.kernels.rhs(np.asarray(x), V, P, f)
        assert np.abs(f).max() < 1e-8, V
    vcs = [critical_speed(p, vmin=lo, vmax=hi).critical_speed_ms for lo, hi in ((15, 60), (20, 40), (5, 150))]
    assert max(vcs) - min(vcs) < 1e-6


def _dytsi_curve() -> tuple:
    """DYTSI's recorded runs of its 1600 m curve input, one fresh run per speed (benchmarks/
    bench_dytsi.py --curve): the car params in that curve and the runs by speed [m/s]."""
    ref = json.loads((Path(__file__).resolve().parents[3] / "benchmarks" / "dytsi_reference.json").read_text())
    c = ref["curve"]
    p = load_preset("dytsi", model="cooperrider-car").replace(curve_radius=c["radius_m"], cant=c["cant_rad"])
    return p, c, {r["speed_ms"]: r for r in c["runs"]}


WHEELSETS = ("ws1", "ws2", "ws3", "ws4")


def test_curve_equilibrium_equals_where_dytsi_curves():
    """DYTSI itself on its 1600 m curve input (cant 0.0734 rad), one run per speed: from the zero
    state on straight track it enters the curve in 20 s, then runs 20 s at constant curve; its mean
    over the last 10 s is where the car curves. railhopf's equilibrium (a Newton solve of f = 0, no
    simulation) puts the four wheelsets at the same lateral displacement and yaw:
    - below the curve's linear critical speed (26.615 m/s), where the equilibrium is stable and
      DYTSI's run settles on it, in cant excess (-0.47 to -0.28 m/s2): within 2e-5 (y) and 2e-4
      (yaw) of the largest wheelset value (measured 7e-6 and 7e-5: 2.4e-8 m and 6e-8 rad);
    - above it, up to 40 m/s, through the balance speed (~34 m/s) into deficiency, where DYTSI's
      mean is that of a slowly growing oscillation (under 0.05 mm): within 1e-3 and 2e-3
      (measured 7e-4 and 1.1e-3, at 32 and 40 m/s).
    (From 45 m/s the car hunts in this curve, 1-2 mm about its offset: the run-for-run test below.)"""
    p, c, runs = _dytsi_curve()
    m = p.model
    names = m.state_names
    speeds = [v for v in runs if v <= 40.0]
    assert min(speeds) <= 20.0 and any(26.615 < v < 34.0 for v in speeds) and max(speeds) >= 40.0
    for v in speeds:
        r = runs[v]
        eq = dict(zip(names, m.equilibrium_state(p, v)))
        tol_y, tol_psi = (2e-5, 2e-4) if v < 26.615 else (1e-3, 2e-3)
        for q, tol in ((".y", tol_y), (".psi", tol_psi)):
            scale = max(abs(r["mean"][w + q]) for w in WHEELSETS)
            for w in WHEELSETS:
                assert abs(eq[w + q] - r["mean"][w + q]) <= tol * scale, (v, w + q)


def test_curve_run_from_dytsi_entry_equals_dytsi_run_for_run():
    """From DYTSI's state at the end of its curve entry (as it prints it, 10 digits; railhopf has
    no curve transition), 20 s at constant curve (DOP853 at DYTSI's tolerances, rel 1e-6 /
    abs 1e-8): the leading wheelset's oscillation about its mean over the last 10 s,
    max |y - mean(y)|, equals DYTSI's within 5e-3 (measured at most 2e-3):
    - where it grows into hunting about the offset above the curve's Vc (28 and 32 m/s,
      12 and 46 um);
    - where the car hunts at 1-2 mm about its offset (45 and 60 m/s).
    At 60 m/s the car body leans 0.24 m outwards (quasi-static): the run must not stop there as a
    divergence. (Where DYTSI's run settles, the leftovers of 0.3-2 um differ: railhopf resolves
    the wheels' 283 Hz bounce on the undamped Hertz contact, DYTSI's implicit BDF damps it.)"""
    p, c, runs = _dytsi_curve()
    m = p.model
    names = m.state_names
    opts = IntegratorOptions(rtol=1e-6, atol=1e-8, save_dt=0.01)
    for v in (28.0, 32.0, 45.0, 60.0):
        r = runs[v]
        tr = simulate(p, v, np.array([r["entry_state"][n] for n in names]), r["t_end_s"], options=opts)
        assert tr.status.ok, (v, tr.message)
        tail = tr.t_s >= tr.t_s.max() - c["tail_s"] - 1e-9
        y = tr.states[tail, m.lateral_index]
        assert np.abs(y - y.mean()).max() == pytest.approx(r["ws1_osc_m"], rel=5e-3), v
    assert runs[60.0]["mean"]["car.y"] > 0.2


@pytest.mark.slow
def test_bogie_torus_before_its_chaos():
    """The Cooperrider bogie's hunting cycle loses stability to a torus: a complex pair of
    Floquet multipliers at ~110 deg crosses the unit circle near 136.3 m/s (|mu| 0.976 at
    135.6 m/s, 1.089 at 139.4 m/s), where brute force finds periodic hunting up to 136 m/s and
    chaos at 137 m/s (largest Lyapunov exponent 1.6 1/s; docs/findings/vehicle-continuation.md).
    Between the two bracketing cycles a real pair inside the circle turns complex, which a test
    function over complex pairs alone would miss; the undamped frame pitch keeps another pair at
    |mu| ~ 1.001 that must not be reported instead. Measured: 136.2815 m/s, |mu| =
    1 - 1.7e-6 at 110.0 deg, 1.878 Hz, located in 22 iterations."""
    from railhopf.continuation import continue_hunting

    p = load_preset("dytsi", model="cooperrider-bogie")
    br = continue_hunting(p, vmin=129.0, vmax=140.0, start="simulation", start_value=130.0)
    ns = [sp for sp in br.special_points if sp.kind == "neimark_sacker"]
    assert len(ns) == 1, br.special_points
    (sp,) = ns
    assert sp.status.ok and sp.value == pytest.approx(136.28, abs=0.05)
    assert abs(abs(sp.multiplier) - 1.0) < 1e-5
    assert np.degrees(abs(np.angle(sp.multiplier))) == pytest.approx(110.0, abs=2.0)
    assert sp.torus_frequency_hz == pytest.approx(1.878, abs=0.02)


def test_car_symmetric_hunting_breaks_its_symmetry_in_a_pitchfork_near_76_97_ms():
    """The symmetric cycles carried to 77.5 m/s by a ramp from the 100 m/s cycle, followed down on
    the full-period equations, have one branch point, located at 76.968 m/s (record_car_states.py
    records the branch and the point: 76.96812; other runs 76.96825 and 76.96814; on the
    half-period equations 76.96823, docs/findings/vehicle-continuation.md; the location
    algorithm itself is checked on the wheelset's pitchfork at Kr = 1e9, tests/continuation). Here,
    recomputed from the recorded cycles that bracket it (0.018 m/s apart): each is still a periodic
    orbit of the car (its shooting residual is at the corrector's tolerance), and the branch-point
    test function, the product of (mu - 1) over the non-trivial Floquet multipliers, changes sign
    between them, which the point's 76.968 +- 0.02 lies in. Independent check by brute force from
    symmetric cycles: below the point (the branch's cycle near 76.93 m/s) a simulation leaves the
    symmetry (y_max + y_min of ws1.y grows from ~0.01 um to ~15 um within 5 s: the multiplier there
    is ~5.5 per period), above it (the cycle at 77.23 m/s) it stays below 0.2 um for 6 s.
    (Continuing through the point and locating it again costs ~7 minutes of variational flows: the
    record script does.)"""
    from railhopf.continuation import ContinuationOptions, cycle_problem
    from railhopf.continuation.floquet import branch_point_test, floquet_multipliers
    from railhopf.continuation.palc import settings_of
    from railhopf.continuation.shooting import evaluate
    from railhopf.models.vehicle.builder import CONTINUATION_DEFAULTS

    p = load_preset("dytsi", model="cooperrider-car")
    rec = _recorded("pitchfork")
    (v_bp,) = rec["branch_points_ms"]
    assert v_bp == pytest.approx(76.968, abs=0.02)
    cycles = sorted(rec["cycles"], key=lambda c: c["speed_ms"])
    lo = max((c for c in cycles if c["speed_ms"] < v_bp), key=lambda c: c["speed_ms"])
    hi = min((c for c in cycles if c["speed_ms"] > v_bp), key=lambda c: c["speed_ms"])
    assert hi["speed_ms"] - lo["speed_ms"] < 0.03
    pr = cycle_problem(p, "V")
    opts = ContinuationOptions(**CONTINUATION_DEFAULTS)
    d = pr.dim
    g, n_real_above_1 = [], []
    for c in (lo, hi):
        z = np.concatenate([c["state"], [c["period_s"], c["speed_ms"]]])
        ev = evaluate(pr, z, settings_of(opts), jacobian=True)  # one variational flow over the period
        # still a cycle of the car: the shooting residual within 1e-5 of the state scales
        # (measured 6.9e-7: the corrector stops on its update, 1e-7, with flows at rtol 1e-8)
        assert ev.ok and np.abs(ev.residual[:d] / pr.x_scale).max() < 1e-5
        fl = floquet_multipliers(ev.monodromy, ev.jacobian[:d, d])
        g.append(branch_point_test(fl))
        mu = fl.nontrivial
        n_real_above_1.append(int(np.sum((np.abs(mu.imag) < 1e-9) & (mu.real > 1.0 + 1e-2))))
    # the symmetry-breaking multiplier: real and outside the circle below the point (measured
    # 1.73), inside above it (the largest real one 0.92), far beyond the monodromy's accuracy
    # (trivial multiplier within ~1.5e-4 of 1); the complex pairs at |mu| ~ 1.001 are the frames'
    # undamped pitch (see the 100 m/s cycle above)
    assert n_real_above_1 == [1, 0]
    assert g[0] * g[1] < 0

    i = list(p.model.state_names).index("ws1.y")

    def lean(t_from, t_to, traj):
        t, y = traj.t_s, traj.states[:, i]
        m = (t >= t_from) & (t < t_to)
        return float(y[m].max() + y[m].min())

    below = min(cycles, key=lambda c: abs(c["speed_ms"] - 76.93))
    above = min(cycles, key=lambda c: abs(c["speed_ms"] - 77.23))
    assert below["speed_ms"] < v_bp - 0.02 and above["speed_ms"] > v_bp + 0.2
    tr = simulate(p, below["speed_ms"], np.array(below["state"]), 6.0)
    assert abs(lean(0.0, 1.0, tr)) < 1e-7 and abs(lean(5.0, 6.0, tr)) > 5e-6
    tr = simulate(p, above["speed_ms"], np.array(above["state"]), 6.0)
    assert abs(lean(0.0, 6.0, tr)) < 2e-7


def test_hopf_search_in_a_curve_ends_where_the_curving_equilibrium_does():
    """The physical car in the 1600 m curve has no curving equilibrium near 68 m/s and above
    (Newton from x = 0 finds none: cant deficiency 2.2 m/s2). The continuation's Hopf search over
    40-75 m/s stops its grid there instead of failing the command, and finds the Hopf point at the
    linear critical speed (48.58 m/s, from the eigenvalues of the linear engine)."""
    from railhopf.continuation.equilibria import find_hopf
    from railhopf.continuation.problem import cycle_problem

    p = load_preset("physical", model="cooperrider-car").replace(curve_radius=1600.0, cant=0.0734)
    m = p.model
    ok, _ = m.equilibrium_packed(70.0, m.pack(p))
    assert not ok
    h = find_hopf(cycle_problem(p, "V"), 40.0, 75.0)
    assert h.status.ok
    vc = critical_speed(p, vmin=40.0, vmax=60.0)
    assert h.value == pytest.approx(vc.critical_speed_ms, abs=1e-6)
    assert h.value == pytest.approx(48.58, abs=0.01)


def test_continuation_start_in_a_curve_sees_the_motion_decay_to_the_curving_equilibrium():
    """Below the curve's linear critical speed (48.58 m/s, physical car) the simulation start at
    44.69 m/s decays to the curving equilibrium, where ws1 sits 3.4 mm out. The start measures the
    motion about its centre (half the peak-to-peak range), so it reports the decay instead of
    handing the equilibrium on as a 'cycle' (its max|y| is the offset: the branch that followed
    had a peak-to-peak of 4e-12 m and any period)."""
    from railhopf.continuation.cycles import cycle_from_simulation
    from railhopf.continuation.options import ContinuationOptions
    from railhopf.continuation.problem import cycle_problem

    p = load_preset("physical", model="cooperrider-car").replace(curve_radius=1600.0, cant=0.0734)
    prob = cycle_problem(p, "V")
    opts = ContinuationOptions(**dict(p.model.continuation_defaults))  # as continue_hunting
    pt, why = cycle_from_simulation(prob, 44.69, opts)
    assert pt is None
    assert "decayed to the equilibrium" in why
