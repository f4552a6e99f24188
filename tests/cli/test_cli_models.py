"""``--model`` on the commands and ``railhopf models``; the CLI gives what the API gives."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, list(args))


def test_models_lists_the_builtin_models_with_their_states():
    r = run("models", "--json")
    assert r.exit_code == 0, r.output
    names = {m["name"]: m for m in json.loads(r.stdout)["models"]}
    assert {"survey-wheelset", "hopf-normal-form", "van-der-pol", "linear"} <= set(names)
    assert [s["name"] for s in names["survey-wheelset"]["states"]] == ["y", "yd", "psi", "psid"]
    one = run("models", "survey-wheelset")
    assert one.exit_code == 0 and "flange_right" in one.stdout and "Kx [N/m]" in one.stdout


def test_every_command_has_the_model_option():
    for cmd in ("critical-speed", "eigen", "calibrate", "params", "simulate", "bifurcation", "ramp", "study",
                "continue", "stability-map", "averaging", "reproduce", "critical-speed-map", "amplitude-map"):
        r = run(cmd, "--help")
        assert r.exit_code == 0 and "--model" in r.stdout, cmd


def test_user_model_by_reference_gives_the_api_numbers():
    import bogie_model  # noqa: F401  (the module the reference names; the CLI imports it itself too)

    r = run("critical-speed", "--model", "bogie_model:MODEL", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    api = rh.critical_speed(rh.load_preset(model="test-bogie-14"))
    assert d["critical_speed_kmh"] == pytest.approx(api.critical_speed_kmh, rel=1e-12)
    p = json.loads(run("params", "--model", "test-bogie-14", "--set", "Kx=1.1e6", "--json").stdout)
    assert p["model"] == "test-bogie-14" and next(x for x in p["params"] if x["name"] == "Kx")["value"] == 1.1e6


def test_unknown_model_is_a_one_line_error():
    r = run("critical-speed", "--model", "survey-wheelst")
    assert r.exit_code == 2
    assert "unknown model 'survey-wheelst'" in r.output and "did you mean 'survey-wheelset'" in r.output
    assert "Traceback" not in r.output


def test_no_model_option_means_the_survey_wheelset():
    d = json.loads(run("critical-speed", "--json").stdout)
    assert d["critical_speed_kmh"] == pytest.approx(160.0, abs=1e-3)


def test_user_model_by_file_path_gives_the_api_numbers(tmp_path):
    """--model path/to/file.py:ATTRIBUTE imports the file itself (no package, no sys.path): the
    docs/models.md example saved under a name of its own gives the numbers of the same model
    imported as a module, and an absent file or attribute is a one-line error."""
    from helpers import docs_model_example

    # the model as the page defines it, under a name of its own (the page's registered name is
    # the docs example test's)
    block = docs_model_example("by-file-path")
    f = tmp_path / "my wheelset model.py"
    f.write_text(block, encoding="utf-8")
    r = run("critical-speed", "--model", f"{f}:MODEL", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    model = rh.get_model(f"{f}:MODEL")
    assert model.origin == f"{f.resolve()}:MODEL"
    assert d["critical_speed_kmh"] == pytest.approx(rh.critical_speed(rh.load_preset(model=model)).critical_speed_kmh,
                                                    rel=1e-12)
    r = run("critical-speed", "--model", f"{tmp_path / 'absent.py'}:MODEL")
    assert r.exit_code == 2 and "cannot be imported" in r.output
    r = run("critical-speed", "--model", f"{f}:NOPE")
    assert r.exit_code == 2 and "has no attribute 'NOPE'" in r.output
