"""The nonlinear critical speed by attractors (railhopf.attractors): the envelope verdict on
sequences whose fate is known by construction, the starts in flange clearances (also from a
curving equilibrium), bad input, on survey2012 agreement with the fold of cycles by continuation
and independence of the window length and of the runner (threads, processes, a Dask cluster),
the command line, the kind of attractor on the Roessler system, and the Cooperrider car from
recorded states: against DYTSI on straight track and in its 1600 m curve, and its chaos at
62 m/s by the largest Lyapunov exponent. (The car's whole search and its timing are
benchmarks/bench_nonlinear_critical_speed.py, not a test.)"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

import railhopf as rh
from railhopf.attractors import (
    DEFAULT_STARTS,
    AttractorOptions,
    Start,
    envelope_verdict,
    nonlinear_critical_speed,
    trend_verdict,
)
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



def test_starts_in_a_curve_are_measured_from_the_curving_equilibrium(car):
    # DYTSI's 1600 m curve at 60 m/s: every wheelset sits 3.3-3.7 mm towards one flange, so its
    # clearance that way is the flange offset (8.845 mm) minus that, the other way plus it
    from railhopf.attractors.persistence import equilibrium

    p = car.replace(curve_radius=1600.0, cant=0.073399221302151)
    m = p.model
    found, x_eq = equilibrium(m, p, 60.0)
    wheelsets = [m.state_index(f"ws{i}.y") for i in range(1, 5)]
    assert found and np.all((3.2e-3 < x_eq[wheelsets]) & (x_eq[wheelsets] < 3.8e-3))
    d = Start("flange").displacement(m, p, x_eq)
    np.testing.assert_allclose(d[wheelsets], 0.95 * (8.845e-3 - x_eq[wheelsets]), rtol=1e-12)
    # a start measured from the centre line instead would put every wheelset 2.7-3.3 mm into its flange
    assert np.all(x_eq[wheelsets] + Start("flange").displacement(m, p)[wheelsets] > 8.845e-3 + 2.7e-3)
    for seed in range(1, 6):   # random sides: at most 95 % of the way to either flange
        y = x_eq[wheelsets] + Start("asymmetric", seed=seed).displacement(m, p, x_eq)[wheelsets]
        e = x_eq[wheelsets]
        assert np.all((y <= e + 0.95 * (8.845e-3 - e) + 1e-15) & (y >= e - 0.95 * (e + 8.845e-3) - 1e-15)), seed
    # on straight track the equilibrium is the centre: the same starts as without one
    found0, x0 = equilibrium(m, car, 60.0)
    for s in DEFAULT_STARTS:
        np.testing.assert_array_equal(s.displacement(m, car, x0), s.displacement(m, car))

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
    assert low["grazing_contact"] is True and low["grazing_clearance_m"] < 0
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
    integ = d["provenance"]["options"]["integrator"]   # what the tests ran with, not the None asked for
    assert integ["method"] == "DOP853" and integ["rtol"] == 1e-8 and integ["atol"] == 1e-11
    with pytest.raises(dataclasses.FrozenInstanceError):
        survey_fine.nonlinear_critical_speed_ms = 0.0


def test_a_default_top_below_the_hunting_is_raised_until_a_start_hunts(survey):
    """At 0.9 Vc = 40 m/s the survey wheelset does not hunt (its fold is at 43.48 m/s): the
    default top is raised (x1.5, to 60 m/s) and the bracket still holds the fold; without the
    raise, or with a top the user gave, the same range is a NOT_FOUND that says so."""
    o = AttractorOptions(vmax_factor=0.9)
    r = nonlinear_critical_speed(survey, options=o)
    assert r.status.ok, r.message
    lo, hi = r.bracket_ms
    assert lo <= 43.48083972 <= hi and hi - lo <= 0.1 + 1e-9
    assert "started at 60 m/s" in r.message and "default top speed 40 m/s" in r.message
    off = nonlinear_critical_speed(survey, options=dataclasses.replace(o, top_growth=1.0))
    assert off.status is Status.NOT_FOUND and "vmax=40 m/s" in off.message
    given = nonlinear_critical_speed(survey, vmax=40.0)
    assert given.status is Status.NOT_FOUND
    with pytest.raises(ParameterError, match="top_growth"):
        AttractorOptions(top_growth=0.5)


def test_doubling_the_windows_moves_the_result_less_than_the_resolution(survey, survey_fine):
    opts = AttractorOptions(window_s=4.0)
    r2 = nonlinear_critical_speed(survey, resolution_ms=0.02, options=opts)
    assert r2.status.ok
    assert abs(r2.attractor_estimate_ms - survey_fine.attractor_estimate_ms) < 0.02


def test_a_journal_resumes_an_interrupted_search_with_the_same_result(survey, survey_fine, tmp_path, monkeypatch):
    """Stopped by Ctrl-C after 12 tests, a search given a journal folder keeps them; run again
    with the folder it computes every other test and none of those 12, and gives the
    uninterrupted search's result. A changed parameter set reuses nothing; a file is no folder."""
    import functools

    import railhopf.attractors.search as S

    real = S.run_speed
    calls = []
    stop = [None]

    @functools.wraps(real)   # the same name: the journal's keys are those of the real function
    def counted(task):
        if stop[0] is not None and len(calls) >= stop[0]:
            raise KeyboardInterrupt
        calls.append(task.speed_ms)
        return real(task)

    monkeypatch.setattr(S, "run_speed", counted)
    fresh = nonlinear_critical_speed(survey, resolution_ms=0.02, runner="serial", journal=tmp_path / "fresh")
    n_fresh = len(calls)
    journal = tmp_path / "journal"
    calls.clear()
    stop[0] = 12
    with pytest.raises(KeyboardInterrupt):
        nonlinear_critical_speed(survey, resolution_ms=0.02, runner="serial", journal=journal)
    assert len(calls) == 12
    calls.clear()
    stop[0] = None
    r = nonlinear_critical_speed(survey, resolution_ms=0.02, runner="serial", journal=journal)
    assert len(calls) == n_fresh - 12 and r.cost["journal"]["reused_tasks"] > 0
    ref = survey_fine.to_dict()
    for got in (fresh.to_dict(), r.to_dict()):
        for k in ref:
            if k not in ("cost", "provenance"):
                assert got[k] == ref[k], k
    assert r.cost["n_tests"] == survey_fine.cost["n_tests"]
    calls.clear()
    again = nonlinear_critical_speed(survey, resolution_ms=0.02, journal=journal)   # threads: all from the journal
    assert again.bracket_ms == survey_fine.bracket_ms and not calls and again.cost["journal"]["computed_tasks"] == 0
    other = nonlinear_critical_speed(survey.replace(Kx=1.1 * survey.Kx), resolution_ms=0.02, journal=journal)
    assert other.cost["journal"]["reused_tasks"] == 0
    (tmp_path / "f").write_text("")
    with pytest.raises(ParameterError, match="is a file, not a folder"):
        nonlinear_critical_speed(survey, journal=tmp_path / "f")
    with pytest.raises(ParameterError, match="an empty path would be the current folder"):
        nonlinear_critical_speed(survey, journal="")
    with pytest.raises(ParameterError, match="cannot create or write that folder"):
        nonlinear_critical_speed(survey, journal=tmp_path / "f" / "below")


