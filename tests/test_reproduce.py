"""railhopf reproduce: end-to-end quick run, caching, claims logic, honest 'not checked'."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from scipy.optimize import brentq
from typer.testing import CliRunner

from railhopf.cli import app
from railhopf.report import NOT_AVAILABLE, VERDICTS, ReproduceOptions, reproduce
from railhopf.report.claims import check_claims, trend, verdict_of
from railhopf.report.engine import Progress, Stage, StageOutcome, run_stage

from helpers import rhs_python, survey

LINEAR_STAGES = ("linear", "linear_sensitivity", "linear_map")


def independent_critical_speed_kmh(params) -> float:
    """Vc from the plain-Python model of tests/helpers.py: a finite-difference Jacobian at x = 0
    and numpy eigenvalues, root of the spectral abscissa by Brent. Shares no code with railhopf."""

    def abscissa(V):
        h = 1e-7  # central differences on |y| << delta, where the model is smooth: error ~h^2
        J = np.empty((4, 4))
        for j in range(4):
            e = np.zeros(4)
            e[j] = h
            J[:, j] = (rhs_python(params, V, e) - rhs_python(params, V, -e)) / (2 * h)
        return np.linalg.eigvals(J).real.max()

    grid = np.linspace(5.0, 150.0, 146)
    vals = [abscissa(v) for v in grid]
    k = next(i for i in range(len(grid) - 1) if vals[i] < 0 <= vals[i + 1])
    return brentq(abscissa, grid[k], grid[k + 1], xtol=1e-10) * 3.6


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce_quick")
    t0 = time.perf_counter()
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(out), "--json"])
    return out, res, time.perf_counter() - t0


def test_quick_end_to_end(quick_run):
    out, res, seconds = quick_run
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads(res.stdout) == summary  # --json prints summary.json's content and nothing else
    assert (out / "report.html").is_file()
    # the linear numbers against an independent computation (plain-Python model, FD Jacobian);
    # 1e-3 km/h: FD error ~1e-9 relative plus Brent tolerances, far below
    p = survey()
    assert summary["linear_critical_speed_kmh"] == pytest.approx(independent_critical_speed_kmh(p), abs=1e-3)
    ya = independent_critical_speed_kmh(p.with_variant("yang-ahmadian"))
    assert summary["linear_critical_speed_yang_ahmadian_kmh"] == pytest.approx(ya, abs=1e-3)
    assert summary["gyroscopic_shift_kmh"] == pytest.approx(summary["linear_critical_speed_kmh"] - ya, abs=2e-3)
    # every claim has its three fields and an allowed verdict; the claims are all there
    ids = {c["id"] for c in summary["claims"]}
    assert {"vc_160", "gyroscopic", "kr", "delta_results", "delta_conclusion", "cy_raises_vc", "ky_raises_vc",
            "kx_raises_vc", "kx_vs_cy", "conicity", "conicity_most_sensitive"} <= ids
    for c in summary["claims"]:
        assert c["verdict"] in VERDICTS and c["claim"] and c["evidence"]
    # figures listed in the summary exist, each with the CSV it was drawn from
    for f in summary["figures"]:
        assert (out / f["path"]).is_file()
        if f["data"]:
            assert (out / f["data"]).is_file()
    # every stage is accounted for with a status and, if unusable, a reason
    for st in summary["stages"]:
        assert st["status"] in ("computed", "cached", "not available", "failed")
        if st["status"] in ("not available", "failed"):
            assert st["reason"]


def test_quick_run_methods_agree(quick_run):
    """The nonlinear numbers of the three methods, as they arrive in summary.json, agree where they
    must: this catches a wrong key, unit or sweep direction in the plumbing."""
    out, res, _ = quick_run
    s = json.loads((out / "summary.json").read_text())
    status = {st["stage"]: st["status"] for st in s["stages"]}
    for name in ("bifurcation", "continuation", "averaging"):
        assert status[name] in ("computed", "cached"), f"stage {name}: {status[name]}"
    step = 20.0  # the quick Fig 5 grid step [km/h]
    vnl_bf, vnl_cont = s["nonlinear_critical_speed_bruteforce_kmh"], s["nonlinear_critical_speed_kmh"]
    # the down-sweep's last hunting speed brackets the fold from above, within one grid step
    assert vnl_bf - step <= vnl_cont <= vnl_bf + 1e-6
    assert vnl_cont < s["linear_critical_speed_kmh"]  # survey2012 is subcritical (averaging says so too)
    assert s["hopf_type"] == "subcritical"
    for v in ("180", "220"):
        # the same stable cycle: brute force converges to rtol 1e-3 of its amplitude, shooting to 1e-9
        assert s["amplitude_m_at_kmh"][v] == pytest.approx(s["continuation_amplitude_m_at_kmh"][v], rel=5e-3)


def test_quick_run_fold_and_counts(quick_run):
    """The fold study ran and agrees with the brute-force studies within their (coarse) step; the
    command line's tally of a rerun (every stage cached) is summary.json's."""
    out, res, _ = quick_run
    s = json.loads((out / "summary.json").read_text())
    check, = s["checks"]
    assert check["id"] == "vnl_fold_vs_bruteforce"
    assert check["part_verdicts"] == {"fig5": "supported", "studies": "supported"}
    assert "change not resolved" not in {c["id"]: c for c in s["claims"]}["cy_raises_vc"]["evidence"]
    rerun = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(out)])
    assert rerun.exit_code == 0, rerun.output
    cc = s["claim_counts"]
    line = (f"summary: {cc['n_claims']} claims ({cc['n_statements']} statements: "
            + ", ".join(f"{n} {v}" for v, n in cc["statements"].items()) + ")")
    assert line in rerun.output.replace("\n", " ")


def test_claims_without_their_stage_are_not_checked(tmp_path):
    """Only the linear stages run: every amplitude claim says 'not checked' and no nonlinear number
    appears (null), while the purely linear claims are decided."""
    res = reproduce(survey(), tmp_path, options=ReproduceOptions(quick=True, only=("linear", "linear_sensitivity")))
    claims = {c.id: c for c in res.claims}
    for cid in ("kr", "delta_results", "delta_conclusion", "cy_raises_vc", "ky_raises_vc", "kx_raises_vc",
                "conicity"):
        assert claims[cid].parts["amplitude"] is None
        assert claims[cid].verdict in ("not checked", "contradicted")
        assert claims[cid].part_verdicts["amplitude"] == "not checked"
    assert claims["fig4_averaging"].verdict == "not checked"
    assert claims["gyroscopic"].verdict == "supported" and claims["kx_vs_cy"].verdict == "supported"
    s = res.summary
    for k in ("nonlinear_critical_speed_kmh", "nonlinear_critical_speed_bruteforce_kmh",
              "nonlinear_critical_speed_averaging_kmh", "grazing_speed_kmh", "hopf_type"):
        assert s[k] is None
    assert s["amplitude_m_at_kmh"] == {} and s["averaging_amplitude_m_at_kmh"] == {}


def test_rerun_is_cached_and_changed_parameter_recomputes(tmp_path):
    p = survey()
    opts = ReproduceOptions(quick=True, only=LINEAR_STAGES)
    r1 = reproduce(p, tmp_path, options=opts)
    assert [o.status for o in r1.outcomes] == ["computed"] * 3
    t0 = time.perf_counter()
    r2 = reproduce(p, tmp_path, options=opts)
    assert time.perf_counter() - t0 < 5.0  # loads JSON and PNG copies only
    assert [o.status for o in r2.outcomes] == ["cached"] * 3
    assert r2.key_numbers == r1.key_numbers
    # a deleted output is restored from the cache copy, byte for byte
    fig = tmp_path / "figures" / "linear_stability.png"
    data = fig.read_bytes()
    fig.unlink()
    reproduce(p, tmp_path, options=opts)
    assert fig.read_bytes() == data
    # one changed parameter: every stage that uses the parameters is recomputed, with new numbers
    p2 = p.replace(Kx=1.2e6)
    r3 = reproduce(p2, tmp_path, options=opts)
    assert [o.status for o in r3.outcomes] == ["computed"] * 3
    assert r3.key_numbers["linear_critical_speed_kmh"] == pytest.approx(independent_critical_speed_kmh(p2), abs=1e-3)
    assert r3.outcome("linear").key != r1.outcome("linear").key


def test_stage_key_depends_only_on_its_inputs(tmp_path):
    """Options of one stage do not enter another's key; upstream keys do."""
    from railhopf.report.engine import stage_key

    st = Stage("s", "s", lambda ctx: {}, depends=("u",))
    p = survey()
    k = stage_key(st, p, {"n": 1}, {"u": "a", "other": "x"})
    assert stage_key(st, p, {"n": 1}, {"u": "a", "other": "y"}) == k  # an unrelated stage changed
    assert stage_key(st, p, {"n": 1}, {"u": "b"}) != k                # its upstream changed
    assert stage_key(st, p, {"n": 2}, {"u": "a"}) != k                # its grid changed
    assert stage_key(st, p.replace(delta=0.01), {"n": 1}, {"u": "a"}) != k


