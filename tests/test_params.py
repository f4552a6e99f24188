"""Parameters: presets, TOML files, overrides and every bad input named in the issue."""

import math

import pytest

import railhopf as rh
from railhopf.models.wheelset.params import NAMES, DamperWarning

from helpers import survey


def test_preset_has_the_issue_values_and_provenance():
    p = survey()
    expected = dict(m_w=1500, I_wx=900, I_wy=110, I_wz=900, a=0.7465, b=1.0, R0=0.43, conicity=0.2, f11=7e6,
                    f33=7e6, f12=1e3, f22=10, Ky=0.5e6, Cy=5e3, Kr=1.46e7, delta=0.0091, C1=2e4, C2=-5e4,
                    C3=5e4, C4=-1e4, g=9.81, Kx=9.0611e5)
    for k, v in expected.items():
        assert getattr(p, k) == v, k
    assert p.axle_load is None and p.W == pytest.approx(1500 * 9.81)
    assert p.variant == "gyroscopic" and p.G == 110 - 900
    assert p.provenance["Kx"].startswith("calibrated")
    assert p.provenance["m_w"] == "representative"
    assert set(NAMES) == set(expected) | {"axle_load"}


def test_params_are_frozen_and_replace_validates():
    p = survey()
    with pytest.raises(Exception):
        p.Kx = 1.0
    q = p.replace(Kx=1.2e6)
    assert q.Kx == 1.2e6 and p.Kx == 9.0611e5 and q.provenance["Kx"] == "override"
    assert p.with_variant("yang-ahmadian").G == 0.0


@pytest.mark.parametrize(
    "change, message",
    [
        ({"m_w": 0.0}, r"m_w=0 is not allowed: m_w \(wheelset mass\) must be > 0 kg"),
        ({"I_wz": -5.0}, r"I_wz=-5 is not allowed: .* must be > 0"),
        ({"a": -0.7}, r"a=-0.7 is not allowed: .* must be > 0 m"),
        ({"R0": 0}, r"R0=0 is not allowed"),
        ({"Ky": -1.0}, r"Ky=-1 is not allowed: .* must be >= 0 N/m"),
        ({"Cy": -3.0}, r"Cy=-3 is not allowed: .* must be >= 0 N s/m"),
        ({"f11": -7e6}, r"f11=-7e\+06 is not allowed: .* must be >= 0 N"),
        ({"Kx": float("nan")}, r"Kx=nan is not finite"),
        ({"Kr": float("inf")}, r"Kr=inf is not finite"),
        ({"delta": "wide"}, r"delta='wide' is not a number"),
    ],
)
def test_bad_values_name_the_parameter(change, message):
    with pytest.raises(rh.ParameterError, match=message):
        survey().replace(**change)


def test_misspelt_key_suggests_closest_name():
    with pytest.raises(rh.ConfigError, match=r"unknown parameter 'Kxx' \(did you mean 'Kx'\?\)"):
        rh.apply_overrides(survey(), ["Kxx=1e6"])
    with pytest.raises(rh.ConfigError, match=r"unknown parameter 'conicty' \(did you mean 'conicity'\?\)"):
        survey().replace(conicty=0.3)


def test_override_values():
    p = rh.apply_overrides(survey(), ["Kx=1.2e6", "delta = 0.008"])
    assert p.Kx == 1.2e6 and p.delta == 0.008
    with pytest.raises(rh.ConfigError, match=r"value 'abc' is not a number"):
        rh.apply_overrides(survey(), ["Kx=abc"])
    with pytest.raises(rh.ConfigError, match=r"not of the form name=value"):
        rh.apply_overrides(survey(), ["Kx"])
    assert rh.apply_overrides(survey(), ["axle_load=0"]).W == 0.0  # W = 0 is accepted


def test_unknown_preset_and_variant():
    with pytest.raises(rh.ConfigError, match=r"unknown preset 'survey2021' \(did you mean 'survey2012'\?\)"):
        rh.load_preset("survey2021")
    with pytest.raises(rh.ConfigError, match=r"variant='yang' is unknown \(did you mean 'yang-ahmadian'\?\)"):
        survey().with_variant("yang")


def test_toml_config_roundtrip_and_errors(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text(survey().replace(Kx=1.1e6).to_toml())
    q = rh.load_config(f)
    assert q == survey().replace(Kx=1.1e6)
    g = tmp_path / "base.toml"
    g.write_text('preset = "survey2012"\n[params]\nKx = 1.3e6\ndelta = { value = 0.008, provenance = "measured" }\n')
    q = rh.load_config(g)
    assert q.Kx == 1.3e6 and q.delta == 0.008 and q.provenance["delta"] == "measured" and q.m_w == 1500
    bad = tmp_path / "bad.toml"
    bad.write_text("[params\nKx = 1")
    with pytest.raises(rh.ConfigError, match="malformed TOML"):
        rh.load_config(bad)
    typo = tmp_path / "typo.toml"
    typo.write_text('preset = "survey2012"\n[params]\nKy_ = 1.0\n')
    with pytest.raises(rh.ConfigError, match=r"unknown parameter 'Ky_' \(did you mean 'Ky'\?\)"):
        rh.load_config(typo)
    partial = tmp_path / "partial.toml"
    partial.write_text("[params]\nKx = 1.0\n")
    with pytest.raises(rh.ConfigError, match="missing parameters"):
        rh.load_config(partial)
    with pytest.raises(rh.ConfigError, match="does not exist"):
        rh.load_config(tmp_path / "nope.toml")


def test_non_monotonic_damper_is_accepted_with_a_warning():
    with pytest.warns(DamperWarning, match="negative slope"):
        p = survey().replace(C2=-2e5)
    assert p.C2 == -2e5
    # the preset damper is monotonic for |v| <= 1 m/s: no warning
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        survey().replace(C1=2e4)


def test_bad_speeds_in_api():
    with pytest.raises(rh.ParameterError, match=r"speed=-3.0 is not allowed: a speed must be finite and > 0"):
        rh.linear_matrix(survey(), -3.0)
    with pytest.raises(rh.ParameterError, match=r"vmax=10 m/s must be larger than vmin=20"):
        rh.critical_speed(survey(), vmin=20, vmax=10)
    with pytest.raises(rh.ParameterError, match="is not a number"):
        rh.eigen(survey(), ["fast"])
    assert math.isfinite(rh.critical_speed(survey()).critical_speed_ms)


def test_a_model_whose_parameters_all_have_defaults_needs_no_preset():
    """No preset, every parameter with a default: load_preset(model=...) gives the defaults
    (source 'defaults'); one parameter without a default: the error names it."""
    import dataclasses

    import railhopf as rh
    from railhopf.errors import ConfigError

    base = rh.get_model("hopf-normal-form")
    free = dataclasses.replace(base, name="hopf-no-preset", presets={}, default_preset=None, origin=None)
    assert all(q.default is not None for q in free.parameters)
    p = rh.load_preset(model=free)
    assert p.source == "defaults"
    assert [getattr(p, q.name) for q in free.parameters] == [q.default for q in free.parameters]
    first = dataclasses.replace(free.parameters[0], default=None)
    strict = dataclasses.replace(free, name="hopf-strict", parameters=(first, *free.parameters[1:]))
    with pytest.raises(ConfigError, match=f"no default for {first.name}"):
        rh.load_preset(model=strict)
