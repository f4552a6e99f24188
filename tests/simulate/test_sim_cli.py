"""The ``railhopf simulate`` command is a thin layer over the API: its JSON is to_dict()."""

import csv
import json

from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app
from railhopf.simulate import simulate

runner = CliRunner()


def test_simulate_json_is_the_api_result(tmp_path):
    out_csv = tmp_path / "traj.csv"
    out_png = tmp_path / "traj.png"
    r = runner.invoke(app, ["simulate", "--speed", "170", "--unit", "kmh", "--duration", "3", "--y0", "0.02",
                            "--csv", str(out_csv), "--plot", str(out_png), "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    api = simulate(rh.load_preset("survey2012"), 170 / 3.6, (0.02, 0, 0, 0), 3.0).to_dict()
    for key in ("status", "max_abs_y_m", "max_abs_psi_rad", "frequency_hz", "n_steps", "n_switches"):
        assert data[key] == api[key]
    rows = list(csv.DictReader(out_csv.open()))
    assert len(rows) == 3001 and float(rows[0]["y_m"]) == 0.02
    assert out_png.stat().st_size > 10_000


def test_simulate_table_and_bad_input():
    r = runner.invoke(app, ["simulate", "--speed", "44", "--unit", "ms", "--duration", "1", "--x0", "0.005,0,0,0"])
    assert r.exit_code == 0 and "max |y|" in r.stdout
    r = runner.invoke(app, ["simulate", "--speed", "170", "--x0", "1,2"])
    assert r.exit_code == 2 and "--x0" in r.output
    r = runner.invoke(app, ["simulate", "--speed", "170", "--rtol", "5"])
    assert r.exit_code == 2 and "rtol" in r.output