def test_serial_bisection_and_threaded_trisection_bracket_the_same_fold(survey, survey_fine):
    # one worker bisects, two trisect: different speeds are tested, yet both brackets (widened by
    # the resolution) hold the continuation's fold
    r = nonlinear_critical_speed(survey, resolution_ms=0.02, runner="serial")
    assert r.status.ok and r.cost["runner"]["runner"] == "serial"
    fold = survey_fine.fold_check["speed_ms"]
    for res in (r, survey_fine):
        lo, hi = res.bracket_ms
        assert lo - 0.02 <= fold <= hi + 0.02


def test_every_hunting_start_is_a_chain_and_chains_ending_on_one_cycle_are_refined_once(survey_fine):
    """survey2012's three starts all hunt on its one symmetric cycle: each is carried down as a
    chain of its own, the three end their sweeps on that periodic cycle at the same speed, so only
    the first is refined and the others name it."""
    rows = {c["chain"]: c for c in survey_fine.chains}
    assert set(rows) == {"small", "flange", "asymmetric:1"}
    assert rows["small"]["refined"] and rows["small"]["same_attractor_as"] is None
    assert rows["small"]["starts"] == ["small", "flange", "asymmetric:1"]
    for name in ("flange", "asymmetric:1"):
        assert rows[name]["same_attractor_as"] == "small" and not rows[name]["refined"]
    sweeps = {r["chain"] for r in survey_fine.attractors if r["stage"] == "sweep"}
    refined = {r["chain"] for r in survey_fine.attractors if r["stage"] == "refine"}
    assert sweeps == set(rows) and refined and all(c.startswith("small@") for c in refined)


