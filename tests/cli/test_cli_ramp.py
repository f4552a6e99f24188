"""A ramp or a down-sweep started below the linear critical speed says so, with that speed; a
ramp without a single hunting peak writes no (empty) figure and says why."""

import re

from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app
from railhopf.linear import critical_speed

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def vc_kmh():
    return critical_speed(rh.load_preset("survey2012")).critical_speed_kmh


def test_ramp_from_below_the_critical_speed_names_it_and_writes_no_figure(tmp_path):
    fig = tmp_path / "r.svg"
    vc = vc_kmh()
    r = run("ramp", "--from", f"{0.9 * vc:.1f}", "--to", f"{0.8 * vc:.1f}", "--rate", "20", "--plot", fig)
    assert r.exit_code == 3, r.output
    assert not fig.exists()
    assert f"no figure written to {fig}" in " ".join(r.output.split()), r.output
    m = re.search(r"below the linear critical speed ([\d.]+) km/h", r.output)
    assert m, r.output
    # the value printed is the linear critical speed, to the 5 digits shown
    assert abs(float(m.group(1)) - vc) < 0.01 * vc / 100, (m.group(1), vc)


def test_down_sweep_from_below_the_critical_speed_says_so():
    vc = vc_kmh()
    r = run("bifurcation", "--speeds", f"{0.7 * vc:.1f},{0.75 * vc:.1f}", "--direction", "down",
            "--max-time", "2", "--window", "0.5")
    out = " ".join(r.output.split())
    assert "the down-sweep starts at" in out and "below the linear critical speed" in out, r.output
    m = re.search(r"below the linear critical speed ([\d.]+) km/h", out)
    assert m and abs(float(m.group(1)) - vc) < 0.01 * vc / 100, out
