"""Renamed API kept for one release: the subpackage ``railhopf.simulate`` is ``railhopf.simulation``
(``rh.simulate`` is the function), and the old module names are the same module objects."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

import pytest

import railhopf as rh
from railhopf import _aliases

OLD_NAMES = ["railhopf.simulate"] + [f"railhopf.simulate.{m}" for m in _aliases.SUBMODULES]


def _run(code: str) -> str:
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def test_rh_simulate_is_the_function_and_simulation_the_subpackage():
    import railhopf.simulation as S

    assert callable(rh.simulate) and rh.simulate is S.simulate
    assert rh.simulation is S and rh.steady_state is S.steady_state and rh.SteadyState is S.SteadyState


def test_every_submodule_of_simulation_has_an_old_name():
    import railhopf.simulation as S

    subs = {m.name for m in pkgutil.iter_modules(S.__path__)}
    assert subs == set(_aliases.SUBMODULES)


def test_old_module_names_are_the_same_module_objects():
    import railhopf.simulation as S
    from railhopf.simulate import IntegratorOptions, simulate
    from railhopf.simulate.trajectory import Trajectory
    from railhopf.simulation import trajectory

    assert simulate is S.simulate and IntegratorOptions is S.IntegratorOptions
    assert Trajectory is trajectory.Trajectory
    for old in OLD_NAMES:
        new = old.replace("railhopf.simulate", "railhopf.simulation")
        assert sys.modules[old] is sys.modules[new] is importlib.import_module(old)
    # importing the old names did not put the module back on the package
    assert rh.simulate is S.simulate and S.trajectory is trajectory


def test_old_names_work_as_the_first_import_of_a_fresh_interpreter():
    """Before railhopf.simulation is imported: each old name, a relative import through the alias (in
    railhopf.continuation), and the function stays the package's attribute."""
    probe = """
import importlib, sys
{first}
import railhopf as rh
import railhopf.simulation as S
from railhopf.simulation.trajectory import Trajectory
assert rh.simulate is S.simulate, rh.simulate
assert T is Trajectory and S.trajectory is sys.modules['railhopf.simulation.trajectory']
for sub in {subs!r}:
    assert sys.modules['railhopf.simulate' + sub] is sys.modules['railhopf.simulation' + sub], sub
    assert importlib.import_module('railhopf.simulate' + sub) is importlib.import_module('railhopf.simulation' + sub)
print('ok')
"""
    subs = ["", *(f".{m}" for m in _aliases.SUBMODULES)]
    for first in ("from railhopf.simulate.trajectory import Trajectory as T",
                  "from railhopf.simulate import Trajectory as T",
                  "import railhopf.simulate.lyapunov\nfrom railhopf.simulate.trajectory import Trajectory as T",
                  "import railhopf.continuation.starts\nfrom railhopf.simulate.trajectory import Trajectory as T"):
        assert _run(probe.format(first=first, subs=subs)).strip().endswith("ok"), first


def test_import_railhopf_imports_no_simulation_module():
    out = _run("import sys, railhopf\nprint(sorted(m for m in sys.modules if 'simulat' in m and "
               "type(sys.modules[m]).__name__ == 'module'))")
    assert out.strip() == "[]"


# --- result fields named after the model's channels; the survey wheelset's names warn ----------

def _record(cls, **values):
    """An instance of the frozen dataclass ``cls`` with ``values`` and None for every other field."""
    import dataclasses

    return cls(**{f.name: values.get(f.name) for f in dataclasses.fields(cls) if f.init})


RENAMED = {  # class -> {old name: new name}
    "Trajectory": {"extrema_y_t_s": "lateral_extrema_t_s", "extrema_y_m": "lateral_extrema_m",
                   "extrema_psi_t_s": "yaw_extrema_t_s", "extrema_psi_rad": "yaw_extrema_rad"},
    "SteadyState": {"y_max_m": "lateral_max_m", "y_min_m": "lateral_min_m", "psi_max_rad": "yaw_max_rad",
                    "psi_min_rad": "yaw_min_rad", "extrema_y_t_s": "lateral_extrema_t_s",
                    "extrema_y_m": "lateral_extrema_m"},
    "CycleBranch": {"y_max_m": "lateral_max_m", "y_min_m": "lateral_min_m", "delta_m": "grazing_level_m",
                    "flange_overlap_m": "grazing_overlap_m", "flange_surface": "grazing_surface"},
    "AmplitudeMap": {"delta_m": "grazing_level_m"},
}


