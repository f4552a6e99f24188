"""The ``railhopf averaging`` command: JSON is result.to_dict(), bad input exits with code 2."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from railhopf import averaging as av
from railhopf.cli import app

from helpers import survey

runner = CliRunner()


def test_averaging_json_is_the_api_result():
    r = runner.invoke(app, ["averaging", "--speed", "170", "--unit", "kmh", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    api = av.limit_cycles(survey(), 170 / 3.6)
    assert d["hopf_type"] == api.hopf_type == "subcritical"
    assert len(d["amplitudes"]) == len(api.amplitudes) == 1
    for c, ca in zip(d["amplitudes"], api.amplitudes):
        assert {"a", "max_abs_y_m", "stable", "frequency_hz"} <= set(c)
        assert c["max_abs_y_m"] == ca.max_abs_y_m and c["stable"] == ca.stable


def test_averaging_curve_json_and_files(tmp_path):
    png, csv = tmp_path / "curve.png", tmp_path / "curve.csv"
    csv_in = tmp_path / "ref.csv"
    csv_in.write_text("speed_kmh,max_abs_y_m\n170,0.0105\n200,0.0132\n")
    r = runner.invoke(app, ["averaging", "--speeds", "150:250:25", "--json", "--plot", str(png), "--csv", str(csv),
                            "--overlay", str(csv_in)])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["hopf_type"] == "subcritical"
    assert [round(a["speed_kmh"]) for a in d["amplitudes"]] == [175, 200, 225, 250]  # none at 150
    assert png.stat().st_size > 1000 and csv.read_text().count("\n") == 5


def test_averaging_bad_input_exit_code_2():
    for args in (["averaging"], ["averaging", "--speed", "-3"], ["averaging", "--speed", "170", "--expansion", "exakt"],
                 ["averaging", "--speed", "170", "--speeds", "150:160:5"]):
        r = runner.invoke(app, args)
        assert r.exit_code == 2, (args, r.output)


def test_curve_plot_overlays_are_drawn_in_kmh_and_mm():
    """Overlays from a continuation-like branch (speed_kmh, max_abs_y_m, stable arrays) and a
    brute-force-like diagram (points with speed_ms, max_abs_y_m, converged) land on the same axes."""
    import types

    import numpy as np

    from railhopf.plotting import amplitude_speed_plot

    res = av.amplitude_curve(survey(), np.array([160.0, 200.0]) / 3.6)
    branch = types.SimpleNamespace(speed_kmh=np.array([170.0, 180.0]), max_abs_y_m=np.array([0.0105, 0.011]),
                                   stable=np.array([True, False]))
    pt = types.SimpleNamespace
    diagram = types.SimpleNamespace(points=(pt(speed_ms=50.0, max_abs_y_m=0.012, converged=True),
                                            pt(speed_ms=51.0, max_abs_y_m=float("nan"), converged=False)))
    fig = amplitude_speed_plot(res, overlays={"continuation": branch, "brute force": diagram})
    lines = {ln.get_label(): ln for ln in fig.axes[0].get_lines()}
    assert list(lines["continuation, stable"].get_xdata()) == [170.0]
    assert list(lines["continuation, unstable"].get_ydata()) == [11.0]
    assert np.allclose(lines["brute force"].get_xdata(), [180.0]) and np.allclose(lines["brute force"].get_ydata(), [12.0])
    import matplotlib.pyplot as plt

    plt.close(fig)
