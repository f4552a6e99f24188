"""The compiled vector field of every vehicle built from a description (docs/vehicles.md).

One set of kernels serves all vehicles: the description is packed into the parameter vector p
(bodies, links, contacts, surfaces and the contact tables' cubic coefficients, see ``H_*``,
``B_*``, ``L_*``, ``C_*``), so a vehicle compiles nothing of its own and a study over any
parameter (a stiffness, a lever arm, the curve radius) only repacks p.

The vector field is written once, generic in the number type, and evaluated in float64 by
``vehicle_rhs`` and in complex128 by ``vehicle_jac`` / ``vehicle_dfdV``: the Jacobian is the
complex-step derivative Im f(x + i h e_j) / h with h = 1e-30, exact to rounding (no
subtraction), which is why every branch below tests a real part and |s| is written
``_rabs(s)``. Kinks (dead band, flange contact, wheel lift) are taken on the side of the real
part, and within 1e-9 of a dead-band edge on the side the motion points to, as the survey
wheelset's hand-written Jacobian does.

Kinematics (small rotations, DYTSI's convention): a body with centre c0 + (0, y, z) and angles
theta = (phi, chi, psi) carries a point r of its frame to c0 + (0, y, z) + T r with
T = I + [theta]x; its velocity is (0, yd, zd) + [thetad]x r. A link's force F acts on its two
bodies with opposite signs; each body takes the moment r x (T^T F) about its centre (the force
in the body's frame, the nominal lever arm).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..kernels import DFDV_SIG, JAC_SIG, RHS_SIG, SWITCH_SIG
from .creep import (
    LAW_LINEAR_KALKER,
    LAW_SHE,
    LAW_VERMEULEN_JOHNSON,
    creep_polach,
    creep_she,
    creep_vermeulen_johnson,
    kalker_linear,
)
from .creep import rabs as _rabs

# --- layout of the packed vector ---------------------------------------------------------------
H_NB, H_NL, H_NC, H_NS, H_OB, H_OL, H_OC, H_OS, H_KAPPA, H_CANT, H_G, H_DIM = range(12)
H_LEN = 16

B_KIND, B_M, B_IX, B_IY, B_IZ, B_IP, B_GR, B_GY, B_GC, B_R0, B_CX, B_CY, B_CZ = range(13)
B_POS = 13        # 5 entries: state index of y, z, phi, chi, psi (-1: not a DOF)
B_VEL = 18        # 5 entries: their velocities
B_BETA = 23
BW = 24
BODY_RIGID, BODY_WHEELSET = 0, 1

L_KIND, L_AXIS, L_A, L_B = range(4)
L_RA = 4          # 3 entries
L_RB = 7          # 3 entries
L_VAL, L_PRE, L_X1, L_X2, L_X3 = 10, 11, 12, 13, 14
L_L0 = 15         # 3 entries: nominal vector from point a to point b
L_LEN0 = 18
LW = 20
LINK_SPRING, LINK_DAMPER, LINK_SPRING_LINE, LINK_DAMPER_LINE, LINK_DEADBAND, LINK_DAMPER_POLY = range(6)

C_KIND, C_BODY, C_LAW = 0, 1, 2
# table contact
C_MU, C_G, C_KA, C_KS, C_PA, C_PB, C_XT, C_SPIN, C_HALF, C_ROLL = 3, 4, 5, 6, 7, 8, 9, 10, 11, 12
C_TOFF, C_NCELL = 13, 14
C_GRID = 15       # 4 entries: y0, dy, y_min, y_max
C_NORMAL = 19     # the normal contact: NORMAL_ELASTIC or NORMAL_CONSTRAINED
# conical contact (the survey's linear theory)
C_LAM, C_A, C_CR0, C_F11, C_F12, C_F22, C_F33, C_W, C_GYRO = 3, 4, 5, 6, 7, 8, 9, 10, 11
CW = 20
CONTACT_TABLE, CONTACT_CONICAL = 0, 1
NORMAL_ELASTIC, NORMAL_CONSTRAINED = 0, 1
#: fixed-point iterations of a constrained contact's loads on the creep forces' vertical parts
#: (a fixed count keeps the vector field smooth; docs/vehicles.md, "Constrained normal contact")
CONSTRAINED_ITERATIONS = 2

SW = 2            # surface: component, offset

# columns of the contact table (railhopf.models.vehicle.contact_table.COLUMNS)
T_N0, T_DELTA, T_A, T_B, T_AW, T_R, T_C11, T_C22, T_C23, T_Z, T_Q0, T_YR = range(12)
NCOL = 12

#: a wheel whose normal force is below this [N] exerts no force (DYTSI's threshold)
N_MIN = 1.0

#: the side of a dead-band edge within this relative window is taken from the motion
EDGE_WINDOW = 1e-9

_OPTS = {"cache": True, "error_model": "numpy"}
NFM = 19  # columns of the per-body scratch of vehicle_field
FM_LOAD = 17      # FM[i, 17:19]: normal loads [N] of wheelset i's left and right wheel


@njit(**_OPTS)
def _get(x, p, base, slot):
    i = int(p[base + slot])
    if i >= 0:
        return x[i]
    return 0.0 * x[0]


@njit(**_OPTS)
def _cell(p, c, y):
    """(offset of the cubic coefficients of the cell holding y, y - cell start) for contact record c."""
    toff = int(p[c + C_TOFF])
    ncell = int(p[c + C_NCELL])
    y0 = p[c + C_GRID]
    dy = p[c + C_GRID + 1]
    i = int(np.floor((y.real - y0) / dy))
    if i > ncell - 1:
        i = ncell - 1
    elif i < 0:
        i = 0
    return toff + i * 4 * NCOL, y - (y0 + i * dy)


@njit(**_OPTS)
def _col(p, base, t, k):
    """Column k of the table's cubic in the cell at ``base``, at offset t."""
    b = base + k
    return p[b] + t * (p[b + NCOL] + t * (p[b + 2 * NCOL] + t * p[b + 3 * NCOL]))


