"""The nonlinear critical speed by attractors (railhopf.attractors): the envelope verdict on
sequences whose fate is known by construction, the starts in flange clearances, bad input, on
survey2012 agreement with the fold of cycles by continuation and independence of the window
length and of the runner, the command line, the kind of attractor on the Roessler system, and
the Cooperrider car at two speeds from a recorded state against DYTSI. (The car's whole search
and its timing are benchmarks/bench_nonlinear_critical_speed.py, not a test.)"""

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
    # the attractor method alone: half the bracket (0.036 km/h) plus the ghost's reach below the
    # fold over a 20 s test (measured 0.0002 m/s = 0.001 km/h): 0.1 km/h is the target and holds
    assert abs(3.6 * r.attractor_estimate_ms - FOLD_KMH) < 0.1
    fc = r.fold_check
    assert fc is not None and fc["status"] == "success" and fc["agrees"]
    assert abs(fc["speed_kmh"] - FOLD_KMH) < 1e-3   # the continuation's own location (6 digits)
    # both agree, so the result is the exactly located fold
    assert r.nonlinear_critical_speed_ms == fc["speed_ms"] and r.method.startswith("fold of cycles")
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
    assert d["method"] == "fold of cycles (continuation), confirmed by attractors" and d["status"] == "success"
    assert d["nonlinear_critical_speed_kmh"] == pytest.approx(3.6 * d["nonlinear_critical_speed_ms"])
    lo, hi = d["nonlinear_bracket_ms"]
    assert lo < d["nonlinear_critical_speed_ms"] < hi and lo < d["attractor_estimate_ms"] < hi
    assert abs(d["linear_critical_speed_ms"] * 3.6 - 160.0) < 1e-3
    assert d["cost"]["simulated_s"] > 0 and d["cost"]["n_tests"] == len(d["attractors"])
    assert [s["seed"] for s in d["starts"]] == [0, 0, 1]
    with pytest.raises(dataclasses.FrozenInstanceError):
        survey_fine.nonlinear_critical_speed_ms = 0.0


def test_doubling_the_windows_moves_the_result_less_than_the_resolution(survey, survey_fine):
    opts = AttractorOptions(window_s=4.0)
    r2 = nonlinear_critical_speed(survey, resolution_ms=0.02, options=opts)
    assert r2.status.ok
    assert abs(r2.attractor_estimate_ms - survey_fine.attractor_estimate_ms) < 0.02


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


