"""railhopf conicity / contact-table: what the commands print and write, and bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from railhopf.cli import app
from railhopf.models.vehicle.contact_table import load_contact_table
from railhopf.wheelrail.analysis import profile_conicity
from railhopf.wheelrail.geometry import Track, Wheelset
from railhopf.wheelrail.profiles import rail_60e1, s1002

runner = CliRunner()


@pytest.fixture(scope="module")
def api_result():
    return profile_conicity(Wheelset(s1002()), Track(rail_60e1(0.0), inclination=1 / 40))


def test_conicity_json_is_the_api_result(api_result):
    r = runner.invoke(app, ["conicity", "--wheel", "S1002", "--rail", "60E1", "--inclination", "1/40", "--gauge",
                            "1.435", "--flange-back", "1.360", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert list(d["conicity"]) == ["1", "2", "3", "4", "5", "6", "7"]
    # the command is a front-end: its numbers are the API's, bit for bit
    assert d["conicity"] == api_result.to_dict()["conicity"]
    # S1002 on 60E1 1:40, gauge 1435: the tread's conicity at 3 mm lies in 0.1 ... 0.3 (a sanity
    # range; the validated numbers are those of the E1-E9 and Manchester tests)
    assert 0.1 < d["conicity"]["3"] < 0.3
    sides = {j["side"] for j in d["contact_jumps"]}
    assert sides == {"right", "left"}
    assert all(j["status"] == "bracketed" for j in d["contact_jumps"])


def test_conicity_table_and_plot(tmp_path):
    png = tmp_path / "c.png"
    r = runner.invoke(app, ["conicity", "--plot", str(png)])
    assert r.exit_code == 0, r.output
    assert "tan γe at 3 mm" in r.stdout and "contact jump, right wheel" in r.stdout
    assert png.stat().st_size > 10_000
    r2 = runner.invoke(app, ["conicity", "--plot", str(png)])
    assert r2.exit_code == 2 and "already exists" in r2.stderr


def test_contact_table_writes_what_the_vehicles_read(tmp_path):
    out = tmp_path / "table.dat"
    r = runner.invoke(app, ["contact-table", "--out", str(out), "--y-max", "8", "--points", "161"])
    assert r.exit_code == 0, r.output
    t = load_contact_table(out)
    assert t.n == 161 and t.y_min == pytest.approx(-0.008)
    # the left wheel's table at y = 0 equals the right's by symmetry; its slope of r is the
    # linear equivalent conicity's order of magnitude for S1002/60E1 1:40 (0.1 ... 0.4)
    r0, slope = t.evaluate(0.001)["rolling_radius"]
    assert 0.455 < r0 < 0.465 and 0.05 < slope < 0.5
    csv = tmp_path / "t.csv"
    assert runner.invoke(app, ["contact-table", "--out", str(csv), "--points", "21"]).exit_code == 0
    data = np.genfromtxt(csv, delimiter=",", names=True)
    assert data["y_m"].size == 21 and "right_rolling_radius_m" in data.dtype.names


@pytest.mark.parametrize(
    "args, message",
    [
        (["conicity", "--inclination", "1/0"], "--inclination '1/0' is not a number"),
        (["conicity", "--inclination", "0.5"], "is not allowed; a rail inclination is 0 ... 0.1"),
        (["conicity", "--wheel", "S1003"], "did you mean 'S1002'"),
        (["conicity", "--gauge", "2.5"], "gauge=2.5 m is not allowed"),
        (["conicity", "--wheel", "missing.prw"], "the file does not exist"),
        (["contact-table", "--out", "t.txt"], "unsupported extension"),
        (["contact-table", "--out", "t.dat", "--points", "1"], "--points 1 is not allowed"),
        # at 1.60 m the S1002 wheels stand beside the 60E1 heads: no conicity (it read 0.0000 at
        # every amplitude, from the Delta r at the rail profile's data end)
        (["conicity", "--gauge", "1.60"], "no displacement of the wheelset has a regular contact"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, args)
    assert r.exit_code == 2, r.output
    assert message in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
