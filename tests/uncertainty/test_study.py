"""run_uq end to end: the result record, failures, resume after a kill, runners, convergence."""

from __future__ import annotations

import json
import math
import threading

import numpy as np
import pytest
from scipy import stats

from railhopf.errors import ConfigError, ParameterError
from railhopf.results import Status, dumps
from railhopf.uncertainty import PCEOptions, UQOptions, UQStatus, convergence_study, run_uq

from .problems import ishigami, ishigami_exact, ishigami_inputs

# critical speed of a toy model [m/s]: linear in two normal inputs, so V ~ N(mu, sd) exactly
SPEC = {"parameters": {"Kx": {"dist": "normal", "mean": 1.0, "std": 0.1},
                       "Ky": {"dist": "normal", "mean": 2.0, "std": 0.2}}}
MU, SD = 40.0 + 10.0 * 1.0 + 5.0 * 2.0, math.hypot(10.0 * 0.1, 5.0 * 0.2)


def linear(values):
    return 40.0 + 10.0 * values["Kx"] + 5.0 * values["Ky"], "success"


def test_result_record_has_the_documented_keys_and_is_json():
    res = run_uq(linear, SPEC, "lhs", 400, seed=1, quantity="critical_speed_ms", threshold=58.0)
    d = json.loads(dumps(res))
    for key in ("quantity", "method", "n_samples", "n_failed", "mean", "std", "quantiles", "p_exceed",
                "mean_ci", "std_ci", "quantiles_ci", "p_exceed_ci", "samples", "status", "provenance"):
        assert key in d, key
    assert d["quantity"] == "critical_speed_ms" and d["method"] == "lhs" and d["n_samples"] == 400
    assert set(d["quantiles"]) == {"5", "50", "95"}
    assert len(d["samples"]["x"]) == 400 and d["samples"]["status"] == ["success"] * 400
    assert d["p_exceed_ci"]["method"] == "wilson" and d["status"] == "success"
    # the statistics against the exact N(MU, SD): each 95 % interval covers the truth
    assert res.mean_ci.covers(MU) and res.std_ci.covers(SD)
    assert res.quantiles_ci["95"].covers(MU + SD * stats.norm.ppf(0.95))
    assert res.p_exceed_ci.covers(stats.norm.cdf((58.0 - MU) / SD))


def test_exceedance_interval_covers_the_truth_in_most_runs():
    # 60 independent MC studies of n = 100: the truth P(V < 58) = 0.0786 lies in the Wilson
    # interval in about 95 % of them; misses ~ Binomial(60, 0.05): mean 3, sd 1.7; accept <= 8
    truth = stats.norm.cdf((58.0 - MU) / SD)
    misses = sum(not run_uq(linear, SPEC, "mc", 100, seed=s, threshold=58.0).p_exceed_ci.covers(truth)
                 for s in range(60))
    assert misses <= 8


def test_failed_samples_are_recorded_counted_and_excluded():
    def flaky(values):
        if values["Kx"] > 1.15:
            return math.nan, "diverged"          # a failure status
        if values["Ky"] < 1.7:
            return math.inf, "success"           # success but non-finite: also a failure
        return linear(values)

    res = run_uq(flaky, SPEC, "mc", 500, seed=4)
    x = res.samples
    diverged = x[:, 0] > 1.15
    nonfinite = ~diverged & (x[:, 1] < 1.7)
    assert res.n_failed == int(diverged.sum() + nonfinite.sum()) > 0
    assert res.status is UQStatus.PARTIAL
    assert res.to_dict()["status_counts"] == {"diverged": int(diverged.sum()), "non_finite": int(nonfinite.sum()),
                                              "success": int(500 - res.n_failed)}
    good = ~(diverged | nonfinite)
    # exactly the mean of the successful samples (1e-12: summation order)
    assert res.mean == pytest.approx(np.mean(40 + 10 * x[good, 0] + 5 * x[good, 1]), rel=1e-12)
    # nothing succeeded: no statistics, status says so
    none = run_uq(lambda v: (0.0, "newton_failed"), SPEC, "mc", 10, seed=1)
    assert none.status is UQStatus.FAILED and none.n_failed == 10 and math.isnan(none.mean)
    # a PCE left with too few successful samples for any degree is a FAILED result, not an exception
    few = run_uq(lambda v: linear(v) if v["Kx"] < 0.9 else (math.nan, "diverged"), SPEC, "pce", 16, seed=1)
    assert few.status is UQStatus.FAILED and any("could not be fitted" in n for n in few.notes)