@njit(**_OPTS)
def _creep(p, c, law, xi_x, xi_y, xi_s, a, b, c11, c22, c23, N, V):
    """Creep forces (Fx, Fy) [N] on the wheel in the contact plane: the laws of
    railhopf.models.vehicle.creep, evaluated in this kernel's number type."""
    G = p[c + C_G]
    mu = p[c + C_MU]
    if law == LAW_LINEAR_KALKER:
        return kalker_linear(xi_x, xi_y, xi_s, a, b, G, c11, c22, c23)
    if law == LAW_SHE:
        return creep_she(xi_x, xi_y, xi_s, a, b, G, c11, c22, c23, N, mu)
    if law == LAW_VERMEULEN_JOHNSON:
        return creep_vermeulen_johnson(xi_x, xi_y, a, b, G, c11, c22, N, mu)
    return creep_polach(xi_x, xi_y, xi_s, a, b, G, c11, c22, c23, N, mu, p[c + C_KA], p[c + C_KS],
                        p[c + C_PA], p[c + C_PB], V)


@njit(**_OPTS)
def _table_contact(x, V, p, c, FM):
    """Both wheels of a wheelset on tabulated contact geometry (DYTSI's formulation).

    The left wheel reads the table at y, the right wheel at -y (magnitudes). Normal contact
    N = N0 (1 + dq/q0)^{3/2} (0 when the wheel lifts), semi-axes scaled by (N/N0)^{1/3}.
    """
    ob = int(p[H_OB])
    w = ob + BW * int(p[c + C_BODY])
    bi = int(p[c + C_BODY])
    y = _get(x, p, w, B_POS)
    z = _get(x, p, w, B_POS + 1)
    phi = _get(x, p, w, B_POS + 2)
    psi0 = _get(x, p, w, B_POS + 4)
    yd = _get(x, p, w, B_VEL)
    zd = _get(x, p, w, B_VEL + 1)
    phid = _get(x, p, w, B_VEL + 2)
    psid = _get(x, p, w, B_VEL + 4)
    beta = _get(x, p, w, B_BETA)
    kappa = p[H_KAPPA]
    cos_cant = np.cos(p[H_CANT])
    half = p[c + C_HALF]
    roll_lever = p[c + C_ROLL]
    spin = p[c + C_SPIN]
    omega = V / p[w + B_R0] + beta
    psi_c = psi0 + p[c + C_XT] * kappa        # yaw relative to the radial position in a curve
    law = int(p[c + C_LAW])
    # sines and cosines once per wheelset and wheel: those of delta +- phi follow from them (the
    # contact kernel is most of a vehicle's right-hand side, and trigonometry most of the kernel)
    sin_phi = np.sin(phi)
    cps = np.cos(phi)
    for side in range(2):
        sg = 1.0 if side == 0 else -1.0       # +1 left wheel (table at y), -1 right wheel (at -y)
        ys = sg * y
        sps = sg * sin_phi                    # sin(sg phi); cos(sg phi) = cps
        base, tc = _cell(p, c, ys)
        N0 = _col(p, base, tc, T_N0)
        if not N0.real > 1.0:                 # no contact point in the table here
            continue
        delta = _col(p, base, tc, T_DELTA)
        aw = _col(p, base, tc, T_AW)
        r = _col(p, base, tc, T_R)
        q0 = _col(p, base, tc, T_Q0)
        # lateral position of the contact point on the rail, from the rolled wheelset
        at = (r - sps / cps * aw) * sps + aw / cps + ys
        cd = np.cos(delta)
        sd = np.sin(delta)
        sa = sd * cps + cd * sps              # sin(delta + sg phi)
        ca = cd * cps - sd * sps              # cos(delta + sg phi)
        if side == 0:
            dq = -(at - y - aw - phi * r) * sa + (-z - phi * aw) * ca
        else:
            dq = (-at - y + aw - phi * r) * sa + (-z + phi * aw) * ca
        s = 1.0 + dq / q0
        if not s.real > 0.0:                  # the wheel lifts off
            continue
        scale = np.sqrt(s)                    # the semi-axes' (N / N0)^(1/3) = s^(1/2)
        N = N0 * s * scale
        if not N.real > N_MIN:                # DYTSI's cut-off: no force from a wheel below 1 N
            continue
        FM[bi, FM_LOAD + side] = N
        ea = _col(p, base, tc, T_A) * scale
        eb = _col(p, base, tc, T_B) * scale
        c11 = _col(p, base, tc, T_C11)
        c22 = _col(p, base, tc, T_C22)
        c23 = _col(p, base, tc, T_C23)
        xi_x, xi_y, xi_s = _creepages(V, sg, psi_c, yd, psid, phi, zd, phid, omega, r, aw, cd, sd, half,
                                      cos_cant, kappa, spin)
        fcx, fcy = _creep(p, c, law, xi_x, xi_y, xi_s, ea, eb, c11, c22, c23, N, V)
        _wheel_forces(FM, bi, sg, N, fcx, fcy, cd, ca, sa, aw, r, phi, psi0, roll_lever)


