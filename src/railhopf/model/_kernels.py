"""Compiled kernels of the wheelset model and of the smooth test systems.

Pure functions on float64 arrays, SI units, no Python objects, no I/O: numba ``njit(cache=True)``.
A *system id* selects the vector field, so that one compiled integrator serves the wheelset and
the test problems without passing functions as arguments (which would defeat numba's cache).

Parameter vector layout for the wheelset (``p``) is given by the ``P_*`` indices; it is built by
``railhopf.model._pack.pack``. The derived axle load W and gyroscopic coefficient G are packed
so that the kernels need not know the variant.

State x = (y, yd, psi, psid). The speed V [m/s] is a separate argument because it is the
bifurcation parameter.
"""

from __future__ import annotations

from numba import njit

# _nrt=False: these kernels allocate nothing, and without reference counting a call from the
# integrator's step loop costs no atomic incref/decref per array argument (see
# simulate/_loop.py). error_model="numpy": a division by zero gives inf/nan instead of raising,
# which removes the zero-divisor branches (the integrator treats a non-finite state as
# divergence; no caller relies on the exception, and the APIs reject V <= 0 first).

# --- system ids ------------------------------------------------------------------------------
SYS_WHEELSET = 0  # the survey's wheelset, state dim 4
SYS_HOPF = 1      # generalised Hopf (Bautin) normal form, state dim 2; V plays mu
SYS_VDP = 2       # van der Pol x'' - eps (1 - x^2) x' + x = 0, state dim 2; V plays eps
SYS_LINEAR = 3    # x' = A x with A (4x4, row-major) in p[0:16]; V unused

# --- wheelset parameter indices --------------------------------------------------------------
P_M, P_IWX, P_IWY, P_IWZ, P_A, P_B, P_R0, P_LAM = 0, 1, 2, 3, 4, 5, 6, 7
P_F11, P_F12, P_F22, P_F33 = 8, 9, 10, 11
P_KY, P_CY, P_KX, P_KR, P_DELTA = 12, 13, 14, 15, 16
P_C1, P_C2, P_C3, P_C4 = 17, 18, 19, 20
P_G_ACC, P_W, P_GYRO = 21, 22, 23
N_PARAMS = 24

# --- Hopf normal form parameter indices ------------------------------------------------------
# z' = (mu + i w) z + (c1 + i d1) z|z|^2 + c2 z|z|^4  -> r' = r (mu + c1 r^2 + c2 r^4),
# theta' = w + d1 r^2.
H_OMEGA, H_C1, H_C2, H_D1 = 0, 1, 2, 3

N_SWITCH_WHEELSET = 3  # y - delta, y + delta, psid


@njit(cache=True, error_model="numpy", _nrt=False)
def state_dim(sys):
    if sys == SYS_WHEELSET or sys == SYS_LINEAR:
        return 4
    return 2


@njit(cache=True, error_model="numpy", _nrt=False)
def n_switch(sys):
    """Number of switching surfaces (zeros of ``switch_values``) of a system."""
    if sys == SYS_WHEELSET:
        return N_SWITCH_WHEELSET
    return 0


@njit(cache=True, error_model="numpy", _nrt=False)
def flange_force(y, kr, delta):
    """Dead-zone flange force F_T(y) [N] (survey eq 7)."""
    if y > delta:
        return kr * (y - delta)
    if y < -delta:
        return kr * (y + delta)
    return 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def flange_stiffness(y, yd, kr, delta):
    """dF_T/dy: Kr outside the dead zone, 0 inside.

    On the contact surface |y| = delta the derivative jumps. An integrator restarts exactly
    there after locating a crossing, and the piece it then integrates lies on the side that yd
    points to: within a window of 1e-9 delta (far below any physical scale, far above the
    ~1e-13 m left by locating the crossing to 1e-12 s) the side is taken from the direction of
    motion, so the variational equations use the Jacobian of the piece being integrated.
    """
    d = abs(y) - delta
    if abs(d) <= 1e-9 * delta + 1e-15:
        return kr if y * yd > 0.0 else 0.0
    return kr if d > 0.0 else 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def yaw_damper_force(v, c1, c2, c3, c4):
    """Odd yaw damper law F_d(v) = C1 v + C2 v|v| + C3 v^3 + C4 v^3|v| [N], v = b psid."""
    av = abs(v)
    v2 = v * v
    return v * (c1 + c2 * av + c3 * v2 + c4 * v2 * av)


@njit(cache=True, error_model="numpy", _nrt=False)
def yaw_damper_slope(v, c1, c2, c3, c4):
    """dF_d/dv = C1 + 2 C2 |v| + 3 C3 v^2 + 4 C4 |v|^3 (continuous in v)."""
    av = abs(v)
    return c1 + 2.0 * c2 * av + 3.0 * c3 * v * v + 4.0 * c4 * av * av * av