# --- the command line -----------------------------------------------------------------------------
def test_cli_prints_both_critical_speeds_and_exits_by_the_status():
    from typer.testing import CliRunner

    from railhopf.cli import app

    cli = CliRunner()
    r = cli.invoke(app, ["critical-speed", "--nonlinear", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    # --json is the result's to_dict(): the attractor search's keys, the linear speed among them
    assert d["method"].endswith("confirmed by attractors") and abs(d["linear_critical_speed_ms"] * 3.6 - 160.0) < 1e-3
    assert d["nonlinear_critical_speed_kmh"] == pytest.approx(FOLD_KMH, abs=1e-3)  # the fold, exactly
    lo, hi = d["nonlinear_bracket_ms"]
    assert hi - lo <= 0.1 * (1 + 1e-9) and lo - 0.1 <= FOLD_KMH / 3.6 <= hi + 0.1
    table = cli.invoke(app, ["critical-speed", "--nonlinear"])
    assert table.exit_code == 0 and "nonlinear critical speed" in table.stdout and "linear critical speed" in table.stdout
    # no hunting below the fold: computed, not found -> 3; a zero resolution is bad input -> 2
    assert cli.invoke(app, ["critical-speed", "--nonlinear", "--vmax", "150"]).exit_code == 3
    bad = cli.invoke(app, ["critical-speed", "--nonlinear", "--resolution", "0"])
    assert bad.exit_code == 2 and "--resolution" in bad.output


def test_a_process_pool_gives_the_thread_pools_table(survey, survey_fine):
    # the same tasks with the same inputs on spawned workers: bitwise the same attractors
    r = nonlinear_critical_speed(survey, resolution_ms=0.02, runner="processes")
    assert r.cost["runner"]["runner"] == "processes"
    assert r.attractors == survey_fine.attractors and r.bracket_ms == survey_fine.bracket_ms



def test_a_dask_cluster_gives_the_serial_table(survey):
    # the same tasks on a dask.distributed worker: one worker thread, so the search bisects as the
    # serial runner does and tests the same speeds from the same states: bitwise the same table
    distributed = pytest.importorskip("distributed")
    from railhopf.execution.runners import DaskRunner

    serial = nonlinear_critical_speed(survey, resolution_ms=0.5, runner="serial")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        runner = DaskRunner(client)
        r = nonlinear_critical_speed(survey, resolution_ms=0.5, runner=runner)
        executed = sum(client.run(lambda dask_worker: dask_worker.state.executed_count).values())
    assert r.status.ok and serial.status.ok, (r.message, serial.message)
    assert r.cost["runner"]["runner"] == "dask" and r.cost["runner"]["workers"] == 1
    # the work ran on the worker: one task per start, per chain's down-sweep, per ramp (no row)
    # and per refinement test
    refine = sum(row["stage"] == "refine" for row in r.attractors)
    assert executed >= len(r.starts) + len(r.chains) + refine > len(r.starts)
    assert r.attractors == serial.attractors and r.bracket_ms == serial.bracket_ms
    assert r.nonlinear_critical_speed_ms == serial.nonlinear_critical_speed_ms and r.method == serial.method
    # and the answer is survey2012's fold (the bracket, widened by the resolution, holds it)
    lo, hi = r.bracket_ms
    assert lo - 0.5 <= FOLD_KMH / 3.6 <= hi + 0.5

# --- the kind of attractor -----------------------------------------------------------------------------
def _roessler(c, opts):
    from railhopf.attractors.persistence import SpeedTask, run_speed

    m = get_model("rossler")
    return run_speed(SpeedTask(load_preset(model=m), c, tuple(m.lateral_state(1.0)), True, "start", opts, "y=1"))


def test_roessler_cycles_are_classified_with_their_period():
    opts = AttractorOptions(window_s=60.0)   # ten turns of the Roessler band per window
    r1, r2 = _roessler(2.5, opts), _roessler(3.5, opts)
    # a = b = 0.2: the cycle period-doubles at c ~ 2.83 (the model's description)
    assert (r1["verdict"], r1["motion"]) == ("persists", "periodic")
    assert (r2["verdict"], r2["motion"]) == ("persists", "period-2")
    # a period-2 cycle closes after two turns of the band, whose turn time changes by well under
    # 1 % between c = 2.5 and 3.5
    assert r2["period_s"] / r1["period_s"] == pytest.approx(2.0, rel=1e-2)


def test_roessler_chaos_is_told_by_its_lyapunov_exponent():
    r = _roessler(5.7, AttractorOptions(window_s=60.0, lyapunov_time_s=500.0))
    assert r["verdict"] == "persists" and r["motion"] == "chaotic"
    # the largest exponent of the Roessler attractor (a = b = 0.2, c = 5.7) is 0.0714 (Sprott,
    # Chaos and Time-Series Analysis, 2003); 0.015 covers the scatter of a 500-unit estimate
    assert abs(r["lyapunov_per_s"] - 0.0714) < 0.015


# --- the Cooperrider car from a recorded state ------------------------------------------------------
#: the car's (dytsi, straight) hunting carried to 55.998775 m/s as the search carries it: flange
#: start at 1.05 Vc, the down-sweep to 62.1337 m/s, then the ramp at 0.21801 m/s^2;
#: recorded with `python benchmarks/bench_nonlinear_critical_speed.py --record-state 56`
CAR_STATE_56 = (
    -3.782795983346394e-05, -0.009331523827058274, 9.849026917737716e-07, 5.496807585859865e-07,
    7.08214342808876e-06, -0.0024376634527287513, -3.762247716534124e-08, 3.69962493848907e-07,
    -0.00019608525781797157, 6.048327914373239e-05, -0.006974607323287626, 0.22765606353005038,
    1.1011728646301683e-06, -0.00014311616746628402, -0.0055967292169182455, 0.22804476418166808,
    6.616150674588236e-07, -1.0508818508339455e-05, -6.502009711321032e-05, 0.03170452070167077,
    -0.009878150558819205, -0.16455913325605293, 1.2991154980500178e-06, 6.288991482407889e-05,
    -0.009836528556514653, -0.16867372469427877, 7.390091321142891e-07, -8.00179803579516e-05,
    -0.0012552794115390819, 0.005971534467454695, -0.004200191647010553, 0.2245326880652058,
    7.839260449785481e-08, -0.004533945388572235, -9.499444223506609e-06, 0.0012014270131186515,
    -0.10384944246219806, 0.0048000955218606665, 0.01056419808786101, -0.003643575625700825,
    0.19460295976571065, 2.6709329234155084e-06, 0.0021211493663973093, -8.166620961488112e-06,
    0.00160498177388106, -0.08313747871013027, 0.004188017161472046, 0.014752145534155214,
    -0.008399793806820384, -0.07399294360920525, 9.861210854110555e-06, 0.015989235367813586,
    -3.391032957317636e-05, 0.014735918831524112, -0.3985453318858748, -0.0004739813531224607,
    0.2224025379296404, -0.007078628662091098, -0.09594444611235703, 2.557635978134833e-06,
    0.0007670453502858571, -2.496048166310207e-05, -0.0009337321072569671, -0.20192130173451728,
    -0.0011417277946310994, 0.12234151811333253,
)


@pytest.fixture(scope="module")
def car():
    return load_preset("dytsi", model=get_model("cooperrider-car"))


def _car_test(car, speed, mode):
    from railhopf.attractors.persistence import SpeedTask, run_speed

    return run_speed(SpeedTask(car, speed, CAR_STATE_56, False, mode, AttractorOptions(), "recorded"))


def test_car_hunts_at_55_5_with_dytsis_amplitude(car):
    # a sweep test (it stops once two windows agree): the refinement's 20 s would cost 4x more
    r = _car_test(car, 55.5, "sweep")
    assert r["verdict"] == "persists", r["reason"]
    # DYTSI's refinement from 56 m/s: steady at 55.5 m/s with max|y| 8.4898 mm; 0.5 %: the window
    # maxima of this non-periodic motion scatter by ~0.1 %, DYTSI's come from another path and
    # another integrator (BDF against DOP853, both rtol 1e-6)
    assert r["amplitude_m"] == pytest.approx(8.4897764406e-3, rel=5e-3)
    assert r["flange_contact"] is False and 0 < r["flange_clearance_m"] < 1e-3   # near, not at, a flange
    assert 4.6 < r["frequency_hz"] < 4.9


def test_car_hunting_dies_at_54_5(car):
    # DYTSI from 55 m/s: 3.7e-5 m at 54.5 m/s, i.e. gone; ours collapses within the observation
    r = _car_test(car, 54.5, "refine")
    assert r["verdict"] == "dies" and "collapsed" in r["reason"] and r["simulated_s"] < 20