class Killed(RuntimeError):
    pass


@pytest.mark.parametrize("runner", [None, "threads"])
def test_resume_after_an_interrupted_run_gives_the_same_result(tmp_path, runner):
    reference = run_uq(linear, SPEC, "sobol", 64, seed=2, threshold=58.0)
    calls = {"n": 0}
    lock = threading.Lock()

    def dies_after_k(values, k=25):
        with lock:
            if calls["n"] >= k:
                raise Killed("simulated kill")
            calls["n"] += 1
        return linear(values)

    with pytest.raises(Killed):
        run_uq(dies_after_k, SPEC, "sobol", 64, seed=2, threshold=58.0, store=tmp_path, runner=runner, workers=2)
    lines = (tmp_path / "points.jsonl").read_text().splitlines()
    assert len(lines) == 25  # every finished sample was on disk before the kill (threads: in any order)
    # without resume=True the folder is refused rather than mixed
    with pytest.raises(ConfigError, match="--resume"):
        run_uq(linear, SPEC, "sobol", 64, seed=2, store=tmp_path)
    # a different study in the same folder is refused too
    with pytest.raises(ConfigError, match="entries that differ: seed"):
        run_uq(linear, SPEC, "sobol", 64, seed=3, store=tmp_path, resume=True)
    counted = {"n": 0}

    def counting(values):
        counted["n"] += 1
        return linear(values)

    resumed = run_uq(counting, SPEC, "sobol", 64, seed=2, threshold=58.0, store=tmp_path, resume=True,
                     runner=runner, workers=2)
    assert counted["n"] == 64 - 25 and resumed.n_resumed == 25
    a, b = reference.to_dict(), resumed.to_dict()
    a.pop("stats"), b.pop("stats")
    assert a == b  # bit-identical statistics, samples and statuses


def test_threads_give_the_same_result_as_serial():
    a = run_uq(ishigami, ishigami_inputs(), "mc", 300, seed=5).to_dict()
    b = run_uq(ishigami, ishigami_inputs(), "mc", 300, seed=5, runner="threads", workers=2).to_dict()
    assert a["stats"]["runner"] == {"runner": "serial", "workers": 1}
    assert b["stats"]["runner"] == {"runner": "threads", "workers": 2}
    a.pop("stats"), b.pop("stats")
    assert a == b


def test_pce_method_by_quadrature_gives_the_ishigami_moments_and_indices():
    opts = UQOptions(pce=PCEOptions(fit="quadrature", degree=12))
    res = run_uq(ishigami, ishigami_inputs(), "pce", None, seed=1, threshold=0.0, options=opts)
    exact = ishigami_exact()
    assert res.n_samples == 13 ** 3 and res.n_failed == 0
    # 1e-3 as in the PCE tests (degree-12 truncation error ~1e-5, measured)
    assert res.mean == pytest.approx(exact["mean"], abs=1e-3)
    assert res.std == pytest.approx(math.sqrt(exact["var"]), abs=1e-3)
    assert res.sensitivity.method == "pce"
    for k in ("x1", "x2", "x3"):
        assert res.sensitivity.first_order[k] == pytest.approx(exact["S1"][k], abs=1e-3)
        assert res.sensitivity.total[k] == pytest.approx(exact["ST"][k], abs=1e-3)
    # P(Ishigami < 0) from 2^20 direct Monte Carlo samples: 0.1620 (se 4e-4); the interval of
    # the 20000 surrogate samples covers it
    assert res.p_exceed_ci.low < 0.1620 < res.p_exceed_ci.high
    assert math.isnan(res.mean_ci.low) and any("no interval for the mean" in n for n in res.notes)