@njit(cache=True, error_model="numpy", _nrt=False)
def wheelset_rhs(x, V, p, out):
    """dx/dt of the wheelset (docs/model.md, the survey's eqs 5-9 with eq 9 resolved)."""
    y = x[0]
    yd = x[1]
    psi = x[2]
    psid = x[3]
    m = p[P_M]
    iz = p[P_IWZ]
    a = p[P_A]
    b = p[P_B]
    r0 = p[P_R0]
    lam = p[P_LAM]
    f11 = p[P_F11]
    f12 = p[P_F12]
    f22 = p[P_F22]
    f33 = p[P_F33]
    w = p[P_W]
    gy = p[P_GYRO]
    xi_y = (1.0 + r0 * lam / a) * yd - V * psi          # V x lateral creepage
    xi_sp = psid + lam * V * y / (a * r0)               # V x spin creepage
    ft = flange_force(y, p[P_KR], p[P_DELTA])
    fd = yaw_damper_force(b * psid, p[P_C1], p[P_C2], p[P_C3], p[P_C4])
    ydd = (
        -(2.0 * f11 / V) * xi_y
        - (2.0 * f12 / V) * xi_sp
        - w * lam * y / a
        - 2.0 * p[P_KY] * y
        - 2.0 * p[P_CY] * yd
        - ft
    ) / m
    psidd = (
        -gy * (lam / a) * (V / r0) * yd
        - (2.0 * a * f33 * lam / r0) * y
        - (2.0 * a * a * f33 / V) * psid
        + (2.0 * f12 / V) * xi_y
        - (2.0 * f22 / V) * xi_sp
        + w * lam * a * psi
        - 2.0 * p[P_KX] * b * b * psi
        - 2.0 * b * fd
    ) / iz
    out[0] = yd
    out[1] = ydd
    out[2] = psid
    out[3] = psidd


@njit(cache=True, error_model="numpy", _nrt=False)
def wheelset_jac(x, V, p, out):
    """Jacobian d(dx/dt)/dx of the wheelset (piecewise: Kr and the damper slope switch)."""
    y = x[0]
    psid = x[3]
    m = p[P_M]
    iz = p[P_IWZ]
    a = p[P_A]
    b = p[P_B]
    r0 = p[P_R0]
    lam = p[P_LAM]
    f11 = p[P_F11]
    f12 = p[P_F12]
    f22 = p[P_F22]
    f33 = p[P_F33]
    w = p[P_W]
    gy = p[P_GYRO]
    c = 1.0 + r0 * lam / a
    s = lam / (a * r0)  # d xi_sp / dy = V s
    kt = flange_stiffness(y, x[1], p[P_KR], p[P_DELTA])
    cd = yaw_damper_slope(b * psid, p[P_C1], p[P_C2], p[P_C3], p[P_C4])
    for i in range(4):
        for j in range(4):
            out[i, j] = 0.0
    out[0, 1] = 1.0
    out[2, 3] = 1.0
    out[1, 0] = (-2.0 * f12 * s - w * lam / a - 2.0 * p[P_KY] - kt) / m
    out[1, 1] = (-2.0 * f11 * c / V - 2.0 * p[P_CY]) / m
    out[1, 2] = (2.0 * f11) / m
    out[1, 3] = (-2.0 * f12 / V) / m
    out[3, 0] = (-2.0 * a * f33 * lam / r0 - 2.0 * f22 * s) / iz
    out[3, 1] = (-gy * (lam / a) * (V / r0) + 2.0 * f12 * c / V) / iz
    out[3, 2] = (-2.0 * f12 + w * lam * a - 2.0 * p[P_KX] * b * b) / iz
    out[3, 3] = (-2.0 * a * a * f33 / V - 2.0 * f22 / V - 2.0 * b * b * cd) / iz


@njit(cache=True, error_model="numpy", _nrt=False)
def wheelset_dfdV(x, V, p, out):
    """d(dx/dt)/dV at fixed state [per (m/s)] (y and psi enter only through V-free terms)."""
    yd = x[1]
    psid = x[3]
    m = p[P_M]
    iz = p[P_IWZ]
    a = p[P_A]
    r0 = p[P_R0]
    lam = p[P_LAM]
    f11 = p[P_F11]
    f12 = p[P_F12]
    f22 = p[P_F22]
    f33 = p[P_F33]
    c = 1.0 + r0 * lam / a
    # (2 f/V) xi with xi = c yd - V psi:  d/dV = -(2f/V^2) c yd
    # (2 f/V) xi_sp with xi_sp = psid + V s y: d/dV = -(2f/V^2) psid
    vv = V * V
    out[0] = 0.0
    out[2] = 0.0
    out[1] = ((2.0 * f11 / vv) * c * yd + (2.0 * f12 / vv) * psid) / m
    out[3] = (
        -p[P_GYRO] * (lam / a) / r0 * yd
        + (2.0 * a * a * f33 / vv) * psid
        - (2.0 * f12 / vv) * c * yd
        + (2.0 * f22 / vv) * psid
    ) / iz


