"""Multiple shooting as a discretisation: m flows over T/m each (equations in ``multishoot.py``)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..multishoot import as_single, evaluate_multi, split
from ..newton import newton
from ..shooting import IntegratorSettings
from .base import Defaults


def segments_for(max_modulus: float) -> int:
    """Segments for a cycle whose largest multiplier has modulus ``max_modulus``: each segment's
    monodromy then amplifies errors by at most ~10 (2 to 16)."""
    return int(min(16, max(2, math.ceil(math.log10(max_modulus)) + 1)))


@dataclass(frozen=True, eq=False)
class MultipleShooting(Defaults):
    """The segments' equations in Z = (x_0, ..., x_{m-1}, T, lam); the cycle is z = (x_0, T, lam)
    and its full-period evaluation is assembled from the segments' (monodromy = their product).
    Continuation in the speed only (dphi/dlam is the speed's variational equation)."""

    problem: object
    settings: IntegratorSettings = IntegratorSettings()
    m: int = 2

    def __post_init__(self):
        xs = np.asarray(self.problem.x_scale, float)
        object.__setattr__(self, "_z_scale", np.concatenate([np.tile(xs, self.m),
                                                             [self.problem.T_scale, self.problem.lam_scale]]))
        object.__setattr__(self, "_residual_scale", np.concatenate([np.tile(xs, self.m),
                                                                    [xs[self.problem.phase_index]]]))

    @property
    def segments(self) -> int:
        return self.m

    @property
    def z_scale(self) -> np.ndarray:
        return self._z_scale

    @property
    def residual_scale(self) -> np.ndarray:
        return self._residual_scale

    def unknowns(self, z) -> np.ndarray:
        """The states at t = k T / m along the orbit from x0 (plain flows)."""
        return split(self.problem, z, self.m, self.settings)

    def point(self, w) -> np.ndarray:
        d = self.problem.dim
        return np.concatenate([w[:d], w[-2:]])

    def border(self, c) -> np.ndarray:
        d = self.problem.dim
        cz = np.zeros(self.m * d + 2)
        cz[:d] = c[:d]
        cz[-2:] = c[-2:]
        return cz

    def evaluate(self, w, jacobian: bool):
        return evaluate_multi(self.problem, w, self.m, self.settings, jacobian)

    def cycle(self, w, e):
        return as_single(self.problem, w, self.m, e)

    def local(self, e, ev):
        return ev

    def as_eval(self, e):
        return None

    def correct(self, z0, c, b: float, options, J0=None, *, floquet_check: bool = True):
        """Exact Newton on the segments' equations (at least 10 iterations; no update is too
        large and no stall is taken for the noise floor: the segments keep the error small)."""
        res = newton(self, z0, c, b, tol=options.newton_tol, max_iter=max(options.newton_max_iter, 10),
                     max_update=math.inf, stall=False)
        if not res.converged:
            res = dataclasses.replace(res, reason=f"multiple shooting ({self.m} segments) did not converge: "
                                                  f"{res.reason}")
        return res


__all__ = ["segments_for", "MultipleShooting"]
