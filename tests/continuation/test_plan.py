"""The defaults of ``continue_hunting`` (``continuation/plan.py``) are the command's: the API called
with ``params`` alone gives what ``railhopf continue`` prints, and a vehicle's start is the same
choice from both."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app
from railhopf.continuation import continue_hunting, default_options, driver, hunting_plan
from railhopf.errors import ParameterError
from railhopf.linear import critical_speed

runner = CliRunner()


def cli_json(*args) -> dict:
    r = runner.invoke(app, ["continue", *args, "--json"])
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)


def api_json(br) -> dict:
    """The result as ``--json`` prints it (JSON keeps every bit of a float)."""
    return json.loads(json.dumps(br.to_dict(), allow_nan=False))


def without_times(d):
    if isinstance(d, dict):
        return {k: without_times(v) for k, v in d.items() if k != "time_s"}
    if isinstance(d, list):
        return [without_times(v) for v in d]
    return d


@pytest.mark.parametrize("symmetric", [False, True])
def test_api_defaults_give_the_commands_survey2012_branch_to_the_last_bit(symmetric):
    """`railhopf continue [--symmetric] --json` and continue_hunting(survey2012[, options with
    symmetric]) are the same result, every cycle, multiplier and special point equal (only the
    run times differ). The range is the survey's 100-260 km/h, and the fold the 156.531 km/h of
    the survey's branch (test_wheelset; quoted in docs/continuation.md to 1e-6 km/h)."""
    p = rh.load_preset("survey2012")
    br = continue_hunting(p, options=default_options(p, symmetric=True) if symmetric else None)
    d = cli_json(*(["--symmetric"] if symmetric else []))
    assert without_times(d) == without_times(api_json(br))
    opts = d["provenance"]["options"]
    assert (opts["vmin"], opts["vmax"], opts["start"]) == (100 / 3.6, 260 / 3.6, "hopf")
    assert "auto_start" not in d["stats"]  # the survey wheelset has no simulated start rule
    assert d["nonlinear_critical_speed_kmh"] == pytest.approx(156.531023, abs=1e-5)


class _Stop(Exception):
    pass


@pytest.fixture
def engine_calls(monkeypatch):
    """The arguments continue_cycles gets (it is stopped there: no branch is computed)."""
    calls = []

    def record(problem, **kw):
        calls.append({k: v for k, v in kw.items() if k not in ("progress", "checkpoint")})
        raise _Stop

    monkeypatch.setattr(driver, "continue_cycles", record)
    return calls


def test_a_vehicles_start_is_the_same_from_the_api_and_the_command(engine_calls):
    """The bogie's default start, from the API and from `railhopf continue` (text and JSON): the
    cycle simulated at 0.92 x its linear critical speed in the range 0.6-1.4 x the critical
    speed, one fold each way. The numbers are recomputed here from linear.critical_speed as the
    rule states them, and equal to the bit: the same searches on the same ranges."""
    p = rh.load_preset(model="cooperrider-bogie")
    vc0 = critical_speed(p).critical_speed_ms
    lo, hi = 0.6 * vc0, 1.4 * vc0
    v0 = 0.92 * critical_speed(p, vmin=lo, vmax=hi).critical_speed_ms
    plan = hunting_plan(p)
    assert (plan.vmin, plan.vmax, plan.start, plan.start_value) == (lo, hi, "simulation", v0)
    assert plan.automatic and plan.options == default_options(p, max_folds=1)
    with pytest.raises(_Stop):
        continue_hunting(p)
    runner.invoke(app, ["continue", "--model", "cooperrider-bogie", "--json"])
    text = runner.invoke(app, ["continue", "--model", "cooperrider-bogie"])
    assert f"start: the cycle simulated at 0.92 x the linear critical speed ({v0 * 3.6:.2f} km/h)" in text.output
    expected = dict(vmin=lo, vmax=hi, start="simulation", start_value=v0, x0=None, ramp_from=None, ramp_rate=1.0,
                    options=plan.options)
    assert engine_calls == [expected] * 3


