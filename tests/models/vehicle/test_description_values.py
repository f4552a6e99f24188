"""A vehicle file's masses, inertias, rolling radii and parameter values are checked against
their sign when the file is read (and again for every parameter set): the error names the file,
the entry and the value, instead of a model that is 'unstable over the whole range'."""

from __future__ import annotations

from importlib import resources

import pytest
from typer.testing import CliRunner

from railhopf.cli import app
from railhopf.errors import ConfigError, ParameterError
from railhopf.models.params import load_preset
from railhopf.models.vehicle.builder import vehicle_from_text
from railhopf.models.vehicle.description import parse_vehicle_text

SURVEY = resources.files("railhopf.models.vehicle").joinpath("vehicles/survey_wheelset.toml").read_text("utf-8")
BOGIE = resources.files("railhopf.models.vehicle").joinpath("vehicles/cooperrider_bogie.toml").read_text("utf-8")


def edited(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


def refused(text, *words):
    with pytest.raises(ConfigError) as err:
        parse_vehicle_text(text, "my_bogie.toml")
    msg = str(err.value)
    assert msg.startswith("my_bogie.toml: "), msg
    for w in words:
        assert w in msg, (w, msg)
    return msg


@pytest.mark.parametrize("mass", ["0", "-5.0"])
def test_a_zero_or_negative_mass_is_refused_naming_the_body(mass):
    refused(edited(BOGIE, 'mass = "m_f"', f"mass = {mass}"), f"bodies.frame.mass = {float(mass):g} kg", "must be > 0")


def test_a_negative_inertia_and_a_zero_dividing_inertia_are_refused():
    refused(edited(BOGIE, 'inertia = ["Ix_f", "Iy_f", "Iz_f"]', 'inertia = ["Ix_f", "Iy_f", -3.0]'),
            "bodies.frame.inertia[2] = -3 kg m^2", "must be > 0")
    # the frame pitches: the inertia that divides its pitch equation cannot be 0
    refused(edited(BOGIE, 'pitch_inertia = "I_pitch_f"', "pitch_inertia = 0"), "bodies.frame.pitch_inertia = 0")


def test_an_inertia_of_an_absent_dof_may_be_zero_but_not_negative():
    # the survey wheelset has only y and psi: its roll inertia divides nothing
    parse_vehicle_text(edited(SURVEY, 'inertia = ["I_wx", "I_wy", "I_wz"]', 'inertia = [0, "I_wy", "I_wz"]'))
    refused(edited(SURVEY, 'inertia = ["I_wx", "I_wy", "I_wz"]', 'inertia = [-1, "I_wy", "I_wz"]'),
            "bodies.ws.inertia[0] = -1 kg m^2", "must be >= 0")


def test_a_negative_rolling_radius_is_refused():
    refused(edited(BOGIE, 'rolling_radius = "r0_w"', "rolling_radius = -0.42"), "bodies.ws1.rolling_radius = -0.42 m")


def test_a_parameter_breaking_its_rule_names_the_file_and_the_parameters_entry():
    refused(edited(BOGIE, "m_w = { value = 1022.0", "m_w = { value = -1"), "parameters.m_w = -1 kg", "must be > 0")
    refused(edited(BOGIE, "I_pitch_car = 2.80e5", "I_pitch_car = -2.80e5"),
            "presets.dytsi.params.I_pitch_car = -280000", "must be > 0")


def test_a_parameter_reference_is_checked_after_resolution():
    # a rule 'real' lets m_w = -1 through the parameters table; used as a mass it is refused
    text = edited(BOGIE, 'm_w = { value = 1022.0, unit = "kg", rule = "positive"', 'm_w = { value = -1, unit = "kg", '
                  'rule = "real"')
    refused(text, "bodies.ws1.mass = 'm_w' = -1 kg", "must be > 0")
    # and for a parameter set made later (--set): a ParameterError naming the entry
    model = vehicle_from_text(edited(SURVEY, 'm_w = { value = 1500.0, unit = "kg", rule = "positive"',
                                     'm_w = { value = 1500.0, unit = "kg", rule = "real"'), "my_ws.toml")
    params = load_preset("survey2012", model=model)
    with pytest.raises(ParameterError, match=r"my_ws.toml: bodies.ws.mass = 'm_w' = -2 kg: must be > 0"):
        params.replace(m_w=-2.0)


def test_the_cli_refuses_a_massless_vehicle_in_one_line(tmp_path):
    f = tmp_path / "my_ws.toml"
    f.write_text(edited(SURVEY, 'mass = "m_w"', "mass = 0"))
    r = CliRunner().invoke(app, ["critical-speed", "--model", str(f)])
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "my_ws.toml: bodies.ws.mass = 0 kg: must be > 0" in lines[0], r.output
