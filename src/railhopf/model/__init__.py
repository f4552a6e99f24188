"""The wheelset model: right-hand side, Jacobian and forces (thin wrappers over the kernels).

The kernels themselves are in ``railhopf.model._kernels`` (numba, float arrays only); this
module is the user-facing layer, taking a :class:`~railhopf.params.WheelsetParams` and a speed
in m/s.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from . import _kernels as K
from ._pack import pack

STATE_NAMES = ("y_m", "yd_ms", "psi_rad", "psid_rads")


def check_speed(speed, name: str = "speed") -> float:
    """Validate a forward speed [m/s]: finite and > 0 (the creep forces scale with 1/V)."""
    try:
        v = float(speed)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}={speed!r} is not a number; a speed is a number > 0 m/s") from None
    if not np.isfinite(v) or v <= 0.0:
        raise ParameterError(f"{name}={speed!r} is not allowed: a speed must be finite and > 0 m/s")
    return v


def check_state(x0, name: str = "x0") -> np.ndarray:
    x = np.asarray(x0, dtype=float).reshape(-1)
    if x.shape != (4,):
        raise ParameterError(f"{name} has {x.size} entries; the state is (y [m], yd [m/s], psi [rad], psid [rad/s])")
    if not np.all(np.isfinite(x)):
        raise ParameterError(f"{name}={x.tolist()} has non-finite entries")
    return x


def rhs(params, speed: float, x) -> np.ndarray:
    """dx/dt of the wheelset at state ``x`` = (y, yd, psi, psid) and speed [m/s]."""
    out = np.empty(4)
    K.wheelset_rhs(check_state(x, "x"), check_speed(speed), pack(params), out)
    return out


def jacobian(params, speed: float, x=(0.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    """Analytic Jacobian df/dx at ``x`` (default: the centred equilibrium)."""
    out = np.empty((4, 4))
    K.wheelset_jac(check_state(x, "x"), check_speed(speed), pack(params), out)
    return out


def flange_force(params, y) -> np.ndarray:
    """Dead-zone flange force F_T(y) [N] for lateral displacement(s) y [m]."""
    y = np.asarray(y, dtype=float)
    return np.vectorize(lambda v: K.flange_force(v, params.Kr, params.delta))(y)


def yaw_damper_force(params, v) -> np.ndarray:
    """Yaw damper force F_d(v) [N] for damper velocity(ies) v = b psid [m/s]."""
    v = np.asarray(v, dtype=float)
    return np.vectorize(lambda u: K.yaw_damper_force(u, params.C1, params.C2, params.C3, params.C4))(v)


__all__ = ["rhs", "jacobian", "flange_force", "yaw_damper_force", "pack", "check_speed", "STATE_NAMES"]
