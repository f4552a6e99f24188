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
    "BifurcationPoint": {"max_abs_y_m": "max_abs_lateral_m", "max_abs_psi_rad": "max_abs_yaw_rad"},
    "SpecialPoint": {"max_abs_y_m": "max_abs_lateral_m"},
    "FoldResult": {"max_abs_y_m": "max_abs_lateral_m"},
}

#: old names that are derived properties (not fields) of their class
RENAMED_PROPERTIES = {
    "SteadyState": {"max_abs_y_m": "max_abs_lateral_m", "max_abs_psi_rad": "max_abs_yaw_rad"},
    "CycleBranch": {"max_abs_y_m": "max_abs_lateral_m"},
}


def _classes():
    from railhopf.continuation.branch import CycleBranch, SpecialPoint
    from railhopf.continuation.fold import FoldResult
    from railhopf.simulation import SteadyState, Trajectory
    from railhopf.studies.maps import AmplitudeMap
    from railhopf.sweep import BifurcationPoint

    return {"Trajectory": Trajectory, "SteadyState": SteadyState, "CycleBranch": CycleBranch,
            "AmplitudeMap": AmplitudeMap, "BifurcationPoint": BifurcationPoint, "SpecialPoint": SpecialPoint,
            "FoldResult": FoldResult}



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
    assert d["max_abs_lateral_m"] == max(abs(ss.lateral_max_m), abs(ss.lateral_min_m))
    assert "max_abs_yaw_rad" in d and not {"max_abs_y_m", "max_abs_psi_rad"} & set(d)
    one = np.ones(1)
    br = _record(CycleBranch, param="V", values=one, period_s=one, stable=np.ones(1, bool),
                 lateral_max_m=one * 0.004, lateral_min_m=-one * 0.003, floquet_multipliers=np.ones((1, 2)),
                 trivial_error=one, newton_iterations=one, grazing_overlap_m=-one, grazing_surface=("flange",),
                 status=Status.SUCCESS)
    (row,) = br.rows()
    assert row["lateral_max_m"] == 0.004 and row["lateral_min_m"] == -0.003 and row["max_abs_lateral_m"] == 0.004
    assert row["grazing_overlap_m"] == -1.0 and row["grazing_surface"] == "flange"
    assert not {"y_max_m", "y_min_m", "flange_overlap_m", "flange_surface", "max_abs_y_m"} & set(row)


@pytest.mark.parametrize("column", ["max_abs_lateral_m", "max_abs_y_m", "lateral_max_m", "y_max_m"])
def test_a_saved_amplitude_csv_is_read_with_the_new_and_the_old_column(tmp_path, column):
    from railhopf.cli.averaging_cmd import _read_overlay
    from railhopf.plotting import _overlay_xy

    path = tmp_path / "amp.csv"
    path.write_text(f"speed_kmh,{column}\n180,0.004\n200,0.005\n", encoding="utf-8")
    out = _read_overlay(path)
    assert list(out["max_abs_y_m"]) == [0.004, 0.005]
    s, y, _ = _overlay_xy({"speed_kmh": [180.0, 200.0], column: [0.004, 0.005]})
    assert list(y) == [0.004, 0.005]


@pytest.mark.parametrize("cls_name", sorted(RENAMED_PROPERTIES))
def test_old_derived_names_are_properties_that_warn(cls_name):
    cls = _classes()[cls_name]
    for old, new in RENAMED_PROPERTIES[cls_name].items():
        assert isinstance(getattr(cls, old), property) and isinstance(getattr(cls, new), property)
        assert "Deprecated" in getattr(cls, old).__doc__ and new in getattr(cls, old).__doc__


def test_trajectory_summary_uses_the_new_keys():
    from railhopf.simulation import simulate

    tr = simulate(rh.load_preset(), 170 / 3.6, (0.02, 0, 0, 0), 1.0)
    s = tr.summary()
    assert {"max_abs_lateral_m", "max_abs_yaw_rad", "rms_lateral_m"} <= set(s)
    assert not {"max_abs_y_m", "max_abs_psi_rad", "rms_y_m"} & set(s) & set(tr.to_dict())


def test_grazing_contact_and_its_deprecated_old_name():
    import numpy as np

    from railhopf.continuation.branch import CycleBranch
    from railhopf.results import Status

    one = np.ones(1)
    br = _record(CycleBranch, param="V", values=one, period_s=one, stable=np.ones(1, bool),
                 lateral_max_m=one * 0.004, lateral_min_m=-one * 0.003, floquet_multipliers=np.ones((1, 2)),
                 trivial_error=one, newton_iterations=one, grazing_overlap_m=-one, grazing_surface=("flange",),
                 status=Status.SUCCESS, special_points=(), folds=(), grazing=())
    new = br.grazing_contact()
    assert new["has_grazing"] is True and "has_flange" not in new and new["min_clearance_m"] == 1.0
    with pytest.warns(DeprecationWarning, match=r"flange_contact\(\) is deprecated.*use grazing_contact\(\)"):
        assert br.flange_contact() == new


def test_with_new_keys_reads_a_record_written_with_the_old_keys():
    from railhopf._aliases import RENAMED_KEYS, with_new_keys

    old = {"speed_ms": 50.0, "max_abs_y_m": 0.004, "y_max_m": 0.003, "flange_contact": True}
    assert with_new_keys(old) == {"speed_ms": 50.0, "max_abs_lateral_m": 0.004, "lateral_max_m": 0.003,
                                  "grazing_contact": True}
    # a record with the new keys is returned as it is; a new key already there wins over an old one
    new = {"max_abs_lateral_m": 0.004}
    assert with_new_keys(new) is new
    assert with_new_keys({"max_abs_y_m": 1.0, "max_abs_lateral_m": 2.0}) == {"max_abs_lateral_m": 2.0}
    assert len(set(RENAMED_KEYS.values())) == len(RENAMED_KEYS)