def test_the_lowest_death_is_cross_examined_from_the_other_paths_states(survey):
    """Between its fold (156.53 km/h) and its Hopf point (160 km/h) survey2012 has two stable
    motions, rest and the hunting cycle. A path whose state at 158 km/h lies near rest dies there;
    the cross-examination tests the other paths' states at that speed: the one on the cycle
    persists, and that path comes back with its bracket top moved down to 158 km/h. A path whose
    ramp did not get down to that speed is not tested; when every state dies, the lowest path
    counts the states that confirmed its death."""
    from railhopf.attractors.search import _cross_examine
    from railhopf.execution.runners import managed_runner

    v = 158.0 / 3.6
    cycle = rh.simulate(survey, v, (8e-3, 0.0, 0.0, 0.0), 20.0).final_state   # the 9.37 mm flange cycle
    rest = np.array([1e-6, 0.0, 0.0, 0.0])
    assert float(np.max(np.abs(rh.simulate(survey, v, cycle, 4.0).states[:, 0]))) > 9e-3  # on the cycle

    def path(name, hi, lo, speed, x):
        return {"name": name, "hi": hi, "lo": lo, "lo_tested": True, "ramp": {"speeds_ms": np.array([speed]),
                                                                             "states": np.array([x], float)}}

    paths = [path("near-rest", v + 0.2, v, v, rest), path("cycle", v + 0.6, v + 0.3, v, cycle),
             path("stopped-above", v + 0.6, v + 0.4, v + 0.3, cycle)]
    records = []
    with managed_runner("serial") as run:
        revived = _cross_examine(run, survey, paths, AttractorOptions(), 10.0, records, 0.2)
        assert revived is paths[1] and paths[1]["hi"] == v and not paths[1]["lo_tested"]
        assert paths[1]["ramp"] is None and paths[1]["gallop"] == 0.2 and not paths[1]["finished"]  # carried anew
        assert [(name, r["verdict"]) for name, r in records] == [("cycle", "persists")]
        both_rest = [path("a", v + 0.2, v, v, rest), path("b", v + 0.6, v + 0.3, v, rest)]
        assert _cross_examine(run, survey, both_rest, AttractorOptions(), 10.0, records, 0.2) is None
    assert both_rest[0]["examined_by"] == 1 and records[-1][0] == "b" and records[-1][1]["verdict"] == "dies"


def test_a_path_that_died_above_another_paths_lowest_hunting_is_left():
    """Only a constant-speed death from the path's own ramp leaves a path: one after the sweep's
    jump in speed (the path's lower end before its first refinement test) does not."""
    from railhopf.attractors.search import _leave_beaten

    def path(hi, lo, at_speed, tested=True):
        return {"hi": hi, "lo": lo, "lo_tested": tested, "lo_at_speed": at_speed, "finished": False}

    paths = [path(55.2, 55.1, True), path(56.7, 56.4, True), path(57.8, 57.5, False), path(56.0, 55.9, True),
             path(56.9, 56.5, True, tested=False)]
    _leave_beaten(paths)
    assert [q["finished"] for q in paths] == [False, True, False, True, False]
    assert paths[1]["bounded"] and "bounded" not in paths[0]


def test_the_vehicles_pair_gives_the_envelope_of_a_tight_integration(car):
    """The search integrates a vehicle with RK45 at rtol 1e-6 (cheaper where the contact table
    holds the steps short): over 1 s of the car's non-periodic hunting at 56 m/s its envelope is
    that of DOP853 at rtol 1e-10 to 1e-5 (benchmarks/bench_vehicle_integrators.py --envelope:
    within 1.3e-6 on the car's hunting at 56-110 m/s over 4 s)."""
    from railhopf.simulation import IntegratorOptions

    integ = AttractorOptions().integrator_for(car.model)
    assert integ.method == "RK45" and AttractorOptions().integrator_for(rh.load_preset("survey2012").model).method == "DOP853"
    lat = car.model.lateral_index
    y = rh.simulate(car, 56.0, CAR_STATE_56, 1.0, options=integ).states[:, lat]
    y_ref = rh.simulate(car, 56.0, CAR_STATE_56, 1.0, options=IntegratorOptions(rtol=1e-10, atol=1e-13)).states[:, lat]
    assert y.max() == pytest.approx(y_ref.max(), rel=1e-5) and y.min() == pytest.approx(y_ref.min(), rel=1e-5)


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