@njit(**_OPTS)
def _creepages(V, sg, psi_c, yd, psid, phi, zd, phid, omega, r, aw, cd, sd, half, cos_cant, kappa, spin):
    """(xi_x, xi_y, xi_s) of one wheel (sg +1 left, -1 right; docs/vehicles.md, "Equations")."""
    xi_x = (V + psi_c * yd + r * (psi_c * phid - omega) - sg * aw * psid + sg * half * V * cos_cant * kappa) / V
    xi_y = ((-V * psi_c * (1.0 + sg * half * cos_cant * kappa) + phi * zd + yd + phid * r) * cd
            + sg * (-phi * yd + zd + sg * aw * phid) * sd) / V
    xi_s = (-sg * (omega - psi_c * phid) * sd + psid * cd) / V * spin
    return xi_x, xi_y, xi_s


@njit(**_OPTS)
def _wheel_forces(FM, bi, sg, N, fcx, fcy, cd, ca, sa, aw, r, phi, psi0, roll_lever):
    """Add one wheel's normal load N and creep forces (fcx, fcy) to FM[bi]; ca, sa the cosine and
    sine of delta + sg phi (sg +1 left, -1 right)."""
    fx = fcx - fcy * psi0 * cd
    fy = fcx * psi0 + fcy * ca
    fz = sg * fcy * sa
    ny = -sg * N * sa
    nz = N * ca
    FM[bi, 0] += fx
    FM[bi, 1] += fy + ny
    FM[bi, 2] += fz + nz
    # roll: a_w (F_z + N_z) - a_w phi (F_y + N_y), plus (roll_lever = 1) the lateral forces'
    # arm r about the wheelset centre, which DYTSI leaves out (roll_lever = 0)
    FM[bi, 3] += sg * aw * (fz + nz - (fy + ny) * phi) + roll_lever * r * (fy + ny)
    FM[bi, 5] += -sg * aw * (fx + (fy + ny) * psi0)
    FM[bi, 6] += -r * (fx + (fy + ny) * psi0)


@njit(**_OPTS)
def _rigid_wheel(p, c, ys):
    """The table at ys for a wheel of a constrained contact: (N0, cos delta, sin delta, a_w, r,
    a, b, c11, c22, c23)."""
    base, tc = _cell(p, c, ys)
    delta = _col(p, base, tc, T_DELTA)
    return (_col(p, base, tc, T_N0), np.cos(delta), np.sin(delta), _col(p, base, tc, T_AW), _col(p, base, tc, T_R),
            _col(p, base, tc, T_A), _col(p, base, tc, T_B), _col(p, base, tc, T_C11), _col(p, base, tc, T_C22),
            _col(p, base, tc, T_C23))


@njit(**_OPTS)
def _creep_per_load(p, c, law, xi_x, xi_y, xi_s, a0, b0, c11, c22, c23, N, N0, V):
    """Creep forces per unit normal load at load N (semi-axes a0, b0 of the table's N0 scaled by
    (N/N0)^(1/3)); (0, 0) for a wheel below N_MIN."""
    if not N.real > N_MIN:
        return 0.0 * N, 0.0 * N
    sc = (N / N0) ** (1.0 / 3.0)
    fx, fy = _creep(p, c, law, xi_x, xi_y, xi_s, a0 * sc, b0 * sc, c11, c22, c23, N, V)
    return fx / N, fy / N


@njit(**_OPTS)
def _constrained_contact(x, V, p, c, FM):
    """Both wheels of a wheelset whose height and roll follow the profiles (rigid normal contact).

    The wheelset has no z and phi: it sits where the table puts it at its lateral position, and
    each wheel's normal load is what keeps it there, the constraint force of the wheelset's
    vertical and roll balance (what the links already put into FM[bi], the weight, the
    centrifugal force and the gyroscopic roll moment). The creep forces depend on the loads
    (saturation mu N, semi-axes ~ N^(1/3)) and their vertical parts enter the balance, so the
    loads are iterated a fixed number of times (CONSTRAINED_ITERATIONS): each iteration
    evaluates the creep law at the current loads and solves the 2x2 balance with the creep forces
    taken proportional to the load. The forces applied are those of the last solve, which the
    balance then holds exactly. A wheel whose balance load falls below N_MIN would lift, which
    this contact cannot follow (the elastic contact does): the field is NaN there.
    """
    ob = int(p[H_OB])
    bi = int(p[c + C_BODY])
    w = ob + BW * bi
    y = _get(x, p, w, B_POS)
    psi0 = _get(x, p, w, B_POS + 4)
    yd = _get(x, p, w, B_VEL)
    psid = _get(x, p, w, B_VEL + 4)
    beta = _get(x, p, w, B_BETA)
    kappa = p[H_KAPPA]
    cant = p[H_CANT]
    cos_cant = np.cos(cant)
    sin_cant = np.sin(cant)
    half = p[c + C_HALF]
    roll_lever = p[c + C_ROLL]
    spin = p[c + C_SPIN]
    r0 = p[w + B_R0]
    omega = V / r0 + beta if r0 > 0.0 else 0.0 * x[0]
    psi_c = psi0 + p[c + C_XT] * kappa
    law = int(p[c + C_LAW])
    m = p[w + B_M]
    yaw_rate = V * kappa * cos_cant
    # what the two loads balance (as vehicle_field adds it for a body with z and phi)
    Fz = FM[bi, 2] - m * p[H_G] * cos_cant - m * V * V * kappa * sin_cant
    Mx = FM[bi, 3] + p[w + B_GR] * omega * (psid - yaw_rate) + p[w + B_GC] * omega * yaw_rate
    z0 = 0.0 * x[0]
    N0l, cdl, sdl, awl, rl, al, bl, c11l, c22l, c23l = _rigid_wheel(p, c, y)
    N0r, cdr, sdr, awr, rr, ar, br, c11r, c22r, c23r = _rigid_wheel(p, c, -y)
    xxl, xyl, xsl = _creepages(V, 1.0, psi_c, yd, psid, z0, z0, z0, omega, rl, awl, cdl, sdl, half,
                               cos_cant, kappa, spin)
    xxr, xyr, xsr = _creepages(V, -1.0, psi_c, yd, psid, z0, z0, z0, omega, rr, awr, cdr, sdr, half,
                               cos_cant, kappa, spin)
    if not (N0l.real > 1.0 and N0r.real > 1.0):
        return                                # off the table: no contact point for a wheel
    Nl, Nr = N0l, N0r
    cxl = cyl = cxr = cyr = z0
    for _ in range(CONSTRAINED_ITERATIONS):
        cxl, cyl = _creep_per_load(p, c, law, xxl, xyl, xsl, al, bl, c11l, c22l, c23l, Nl, N0l, V)
        cxr, cyr = _creep_per_load(p, c, law, xxr, xyr, xsr, ar, br, c11r, c22r, c23r, Nr, N0r, V)
        # vertical and roll balance, linear in (Nl, Nr) with the creep forces proportional to them
        vl = cdl + cyl * sdl
        vr = cdr - cyr * sdr
        ml = awl * vl + roll_lever * rl * (cxl * psi0 + cyl * cdl - sdl)
        mr = -awr * vr + roll_lever * rr * (cxr * psi0 + cyr * cdr + sdr)
        det = vl * mr - vr * ml
        Nl = (-Fz * mr + Mx * vr) / det
        Nr = (-Mx * vl + Fz * ml) / det
    if not (Nl.real > N_MIN and Nr.real > N_MIN):
        # the rail would have to pull the wheel: outside this contact (a wheel that lifts leaves
        # the profiles, which the constrained wheelset cannot), so the field says so with NaN
        # (a simulation ends diverged, a Newton step is halved) instead of running on
        FM[bi, 1] = np.nan               # the lateral force: every wheelset has y
        return
    _wheel_forces(FM, bi, 1.0, Nl, cxl * Nl, cyl * Nl, cdl, cdl, sdl, awl, rl, z0, psi0, roll_lever)
    FM[bi, FM_LOAD] = Nl
    _wheel_forces(FM, bi, -1.0, Nr, cxr * Nr, cyr * Nr, cdr, cdr, sdr, awr, rr, z0, psi0, roll_lever)
    FM[bi, FM_LOAD + 1] = Nr


