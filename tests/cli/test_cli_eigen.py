"""eigen on a vehicle: the default speeds come from the model's linear critical speed, the table
follows the mode that crosses (not the frames' undamped pitch), a range without a crossing says
so with the critical speed, and the figure names the mode it is zoomed on.

The Cooperrider bogie (fast: the shared vehicle kernels) has the car's undamped frame pitch
(7.93 Hz, damping ratio ~1e-8) and its hunting mode crosses near 393 km/h."""

import re

import numpy as np
from typer.testing import CliRunner

from railhopf.cli import app
from railhopf.linear import critical_speed
from railhopf.linear import followed_mode as _followed
from railhopf.linear import undamped_everywhere as _undamped_everywhere
from railhopf.models import get_model
from railhopf.models.params import load_preset

runner = CliRunner()
BOGIE = ["--model", "cooperrider-bogie", "--preset", "dytsi"]


def run(*args):
    r = runner.invoke(app, [str(a) for a in args])
    assert r.exit_code == 0, r.output
    return r.output


def rows(out):
    """(speed, Re, f) of each table row."""
    return [tuple(float(x) for x in m.groups()) for m in
            re.finditer(r"│\s+([\d.]+) │\s+([-+][\d.]+) │\s+([\d.]+) │", out)]


def test_default_speeds_bracket_the_vehicles_critical_speed_and_show_the_crossing_mode():
    vc = critical_speed(load_preset("dytsi", model=get_model("cooperrider-bogie"))).critical_speed_kmh
    out = run("eigen", *BOGIE)
    table = rows(out)
    assert table[0][0] < vc < table[-1][0], (vc, table[0], table[-1])
    re_parts = [r[1] for r in table]
    # the shown mode is damped below Vc and unstable above it: it crosses, the frame pitch never would
    assert re_parts[0] < -0.1 and re_parts[-1] > 0.1
    assert all(abs(f - 7.9265) > 0.01 for _, _, f in table)
    assert "warning" not in out


def test_speeds_without_a_crossing_warn_with_the_critical_speed_and_label_the_figure_truthfully(tmp_path):
    fig = tmp_path / "e.svg"
    out = run("eigen", *BOGIE, "--speeds", "50:250:50", "--plot", fig)
    flat = " ".join(out.split())
    m = re.search(r"the linear critical speed is ([\d.]+) km/h", flat)
    assert m and 380 < float(m.group(1)) < 400, flat
    assert "undamped at every speed (7.927 Hz)" in flat
    assert all(abs(f - 7.9265) > 0.01 for _, _, f in rows(out))
    svg = fig.read_text()
    assert "zoomed on the least-damped eigenvalue" in svg and "hunting mode" not in svg


def test_undamped_modes_are_found_and_the_crossing_mode_is_followed_through_a_near_miss():
    # synthetic spectrum: a neutral pair at 8 Hz at every speed, a mode crossing at V = 3, and a
    # damped mode whose frequency comes close to the crossing one at V = 2 (nearest-neighbour
    # tracking must stay on the crossing mode, which moves little between speeds)
    speeds = [1.0, 2.0, 3.0, 4.0]
    w8 = 2 * np.pi * 8
    ev = []
    for v in speeds:
        cross = complex(0.5 * (v - 3), 30 + v)
        other = complex(-2.0, 30 + 2 + 0.4 * (v - 2))
        row = [complex(-1e-9, w8), complex(-1e-9, -w8), cross, cross.conjugate(), other, other.conjugate()]
        ev.append(np.array(sorted(row, key=lambda z: -z.real)))
    assert _undamped_everywhere(ev) == [w8]
    followed = _followed(speeds, ev, complex(0, 33), 3.0)
    assert [round(z.real, 6) for z in followed] == [-1.0, -0.5, 0.0, 0.5]