def test_cli_journal_resumes_and_belongs_to_nonlinear(tmp_path):
    from typer.testing import CliRunner

    from railhopf.cli import app

    cli = CliRunner()
    args = ["critical-speed", "--nonlinear", "--json", "--journal", str(tmp_path / "j")]
    first, second = (json.loads(cli.invoke(app, args).stdout) for _ in range(2))
    assert first["cost"]["journal"]["computed_tasks"] > 0 and first["cost"]["journal"]["reused_tasks"] == 0
    assert second["cost"]["journal"]["computed_tasks"] == 0
    assert second["nonlinear_bracket_ms"] == first["nonlinear_bracket_ms"]
    bad = cli.invoke(app, ["critical-speed", "--journal", str(tmp_path / "j")])
    assert bad.exit_code == 2 and "--journal belong to --nonlinear" in bad.output


def test_a_process_pool_gives_the_thread_pools_table(survey, survey_fine, tmp_path):
    # the same tasks with the same inputs on spawned workers: bitwise the same attractors; with a
    # journal the workers store their chains' tests in it and a second run computes nothing
    r = nonlinear_critical_speed(survey, resolution_ms=0.02, runner="processes", journal=tmp_path)
    assert r.cost["runner"]["runner"] == "processes"
    assert r.attractors == survey_fine.attractors and r.bracket_ms == survey_fine.bracket_ms
    again = nonlinear_critical_speed(survey, resolution_ms=0.02, runner="serial", journal=tmp_path)
    assert again.attractors == survey_fine.attractors and again.cost["journal"]["computed_tasks"] == 0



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
    opts = AttractorOptions(window_s=60.0, path_window_s=60.0)   # ten turns of the Roessler band per window
    r1, r2 = _roessler(2.5, opts), _roessler(3.5, opts)
    # a = b = 0.2: the cycle period-doubles at c ~ 2.83 (the model's description)
    assert (r1["verdict"], r1["motion"]) == ("persists", "periodic")
    assert (r2["verdict"], r2["motion"]) == ("persists", "period-2")
    # a period-2 cycle closes after two turns of the band, whose turn time changes by well under
    # 1 % between c = 2.5 and 3.5
    assert r2["period_s"] / r1["period_s"] == pytest.approx(2.0, rel=1e-2)


def test_roessler_chaos_is_told_by_its_lyapunov_exponent():
    r = _roessler(5.7, AttractorOptions(window_s=60.0, path_window_s=60.0, lyapunov_time_s=500.0))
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
    # another integrator (BDF against RK45, both rtol 1e-6)
    assert r["amplitude_m"] == pytest.approx(8.4897764406e-3, rel=5e-3)
    assert r["grazing_contact"] is False and 0 < r["grazing_clearance_m"] < 1e-3   # near, not at, a flange
    assert 4.6 < r["frequency_hz"] < 4.9


def test_car_hunting_dies_at_54_5(car):
    # DYTSI from 55 m/s: 3.7e-5 m at 54.5 m/s, i.e. gone; ours collapses within the observation
    r = _car_test(car, 54.5, "refine")
    assert r["verdict"] == "dies" and "collapsed" in r["reason"] and r["simulated_s"] < 20