@njit(**_OPTS)
def _conical_contact(x, V, p, c, FM):
    """The survey's linearised conical contact: Kalker's linear creep (f11, f12, f22, f33), the
    gravitational stiffness of the axle load and the gyroscopic moment of the constrained roll."""
    ob = int(p[H_OB])
    bi = int(p[c + C_BODY])
    w = ob + BW * bi
    y = _get(x, p, w, B_POS)
    yd = _get(x, p, w, B_VEL)
    psi = _get(x, p, w, B_POS + 4)
    psid = _get(x, p, w, B_VEL + 4)
    lam = p[c + C_LAM]
    a = p[c + C_A]
    r0 = p[c + C_CR0]
    f11 = p[c + C_F11]
    f12 = p[c + C_F12]
    f22 = p[c + C_F22]
    f33 = p[c + C_F33]
    wl = p[c + C_W]
    gy = p[c + C_GYRO]
    xi_y = (1.0 + r0 * lam / a) * yd - V * psi
    xi_sp = psid + lam * V * y / (a * r0)
    FM[bi, 1] += -(2.0 * f11 / V) * xi_y - (2.0 * f12 / V) * xi_sp - wl * lam * y / a
    FM[bi, 5] += (-gy * (lam / a) * (V / r0) * yd - (2.0 * a * f33 * lam / r0) * y - (2.0 * a * a * f33 / V) * psid
                  + (2.0 * f12 / V) * xi_y - (2.0 * f22 / V) * xi_sp + wl * lam * a * psi)


@njit(**_OPTS)
def _point(KIN, bi, r0x, r0y, r0z):
    """Displacement and velocity of body point r (track frame), relative to its nominal position."""
    y, z, ph, ch, ps = KIN[bi, 0], KIN[bi, 1], KIN[bi, 2], KIN[bi, 3], KIN[bi, 4]
    yd, zd, phd, chd, psd = KIN[bi, 5], KIN[bi, 6], KIN[bi, 7], KIN[bi, 8], KIN[bi, 9]
    dx = ch * r0z - ps * r0y
    dy = y + ps * r0x - ph * r0z
    dz = z + ph * r0y - ch * r0x
    vx = chd * r0z - psd * r0y
    vy = yd + psd * r0x - phd * r0z
    vz = zd + phd * r0y - chd * r0x
    return dx, dy, dz, vx, vy, vz


@njit(**_OPTS)
def _apply(KIN, FM, bi, rx, ry, rz, fx, fy, fz):
    """Add force F (track frame) at body point r: F, and the moment r x (T^T F)."""
    ph, ch, ps = KIN[bi, 2], KIN[bi, 3], KIN[bi, 4]
    # T^T F = F - theta x F
    gx = fx - (ch * fz - ps * fy)
    gy = fy - (ps * fx - ph * fz)
    gz = fz - (ph * fy - ch * fx)
    FM[bi, 0] += fx
    FM[bi, 1] += fy
    FM[bi, 2] += fz
    FM[bi, 3] += ry * gz - rz * gy
    FM[bi, 4] += rz * gx - rx * gz
    FM[bi, 5] += rx * gy - ry * gx


@njit(**_OPTS)
def _link_inactive(p, e):
    """An element of zero stiffness and damping exerts exactly no force (DYTSI's D3-D5 = 0)."""
    return (p[e + L_VAL] == 0.0 and p[e + L_PRE] == 0.0 and p[e + L_X1] == 0.0 and p[e + L_X2] == 0.0
            and p[e + L_X3] == 0.0)