def test_missing_upstream_and_failing_stage_are_reported(tmp_path):
    prog = Progress()
    miss = Stage("m", "missing upstream", lambda ctx: {"x": 1.0}, depends=("u",))
    oc = run_stage(miss, survey(), {}, {}, {}, tmp_path, prog)
    assert oc.status == NOT_AVAILABLE and "needs stage 'u'" in oc.reason and oc.result == {}

    def broken_import(ctx):  # a stage that cannot import what it uses is a bug: failed, not "not available"
        import railhopf.no_such_module  # noqa: F401

    oc = run_stage(Stage("i", "import", broken_import), survey(), {}, {}, {}, tmp_path, prog)
    assert oc.status == "failed" and "ModuleNotFoundError" in oc.reason

    def boom(ctx):
        raise FloatingPointError("overflow in step")

    oc = run_stage(Stage("b", "boom", boom), survey(), {}, {}, {}, tmp_path, prog)
    assert oc.status == "failed" and "FloatingPointError: overflow in step" in oc.reason
    assert not list(tmp_path.glob(".cache/b-*.json"))  # a failure is not cached: the next run tries again


def test_an_interrupted_stage_resumes_from_its_work_folder_which_goes_once_it_is_stored(tmp_path):
    """A stage keeps its finished pieces in ctx.work_dir(): a run stopped inside it (Ctrl-C) keeps
    them, the next run takes them, and the folder is removed once the stage's result is cached.
    Without the cache there is no work folder: everything is recomputed."""
    prog = Progress()
    computed = []

    def pieces(ctx, stop_at=None):
        w = ctx.work_dir()
        total = 0
        for i in range(4):
            f = w / f"{i}.txt"
            if f.is_file():
                total += int(f.read_text())
                continue
            if i == stop_at:
                raise KeyboardInterrupt
            computed.append(i)
            f.write_text(str(10 * i))
            total += 10 * i
        return {"total": total}

    with pytest.raises(KeyboardInterrupt):
        run_stage(Stage("w", "work", lambda ctx: pieces(ctx, stop_at=2)), survey(), {}, {}, {}, tmp_path, prog)
    assert computed == [0, 1] and sorted(p.name for p in (tmp_path / ".cache" / "work-w").iterdir()) == ["0.txt", "1.txt"]
    oc = run_stage(Stage("w", "work", pieces), survey(), {}, {}, {}, tmp_path, prog)
    assert oc.status == "computed" and oc.result == {"total": 60} and computed == [0, 1, 2, 3]
    assert not (tmp_path / ".cache" / "work-w").exists()
    seen = []
    run_stage(Stage("n", "no cache", lambda ctx: seen.append(ctx.work_dir()) or {}), survey(), {}, {}, {}, tmp_path,
              prog, use_cache=False)
    assert seen == [None]