# --- the car in DYTSI's 1600 m curve -----------------------------------------------------------------
#: the car (dytsi) in DYTSI's 1600 m curve (cant 0.0734 rad), its hunting carried to 44.99993 m/s as the
#: search carries it: flange start at 60 m/s from the curving equilibrium, the down-sweep in 1.065 m/s
#: steps to 46.160 m/s, the ramp at 0.05323 m/s^2; recorded with `python benchmarks/
#: bench_nonlinear_critical_speed.py --radius 1600 --cant 0.073399221302151 --vmax 60 --record-state 45`
CURVE_STATE_45 = (
    0.08704186254237094, -4.876549357538341e-05, -0.0023188178705646446, 7.639512829880977e-06,
    -0.050975730512053126, -0.001187249156941714, 3.481235741889642e-07, 5.110756871043256e-05,
    -7.000591239241403e-06, -0.00012916076244474736, 0.00457578710976924, 0.026515186039536977,
    -0.00010877640447548104, 0.00010792824558086092, -0.0044574753424205475, 0.028753376148339074,
    6.47414417429825e-06, 9.440162841520208e-05, 6.474414943498762e-06, 0.006061021514626131,
    0.005839468418165924, 0.029587920495834502, -0.00010645930213957987, 0.00012931964597108438,
    -0.0034682365108177115, 0.019052168672161383, 7.577445872416187e-06, 4.134114735586695e-05,
    0.0002102221198780453, 0.0026386568328393505, 0.0030502592002571768, 0.028297887603604313,
    -4.3166416579217736e-07, 0.0023803925165314017, -9.174742247193481e-06, -0.00114972127636671,
    -0.03238728494745851, -0.00023960128331924977, 0.004700395511589937, 0.0021935533329010873,
    0.020625905752431485, -4.078328471976677e-05, -0.10201572415938524, -2.074675245539239e-05,
    0.004529947291634761, -0.005418673416335179, 0.0007538812433910797, 0.008649936194286535,
    0.004174437539913701, 0.01922611465890511, -2.0713396319502573e-06, 0.00044355488178668986,
    -6.350725949341429e-06, 0.00013049581188294006, -0.07861352933864209, -0.0005535972487487099,
    -0.01883164216403553, 0.003236737281024643, 0.03957162400075595, 3.536555498293263e-05,
    -0.10846281984981399, -1.4910447000558043e-05, 0.0037800153863204672, -0.030962713858794826,
    0.0009238294096921582, -0.007825251511071952,
)


#: the same hunting carried on to 39.99955 m/s (the sweep's lowest hunting 45.096 m/s, then the ramp at
#: 0.05323 m/s^2); recorded with the same command and `--record-state 40`
CURVE_STATE_40 = (
    0.04596208791098779, -0.0009291346816109559, -0.00162517763894647, 6.574053506055827e-06,
    -0.025850731636357368, 0.00012172185452804164, -6.374474283844374e-08, 1.214865260096309e-05,
    5.602676170987594e-06, -2.5483883989208185e-05, 0.00403997717242253, 0.0028485967371841615,
    -6.307918273340273e-05, -3.0498251622886954e-05, -0.0022309519444605325, 0.004840312180701088,
    5.722807450949479e-06, -9.036716033146586e-05, 1.8728133698267773e-05, 0.0020756498728586033,
    0.004318542283188577, 0.008123369620957917, -6.271028045282122e-05, -0.00018991464547632393,
    -0.002009761939019792, 0.003818718435451268, 4.93238152145279e-06, -6.646172922849287e-05,
    9.958413094296604e-05, 0.0010145690175470004, 0.0033182345493050613, 0.00704915201850152,
    1.4496299231922731e-05, -0.1135763465039954, -1.4865640803273904e-05, 0.011075450334313246,
    -0.043754729732892454, -0.0007452337209354164, 0.004750778624870956, 0.0026543043298638564,
    -0.0007943568581619207, -9.237917531356153e-06, 0.1434536037913909, -1.4320163179733508e-05,
    -0.004168943957639429, -0.017510852821807595, 0.0005018285458684603, 0.006886876686789217,
    0.0035800841339683523, 0.0051159153584506845, 6.532726839465564e-05, 0.061372976066618026,
    -1.64976939073834e-05, 0.0013547428930566797, -0.04944497764198534, -0.0007673763885833982,
    -0.004408634305119361, 0.0029299677448563354, 0.007732132478422804, 8.720299388919261e-05,
    0.0729429649390508, -1.364424520357908e-05, 0.004838851256235054, -0.022810181601150233,
    0.0006562570900112907, 0.0013718945350316102,
)


