"""``railhopf assess``: the survey wheelset's dossier end to end, its stage cache, bad input, and
the page in headless Chromium."""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess

import pytest
from typer.testing import CliRunner

from railhopf.cli import app

runner = CliRunner()


@pytest.fixture(scope="module")
def dossier(tmp_path_factory):
    out = tmp_path_factory.mktemp("assess")
    r = runner.invoke(app, ["assess", "--out", str(out), "--operating-speed", "140", "--operating-speed", "170"])
    assert r.exit_code == 0, r.output
    return out, json.loads((out / "summary.json").read_text())


def test_survey_wheelset_numbers(dossier):
    out, s = dossier
    for key in ("model", "preset", "critical_speed_kmh", "critical_speed_ms", "frequency_hz",
                "nonlinear_critical_speed_ms", "nonlinear_critical_speed_kmh", "nonlinear_bracket_ms", "method",
                "attractors", "elasticities", "verdict", "status", "provenance", "cost_s"):
        assert key in s, key
    assert (s["model"], s["preset"], s["status"]) == ("survey-wheelset", "survey2012", "success")
    # the preset's Kx is calibrated to 160 km/h with Brent's xtol 1e-9 m/s: 0.005 km/h is rounding
    assert s["critical_speed_kmh"] == pytest.approx(160.00, abs=0.005)
    # docs/sweeps.md: the fold of cycles by continuation, 156.531 km/h, lies in the attractors' bracket
    assert s["method"] == "fold of cycles (continuation), confirmed by attractors"
    assert s["nonlinear_critical_speed_kmh"] == pytest.approx(156.531, abs=0.0005)
    lo, hi = s["nonlinear_bracket_ms"]
    assert hi - lo <= 0.1 + 1e-9 and lo - 0.1 <= s["nonlinear_critical_speed_ms"] <= hi + 0.1
    assert set(s["cost_s"]) == {"linear", "nonlinear", "sensitivity"}
    # every valued parameter has an elasticity; Kx's is the documented +0.410 (docs/report.md, 3 digits)
    assert s["elasticities"]["Kx"] == pytest.approx(0.410, abs=5e-4)
    # the attractor table: the hunting rows above V_nl, none below the bracket
    persists = [r for r in s["attractors"] if r["verdict"] == "persists"]
    assert persists and min(r["speed_ms"] for r in persists) >= lo


def test_mode_shape_is_a_kinematic_hunting(dossier):
    """Klingel's kinematic wheelset: psi = dy/dx, so |psi|/|y| = omega/V with yaw leading by 90 deg.
    The creep forces and the suspension make the dynamic mode differ from the kinematic one by
    some 15 % on survey2012; 25 % and 10 deg bound that without accepting a wrong state or sign."""
    _, s = dossier
    by = {r["state"]: r for r in s["mode_shape"]}
    assert set(by) == {"y", "psi"}  # velocity states are not repeated
    omega_over_v = 2 * math.pi * s["frequency_hz"] / s["critical_speed_ms"]
    assert by["y"]["amplitude"] == 1.0 and by["y"]["phase_deg"] == 0.0
    assert by["psi"]["amplitude"] == pytest.approx(omega_over_v, rel=0.25)
    assert by["psi"]["phase_deg"] == pytest.approx(90.0, abs=10.0)


def test_verdict_per_operating_speed(dossier):
    _, s = dossier
    below, above = s["verdict"]
    assert below["stable"] is True and below["margin_kmh"] == pytest.approx(156.531 - 140.0, abs=1e-3)
    assert "margin of 16.5 km/h" in below["text"] and "resolution 0.1 m/s" in below["text"]
    assert above["stable"] is False and "hunting persists above V_nl" in above["text"]


def test_damping_crosses_zero_at_vc(dossier):
    """The least-damped mode's damping ratio changes sign at the linear critical speed (the data
    of the damping figure, read back from its CSV, agree with the Brent root to the grid step)."""
    import csv

    out, s = dossier
    rows = [r for r in csv.DictReader(open(out / "data" / "damping.csv")) if r["rank"] == "1"]
    v = [float(r["speed_ms"]) for r in rows]
    z = [float(r["damping_ratio"]) for r in rows]
    k = next(i for i in range(len(z)) if z[i] < 0)
    # the grid holds Vc itself (0.3 Vc + 42 steps of Vc/60), where the damping is 0 up to
    # rounding: 1e-9 m/s of slack for the root that sits on a grid point
    assert v[k - 1] - 1e-9 <= s["critical_speed_ms"] <= v[k] + 1e-9


def test_second_run_is_cached(dossier, tmp_path):
    src, s = dossier
    out = tmp_path / "copy"  # the other tests read the first run's files
    shutil.copytree(src, out)
    r = runner.invoke(app, ["assess", "--out", str(out), "--operating-speed", "140", "--json"])
    assert r.exit_code == 0, r.output
    again = json.loads(r.stdout)
    assert [st["status"] for st in again["stages"]] == ["cached"] * 3
    # a changed output option (one operating speed fewer) changes the verdict, not a number
    assert again["nonlinear_critical_speed_ms"] == s["nonlinear_critical_speed_ms"]
    assert len(again["verdict"]) == 1


