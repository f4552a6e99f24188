"""The linear commands through the CLI: JSON keys, and bad input as a clear message (exit 2)."""

import json
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from railhopf.cli import app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, list(args))


def test_critical_speed_json():
    r = run("critical-speed", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    for k in ("critical_speed_ms", "critical_speed_kmh", "frequency_hz", "variant", "stable_everywhere"):
        assert k in d
    assert abs(d["critical_speed_kmh"] - 160.0) < 0.01 and d["variant"] == "gyroscopic"
    assert d["stable_everywhere"] is False
    r2 = json.loads(run("critical-speed", "--json", "--variant", "yang-ahmadian").stdout)
    assert r2["variant"] == "yang-ahmadian" and r2["critical_speed_kmh"] > d["critical_speed_kmh"]


def test_set_override_changes_result():
    d = json.loads(run("critical-speed", "--json", "--set", "Kx=1.2e6").stdout)
    assert d["critical_speed_kmh"] > 160.5


def test_calibrate_json_value():
    r = run("calibrate", "Kx", "--target", "160", "--unit", "kmh", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["value"] == pytest.approx(9.0611e5, rel=1e-4)


def test_eigen_csv_plot_json(tmp_path):
    png, csv = tmp_path / "rl.png", tmp_path / "ev.csv"
    r = run("eigen", "--speeds", "50:250:50", "--unit", "kmh", "--plot", str(png), "--csv", str(csv), "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert len(d["points"]) == 5 * 4
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert csv.read_text().splitlines()[0].startswith("speed_ms,speed_kmh,mode,real_per_s")


def test_params_json_has_units_and_provenance():
    d = json.loads(run("params", "--json").stdout)
    kx = next(r for r in d["params"] if r["name"] == "Kx")
    assert kx["unit"] == "N/m" and kx["provenance"].startswith("calibrated")


@pytest.mark.parametrize(
    "args, text",
    [
        (["critical-speed", "--set", "Kxx=1e6"], "did you mean 'Kx'"),
        (["critical-speed", "--set", "Kx=abc"], "is not a number"),
        (["critical-speed", "--set", "m_w=-1"], "m_w=-1 is not allowed"),
        (["critical-speed", "--set", "Kx=nan"], "Kx=nan is not finite"),
        (["critical-speed", "--preset", "survey2021"], "did you mean 'survey2012'"),
        (["critical-speed", "--variant", "gyro"], "did you mean 'gyroscopic'"),
        (["critical-speed", "--config", "missing.toml"], "does not exist"),
        (["eigen", "--speeds", "250:50:5"], "need start <= stop"),
        (["eigen", "--speeds", "50:250:5", "--unit", "mph"], "is not a speed unit"),
        (["calibrate", "Cy", "--target", "900"], "not reachable"),
        (["calibrate", "Kz", "--target", "160"], "cannot calibrate 'Kz'"),
    ],
)
def test_bad_input_is_a_message_not_a_traceback(args, text):
    r = run(*args)
    assert r.exit_code == 2
    out = r.output
    assert text in out and "Traceback" not in out


def test_malformed_toml_through_cli(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[params\n")
    r = run("critical-speed", "--config", str(f))
    assert r.exit_code == 2 and "malformed TOML" in r.output and "Traceback" not in r.output


def test_console_script_runs_in_a_subprocess():
    # the real entry point, as a user runs it: exit code and stderr without a traceback
    p = subprocess.run([sys.executable, "-m", "railhopf", "critical-speed", "--set", "Ky=-1"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "Ky=-1 is not allowed" in p.stderr and "Traceback" not in p.stderr