#: the car (dytsi, straight) on its non-periodic hunting at 62 m/s: flange start at 1.05 Vc, the
#: down-sweep to 62.134 m/s, a ramp at 0.218 m/s^2 to 62 m/s, a sweep test there; the final state of
#: that test, recorded with `python benchmarks/bench_nonlinear_critical_speed.py --classify 66,62,58 --json F`
CAR_STATE_62 = (
    -0.00014708482327030148, -0.007102489501043924, 1.2243621381300915e-06, -1.0857494668863066e-06,
    5.8693222640840296e-05, -0.0013246777436609388, 5.1193666172113635e-08, -5.067950622612498e-06,
    -0.00016601413358421089, -0.004813646625312083, -0.011349692834645781, 0.01586212079059024,
    2.375088730360767e-06, -2.603342424070265e-05, -0.009334516240240766, 0.016534033766112417,
    -9.191210885517205e-06, 3.8375060341197585e-05, -0.0007890113615155218, 0.020000618104221955,
    -0.0014254760875582965, -0.350776000156534, -1.7328761649540997e-06, -3.663603483497276e-05,
    -0.0006592819736141433, -0.34078230700521595, -3.889168579140791e-06, 0.0005063583082800593,
    -0.0009488047161566815, -0.01914188584800128, -0.007815072427299084, 0.08209653622580208,
    9.562477978231819e-07, 0.002202335203083537, -2.5685909107234776e-05, 0.0011160608309069937,
    -0.5029390387554222, 0.003821875708988551, 0.20954558266129036, -0.007078371544410637,
    0.044685118657592046, -6.419214116036823e-06, -0.013257362679720152, -2.7548216669424967e-05,
    -0.003542436669975579, -0.23094397367853717, 0.0018903629568752585, 0.11373382531409904,
    -0.002933226198284225, -0.2507293766595194, -6.654288070035869e-07, 0.015946746151030467,
    -8.709138171011182e-06, 0.008195816374328103, -0.028485227249826123, -0.004034598388704207,
    0.04774805597337345, -0.002371053300397739, -0.19782253941040392, 3.0620121227243544e-06,
    -0.0049300467244242354, -4.786893808243205e-06, -0.006251405974333465, -0.012308107033943106,
    -0.003394768452027272, 0.03620582169042284,
)


def _dytsi_curve():
    from pathlib import Path

    ref = json.loads((Path(__file__).resolve().parents[1] / "benchmarks" / "dytsi_reference.json").read_text())
    return ref["curve"], {r["speed_ms"]: r for r in ref["curve"]["runs"]}


def test_car_in_the_curve_hunts_at_a_millimetre_down_to_dytsis_bracket(car):
    """DYTSI's curve runs (from rest through its 20 s curve entry, then 20 s) hunt at 45 m/s (ws1
    1.0219 mm about its mean) and not at 40 m/s (2e-7 m): mm-size hunting ends in (40, 45] m/s.
    railhopf's attractor carried down from 60 m/s, tested with a 1 mm hunting threshold: it
    persists at 45 m/s at DYTSI's size and falls below 1 mm by 44 m/s (the search's 44.96 m/s,
    docs/benchmarks.md), inside DYTSI's bracket."""
    from railhopf.attractors.persistence import SpeedTask, run_speed

    curve, runs = _dytsi_curve()
    p = car.replace(curve_radius=curve["radius_m"], cant=curve["cant_rad"])
    mm = AttractorOptions(hunting_threshold_m=1e-3)
    osc = [r["ws1_osc_m"] for v, r in sorted(runs.items()) if v >= 40]
    assert osc[0] < 1e-6 and min(osc[1:]) > 1e-3   # DYTSI's bracket, as recorded
    at45 = run_speed(SpeedTask(p, 45.0, CURVE_STATE_45, False, "sweep", mm, "recorded"))
    assert at45["verdict"] == "persists" and at45["motion"] == "periodic", at45["reason"]
    # about the curving offset (3.397 mm), not about the track centre
    assert at45["equilibrium_y_m"] == pytest.approx(3.3966e-3, rel=1e-3)
    # max|y - y_eq| here, max|y - mean y| in DYTSI's: the two differ by the cycle's asymmetry
    # (railhopf's own max|y - mean y| on this cycle is 1.0344 mm, 1.2 % above DYTSI's, whose run
    # comes from another start after 40 s); 3 %
    assert at45["amplitude_m"] == pytest.approx(runs[45.0]["ws1_osc_m"], rel=3e-2)
    assert 4.4 < at45["frequency_hz"] < 4.6 and at45["grazing_contact"] is False
    at44 = run_speed(SpeedTask(p, 44.0, CURVE_STATE_45, False, "refine", mm, "recorded"))
    assert at44["verdict"] == "dies" and "below the death level 0.001 m" in at44["reason"]


