"""`railhopf continue` and `railhopf stability-map`: the JSON is result.to_dict() with the keys
the issue names, files are written, bad input is a one-line error with exit code 2."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app
from railhopf.continuation import continue_hunting

runner = CliRunner()


def run(*args):
    return runner.invoke(app, list(args))


def test_continue_json_has_the_issue_keys_and_equals_the_api(tmp_path):
    r = run("continue", "--vmin", "100", "--vmax", "260", "--unit", "kmh", "--json",
            "--csv", str(tmp_path / "b.csv"), "--plot", str(tmp_path / "b.png"))
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    for k in ("hopf_speed_kmh", "hopf_type", "folds", "grazing", "nonlinear_critical_speed_kmh", "branch"):
        assert k in d
    assert d["hopf_type"] in ("subcritical", "supercritical")
    for item in d["folds"] + d["grazing"]:
        assert set(("speed_kmh", "max_abs_lateral_m", "period_s")) <= set(item)
    assert set(d["branch"][0]) == {"speed_kmh", "max_abs_lateral_m", "period_s", "stable"}
    # the CLI prints the API's result: the same numbers from a direct call
    br = continue_hunting(rh.load_preset("survey2012"), vmin=100 / 3.6, vmax=260 / 3.6)
    assert d["nonlinear_critical_speed_kmh"] == pytest.approx(br.nonlinear_critical_speed_kmh, rel=1e-12)
    assert len(d["branch"]) == br.values.size
    assert (tmp_path / "b.png").stat().st_size > 1000
    assert (tmp_path / "b.csv").read_text().splitlines()[0].startswith("speed_ms,speed_kmh,max_abs_lateral_m")


def test_continue_from_simulation_and_bad_input():
    r = run("continue", "--from-simulation", "200", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["start"] == "simulation"
    bad = run("continue", "--param", "Kxx", "--speed", "150")
    assert bad.exit_code == 2 and "Kx" in bad.output
    bad = run("continue", "--from-simulation", "300")
    assert bad.exit_code == 2 and "start_value" in bad.output


def test_continue_symmetric_follows_the_half_period_equations():
    """--symmetric: the same branch on the half-period equations (the JSON says which), the fold
    equal to the full-period one's from the API to 1e-9."""
    r = run("continue", "--symmetric", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["stats"]["equations"] == "half-period" and d["provenance"]["options"]["symmetric"] is True
    br = continue_hunting(rh.load_preset("survey2012"), vmin=100 / 3.6, vmax=260 / 3.6)
    assert br.stats["equations"] == "full-period"
    assert d["nonlinear_critical_speed_kmh"] == pytest.approx(br.nonlinear_critical_speed_kmh, rel=1e-9)
    shown = run("continue", "--symmetric")
    assert shown.exit_code == 0 and "(half-period equations, single shooting)" in " ".join(shown.output.split()), shown.output


def test_stability_map_json(tmp_path):
    r = run("stability-map", "--param", "Kx", "--range", "0.8e6:1.2e6", "--n", "2", "--json",
            "--plot", str(tmp_path / "m.png"))
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert [row["value"] for row in d["rows"]] == [0.8e6, 1.2e6]
    for row in d["rows"]:
        assert row["nonlinear_critical_speed_kmh"] <= row["hopf_speed_kmh"]
    assert (tmp_path / "m.png").stat().st_size > 1000
    bad = run("stability-map", "--param", "Kx", "--range", "2e6:1e6")
    assert bad.exit_code == 2 and "--range" in bad.output


def test_continue_plot_with_brute_force_overlay(tmp_path):
    r = run("continue", "--plot", str(tmp_path / "b.svg"), "--brute-force", "180,240")
    assert r.exit_code == 0, r.output
    svg = (tmp_path / "b.svg").read_text()
    assert "simulation (brute force)" in svg  # the overlay's legend entry is drawn
    bad = run("continue", "--plot", str(tmp_path / "c.png"), "--brute-force", "abc")
    assert bad.exit_code == 2 and "--brute-force" in bad.output


def test_continue_switch_prints_the_switched_branch_and_its_origin():
    """--switch pitchfork: the JSON is the new branch's to_dict(), equal to switch_branch on the API's
    branch, with the point it came from in stats; no point to switch at is exit code 3."""
    args = ("continue", "--model", "cycle-pitchfork", "--from-simulation", "-0.3", "--vmin", "-0.4", "--vmax", "0.2")
    r = run(*args, "--switch", "pitchfork", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["start"] == "branch_point" and d["stats"]["symmetry"] == "spatio-temporal"
    assert d["stats"]["switched_from"]["kind"] == "branch_point"
    assert abs(d["stats"]["switched_from"]["speed_ms"]) < 1e-8  # the pitchfork at mu = 0
    br = continue_hunting(rh.load_preset(model="cycle-pitchfork"), vmin=-0.4, vmax=0.2, start="simulation",
                          start_value=-0.3)
    nb = rh.continuation.switch_branch(br, br.branch_points[0])
    assert [row["max_abs_lateral_m"] for row in d["branch"]] == pytest.approx(list(nb.max_abs_lateral_m), rel=1e-12)
    r = run(*args, "--switch", "period-doubling")
    assert r.exit_code == 3 and "no located period doubling" in r.output
    bad = run(*args, "--switch", "torus")
    assert bad.exit_code == 2 and "pitchfork, period-doubling" in bad.output


def test_continue_reports_where_the_flange_first_contacts():
    """The summary's flange contact: on survey2012 the first contact is the grazing point, and a
    cycle is in contact exactly when its max|y| exceeds the flange clearance delta (one wheelset:
    the overlap is max|y| - delta, computed here from the branch's own amplitudes)."""
    r = run("continue", "--vmin", "100", "--vmax", "260", "--unit", "kmh", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    fc, delta = d["grazing_contact"], d["grazing_level_m"]
    assert fc["first_contact_speed_kmh"] == pytest.approx(d["grazing"][0]["speed_kmh"], rel=1e-15)
    assert fc["n_cycles_in_contact"] == sum(b["max_abs_lateral_m"] > delta for b in d["branch"]) > 0
    assert fc["n_cycles"] == len(d["branch"])
    free = [delta - b["max_abs_lateral_m"] for b in d["branch"] if b["max_abs_lateral_m"] <= delta]
    assert fc["min_clearance_m"] == pytest.approx(min(free), rel=1e-12)
    text = run("continue", "--vmin", "100", "--vmax", "260", "--unit", "kmh")
    assert "first at 156.5311 km/h (grazing)" in " ".join(text.output.split())
    # from the (subcritical) Hopf point up to 158 km/h only: every cycle stays clear of the flange
    d = json.loads(run("continue", "--vmin", "157", "--vmax", "200", "--unit", "kmh", "--json").stdout)
    fc = d["grazing_contact"]
    assert fc["first_contact_speed_kmh"] is None and fc["n_cycles_in_contact"] == 0
    amp = max(b["max_abs_lateral_m"] for b in d["branch"])
    assert 0 < fc["min_clearance_m"] == pytest.approx(d["grazing_level_m"] - amp, rel=1e-12)
    assert fc["min_clearance_surface"] in ("flange_left", "flange_right")
    text = " ".join(run("continue", "--vmin", "157", "--vmax", "200", "--unit", "kmh").output.split())
    assert "none on the branch: smallest flange clearance" in text


def test_continue_shooting_option_and_the_summary_says_which_discretisation_ran():
    """--shooting: 'single' by default, 'auto' on request (the survey branch never needs multiple
    shooting: every multiplier stays below 1e3, so the cycles are the same); the summary names
    the discretisation."""
    d = json.loads(run("continue", "--json").stdout)
    assert d["provenance"]["options"]["shooting"] == "single" and d["stats"]["shooting"] == "single"
    d1 = json.loads(run("continue", "--shooting", "auto", "--json").stdout)
    assert d1["provenance"]["options"]["shooting"] == "auto" and d1["stats"]["shooting"] == "single"
    assert d1["nonlinear_critical_speed_kmh"] == d["nonlinear_critical_speed_kmh"]  # the same cycles
    assert "(full-period equations, single shooting)" in " ".join(run("continue").output.split())
    bad = run("continue", "--shooting", "double")
    assert bad.exit_code == 2 and "'auto' or 'single'" in bad.output


def test_continue_table_says_when_the_branch_has_no_fold():
    """survey2012's fold is at 156.53 km/h. Continued from the cycle simulated at 200 km/h in
    170-210 km/h, the branch leaves the range without a fold: the table names no nonlinear
    critical speed and says that the number is only the branch's lowest speed. With the fold in
    the range the row is the fold itself."""
    r = run("continue", "--from-simulation", "200", "--vmin", "170", "--vmax", "210", "--unit", "kmh")
    assert r.exit_code == 0, r.output
    row = " ".join(line for line in r.output.splitlines() if "nonlinear critical" in line or "lowest" in line)
    assert "not found: no fold" in row
    r = run("continue", "--vmin", "100", "--vmax", "260", "--unit", "kmh")
    assert r.exit_code == 0, r.output
    row = next(line for line in r.output.splitlines() if "nonlinear critical speed" in line)
    assert "156.53" in row and "not found" not in row


def test_continue_without_a_hopf_point_says_the_range_in_its_units():
    """survey2012's Hopf point is at 160 km/h: below it there is none. The message gives the range
    as typed (km/h) with m/s beside it, and the table shows no speed for a branch without cycles."""
    r = run("continue", "--vmin", "100", "--vmax", "150", "--unit", "kmh")
    assert r.exit_code == 3, r.output
    assert "no Hopf point of the equilibrium in 100-150 km/h (27.7778-41.6667 m/s)" in r.output
    assert "nan" not in r.output and "— (no cycles)" in r.output


def test_continue_in_kx_reports_its_fold_not_the_end_of_the_range():
    """In Kx at 170 km/h the survey's branch runs from its Hopf point (1.0472 MN/m) to a fold at
    1.1055 MN/m and on to the range's lower end, 0.5 MN/m: the nonlinear critical Kx is the fold
    (the edge of the hunting cycles' region), not 0.5 MN/m (the lowest Kx on the branch, which the
    JSON gave)."""
    r = run("continue", "--param", "Kx", "--vmin", "0.5e6", "--vmax", "2e6", "--speed", "170", "--unit", "kmh",
            "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert min(row["value"] for row in d["branch"]) == pytest.approx(0.5e6)
    (fold,) = d["folds"]
    assert d["nonlinear_critical_value"] == fold["value"] and 1.1e6 < fold["value"] < 1.11e6
    text = run("continue", "--param", "Kx", "--vmin", "0.5e6", "--vmax", "2e6", "--speed", "170", "--unit", "kmh")
    assert "nonlinear critical Kx" in text.output and "(first fold)" in text.output


def _first_cycles_equal(d, full, n):
    """The branch rows of the JSON ``d`` are the first n cycles of ``full``, exactly (JSON keeps
    every bit of a float)."""
    rows = d["branch"]
    assert len(rows) == n
    assert [r["speed_kmh"] for r in rows] == list(full.speed_kmh[:n])
    assert [r["max_abs_lateral_m"] for r in rows] == list(full.max_abs_lateral_m[:n])
    assert [r["period_s"] for r in rows] == list(full.period_s[:n])


def test_continue_ctrl_c_keeps_the_cycles_computed(tmp_path, monkeypatch):
    """Ctrl-C while the cycles come (here after the fifth): exit code 130, and --out, --csv and the
    --json on stdout hold those cycles, status 'interrupted'."""
    from railhopf import continuation as C

    real = C.continue_hunting

    def stopped_after_five(*args, checkpoint=None, **kw):
        seen = []

        def checkpoint_then_ctrl_c(branch):
            checkpoint(branch)
            seen.append(branch)
            if len(seen) == 5:
                raise KeyboardInterrupt

        return real(*args, checkpoint=checkpoint_then_ctrl_c, **kw)

    monkeypatch.setattr(C, "continue_hunting", stopped_after_five)
    out, csv = tmp_path / "b.json", tmp_path / "b.csv"
    r = run("continue", "--json", "--out", str(out), "--csv", str(csv))
    assert r.exit_code == 130, r.output
    d = json.loads(r.stdout)
    assert d == json.loads(out.read_text())
    assert d["status"] == "interrupted" and d["folds"] == [] and d["grazing"] == []
    full = real(rh.load_preset("survey2012"), vmin=100 / 3.6, vmax=260 / 3.6)
    _first_cycles_equal(d, full, 5)
    assert len(csv.read_text().splitlines()) == 1 + 5
    assert "interrupted: 5 cycles computed" in r.stderr


#: the child process of the SIGTERM test: ``railhopf`` with every corrector 0.2 s slower, so
#: that the signal arrives while the cycles come (survey2012's branch takes 0.3 s otherwise)
_SLOW_CLI = """
import sys, time
import railhopf.continuation.palc as palc
correct = palc.correct
def slow(*a, **k):
    time.sleep(0.2)
    return correct(*a, **k)
palc.correct = slow
from railhopf.cli import main
sys.argv = ["railhopf"] + sys.argv[1:]
main()
"""


def test_continue_killed_by_sigterm_leaves_a_readable_partial_branch(tmp_path):
    """SIGTERM (a job scheduler's stop) once --out holds a few cycles: the process exits with 130
    and --out is a valid branch, status 'interrupted', whose cycles are the first ones of the
    complete branch, bit for bit."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "b.json"
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_CLI, "continue", "--preset", "survey2012", "--out", str(out)],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60.0
        n = 0
        # the file is rewritten at most once a second: the second version holds several cycles
        while n < 3 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
            if out.exists():
                n = len(json.loads(out.read_text())["branch"])
        assert proc.poll() is None, "the run ended before it could be interrupted"
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    d = json.loads(out.read_text())
    assert d["status"] == "interrupted" and d["stats"]["end"] == "interrupted"
    full = continue_hunting(rh.load_preset("survey2012"), vmin=100 / 3.6, vmax=260 / 3.6)
    n = len(d["branch"])
    assert 3 <= n < full.values.size - 1
    _first_cycles_equal(d, full, n)
    assert f"interrupted: {n} cycles computed, written to {out}" in err
