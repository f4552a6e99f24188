"""Brute-force bifurcation diagrams and the ramp method (railhopf.sweep)."""

from __future__ import annotations

import numpy as np
import pytest

import railhopf as rh
from railhopf import sweep
from railhopf.errors import ParameterError
from railhopf.execution.store import point_key

from helpers import survey

KMH = 1 / 3.6


# --- summary rules on fabricated records (no integration: the rules alone) -------------------
def _record(direction, kmh, amp, converged=True, status="success"):
    v = kmh * KMH
    return {"key": point_key(None, None, direction, v), "parameter": None, "value": None, "direction": direction,
            "speed_ms": v, "max_abs_lateral_m": amp, "max_abs_yaw_rad": amp / 10, "frequency_hz": 5.0,
            "converged": converged, "hunting": converged and status == "success" and amp > 1e-4,
            "motion": "periodic", "poincare_y_m": [amp], "simulated_time_s": 3.0, "status": status,
            "message": status, "x_final": [amp, 0, 0, 0], "start": "previous"}


def _diagram(up, down, vc_kmh=160.0):
    recs = {"up": [_record("up", v, a) for v, a in up], "down": [_record("down", v, a) for v, a in down]}
    return sweep.diagram_from_records(survey(), "both", recs, sweep.SweepOptions(), linear_vc_ms=vc_kmh * KMH)


def test_summary_of_a_subcritical_diagram():
    # up: centred up to 158, hunting from 160; down: hunting down to 156, centred at 154
    up = [(150, 1e-6), (154, 1e-6), (156, 1e-6), (158, 1e-6), (160, 9e-3), (162, 9.2e-3)]
    down = [(162, 9.2e-3), (160, 9e-3), (158, 8.8e-3), (156, 8.6e-3), (154, 1e-6), (150, 1e-6)]
    d = _diagram(up, down)
    assert d.hunting_onset_kmh == pytest.approx(160)
    assert [v * 3.6 for v in d.hunting_onset_interval_ms] == pytest.approx([158, 160])
    assert d.nonlinear_critical_speed_kmh == pytest.approx(156)
    assert d.summary()["nonlinear_critical_resolution_kmh"] == pytest.approx(2)
    assert d.subcritical is True and d.hysteresis is True
    assert d.status is rh.Status.SUCCESS


def test_summary_of_a_supercritical_diagram():
    # A^2 ~ (V - 160): amplitude vanishes continuously at the linear critical speed
    vs = [156, 158, 161, 163, 165]
    amp = [1e-6, 1e-6] + [1e-3 * np.sqrt(v - 160) for v in vs[2:]]
    up = list(zip(vs, amp))
    d = _diagram(up, up[::-1])
    assert d.nonlinear_critical_speed_kmh == pytest.approx(161)
    assert d.subcritical is False and d.hysteresis is False


def test_undecidable_when_the_grid_is_too_coarse():
    # a big jump at the first speed above Vc: a fold could sit between 156 and 160
    up = [(152, 1e-6), (156, 1e-6), (164, 9.6e-3), (168, 1e-2)]
    d = _diagram(up, up[::-1], vc_kmh=159.5)
    assert d.subcritical is None and "not decidable" in d.message


def test_unconverged_points_are_reported_not_hidden():
    recs = {"up": [_record("up", 150, 1e-6), _record("up", 160, 3e-3, converged=False, status="not_converged")]}
    d = sweep.diagram_from_records(survey(), "up", recs, sweep.SweepOptions(), linear_vc_ms=160 * KMH)
    assert d.status is rh.Status.NOT_CONVERGED
    assert "160 km/h up" in d.message
    assert d.to_dict()["not_converged_kmh"] == pytest.approx([160])
    assert np.isnan(d.amplitude_at(160 * KMH, "up"))
    assert np.isnan(d.hunting_onset_ms)  # a transient is not hunting


def test_hunting_to_the_lowest_speed_is_flagged():
    down = [(170, 1e-2), (160, 9.6e-3)]
    d = _diagram([], down)
    assert "below the range" in d.message


# --- Poincaré classification --------------------------------------------------------------
def test_classify_motion():
    a = 1e-2
    assert sweep.classify_motion([a] * 6, a, 1e-3) == "periodic"
    assert sweep.classify_motion([a, 0.8 * a] * 4, a, 1e-3) == "period-2"
    assert sweep.classify_motion([a, 0.8 * a, 0.9 * a] * 4, a, 1e-3) == "period-3"
    # quasi-periodic: section points on an invariant circle never repeat
    qp = a * (0.9 + 0.1 * np.cos(2 * np.pi * np.sqrt(2) * np.arange(40)))
    assert sweep.classify_motion(qp, a, 1e-3) == "non-periodic"
    assert sweep.classify_motion([a], a, 1e-3) == "unknown"