def test_car_in_the_curve_hunts_below_dytsis_bracket_once_hunting(car):
    """Why the search's default (0.1 mm) carries hunting below DYTSI's bracket: at 40 m/s the
    curving equilibrium (stable there but for the wheels' 283 Hz bounce) and a 0.32 mm hunting
    cycle coexist. From DYTSI's own state at the end of its 40 m/s entry railhopf's test dies at
    once, as DYTSI's run settles (2e-7 m); from the hunting carried down from 45 m/s it persists."""
    from railhopf.attractors.persistence import SpeedTask, run_speed

    curve, runs = _dytsi_curve()
    p = car.replace(curve_radius=curve["radius_m"], cant=curve["cant_rad"])
    entry = tuple(runs[40.0]["entry_state"][n] for n in p.model.state_names)
    rest = run_speed(SpeedTask(p, 40.0, entry, False, "sweep", AttractorOptions(), "dytsi entry"))
    assert rest["verdict"] == "dies" and rest["amplitude_m"] < 1e-5 and rest["simulated_s"] == 2.0
    hunt = run_speed(SpeedTask(p, 40.0, CURVE_STATE_40, False, "sweep", AttractorOptions(), "recorded"))
    assert hunt["verdict"] == "persists" and hunt["motion"] == "periodic", hunt["reason"]
    # measured 0.3230 mm at 4.110 Hz, steady to 1e-3 between windows; 5 mm from any flange
    assert 0.30e-3 < hunt["amplitude_m"] < 0.35e-3 and 4.0 < hunt["frequency_hz"] < 4.2
    assert hunt["grazing_clearance_m"] > 4e-3



def test_a_windows_envelope_is_its_oscillation_when_that_is_below_the_threshold():
    from railhopf.attractors.persistence import _window_envelope

    t = np.linspace(0.0, 2.0, 2001)
    none = np.array([])
    ripple = 1e-3 + 4e-4 + 1e-5 * np.sin(20 * t)           # at rest 0.4 mm off y_eq = 1 mm
    assert _window_envelope(ripple, none, 1e-3, 1e-4) == pytest.approx(1e-5, rel=1e-6)
    cycle = 1e-3 + 2e-3 * np.sin(20 * t)                   # hunting about y_eq
    assert _window_envelope(cycle, none, 1e-3, 1e-4) == pytest.approx(2e-3, rel=1e-6)
    lean = 1e-3 + 5e-4 + 2e-3 * np.sin(20 * t)             # hunting with a lean: its far side
    assert _window_envelope(lean, none, 1e-3, 1e-4) == pytest.approx(2.5e-3, rel=1e-6)
    # the located extrema between samples count as samples: one 0.2 mm above the ripple makes
    # its half range 0.105 mm, hunting size, and the envelope the far side's 0.6 mm
    assert _window_envelope(ripple, np.array([1e-3 + 4e-4 + 2e-4]), 1e-3, 1e-4) == pytest.approx(6e-4, rel=1e-9)


def test_car_at_rest_off_the_curving_equilibrium_is_not_hunting(car):
    """Carried down from its 0.32 mm cycle at 40 m/s in DYTSI's 1600 m curve, the car comes to rest
    0.11-0.13 mm off the equilibrium Newton finds (another quasi-static position, near the table's
    contact-point jumps): measured from that equilibrium its envelope would stay above the 0.1 mm
    threshold at every speed down to vmin (the search's NOT_FOUND before); its oscillation is
    below it, so the test dies."""
    from railhopf.attractors.persistence import SpeedTask, run_speed

    p = car.replace(curve_radius=1600.0, cant=0.073399221302151)
    x = CURVE_STATE_40
    for v in (37.0, 34.0, 30.0, 25.0, 20.0, 20.0):   # each dies in its first 2 s window
        x = run_speed(SpeedTask(p, v, tuple(x), False, "sweep", AttractorOptions(), "carried"))["x_final"]
    r = run_speed(SpeedTask(p, 20.0, tuple(x), False, "refine", AttractorOptions(), "carried"))
    off = (r["lateral_min_m"] - r["equilibrium_y_m"], r["lateral_max_m"] - r["equilibrium_y_m"])
    assert 1.0e-4 < off[0] < off[1] < 1.7e-4, off           # the whole window beyond the threshold
    assert r["verdict"] == "dies" and r["amplitude_m"] == pytest.approx(0.5 * (off[1] - off[0]), rel=1e-9)
    assert r["amplitude_m"] < 0.5e-4 and "below the death level 0.0001 m" in r["reason"]