def _classes():
    from railhopf.continuation.branch import CycleBranch
    from railhopf.simulation import SteadyState, Trajectory
    from railhopf.studies.maps import AmplitudeMap

    return {"Trajectory": Trajectory, "SteadyState": SteadyState, "CycleBranch": CycleBranch,
            "AmplitudeMap": AmplitudeMap}



@pytest.mark.parametrize("cls_name", sorted(RENAMED))
def test_old_field_names_are_read_only_properties_that_warn(cls_name):
    import dataclasses

    cls = _classes()[cls_name]
    fields = {f.name for f in dataclasses.fields(cls)}
    values = {new: object() for new in RENAMED[cls_name].values()}
    rec = _record(cls, **values)
    for old, new in RENAMED[cls_name].items():
        assert new in fields and old not in fields
        with pytest.warns(DeprecationWarning, match=f"{old} is deprecated.*use {new}"):
            assert getattr(rec, old) is values[new]
        with pytest.raises(AttributeError):
            setattr(rec, old, 1.0)


def test_bifurcation_diagram_grazing_level_and_its_old_name():
    from railhopf.sweep import BifurcationDiagram

    assert isinstance(BifurcationDiagram.delta_m, property)
    assert isinstance(BifurcationDiagram.grazing_level_m, property)


def test_outputs_use_the_new_keys():
    import numpy as np

    from railhopf.continuation.branch import CycleBranch
    from railhopf.results import Status
    from railhopf.simulation import SteadyState, steady_state

    ss = steady_state(rh.load_preset(), 170 / 3.6, (0.02, 0, 0, 0), 1.0)
    assert isinstance(ss, SteadyState)
    d = ss.to_dict()
    assert {"lateral_max_m", "lateral_min_m", "yaw_max_rad", "yaw_min_rad"} <= set(d)
    assert not {"y_max_m", "y_min_m", "psi_max_rad", "psi_min_rad"} & set(d)
    assert d["max_abs_y_m"] == max(abs(ss.lateral_max_m), abs(ss.lateral_min_m))
    one = np.ones(1)
    br = _record(CycleBranch, param="V", values=one, period_s=one, stable=np.ones(1, bool),
                 lateral_max_m=one * 0.004, lateral_min_m=-one * 0.003, floquet_multipliers=np.ones((1, 2)),
                 trivial_error=one, newton_iterations=one, grazing_overlap_m=-one, grazing_surface=("flange",),
                 status=Status.SUCCESS)
    (row,) = br.rows()
    assert row["lateral_max_m"] == 0.004 and row["lateral_min_m"] == -0.003 and row["max_abs_y_m"] == 0.004
    assert row["grazing_overlap_m"] == -1.0 and row["grazing_surface"] == "flange"
    assert not {"y_max_m", "y_min_m", "flange_overlap_m", "flange_surface"} & set(row)


@pytest.mark.parametrize("column", ["max_abs_y_m", "lateral_max_m", "y_max_m"])
def test_a_saved_amplitude_csv_is_read_with_the_new_and_the_old_column(tmp_path, column):
    from railhopf.cli.averaging_cmd import _read_overlay
    from railhopf.plotting import _overlay_xy

    path = tmp_path / "amp.csv"
    path.write_text(f"speed_kmh,{column}\n180,0.004\n200,0.005\n", encoding="utf-8")
    out = _read_overlay(path)
    assert list(out["max_abs_y_m"]) == [0.004, 0.005]
    s, y, _ = _overlay_xy({"speed_kmh": [180.0, 200.0], column: [0.004, 0.005]})
    assert list(y) == [0.004, 0.005]
