"""Why a run of the continuation stopped, and why a start found no cycle: enums that steer the
driver, each carried next to the human message (whose wording can change without changing what
the code does).

``StopReason``: the stop conditions of a pseudo-arclength run (``palc.run``). Its value is the
code that ``CycleBranch.stats['end']`` records; ``message`` is what the branch's message says.

``StartFailure``: why a start (a simulated cycle, a ramp, a Newton solve) gave no cycle. A
start returns an :class:`Outcome`, which unpacks as ``(value, message)``.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any


class StopReason(enum.Enum):
    """A stop condition met by a run of the continuation (the run's status is then SUCCESS)."""

    UPPER = "upper"
    LOWER = "lower"
    AMPLITUDE_FLOOR = "amplitude_floor"
    AMPLITUDE_CAP = "amplitude_cap"
    STATE_LIMIT = "state_limit"
    PERIOD_CAP = "period_cap"
    MULTIPLIER_CAP = "multiplier_cap"
    FOLD_LIMIT = "fold_limit"
    SYMMETRIC = "symmetric"
    # the fold search of nonlinear_critical_speed (fold.py): its first fold, or where it gives up
    FOLD = "fold"
    RANGE = "range"
    AMPLITUDE = "amplitude"

    @property
    def code(self) -> str:
        return self.value

    def message(self, lateral: str) -> str:
        """The sentence of a branch's message; ``lateral`` names the model's lateral state and its
        limit, e.g. ``y (|y| = 0.1 m)``."""
        return _STOP_MESSAGES.get(self, self.value).replace("{lateral}", lateral)


_STOP_MESSAGES = {
    StopReason.UPPER: "reached the upper end of the parameter range",
    StopReason.LOWER: "reached the lower end of the parameter range",
    StopReason.AMPLITUDE_FLOOR: "the cycles shrank back to the equilibrium (amplitude floor)",
    StopReason.AMPLITUDE_CAP: "the amplitude exceeded max_amplitude",
    StopReason.STATE_LIMIT: ("the cycles reached the model's limit on {lateral}, beyond which a simulation "
                             "reports divergence (a wheelset that far out has derailed): the branch beyond is not "
                             "computed"),
    StopReason.PERIOD_CAP: "the period exceeded max_period_factor times its scale (approach to a homoclinic orbit?)",
    StopReason.FOLD_LIMIT: "stopped just past the fold (max_folds): the cycles beyond it are not followed",
    StopReason.SYMMETRIC: ("the cycles became symmetric again (the branch rejoined the symmetric one at a branch "
                           "point)"),
    StopReason.MULTIPLIER_CAP: (
        "a Floquet multiplier exceeded its cap (max_multiplier where only single shooting is "
        "used: on the half-period equations, in a parameter other than the speed, or with "
        "shooting='single'; 1e12 where multiple shooting takes over): the cycles are too unstable "
        "to continue accurately (the branch beyond is not computed); not tried: shooting='auto' "
        "(railhopf continue --shooting auto) if it was 'single', a larger "
        "max_multiplier with tighter integrator tolerances (rtol 1e-12), or a start='simulation' "
        "on a stable part of the branch beyond"),
}

#: the stops whose last point is not kept: past the range bound (replaced by the cycle at the
#: bound), through the Hopf point, beyond the model's limit on the lateral state, or past the
#: symmetric cycle where a switched branch of asymmetric ones rejoins the symmetric branch
DROPPED = frozenset({StopReason.UPPER, StopReason.LOWER, StopReason.AMPLITUDE_FLOOR, StopReason.STATE_LIMIT,
                     StopReason.SYMMETRIC})


class StartFailure(enum.Enum):
    """Why a start gave no cycle. The value says it in general; the message of the
    :class:`Outcome` names the numbers."""

    TRANSIENT_FAILED = "the transient simulation failed"
    DECAYED = "the simulated motion decayed to the equilibrium"
    NO_SECTION = "the simulated motion does not cross, or return to, the Poincaré section"
    RAMP_FAILED = "the speed ramp's simulation failed"
    NEWTON = "the Newton corrector did not converge"


@dataclass(frozen=True)
class Outcome:
    """What a start gave: ``value`` (a cycle, or a state) and an empty message, or None with the
    ``failure`` and a ``message`` that names the numbers. Unpacks as ``(value, message)``."""

    value: Any
    failure: StartFailure | None = None
    message: str = ""

    @classmethod
    def failed(cls, failure: StartFailure, message: str) -> "Outcome":
        return cls(None, failure, message)

    def __iter__(self):
        return iter((self.value, self.message))

    def prefixed(self, head: str) -> "Outcome":
        """The same failure, its message after ``head`` (where it happened)."""
        return Outcome(self.value, self.failure, head + self.message)


def speed_text(v: float) -> str:
    """A speed [m/s] in a message: km/h as the branch reports speeds, and the m/s given."""
    return f"{v * 3.6:.6g} km/h ({v:.6g} m/s)"


def range_text(problem, lo: float, hi: float) -> str:
    """A parameter range in a message, with its unit: speeds in km/h and m/s, others in SI."""
    if problem.is_speed and problem.model.speed_positive:
        return f"{lo * 3.6:.6g}-{hi * 3.6:.6g} km/h ({lo:.6g}-{hi:.6g} m/s)"
    return f"{problem.param} in [{lo:.6g}, {hi:.6g}] (SI)"


__all__ = ["StopReason", "StartFailure", "Outcome", "DROPPED", "speed_text", "range_text"]