# --- validation -----------------------------------------------------------------------------
@pytest.mark.parametrize("kw, match", [
    ({"window_s": 0.0}, "window_s"), ({"rtol": -1.0}, "rtol"), ({"min_windows": 1}, "min_windows"),
    ({"max_time_s": 0.5}, "max_time_s"), ({"hunting_threshold_m": float("nan")}, "hunting_threshold_m"),
])
def test_bad_options_raise(kw, match):
    with pytest.raises(ParameterError, match=match):
        sweep.SweepOptions(**kw)


def test_bad_arguments_raise():
    p = survey()
    with pytest.raises(ParameterError, match="direction"):
        sweep.make_chains(p, [40.0], "sideways")
    with pytest.raises(ParameterError, match="speeds"):
        sweep.make_chains(p, [40.0, -1.0])
    with pytest.raises(ParameterError, match="disturbance"):
        sweep.make_chains(p, [40.0], disturbance=0.0)
    with pytest.raises(ParameterError, match="speed_to"):
        sweep.ramp(p, 40.0, 50.0, 0.3)
    with pytest.raises(ParameterError, match="rate"):
        sweep.ramp(p, 50.0, 40.0, 0.0)


def test_chains_follow_attractors_and_restart_from_the_disturbance():
    p = survey()
    up, down = sweep.make_chains(p, np.array([45.0, 40.0, 50.0]), "both", disturbance=2e-3)
    assert up.speeds_ms == (40.0, 45.0, 50.0) and down.speeds_ms == (50.0, 45.0, 40.0)
    assert down.start_state[0] == pytest.approx(1.5 * p.delta)
    t0 = up.task(0, None)
    assert t0.x0 == (2e-3, 0.0, 0.0, 0.0) and t0.start == "start"
    hunting = _record("up", 40 * 3.6, 1e-2)
    assert up.task(1, hunting).x0 == tuple(hunting["x_final"])
    centred = _record("up", 40 * 3.6, 1e-7)
    assert up.task(1, centred).x0 == (2e-3, 0.0, 0.0, 0.0) and up.task(1, centred).start == "disturbance"


# --- survey2012: hysteresis, amplitudes against direct simulation, ramp ---------------------
SPEEDS = np.array([150, 154, 156, 158, 160, 162, 166, 170, 180, 190, 200], float) * KMH


@pytest.fixture(scope="module")
def survey_diagram():
    return sweep.bifurcation_diagram(survey(), SPEEDS, "both", workers=2)


def _direct_amplitude(p, speed, y0):
    """One long recorded run from a disturbance, no attractor following and no windows: max|y|
    of the stored time history over its last 5 s (the sweep uses the non-recording mode)."""
    from railhopf.simulation import IntegratorOptions, simulate

    tr = simulate(p, speed, (y0, 0.0, 0.0, 0.0), 65.0, options=IntegratorOptions(rtol=1e-10, atol=1e-13))
    assert tr.status.ok
    return tr.max_abs_y(tail_fraction=5.0 / 65.0)


def test_survey_down_sweep_hunts_below_the_linear_critical_speed(survey_diagram):
    d = survey_diagram
    vc = rh.critical_speed(survey()).critical_speed_ms
    assert d.linear_critical_speed_ms == pytest.approx(vc, rel=1e-12)
    assert d.status.ok, d.message
    # hysteresis: the hunting cycle survives below Vc = 160 km/h on the way down ...
    assert d.nonlinear_critical_speed_ms < vc
    assert d.point(d.nonlinear_critical_speed_ms, "down").max_abs_lateral_m > 0.5 * survey().delta
    # ... while the up-sweep from 1 mm stays centred there
    assert not d.point(d.nonlinear_critical_speed_ms, "up").hunting
    assert d.subcritical is True and d.hysteresis is True
    # the up-sweep jumps between the fold and the linear critical speed (+ one step)
    assert d.nonlinear_critical_speed_ms <= d.hunting_onset_ms <= vc + 2 * KMH


@pytest.mark.parametrize("kmh", [170.0, 200.0])
def test_survey_amplitude_matches_direct_simulation(survey_diagram, kmh):
    direct = _direct_amplitude(survey(), kmh * KMH, 1e-3)
    for direction in ("up", "down"):
        # 0.5 % (the tolerance); the sweep's own convergence tolerance is 0.1 %
        assert survey_diagram.amplitude_at(kmh * KMH, direction) == pytest.approx(direct, rel=5e-3)


