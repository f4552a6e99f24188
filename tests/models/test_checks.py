"""The derivative check: a model's jac and dfdV against central differences of its rhs, on the
built-in models (right) and on the docs/models.md user model with a deliberately wrong entry."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app
from railhopf.results import Status

from helpers import docs_model_example

# the model as docs/models.md defines it
EXAMPLE = docs_model_example("checked")
# the (1, 3) entry of the example's Jacobian with its sign flipped, as a slip of the pen would
RIGHT = "out[1, 3] = -2 * f12 / (V * m)"
WRONG = "out[1, 3] = 2 * f12 / (V * m)"


@pytest.mark.parametrize("model, preset, speed", [("survey-wheelset", "survey2012", 40.0),
                                                  ("cooperrider-bogie", "dytsi", 100.0),
                                                  ("hopf-normal-form", None, 0.1)])
def test_built_in_derivatives_agree_with_central_differences(model, preset, speed):
    """Their analytic Jacobians are tested elsewhere against complex steps and finite differences
    (to 1e-6 and below): the check must pass them, with errors far below its tolerance."""
    p = rh.load_preset(preset, model=model) if preset else rh.load_preset(model=model)
    r = p.model.check_derivatives(p, speed)
    assert r.status is Status.SUCCESS, r.message
    assert r.jacobian_error < 1e-7 and r.dfdV_error < 1e-7 and r.n_states == 3


def _write(tmp_path, text, name):
    f = tmp_path / f"{name}.py"
    f.write_text(text.replace('"checked"', f'"{name}"'), encoding="utf-8")
    return f


def test_a_wrong_jacobian_entry_is_caught_and_named(tmp_path):
    assert EXAMPLE.count(RIGHT) == 1
    right = _write(tmp_path, EXAMPLE, "checked-right")
    wrong = _write(tmp_path, EXAMPLE.replace(RIGHT, WRONG), "checked-wrong")
    cli = CliRunner()
    r = cli.invoke(app, ["models", f"{right}:MODEL", "--check", "--speed", "150"])
    assert r.exit_code == 0, r.output
    r = cli.invoke(app, ["models", f"{wrong}:MODEL", "--check", "--speed", "150"])
    assert r.exit_code == 3, r.output
    assert "jac[yd, psid]" in " ".join(r.output.split())
    d = _json_tail(cli.invoke(app, ["models", f"{wrong}:MODEL", "--check", "--json"]).stdout)
    assert d["status"] == "check_failed"
    assert d["worst_jacobian"]["row"] == "yd" and d["worst_jacobian"]["column"] == "psid"
    # the wrong entry is the right one with its sign flipped: analytic = -central difference
    assert d["worst_jacobian"]["analytic"] == pytest.approx(-d["worst_jacobian"]["central_difference"], rel=1e-6)


def _json_tail(stdout: str) -> dict:
    return json.loads(stdout[stdout.index("{"):])


def test_check_needs_a_model_and_a_valid_speed():
    cli = CliRunner()
    r = cli.invoke(app, ["models", "--check"])
    assert r.exit_code == 2 and "needs a model" in r.output
    r = cli.invoke(app, ["models", "survey-wheelset", "--check", "--speed", "-1"])
    assert r.exit_code == 2 and "--speed" in r.output
