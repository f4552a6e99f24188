"""Options of the time integrator and the mapping of kernel status codes to ``Status``."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Mapping

from ..compiled import integrator as L
from ..errors import ParameterError, closest
from ..results import Status

#: kernel status code -> Status, the one place where the integers are read (ST_BAD_SPEED cannot
#: happen through the API, which validates the ramp first)
_STATUS = {
    L.ST_SUCCESS: Status.SUCCESS,
    L.ST_DIVERGED: Status.DIVERGED,
    L.ST_MAX_STEPS: Status.MAX_STEPS,
    L.ST_STEP_TOO_SMALL: Status.STEP_TOO_SMALL,
    L.ST_BAD_SPEED: Status.DIVERGED,
    L.ST_INTERRUPTED: Status.INTERRUPTED,
}

#: the explicit Runge-Kutta pairs of the compiled integrator, by the names scipy gives them
METHODS = {"DOP853": L.METHOD_DOP853, "RK45": L.METHOD_RK45}


def status_from_code(code: int) -> Status:
    """The ``railhopf.results.Status`` of a kernel status code (``_loop.ST_*``)."""
    return _STATUS[int(code)]


@dataclass(frozen=True)
class IntegratorOptions:
    """How the compiled integrator runs. Change with ``dataclasses.replace(opts, rtol=...)``.

    Attributes
    ----------
    method : {"DOP853", "RK45"}
        The explicit Runge-Kutta pair: ``"DOP853"`` (default; order 8, 12 stages, the method
        every validation in the docs was made with) or ``"RK45"`` (Dormand-Prince 5(4), 6
        stages, as ``scipy.integrate.RK45``, with a 4th-order dense output that costs nothing).
        At the same tolerances RK45 takes more but cheaper steps: it pays where the step is held
        small by features of the vector field rather than by accuracy on a smooth motion -- a
        vehicle hunting on a tabulated contact geometry (docs/integrator.md); on smooth models
        and at tight tolerances DOP853 is cheaper. The continuation's shooting always uses
        DOP853.
    rtol, atol : float
        Relative and absolute local error tolerances on the state (y [m], yd [m/s], psi [rad],
        psid [rad/s]). Defaults 1e-9 / 1e-12: with the state scale ~1e-2 the global error over
        a 20 s hunting run is ~1e-8 relative (docs/integrator.md), ~3x fewer steps than 1e-12.
    first_step : float or None
        First step [s]; None = Hairer's heuristic (as scipy).
    max_step : float or None
        Largest step [s]; None = unlimited.
    max_steps : int
        Cap on accepted steps; reaching it ends the run with ``Status.MAX_STEPS``. A 20 s run at
        the defaults takes ~7000 steps, so the default 2,000,000 allows runs of ~1 h simulated.
    switching : bool
        Locate the model's switching surfaces (for the survey wheelset the flange contact
        y = +-delta and the damper sign change psid = 0) on the dense output and restart the
        step there (default True). False only for comparison.
    divergence_limits : mapping of state name to float
        |x| beyond which the run ends with ``Status.DIVERGED``, overriding the model's own limits
        (each ``State.limit``; for the survey wheelset |y| 0.1 m and |psi| 0.5 rad, ten times the
        flange clearance, and |yd| 20 m/s, |psid| 200 rad/s, ~100 times the rates of a hunting
        cycle: a damper with negative dissipation blows up psid in finite time with y bounded by
        the flange, and these limits report that as divergence instead of a collapsing step).
        Empty (default): the model's limits.
    max_wall_s : float or None
        Wall-clock limit [s] of one ``simulate`` call (None: none). With it the run is integrated
        in chunks (each restart re-selects the first step, which changes the result only at the
        level of the tolerances) and ends with ``Status.INTERRUPTED`` and what was computed when
        the limit is passed; Ctrl-C between chunks does the same.
    save_dt : float or None
        Spacing [s] of the stored samples (from the dense output); None stores every step end
        and every switch point instead. Default 1e-3 s (~200 samples per hunting period).
    """

    rtol: float = 1e-9
    atol: float = 1e-12
    first_step: float | None = None
    max_step: float | None = None
    max_steps: int = 2_000_000
    switching: bool = True
    divergence_limits: Mapping[str, float] = field(default_factory=dict)
    max_wall_s: float | None = None
    save_dt: float | None = 1e-3
    method: str = "DOP853"

    def __post_init__(self):
        if not isinstance(self.method, str) or self.method.upper() not in METHODS:
            hint = closest(self.method, METHODS) if isinstance(self.method, str) else ""
            raise ParameterError(f"method={self.method!r} is not an integrator of railhopf{hint}; allowed: "
                                 f"{', '.join(METHODS)}")
        object.__setattr__(self, "method", self.method.upper())
        def positive(name, allow_none=False, upper=None):
            v = getattr(self, name)
            if v is None and allow_none:
                return
            try:
                f = float(v)
            except (TypeError, ValueError):
                raise ParameterError(f"{name}={v!r} is not a number") from None
            if not math.isfinite(f) or f <= 0.0 or (upper is not None and f >= upper):
                rng = f"0 < {name} < {upper:g}" if upper is not None else f"{name} > 0 and finite"
                raise ParameterError(f"{name}={v!r} is not allowed: need {rng}")

        positive("rtol", upper=1.0)
        if float(self.rtol) < 1e-14:
            raise ParameterError(f"rtol={self.rtol!r} is below what double precision can deliver; use >= 1e-14")
        positive("atol")
        positive("first_step", allow_none=True)
        positive("max_step", allow_none=True)
        if not isinstance(self.divergence_limits, Mapping):
            raise ParameterError(f"divergence_limits={self.divergence_limits!r} must be a mapping of state name to "
                                 "a limit > 0 (e.g. {'y': 0.05})")
        for k, v in self.divergence_limits.items():
            try:
                f = float(v)
            except (TypeError, ValueError):
                raise ParameterError(f"divergence_limits[{k!r}]={v!r} is not a number") from None
            if not f > 0:
                raise ParameterError(f"divergence_limits[{k!r}]={v!r} is not allowed: need a limit > 0")
        object.__setattr__(self, "divergence_limits", dict(self.divergence_limits))
        positive("save_dt", allow_none=True)
        positive("max_wall_s", allow_none=True)
        if not isinstance(self.max_steps, int) or isinstance(self.max_steps, bool) or self.max_steps < 1:
            raise ParameterError(f"max_steps={self.max_steps!r} must be an integer >= 1")
        if not isinstance(self.switching, bool):
            raise ParameterError(f"switching={self.switching!r} must be True or False")

    @classmethod
    def fields(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes) -> "IntegratorOptions":
        """A copy with some options changed; a misspelt name raises ``ParameterError``."""
        for k in changes:
            if k not in self.fields():
                raise ParameterError(f"unknown integrator option {k!r}{closest(k, self.fields())}; "
                                     f"allowed: {', '.join(self.fields())}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


    @property
    def method_code(self) -> int:
        """The compiled integrator's code of ``method``."""
        return METHODS[self.method]


__all__ = ["IntegratorOptions", "METHODS", "status_from_code"]
