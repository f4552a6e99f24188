"""The half-period equations of a spatio-temporally symmetric cycle as a discretisation
(equations in ``halfperiod.py``):

    S phi(T/2; x0, lam) - x0 = 0,   x0[k] = 0,

whose solutions are the symmetric cycles only: a symmetry-breaking pitchfork is a regular point
of them (it is one of the full-period shooting equations, where the plane through a neighbour
also cuts the asymmetric branch)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import floquet as FQ
from ..halfperiod import full_period_eval, half_eval
from ..newton import newton_reuse
from ..shooting import IntegratorSettings, settings_of
from .base import Defaults


@dataclass(frozen=True, eq=False)
class HalfPeriod(Defaults):
    """The half-period equations in the unknowns z = (x0, T, lam). The accepted cycle's
    full-period evaluation (monodromy H^2, multipliers, extremes) comes from its half-period
    flow (``halfperiod.full_period_eval``); a branch point keeps the half-period evaluation
    (its Jacobian, d+1 rows like the shooting one's, whose tangent is the symmetric branch's and
    regular at the pitchfork, and H = S dphi(T/2)/dx0)."""

    problem: object
    settings: IntegratorSettings = IntegratorSettings()

    equations = "half-period"
    where = " on the half period"

    def evaluate(self, w, jacobian: bool):
        return half_eval(self.problem, w, self.settings, jacobian)

    def cycle(self, w, e):
        return full_period_eval(self.problem, w, e)

    def local(self, e, ev):
        return e

    def as_eval(self, e):
        return None

    def correct(self, z0, c, b: float, options, J0=None, *, floquet_check: bool = True):
        """:meth:`solve` with the options' Newton tolerance and at least 12 iterations."""
        return self.solve(z0, c, b, tol=options.newton_tol, max_iter=max(12, options.newton_max_iter), J0=J0)

    def solve(self, z0, c, b: float, *, tol: float = 1e-9, max_iter: int = 12, max_update: float = 2.0, J0=None):
        """Newton on the half-period equations and c . z = b. With ``J0`` (the half-period
        Jacobian of a nearby cycle) the iterations start as quasi-Newton ones, one plain flow
        over T/2 each (a vehicle's variational flow costs ~40 plain ones); then exact steps, each
        a variational flow over T/2, whose first one checks the quasi-Newton result, with a
        history of their own: converged below ``tol`` or, from the third on, at the integrator's
        noise floor (the car's half-period map at rtol 1e-8 is reproducible to ~2e-7 of the
        scales, so its updates stall at ~1e-5 instead of shrinking below 1e-7)."""
        res = newton_reuse(self, z0, c, b, J0, tol=tol, max_iter=max_iter, max_update=max_update, refresh=False,
                           carry_floor=False)
        if res.converged:
            # the full-period evaluation that closes the corrector counts as an iteration: the
            # step control's iteration target was set with it for the symmetric branches
            res = dataclasses.replace(res, iterations=res.iterations + 1)
        return res

    def branch_point_test(self, pt) -> float:
        """prod (nu + 1) over the eigenvalues nu of H: a nu crossing -1, fold or not."""
        return FQ.symmetry_breaking_test(pt.disc_ev.half_map)

    def critical_multiplier(self, kind: str, pt) -> complex:
        if kind == "branch_point":
            # nu^2 of H's eigenvalue nearest -1: on a cycle whose monodromy is only accurate to
            # ~1e-3 (the car) the trivial and the critical multiplier, both near +1, can merge
            # into a complex pair; H keeps them apart (+1 and -1)
            nu = np.linalg.eigvals(pt.disc_ev.half_map)
            return complex(nu[int(np.argmin(np.abs(nu + 1.0)))] ** 2)
        return super().critical_multiplier(kind, pt)


def symmetric_corrector(problem, a, s: float, guess, options):
    """The symmetric cycle on the plane t_a . (w - w_a) = s (for locating a branch point on a
    branch of spatio-temporally symmetric cycles); quasi-Newton from ``a``'s half-period
    Jacobian when ``a`` is on the half-period equations."""
    c = a.t / problem.z_scale
    on_half = a.disc is not None and a.disc.equations == "half-period"
    disc = a.disc if on_half else HalfPeriod(problem, settings_of(options))
    return disc.correct(guess, c, float(c @ a.z + s), options, J0=a.disc_ev.jacobian if on_half else None)


__all__ = ["HalfPeriod", "symmetric_corrector"]
