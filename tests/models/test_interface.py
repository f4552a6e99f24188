"""The model interface: registry, entry points, references, parameter sets of any model, clear
errors for bad models and for capabilities a model lacks, the symmetry it declares."""

from __future__ import annotations

import importlib.metadata
import pickle
import re

import numpy as np
import pytest
from numba import njit

import railhopf as rh
from railhopf.models import registry
from railhopf.models.reference import hopf_dfdmu, hopf_jac, hopf_rhs

from helpers import survey


def test_builtin_models_and_default():
    names = rh.available_models()
    for n in ("survey-wheelset", "hopf-normal-form", "van-der-pol", "linear"):
        assert n in names
    p = rh.load_preset()
    assert p.model.name == "survey-wheelset" and p.source == "survey2012"
    assert p.model.state_names == ("y", "yd", "psi", "psid") and p.model.lateral == "y"


def test_unknown_model_suggests_the_closest_name():
    with pytest.raises(rh.ConfigError, match=r"unknown model 'survey-wheelst' \(did you mean 'survey-wheelset'\?\)"):
        rh.get_model("survey-wheelst")
    with pytest.raises(rh.ConfigError, match="cannot be imported"):
        rh.get_model("no_such_module_xyz:MODEL")
    with pytest.raises(rh.ConfigError, match="has no attribute"):
        rh.get_model("helpers:NO_SUCH_MODEL")
    with pytest.raises(rh.ConfigError, match="is a function, not a railhopf.models.Model"):
        rh.get_model("helpers:survey")


def test_entry_point_group_finds_an_installed_model(monkeypatch):
    ep = importlib.metadata.EntryPoint(name="ep-bogie", value="bogie_model:MODEL", group=registry.ENTRY_POINT_GROUP)

    def fake(group=None):
        return [ep] if group == registry.ENTRY_POINT_GROUP else []

    monkeypatch.setattr(importlib.metadata, "entry_points", fake)
    monkeypatch.setattr(registry, "_entry_points_loaded", False)
    monkeypatch.setattr(registry, "_BUILTINS", dict(registry._BUILTINS))
    assert "ep-bogie" in rh.available_models()
    assert rh.get_model("ep-bogie").name == "test-bogie-14"


def test_parameter_sets_of_a_generic_model_validate_and_pickle():
    p = rh.load_preset(model="hopf-normal-form")
    assert (p.omega, p.c1, p.c2, p.d1) == (1.0, 2.0, -1.0, 0.0)
    q = p.replace(c1=-2.0)
    assert q.c1 == -2.0 and p.c1 == 2.0 and q.provenance["c1"] == "override"
    with pytest.raises(rh.ConfigError, match=r"unknown parameter 'c3' \(did you mean 'c2'\?\)"):
        p.replace(c3=1.0)
    with pytest.raises(rh.ParameterError, match="omega=nan is not finite"):
        p.replace(omega=float("nan"))
    with pytest.raises(AttributeError, match="frozen"):
        p.c1 = 3.0
    assert pickle.loads(pickle.dumps(q)) == q  # worker processes receive parameter sets by pickle
    assert rh.apply_overrides(p, ["c2=-0.5"]).c2 == -0.5


def test_config_file_names_its_model(tmp_path):
    f = tmp_path / "hopf.toml"
    f.write_text('model = "hopf-normal-form"\n[params]\nomega = 2.0\n')
    p = rh.load_config(f)
    assert p.model.name == "hopf-normal-form" and p.omega == 2.0
    with pytest.raises(rh.ConfigError, match="is for model 'hopf-normal-form', not 'survey-wheelset'"):
        rh.load_config(f, model="survey-wheelset")
    with pytest.raises(rh.ConfigError, match="preset='' is empty"):
        rh.resolve_params(preset="")


def test_engines_reject_something_that_is_not_a_parameter_set():
    with pytest.raises(rh.ParameterError, match=r"did you mean railhopf.load_preset\('survey2012'\)"):
        rh.critical_speed("survey2012")


def test_a_model_with_a_plain_python_kernel_is_refused_with_the_signature():
    def rhs(x, V, p, out):  # not compiled
        out[:] = 0.0

    with pytest.raises(rh.ConfigError, match=r"rhs=.* is not a numba-compiled function"):
        rh.Model("bad", "", (rh.State("x", "-"), rh.State("v", "-")), (), rh.Kernels(rhs, hopf_jac, hopf_dfdmu),
                 pack=lambda p: np.zeros(4))


def test_model_definition_errors_name_the_entry():
    st = (rh.State("x", "-"), rh.State("v", "-"))
    k = rh.Kernels(hopf_rhs, hopf_jac, hopf_dfdmu)
    with pytest.raises(rh.ConfigError, match="lateral='q' is not a state"):
        rh.Model("bad", "", st, (), k, pack=lambda p: np.zeros(4), lateral="q")
    with pytest.raises(rh.ConfigError, match="surface 's' has component 5"):
        rh.Model("bad", "", st, (), k, pack=lambda p: np.zeros(4), surfaces=(rh.Surface("s", 5),))
    with pytest.raises(rh.ConfigError, match="engine='fast'"):
        rh.Model("bad", "", st, (), k, pack=lambda p: np.zeros(4), engine="fast")
    with pytest.raises(rh.ConfigError, match="already registered"):
        rh.register_model(rh.Model("survey-wheelset", "", st, (), k, pack=lambda p: np.zeros(4)))