def test_a_vehicles_start_keeps_a_fold_limit_given_and_the_hopf_start_has_none(engine_calls):
    p = rh.load_preset(model="cooperrider-bogie")
    with pytest.raises(_Stop):
        continue_hunting(p, options=default_options(p, max_folds=2))
    runner.invoke(app, ["continue", "--model", "cooperrider-bogie", "--max-folds", "2", "--json"])
    with pytest.raises(_Stop):
        continue_hunting(p, start="hopf")
    runner.invoke(app, ["continue", "--model", "cooperrider-bogie", "--from", "hopf", "--json"])
    assert [c["options"].max_folds for c in engine_calls] == [2, 2, None, None]
    assert [c["start"] for c in engine_calls] == ["simulation", "simulation", "hopf", "hopf"]
    assert engine_calls[2] == engine_calls[3]


def test_a_vehicles_start_outside_the_range_is_the_hopf_point():
    """0.92 Vc below vmin: there is no simulated start in the range, so the Hopf point (the command
    refused the start value it had made up, which the user never gave)."""
    p = rh.load_preset(model="cooperrider-bogie")
    vc = critical_speed(p).critical_speed_ms
    plan = hunting_plan(p, vmin=0.95 * vc, vmax=1.2 * vc)
    assert plan.start == "hopf" and plan.start_value is None and plan.options.max_folds is None
    assert plan.automatic and "outside the range" in plan.note


def test_a_simulated_start_that_decays_falls_back_to_the_hopf_points_branch():
    """survey-wheelset-blocks is built from vehicle blocks, so it has a vehicle's simulated start:
    at 0.92 Vc, below the survey's fold, the motion decays. The branch is then the one from the
    Hopf point, cycle for cycle, and says why; its fold is the survey wheelset's (the same model
    built by hand) to 1e-7, ten times the blocks' integrator rtol of 1e-8 (measured: 6e-10)."""
    q = rh.load_preset(model="survey-wheelset-blocks")
    br = continue_hunting(q)
    assert "decayed" in br.stats["auto_start_failure"] and br.stats["auto_start"].startswith("the Hopf point")
    assert br.start == "hopf"
    hopf = continue_hunting(q, start="hopf")
    assert without_times({**api_json(br), "stats": {}}) == without_times({**api_json(hopf), "stats": {}})
    survey = continue_hunting(rh.load_preset("survey2012"))
    assert br.nonlinear_critical_speed_ms == pytest.approx(survey.nonlinear_critical_speed_ms, rel=1e-7)
    r = runner.invoke(app, ["continue", "--model", "survey-wheelset-blocks", "--json"])
    assert r.exit_code == 0 and "started at the Hopf point instead" in " ".join(r.stderr.split())
    assert without_times(json.loads(r.stdout)) == without_times(api_json(br))


def test_defaults_that_do_not_exist_are_refused_with_what_to_give():
    p = rh.load_preset("survey2012")
    with pytest.raises(ParameterError, match="no default range .* give vmin and vmax"):
        continue_hunting(p, param="Kx", speed=170 / 3.6, vmin=0.5e6)
    r = runner.invoke(app, ["continue", "--param", "Kx", "--speed", "170"])
    assert r.exit_code == 2 and "give vmin and vmax" in r.output
    with pytest.raises(ParameterError, match="start_value=.*start='simulation'"):
        continue_hunting(p, start_value=200 / 3.6)
    with pytest.raises(ParameterError, match="start='hop'; allowed: 'auto', 'hopf'"):
        continue_hunting(p, start="hop")
    with pytest.raises(ParameterError, match="no linear critical speed of 'van-der-pol'.*give vmin and vmax"):
        continue_hunting(rh.load_preset(model="van-der-pol"))