def _outcome(name, result):
    return StageOutcome(name, name, "computed", "", result, (), "k", 0.0)


def test_claims_follow_the_evidence():
    """Synthetic evidence: the verdicts must follow it (and the clearance claims must disagree)."""
    p = survey()
    f = [0.5, 1.0, 2.0]
    lin = {"studies": {n: {"factors": f, "critical_speed_kmh": v, "range_kmh": [min(v), max(v)]} for n, v in {
        "Kr": [160, 160, 160], "delta": [160, 160, 160], "Cy": [158, 160, 163], "Ky": [150, 160, 180],
        "Kx": [124, 160, 219], "conicity": [227, 160, 117]}.items()},
        "elasticity": {"Kr": 0.0, "delta": 0.0, "Cy": 0.016, "Ky": 0.13, "Kx": 0.41, "conicity": -0.48}}
    amp = {"Kr": [0.012, 0.011, 0.010], "delta": [0.006, 0.011, 0.020], "Cy": [0.011, 0.011, 0.011],
           "Ky": [0.012, 0.011, 0.010], "Kx": [0.013, 0.011, 0.009], "conicity": [0.005, 0.011, 0.02]}
    studies = {"reference_speed_kmh": 200.0, "studies": {
        n: {"values": [getattr(p, n) * x for x in f], "factors": f, "amplitude_m": a,
            "nonlinear_critical_speed_kmh": None} for n, a in amp.items()}}
    outcomes = {"linear_sensitivity": _outcome("linear_sensitivity", lin), "studies": _outcome("studies", studies)}
    v = {c.id: c.verdict for c in check_claims(p, outcomes)}
    assert v["kr"] == "supported"
    assert v["delta_results"] == "supported" and v["delta_conclusion"] == "contradicted"
    assert v["cy_raises_vc"] == "contradicted"  # Vc rises, amplitude flat
    # one verdict per statement: the Vc part of the clearance conclusion holds, its amplitude part does not
    pv = {c.id: c.part_verdicts for c in check_claims(p, outcomes)}
    assert pv["delta_conclusion"] == {"vc": "supported", "amplitude": "contradicted"}
    assert pv["cy_raises_vc"] == {"vc": "supported", "amplitude": "contradicted"}
    assert v["kx_raises_vc"] == "supported" and v["conicity"] == "supported"
    assert v["kx_vs_cy"] == "supported" and v["conicity_most_sensitive"] == "supported"
    assert v["vc_160"] == "not checked" and v["fig4_averaging"] == "not checked"


