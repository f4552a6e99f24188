"""Result objects of a continuation run: the branch of cycles, its special points, the Hopf point.

Special points are records with a bracketing interval and a status (SUCCESS = located to the
tolerance, BRACKETED = only bracketed): a bracketed point is never reported as located.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._aliases import renamed, renamed_method
from ..results import Provenance, Status, to_jsonable
from ..units import ms_to_kmh

#: kinds of special points on a branch of cycles
KINDS = ("fold", "period_doubling", "neimark_sacker", "grazing", "branch_point", "hopf", "endpoint")


def _speed_fields(value, is_speed: bool, param: str) -> dict:
    if is_speed:
        return {"speed_ms": value, "speed_kmh": ms_to_kmh(value)}
    return {"param": param, "value": value}


@dataclass(frozen=True)
class SpecialPoint:
    """A bifurcation (or grazing) point on a branch of cycles.

    ``value`` is the continuation parameter (speed [m/s] when the parameter is V), ``interval``
    the bracketing interval of the parameter between the two branch points around it and
    ``status`` SUCCESS (located by the secant/Illinois iteration in arclength to ``tolerance``)
    or BRACKETED.

    ``multiplier`` is the critical Floquet multiplier (nearest +1 for a branch point or fold —
    on the half-period equations nu^2 of the half-period map's eigenvalue nu nearest -1 —,
    nearest -1 for a period doubling, the complex one that crosses the unit circle for a
    Neimark-Sacker point), ``torus_frequency_hz`` its argument / (2 pi T) at a Neimark-Sacker
    point, ``symmetry`` the symmetry of the cycle at a branch point: 'spatio-temporal'
    (x(t + T/2) = S x(t)), 'pointwise' (x(t) = S x(t)) or 'none'.
    """

    kind: str
    value: float
    interval: tuple[float, float]
    status: Status
    max_abs_lateral_m: float
    period_s: float
    x0: np.ndarray
    floquet_multipliers: np.ndarray
    index: int  # the special point lies between branch points index and index + 1
    test_value: float = float("nan")
    iterations: int = 0
    param: str = "V"
    multiplier: complex = complex("nan")
    torus_frequency_hz: float = float("nan")
    symmetry: str = ""

    max_abs_y_m = renamed("max_abs_lateral_m")

    @property
    def speed_ms(self) -> float:
        return self.value if self.param == "V" else float("nan")

    def z(self) -> np.ndarray:
        """The unknowns (x0, T, parameter) of the cycle at the point."""
        return np.concatenate([self.x0, [self.period_s, self.value]])

    @property
    def speed_kmh(self) -> float:
        return ms_to_kmh(self.speed_ms)

    def to_dict(self) -> dict:
        d = {"kind": self.kind, **_speed_fields(self.value, self.param == "V", self.param),
             "max_abs_lateral_m": self.max_abs_lateral_m, "period_s": self.period_s, "status": self.status,
             "interval": list(self.interval), "x0": self.x0, "test_value": self.test_value,
             "iterations": self.iterations,
             "floquet_multipliers_abs": np.abs(self.floquet_multipliers)}
        d.update(_extra_fields(self))
        return to_jsonable(d)


def _extra_fields(s: SpecialPoint) -> dict:
    """The multiplier (and torus frequency, symmetry) of the kinds defined by one."""
    d = {}
    if s.kind in ("branch_point", "period_doubling", "neimark_sacker") and np.isfinite(s.multiplier):
        d["multiplier_re"], d["multiplier_im"] = s.multiplier.real, s.multiplier.imag
        d["multiplier_abs"] = abs(s.multiplier)
    if s.kind == "neimark_sacker":
        d["torus_frequency_hz"] = s.torus_frequency_hz
    if s.kind == "branch_point":
        d["symmetry"] = s.symmetry
    return d


def _grazing_summary(fc: dict, is_speed: bool) -> dict:
    """``CycleBranch.grazing_contact`` for JSON: the first grazing point's speed, the counts and
    the smallest clearance (with the speed of the cycle that has it)."""
    first = fc["first_contact"][0] if fc["first_contact"] else None
    at = fc["min_clearance_at"]
    return {"first_contact_speed_kmh" if is_speed else "first_contact_value":
            (ms_to_kmh(first.value) if is_speed else first.value) if first is not None else None,
            "n_cycles_in_contact": fc["n_cycles_in_contact"], "n_cycles": fc["n_cycles"],
            "min_clearance_m": fc["min_clearance_m"], "min_clearance_surface": fc["min_clearance_surface"],
            "min_clearance_speed_kmh" if is_speed else "min_clearance_value":
            (ms_to_kmh(at) if is_speed else at) if np.isfinite(at) else None}


@dataclass(frozen=True)
class HopfPoint:
    """Hopf point of the equilibrium branch and the type found from the emerging cycles."""

    value: float              # parameter at the Hopf point (speed [m/s] for V)
    omega_rad_s: float
    eigenvector: np.ndarray
    status: Status
    hopf_type: str = "unknown"  # 'subcritical' | 'supercritical' | 'unknown'
    direction: float = float("nan")  # sign of d(param)/d(amplitude) of the emerging cycles
    first_cycle_stable: bool | None = None
    param: str = "V"
    equilibrium: np.ndarray | None = field(default=None, repr=False)  # the equilibrium at the Hopf point

    @property
    def frequency_hz(self) -> float:
        return self.omega_rad_s / (2 * np.pi)

    def to_dict(self) -> dict:
        return to_jsonable({**_speed_fields(self.value, self.param == "V", self.param),
                            "frequency_hz": self.frequency_hz, "status": self.status, "hopf_type": self.hopf_type,
                            "direction": self.direction, "first_cycle_stable": self.first_cycle_stable})


@dataclass(frozen=True)
class CycleBranch:
    """A branch of periodic orbits from pseudo-arclength continuation (``continue_cycles``).

    Arrays have one row per converged cycle, in arclength order. ``values`` is the continuation
    parameter (speed [m/s] when ``param == 'V'``). ``floquet_multipliers[k]`` has the trivial
    multiplier first; ``trivial_error[k] = |mu_trivial - 1|``. ``lateral_max_m``/``lateral_min_m``
    are the extremes of the lateral channel (the model's ``lateral`` state) over each cycle;
    ``grazing_level_m`` the offset of the model's nearest grazing surface of that channel (the
    flange clearance delta of the survey wheelset; nan without one).
    """

    param: str
    values: np.ndarray
    x0: np.ndarray
    period_s: np.ndarray
    lateral_max_m: np.ndarray
    lateral_min_m: np.ndarray
    floquet_multipliers: np.ndarray
    trivial_error: np.ndarray
    stable: np.ndarray
    newton_iterations: np.ndarray
    special_points: tuple
    hopf: HopfPoint | None
    start: str
    status: Status
    message: str
    provenance: Provenance
    stats: dict = field(default_factory=dict)
    fixed_speed_ms: float = float("nan")
    grazing_level_m: float = float("nan")
    value_range: tuple = (float("nan"), float("nan"))  # the requested [vmin, vmax]
    # what switch_branch needs to continue from a point of this branch: (problem, options)
    context: tuple | None = field(default=None, repr=False, compare=False)
    # per cycle, the largest overlap [m] of its extremes with a grazing (flange) surface of any
    # body: > 0 in flange contact, < 0 the clearance left; nan for a model without such surfaces
    grazing_overlap_m: np.ndarray | None = None
    grazing_surface: tuple = ()  # per cycle, the name of the surface that overlap is measured on

    y_max_m = renamed("lateral_max_m")
    y_min_m = renamed("lateral_min_m")
    delta_m = renamed("grazing_level_m")
    flange_overlap_m = renamed("grazing_overlap_m")
    flange_surface = renamed("grazing_surface")
    max_abs_y_m = renamed("max_abs_lateral_m")

    # --- derived quantities -----------------------------------------------------------------
    @property
    def is_speed(self) -> bool:
        return self.param == "V"

    @property
    def speed_ms(self) -> np.ndarray:
        if not self.is_speed:
            raise AttributeError(f"the branch is continued in {self.param!r}, not in the speed")
        return self.values

    @property
    def speed_kmh(self) -> np.ndarray:
        return ms_to_kmh(self.speed_ms)

    @property
    def max_abs_lateral_m(self) -> np.ndarray:
        return np.maximum(np.abs(self.lateral_max_m), np.abs(self.lateral_min_m))

    @property
    def frequency_hz(self) -> np.ndarray:
        return 1.0 / self.period_s

    def points(self, kind: str) -> list:
        return [s for s in self.special_points if s.kind == kind]

    @property
    def folds(self) -> list:
        return self.points("fold")

    @property
    def grazing(self) -> list:
        return self.points("grazing")

    @property
    def branch_points(self) -> list:
        """Symmetry-breaking branch points (a multiplier crossing +1 that is not a fold)."""
        return self.points("branch_point")

    @property
    def period_doubling(self) -> list:
        return self.points("period_doubling")

    @property
    def neimark_sacker(self) -> list:
        return self.points("neimark_sacker")

    @property
    def hopf_type(self) -> str:
        return self.hopf.hopf_type if self.hopf is not None else "unknown"

    @property
    def nonlinear_critical_value(self) -> float:
        """In the speed: the lowest speed on the branch (folds and the Hopf point included), where
        hunting that has started dies out. In another parameter, whose hunting side is not known
        beforehand: the first fold along the branch (the edge of the region where the cycles
        exist), else the Hopf point; nan when the branch only ends at the range (its lowest value
        there would be the range's end, not a property of the vehicle)."""
        if self.values.size == 0:
            return float("nan")
        if not self.is_speed:
            if self.folds:
                return float(self.folds[0].value)
            return float(self.hopf.value) if self.hopf is not None and self.hopf.status.ok else float("nan")
        vals = list(self.values) + [s.value for s in self.folds]
        if self.hopf is not None and self.hopf.status.ok:
            vals.append(self.hopf.value)
        return float(min(vals)) if vals else float("nan")

    @property
    def nonlinear_critical_speed_ms(self) -> float:
        """The nonlinear critical speed [m/s]: the lowest speed at which a cycle exists on the branch."""
        if not self.is_speed:
            return float("nan")
        return self.nonlinear_critical_value

    @property
    def nonlinear_critical_speed_kmh(self) -> float:
        return ms_to_kmh(self.nonlinear_critical_speed_ms)

    def grazing_contact(self) -> dict:
        """Where the branch's cycles first touch a grazing surface of any body (a flange).

        ``first_contact``: the located (or bracketed) grazing points, in arclength order;
        ``n_cycles_in_contact`` of ``n_cycles``; ``min_clearance_m`` the smallest clearance of a
        cycle not in contact [m], ``min_clearance_at`` its parameter value (speed [m/s]) and
        ``min_clearance_surface`` the surface it is measured to (e.g. ``ws4.flange_left``); all
        nan / empty for a model without grazing surfaces (``has_grazing`` False; None for a
        branch built without the overlaps).
        """
        ov = self.grazing_overlap_m
        if ov is None or ov.size == 0 or not np.isfinite(ov).any():
            return {"has_grazing": None if ov is None else bool(np.isfinite(ov).any()), "first_contact": [],
                    "n_cycles_in_contact": 0, "n_cycles": int(self.values.size),
                    "min_clearance_m": float("nan"), "min_clearance_at": float("nan"), "min_clearance_surface": ""}
        free = np.flatnonzero(ov <= 0)
        k = free[np.argmax(ov[free])] if free.size else None
        names = self.grazing_surface if len(self.grazing_surface) == ov.size else ("",) * ov.size
        return {"has_grazing": True, "first_contact": self.grazing,
                "min_clearance_surface": names[k] if k is not None else "",
                "n_cycles_in_contact": int(np.count_nonzero(ov > 0)), "n_cycles": int(ov.size),
                "min_clearance_m": float(-ov[k]) if k is not None else float("nan"),
                "min_clearance_at": float(self.values[k]) if k is not None else float("nan")}

    flange_contact = renamed_method("grazing_contact")

    def interpolate_amplitude(self, value: float, stable_only: bool = False) -> np.ndarray:
        """max|y| [m] of every crossing of the branch with the parameter value ``value``
        (linear interpolation between neighbouring cycles)."""
        v, a = self.values, self.max_abs_lateral_m
        out = []
        for k in range(v.size - 1):
            if (v[k] - value) * (v[k + 1] - value) <= 0 and v[k] != v[k + 1]:
                if stable_only and not (self.stable[k] and self.stable[k + 1]):
                    continue
                s = (value - v[k]) / (v[k + 1] - v[k])
                out.append(a[k] + s * (a[k + 1] - a[k]))
        return np.array(out)

    # --- output -----------------------------------------------------------------------------
    def rows(self) -> list[dict]:
        rows = []
        for k in range(self.values.size):
            r = _speed_fields(float(self.values[k]), self.is_speed, self.param)
            r.update({"max_abs_lateral_m": float(self.max_abs_lateral_m[k]), "period_s": float(self.period_s[k]),
                      "frequency_hz": float(1.0 / self.period_s[k]), "stable": bool(self.stable[k]),
                      "lateral_max_m": float(self.lateral_max_m[k]), "lateral_min_m": float(self.lateral_min_m[k]),
                      "max_floquet_modulus": float(np.abs(self.floquet_multipliers[k, 1:]).max()),
                      "trivial_multiplier_error": float(self.trivial_error[k]),
                      "newton_iterations": int(self.newton_iterations[k])})
            if self.grazing_overlap_m is not None and self.grazing_overlap_m.size == self.values.size:
                r["grazing_overlap_m"] = float(self.grazing_overlap_m[k])
                if len(self.grazing_surface) == self.values.size:
                    r["grazing_surface"] = self.grazing_surface[k]
            rows.append(r)
        return rows

    def to_dict(self) -> dict:
        def pt(s):
            d = {"speed_kmh": s.speed_kmh} if self.is_speed else {"value": s.value}
            d.update({"max_abs_lateral_m": s.max_abs_lateral_m, "period_s": s.period_s, "status": s.status,
                      "interval_kmh" if self.is_speed else "interval": [ms_to_kmh(x) if self.is_speed else x
                                                                     for x in s.interval]})
            d.update(_extra_fields(s))
            return d

        out = {
            "status": self.status,
            "message": self.message,
            "param": self.param,
            "start": self.start,
            "hopf_speed_kmh": ms_to_kmh(self.hopf.value) if (self.hopf is not None and self.is_speed) else None,
            "hopf_value": self.hopf.value if self.hopf is not None else None,
            "hopf_frequency_hz": self.hopf.frequency_hz if self.hopf is not None else None,
            "hopf_type": self.hopf_type,
            "folds": [pt(s) for s in self.folds],
            "grazing": [pt(s) for s in self.grazing],
            "grazing_contact": _grazing_summary(self.grazing_contact(), self.is_speed),
            "period_doubling": [pt(s) for s in self.points("period_doubling")],
            "neimark_sacker": [pt(s) for s in self.points("neimark_sacker")],
            "branch_points": [pt(s) for s in self.points("branch_point")],
            "nonlinear_critical_speed_kmh": self.nonlinear_critical_speed_kmh if self.is_speed else None,
            "nonlinear_critical_value": self.nonlinear_critical_value,
            "grazing_level_m": self.grazing_level_m,
            "branch": [{k: r[k] for k in (("speed_kmh",) if self.is_speed else ("value",))
                        + ("max_abs_lateral_m", "period_s", "stable")} for r in self.rows()],
            "max_trivial_multiplier_error": float(np.max(self.trivial_error)) if self.trivial_error.size else None,
            "stats": self.stats,
            "provenance": self.provenance,
        }
        if not self.is_speed:
            out["fixed_speed_kmh"] = ms_to_kmh(self.fixed_speed_ms)
        return to_jsonable(out)

    def to_csv(self, path) -> None:
        from ..io import write_csv

        write_csv(path, self.rows())

    def plot(self, path=None, ax=None, brute_force=None):
        from ..plotting import branch_plot

        return branch_plot(self, path=path, ax=ax, brute_force=brute_force)

    def plot_multipliers(self, path=None, ax=None):
        from ..plotting import floquet_plot

        return floquet_plot(self, path=path, ax=ax)


__all__ = [
    "KINDS", "SpecialPoint", "HopfPoint", "CycleBranch",
]
