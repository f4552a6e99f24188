"""Two-parameter continuation: the Hopf curve and the fold-of-cycles curve over a second parameter.

For every value of the second parameter (e.g. Kx, conicity, C2):

* the Hopf curve — the linear critical speed — from the equilibrium's eigenvalues
  (``equilibria.find_hopf``, the same quantity as ``railhopf.linear.critical_speed``);
* the fold-of-cycles curve — the nonlinear critical speed, the lowest speed on the branch of
  hunting cycles — from a full one-parameter continuation in the speed from the Hopf point.

This is the "repeat the one-parameter run" method (honest and simple), not a continuation of
the fold by a defining system: every value costs one branch (~0.5 s on survey2012). The
fold of this model sits at the grazing point (the fold is created by the flange contact), where
a smooth fold defining system would not apply anyway.

The speed axis splits into three regions per value: stable (below the nonlinear critical speed:
every disturbance dies out), bistable (between the two curves: hunting depends on the
disturbance) and hunting (above the linear critical speed).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, closest
from ..models.params import model_of
from ..results import Provenance, Status, to_jsonable
from ..units import ms_to_kmh
from .driver import continue_hunting
from .options import ContinuationOptions


@dataclass(frozen=True)
class StabilityMap:
    """Linear and nonlinear critical speeds over a second parameter (the design chart)."""

    name: str
    values: np.ndarray
    hopf_speed_ms: np.ndarray
    nonlinear_critical_speed_ms: np.ndarray
    fold_speed_ms: np.ndarray         # lowest located fold of cycles (nan if none)
    hopf_type: tuple
    item_status: tuple                # Status per value
    status: Status
    provenance: Provenance
    stats: dict = field(default_factory=dict)

    @property
    def hopf_speed_kmh(self):
        return ms_to_kmh(self.hopf_speed_ms)

    @property
    def nonlinear_critical_speed_kmh(self):
        return ms_to_kmh(self.nonlinear_critical_speed_ms)

    def region(self, value_index: int, speed: float) -> str:
        """'stable' | 'bistable' | 'hunting' at ``speed`` [m/s] for values[value_index]."""
        vnl, vc = self.nonlinear_critical_speed_ms[value_index], self.hopf_speed_ms[value_index]
        if speed >= vc:
            return "hunting"
        return "bistable" if speed >= vnl else "stable"

    def rows(self) -> list[dict]:
        return [{"value": float(v), "hopf_speed_kmh": float(ms_to_kmh(h)),
                 "nonlinear_critical_speed_kmh": float(ms_to_kmh(n)), "fold_speed_kmh": float(ms_to_kmh(f)),
                 "hopf_type": t, "status": s.code}
                for v, h, n, f, t, s in zip(self.values, self.hopf_speed_ms, self.nonlinear_critical_speed_ms,
                                            self.fold_speed_ms, self.hopf_type, self.item_status)]

    def to_dict(self) -> dict:
        return to_jsonable({"status": self.status, "param": self.name, "rows": self.rows(),
                            "regions": {"stable": "speed < nonlinear_critical_speed",
                                        "bistable": "nonlinear_critical_speed <= speed < hopf_speed",
                                        "hunting": "speed >= hopf_speed"},
                            "stats": self.stats, "provenance": self.provenance})

    def to_csv(self, path) -> None:
        from ..io import write_csv

        write_csv(path, self.rows())

    def plot(self, path=None, ax=None):
        from ..plotting import stability_map_plot

        return stability_map_plot(self, path=path, ax=ax)


def stability_map(params, name: str, values, *, vmin: float, vmax: float,
                  options: ContinuationOptions = ContinuationOptions()) -> StabilityMap:
    """Hopf and fold-of-cycles curves of the model of ``params`` over ``values`` of parameter ``name``.

    Parameters
    ----------
    params : parameter set of a model
    name : str     a parameter of the model (survey wheelset: e.g. 'Kx' [N/m], 'conicity' [-])
    values : array  values of ``name`` (SI)
    vmin, vmax : float  speed range [m/s] of each one-parameter continuation
    options : ContinuationOptions

    Returns
    -------
    StabilityMap; a value whose continuation failed has status != SUCCESS and nan speeds (the
    map's status is then NOT_CONVERGED), never an exception.

    Raises
    ------
    ParameterError for an unknown parameter name or values out of the parameter's range.
    """
    allowed = model_of(params).valued_parameters
    if name not in allowed:
        raise ParameterError(f"unknown parameter {name!r}{closest(name, allowed)}; allowed: {', '.join(allowed)}")
    vals = np.atleast_1d(np.asarray(values, float))
    if vals.size == 0 or not np.all(np.isfinite(vals)):
        raise ParameterError(f"values for {name} must be a non-empty list of finite numbers")
    plist = [params.replace(**{name: float(v)}) for v in vals]  # validates every value
    t0 = time.perf_counter()
    hopf, vnl, fold, types, sts = [], [], [], [], []
    nan = float("nan")
    for p in plist:
        br = continue_hunting(p, vmin=vmin, vmax=vmax, start="hopf", options=options)
        ok = br.status.ok and br.hopf is not None and br.hopf.status.ok
        hopf.append(br.hopf.value if br.hopf is not None and br.hopf.status.ok else nan)
        vnl.append(br.nonlinear_critical_speed_ms if ok else nan)
        folds = [s.value for s in br.folds if s.status.ok]
        fold.append(min(folds) if folds else nan)
        types.append(br.hopf_type)
        sts.append(br.status)
    status = Status.SUCCESS if all(s.ok for s in sts) else Status.NOT_CONVERGED
    prov = Provenance.of(params, options, name=name, values=vals, vmin_ms=vmin, vmax_ms=vmax,
                         method="one-parameter continuation per value")
    return StabilityMap(name, vals, np.array(hopf), np.array(vnl), np.array(fold), tuple(types), tuple(sts), status,
                        prov, {"time_s": time.perf_counter() - t0, "n_values": int(vals.size)})


__all__ = [
    "StabilityMap", "stability_map",
]