def test_verdict_and_trend_rules():
    assert verdict_of({"a": True, "b": True}) == "supported"
    assert verdict_of({"a": False, "b": False}) == "contradicted"
    assert verdict_of({"a": True, "b": False}) == "contradicted"  # a false statement is never "partly supported"
    assert verdict_of({"a": True, "b": None}) == "not checked"  # half a claim is not a verdict
    assert verdict_of({"a": None}) == "not checked"
    assert trend([1, 2, 3], [1.0, 1.001, 1.002], 0.02) == "flat"
    assert trend([3, 1, 2], [3.0, 1.0, 2.0], 0.02) == "up"
    assert trend([1, 2, 3], [1.0, 2.0, 1.0], 0.02) == "mixed"


def test_cli_bad_input_is_one_line_error(tmp_path):
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(tmp_path), "--only", "linaer"])
    assert res.exit_code == 2
    assert "did you mean 'linear'" in res.output


def test_progress_bars_add_up():
    """The CLI's overall bar reaches exactly its total after the last stage, whatever each stage
    reported in between (a stage that reports nothing, one that overshoots)."""
    from railhopf.cli.reproduce_cmd import RichProgress
    from railhopf.report.stages import STAGES

    prog = RichProgress(STAGES, enabled=False)
    with prog:
        for i, st in enumerate(STAGES):
            prog.start_stage(i, len(STAGES), st)
            if i % 2:
                prog.update(3, 2)  # overshoot is clipped to the stage's share
            prog.end_stage(StageOutcome(st.name, st.title, "computed", "", {}, (), "k", 0.0))
    task = prog.bar.tasks[prog.overall]
    assert task.completed == pytest.approx(task.total) == pytest.approx(sum(s.weight for s in STAGES))


def test_cache_keeps_the_most_recent_results_per_stage(tmp_path):
    from railhopf.report.engine import CACHE_KEEP

    def fn(ctx):
        ctx.csv("x", [{"n": ctx.options["n"]}], "x")
        return {"n": ctx.options["n"]}

    st, other = Stage("s", "s", fn), Stage("s_other", "s_other", fn)
    run_stage(other, survey(), {"n": -1}, {}, {}, tmp_path, Progress())
    for n in range(CACHE_KEEP + 3):
        run_stage(st, survey(), {"n": n}, {}, {}, tmp_path, Progress())
    assert len(list(tmp_path.glob(".cache/s-*.json"))) == CACHE_KEEP
    assert len([p for p in tmp_path.glob(".cache/s-*") if p.is_dir()]) == CACHE_KEEP
    assert len(list(tmp_path.glob(".cache/s_other-*.json"))) == 1  # another stage's results are untouched
    # the newest is still a hit and the output file is what that run wrote
    oc = run_stage(st, survey(), {"n": CACHE_KEEP + 2}, {}, {}, tmp_path, Progress())
    assert oc.status == "cached" and oc.result == {"n": CACHE_KEEP + 2}