def test_car_in_the_curve_without_an_equilibrium(car):
    """Above 72 m/s in the curve (cant deficiency > 2.5 m/s^2) Newton finds no curving
    equilibrium: a top speed there is a status, not a search about the track centre; a test at
    such a speed measures the envelope about the middle of its first window, never about 0."""
    from railhopf.attractors.persistence import SpeedTask, equilibrium, run_speed

    p = car.replace(curve_radius=1600.0, cant=0.073399221302151)
    r = nonlinear_critical_speed(p, vmax=75.0)
    assert r.status is Status.NOT_FOUND and "no equilibrium at vmax=75 m/s" in r.message and not r.attractors
    found, x72 = equilibrium(p.model, p, 72.0)
    assert found and not equilibrium(p.model, p, 74.0)[0]
    t = run_speed(SpeedTask(p, 74.0, tuple(x72), False, "sweep", AttractorOptions(lyapunov_method="off"), "x"))
    assert t["equilibrium_found"] is False
    # the first window (the car then derails: a wheelset beyond its contact table)
    assert 6.5e-3 < t["equilibrium_y_m"] < 7.5e-3 and t["envelope_m"][0] < 1e-3

# --- the car's non-periodic hunting: chaos by the largest Lyapunov exponent ------------------------------
def test_car_chaos_at_62_by_one_tangent_vector_and_by_two_trajectories(car):
    """The tangent method (J v by a difference quotient) against two nearby trajectories of the
    compiled integrator (no derivative at all), from the same state, start vector and norm, over
    2 s of the car's non-periodic hunting at 62 m/s (rtol 1e-10 for both: the separation, 1e-6
    of the state scales, must stay far above the integration error). Measured 2.3299 and 2.3178
    1/s: the two agree to 0.5 % of the total growth; 0.05 1/s is 4x that."""
    from railhopf.simulation.lyapunov import lyapunov_exponents

    kw = dict(renormalisation_interval=0.2, alignment_intervals=0, rtol=1e-10, atol=1e-13)
    t = lyapunov_exponents(car, 62.0, CAR_STATE_62, 2.0, method="tangent", **kw)
    s = lyapunov_exponents(car, 62.0, CAR_STATE_62, 2.0, method="separation", separation=1e-6, **kw)
    assert t.status.ok and s.status.ok, (t.message, s.message)
    assert t.largest_per_s > 1.0   # strongly growing: a test with teeth
    assert t.largest_per_s == pytest.approx(s.largest_per_s, abs=0.05)
    # both end on nearly the same unit direction (in state scales), the one that grows fastest:
    # cosine 0.977 measured (the finite separation's own nonlinearity and integration error)
    w = car.model.x_scale(car)[0]
    assert np.linalg.norm(t.direction / w) == pytest.approx(1.0, rel=1e-12)
    assert abs(np.dot(t.direction / w, s.direction / w)) > 0.95


def test_car_non_periodic_hunting_at_62_is_classified_chaotic(car):
    # the search's own classification (tangent method, the car's tolerances) over 10 s: the
    # benchmark's 20-100 s estimates at 62-64 m/s are 1.6-2.7 1/s by all three estimates
    from railhopf.attractors.persistence import SpeedTask, run_speed

    o = AttractorOptions(lyapunov_time_s=10.0)
    assert o.lyapunov_for(car.model) == "tangent"
    r = run_speed(SpeedTask(car, 62.0, CAR_STATE_62, False, "sweep", o, "recorded"))
    assert r["verdict"] == "persists" and r["motion"] == "chaotic", (r["motion"], r["lyapunov_per_s"])
    assert 1.0 < r["lyapunov_per_s"] < 4.0
    off = run_speed(SpeedTask(car, 62.0, CAR_STATE_62, False, "sweep",
                              dataclasses.replace(o, lyapunov_method="off"), "recorded"))
    assert off["motion"] == "non-periodic" and math.isnan(off["lyapunov_per_s"])