def test_pce_method_by_regression_has_intervals_that_cover_the_exact_moments():
    # g = exp(Kx / 2) (1 + 0.3 Ky^2), Kx ~ N(1, 0.1), Ky ~ N(2, 0.2), independent: closed-form
    # moments from E[exp(tX)] = exp(t mu + t^2 s^2 / 2) and the normal's 2nd and 4th moments
    def g(v):
        return math.exp(0.5 * v["Kx"]) * (1 + 0.3 * v["Ky"] ** 2), "success"

    e1, e2 = math.exp(0.5 + 0.125 * 0.01), math.exp(1 + 0.5 * 0.01)
    m2, m4 = 4.04, 16 + 6 * 4 * 0.04 + 3 * 0.04 ** 2
    mean = e1 * (1 + 0.3 * m2)
    var = e2 * (1 + 0.6 * m2 + 0.09 * m4) - mean ** 2
    res = run_uq(g, SPEC, "pce", 64, seed=3, options=UQOptions(n_boot=100))
    # a smooth function of two inputs: the fit is near exact (LOO error < 1e-10, measured 1e-13),
    # so mean and std agree to 1e-8 relative, and the refit intervals contain them
    assert res.pce.error < 1e-10
    assert res.mean == pytest.approx(mean, rel=1e-8) and res.std == pytest.approx(math.sqrt(var), rel=1e-8)
    assert res.mean_ci.method == "bootstrap-refit" and res.mean_ci.low <= mean <= res.mean_ci.high
    assert res.std_ci.low <= math.sqrt(var) <= res.std_ci.high


def test_failed_quadrature_nodes_fall_back_to_regression_with_a_note():
    def fails_at_one_corner(values):
        if values["Kx"] > 1.2 and values["Ky"] > 2.4:
            return math.nan, "max_steps"
        return linear(values)

    opts = UQOptions(pce=PCEOptions(fit="quadrature", degree=4))
    res = run_uq(fails_at_one_corner, SPEC, "pce", None, seed=0, options=opts)
    assert res.n_samples == 25 and res.n_failed > 0
    assert res.pce.fit == "regression" and any("quadrature nodes failed" in n for n in res.notes)
    # the linear model is still represented exactly by the remaining nodes (1e-9: rounding)
    assert res.mean == pytest.approx(MU, rel=1e-9) and res.std == pytest.approx(SD, rel=1e-9)


def test_bad_study_arguments_are_errors_naming_the_value():
    with pytest.raises(ParameterError, match=r"method='qmc' is unknown"):
        run_uq(linear, SPEC, "qmc", 64)
    with pytest.raises(ParameterError, match=r"n_samples=None must be an integer >= 2"):
        run_uq(linear, SPEC, "mc")
    with pytest.raises(ParameterError, match=r"n_samples=100 must be a power of two"):
        run_uq(linear, SPEC, "sobol", 100)
    with pytest.raises(ParameterError, match=r"exceed_side='under' is unknown"):
        UQOptions(exceed_side="under")
    with pytest.raises(ParameterError, match=r"n_samples=100: with PCEOptions\(fit='quadrature'\)"):
        run_uq(linear, SPEC, "pce", 100, options=UQOptions(pce=PCEOptions(fit="quadrature", degree=2)))
    correlated = {**SPEC, "correlation": {"names": ["Kx", "Ky"], "matrix": [[1.0, 0.5], [0.5, 1.0]]}}
    assert run_uq(linear, correlated, "mc", 8).n_failed == 0  # sampling handles the copula
    with pytest.raises(ParameterError, match="polynomial chaos needs independent inputs"):
        run_uq(linear, correlated, "pce", 64)
    with pytest.raises(TypeError, match="must return \\(value, status\\)"):
        run_uq(lambda v: 3.0, SPEC, "mc", 4)