@njit(**_OPTS)
def _deadband_contact(s, v, gap):
    """Whether a dead-band element is in contact at displacement s and rate v: |s| > gap, and
    within EDGE_WINDOW of the edge the side the motion points to (real parts: complex steps)."""
    d = _rabs(s) - gap
    if _rabs(d).real <= EDGE_WINDOW * gap + 1e-15:
        return s.real * v.real > 0.0
    return d.real > 0.0


@njit(**_OPTS)
def _axis_force(kind, p, e, s, v):
    """Force f on body b along the axis of an axis element at displacement s and rate v."""
    val = p[e + L_VAL]
    if kind == LINK_SPRING:
        return -val * s + p[e + L_PRE]
    if kind == LINK_DAMPER:
        return -val * v
    if kind == LINK_DEADBAND:
        gap = p[e + L_X1]
        if _deadband_contact(s, v, gap):
            return -val * (s - gap) if s.real > 0.0 else -val * (s + gap)
        return 0.0 * s
    # LINK_DAMPER_POLY: an odd law C1 v + C2 v|v| + C3 v^3 + C4 v^3 |v|
    av = _rabs(v)
    return -v * (val + p[e + L_X1] * av + p[e + L_X2] * v * v + p[e + L_X3] * v * v * av)


@njit(**_OPTS)
def _kinematics(x, p, KIN):
    """KIN[i] = (y, z, phi, chi, psi, and their rates) of body i (0 for a coordinate it lacks)."""
    ob = int(p[H_OB])
    for i in range(int(p[H_NB])):
        bo = ob + BW * i
        for j in range(5):
            KIN[i, j] = _get(x, p, bo, B_POS + j)
            KIN[i, 5 + j] = _get(x, p, bo, B_VEL + j)


@njit(**_OPTS)
def _contacts(x, V, p, FM):
    """Add every wheel-rail contact's forces and moments to FM."""
    oc = int(p[H_OC])
    for k in range(int(p[H_NC])):
        c = oc + CW * k
        if int(p[c + C_KIND]) == CONTACT_TABLE:
            if int(p[c + C_NORMAL]) == NORMAL_CONSTRAINED:
                _constrained_contact(x, V, p, c, FM)
            else:
                _table_contact(x, V, p, c, FM)
        else:
            _conical_contact(x, V, p, c, FM)


@njit(**_OPTS)
def _links(x, p, FM, KIN):
    ol = int(p[H_OL])
    for k in range(int(p[H_NL])):
        e = ol + LW * k
        if _link_inactive(p, e):
            continue
        kind = int(p[e + L_KIND])
        ia = int(p[e + L_A])
        ib = int(p[e + L_B])
        rax, ray, raz = p[e + L_RA], p[e + L_RA + 1], p[e + L_RA + 2]
        rbx, rby, rbz = p[e + L_RB], p[e + L_RB + 1], p[e + L_RB + 2]
        z0 = 0.0 * x[0]
        dax = day = daz = vax = vay = vaz = z0
        dbx = dby = dbz = vbx = vby = vbz = z0
        if ia >= 0:
            dax, day, daz, vax, vay, vaz = _point(KIN, ia, rax, ray, raz)
        if ib >= 0:
            dbx, dby, dbz, vbx, vby, vbz = _point(KIN, ib, rbx, rby, rbz)
        # relative displacement and velocity of point b with respect to point a
        sx, sy, sz = dbx - dax, dby - day, dbz - daz
        wx, wy, wz = vbx - vax, vby - vay, vbz - vaz
        val = p[e + L_VAL]
        if kind == LINK_SPRING_LINE or kind == LINK_DAMPER_LINE:
            lx = p[e + L_L0] + sx
            ly = p[e + L_L0 + 1] + sy
            lz = p[e + L_L0 + 2] + sz
            ln = np.sqrt(lx * lx + ly * ly + lz * lz)
            if not ln.real > 0.0:
                continue
            ux, uy, uz = lx / ln, ly / ln, lz / ln
            if kind == LINK_SPRING_LINE:
                f = -val * (ln - p[e + L_LEN0]) + p[e + L_PRE]
            else:
                f = -val * (wx * ux + wy * uy + wz * uz)
            fbx, fby, fbz = f * ux, f * uy, f * uz
        else:
            axis = int(p[e + L_AXIS])
            if axis == 0:
                s, v = sx, wx
            elif axis == 1:
                s, v = sy, wy
            else:
                s, v = sz, wz
            f = _axis_force(kind, p, e, s, v)
            fbx = fby = fbz = z0
            if axis == 0:
                fbx = f
            elif axis == 1:
                fby = f
            else:
                fbz = f
        if ib >= 0:
            _apply(KIN, FM, ib, rbx, rby, rbz, fbx, fby, fbz)
        if ia >= 0:
            _apply(KIN, FM, ia, rax, ray, raz, -fbx, -fby, -fbz)


