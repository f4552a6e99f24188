"""Options of the time integrator and the mapping of kernel status codes to ``Status``."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..errors import ParameterError, closest
from ..results import Status
from . import _loop as L

#: kernel status code -> Status (ST_BAD_SPEED cannot happen through the API, which validates)
_STATUS = {
    L.ST_SUCCESS: Status.SUCCESS,
    L.ST_DIVERGED: Status.DIVERGED,
    L.ST_MAX_STEPS: Status.MAX_STEPS,
    L.ST_STEP_TOO_SMALL: Status.STEP_TOO_SMALL,
    L.ST_BAD_SPEED: Status.DIVERGED,
}

#: names of the wheelset's switching surfaces, in the order of ``_kernels.switch_values``
SURFACE_NAMES = ("flange_right", "flange_left", "yaw_rate_zero")
SURFACE_DESCRIPTIONS = {
    "flange_right": "y = +delta (right flange contact begins when y increases through it)",
    "flange_left": "y = -delta (left flange contact begins when y decreases through it)",
    "yaw_rate_zero": "psid = 0 (yaw damper velocity changes sign)",
}


def status_from_code(code: int) -> Status:
    """The ``railhopf.results.Status`` of a kernel status code (``_loop.ST_*``)."""
    return _STATUS[int(code)]


@dataclass(frozen=True)
class IntegratorOptions:
    """How the DOP853 integrator runs. Change with ``dataclasses.replace(opts, rtol=...)``.

    Attributes
    ----------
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
        Locate the switching surfaces (flange contact y = +-delta, damper psid = 0) on the dense
        output and restart the step there (default True). False only for comparison.
    y_limit, psi_limit : float
        |y| [m] and |psi| [rad] beyond which the run ends with ``Status.DIVERGED`` (default
        0.1 m and 0.5 rad: ten times the flange clearance, far outside the model's validity).
    yd_limit, psid_limit : float
        |yd| [m/s] and |psid| [rad/s] beyond which the run ends with ``Status.DIVERGED``
        (default 20 m/s and 200 rad/s, ~100 times the rates of a hunting cycle). A damper with
        negative dissipation (C2 < 0 dominating) blows up psid in finite time with y bounded by
        the flange; these limits report that as divergence instead of a collapsing step.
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
    y_limit: float = 0.1
    psi_limit: float = 0.5
    yd_limit: float = 20.0
    psid_limit: float = 200.0
    save_dt: float | None = 1e-3

    def __post_init__(self):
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
        positive("y_limit")
        positive("psi_limit")
        positive("yd_limit")
        positive("psid_limit")
        positive("save_dt", allow_none=True)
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
