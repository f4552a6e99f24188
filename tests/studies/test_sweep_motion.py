"""Classification of brute-force points as periodic / quasi-periodic / chaotic, on systems whose
motion is known: the Lorenz attractor (chaotic, largest exponent 0.906) and two Stuart-Landau
oscillators with incommensurate frequencies driving each other one way (a 2-torus)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

import railhopf as rh
from railhopf.sweep import PointTask, SweepOptions, run_point


@njit(cache=True)
def lorenz_rhs(x, rho, p, out):
    out[0] = 10.0 * (x[1] - x[0])
    out[1] = x[0] * (rho - x[2]) - x[1]
    out[2] = x[0] * x[1] - 8.0 / 3.0 * x[2]


@njit(cache=True)
def lorenz_jac(x, rho, p, out):
    out[0, 0] = -10.0
    out[0, 1] = 10.0
    out[0, 2] = 0.0
    out[1, 0] = rho - x[2]
    out[1, 1] = -1.0
    out[1, 2] = -x[0]
    out[2, 0] = x[1]
    out[2, 1] = x[0]
    out[2, 2] = -8.0 / 3.0


@njit(cache=True)
def lorenz_dfdV(x, rho, p, out):
    out[0] = 0.0
    out[1] = x[0]
    out[2] = 0.0


W2 = math.sqrt(2.0)  # the second frequency, incommensurate with 1


@njit(cache=True)
def torus_rhs(x, eps, p, out):
    # z1' = (1 - |z1|^2) z1 + i z1 + eps z2,  z2' = (1 - |z2|^2) z2 + i sqrt(2) z2
    r1 = 1.0 - x[0] * x[0] - x[1] * x[1]
    r2 = 1.0 - x[2] * x[2] - x[3] * x[3]
    out[0] = r1 * x[0] - x[1] + eps * x[2]
    out[1] = r1 * x[1] + x[0] + eps * x[3]
    out[2] = r2 * x[2] - W2 * x[3]
    out[3] = r2 * x[3] + W2 * x[2]


@njit(cache=True)
def torus_jac(x, eps, p, out):
    r1 = 1.0 - x[0] * x[0] - x[1] * x[1]
    r2 = 1.0 - x[2] * x[2] - x[3] * x[3]
    out[:, :] = 0.0
    out[0, 0] = r1 - 2 * x[0] * x[0]
    out[0, 1] = -1.0 - 2 * x[0] * x[1]
    out[1, 0] = 1.0 - 2 * x[1] * x[0]
    out[1, 1] = r1 - 2 * x[1] * x[1]
    out[0, 2] = eps
    out[1, 3] = eps
    out[2, 2] = r2 - 2 * x[2] * x[2]
    out[2, 3] = -W2 - 2 * x[2] * x[3]
    out[3, 2] = W2 - 2 * x[3] * x[2]
    out[3, 3] = r2 - 2 * x[3] * x[3]


@njit(cache=True)
def torus_dfdV(x, eps, p, out):
    out[0] = x[2]
    out[1] = x[3]
    out[2] = 0.0
    out[3] = 0.0


def _model(name, states, kernels):
    return rh.Model(name=name, description=name, states=tuple(rh.State(s, "-") for s in states), parameters=(),
                    kernels=kernels, pack=lambda q: np.zeros(1), speed_positive=False,
                    presets={"default": "[params]\n"}, default_preset="default")


LORENZ_V = rh.register_model(_model("test-lorenz-rho", "xyz", rh.Kernels(lorenz_rhs, lorenz_jac, lorenz_dfdV)),
                             replace=True)
TORUS = rh.register_model(_model("test-torus", ("x1", "y1", "x2", "y2"), rh.Kernels(torus_rhs, torus_jac, torus_dfdV)),
                          replace=True)
OPTS = SweepOptions(window_s=20.0, max_time_s=200.0, lyapunov_time_s=200.0)


def _point(model, V, x0):
    params = rh.load_preset(model=model.name)
    return run_point(PointTask(params, V, tuple(x0), "disturbance", "up", None, None, OPTS, "k"))


def test_lorenz_is_classified_chaotic_with_its_exponent():
    r = _point(LORENZ_V, 28.0, (1.0, 1.0, 20.0))
    assert r["motion"] == "chaotic", r
    assert abs(r["lyapunov_per_s"] - 0.906) < 0.05  # 200 s average: fluctuation ~0.02


def test_incommensurate_torus_is_classified_quasi_periodic():
    r = _point(TORUS, 0.2, (1.0, 0.0, 1.0, 0.0))
    assert r["motion"] == "quasi-periodic", r
    assert abs(r["lyapunov_per_s"]) < 0.02  # the neutral directions of a torus


def test_without_the_option_such_points_stay_non_periodic():
    params = rh.load_preset(model="test-torus")
    opts = SweepOptions(window_s=20.0, max_time_s=200.0)
    r = run_point(PointTask(params, 0.2, (1.0, 0.0, 1.0, 0.0), "disturbance", "up", None, None, opts, "k"))
    assert r["motion"] == "non-periodic"


def test_diagram_points_and_cli_carry_the_classification_and_exponent():
    """The exponent computed at a point reaches the diagram's points, its rows (JSON, CSV) and
    the CLI (``--lyapunov-time``); a bad value is refused naming the option."""
    import json

    from typer.testing import CliRunner

    from railhopf.cli import app
    from railhopf.sweep import bifurcation_diagram

    params = rh.load_preset(model=LORENZ_V.name)
    d = bifurcation_diagram(params, [28.0], "up", disturbance=1.0, options=OPTS, scheduler="serial")
    (pt,) = d.points
    assert pt.motion == "chaotic" and abs(pt.lyapunov_per_s - 0.906) < 0.05
    assert pt.row()["lyapunov_per_s"] == pt.lyapunov_per_s
    runner = CliRunner()
    res = runner.invoke(app, ["bifurcation", "--model", LORENZ_V.name, "--speeds", "28", "--unit", "ms",
                              "--direction", "up", "--disturbance", "1", "--window", "20", "--max-time", "200",
                              "--lyapunov-time", "200", "--scheduler", "serial", "--json"])
    assert res.exit_code == 0, res.output
    (p,) = json.loads(res.stdout)["points"]
    assert p["motion"] == "chaotic" and abs(p["lyapunov_per_s"] - 0.906) < 0.05
    for bad in ("-1", "1e9", "nan"):
        res = runner.invoke(app, ["bifurcation", "--model", LORENZ_V.name, "--speeds", "28", "--unit", "ms",
                                  "--lyapunov-time", bad])
        assert res.exit_code == 2 and "--lyapunov-time" in res.output, (bad, res.output)