def test_ramp_extinction_tends_to_the_fold_as_the_rate_goes_to_zero(survey_diagram):
    p = survey()
    rates = np.array([1.0, 0.5, 0.25]) * KMH  # km/h per s
    ext = np.array([sweep.ramp(p, 170 * KMH, 110 * KMH, r).extinction_speed_ms for r in rates])
    # a slower ramp leaves the ghost of the fold earlier (smaller lag), so the extinction
    # speed increases monotonically as rate -> 0, and stays below the fold: the ramp is late
    assert np.all(np.diff(ext) > 0), ext * 3.6
    lo, hi = survey_diagram.nonlinear_critical_interval_ms
    assert ext[-1] < hi
    # the lag is ~ c rate^alpha, so the Aitken limit is the fold of cycles, which the sweep
    # brackets between its last hunting speed and the next lower one (independent method)
    limit = sweep.extrapolate_extinction(rates, ext)
    assert lo < limit < hi, (limit * 3.6, lo * 3.6, hi * 3.6)


def test_a_failing_point_is_a_status_not_an_exception():
    from railhopf.simulation import IntegratorOptions

    # the divergence limit |y| < 5 mm is below the 13 mm hunting cycle at 200 km/h
    opts = sweep.SweepOptions(integrator=IntegratorOptions(divergence_limits={"y": 0.005}), max_time_s=20.0)
    d = sweep.bifurcation_diagram(survey(), [150 * KMH, 200 * KMH], "down", options=opts)
    top = d.point(200 * KMH, "down")
    assert top.status is rh.Status.DIVERGED and not top.hunting
    assert d.status is rh.Status.DIVERGED and "200 km/h" in d.message
    # the chain goes on from the disturbance: the next speed is computed normally
    low = d.point(150 * KMH, "down")
    assert low.status.ok and low.start == "disturbance"


def test_sweep_in_a_curve_measures_the_motion_about_the_curving_position():
    """In the 1600 m curve with cant the car's leading wheelset runs 3.3 mm outwards at equilibrium
    (a Newton solve): that offset is no hunting. A sweep point starts from the curving equilibrium
    plus the disturbance and measures the amplitude max |y - y_eq| about it; max|y| still
    includes the offset. (Before, every point in a curve counted as hunting: max|y| ~ the
    offset, far above the 0.1 mm threshold, and steady.) Below the curve's critical speed the
    disturbance decays to the equilibrium."""
    p = rh.load_preset("dytsi", model="cooperrider-car").replace(curve_radius=1600.0, cant=0.0734)
    m = p.model
    v = 20.0
    assert v < rh.critical_speed(p).critical_speed_ms
    y_eq = m.equilibrium_state(p, v)[m.lateral_index]
    assert y_eq > 3e-3
    d = sweep.bifurcation_diagram(p, [v], "up", disturbance=5e-4, options=sweep.SweepOptions(max_time_s=30.0),
                                  workers=1)
    pt = d.point(v, "up")
    assert pt.status.ok and pt.converged, pt.message
    assert pt.equilibrium_y_m == pytest.approx(y_eq, rel=1e-12)
    assert not pt.hunting and pt.motion == "equilibrium"
    assert pt.amplitude_y_m < 1e-4
    assert y_eq - pt.amplitude_y_m <= pt.max_abs_lateral_m <= y_eq + pt.amplitude_y_m + 1e-15
    assert d.amplitude_at(v, "up") == pt.amplitude_y_m


def test_hunting_peaks_one_per_oscillation_despite_ripple_on_the_peaks():
    """A 3 Hz oscillation of 1 mm about a 3.3 mm offset carrying a 2 um, 283 Hz ripple (a car's
    wheel bounce on its hunting) has several maxima near each peak; the Poincaré points are the
    largest maximum of each excursion above the level: 3 per second, at the peaks (to the
    ripple's 2 um), so the frequency from their times is 3 Hz, not the count of all maxima."""
    t = np.linspace(0.0, 2.0, 2_000_001)
    y = 3.3e-3 + 1e-3 * np.sin(2 * np.pi * 3.0 * t) + 2e-6 * np.sin(2 * np.pi * 283.0 * t)
    d = np.diff(y)
    k = np.nonzero(np.sign(d[1:]) != np.sign(d[:-1]))[0] + 1  # the extrema, on the fine grid
    te, ve = t[k], y[k]
    n_max_above = int(np.sum((ve > 3.3e-3) & (ve > np.roll(ve, -1)) & (ve > np.roll(ve, 1))))
    assert n_max_above > 12  # the ripple alone makes several maxima per peak
    pt, py = sweep.hunting_peaks(te, ve, 3.3e-3)
    assert pt.size == 6
    assert np.allclose(py, 4.3e-3, atol=2.5e-6)
    assert (pt.size - 1) / (pt[-1] - pt[0]) == pytest.approx(3.0, rel=1e-3)
    # a level above the whole signal: no excursion, no point
    pt0, py0 = sweep.hunting_peaks(te, ve, 10.0)
    assert pt0.size == 0