def test_lhs_and_sobol_converge_faster_than_monte_carlo():
    # smooth functions on U(0,1)^3. Additive f: LHS removes the whole variance of an additive
    # function from the error of the mean (Stein 1987), so its rmse falls like n^-1.5; a
    # scrambled Sobol' net gives ~n^-1.5 on smooth integrands (Owen 1997); MC gives n^-0.5.
    spec = {"parameters": {n: {"dist": "uniform", "low": 0.0, "high": 1.0} for n in "abc"}}

    def additive(v):
        return np.exp(v["a"]) + np.sin(2 * v["b"]) + v["c"] ** 3, "success"

    exact_mean = (math.e - 1) + (1 - math.cos(2)) / 2 + 0.25
    exact_var = ((math.e ** 2 - 1) / 2 - (math.e - 1) ** 2) + (0.5 - math.sin(4) / 8 - ((1 - math.cos(2)) / 2) ** 2) \
        + (1 / 7 - 1 / 16)
    c = convergence_study(additive, spec, [64, 128, 256, 512, 1024], methods=("mc", "lhs", "sobol"),
                          replicates=16, seed=1, vectorized=True, reference=(exact_mean, math.sqrt(exact_var)))
    # slopes from 16 replicates at 5 sizes scatter by about +-0.1 (measured): bands of 0.15-0.3
    assert -0.65 < c.mean_slope["mc"] < -0.35
    assert c.mean_slope["lhs"] < -1.2
    assert c.mean_slope["sobol"] < -1.2
    assert c.std_slope["sobol"] < -0.9  # the std needs f^2, not additive: QMC still beats MC
    assert c.mean_rmse["sobol"][-1] < 0.01 * c.mean_rmse["mc"][-1]

    def interacting(v):
        return np.exp(v["a"] * v["b"]) + np.sin(2 * v["b"] + v["c"]), "success"

    c2 = convergence_study(interacting, spec, [64, 128, 256, 512, 1024], methods=("mc", "sobol"),
                           replicates=16, seed=2, vectorized=True)
    assert -0.65 < c2.mean_slope["mc"] < -0.35
    assert c2.mean_slope["sobol"] < -1.2 and c2.std_slope["sobol"] < -0.9


def test_pce_converges_faster_than_qmc_on_a_smooth_function():
    spec = {"parameters": {n: {"dist": "uniform", "low": 0.0, "high": 1.0} for n in "abc"}}

    def interacting(v):
        return np.exp(v["a"] * v["b"]) + np.sin(2 * v["b"] + v["c"]), "success"

    c = convergence_study(interacting, spec, [32, 64, 128, 256], methods=("sobol", "pce"), replicates=4, seed=1,
                          vectorized=True)
    # spectral convergence: measured slope about -5 for the mean, against about -1.7 for Sobol'
    assert c.mean_slope["pce"] < -3 and c.mean_rmse["pce"][-1] < 0.01 * c.mean_rmse["sobol"][-1]


def test_status_enum_and_toml_file_are_accepted(tmp_path):
    # evaluate may return railhopf.results.Status; its code is recorded
    res = run_uq(lambda v: (1.0, Status.SUCCESS if v["Kx"] < 1.0 else Status.MAX_STEPS), SPEC, "mc", 200, seed=1)
    assert set(res.sample_status) == {"success", "max_steps"} and res.n_failed == res.sample_status.count("max_steps")
    path = tmp_path / "uq.toml"
    path.write_text('[parameters.Kx]\ntolerance = "±10 %"\nnominal = 2.0\n', encoding="utf-8")
    res = run_uq(lambda v: (v["Kx"], "success"), path, "sobol", 1024, seed=1)
    # uniform on [1.8, 2.2]: mean 2, std 0.4 / sqrt(12); 1e-5 is far above a 1024-point net's error
    assert res.mean == pytest.approx(2.0, abs=1e-5) and res.std == pytest.approx(0.4 / math.sqrt(12), rel=1e-3)


