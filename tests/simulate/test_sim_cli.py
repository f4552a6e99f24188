"""The ``railhopf simulate`` command is a thin layer over the API: its JSON is to_dict()."""

import csv
import json

from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app
from railhopf.simulation import simulate

runner = CliRunner()


def test_simulate_json_is_the_api_result(tmp_path):
    out_csv = tmp_path / "traj.csv"
    out_png = tmp_path / "traj.png"
    r = runner.invoke(app, ["simulate", "--speed", "170", "--unit", "kmh", "--duration", "3", "--y0", "0.02",
                            "--csv", str(out_csv), "--plot", str(out_png), "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    api = simulate(rh.load_preset("survey2012"), 170 / 3.6, (0.02, 0, 0, 0), 3.0).to_dict()
    for key in ("status", "max_abs_lateral_m", "max_abs_yaw_rad", "frequency_hz", "n_steps", "n_switches"):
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


def test_start_beyond_a_state_limit_is_refused_and_a_vehicle_start_is_named():
    """The car's wheelsets end at the contact table's 17 mm: --y0 0.05 is bad input (exit 2, the
    state and its limit named), not a run that 'diverges at t = 0'. A vehicle's initial state is
    shown by its non-zero entries, not as 66 numbers."""
    r = runner.invoke(app, ["simulate", "--model", "cooperrider-car", "--y0", "0.05", "--speed", "100",
                            "--unit", "ms"])
    assert r.exit_code == 2 and "ws1.y = 0.05 m is at or beyond its limit 0.017 m" in r.output
    r = runner.invoke(app, ["simulate", "--model", "cooperrider-car", "--y0", "0.005", "--speed", "100",
                            "--unit", "ms", "--duration", "0.05"])
    assert r.exit_code == 0, r.output
    assert "ws1.y = 0.005 m; the other 65 states 0" in r.output
    assert "Simulation — cooperrider-car, " in r.output  # the title names the model


def test_ctrl_c_keeps_the_run_so_far_and_exits_130(tmp_path, monkeypatch, python_sigint):
    """Ctrl-C during a long run: the table and the CSV hold what was integrated, exit 130."""
    import _thread
    import threading

    from railhopf.cli import simulate_cmd

    timers = []
    real = simulate_cmd._LazyProgress.__call__

    def progress(self, done_s, total_s):
        if not timers:  # the run is under way: Ctrl-C a little later, inside a compiled chunk
            timers.append(threading.Timer(0.2, _thread.interrupt_main))
            timers[0].start()
        return real(self, done_s, total_s)

    monkeypatch.setattr(simulate_cmd._LazyProgress, "__call__", progress)
    out_csv = tmp_path / "traj.csv"
    try:
        r = runner.invoke(app, ["simulate", "--speed", "170", "--duration", "20000", "--max-duration", "20000", "--save-dt", "0.01", "--y0", "0.02",
                                "--csv", str(out_csv)])
    finally:
        for t in timers:
            t.cancel()
    assert r.exit_code == 130, r.output
    assert "interrupted at t =" in r.output and "Traceback" not in r.output
    rows = list(csv.DictReader(out_csv.open()))
    t_last = float(rows[-1]["t_s"])
    assert 0.0 < t_last < 20000.0 and float(rows[0]["y_m"]) == 0.02