@njit(**_OPTS)
def vehicle_field(x, V, p, out, FM):
    """dx/dt of the packed vehicle into out; FM is (n_bodies, NFM) scratch of x's number type:
    columns 0-6 the forces, moments and spin torque on each body, 7-16 its coordinates and rates,
    17-18 a wheelset's wheel loads (left, right; 0 for a wheel without contact)."""
    nb = int(p[H_NB])
    ob = int(p[H_OB])
    KIN = FM[:, 7:FM_LOAD]
    for i in range(nb):
        for j in range(7):
            FM[i, j] = 0.0 * x[0]
        FM[i, FM_LOAD] = FM[i, FM_LOAD + 1] = 0.0 * x[0]
    _kinematics(x, p, KIN)
    _links(x, p, FM, KIN)
    _contacts(x, V, p, FM)
    kappa = p[H_KAPPA]
    cant = p[H_CANT]
    g = p[H_G]
    sc = np.sin(cant)
    cc = np.cos(cant)
    for i in range(nb):
        bo = ob + BW * i
        m = p[bo + B_M]
        fy = FM[i, 1] - m * g * sc + m * V * V * kappa * cc
        fz = FM[i, 2] - m * g * cc - m * V * V * kappa * sc
        mx = FM[i, 3]
        mz = FM[i, 5]
        if int(p[bo + B_KIND]) == BODY_WHEELSET:
            omega = V / p[bo + B_R0] + _get(x, p, bo, B_BETA) if p[bo + B_R0] > 0.0 else 0.0 * x[0]
            yaw_rate = V * kappa * cc
            mx = mx + p[bo + B_GR] * omega * (_get(x, p, bo, B_VEL + 4) - yaw_rate) + p[bo + B_GC] * omega * yaw_rate
            mz = mz + p[bo + B_GY] * omega * _get(x, p, bo, B_VEL + 2)
            ib = int(p[bo + B_BETA])
            if ib >= 0:
                out[ib] = FM[i, 6] / p[bo + B_IY]
        acc0 = fy / m
        acc1 = fz / m
        acc2 = mx / p[bo + B_IX]
        acc3 = FM[i, 4] / p[bo + B_IP]
        acc4 = mz / p[bo + B_IZ]
        for j in range(5):
            ip = int(p[bo + B_POS + j])
            if ip < 0:
                continue
            iv = int(p[bo + B_VEL + j])
            out[ip] = x[iv]
            if j == 0:
                out[iv] = acc0
            elif j == 1:
                out[iv] = acc1
            elif j == 2:
                out[iv] = acc2
            elif j == 3:
                out[iv] = acc3
            else:
                out[iv] = acc4


@njit(RHS_SIG, **_OPTS)
def vehicle_rhs(x, V, p, out):
    FM = np.empty((int(p[H_NB]), NFM))
    vehicle_field(x, V, p, out, FM)


#: complex step: Im f(x + i h e_j) / h is df/dx_j to rounding for any h far below the scales
CSTEP = 1e-30


@njit(**_OPTS)
def _point_map(r, G):
    """G (3 x 5): d(point displacement)/d(y, z, phi, chi, psi) of body point r (theta x r)."""
    for i in range(3):
        for j in range(5):
            G[i, j] = 0.0
    G[1, 0] = 1.0
    G[2, 1] = 1.0
    G[1, 2] = -r[2]
    G[2, 2] = r[1]
    G[0, 3] = r[2]
    G[2, 3] = -r[0]
    G[0, 4] = -r[1]
    G[1, 4] = r[0]


@njit(**_OPTS)
def _moment_column(r, th, g, out3, sign):
    """out3 += sign * r x (g - theta x g): the moment of a force derivative g (body frame)."""
    hx = g[0] - (th[1] * g[2] - th[2] * g[1])
    hy = g[1] - (th[2] * g[0] - th[0] * g[2])
    hz = g[2] - (th[0] * g[1] - th[1] * g[0])
    out3[0] += sign * (r[1] * hz - r[2] * hy)
    out3[1] += sign * (r[2] * hx - r[0] * hz)
    out3[2] += sign * (r[0] * hy - r[1] * hx)


