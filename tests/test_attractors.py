"""The nonlinear critical speed by attractors (railhopf.attractors): the envelope verdict on
sequences whose fate is known by construction, the starts in flange clearances, bad input, and
on survey2012 agreement with the fold of cycles by continuation, independence of the window
length and of the runner. (The Cooperrider car's timing is benchmarks/bench_nonlinear_critical_speed.py.)"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import railhopf as rh
from railhopf.attractors import AttractorOptions, Start, envelope_verdict, nonlinear_critical_speed, trend_verdict
from railhopf.errors import ParameterError
from railhopf.models import get_model, load_preset
from railhopf.results import Status

#: the fold of cycles of survey2012 by continuation (docs/continuation.md; 156.531023 km/h)
FOLD_KMH = 156.531


@pytest.fixture(scope="module")
def survey():
    return rh.load_preset("survey2012")


@pytest.fixture(scope="module")
def survey_fine(survey):
    # 0.02 m/s = 0.072 km/h: the bracket's middle is within 0.036 km/h of every speed in it
    return nonlinear_critical_speed(survey, resolution_ms=0.02)


# --- the envelope verdict -----------------------------------------------------------------------
def test_geometric_decay_to_rest_dies():
    # A_k = a r^k: the means of equal blocks are geometric too, so the Aitken limit is exactly 0
    A = 8e-3 * 0.93 ** np.arange(12)
    verdict, reason = envelope_verdict(A, death_level=1e-4)
    assert verdict == "dies" and ("rest" in reason or "collapse" in reason)


def test_geometric_approach_to_a_cycle_persists():
    # A_k = A* + c r^k: the Aitken limit of the block means is A* exactly
    A = 5e-3 + 4e-4 * 0.8 ** np.arange(12)
    verdict, reason = envelope_verdict(A, death_level=5e-4)
    assert verdict == "persists"
    assert "5e-03" in reason or "0.005 m" in reason or "steady" in reason


def test_noisy_steady_envelope_persists():
    # window maxima of non-periodic motion scatter by ~0.1 % (the car below 69 m/s): no trend
    rng = np.random.default_rng(3)
    A = 8.5e-3 * (1 + 1e-3 * rng.standard_normal(15))
    assert envelope_verdict(A, death_level=8.5e-4)[0] == "persists"


def test_growing_envelope_persists_and_collapse_dies():
    assert envelope_verdict(1e-3 * 1.05 ** np.arange(10), death_level=1e-4)[0] == "persists"
    # a ghost being left: the decrements grow (8.49, 8.41, 8.36, 8.12 mm ... as DYTSI's 55 m/s)
    A = 9e-3 - 1e-4 * 1.6 ** np.arange(10)
    assert A[-1] > 9e-4
    assert envelope_verdict(A, death_level=9e-4)[0] == "dies"


def test_below_the_death_level_dies_at_once():
    verdict, reason = envelope_verdict([8e-3, 3e-3, 2e-5], death_level=8e-4)
    assert verdict == "dies" and "collapsed" in reason


def test_a_steady_drift_is_undecided_and_its_sign_decides():
    A = 8e-3 - 2e-5 * np.arange(12)          # equal decrements: neither levelling off nor collapsing
    assert envelope_verdict(A, death_level=8e-4)[0] == "undecided"
    assert trend_verdict(A)[0] == "dies"      # a slowly decaying transient is not hunting
    assert trend_verdict(A[::-1])[0] == "persists"


# --- starts ---------------------------------------------------------------------------------------
def test_starts_are_measured_in_flange_clearances():
    car = load_preset("dytsi", model=get_model("cooperrider-car"))
    m = car.model
    wheelsets = [m.state_index(f"ws{i}.y") for i in range(1, 5)]
    d = Start("flange").displacement(m, car)
    # every wheelset to 0.95 of its own clearance (8.845 mm in the dytsi preset), nothing else
    np.testing.assert_allclose(d[wheelsets], 0.95 * 8.845e-3, rtol=1e-12)
    assert np.count_nonzero(d) == 4
    small = Start("small").displacement(m, car)
    assert small[m.lateral_index] == pytest.approx(0.1 * 8.845e-3, rel=1e-12) and np.count_nonzero(small) == 1
    a1, a1b, a2 = (Start("asymmetric", seed=s).displacement(m, car) for s in (1, 1, 2))
    np.testing.assert_array_equal(a1, a1b)   # the seed is the whole randomness
    assert not np.array_equal(a1, a2)
    assert a1[m.lateral_index] > 0 and np.all(np.abs(a1[wheelsets]) <= 0.95 * 8.845e-3 + 1e-15)
    assert Start.parse("asymmetric:7") == Start("asymmetric", seed=7)


# --- bad input --------------------------------------------------------------------------------------
@pytest.mark.parametrize("res", [0, -0.1, float("nan"), float("inf"), True])
def test_a_resolution_that_is_not_positive_is_refused(survey, res):
    with pytest.raises(ParameterError, match="resolution_ms"):
        nonlinear_critical_speed(survey, resolution_ms=res)


def test_a_model_without_a_lateral_position_is_refused():
    m = get_model("linear")
    with pytest.raises(ParameterError, match="no lateral channel"):
        nonlinear_critical_speed(load_preset(model=m))


def test_bad_ranges_starts_and_options_are_refused(survey):
    with pytest.raises(ParameterError, match="vmin"):
        nonlinear_critical_speed(survey, vmin=40.0, vmax=30.0)
    with pytest.raises(ParameterError, match="did you mean 'flange'"):
        nonlinear_critical_speed(survey, starts=("flang",))
    with pytest.raises(ParameterError, match="window_s"):
        AttractorOptions(window_s=0)
    with pytest.raises(ParameterError, match="options"):
        nonlinear_critical_speed(survey, options={"window_s": 1})


def test_a_range_without_hunting_is_a_status_not_a_number(survey):
    # below the fold (43.48 m/s) every start decays: nothing to follow
    r = nonlinear_critical_speed(survey, vmin=20.0, vmax=40.0)
    assert r.status is Status.NOT_FOUND and math.isnan(r.nonlinear_critical_speed_ms)
    assert "no hunting" in r.message and all(not s["hunting"] for s in r.starts)


def test_hunting_down_to_vmin_is_a_status_not_a_number(survey):
    # the whole range lies above the fold: the hunting never dies in it
    r = nonlinear_critical_speed(survey, vmin=44.0, vmax=46.0)
    assert r.status is Status.NOT_FOUND and math.isnan(r.nonlinear_critical_speed_ms)
    assert "persists down to vmin" in r.message and r.bracket_ms[1] == pytest.approx(44.0)
    assert json.loads(json.dumps(r.to_dict()))["nonlinear_critical_speed_ms"] is None


# --- survey2012: against the fold of cycles ------------------------------------------------------------
def test_survey_matches_the_fold_of_cycles(survey_fine):
    r = survey_fine
    assert r.status.ok, r.message
    lo, hi = r.bracket_ms
    assert hi - lo <= 0.02 * (1 + 1e-9)
    # tolerance: half the bracket (0.036 km/h) plus the ghost's reach below the fold over a 20 s
    # test (measured 0.0002 m/s = 0.001 km/h): 0.1 km/h is the target and holds with margin
    assert abs(r.nonlinear_critical_speed_kmh - FOLD_KMH) < 0.1
    fc = r.fold_check
    assert fc is not None and fc["status"] == "success" and fc["agrees"]
    assert abs(fc["speed_kmh"] - FOLD_KMH) < 1e-3   # the continuation's own location (6 digits)
    # hunting was seen at the bracket's top, on a periodic cycle in flange contact (delta = 9.1 mm)
    low = r.lowest_attractor
    assert low["speed_ms"] == pytest.approx(hi) and low["motion"] == "periodic" and low["symmetric"] is True
    assert low["flange_contact"] is True and low["flange_clearance_m"] < 0
    assert 9.0e-3 < low["amplitude_m"] < 9.4e-3   # the docs' ~9.3 mm cycle at the fold
    assert 4.6 < low["frequency_hz"] < 4.9


def test_survey_result_is_frozen_and_its_dict_has_the_keys(survey_fine):
    d = json.loads(json.dumps(survey_fine.to_dict()))
    for k in ("nonlinear_critical_speed_ms", "nonlinear_critical_speed_kmh", "nonlinear_bracket_ms", "method",
              "attractors", "linear_critical_speed_ms", "cost", "provenance", "status"):
        assert k in d
    assert d["method"] == "attractors" and d["status"] == "success"
    assert d["nonlinear_critical_speed_kmh"] == pytest.approx(3.6 * d["nonlinear_critical_speed_ms"])
    lo, hi = d["nonlinear_bracket_ms"]
    assert lo < d["nonlinear_critical_speed_ms"] < hi
    assert abs(d["linear_critical_speed_ms"] * 3.6 - 160.0) < 1e-3
    assert d["cost"]["simulated_s"] > 0 and d["cost"]["n_tests"] == len(d["attractors"])
    assert [s["seed"] for s in d["starts"]] == [0, 0, 1]
    with pytest.raises(dataclasses.FrozenInstanceError):
        survey_fine.nonlinear_critical_speed_ms = 0.0


def test_doubling_the_windows_moves_the_result_less_than_the_resolution(survey, survey_fine):
    opts = AttractorOptions(window_s=4.0)
    r2 = nonlinear_critical_speed(survey, resolution_ms=0.02, options=opts)
    assert r2.status.ok
    assert abs(r2.nonlinear_critical_speed_ms - survey_fine.nonlinear_critical_speed_ms) < 0.02


def test_serial_bisection_and_threaded_trisection_bracket_the_same_fold(survey, survey_fine):
    # one worker bisects, two trisect: different speeds are tested, yet both brackets (widened by
    # the resolution) hold the continuation's fold
    r = nonlinear_critical_speed(survey, resolution_ms=0.02, runner="serial")
    assert r.status.ok and r.cost["runner"]["runner"] == "serial"
    fold = survey_fine.fold_check["speed_ms"]
    for res in (r, survey_fine):
        lo, hi = res.bracket_ms
        assert lo - 0.02 <= fold <= hi + 0.02


def test_exported_under_a_name_that_does_not_clash():
    from railhopf.continuation import nonlinear_critical_speed as fold_based

    assert rh.nonlinear_critical_speed_by_attractors is nonlinear_critical_speed
    assert rh.nonlinear_critical_speed_by_attractors is not fold_based
    with pytest.raises(TypeError, match="unexpected keyword"):
        rh.nonlinear_critical_speed_by_attractors(rh.load_preset(), resoluton_ms=0.1)
