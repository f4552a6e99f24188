"""The bifurcation / ramp / study / amplitude-map commands: JSON keys, files, errors."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from railhopf.cli import app

runner = CliRunner()


def _json(args):
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def test_bifurcation_json_and_files(tmp_path):
    fig, pts = tmp_path / "fig5.svg", tmp_path / "points.csv"
    d = _json(["bifurcation", "--speeds", "150,170", "--unit", "kmh", "--direction", "both", "--max-time", "8",
               "--workers", "1", "--plot", str(fig), "--csv", str(pts), "--json"])
    for k in ("linear_critical_speed_kmh", "hunting_onset_kmh", "nonlinear_critical_speed_kmh", "subcritical"):
        assert k in d
    assert abs(d["linear_critical_speed_kmh"] - 160.0) < 1e-3  # survey2012 (docs/model.md)
    assert [(p["speed_kmh"], p["direction"]) for p in d["points"]] == [(150, "up"), (170, "up"), (170, "down"), (150, "down")]
    for p in d["points"]:
        assert {"max_abs_lateral_m", "frequency_hz", "converged"} <= set(p)
    assert fig.read_text().lstrip().startswith("<?xml")
    assert pts.read_text().splitlines()[0].startswith("speed_kmh,speed_ms,direction,max_abs_lateral_m")


def test_ramp_json():
    d = _json(["ramp", "--from", "170", "--to", "110", "--unit", "kmh", "--rate", "2", "--json"])
    assert d["status"] == "success"
    assert 110 < d["extinction_speed_kmh"] < 170


def test_study_and_map_write_their_outputs(tmp_path):
    out = tmp_path / "st"
    d = _json(["study", "Kr", "--values", "7.3e6,1.46e7", "--speeds", "200", "--direction", "down", "--out", str(out),
               "--workers", "1", "--json"])
    assert [r["value"] for r in d["table"]] == [7.3e6, 1.46e7]
    assert {p.name for p in out.iterdir()} >= {"points.jsonl", "points.csv", "table.csv", "summary.json", "study.png"}
    out = tmp_path / "map"
    m = _json(["amplitude-map", "Kr", "--values", "7.3e6,1.46e7", "--speeds", "180,200", "--out", str(out),
               "--workers", "1", "--plot", str(out / "map.pdf"), "--json"])
    assert len(m["max_abs_lateral_m"]) == 2 and len(m["max_abs_lateral_m"][0]) == 2
    assert (out / "map.pdf").read_bytes().startswith(b"%PDF")


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    for args, word in ((["bifurcation", "--speeds", "100:90:2"], "speeds"),
                       (["bifurcation", "--speeds", "150", "--direction", "left"], "direction"),
                       (["study", "Kxx", "--values", "1,2", "--speeds", "200", "--out", str(tmp_path / "a")], "Kx"),
                       (["ramp", "--from", "100", "--to", "150"], "--to"),
                       (["bifurcation", "--speeds", "150", "--plot", str(tmp_path / "f.jpg")], ".jpg")):
        r = runner.invoke(app, args)
        assert r.exit_code == 2, (args, r.output)
        assert word in r.output and "Traceback" not in r.output


def test_critical_speed_map_agrees_with_the_linear_module(tmp_path):
    import railhopf as rh

    d = _json(["critical-speed-map", "Kx", "Ky", "--values1", "0.6e6,1.2e6", "--values2", "2.5e5,1e6",
               "--plot", str(tmp_path / "m.png"), "--json"])
    p = rh.load_preset("survey2012")
    for row in d["points"]:
        ref = rh.critical_speed(p.replace(Kx=row["Kx"], Ky=row["Ky"])).critical_speed_kmh
        # the map refines to xtol 1e-6 m/s (3.6e-6 km/h), the single search to 1e-9 m/s
        assert abs(row["critical_speed_kmh"] - ref) < 1e-5
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