def _old_point_record(v):
    """A sweep point as the store wrote it before the generic key names."""
    return {"key": f"up@{v}", "parameter": None, "value": None, "direction": "up", "speed_ms": v,
            "speed_kmh": v * 3.6, "max_abs_y_m": 0.004, "amplitude_y_m": 0.004, "equilibrium_y_m": 0.0,
            "max_abs_psi_rad": 0.0004, "frequency_hz": 5.0, "converged": True, "hunting": True,
            "motion": "periodic", "lyapunov_per_s": None, "poincare_y_m": [0.004], "simulated_time_s": 10.0,
            "status": "success", "message": "success", "x_final": [0.004, 0, 0, 0], "start": "previous",
            "n_steps": 1, "n_rhs": 1}


def test_a_sweep_store_written_with_the_old_keys_is_read(tmp_path):
    import json

    from railhopf.execution.store import POINTS_FILE, read_records
    from railhopf.results import Status
    from railhopf.sweep import BifurcationPoint

    (tmp_path / POINTS_FILE).write_text("".join(json.dumps(_old_point_record(v)) + "\n" for v in (50.0, 55.0)),
                                        encoding="utf-8")
    recs = read_records(tmp_path / POINTS_FILE)
    pts = [BifurcationPoint.from_record(r) for r in recs.values()]
    assert [p.max_abs_lateral_m for p in pts] == [0.004, 0.004] and pts[0].max_abs_yaw_rad == 0.0004
    assert pts[0].status is Status.SUCCESS
    row = pts[0].row()
    assert row["max_abs_lateral_m"] == 0.004 and "max_abs_y_m" not in row


def test_a_sweep_chain_follows_an_attractor_from_an_old_record():
    from railhopf.sweep import SweepOptions, make_chains

    (up,) = make_chains(rh.load_preset(), [50.0, 55.0], "up", options=SweepOptions())
    old = _old_point_record(50.0)
    del old["amplitude_y_m"]
    assert up.task(1, old).start == "previous"


def test_report_stages_read_an_upstream_cache_written_with_the_old_keys():
    """The brute-force points and the continued branch of a stage cache from before the renames
    give the same overlays as the new keys."""
    from railhopf._aliases import with_new_keys
    from railhopf.plotting import _overlay_xy

    old_points = [{"speed_kmh": 180.0, "direction": "down", "max_abs_y_m": 0.004, "hunting": True, "converged": True}]
    new = [with_new_keys(q) for q in old_points]
    assert new[0]["max_abs_lateral_m"] == 0.004
    old_branch = {"speed_kmh": [180.0, 200.0], "max_abs_y_m": [0.004, 0.005], "stable": [True, False]}
    s, y, st = _overlay_xy(with_new_keys(old_branch))
    assert list(y) == [0.004, 0.005] and list(st) == [True, False]


def test_attractor_rows_use_the_new_keys_and_read_old_records():
    from railhopf.attractors.result import ROW_KEYS, row_of

    assert {"lateral_max_m", "lateral_min_m", "grazing_clearance_m", "grazing_surface", "grazing_contact"} <= set(ROW_KEYS)
    assert not {"y_max_m", "y_min_m", "flange_clearance_m", "flange_surface", "flange_contact"} & set(ROW_KEYS)
    old = {"speed_ms": 50.0, "mode": "sweep", "y_max_m": 0.004, "y_min_m": -0.004, "flange_clearance_m": 0.001,
           "flange_surface": "flange_left", "flange_contact": False}
    r = row_of(old, "flange")
    assert (r["lateral_max_m"], r["lateral_min_m"], r["grazing_clearance_m"], r["grazing_surface"],
            r["grazing_contact"]) == (0.004, -0.004, 0.001, "flange_left", False)


def test_the_assess_attractor_table_reads_a_summary_written_with_the_old_keys():
    from railhopf.report.assess_html import _nonlinear

    row = {"speed_kmh": 180.0, "chain": "flange", "stage": "sweep", "verdict": "persists", "motion": "periodic",
           "amplitude_m": 0.004, "frequency_hz": 5.0}
    summary = {"nonlinear_critical_speed_ms": 50.0, "nonlinear_critical_speed_kmh": 180.0, "method": "attractors",
               "nonlinear_bracket_ms": [49.0, 50.0], "resolution_ms": 1.0,
               "attractors": [{**row, "flange_clearance_m": 0.0015}, {**row, "grazing_clearance_m": 0.0015}]}
    html = _nonlinear(summary)
    assert html.count("1.500") == 2


def test_a_diagram_written_with_the_old_provenance_key_has_its_grazing_level():
    import dataclasses

    from railhopf.results import Provenance
    from railhopf.sweep import BifurcationDiagram

    d = _record(BifurcationDiagram, provenance=Provenance({}, "", {"flange_clearance_m": 0.0091}))
    assert d.grazing_level_m == 0.0091
    d2 = dataclasses.replace(d, provenance=Provenance({}, "", {"grazing_level_m": 0.0091}))
    assert d2.grazing_level_m == 0.0091


# --- status codes parsed back from files -------------------------------------------------------

def test_status_from_code_is_the_inverse_of_code():
    from railhopf.results import Status

    for s in Status:
        assert Status.from_code(s.code) is s


@pytest.mark.parametrize("bad", ["", "Success", "diverged: x", "nope"])
def test_status_from_code_rejects_an_unknown_code_naming_the_allowed(bad):
    from railhopf.errors import ParameterError
    from railhopf.results import Status

    with pytest.raises(ParameterError, match=r"unknown; allowed: 'success', 'diverged'.*'check_failed'"):
        Status.from_code(bad)
