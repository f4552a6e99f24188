"""The protocol of a periodic-orbit discretisation, and its defaults."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from .. import floquet as FQ


class Discretisation(Protocol):
    """The equations F(w) = 0 of the cycles of a problem in some unknowns w.

    Attributes: ``problem`` (CycleProblem), ``settings`` (IntegratorSettings of its flows),
    ``equations`` ('full-period' or 'half-period': which equations the cycles solve, as
    ``CycleBranch.stats['equations']`` names them), ``segments`` (flows per period when more than
    one, else 0), ``z_scale`` and ``residual_scale`` (of w and of F, for the scaled Newton),
    ``where`` (how a failed integration is qualified in a corrector's reason) and
    ``extrapolates`` (the predictor may extrapolate the Jacobian along the branch for it).
    """

    problem: object
    settings: object
    equations: str
    segments: int
    where: str
    extrapolates: bool

    @property
    def z_scale(self) -> np.ndarray: ...

    @property
    def residual_scale(self) -> np.ndarray: ...

    def unknowns(self, z) -> np.ndarray:
        """Its unknowns w of the cycle guess z = (x0, T, lam) (a new array)."""

    def point(self, w) -> np.ndarray:
        """The cycle z = (x0, T, lam) of its unknowns w."""

    def border(self, c) -> np.ndarray:
        """The row, in w, of the extra equation c . z = b."""

    def evaluate(self, w, jacobian: bool):
        """Its evaluation at w: ``ok``, ``status_code``, ``residual``, ``n_rhs`` and with
        ``jacobian`` the (unscaled) ``jacobian`` in w."""

    def cycle(self, w, e):
        """The full-period evaluation (``shooting.ShootingEval``) of the cycle at w, from its
        variational evaluation ``e`` there."""

    def local(self, e, ev):
        """What a branch point keeps of the evaluation at its cycle (``e`` its own, ``ev`` the
        full-period one): its ``jacobian`` in z gives the tangent and the next corrector's start."""

    def as_eval(self, e):
        """``e`` as the ``ev`` of a result that accepts no cycle (None where it is no
        full-period evaluation)."""

    def at(self, base) -> Discretisation:
        """The discretisation of the step from the branch point ``base``."""

    def correct(self, z0, c, b: float, options, J0=None, *, floquet_check: bool = True):
        """Its corrector: the cycle on c . z = b from z0 (quasi-Newton from the Jacobian ``J0``
        of a nearby cycle when given), with the options' tolerances -> NewtonResult."""

    def multiplier_cap(self, options) -> float:
        """The largest multiplier modulus a branch on it is followed to."""

    def branch_point_test(self, pt) -> float:
        """The test function of a branch point (it changes sign there) at the branch point ``pt``."""

    def critical_multiplier(self, kind: str, pt) -> complex:
        """The multiplier of the special point ``kind`` located at ``pt``."""


class Defaults:
    """Defaults of a discretisation (a mixin): the full-period equations, one flow per period, the
    cycle z = (x0, T, lam) itself as the unknowns (with the problem's scales), the floquet test
    functions of the full-period monodromy, the same discretisation at every step."""

    equations = "full-period"
    segments = 0
    where = ""
    extrapolates = False

    @property
    def z_scale(self) -> np.ndarray:
        return self.problem.z_scale

    @property
    def residual_scale(self) -> np.ndarray:
        return self.problem.residual_scale

    def unknowns(self, z) -> np.ndarray:
        return np.array(z, float)

    def point(self, w) -> np.ndarray:
        return w

    def border(self, c) -> np.ndarray:
        return c

    def at(self, base):
        return self

    def multiplier_cap(self, options) -> float:
        return options.max_multiplier

    def branch_point_test(self, pt) -> float:
        return FQ.branch_point_test(pt.floquet)

    def critical_multiplier(self, kind: str, pt) -> complex:
        return FQ.critical_multiplier(kind, pt.floquet)


__all__ = ["Discretisation", "Defaults"]