def test_top_speed_and_threshold_reach_the_search(dossier, tmp_path):
    """--top and --threshold go to the attractor search (a curve needs them: there the default
    start at 1.05 Vc can lie below the hunting): only the nonlinear stage is recomputed."""
    src, s = dossier
    out = tmp_path / "top"
    shutil.copytree(src, out)
    # 150 km/h is below the fold of cycles (156.53 km/h): no hunting to start from, said so
    r = runner.invoke(app, ["assess", "--out", str(out), "--top", "150", "--json"])
    assert r.exit_code == 3, r.output
    low = json.loads(r.stdout)
    assert {st["stage"]: st["status"] for st in low["stages"]} == {"linear": "cached", "nonlinear": "computed",
                                                                  "sensitivity": "cached"}
    assert low["nonlinear_critical_speed_ms"] is None and "vmax=41.6667 m/s" in low["nonlinear_message"]
    assert low["provenance"]["options"]["top_speed_ms"] == pytest.approx(150 / 3.6, rel=1e-12)
    # started at 170 km/h instead of 168 (1.05 Vc) the bracket still holds the fold
    r = runner.invoke(app, ["assess", "--out", str(out), "--top", "170", "--json"])
    assert r.exit_code == 0, r.output
    hi = json.loads(r.stdout)
    lo_b, hi_b = hi["nonlinear_bracket_kmh"]
    assert lo_b <= 156.531 <= hi_b and hi_b - lo_b <= 0.1 * 3.6 + 1e-9
    # a threshold above the survey's hunting amplitude (about 8 mm at 170 km/h): nothing hunts
    r = runner.invoke(app, ["assess", "--out", str(out), "--top", "170", "--threshold", "0.05", "--json"])
    assert r.exit_code == 3, r.output
    assert json.loads(r.stdout)["nonlinear_critical_speed_ms"] is None


def test_verdict_in_the_unit_asked_for(dossier, tmp_path):
    src, _ = dossier
    out = tmp_path / "ms"
    shutil.copytree(src, out)
    r = runner.invoke(app, ["assess", "--out", str(out), "--unit", "ms", "--operating-speed", "40"])
    assert r.exit_code == 0, r.output
    line = next(x for x in r.output.splitlines() if x.startswith("verdict:"))
    assert "stable at 40 m/s" in line and "43.481 m/s" in line and "km/h" not in line


@pytest.mark.parametrize("args, message", [
    (["--model", "no-such-model"], "no-such-model"),
    (["--operating-speed", "0"], "--operating-speed"),
    (["--operating-speed", "-5"], "--operating-speed"),
    (["--top", "0"], "--top"),
    (["--threshold", "-1e-3"], "--threshold"),
])
def test_bad_input_is_exit_2(tmp_path, args, message):
    r = runner.invoke(app, ["assess", "--out", str(tmp_path / "o"), *args])
    assert r.exit_code == 2, r.output
    assert message in r.output and "Traceback" not in r.output
    assert not (tmp_path / "o").exists()


def test_out_that_is_a_file_is_exit_2(tmp_path):
    f = tmp_path / "taken"
    f.write_text("x")
    r = runner.invoke(app, ["assess", "--out", str(f)])
    assert r.exit_code == 2 and "is a file" in r.output


PROBE = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  var v = document.getElementById('verdicts'), a = document.getElementById('attractors');
  document.body.setAttribute('data-probe', ok + '/' + imgs.length + '/' + (v ? v.children.length : -1) + '/'
                             + (a ? a.tBodies[0].rows.length : -1));
});
</script>"""


def test_index_renders_in_headless_chromium(dossier, tmp_path):
    exe = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
    if exe is None:
        pytest.skip("headless Chromium not found on PATH (chromium, chromium-browser or google-chrome)")
    out, s = dossier
    text = (out / "index.html").read_text(encoding="utf-8")
    # self-contained: no script, no external reference (the probe goes into a copy)
    assert "<script" not in text and not re.search(r"""(src|href)=['"](?!data:|#)""", text)
    page = tmp_path / "probe.html"
    page.write_text(text.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
           f"--user-data-dir={tmp_path / 'profile'}", "--virtual-time-budget=5000", "--dump-dom", page.as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    m = re.search(r'data-probe="(\d+)/(\d+)/(-?\d+)/(-?\d+)"', proc.stdout)
    assert m, f"probe not found; chromium rc={proc.returncode}, stderr tail: {proc.stderr[-800:]}"
    ok, n, n_verdicts, n_attr = map(int, m.groups())
    assert ok == n == len(s["figures"]) == 4
    assert n_verdicts == len(s["verdict"]) and n_attr == len(s["attractors"])
