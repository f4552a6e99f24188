"""Single shooting as a discretisation: one flow over the period (equations in ``shooting.py``)."""

from __future__ import annotations

from dataclasses import dataclass

from ..newton import newton, newton_reuse
from ..shooting import IntegratorSettings, evaluate
from .base import Defaults


@dataclass(frozen=True, eq=False)
class SingleShooting(Defaults):
    """F(z) = [phi(T; x0, lam) - x0; x0[k]] in the unknowns z = (x0, T, lam) themselves."""

    problem: object
    settings: IntegratorSettings = IntegratorSettings()

    # the Jacobian changes smoothly along a branch of cycles, so the predictor's linear
    # extrapolation of it starts the quasi-Newton iterations O(ds^2) instead of O(ds) off
    extrapolates = True

    def evaluate(self, w, jacobian: bool):
        return evaluate(self.problem, w, self.settings, jacobian=jacobian)

    def cycle(self, w, e):
        return e

    def local(self, e, ev):
        return e

    def as_eval(self, e):
        return e

    def correct(self, z0, c, b: float, options, J0=None, *, floquet_check: bool = True):
        """Exact Newton from z0, or quasi-Newton from ``J0`` (plain flows, Broyden updates, one
        variational flow as the check; ``options.quasi_newton_restarts``); with
        ``floquet_check`` a cycle whose trivial multiplier is off by more than
        ``options.trivial_tol`` gets further exact iterations (``newton.refine``)."""
        trivial = options.trivial_tol if floquet_check else None
        if J0 is None:
            return newton(self, z0, c, b, tol=options.newton_tol, max_iter=options.newton_max_iter, trivial_tol=trivial)
        return newton_reuse(self, z0, c, b, J0, tol=options.newton_tol, max_iter=options.newton_max_iter,
                            restarts=options.quasi_newton_restarts, trivial_tol=trivial)


__all__ = ["SingleShooting"]
