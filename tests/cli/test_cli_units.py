"""--unit ms reaches every speed a command prints or draws: summaries, table titles, figure axes.

Runs on the survey wheelset (fast); a figure is drawn to .svg, whose text holds the axis labels."""

import re

from typer.testing import CliRunner

from railhopf.cli import app

runner = CliRunner()


def run(*args):
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exit_code in (0, 3), r.output
    return r.output


def speeds_in(text):
    """Every '<number> km/h' or '<number> m/s' of a text, as (value, unit)."""
    return re.findall(r"([-+]?\d+(?:\.\d+)?)\s*(km/h|m/s)\b", text)


def test_bifurcation_summary_and_axis_follow_unit_ms(tmp_path):
    fig = tmp_path / "b.svg"
    out = run("bifurcation", "--speeds", "30", "--unit", "ms", "--direction", "up", "--max-time", "2",
              "--window", "0.5", "--plot", fig)
    row = next(ln for ln in out.splitlines() if "linear critical speed" in ln)
    (value, unit), = speeds_in(row)
    assert unit == "m/s"
    # the survey2012 wheelset's Vc is 160 km/h = 44.4 m/s: the value is converted, not relabelled
    assert 40 < float(value) < 50, row
    svg = fig.read_text()
    assert "speed V [m/s]" in svg and "km/h" not in svg


def test_ramp_extinction_speed_and_axis_follow_unit_ms(tmp_path):
    fig = tmp_path / "r.svg"
    out = run("ramp", "--from", "50", "--to", "45", "--rate", "5", "--unit", "ms", "--plot", fig)
    row = next(ln for ln in out.splitlines() if "ramp " in ln and "->" in ln)
    assert {u for _, u in speeds_in(row)} == {"m/s"}, row
    svg = fig.read_text()
    assert "speed V [m/s]" in svg and "m/s per s" in svg and "km/h" not in svg


def test_simulate_title_and_eigen_colour_bar_follow_unit_ms(tmp_path):
    sim, eig = tmp_path / "s.svg", tmp_path / "e.svg"
    run("simulate", "--speed", "50", "--unit", "ms", "--duration", "0.3", "--plot", sim)
    assert "Simulation at 50.0 m/s" in sim.read_text()
    out = run("eigen", "--speeds", "40,50", "--unit", "ms", "--plot", eig)
    assert "speed [m/s]" in out
    svg = eig.read_text()
    assert "speed [m/s]" in svg and "km/h" not in svg



def test_api_messages_are_shown_in_the_unit_asked_for():
    """The API speaks km/h in its messages; under --unit ms a status row and a warning show m/s
    (the same speed to the digits printed) and no km/h at all."""
    out = run("critical-speed", "--unit", "ms")
    row = next(ln for ln in out.splitlines() if "status" in ln)
    ((value, unit),) = speeds_in(row)
    assert unit == "m/s" and abs(float(value) - 160 / 3.6) < 1e-3
    r = runner.invoke(app, ["critical-speed", "--unit", "ms", "--vmin", "10", "--vmax", "20"])
    assert "km/h" not in r.output
    assert ("10-20 m/s" in r.output) or ("10–20 m/s" in r.output), r.output


def test_in_unit_converts_speeds_ranges_and_rates_with_their_digits():
    from railhopf.cli._common import CURRENT_UNIT, in_unit

    token = CURRENT_UNIT.set("ms")
    try:
        assert in_unit("Hopf (hunting) at 95.813940 km/h") == "Hopf (hunting) at 26.614983 m/s"
        assert in_unit("searched (3.6-720 km/h)") == "searched (1-200 m/s)"
        assert in_unit("ramp 1.8 km/h/s from 180 km/h") == "ramp 0.5 m/s^2 from 50 m/s"
        assert in_unit("Kx=1.5e6 N/m") == "Kx=1.5e6 N/m"
    finally:
        CURRENT_UNIT.reset(token)
    assert in_unit("at 95.8 km/h") == "at 95.8 km/h"  # --unit kmh: as the API wrote it