def test_sample_info_is_kept_with_the_sample_and_resumed(tmp_path):
    """evaluate may return (value, status, info): the info is stored with the sample, given back
    per sample in row order, and a resumed run reads it from the store."""
    from railhopf.uncertainty.evaluation import evaluate_samples, info_counts

    def tagged(values):
        v, st = linear(values)
        return v, st, {"start": "warm" if values["Kx"] > 1.0 else "hopf"}

    x = np.array([[0.9, 2.0], [1.1, 2.0], [1.2, 2.0]])
    ev = evaluate_samples(tagged, ["Kx", "Ky"], x, store=tmp_path)
    assert [i["start"] for i in ev.infos] == ["hopf", "warm", "warm"]
    assert info_counts(ev.infos, "start") == {"hopf": 1, "warm": 2}
    again = evaluate_samples(linear, ["Kx", "Ky"], x, store=tmp_path, resume=True)
    assert again.n_resumed == 3 and again.infos == ev.infos
    res = run_uq(tagged, SPEC, "lhs", 8, seed=1)
    assert len(res.sample_info) == 8 and all(i["start"] in ("warm", "hopf") for i in res.sample_info)
    assert run_uq(linear, SPEC, "lhs", 4, seed=1).sample_info == (None,) * 4


class _PicklingRunner:
    """A stand-in for the process runner, in this process: every task goes through pickle (as
    to a worker) and runs at once; it reports itself as 'processes', so the samples are chunked."""

    workers = 2

    def submit(self, fn, arg):
        import pickle

        from railhopf.execution.runners import _Done

        return _Done(fn, pickle.loads(pickle.dumps(arg)))

    def wait_first(self, futures):
        futures = list(futures)
        return futures[:1], futures[1:]

    def close(self, cancel=False):
        pass

    def describe(self):
        return {"runner": "processes", "workers": 2}


def _tagged_linear(values):  # module level: picklable
    v, st = linear(values)
    return v, st, {"kx_above_1": values["Kx"] > 1.0}


def test_chunked_samples_on_process_runners_give_the_same_result(tmp_path):
    """On the process and Dask runners samples travel in chunks (MAX_CHUNK at most, 1/8 of a
    worker's share): the same values, statuses and infos in row order as one by one; a kill
    inside a chunk still stores the samples of the chunk finished before it."""
    from railhopf.uncertainty.evaluation import MAX_CHUNK, chunk_size, evaluate_samples

    assert chunk_size("serial", 1, 10_000) == chunk_size("threads", 2, 10_000) == 1
    assert chunk_size("processes", 2, 32768) == MAX_CHUNK and chunk_size("dask", 2, 256) == 16
    assert chunk_size("processes", 2, 10) == 1
    x = np.column_stack([np.linspace(0.5, 1.5, 200), np.full(200, 2.0)])
    ref = evaluate_samples(_tagged_linear, ["Kx", "Ky"], x)
    ev = evaluate_samples(_tagged_linear, ["Kx", "Ky"], x, runner=_PicklingRunner())
    assert ev.runner["chunk"] == 12  # 200 // (8 x 2)
    np.testing.assert_array_equal(ev.values, ref.values)
    assert ev.statuses == ref.statuses and ev.infos == ref.infos
    calls = {"n": 0}

    def dies_after_k(values, k=30):  # 30: inside the third chunk of 12
        if calls["n"] >= k:
            raise Killed("simulated kill")
        calls["n"] += 1
        return linear(values)

    class Local(_PicklingRunner):  # the closure cannot be pickled: run the chunks unpickled
        def submit(self, fn, arg):
            from railhopf.execution.runners import _Done

            return _Done(fn, arg)

    with pytest.raises(Killed):
        evaluate_samples(dies_after_k, ["Kx", "Ky"], x, runner=Local(), store=tmp_path)
    assert len((tmp_path / "points.jsonl").read_text().splitlines()) == 30
    again = evaluate_samples(linear, ["Kx", "Ky"], x, runner=Local(), store=tmp_path, resume=True)
    assert again.n_resumed == 30
    np.testing.assert_array_equal(again.values, ref.values)
