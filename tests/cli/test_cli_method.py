"""``railhopf simulate --method``: the integrator is chosen on the command line, recorded in the
provenance, and a wrong name is a one-line error naming the allowed ones."""

import json

import numpy as np
from typer.testing import CliRunner

from railhopf.cli import app

runner = CliRunner()


def _final(method):
    r = runner.invoke(app, ["simulate", "--speed", "150", "--duration", "2", "--rtol", "1e-10", "--atol", "1e-13",
                            "--method", method, "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["provenance"]["options"]["method"] == method
    return d


def test_simulate_with_rk45_agrees_with_dop853_and_records_it():
    a, b = _final("DOP853"), _final("RK45")
    xa, xb = (np.asarray(list(d["final_state"].values()) if isinstance(d["final_state"], dict) else d["final_state"], float) for d in (a, b))
    # two methods at rtol 1e-10 on the survey wheelset (switches located by both): their
    # final states differ by the global error, ~1e-8 of the state scale
    assert np.abs(xa - xb).max() <= 1e-7 * np.abs(xa).max()
    assert a["n_rhs"] != b["n_rhs"]  # and they are two methods


def test_an_unknown_method_is_a_one_line_error():
    r = runner.invoke(app, ["simulate", "--speed", "150", "--duration", "0.1", "--method", "rk4"])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "RK45" in lines[0] and "DOP853" in lines[0]


def test_nonlinear_top_speed_and_threshold_reach_the_search():
    """--top and --threshold of critical-speed --nonlinear are the search's vmax and hunting
    threshold (recorded in its provenance); the survey's answer stays the fold."""
    r = runner.invoke(app, ["critical-speed", "--nonlinear", "--top", "200", "--threshold", "2e-3", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    prov = d["provenance"]["options"]
    assert abs(prov["vmax_ms"] - 200 / 3.6) < 1e-9 and prov["hunting_threshold_m"] == 2e-3
    assert abs(d["nonlinear_critical_speed_kmh"] - 156.531) < 1e-3
    bad = runner.invoke(app, ["critical-speed", "--top", "200"])
    assert bad.exit_code == 2 and "--nonlinear" in bad.output
