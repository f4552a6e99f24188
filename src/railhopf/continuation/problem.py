"""The periodic-orbit problem: which vector field, which parameter is continued, and the scales.

A :class:`CycleProblem` is the *what* of a continuation run (BifurcationKit's ``problem``): the
system id of the compiled kernels, the packed parameter vector, the name of the continuation
parameter (``"V"``, the speed, or any wheelset parameter such as ``"Kx"``) and the scales that
make the unknowns (x0 [state units], T [s], parameter) comparable in the arclength norm.

The unknowns of the shooting problem are z = (x0[0..d-1], T, lam): the initial state on the
Poincaré section x0[phase_index] = 0, the period, and the parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, closest
from ..model import _kernels as K
from ..model._pack import INDEX, pack

#: parameters whose change alters the derived axle load W or gyroscopic coefficient G: the packed
#: vector is rebuilt from ``params.replace`` for them instead of patching one entry.
_DERIVED = ("m_w", "g", "I_wx", "I_wy", "axle_load")


@dataclass(frozen=True, eq=False)
class CycleProblem:
    """A periodic-orbit continuation problem.

    Parameters
    ----------
    sys : int
        System id of the compiled kernels (``model._kernels.SYS_*``).
    p : ndarray
        Packed parameter vector of the system at the start (for the wheelset ``pack(params)``).
    param : str
        Continuation parameter: ``"V"`` (the speed [m/s] for the wheelset, mu / eps for the test
        systems) or the name of a wheelset parameter (SI value).
    speed : float
        Speed [m/s] held fixed when ``param`` is not ``"V"``; ignored otherwise.
    params : WheelsetParams or None
        The wheelset parameters (None for the smooth test systems).
    phase_index : int
        Component k of the phase condition x0[k] = 0 (default 1: yd(0) = 0, the cycle starts at
        an extremum of y).
    x_scale : ndarray
        Typical size of each state component (arclength and residual scaling).
    T_scale, lam_scale : float
        Typical period [s] and parameter step (same unit as the parameter).
    delta : float
        Flange clearance [m] for grazing detection (nan: no grazing test).
    label : str
        Human name of the problem (for provenance and plots).
    """

    sys: int
    p: np.ndarray
    param: str = "V"
    speed: float = float("nan")
    params: object = None
    phase_index: int = 1
    x_scale: np.ndarray = field(default_factory=lambda: np.ones(2))
    T_scale: float = 1.0
    lam_scale: float = 1.0
    delta: float = float("nan")
    label: str = ""

    @property
    def dim(self) -> int:
        return int(K.state_dim(self.sys))

    @property
    def is_speed(self) -> bool:
        return self.param == "V"

    @property
    def z_scale(self) -> np.ndarray:
        """Scale of z = (x0, T, lam) used by the arclength norm."""
        return np.concatenate([np.asarray(self.x_scale, float), [self.T_scale, self.lam_scale]])

    def lam0(self) -> float:
        """Value of the continuation parameter in the packed start vector (nan for 'V')."""
        if self.is_speed:
            return float("nan")
        return float(getattr(self.params, self.param))

    def evaluate_at(self, lam: float) -> tuple[float, np.ndarray]:
        """(V, p) to hand to the kernels when the continuation parameter equals ``lam``."""
        if self.is_speed:
            return float(lam), self.p
        if self.param in _DERIVED:
            return self.speed, pack(self.params.replace(**{self.param: float(lam)}))
        q = self.p.copy()
        q[INDEX[self.param]] = lam
        return self.speed, q

    def vector_field(self, x, lam: float) -> np.ndarray:
        """f(x; lam) from the compiled kernels (subclasses may supply another vector field)."""
        V, p = self.evaluate_at(lam)
        out = np.empty(self.dim)
        K.rhs(self.sys, np.ascontiguousarray(x, dtype=np.float64), V, p, out)
        return out

    def jacobian(self, x, lam: float) -> np.ndarray:
        """df/dx at (x; lam) from the compiled kernels."""
        V, p = self.evaluate_at(lam)
        out = np.empty((self.dim, self.dim))
        K.jac(self.sys, np.ascontiguousarray(x, dtype=np.float64), V, p, out)
        return out

    def with_p(self, p) -> "CycleProblem":
        import dataclasses

        return dataclasses.replace(self, p=np.asarray(p, float))


def wheelset_problem(params, param: str = "V", *, speed: float | None = None) -> CycleProblem:
    """The wheelset's periodic-orbit problem for continuation in ``param``.

    Parameters
    ----------
    params : WheelsetParams
    param : str
        ``"V"`` (speed, m/s) or a wheelset parameter name (e.g. ``"Kx"``, ``"conicity"``, ``"C2"``).
    speed : float, optional
        Fixed speed [m/s]; required when ``param`` is not ``"V"``.

    Raises
    ------
    ParameterError
        Unknown parameter name (with the closest allowed name) or a missing/invalid speed.
    """
    from ..model import check_speed
    from ..params import NAMES

    allowed = ("V",) + tuple(n for n in NAMES)
    if param not in allowed:
        raise ParameterError(f"param={param!r} is not a continuation parameter{closest(param, allowed)}; "
                             f"allowed: V (speed) or one of {', '.join(NAMES)}")
    if param != "V":
        if speed is None:
            raise ParameterError(f"param={param!r} needs a fixed speed (speed=... m/s)")
        speed = check_speed(speed)
        if param == "axle_load" and params.axle_load is None:
            params = params.replace(axle_load=params.W)
    delta = float(params.delta)
    scale_y = delta if delta > 0 else 1e-3
    # scales of one hunting cycle of amplitude ~delta at ~5 Hz: yd ~ 2 pi f y, psi ~ y/a ...
    w = 2 * math.pi * 5.0
    x_scale = np.array([scale_y, w * scale_y, scale_y / params.a, w * scale_y / params.a])
    lam_scale = 10.0 if param == "V" else max(abs(float(getattr(params, param))), 1e-12) * 0.2
    return CycleProblem(K.SYS_WHEELSET, pack(params), param, float(speed) if speed else float("nan"), params,
                        1, x_scale, 0.2, lam_scale, delta, params.source or "wheelset")


def smooth_problem(sys: int, p, *, x_scale=None, T_scale: float = 2 * math.pi, lam_scale: float = 0.2,
                        label: str = "") -> CycleProblem:
    """A problem on one of the smooth test systems (SYS_HOPF, SYS_VDP), continued in V (mu / eps)."""
    if sys not in (K.SYS_HOPF, K.SYS_VDP):
        raise ParameterError(f"sys={sys!r}: a test-system problem needs SYS_HOPF ({K.SYS_HOPF}) or SYS_VDP ({K.SYS_VDP})")
    xs = np.ones(2) if x_scale is None else np.asarray(x_scale, float)
    return CycleProblem(sys, np.asarray(p, float), "V", float("nan"), None, 1, xs, T_scale, lam_scale,
                        float("nan"), label or ("hopf normal form" if sys == K.SYS_HOPF else "van der Pol"))