@njit(**_OPTS)
def _link_jacobian(x, p, KIN, D):
    """d(forces, moments)/dx of every link into D (n_bodies, 7, d), analytically: each link's force
    on body b is F(s, w) of the relative displacement s and velocity w of its points, both linear
    in the two bodies' coordinates (matrices G); a body's moment r x (F - theta x F) adds the
    derivative of theta."""
    ob = int(p[H_OB])
    ol = int(p[H_OL])
    G = np.empty((2, 3, 5))
    As = np.empty((3, 3))
    Aw = np.empty((3, 3))
    r = np.empty((2, 3))
    th = np.empty((2, 3))
    g = np.empty(3)
    col = np.empty(3)
    for k in range(int(p[H_NL])):
        e = ol + LW * k
        if _link_inactive(p, e):
            continue
        kind = int(p[e + L_KIND])
        bodies = (int(p[e + L_A]), int(p[e + L_B]))
        for q in range(2):
            for i in range(3):
                r[q, i] = p[e + (L_RA if q == 0 else L_RB) + i]
            _point_map(r[q], G[q])
            bi = bodies[q]
            for i in range(3):
                th[q, i] = KIN[bi, 2 + i] if bi >= 0 else 0.0
        # relative displacement s and velocity w of point b with respect to point a
        sv = np.zeros(3)
        wv = np.zeros(3)
        for q in range(2):
            bi = bodies[q]
            if bi < 0:
                continue
            sg = -1.0 if q == 0 else 1.0
            for i in range(3):
                acc_s = 0.0
                acc_w = 0.0
                for j in range(5):
                    acc_s += G[q, i, j] * KIN[bi, j]
                    acc_w += G[q, i, j] * KIN[bi, 5 + j]
                sv[i] += sg * acc_s
                wv[i] += sg * acc_w
        val = p[e + L_VAL]
        for i in range(3):
            for j in range(3):
                As[i, j] = 0.0
                Aw[i, j] = 0.0
        F = np.zeros(3)
        if kind == LINK_SPRING_LINE or kind == LINK_DAMPER_LINE:
            L = np.empty(3)
            for i in range(3):
                L[i] = p[e + L_L0 + i] + sv[i]
            n = np.sqrt(L[0] * L[0] + L[1] * L[1] + L[2] * L[2])
            if not n > 0.0:
                continue
            u = L / n
            if kind == LINK_SPRING_LINE:
                f = -val * (n - p[e + L_LEN0]) + p[e + L_PRE]
                for i in range(3):
                    for j in range(3):
                        As[i, j] = -val * u[i] * u[j] + f / n * ((1.0 if i == j else 0.0) - u[i] * u[j])
            else:
                wu = wv[0] * u[0] + wv[1] * u[1] + wv[2] * u[2]
                f = -val * wu
                pw = wv - wu * u        # (I - u u^T) w
                for i in range(3):
                    for j in range(3):
                        Aw[i, j] = -val * u[i] * u[j]
                        As[i, j] = -val * (u[i] * pw[j] / n + wu * ((1.0 if i == j else 0.0) - u[i] * u[j]) / n)
            for i in range(3):
                F[i] = f * u[i]
        else:
            axis = int(p[e + L_AXIS])
            s_ = sv[axis]
            v_ = wv[axis]
            F[axis] = _axis_force(kind, p, e, s_, v_)
            if kind == LINK_SPRING:
                As[axis, axis] = -val
            elif kind == LINK_DAMPER:
                Aw[axis, axis] = -val
            elif kind == LINK_DEADBAND:
                if _deadband_contact(s_, v_, p[e + L_X1]):
                    As[axis, axis] = -val
            else:
                av = abs(v_)
                Aw[axis, axis] = -(val + 2.0 * p[e + L_X1] * av + 3.0 * p[e + L_X2] * v_ * v_
                                   + 4.0 * p[e + L_X3] * v_ * v_ * av)
        # the force on b is F, on a -F; the derivative columns of every coordinate of a and b
        for q in range(2):
            bq = bodies[q]
            if bq < 0:
                continue
            sgq = -1.0 if q == 0 else 1.0     # s, w depend on b's coordinates with +, a's with -
            bo = ob + BW * bq
            for j in range(5):
                for vel in range(2):
                    c = int(p[bo + (B_VEL if vel else B_POS) + j])
                    if c < 0:
                        continue
                    A = Aw if vel else As
                    for i in range(3):
                        g[i] = sgq * (A[i, 0] * G[q, 0, j] + A[i, 1] * G[q, 1, j] + A[i, 2] * G[q, 2, j])
                    for t in range(2):
                        bt = bodies[t]
                        if bt < 0:
                            continue
                        sgt = -1.0 if t == 0 else 1.0   # the force on a is -F
                        for i in range(3):
                            D[bt, i, c] += sgt * g[i]
                        for i in range(3):
                            col[i] = 0.0
                        _moment_column(r[t], th[t], g, col, sgt)
                        for i in range(3):
                            D[bt, 3 + i, c] += col[i]
            # the rotation of the body's own frame: d/dtheta_j of r x (-theta x F)
            for j in range(3):
                c = int(p[bo + B_POS + 2 + j])
                if c < 0:
                    continue
                # e_j x F
                ex = np.zeros(3)
                ex[j] = 1.0
                cx = ex[1] * F[2] - ex[2] * F[1]
                cy = ex[2] * F[0] - ex[0] * F[2]
                cz = ex[0] * F[1] - ex[1] * F[0]
                # body q carries sgq F: moment term -r x (e_j x sgq F)
                D[bq, 3, c] += -sgq * (r[q, 1] * cz - r[q, 2] * cy)
                D[bq, 4, c] += -sgq * (r[q, 2] * cx - r[q, 0] * cz)
                D[bq, 5, c] += -sgq * (r[q, 0] * cy - r[q, 1] * cx)


@njit(**_OPTS)
def _load_balance_jacobian(x, V, p, FL, DL, D):
    """Add to D the constrained contacts' part through the links' vertical force (FM column 2) and
    roll moment (3) on their wheelsets: complex steps of both, times the links' rows DL."""
    d = int(p[H_DIM])
    nb = int(p[H_NB])
    oc = int(p[H_OC])
    nc = int(p[H_NC])
    xc = np.empty(d, dtype=np.complex128)
    for i in range(d):
        xc[i] = x[i]
    FMc = np.empty((nb, NFM), dtype=np.complex128)
    vc = V + 0.0j
    for m in range(2):
        for i in range(nb):
            for j in range(7):
                FMc[i, j] = FL[i, j]
        for k in range(nc):
            if int(p[oc + CW * k + C_NORMAL]) == NORMAL_CONSTRAINED:
                FMc[int(p[oc + CW * k + C_BODY]), 2 + m] += CSTEP * 1j
        _contacts(xc, vc, p, FMc)
        for k in range(nc):
            if int(p[oc + CW * k + C_NORMAL]) != NORMAL_CONSTRAINED:
                continue
            bi = int(p[oc + CW * k + C_BODY])
            for j in range(7):
                g = FMc[bi, j].imag / CSTEP - (1.0 if j == 2 + m else 0.0)
                if g != 0.0:
                    for c in range(d):
                        D[bi, j, c] += g * DL[bi, m, c]


#: the wheelset coordinates a contact reads (record slots), perturbed together for all wheelsets
_CONTACT_SLOTS = (B_POS, B_POS + 1, B_POS + 2, B_POS + 4, B_VEL, B_VEL + 1, B_VEL + 2, B_VEL + 4, B_BETA)


