"""The 'auto' shooting policy, and the discretisation a branch is followed on."""

from __future__ import annotations

from dataclasses import dataclass

from ..shooting import settings_of
from .multiple import MultipleShooting, segments_for
from .single import SingleShooting

#: the multiplier cap of a branch that multiple shooting may take over
AUTO_MULTIPLIER_CAP = 1e12


@dataclass(frozen=True, eq=False)
class Auto(SingleShooting):
    """Single shooting that hands the step from a cycle whose largest Floquet multiplier exceeds
    ``above`` to multiple shooting, with ``segments_for`` that multiplier (a single flow
    amplifies the integration and Newton errors by it; a segment only by its m-th root). The
    cycles it accepts are full-period ones either way. Continuation in the speed only."""

    above: float = 1e3

    def at(self, base):
        mod = base.floquet.max_modulus
        if mod > self.above:
            return MultipleShooting(self.problem, self.settings, segments_for(mod))
        return self

    def multiplier_cap(self, options) -> float:
        return max(options.max_multiplier, AUTO_MULTIPLIER_CAP)


def discretisation(problem, options, first=None):
    """The discretisation a branch from ``first`` is followed on: the half-period equations when
    ``first`` was corrected on them (``ContinuationOptions.symmetric``), else single shooting,
    :class:`Auto` with ``options.shooting == 'auto'`` in the speed."""
    if first is not None and first.disc is not None and first.disc.equations == "half-period":
        return first.disc
    settings = settings_of(options)
    if options.shooting == "auto" and problem.is_speed:
        return Auto(problem, settings, options.multiple_shooting_above)
    return SingleShooting(problem, settings)


__all__ = ["AUTO_MULTIPLIER_CAP", "Auto", "discretisation"]
