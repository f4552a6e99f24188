"""One-parameter studies: one brute-force bifurcation diagram per value of a parameter.

This reproduces the survey's Figs 6–11 (effect of Kr, delta, Cy, Ky, Kx and the conicity on the
hunting amplitude and the critical speeds). Every (value, direction) pair is an independent
attractor-following chain, so a study with n values and ``direction='both'`` has 2n chains that
run in parallel (local thread or process pool, or a Dask cluster: :mod:`.runners`); each finished point is
written at once to ``out/points.jsonl`` (:mod:`.store`), and ``resume=True`` continues an
interrupted study without recomputing finished points.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ParameterError, closest
from ..execution.runners import Timer, managed_runner, run_chains
from ..execution.store import ResultStore
from ..models.params import model_of
from ..results import Provenance, Status, to_jsonable
from ..sweep import (
    BifurcationDiagram,
    SweepOptions,
    check_speeds,
    diagram_from_records,
    make_chains,
    run_point,
)
from ..units import kmh_to_ms, ms_to_kmh

#: parameters a study can vary (axle_load may be None, so it is excluded)
#: default reference speed for the amplitude column [m/s] (200 km/h, above survey2012's Vc)
REFERENCE_SPEED_DEFAULT = kmh_to_ms(200.0)


def check_parameter(params, parameter: str, values) -> np.ndarray:
    """Validate a study parameter name and its values (each through ``params.replace``)."""
    allowed = model_of(params).valued_parameters
    if parameter not in allowed:
        raise ParameterError(f"unknown parameter {parameter!r}{closest(parameter, allowed)}; "
                             f"allowed: {', '.join(allowed)}")
    vals = np.atleast_1d(np.asarray(values, dtype=float))
    if vals.size == 0:
        raise ParameterError("values is empty; give at least one value")
    if not np.all(np.isfinite(vals)):
        raise ParameterError(f"values for {parameter} contain non-finite entries: {vals.tolist()}")
    if np.unique(vals).size != vals.size:
        raise ParameterError(f"values for {parameter} contain duplicates: {vals.tolist()}")
    for v in vals:
        params.replace(**{parameter: float(v)})  # raises ParameterError naming the bad value
    return vals


def study_manifest(kind, params, parameter, values, speeds, direction, disturbance, hunting_state,
                   options: SweepOptions, **extra) -> dict:
    """What a study computes, for the store: a resumed run must compute the same thing."""
    from .._version import __version__

    return to_jsonable({
        "kind": kind, "parameter": parameter,
        "values": None if values is None else [float(v) for v in values],
        "speeds_ms": [float(v) for v in speeds], "direction": direction,
        "disturbance": disturbance, "hunting_state": hunting_state,
        "params": params.as_dict(), "variant": params.variant, "sweep": options.to_dict(),
        "railhopf_version": __version__, **extra,
    })


def open_store(out, manifest, *, resume=False, overwrite=False) -> ResultStore | None:
    return None if out is None else ResultStore(out, manifest, resume=resume, overwrite=overwrite)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Study:
    """Result of :func:`parameter_study`: one :class:`BifurcationDiagram` per value.

    ``table()`` has, per value: linear critical speed, hunting onset (up-sweep), nonlinear
    critical speed (down-sweep) with its resolution, subcritical flag and the steady hunting
    amplitude and frequency at ``reference_speed_ms`` (down-sweep point nearest to it).
    """

    parameter: str
    values: np.ndarray
    diagrams: tuple
    reference_speed_ms: float
    direction: str
    status: Status
    message: str
    provenance: Provenance
    stats: dict = field(default_factory=dict)

    @property
    def reference_speed_kmh(self) -> float:
        return ms_to_kmh(self.reference_speed_ms)

    def diagram(self, value: float) -> BifurcationDiagram:
        k = int(np.argmin(np.abs(self.values - value)))
        return self.diagrams[k]

    def table(self) -> list[dict]:
        rows = []
        ref_dir = "down" if self.direction in ("down", "both") else "up"
        for v, d in zip(self.values, self.diagrams):
            s = d.summary()
            p = d.point(self.reference_speed_ms, ref_dir)
            ok = p.converged and p.status.ok
            rows.append({
                "parameter": self.parameter, "value": float(v),
                "linear_critical_speed_kmh": s["linear_critical_speed_kmh"],
                "hunting_onset_kmh": s["hunting_onset_kmh"],
                "nonlinear_critical_speed_kmh": s["nonlinear_critical_speed_kmh"],
                "nonlinear_critical_resolution_kmh": s["nonlinear_critical_resolution_kmh"],
                "subcritical": s["subcritical"],
                "reference_speed_kmh": p.speed_kmh,
                "amplitude_at_reference_m": p.max_abs_lateral_m if ok else None,
                "frequency_at_reference_hz": p.frequency_hz if ok and p.hunting else None,
                "hunting_at_reference": p.hunting,
                "n_not_converged": s["n_not_converged"],
                "status": d.status.code,
            })
        return rows

    def rows(self) -> list[dict]:
        return [r for d in self.diagrams for r in d.rows()]

    def to_dict(self) -> dict:
        return to_jsonable({
            "status": self.status, "message": self.message, "parameter": self.parameter,
            "values": list(self.values), "direction": self.direction,
            "reference_speed_kmh": self.reference_speed_kmh,
            "table": self.table(),
            "diagrams": [{k: v for k, v in d.to_dict().items() if k not in ("points", "provenance")}
                         for d in self.diagrams],
            "stats": self.stats, "provenance": self.provenance,
        })

    def to_csv(self, path):
        from ..io import write_csv

        return write_csv(path, self.rows())

    def write(self, out) -> dict:
        """Write ``points.csv``, ``table.csv`` and ``summary.json`` into ``out`` (atomically)."""
        from ..io import write_csv, write_json

        out = Path(out)
        paths = {"points_csv": self.to_csv(out / "points.csv"),
                 "table_csv": write_csv(out / "table.csv", self.table()),
                 "summary_json": write_json(out / "summary.json", self)}
        return paths

    def plot(self, path=None, ax=None):
        from ..plotting import study_plot

        return study_plot(self, path=path, ax=ax)


def _status_of(diagrams) -> tuple[Status, str]:
    bad = [(d.value, d) for d in diagrams if not d.status.ok]
    if not bad:
        return Status.SUCCESS, "success"
    worst = next((d for _, d in bad if d.status is not Status.NOT_CONVERGED), bad[0][1])
    return worst.status, "; ".join(f"{d.parameter}={v:g}: {d.message}" for v, d in bad)


def parameter_study(
    params,
    parameter: str,
    values,
    speeds,
    *,
    direction: str = "both",
    reference_speed: float | None = None,
    disturbance=1e-3,
    hunting_state=None,
    options: SweepOptions = SweepOptions(),
    scheduler=None,
    workers: int | None = None,
    out=None,
    resume: bool = False,
    overwrite: bool = False,
    progress=None,
) -> Study:
    """Bifurcation diagram for each value of ``parameter`` (others from ``params``).

    Parameters
    ----------
    params : parameter set of a model
        Base parameter set.
    parameter : str
        Parameter of the model to vary (survey wheelset: e.g. 'Kx', 'delta', 'conicity').
    values : array of float
        Values of ``parameter`` (SI units of that field).
    speeds : array of float
        Speed grid [m/s] of every diagram.
    direction : 'up', 'down' or 'both'
    reference_speed : float or None
        Speed [m/s] of the amplitude column of the table (default 200 km/h; the nearest grid
        speed is used).
    disturbance, hunting_state, options
        As in :func:`railhopf.sweep.bifurcation_diagram`. The default down-sweep start is
        1.5 delta of each value's parameter set.
    scheduler, workers
        Runner (:func:`railhopf.execution.runners.make_runner`): local pool by default.
    out : path or None
        Folder for the incremental record log (``points.jsonl``) and the final CSV/JSON.
    resume, overwrite : bool
        Continue the study in ``out`` / discard what is there (see :class:`ResultStore`).
    progress : callable(done, total) or None

    Returns
    -------
    Study

    Raises
    ------
    ParameterError, ConfigError
        Unknown parameter, bad values or speeds; ``out`` holds another study or finished points
        without ``resume``/``overwrite``.
    """
    vals = check_parameter(params, parameter, values)
    speeds = check_speeds(speeds)
    ref = REFERENCE_SPEED_DEFAULT if reference_speed is None else float(reference_speed)
    if not (np.isfinite(ref) and ref > 0):
        raise ParameterError(f"reference_speed={reference_speed!r} must be a speed > 0 m/s")
    chains = []
    for v in vals:
        pv = params.replace(**{parameter: float(v)})
        chains += make_chains(pv, speeds, direction, disturbance=disturbance, hunting_state=hunting_state,
                              options=options, parameter=parameter, value=float(v))
    manifest = study_manifest("study", params, parameter, vals, speeds, direction, disturbance, hunting_state, options)
    store = open_store(out, manifest, resume=resume, overwrite=overwrite)
    n_resumed = 0 if store is None else sum(k in store.records for c in chains for k in c.keys)
    timer = Timer()
    try:
        with managed_runner(scheduler, workers, n_tasks=len(chains)) as runner:
            recs = run_chains(chains, run_point, runner, store=store, progress=progress)
            describe = runner.describe()
    finally:
        if store is not None:
            store.close()
    from ..linear import critical_speed

    diagrams = []
    for v in vals:
        pv = params.replace(**{parameter: float(v)})
        by_dir = {c.direction: recs[c.chain_id] for c in chains if c.value == float(v)}
        lin = critical_speed(pv)
        diagrams.append(diagram_from_records(pv, direction, by_dir, options, parameter=parameter, value=float(v),
                                             linear_vc_ms=lin.critical_speed_ms if lin.status.ok else float("nan")))
    status, message = _status_of(diagrams)
    n_total = sum(len(c.keys) for c in chains)
    stats = {"wall_time_s": timer.elapsed_s, "n_points": n_total, "n_resumed": n_resumed, **describe}
    res = Study(parameter, vals, tuple(diagrams), ref, direction, status, message,
                Provenance.of(params, sweep=options.to_dict(), parameter=parameter, values=vals,
                              speeds_ms=speeds, direction=direction), stats)
    if out is not None:
        res.write(out)
    return res


__all__ = [
    "REFERENCE_SPEED_DEFAULT", "check_parameter", "study_manifest", "open_store", "Study", "parameter_study",
]