@njit(JAC_SIG, **_OPTS)
def vehicle_jac(x, V, p, out):
    """df/dx: the links analytically, the contacts by complex steps (a contact reads only its own
    wheelset's coordinates, so one step perturbs the same coordinate of every wheelset at once:
    nine complex evaluations of the contacts, whatever the number of wheelsets). A constrained
    contact also reads the links' vertical force and roll moment on its wheelset (its loads
    balance them): two more complex evaluations step those, and the chain rule with the links'
    analytic rows gives their part."""
    d = int(p[H_DIM])
    nb = int(p[H_NB])
    ob = int(p[H_OB])
    oc = int(p[H_OC])
    nc = int(p[H_NC])
    constrained = False     # (one contact per wheelset: the description refuses a second)
    for k in range(nc):
        if int(p[oc + CW * k + C_NORMAL]) == NORMAL_CONSTRAINED:
            constrained = True
    KIN = np.empty((nb, 10))
    _kinematics(x, p, KIN)
    D = np.zeros((nb, 7, d))
    _link_jacobian(x, p, KIN, D)
    # what a constrained contact reads: the links' forces at x (real), and their rows of D
    FL = np.zeros((nb, 7))
    DL = np.zeros((nb, 2, d if constrained else 0))
    if constrained:
        _links(x, p, FL, KIN)
        for i in range(nb):
            for c in range(d):
                DL[i, 0, c] = D[i, 2, c]
                DL[i, 1, c] = D[i, 3, c]
    if nc > 0:
        xc = np.empty(d, dtype=np.complex128)
        FMc = np.empty((nb, NFM), dtype=np.complex128)
        vc = V + 0.0j
        for slot in _CONTACT_SLOTS:
            for i in range(d):
                xc[i] = x[i]
            any_ = False
            for k in range(nc):
                w = ob + BW * int(p[oc + CW * k + C_BODY])
                c = int(p[w + slot])
                if c >= 0:
                    xc[c] = x[c] + CSTEP * 1j
                    any_ = True
            if not any_:
                continue
            for i in range(nb):
                for j in range(7):
                    FMc[i, j] = FL[i, j]
            _contacts(xc, vc, p, FMc)
            for k in range(nc):
                bi = int(p[oc + CW * k + C_BODY])
                c = int(p[ob + BW * bi + slot])
                if c >= 0:
                    for j in range(7):
                        D[bi, j, c] += FMc[bi, j].imag / CSTEP
        if constrained:
            _load_balance_jacobian(x, V, p, FL, DL, D)
    for i in range(d):
        for j in range(d):
            out[i, j] = 0.0
    for i in range(nb):
        bo = ob + BW * i
        inert = (p[bo + B_M], p[bo + B_M], p[bo + B_IX], p[bo + B_IP], p[bo + B_IZ])
        for j in range(5):
            ip = int(p[bo + B_POS + j])
            if ip < 0:
                continue
            iv = int(p[bo + B_VEL + j])
            out[ip, iv] = 1.0
            comp = j + 1
            for c in range(d):
                out[iv, c] = D[i, comp, c] / inert[j]
        if int(p[bo + B_KIND]) == BODY_WHEELSET and p[bo + B_R0] > 0.0:
            ib = int(p[bo + B_BETA])
            beta = x[ib] if ib >= 0 else 0.0
            omega = V / p[bo + B_R0] + beta
            yaw_rate = V * p[H_KAPPA] * np.cos(p[H_CANT])
            ivr = int(p[bo + B_VEL + 2])
            ivy = int(p[bo + B_VEL + 4])
            psid = x[ivy] if ivy >= 0 else 0.0
            phid = x[ivr] if ivr >= 0 else 0.0
            if ivr >= 0:
                if ivy >= 0:
                    out[ivr, ivy] += p[bo + B_GR] * omega / p[bo + B_IX]
                if ib >= 0:
                    out[ivr, ib] += (p[bo + B_GR] * (psid - yaw_rate) + p[bo + B_GC] * yaw_rate) / p[bo + B_IX]
            if ivy >= 0:
                if ivr >= 0:
                    out[ivy, ivr] += p[bo + B_GY] * omega / p[bo + B_IZ]
                if ib >= 0:
                    out[ivy, ib] += p[bo + B_GY] * phid / p[bo + B_IZ]
            if ib >= 0:
                for c in range(d):
                    out[ib, c] = D[i, 6, c] / p[bo + B_IY]


@njit(JAC_SIG, **_OPTS)
def vehicle_jac_complex_step(x, V, p, out):
    """df/dx by complex steps on every state (the reference the analytic Jacobian is tested against)."""
    d = int(p[H_DIM])
    xc = np.empty(d, dtype=np.complex128)
    for i in range(d):
        xc[i] = x[i]
    fc = np.empty(d, dtype=np.complex128)
    FM = np.empty((int(p[H_NB]), NFM), dtype=np.complex128)
    vc = V + 0.0j
    for j in range(d):
        xc[j] = x[j] + CSTEP * 1j
        vehicle_field(xc, vc, p, fc, FM)
        for i in range(d):
            out[i, j] = fc[i].imag / CSTEP
        xc[j] = x[j]


@njit(DFDV_SIG, **_OPTS)
def vehicle_dfdV(x, V, p, out):
    d = int(p[H_DIM])
    xc = np.empty(d, dtype=np.complex128)
    for i in range(d):
        xc[i] = x[i]
    fc = np.empty(d, dtype=np.complex128)
    FM = np.empty((int(p[H_NB]), NFM), dtype=np.complex128)
    vehicle_field(xc, V + CSTEP * 1j, p, fc, FM)
    for i in range(d):
        out[i] = fc[i].imag / CSTEP


@njit(SWITCH_SIG, **_OPTS)
def vehicle_switch_values(x, p, out):
    os_ = int(p[H_OS])
    for k in range(int(p[H_NS])):
        out[k] = x[int(p[os_ + SW * k])] - p[os_ + SW * k + 1]


__all__ = ["vehicle_rhs", "vehicle_jac", "vehicle_jac_complex_step", "vehicle_dfdV", "vehicle_switch_values", "vehicle_field", "CSTEP"]
