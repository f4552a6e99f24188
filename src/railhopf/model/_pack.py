"""WheelsetParams -> float64 parameter vector for the kernels (layout in ``_kernels.P_*``)."""

from __future__ import annotations

import numpy as np

from . import _kernels as K

_ORDER = (
    (K.P_M, "m_w"), (K.P_IWX, "I_wx"), (K.P_IWY, "I_wy"), (K.P_IWZ, "I_wz"), (K.P_A, "a"),
    (K.P_B, "b"), (K.P_R0, "R0"), (K.P_LAM, "conicity"), (K.P_F11, "f11"), (K.P_F12, "f12"),
    (K.P_F22, "f22"), (K.P_F33, "f33"), (K.P_KY, "Ky"), (K.P_CY, "Cy"), (K.P_KX, "Kx"),
    (K.P_KR, "Kr"), (K.P_DELTA, "delta"), (K.P_C1, "C1"), (K.P_C2, "C2"), (K.P_C3, "C3"),
    (K.P_C4, "C4"), (K.P_G_ACC, "g"),
)
#: parameter name -> index in the packed vector (for derivatives with respect to a parameter)
INDEX = {name: idx for idx, name in _ORDER}


def pack(params) -> np.ndarray:
    """Float64 vector of ``params`` with the derived axle load W and gyroscopic coefficient G."""
    p = np.empty(K.N_PARAMS)
    for idx, name in _ORDER:
        p[idx] = getattr(params, name)
    p[K.P_W] = params.W
    p[K.P_GYRO] = params.G
    return p


def hopf_normal_form(omega: float = 1.0, c1: float = 2.0, c2: float = -1.0, d1: float = 0.0) -> np.ndarray:
    """Parameter vector of the test system SYS_HOPF: r' = r (mu + c1 r^2 + c2 r^4), theta' = omega + d1 r^2."""
    p = np.zeros(4)
    p[K.H_OMEGA], p[K.H_C1], p[K.H_C2], p[K.H_D1] = omega, c1, c2, d1
    return p