@njit(cache=True, error_model="numpy", _nrt=False)
def wheelset_switch_values(x, p, out):
    """Switching functions whose zeros are the kinks of the vector field."""
    out[0] = x[0] - p[P_DELTA]
    out[1] = x[0] + p[P_DELTA]
    out[2] = x[3]


# --- smooth test systems -------------------------------------------------------------------
@njit(cache=True, error_model="numpy", _nrt=False)
def _hopf_rhs(x, mu, p, out):
    r2 = x[0] * x[0] + x[1] * x[1]
    g = mu + p[H_C1] * r2 + p[H_C2] * r2 * r2
    w = p[H_OMEGA] + p[H_D1] * r2
    out[0] = g * x[0] - w * x[1]
    out[1] = w * x[0] + g * x[1]


@njit(cache=True, error_model="numpy", _nrt=False)
def _hopf_jac(x, mu, p, out):
    r2 = x[0] * x[0] + x[1] * x[1]
    g = mu + p[H_C1] * r2 + p[H_C2] * r2 * r2
    w = p[H_OMEGA] + p[H_D1] * r2
    dg = p[H_C1] + 2.0 * p[H_C2] * r2  # dg/d(r2)
    dw = p[H_D1]
    out[0, 0] = g + 2.0 * x[0] * (dg * x[0] - dw * x[1])
    out[0, 1] = -w + 2.0 * x[1] * (dg * x[0] - dw * x[1])
    out[1, 0] = w + 2.0 * x[0] * (dw * x[0] + dg * x[1])
    out[1, 1] = g + 2.0 * x[1] * (dw * x[0] + dg * x[1])


@njit(cache=True, error_model="numpy", _nrt=False)
def _vdp_rhs(x, eps, p, out):
    out[0] = x[1]
    out[1] = eps * (1.0 - x[0] * x[0]) * x[1] - x[0]


@njit(cache=True, error_model="numpy", _nrt=False)
def _vdp_jac(x, eps, p, out):
    out[0, 0] = 0.0
    out[0, 1] = 1.0
    out[1, 0] = -2.0 * eps * x[0] * x[1] - 1.0
    out[1, 1] = eps * (1.0 - x[0] * x[0])


# --- dispatch --------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", _nrt=False)
def rhs(sys, x, V, p, out):
    """dx/dt = f(x; V) of system ``sys`` written into ``out`` (first state_dim entries)."""
    if sys == SYS_WHEELSET:
        wheelset_rhs(x, V, p, out)
    elif sys == SYS_HOPF:
        _hopf_rhs(x, V, p, out)
    elif sys == SYS_VDP:
        _vdp_rhs(x, V, p, out)
    else:
        for i in range(4):
            s = 0.0
            for j in range(4):
                s += p[4 * i + j] * x[j]
            out[i] = s


@njit(cache=True, error_model="numpy", _nrt=False)
def jac(sys, x, V, p, out):
    """Jacobian df/dx (state_dim x state_dim) into ``out``."""
    if sys == SYS_WHEELSET:
        wheelset_jac(x, V, p, out)
    elif sys == SYS_HOPF:
        _hopf_jac(x, V, p, out)
    elif sys == SYS_VDP:
        _vdp_jac(x, V, p, out)
    else:
        for i in range(4):
            for j in range(4):
                out[i, j] = p[4 * i + j]


@njit(cache=True, error_model="numpy", _nrt=False)
def dfdV(sys, x, V, p, out):
    """df/dV (the bifurcation parameter: speed for the wheelset, mu or eps for test systems)."""
    if sys == SYS_WHEELSET:
        wheelset_dfdV(x, V, p, out)
    elif sys == SYS_HOPF:
        out[0] = x[0]
        out[1] = x[1]
    elif sys == SYS_VDP:
        out[0] = 0.0
        out[1] = (1.0 - x[0] * x[0]) * x[1]
    else:
        for i in range(4):
            out[i] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def switch_values(sys, x, p, out):
    """Values of the switching functions (``n_switch(sys)`` of them) into ``out``."""
    if sys == SYS_WHEELSET:
        wheelset_switch_values(x, p, out)


@njit(cache=True, error_model="numpy", _nrt=False)
def wheelset_forces(xs, p, out):
    """Flange force and yaw-damper force [N] along a trajectory xs (n x 4) into out (n x 2)."""
    for k in range(xs.shape[0]):
        out[k, 0] = flange_force(xs[k, 0], p[P_KR], p[P_DELTA])
        out[k, 1] = yaw_damper_force(p[P_B] * xs[k, 3], p[P_C1], p[P_C2], p[P_C3], p[P_C4])
