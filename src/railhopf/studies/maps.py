"""Two-parameter maps — the survey's "two-dimensional bifurcation diagrams".

* :func:`critical_speed_map`: the linear critical speed over a grid of two parameters, from
  eigenvalues only (fast; compiled and parallel in :mod:`railhopf.linear`), drawn as contours.
* :func:`amplitude_map`: the steady hunting amplitude max|y| over (speed, parameter) from brute
  force (one attractor-following sweep per parameter value, run as a study), drawn as a colour
  map with the linear critical-speed curve Vc(parameter) and the brute-force nonlinear critical
  speed overlaid: between the two curves hunting coexists with a stable centred run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._aliases import renamed
from ..linear import CriticalSpeedMap
from ..linear import critical_speed_map as _linear_map
from ..results import Provenance, Status, to_jsonable
from ..sweep import SweepOptions
from ..units import ms_to_kmh
from .study import Study, parameter_study


def critical_speed_map(params, name1: str, values1, name2: str, values2, **search) -> CriticalSpeedMap:
    """Linear critical speed on values1 x values2 (see :func:`railhopf.linear.critical_speed_map`).

    ``result.plot(path)`` draws the contour plot; ``result.critical_speed_kmh[i, j]`` belongs to
    (values1[i], values2[j]); nan where no crossing lies in the searched speed range.
    """
    return _linear_map(params, name1, values1, name2, values2, **search)


@dataclass(frozen=True)
class AmplitudeMap:
    """Steady max|y| [m] over (parameter value, speed) from brute force.

    ``amplitude_m[i, j]`` is the amplitude at ``values[i]``, ``speeds_ms[j]`` on the sweep
    ``direction`` ('down' by default: the hunting branch, which exists wherever hunting is
    possible); nan where that point did not converge (listed in ``converged``).
    ``linear_critical_speed_ms[i]`` and ``nonlinear_critical_speed_ms[i]`` per value.
    """

    parameter: str
    values: np.ndarray
    speeds_ms: np.ndarray
    amplitude_m: np.ndarray
    converged: np.ndarray
    direction: str
    linear_critical_speed_ms: np.ndarray
    nonlinear_critical_speed_ms: np.ndarray
    grazing_level_m: np.ndarray
    status: Status
    message: str
    provenance: Provenance
    study: Study = field(repr=False, default=None)
    stats: dict = field(default_factory=dict)

    delta_m = renamed("grazing_level_m")

    @property
    def speeds_kmh(self) -> np.ndarray:
        return ms_to_kmh(self.speeds_ms)

    @classmethod
    def from_study(cls, study: Study, direction: str = "down") -> "AmplitudeMap":
        speeds = np.array([p.speed_ms for p in study.diagrams[0].branch(direction)])
        amp = np.full((len(study.values), speeds.size), np.nan)
        conv = np.zeros(amp.shape, bool)
        for i, d in enumerate(study.diagrams):
            for j, p in enumerate(d.branch(direction)):
                conv[i, j] = p.converged and p.status.ok
                amp[i, j] = p.max_abs_lateral_m if conv[i, j] else np.nan
        lin = np.array([d.linear_critical_speed_ms for d in study.diagrams])
        nl = np.array([d.nonlinear_critical_speed_ms for d in study.diagrams])
        delta = np.array([d.grazing_level_m for d in study.diagrams])
        return cls(study.parameter, study.values, speeds, amp, conv, direction, lin, nl, delta, study.status,
                   study.message, study.provenance, study, study.stats)

    def rows(self) -> list[dict]:
        return [
            {"parameter": self.parameter, "value": float(v), "speed_kmh": float(ms_to_kmh(s)), "speed_ms": float(s),
             "direction": self.direction, "max_abs_lateral_m": float(self.amplitude_m[i, j]),
             "converged": bool(self.converged[i, j])}
            for i, v in enumerate(self.values) for j, s in enumerate(self.speeds_ms)
        ]

    def to_dict(self) -> dict:
        return to_jsonable({
            "status": self.status, "message": self.message, "parameter": self.parameter,
            "values": list(self.values), "speeds_kmh": list(self.speeds_kmh), "direction": self.direction,
            "linear_critical_speed_kmh": list(ms_to_kmh(self.linear_critical_speed_ms)),
            "nonlinear_critical_speed_kmh": list(ms_to_kmh(self.nonlinear_critical_speed_ms)),
            "max_abs_lateral_m": self.amplitude_m.tolist(),
            "n_not_converged": int((~self.converged).sum()),
            "stats": self.stats, "provenance": self.provenance,
        })

    def to_csv(self, path):
        from ..io import write_csv

        return write_csv(path, self.rows())

    def plot(self, path=None, ax=None):
        from ..plotting import amplitude_map_plot

        return amplitude_map_plot(self, path=path, ax=ax)


def amplitude_map(
    params,
    parameter: str,
    values,
    speeds,
    *,
    direction: str = "down",
    options: SweepOptions = SweepOptions(),
    **study_kw,
) -> AmplitudeMap:
    """Brute-force hunting amplitude over (``parameter`` values x ``speeds`` [m/s]).

    Runs :func:`railhopf.studies.study.parameter_study` (same ``scheduler``, ``workers``,
    ``out``, ``resume``, ``progress`` keywords) and arranges its ``direction`` sweeps as a
    grid. ``direction='both'`` also computes the up-sweeps (the map shows the down-sweep).
    """
    study = parameter_study(params, parameter, values, speeds, direction=direction, options=options, **study_kw)
    return AmplitudeMap.from_study(study, "down" if direction in ("down", "both") else "up")


__all__ = [
    "critical_speed_map", "AmplitudeMap", "amplitude_map",
]
