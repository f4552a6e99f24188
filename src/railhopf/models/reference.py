"""Reference systems with known solutions, for verifying the engines on something independent.

* ``hopf-normal-form``: the generalised Hopf (Bautin) normal form
  z' = (mu + i w) z + (c1 + i d1) z|z|^2 + c2 z|z|^4, i.e. r' = r (mu + c1 r^2 + c2 r^4),
  theta' = w + d1 r^2, with mu played by V: cycles, their periods, Floquet exponents and the
  fold of cycles are known in closed form (Kuznetsov, *Elements of Applied Bifurcation Theory*,
  Sect. 8.3).
* ``van-der-pol``: x'' - eps (1 - x^2) x' + x = 0 with eps played by V (lockstep tests against
  scipy's DOP853).
* ``linear``: x' = A x with the 4 x 4 matrix A in row-major order in p (x(t) = expm(A t) x0).
* ``cycle-pitchfork``: a Z2-symmetric (S = -I) oscillator whose symmetric cycle loses its
  symmetry in a pitchfork of cycles at mu = 0 (multipliers known in closed form).
* ``cycle-period-doubling``: a cycle whose transverse plane turns by half a revolution per
  period (a Moebius band): a multiplier -exp(mu T) crosses -1 at mu = 0, the doubled cycle is
  known in closed form.
* ``cycle-torus``: a cycle with a transverse Hopf normal form: the complex pair
  exp((mu +- i beta) T) crosses the unit circle at mu = 0 (Neimark-Sacker).
* ``rossler``: the Roessler system, c played by V: a period doubling that is not built in
  (c ~ 2.83 for a = b = 0.2), checked against brute-force simulation.

V plays each system's parameter (mu, eps, c). None of them needs V > 0.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .interface import Kernels, Model, Parameter, State
from .kernels import DFDV_SIG, JAC_SIG, KERNEL_OPTIONS, RHS_SIG

# --- Hopf normal form -----------------------------------------------------------------------
H_OMEGA, H_C1, H_C2, H_D1 = 0, 1, 2, 3


@njit(RHS_SIG, **KERNEL_OPTIONS)
def hopf_rhs(x, mu, p, out):
    r2 = x[0] * x[0] + x[1] * x[1]
    g = mu + p[H_C1] * r2 + p[H_C2] * r2 * r2
    w = p[H_OMEGA] + p[H_D1] * r2
    out[0] = g * x[0] - w * x[1]
    out[1] = w * x[0] + g * x[1]


@njit(JAC_SIG, **KERNEL_OPTIONS)
def hopf_jac(x, mu, p, out):
    r2 = x[0] * x[0] + x[1] * x[1]
    g = mu + p[H_C1] * r2 + p[H_C2] * r2 * r2
    w = p[H_OMEGA] + p[H_D1] * r2
    dg = p[H_C1] + 2.0 * p[H_C2] * r2  # dg/d(r2)
    dw = p[H_D1]
    out[0, 0] = g + 2.0 * x[0] * (dg * x[0] - dw * x[1])
    out[0, 1] = -w + 2.0 * x[1] * (dg * x[0] - dw * x[1])
    out[1, 0] = w + 2.0 * x[0] * (dw * x[0] + dg * x[1])
    out[1, 1] = g + 2.0 * x[1] * (dw * x[0] + dg * x[1])


@njit(DFDV_SIG, **KERNEL_OPTIONS)
def hopf_dfdmu(x, mu, p, out):
    out[0] = x[0]
    out[1] = x[1]


def _pack_hopf(params) -> np.ndarray:
    p = np.zeros(4)
    p[H_OMEGA], p[H_C1], p[H_C2], p[H_D1] = params.omega, params.c1, params.c2, params.d1
    return p


HOPF_NORMAL_FORM = Model(
    name="hopf-normal-form",
    description="Generalised Hopf (Bautin) normal form r' = r (mu + c1 r^2 + c2 r^4), theta' = omega + d1 r^2; V plays mu",
    states=(State("x1", "-", "position", "real part of z", scale=1.0), State("x2", "-", "position", "imaginary part of z", scale=1.0)),
    parameters=(
        Parameter("omega", "rad/s", "real", "angular frequency at r = 0", 1.0),
        Parameter("c1", "-", "real", "first Lyapunov coefficient (cubic term)", 2.0),
        Parameter("c2", "-", "real", "quintic term", -1.0),
        Parameter("d1", "rad/s", "real", "frequency shift with r^2", 0.0),
    ),
    kernels=Kernels(hopf_rhs, hopf_jac, hopf_dfdmu),
    pack=_pack_hopf,
    lateral="x1",
    phase="x2",
    speed_positive=False,
    zero_equilibrium=True,
    symmetry=(-1.0, -1.0),
    scales=lambda params: (np.ones(2), 2 * math.pi / max(abs(params.omega), 1e-12)),
    presets={"default": "[params]\n"},
    default_preset="default",
)


# --- van der Pol ----------------------------------------------------------------------------
@njit(RHS_SIG, **KERNEL_OPTIONS)
def vdp_rhs(x, eps, p, out):
    out[0] = x[1]
    out[1] = eps * (1.0 - x[0] * x[0]) * x[1] - x[0]


@njit(JAC_SIG, **KERNEL_OPTIONS)
def vdp_jac(x, eps, p, out):
    out[0, 0] = 0.0
    out[0, 1] = 1.0
    out[1, 0] = -2.0 * eps * x[0] * x[1] - 1.0
    out[1, 1] = eps * (1.0 - x[0] * x[0])


@njit(DFDV_SIG, **KERNEL_OPTIONS)
def vdp_dfdeps(x, eps, p, out):
    out[0] = 0.0
    out[1] = (1.0 - x[0] * x[0]) * x[1]


VAN_DER_POL = Model(
    name="van-der-pol",
    description="van der Pol oscillator x'' - eps (1 - x^2) x' + x = 0; V plays eps",
    states=(State("x", "-", "position"), State("xd", "-", "velocity")),
    parameters=(),
    kernels=Kernels(vdp_rhs, vdp_jac, vdp_dfdeps),
    pack=lambda params: np.zeros(1),
    speed_positive=False,
    zero_equilibrium=True,
    symmetry=(-1.0, -1.0),
    scales=lambda params: (np.ones(2), 2 * math.pi),
    presets={"default": "[params]\n"},
    default_preset="default",
)


# --- linear x' = A x --------------------------------------------------------------------------
@njit(RHS_SIG, **KERNEL_OPTIONS)
def linear_rhs(x, V, p, out):
    for i in range(4):
        s = 0.0
        for j in range(4):
            s += p[4 * i + j] * x[j]
        out[i] = s


@njit(JAC_SIG, **KERNEL_OPTIONS)
def linear_jac(x, V, p, out):
    for i in range(4):
        for j in range(4):
            out[i, j] = p[4 * i + j]


@njit(DFDV_SIG, **KERNEL_OPTIONS)
def linear_dfdV(x, V, p, out):
    for i in range(4):
        out[i] = 0.0


_A_NAMES = tuple(f"A{i}{j}" for i in range(4) for j in range(4))

LINEAR = Model(
    name="linear",
    description="Linear system x' = A x (4 states), A row-major in the parameters A00..A33; V unused",
    states=tuple(State(f"x{i}", "-", "other") for i in range(4)),
    parameters=tuple(Parameter(n, "1/s", "real", f"entry {n[1]},{n[2]} of A", 0.0) for n in _A_NAMES),
    kernels=Kernels(linear_rhs, linear_jac, linear_dfdV),
    pack=lambda params: np.array([getattr(params, n) for n in _A_NAMES]),
    param_index={n: k for k, n in enumerate(_A_NAMES)},
    speed_positive=False,
    zero_equilibrium=True,
    presets={"default": "[params]\n"},
    default_preset="default",
)

# --- symmetric cycle with a pitchfork of cycles ------------------------------------------------
# x = (x1, x2, u):  x1' = g x1 + w x2 + k u,  x2' = -w x1 + g x2,  u' = u (mu - u^2),
# g = 1 - x1^2 - x2^2 - b u^2,  w = omega + d u^2.  Every term is odd in x: f(-x) = -f(x).
# u = 0: the symmetric cycle r = 1, period 2 pi / omega, x(t + T/2) = -x(t); multipliers
# exp(-2 T) (radial) and exp(mu T) (u, exact: u decouples at first order), so a pitchfork of
# cycles at mu = 0. For mu > 0 the asymmetric cycles have u = +-sqrt(mu) exactly and the
# multiplier exp(-2 mu T) of the u direction; with k = 0 also r^2 = 1 - b mu and
# T = 2 pi / (omega + d mu) (with k = 0 the reflection u -> -u alone is a symmetry too).
# All three cycle models turn clockwise, so that on the cycle x2 = x1' / omega and the Poincare
# section x2 = 0 crossed downwards is at the maximum of x1 (the wheelset's y and yd).
PF_OMEGA, PF_B, PF_D, PF_K = 0, 1, 2, 3


@njit(RHS_SIG, **KERNEL_OPTIONS)
def pitchfork_rhs(x, mu, p, out):
    x1, x2, u = x[0], x[1], x[2]
    g = 1.0 - x1 * x1 - x2 * x2 - p[PF_B] * u * u
    w = p[PF_OMEGA] + p[PF_D] * u * u
    out[0] = g * x1 + w * x2 + p[PF_K] * u
    out[1] = -w * x1 + g * x2
    out[2] = u * (mu - u * u)


@njit(JAC_SIG, **KERNEL_OPTIONS)
def pitchfork_jac(x, mu, p, out):
    x1, x2, u = x[0], x[1], x[2]
    b, d = p[PF_B], p[PF_D]
    g = 1.0 - x1 * x1 - x2 * x2 - b * u * u
    w = p[PF_OMEGA] + d * u * u
    out[0, 0] = g - 2.0 * x1 * x1
    out[0, 1] = -2.0 * x1 * x2 + w
    out[0, 2] = -2.0 * b * u * x1 + 2.0 * d * u * x2 + p[PF_K]
    out[1, 0] = -w - 2.0 * x1 * x2
    out[1, 1] = g - 2.0 * x2 * x2
    out[1, 2] = -2.0 * d * u * x1 - 2.0 * b * u * x2
    out[2, 0] = 0.0
    out[2, 1] = 0.0
    out[2, 2] = mu - 3.0 * u * u


@njit(DFDV_SIG, **KERNEL_OPTIONS)
def pitchfork_dfdmu(x, mu, p, out):
    out[0] = 0.0
    out[1] = 0.0
    out[2] = x[2]


CYCLE_PITCHFORK = Model(
    name="cycle-pitchfork",
    description="Z2-symmetric oscillator (f(-x) = -f(x)): its symmetric cycle has a pitchfork of cycles at mu = 0; "
                "V plays mu",
    states=(State("x1", "-", "position"), State("x2", "-", "velocity"), State("u", "-", "other")),
    parameters=(
        Parameter("omega", "rad/s", "real", "angular frequency of the symmetric cycle", 1.0),
        Parameter("b", "-", "real", "radius change with u^2", 0.5),
        Parameter("d", "rad/s", "real", "frequency change with u^2", 0.5),
        Parameter("k", "1/s", "real", "coupling of u into x1' (0: u -> -u is a symmetry too)", 0.5),
    ),
    kernels=Kernels(pitchfork_rhs, pitchfork_jac, pitchfork_dfdmu),
    pack=lambda params: np.array([params.omega, params.b, params.d, params.k], float),
    param_index={"omega": PF_OMEGA, "b": PF_B, "d": PF_D, "k": PF_K},
    lateral="x1",
    phase="x2",
    speed_positive=False,
    zero_equilibrium=True,
    symmetry=(-1.0, -1.0, -1.0),
    scales=lambda params: (np.ones(3), 2 * math.pi / max(abs(params.omega), 1e-12)),
    presets={"default": "[params]\n"},
    default_preset="default",
)


# --- period doubling: a Moebius band around the cycle -------------------------------------------
# x = (x1, x2, z) = ((1 + a) cos th, (1 + a) sin th, b), th' = -omega, and the transverse vector
# (a, b) = R(th / 2) (p, q) with p' = mu p - p^3, q' = -q. Since the (p, q) field is odd, f is
# single-valued (th -> th + 2 pi flips (p, q)). The cycle a = b = 0 (period T = 2 pi / omega) has
# the multipliers -exp(mu T) and -exp(-T) (R(pi) = -I): a period doubling at mu = 0. For mu > 0
# the doubled cycle p = sqrt(mu), q = 0 has period 2 T, starts (th = 0) at x = (1 + sqrt(mu), 0, 0)
# and has the multipliers exp(-4 mu T) and exp(-2 T). The half angle enters only through
# cos^2, sin^2 and sin cos of th / 2, i.e. through cos th = x1 / r and sin th = x2 / r: the field
# is smooth except on the axis r = 0 (where it is not defined; no cycle comes near it).
@njit(**KERNEL_OPTIONS)
def _mobius_field(x1, x2, z, mu, om):
    r = np.sqrt(x1 * x1 + x2 * x2)
    c1 = x1 / r
    s1 = x2 / r
    a = r - 1.0
    b = z
    p11 = 0.5 * ((mu - 1.0) + (mu + 1.0) * c1)
    p12 = 0.5 * (mu + 1.0) * s1
    p22 = 0.5 * ((mu - 1.0) - (mu + 1.0) * c1)
    m1 = 0.5 * ((1.0 + c1) * a + s1 * b)        # p (cos, sin)(th/2), p = cos(th/2) a + sin(th/2) b
    m2 = 0.5 * (s1 * a + (1.0 - c1) * b)
    pp = 0.5 * ((1.0 + c1) * a * a + 2.0 * s1 * a * b + (1.0 - c1) * b * b)  # p^2
    # (a, b)' = (th' / 2) J (a, b) + R(th / 2) (p', q'), J the rotation by +90 degrees
    da = p11 * a + p12 * b + 0.5 * om * b - pp * m1
    db = p12 * a + p22 * b - 0.5 * om * a - pp * m2
    return da * c1 + om * x2, da * s1 - om * x1, db


@njit(RHS_SIG, **KERNEL_OPTIONS)
def mobius_rhs(x, mu, p, out):
    f0, f1, f2 = _mobius_field(x[0], x[1], x[2], mu, p[0])
    out[0] = f0
    out[1] = f1
    out[2] = f2


# complex-step derivatives: exact to rounding (no subtraction), and the field is analytic
_CSTEP = 1e-30


@njit(JAC_SIG, **KERNEL_OPTIONS)
def mobius_jac(x, mu, p, out):
    if x[0] == 0.0 and x[1] == 0.0:  # the axis, where the field is not defined (no complex 0 / 0)
        out[:, :] = np.nan
        return
    for j in range(3):
        y0 = complex(x[0], _CSTEP if j == 0 else 0.0)
        y1 = complex(x[1], _CSTEP if j == 1 else 0.0)
        y2 = complex(x[2], _CSTEP if j == 2 else 0.0)
        f0, f1, f2 = _mobius_field(y0, y1, y2, complex(mu, 0.0), p[0])
        out[0, j] = f0.imag / _CSTEP
        out[1, j] = f1.imag / _CSTEP
        out[2, j] = f2.imag / _CSTEP


@njit(DFDV_SIG, **KERNEL_OPTIONS)
def mobius_dfdmu(x, mu, p, out):
    if x[0] == 0.0 and x[1] == 0.0:
        out[:] = np.nan
        return
    f0, f1, f2 = _mobius_field(complex(x[0], 0.0), complex(x[1], 0.0), complex(x[2], 0.0), complex(mu, _CSTEP),
                               p[0])
    out[0] = f0.imag / _CSTEP
    out[1] = f1.imag / _CSTEP
    out[2] = f2.imag / _CSTEP


CYCLE_PERIOD_DOUBLING = Model(
    name="cycle-period-doubling",
    description="Cycle on a Moebius band: a Floquet multiplier -exp(mu T) crosses -1 at mu = 0 (period doubling); "
                "V plays mu",
    states=(State("x1", "-", "position"), State("x2", "-", "velocity"), State("z", "-", "other")),
    parameters=(Parameter("omega", "rad/s", "positive", "angular frequency of the cycle", 1.0),),
    kernels=Kernels(mobius_rhs, mobius_jac, mobius_dfdmu),
    pack=lambda params: np.array([params.omega], float),
    param_index={"omega": 0},
    lateral="x1",
    phase="x2",
    speed_positive=False,
    scales=lambda params: (np.ones(3), 2 * math.pi / params.omega),
    presets={"default": "[params]\n"},
    default_preset="default",
)


# --- Neimark-Sacker: a transverse Hopf normal form ------------------------------------------
# x = (x1, x2, z), rho = (x1^2 + x2^2 - 1) / 2:  (x1, x2)' = F (x1, x2) - omega J (x1, x2),
# F = mu rho - beta z - rho (rho^2 + z^2),  z' = beta rho + mu z - z (rho^2 + z^2).
# th' = -omega exactly and rho' = (1 + 2 rho) F, so on the cycle rho = z = 0 (r = 1, T = 2 pi / omega)
# the transverse linearisation is [[mu, -beta], [beta, mu]]: multipliers exp((mu +- i beta) T),
# on the unit circle at mu = 0 with argument beta T (torus frequency beta / (2 pi) for beta T < pi).
NS_OMEGA, NS_BETA = 0, 1


@njit(RHS_SIG, **KERNEL_OPTIONS)
def torus_rhs(x, mu, p, out):
    om, be = p[NS_OMEGA], p[NS_BETA]
    x1, x2, z = x[0], x[1], x[2]
    rho = 0.5 * (x1 * x1 + x2 * x2 - 1.0)
    q = rho * rho + z * z
    F = mu * rho - be * z - rho * q
    out[0] = F * x1 + om * x2
    out[1] = F * x2 - om * x1
    out[2] = be * rho + mu * z - z * q


@njit(JAC_SIG, **KERNEL_OPTIONS)
def torus_jac(x, mu, p, out):
    om, be = p[NS_OMEGA], p[NS_BETA]
    x1, x2, z = x[0], x[1], x[2]
    rho = 0.5 * (x1 * x1 + x2 * x2 - 1.0)
    q = rho * rho + z * z
    F = mu * rho - be * z - rho * q
    F_rho = mu - q - 2.0 * rho * rho
    F_z = -be - 2.0 * rho * z
    G_rho = be - 2.0 * z * rho        # G = z'
    G_z = mu - q - 2.0 * z * z
    # d rho / d x1 = x1, d rho / d x2 = x2
    out[0, 0] = F + x1 * F_rho * x1
    out[0, 1] = x1 * F_rho * x2 + om
    out[0, 2] = x1 * F_z
    out[1, 0] = x2 * F_rho * x1 - om
    out[1, 1] = F + x2 * F_rho * x2
    out[1, 2] = x2 * F_z
    out[2, 0] = G_rho * x1
    out[2, 1] = G_rho * x2
    out[2, 2] = G_z


@njit(DFDV_SIG, **KERNEL_OPTIONS)
def torus_dfdmu(x, mu, p, out):
    rho = 0.5 * (x[0] * x[0] + x[1] * x[1] - 1.0)
    out[0] = rho * x[0]
    out[1] = rho * x[1]
    out[2] = x[2]


CYCLE_TORUS = Model(
    name="cycle-torus",
    description="Cycle with a transverse Hopf normal form: multipliers exp((mu +- i beta) T) cross the unit circle at "
                "mu = 0 (Neimark-Sacker); V plays mu",
    states=(State("x1", "-", "position"), State("x2", "-", "velocity"), State("z", "-", "other")),
    parameters=(
        Parameter("omega", "rad/s", "positive", "angular frequency of the cycle", 1.0),
        Parameter("beta", "rad/s", "real", "transverse rotation rate (torus frequency beta / (2 pi))", 0.3),
    ),
    kernels=Kernels(torus_rhs, torus_jac, torus_dfdmu),
    pack=lambda params: np.array([params.omega, params.beta], float),
    param_index={"omega": NS_OMEGA, "beta": NS_BETA},
    lateral="x1",
    phase="x2",
    speed_positive=False,
    scales=lambda params: (np.ones(3), 2 * math.pi / params.omega),
    presets={"default": "[params]\n"},
    default_preset="default",
)


# --- Roessler ----------------------------------------------------------------------------------
# x' = -y - z, y' = x + a y, z' = b + z (x - c), with c played by V (a = b = 0.2: the period-1
# cycle period-doubles at c ~ 2.83, the start of the cascade to chaos). Nothing is known in closed
# form: the tests compare with brute-force simulation. The lateral channel is y and the phase
# state x (x ~ y' near the section x = 0, y > 0).
@njit(RHS_SIG, **KERNEL_OPTIONS)
def rossler_rhs(x, c, p, out):
    out[0] = -x[1] - x[2]
    out[1] = x[0] + p[0] * x[1]
    out[2] = p[1] + x[2] * (x[0] - c)


@njit(JAC_SIG, **KERNEL_OPTIONS)
def rossler_jac(x, c, p, out):
    out[0, 0] = 0.0
    out[0, 1] = -1.0
    out[0, 2] = -1.0
    out[1, 0] = 1.0
    out[1, 1] = p[0]
    out[1, 2] = 0.0
    out[2, 0] = x[2]
    out[2, 1] = 0.0
    out[2, 2] = x[0] - c


@njit(DFDV_SIG, **KERNEL_OPTIONS)
def rossler_dfdc(x, c, p, out):
    out[0] = 0.0
    out[1] = 0.0
    out[2] = -x[2]


ROSSLER = Model(
    name="rossler",
    description="Roessler system x' = -y - z, y' = x + a y, z' = b + z (x - c); V plays c (period doubling at "
                "c ~ 2.83 for a = b = 0.2)",
    states=(State("x", "-", "velocity"), State("y", "-", "position"), State("z", "-", "other")),
    parameters=(Parameter("a", "-", "real", "coefficient a", 0.2), Parameter("b", "-", "real", "coefficient b", 0.2)),
    kernels=Kernels(rossler_rhs, rossler_jac, rossler_dfdc),
    pack=lambda params: np.array([params.a, params.b], float),
    param_index={"a": 0, "b": 1},
    lateral="y",
    phase="x",
    speed_positive=False,
    scales=lambda params: (np.full(3, 3.0), 6.0),
    presets={"default": "[params]\n"},
    default_preset="default",
)

__all__ = ["HOPF_NORMAL_FORM", "VAN_DER_POL", "LINEAR", "CYCLE_PITCHFORK", "CYCLE_PERIOD_DOUBLING", "CYCLE_TORUS", "ROSSLER", "hopf_rhs", "hopf_jac", "hopf_dfdmu", "vdp_rhs", "vdp_jac",
           "vdp_dfdeps", "linear_rhs", "linear_jac", "linear_dfdV"]