def test_averaging_is_refused_for_other_models_with_a_clear_message():
    from railhopf import averaging

    with pytest.raises(rh.ParameterError, match="averaging is implemented for survey-wheelset, not for model "
                                                "'hopf-normal-form'"):
        averaging.amplitude_equations(rh.load_preset(model="hopf-normal-form"))


def test_declared_symmetry_holds_for_the_survey_wheelset():
    """f(S x) = S f(x) with S = -I: the y -> -y reflection of straight track (dead zone and damper
    law are odd), on random states in and out of flange contact."""
    p = survey()
    S = np.diag(p.model.symmetry)
    rng = np.random.default_rng(5)
    for _ in range(20):
        x = rng.normal(size=4) * np.array([0.015, 0.3, 0.01, 0.3])
        np.testing.assert_array_equal(p.model.rhs(p, 45.0, S @ x), S @ p.model.rhs(p, 45.0, x))


def test_state_checks_name_the_states():
    p = survey()
    with pytest.raises(rh.ParameterError, match=r"x0 has 3 entries; the state of survey-wheelset has 4: \(y \[m\]"):
        p.model.check_state([0.0, 0.0, 0.0])
    with pytest.raises(rh.ParameterError, match="x0='abcd' is not a list of numbers"):
        p.model.check_state("abcd")
    with pytest.raises(rh.ParameterError, match=r"x0=\[nan, 0.0, 0.0, 0.0\] has non-finite entries"):
        p.model.check_state([float("nan"), 0, 0, 0])


def test_phase_state_is_chosen_from_the_state_kinds():
    """Without phase=: the velocity named after the lateral state, else the first velocity state
    after it, else (no velocity states) the state after the lateral one."""
    k = rh.Kernels(hopf_rhs, hopf_jac, hopf_dfdmu)
    pack = lambda p: np.zeros(4)  # noqa: E731
    named = (rh.State("psi", "rad", "position"), rh.State("y", "m", "position"), rh.State("psid", "rad/s", "velocity"),
             rh.State("yd", "m/s", "velocity"))
    assert rh.Model("p1", "", named, (), k, pack=pack, lateral="y").phase == "yd"
    by_kind = (rh.State("y", "m", "position"), rh.State("z", "m", "position"), rh.State("v", "m/s", "velocity"))
    assert rh.Model("p2", "", by_kind, (), k, pack=pack).phase == "v"
    first_order = (rh.State("x1", "-"), rh.State("x2", "-"), rh.State("x3", "-"))
    assert rh.Model("p3", "", first_order, (), k, pack=pack, lateral="x2").phase == "x3"
    assert rh.Model("p4", "", named, (), k, pack=pack, lateral="y", phase="psid").phase == "psid"


def test_pack_returning_a_list_works_and_anything_else_is_named():
    """The kernels read a float64 vector: a list of numbers is converted, text or a matrix is a
    ConfigError naming the model at the first use, not a numba type error inside an engine."""
    import dataclasses

    base = rh.get_model("hopf-normal-form")
    p = rh.load_preset(model=base)
    as_list = dataclasses.replace(base, name="hopf-list-pack", origin=None, pack=lambda q: list(base.pack(q)))
    x = np.array([0.01, 0.0])
    assert np.array_equal(as_list.rhs(p, 0.1, x), base.rhs(p, 0.1, x))
    for bad, what in ((lambda q: ["a", "b"], "not numbers"), (lambda q: np.zeros((2, 2)), "shape (2, 2)")):
        m = dataclasses.replace(base, name="hopf-bad-pack", origin=None, pack=bad)
        with pytest.raises(rh.ConfigError, match=f"model 'hopf-bad-pack': pack\\(params\\) returned .*{re.escape(what)}"):
            m.rhs(p, 0.1, x)


@njit
def _rhs_leaves_one_unset(x, V, p, out):
    out[0] = x[1]


@njit(error_model="numpy")
def _rhs_divides_by_a_zero_parameter(x, V, p, out):
    out[0] = x[1]
    out[1] = -x[0] / p[0]


def test_kernels_are_probed_once_at_the_first_pack_with_a_clear_error():
    """A right-hand side that leaves an entry unset or gives a non-finite value is a ConfigError
    naming the kernel, the entry and its state at the first use -- not garbage in an engine. A
    correct model passes, and is probed only once."""
    import dataclasses

    base = rh.get_model("hopf-normal-form")
    p = rh.load_preset(model=base)
    x = np.array([0.01, 0.0])
    names = base.state_names
    cases = ((_rhs_leaves_one_unset, f"rhs never writes out\\[1\\] \\({names[1]}\\) at the test state"),
             (_rhs_divides_by_a_zero_parameter,
              f"rhs gives (-?inf|nan) for out\\[1\\] \\({names[1]}\\) at the test state"))
    for k, (fn, msg) in enumerate(cases):
        kernels = dataclasses.replace(base.kernels, rhs=fn)
        m = dataclasses.replace(base, name=f"probe-{k}", origin=None, kernels=kernels,
                                pack=lambda q: np.zeros(len(base.pack(q))))
        with pytest.raises(rh.ConfigError, match=f"model 'probe-{k}': {msg}"):
            m.rhs(p, 0.1, x)
    calls = []
    good = dataclasses.replace(base, name="probe-good", origin=None,
                               pack=lambda q: calls.append(1) or np.asarray(base.pack(q)))
    assert np.array_equal(good.rhs(p, 0.1, x), base.rhs(p, 0.1, x))
    good.rhs(p, 0.1, x)
    assert len(calls) == 2  # two packs, and no probe error at either
