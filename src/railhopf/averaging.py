"""Analytical limit cycles by Bogoliubov–Mitropolsky (first-order) averaging — the survey's eqs 10–17.

Near the linear critical speed Vc the wheelset is written (survey eq 10)

    X' = A0 X + F1(X, mu),   A0 = A(Vc),   F1 = mu B X + N(X),   mu = V - Vc,   B = dA/dV (Vc),

where N(X) = (0, -F_T(y)/m_w, 0, -2b [F_d(b psid) - C1 b psid]/I_wz) holds the flange dead zone and
the damper's higher-order terms (the linear damper slope C1 is already in A). Only rows 2 and 4
(ydd, psidd) are non-zero: these are the survey's f2, f4.

Convention (docs/averaging.md): A0 xi = i w xi, eta^T A0 = i w eta^T (eta an eigenvector of A0^T
for the *same* eigenvalue, no complex conjugation), normalised by the bilinear product
eta^T xi = 1 (hence eta^T conj(xi) = 0). With xi = alpha + i beta, eta = p + i q the first
approximation is X = a xi e^{i phi} + c.c. = 2a (alpha cos phi - beta sin phi) (eq 11) and

    a' + i a (phi' - w) = <eta^T F1(X) e^{-i phi}>_phi ,   <.>_phi = (1/2pi) int_0^{2pi} . dphi,

whose real and imaginary parts are the survey's H1 and a G1 (eq 13). The default normalisation of
xi makes its y component real and equal to 1/2, so ``a`` *is* the amplitude of y (in metres).

Each nonlinearity depends on one coordinate, s = 2a|xi_k| cos(phi + gamma_k), so its projection is
a describing function: <g(s) e^{-i phi}> = a xi_k N_g(2a|xi_k|), N_g(A) = (1/(pi A)) int g(A cos t)
cos t dt. That gives the closed form

    a' + i a (phi' - w) = a Lambda(a, mu),
    Lambda = (lambda0 - i w) + mu lambda'(Vc) + D_y N_T(2a|xi_y|) + D_d b N_G(2ab|xi_psid|),

with D_y = -eta_2 xi_1 / m_w = d lambda / d k_y (an extra lateral stiffness k_y), D_d = -2b eta_4
xi_4 / I_wz = d lambda / d C1, N_T the dead-zone describing function and N_G that of
C2 v|v| + C3 v^3 + C4 v^3|v|. So H1 = a Re Lambda, G1 = Im Lambda. The integral split of the
survey's eq 15 (three sub-domains with S = delta / (2a sqrt(alpha1^2 + beta1^2))) is what produces
the arcsin terms of N_T; :func:`first_harmonic` does the same integral by adaptive quadrature with
the same breakpoints (|y| = delta and psid = 0) and the tests check the two agree to 1e-10.

References: the survey (2012), eqs 10–17 and Fig. 4; N. N. Bogoliubov and Y. A. Mitropolsky,
*Asymptotic Methods in the Theory of Non-linear Oscillations* (1961); A. Gelb and W. E. Vander
Velde, *Multiple-input describing functions* (1968) for the dead-zone describing function;
Yu. A. Kuznetsov, *Elements of Applied Bifurcation Theory* (2004), Sect. 3.5 for the projection.

Limitations: first order in the distance to Vc and in the nonlinearity; the other two modes of A0
are not corrected (no centre-manifold correction), so the prediction degrades as |V - Vc| grows and
once the flange is hit hard (Kr >> Ky makes the flange force strongly non-harmonic). See the
speed-by-speed error table in docs/validation.md (Averaging).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import integrate, optimize  # quadrature of the first harmonics; root finding

from .errors import ParameterError
from .linear import critical_speed, linear_matrix
from .models.params import model_of
from .models.registry import require
from .models.wheelset import MODEL as _WHEELSET
from .models.wheelset import WheelsetParams, pack
from .models.wheelset import kernels as K
from .results import Provenance, Status, to_jsonable
from .units import ms_to_kmh

EXPANSIONS = ("tangent", "frozen")
METHODS = ("closed_form", "quadrature")
NORMALISATIONS = ("y", "unit")
HOPF_TYPES = ("subcritical", "supercritical", "degenerate")


# ---------------------------------------------------------------------------------------------
# first harmonics (describing functions) of the nonlinearities
# ---------------------------------------------------------------------------------------------
def dead_zone_df(amplitude, kr: float, delta: float):
    """Describing function N_T(A) of the flange dead zone F_T [N/m] for y = A cos t.

    N_T(A) = Kr [1 - (2/pi)(asin(delta/A) + (delta/A) sqrt(1 - delta^2/A^2))] for A > delta, else 0.
    ``amplitude`` [m] (scalar or array, >= 0). It is the first Fourier coefficient of F_T(A cos t)
    divided by A; the three sub-domains of the survey's eq 15 are the contact arcs and the free arc.
    """
    A = np.asarray(amplitude, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(A > delta, delta / np.where(A > 0, A, 1.0), 1.0)
        n = kr * (1.0 - (2.0 / math.pi) * (np.arcsin(r) + r * np.sqrt(np.maximum(1.0 - r * r, 0.0))))
    out = np.where(A > delta, n, 0.0)
    return float(out) if out.ndim == 0 else out


#: first-harmonic coefficients: for x = A cos t, (1/(pi A)) int g(x) cos t dt = K_n A^(n-1)
DF_VABSV = 8.0 / (3.0 * math.pi)      # g = x|x|
DF_V3 = 3.0 / 4.0                     # g = x^3
DF_V3ABSV = 32.0 / (15.0 * math.pi)   # g = x^3 |x|


def damper_df(velocity_amplitude, c2: float, c3: float, c4: float):
    """Describing function [N s/m] of C2 v|v| + C3 v^3 + C4 v^3|v| for v = V cos t, V [m/s]."""
    V = np.asarray(velocity_amplitude, dtype=float)
    out = c2 * DF_VABSV * V + c3 * DF_V3 * V**2 + c4 * DF_V3ABSV * V**3
    return float(out) if np.ndim(out) == 0 else out


def first_harmonic(F1, xi, eta, a: float, *, breakpoints=(), epsabs: float = 1e-14, epsrel: float = 1e-13,
                   limit: int = 200) -> complex:
    """<eta^T F1(X(phi)) e^{-i phi}>_phi for X(phi) = 2a Re(xi e^{i phi}) by adaptive quadrature.

    ``F1(X)`` returns the perturbation vector at state X (any system dimension); ``breakpoints``
    are the phases [rad] where F1 has kinks (the quadrature is split there so that each piece is
    smooth and Gauss–Kronrod converges to rounding error). Returns the complex number whose real
    part is H1(a) and whose imaginary part is a G1(a) (the survey's eq 13).
    """
    xi = np.asarray(xi, complex)
    eta = np.asarray(eta, complex)
    alpha, beta = xi.real, xi.imag
    pts = sorted({float(np.mod(b, 2 * math.pi)) for b in breakpoints} | {0.0, 2 * math.pi})
    pts = [t for k, t in enumerate(pts) if k == 0 or t - pts[k - 1] > 1e-15]

    def proj(phi):
        X = 2.0 * a * (alpha * math.cos(phi) - beta * math.sin(phi))
        return complex(np.dot(eta, np.asarray(F1(X), float))) * complex(math.cos(phi), -math.sin(phi))

    re = im = 0.0
    with warnings.catch_warnings():
        # tolerances are at rounding level; quad warns when a part that is exactly 0 (e.g. G1 of
        # van der Pol) cannot meet them, which is not an error of the result
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        for lo, hi in zip(pts[:-1], pts[1:]):
            re += integrate.quad(lambda t: proj(t).real, lo, hi, epsabs=epsabs, epsrel=epsrel, limit=limit)[0]
            im += integrate.quad(lambda t: proj(t).imag, lo, hi, epsabs=epsabs, epsrel=epsrel, limit=limit)[0]
    return complex(re, im) / (2 * math.pi)


def _crossing_phases(c: complex, level: float):
    """Phases phi in [0, 2pi) where Re(2 c e^{i phi}) = level (c = a xi_k)."""
    A = 2.0 * abs(c)
    if A <= abs(level) or A == 0.0:
        return []
    g = math.atan2(c.imag, c.real)
    t = math.acos(level / A)
    return [(t - g) % (2 * math.pi), (-t - g) % (2 * math.pi)]


# ---------------------------------------------------------------------------------------------
# options and the amplitude equations
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AveragingOptions:
    """How the averaged amplitude equations are built and solved.

    expansion: 'tangent' (default, the survey: eigenvectors at Vc, A(V) = A0 + mu B) or 'frozen'
        (eigenvectors and eigenvalue of A(V) at the speed itself, so the linear growth rate is exact
        and only the nonlinearity is averaged).
    method: 'closed_form' (default, describing functions) or 'quadrature' (eq 13 integrated
        adaptively with the breakpoints of eq 15; slower, for cross-checks).
    normalisation: 'y' (default: xi_y = 1/2 real, so a = amplitude of y [m]) or 'unit' (|xi| = 1,
        largest component real). Physical results do not depend on it.
    y_max_m: largest amplitude of y searched for cycles [m] (default 0.1).
    y_min_m: smallest amplitude of y searched [m] (default 1e-7).
    n_scan: number of log-spaced amplitudes scanned for sign changes of H1 (default 600).
    xtol: absolute tolerance of the amplitude roots, relative to y (default 1e-13).
    """

    expansion: str = "tangent"
    method: str = "closed_form"
    normalisation: str = "y"
    y_max_m: float = 0.1
    y_min_m: float = 1e-7
    n_scan: int = 600
    xtol: float = 1e-13

    def __post_init__(self):
        for name, allowed in (("expansion", EXPANSIONS), ("method", METHODS), ("normalisation", NORMALISATIONS)):
            v = getattr(self, name)
            if v not in allowed:
                from .errors import closest

                raise ParameterError(f"{name}={v!r} is not allowed{closest(str(v), allowed)}; allowed: {', '.join(allowed)}")
        if not (self.y_max_m > self.y_min_m > 0 and math.isfinite(self.y_max_m)):
            raise ParameterError(f"y_min_m={self.y_min_m!r}, y_max_m={self.y_max_m!r}: need 0 < y_min_m < y_max_m (finite) [m]")
        if int(self.n_scan) < 10:
            raise ParameterError(f"n_scan={self.n_scan!r} is too small; use at least 10")
        if not self.xtol > 0:
            raise ParameterError(f"xtol={self.xtol!r} must be > 0")


def speed_derivative(params: WheelsetParams, speed: float) -> np.ndarray:
    """B = dA/dV at ``speed`` [m/s] (analytic; A depends on V through 1/V and V terms) [1/m]."""
    V = _WHEELSET.check_speed(speed)
    m, iz, a, r0, lam = params.m_w, params.I_wz, params.a, params.R0, params.conicity
    c = 1.0 + r0 * lam / a
    vv = V * V
    B = np.zeros((4, 4))
    B[1, 1] = 2.0 * params.f11 * c / (vv * m)
    B[1, 3] = 2.0 * params.f12 / (vv * m)
    B[3, 1] = (-params.G * lam / (a * r0) - 2.0 * params.f12 * c / vv) / iz
    B[3, 3] = (2.0 * a * a * params.f33 + 2.0 * params.f22) / (vv * iz)
    return B


def _pick(w, target):
    return int(np.argmin(np.abs(w - target)))


@dataclass(frozen=True, eq=False)  # holds arrays: identity comparison
class AmplitudeEquations:
    """The averaged equations a' = H1(a, V), phi' = w + G1(a, V) about a reference speed.

    Built by :func:`amplitude_equations`. ``reference_speed_ms`` is Vc for the survey's 'tangent'
    expansion and the speed itself for 'frozen'. ``xi``/``eta`` are the right/left eigenvectors
    (eta^T xi = 1), ``lambda0`` the eigenvalue at the reference speed [1/s], ``dlambda_dV`` its
    speed derivative eta^T B xi [1/s per m/s], ``D_y`` = d lambda/d k_y [s/kg] (k_y an extra lateral
    stiffness in the ydd row) and ``D_d`` = d lambda/d C1 [1/kg]: the projections that turn the
    describing functions [N/m], [N s/m] into complex growth rates [1/s].
    """

    params: WheelsetParams
    reference_speed_ms: float
    lambda0: complex
    xi: np.ndarray
    eta: np.ndarray
    B: np.ndarray
    dlambda_dV: complex
    D_y: complex
    D_d: complex
    method: str = "closed_form"

    @property
    def omega_rad_s(self) -> float:
        return float(self.lambda0.imag)

    @property
    def contact_amplitude(self) -> float:
        """a at which max|y| = delta (flange contact begins)."""
        return self.params.delta / (2.0 * abs(self.xi[0]))

    def y_amplitude(self, a):
        return 2.0 * np.asarray(a, float) * abs(self.xi[0])

    def a_from_y(self, y_amp):
        return np.asarray(y_amp, float) / (2.0 * abs(self.xi[0]))

    # -- the perturbation F1 of eq 10, from the model kernel (used by the quadrature) -------
    def F1(self, X, speed: float) -> np.ndarray:
        """F1(X, mu) = mu B X + N(X) with N = f(X; Vref) - A(Vref) X from the model kernel."""
        return self._F1_factory(speed)(np.asarray(X, float))

    def _F1_factory(self, speed: float, with_linear: bool = True):
        p = pack(self.params)
        A0 = linear_matrix(self.params, self.reference_speed_ms)
        mu = float(speed) - self.reference_speed_ms
        M = -A0 + (mu * self.B if with_linear else 0.0)
        vref = self.reference_speed_ms
        out = np.empty(4)

        def f1(X):
            K.wheelset_rhs(X, vref, p, out)
            return out + M @ X

        return f1

    def _breakpoints(self, a: float):
        c1 = a * complex(self.xi[0])
        c4 = a * complex(self.xi[3])
        d = self.params.delta
        return _crossing_phases(c1, d) + _crossing_phases(c1, -d) + _crossing_phases(c4, 0.0)

    def Lambda(self, a, speed: float):
        """Complex rate Lambda(a) with a' = a Re Lambda, phi' - w = Im Lambda [1/s]."""
        a = np.asarray(a, float)
        mu = float(speed) - self.reference_speed_ms
        lin = (self.lambda0 - 1j * self.lambda0.imag) + mu * self.dlambda_dV
        if self.method == "quadrature":
            vals = []
            f_nl = self._F1_factory(speed, with_linear=False)  # the linear part is exact in `lin`
            for ak in np.atleast_1d(a):
                if ak == 0.0:
                    vals.append(lin)
                    continue
                fh = first_harmonic(f_nl, self.xi, self.eta, float(ak),
                                    breakpoints=self._breakpoints(float(ak)))
                vals.append(lin + fh / ak)
            out = np.array(vals, complex)
            return complex(out[0]) if a.ndim == 0 else out
        P = self.params
        Ay = 2.0 * a * abs(self.xi[0])
        Vd = 2.0 * a * P.b * abs(self.xi[3])
        out = lin + self.D_y * dead_zone_df(Ay, P.Kr, P.delta) + self.D_d * damper_df(Vd, P.C2, P.C3, P.C4)
        return complex(out) if np.ndim(out) == 0 else out

    def H1(self, a, speed: float):
        """Amplitude rate da/dt [same unit as a per s] (survey eq 13)."""
        return np.asarray(a, float) * np.real(self.Lambda(a, speed))

    def G1(self, a, speed: float):
        """Phase-rate correction dphi/dt - w [rad/s] (survey eq 13)."""
        return np.imag(self.Lambda(a, speed))

    def speed_on_branch(self, a):
        """Tangent expansion: the speed [m/s] at which a is a cycle amplitude, V(a) (explicit)."""
        nl = np.real(self.Lambda(a, self.reference_speed_ms)) - self.lambda0.real
        return self.reference_speed_ms + (-self.lambda0.real - nl) / self.dlambda_dV.real

    def small_amplitude_coefficients(self) -> tuple[float, float, float]:
        """(k2, k3, k4) of Re Lambda = sigma(mu) + k2 Y + k3 Y^2 + k4 Y^3 below flange contact, with Y
        = max|y| [m] (independent of the eigenvector scaling): units 1/(s m), 1/(s m^2), 1/(s m^3)."""
        P = self.params
        w = P.b * abs(self.xi[3]) / abs(self.xi[0])  # psid amplitude per unit y amplitude, times b
        rd = self.D_d.real
        return (rd * P.C2 * DF_VABSV * w, rd * P.C3 * DF_V3 * w**2, rd * P.C4 * DF_V3ABSV * w**3)

    def cycle(self, a: float, frequency_rad_s: float, t) -> np.ndarray:
        """X(t) = 2a Re(xi e^{i Omega t}) (eq 17), shape (len(t), 4)."""
        t = np.asarray(t, float)
        return 2.0 * a * np.real(np.outer(np.exp(1j * frequency_rad_s * t), self.xi))


def amplitude_equations(params: WheelsetParams, reference_speed: float | None = None, *,
                        options: AveragingOptions = AveragingOptions()) -> AmplitudeEquations:
    """Eigen-decomposition and projections for the averaged equations.

    ``reference_speed`` [m/s] defaults to the linear critical speed Vc (the survey's choice).
    Raises ParameterError when there is no Hopf (complex-pair) crossing to expand about.
    """
    require(model_of(params), "averaging", "Bogoliubov-Mitropolsky averaging")
    if params.delta == 0.0 and params.Kr > 0.0:
        # with no clearance the flange is a linear spring at the origin, which the model's Jacobian
        # A(V) (dead zone inactive) leaves out: expanding about that Vc would be inconsistent
        raise ParameterError("delta=0 with Kr>0: the flange force has a linear part at the origin; averaging "
                             "about the dead-zone Vc needs delta > 0 (or Kr = 0)")
    if reference_speed is None:
        cs = critical_speed(params)
        if not cs.status.ok or cs.kind != "hopf":
            raise ParameterError(f"averaging needs a Hopf critical speed; linear analysis says: {cs.message}")
        vref = cs.critical_speed_ms
    else:
        vref = _WHEELSET.check_speed(reference_speed, "reference_speed")
    A0 = linear_matrix(params, vref)
    w, R = np.linalg.eig(A0)
    cand = [k for k in range(4) if w[k].imag > 0]
    if not cand:
        raise ParameterError(f"A(V) has no complex eigenvalue pair at {ms_to_kmh(vref):.6g} km/h: no oscillatory mode to average")
    j = max(cand, key=lambda k: w[k].real)
    lam0 = complex(w[j])
    xi = R[:, j].astype(complex)
    if options.normalisation == "y":
        if abs(xi[0]) < 1e-12 * np.linalg.norm(xi):
            raise ParameterError("the hunting mode has no lateral component; use normalisation='unit'")
        xi = xi / (2.0 * xi[0])
    else:
        xi = xi / np.linalg.norm(xi)
        k = int(np.argmax(np.abs(xi)))
        xi = xi * (abs(xi[k]) / xi[k])
    wl, L = np.linalg.eig(A0.T)
    eta = L[:, _pick(wl, lam0)].astype(complex)
    eta = eta / (eta @ xi)  # bilinear, not Hermitian: eta^T xi = 1
    B = speed_derivative(params, vref)
    dl = complex(eta @ B @ xi)
    D_y = complex(-eta[1] * xi[0] / params.m_w)
    D_d = complex(-2.0 * params.b**2 * eta[3] * xi[3] / params.I_wz)
    return AmplitudeEquations(params, float(vref), lam0, xi, eta, B, dl, D_y, D_d, options.method)


# ---------------------------------------------------------------------------------------------
# result objects
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class LimitCycleEstimate:
    """One nontrivial root a1 of H1(a) = 0 (eq 14) with its frequency (eq 16) and stability."""

    a: float
    max_abs_y_m: float
    max_abs_psi_rad: float
    max_abs_psid_rad_s: float
    stable: bool
    dH1_da_per_s: float
    frequency_hz: float
    flange_contact: bool

    def to_dict(self) -> dict:
        return to_jsonable(dict(self.__dict__))


@dataclass(frozen=True)
class HopfCriteria:
    """Analytical criteria from the averaged equations (tangent expansion about Vc).

    hopf_type: 'subcritical' / 'supercritical' from the sign of the first non-zero small-amplitude
    coefficient k2 (C2), k3 (C3), k4 (C4); 'degenerate' when the damper is linear (C2=C3=C4=0):
    the flange force vanishes identically for |y| < delta, so it cannot decide the type.
    deciding_coefficient: 'C2', 'C3', 'C4' or None.
    nonlinear_critical_speed_ms: lowest speed at which H1 = 0 has a root a > 0 (the fold of the
    cycle branch for a subcritical Hopf; Vc for a supercritical one), over y <= y_max_m.
    contact_amplitude_a, contact_speed_ms: the amplitude at which max|y| = delta and the speed at
    which the cycle branch reaches it.
    """

    hopf_type: str
    deciding_coefficient: str | None
    small_amplitude_coefficients: tuple
    critical_speed_ms: float
    nonlinear_critical_speed_ms: float
    fold_max_abs_y_m: float
    contact_amplitude_a: float
    contact_max_abs_y_m: float
    contact_speed_ms: float
    dlambda_dV_real: float
    explanation: str

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["critical_speed_kmh"] = ms_to_kmh(self.critical_speed_ms)
        d["nonlinear_critical_speed_kmh"] = ms_to_kmh(self.nonlinear_critical_speed_ms)
        d["contact_speed_kmh"] = ms_to_kmh(self.contact_speed_ms)
        d["small_amplitude_coefficients"] = {"k2_per_s_m": self.small_amplitude_coefficients[0],
                                             "k3_per_s_m2": self.small_amplitude_coefficients[1],
                                             "k4_per_s_m3": self.small_amplitude_coefficients[2]}
        d["dlambda_dV_real_per_m"] = d.pop("dlambda_dV_real")
        return to_jsonable(d)


@dataclass(frozen=True, eq=False)  # holds arrays: identity comparison
class AveragingResult:
    """Limit cycles predicted by averaging at one speed (roots of eq 14, eqs 16–17)."""

    speed_ms: float
    critical_speed_ms: float
    omega_rad_s: float
    amplitudes: tuple
    hopf_type: str
    criteria: HopfCriteria
    equations: AmplitudeEquations
    status: Status
    message: str
    provenance: Provenance
    stats: dict = field(default_factory=dict)

    @property
    def speed_kmh(self) -> float:
        return ms_to_kmh(self.speed_ms)

    def cycle(self, k: int = -1, t=None) -> tuple[np.ndarray, np.ndarray]:
        """(t, X(t)) of the k-th cycle over one period (eq 17), 200 points by default."""
        c = self.amplitudes[k]
        om = 2 * math.pi * c.frequency_hz
        if t is None:
            t = np.linspace(0.0, 2 * math.pi / om, 201)
        return np.asarray(t, float), self.equations.cycle(c.a, om, t)

    def to_dict(self) -> dict:
        eq = self.equations
        return to_jsonable({
            "status": self.status,
            "message": self.message,
            "speed_ms": self.speed_ms,
            "speed_kmh": self.speed_kmh,
            "critical_speed_ms": self.critical_speed_ms,
            "critical_speed_kmh": ms_to_kmh(self.critical_speed_ms),
            "linear_frequency_hz": self.omega_rad_s / (2 * math.pi),
            "hopf_type": self.hopf_type,
            "amplitudes": [c.to_dict() for c in self.amplitudes],
            "criteria": self.criteria.to_dict(),
            "eigenvector_re": eq.xi.real, "eigenvector_im": eq.xi.imag,
            "left_eigenvector_re": eq.eta.real, "left_eigenvector_im": eq.eta.imag,
            "stats": self.stats,
            "provenance": self.provenance,
        })

    def plot(self, path=None, ax=None):
        from .plotting import averaging_cycle_plot

        return averaging_cycle_plot(self, path=path, ax=ax)


@dataclass(frozen=True, eq=False)  # holds arrays: identity comparison
class AmplitudeCurveResult:
    """Amplitude–speed curve from averaging.

    ``points`` are the roots at each requested speed (one row per root); ``branch_*`` is the whole
    cycle branch V(a) of the tangent expansion (explicit in a), which also shows folds.
    """

    speeds_ms: np.ndarray
    points: tuple          # of (speed_ms, LimitCycleEstimate)
    branch_speeds_ms: np.ndarray
    branch_max_abs_y_m: np.ndarray
    branch_stable: np.ndarray
    criteria: HopfCriteria
    status: Status
    provenance: Provenance
    stats: dict = field(default_factory=dict)

    def rows(self) -> list[dict]:
        rows = []
        for v, c in self.points:
            r = {"speed_ms": float(v), "speed_kmh": ms_to_kmh(v)}
            r.update(c.to_dict())
            rows.append(r)
        return rows

    def to_dict(self) -> dict:
        return to_jsonable({
            "status": self.status,
            "speeds_kmh": ms_to_kmh(self.speeds_ms),
            "hopf_type": self.criteria.hopf_type,
            "amplitudes": self.rows(),
            "criteria": self.criteria.to_dict(),
            "branch": {"speed_kmh": ms_to_kmh(self.branch_speeds_ms), "max_abs_y_m": self.branch_max_abs_y_m,
                       "stable": self.branch_stable},
            "stats": self.stats,
            "provenance": self.provenance,
        })

    def to_csv(self, path) -> None:
        from .io import write_csv

        write_csv(path, self.rows())

    def plot(self, path=None, ax=None, overlays=None):
        from .plotting import amplitude_speed_plot

        return amplitude_speed_plot(self, path=path, ax=ax, overlays=overlays)


# ---------------------------------------------------------------------------------------------
# solving
# ---------------------------------------------------------------------------------------------
def _roots_of_h(eq: AmplitudeEquations, speed: float, options: AveragingOptions):
    """Roots a > 0 of h(a) = Re Lambda(a) (H1 = a h) in [y_min, y_max], with h'(a)."""
    ac = eq.contact_amplitude
    lo, hi = eq.a_from_y(options.y_min_m), eq.a_from_y(options.y_max_m)
    grid = np.geomspace(lo, hi, int(options.n_scan))
    grid = np.unique(np.concatenate([grid, [ac] if lo < ac < hi else []]))
    h = np.real(eq.Lambda(grid, speed))
    roots = []
    n_eval = grid.size
    for k in range(grid.size - 1):
        h0, h1 = h[k], h[k + 1]
        if h0 == 0.0:
            roots.append(float(grid[k]))
        elif h0 * h1 < 0:
            r, info = optimize.brentq(lambda x: float(np.real(eq.Lambda(x, speed))), grid[k], grid[k + 1],
                                      xtol=options.xtol * max(ac, 1e-300), rtol=4 * np.finfo(float).eps, full_output=True)
            n_eval += info.function_calls
            roots.append(float(r))
    out = []
    for r in roots:
        d = 1e-6 * r
        dh = (np.real(eq.Lambda(r + d, speed)) - np.real(eq.Lambda(r - d, speed))) / (2 * d)
        if abs(r - ac) < 2 * d:  # kink at contact: use the one-sided slopes' sign agreement
            dh = (np.real(eq.Lambda(r + d, speed)) - np.real(eq.Lambda(r, speed))) / d
        out.append((r, float(dh)))
    return out, n_eval


def _estimate(eq: AmplitudeEquations, a: float, dh: float, speed: float) -> LimitCycleEstimate:
    om = eq.omega_rad_s + float(np.imag(eq.Lambda(a, speed)))
    xi = eq.xi
    return LimitCycleEstimate(
        a=float(a), max_abs_y_m=float(2 * a * abs(xi[0])), max_abs_psi_rad=float(2 * a * abs(xi[2])),
        max_abs_psid_rad_s=float(2 * a * abs(xi[3])), stable=bool(a * dh < 0), dH1_da_per_s=float(a * dh),
        frequency_hz=om / (2 * math.pi), flange_contact=bool(2 * a * abs(xi[0]) > eq.params.delta),
    )


def hopf_criteria(params: WheelsetParams, *, options: AveragingOptions = AveragingOptions(),
                  equations: AmplitudeEquations | None = None) -> HopfCriteria:
    """Type of the Hopf bifurcation, nonlinear critical speed and contact amplitude (tangent expansion).

    The damper terms give Re Lambda = sigma(mu) + k2 Y + k3 Y^2 + k4 Y^3 for Y = max|y| < delta, with
    k_n = Re(d lambda/d C1) * K_n * C_n * (b|xi_psid|/|xi_y|)^(n-1); the first non-zero k_n decides:
    k > 0 subcritical (the nonlinearity feeds the cycle), k < 0 supercritical. Because
    Re(d lambda/dC1) < 0 (yaw damping stabilises), C2 < 0 makes the Hopf subcritical. The flange
    force is identically zero for |y| < delta, so it has no small-amplitude expansion and cannot
    decide the type.
    """
    eq = equations if equations is not None else amplitude_equations(params, options=_tangent(options))
    ks = eq.small_amplitude_coefficients()
    htype, who = "degenerate", None
    for name, k in zip(("C2", "C3", "C4"), ks):
        if k != 0.0:
            htype, who = ("subcritical" if k > 0 else "supercritical"), name
            break
    vc = eq.reference_speed_ms
    a_lo, a_hi = eq.a_from_y(options.y_min_m), eq.a_from_y(options.y_max_m)
    grid = np.geomspace(a_lo, a_hi, 4 * int(options.n_scan))
    ac = eq.contact_amplitude
    vb = eq.speed_on_branch(grid)
    k = int(np.argmin(vb))
    if k == 0 and htype != "subcritical":
        vnl, afold = (vc if htype == "supercritical" else float(vb[0])), float("nan")
    else:
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        r = optimize.minimize_scalar(lambda x: float(eq.speed_on_branch(x)), bounds=(lo, hi), method="bounded",
                                     options={"xatol": 1e-12 * hi})
        afold = float(r.x) if r.fun <= vb[k] else float(grid[k])
        vnl = float(min(r.fun, vb[k]))
        if k == 0:
            vnl = min(vnl, vc)
    explanation = (
        f"Below flange contact Re Lambda = sigma + k2 a + k3 a^2 + k4 a^3 with Re(dlambda/dC1) = {eq.D_d.real:.4g} "
        f"({'damping' if eq.D_d.real < 0 else 'anti-damping'}); "
        + (f"the first non-zero coefficient is from {who} (k = {dict(zip(('C2', 'C3', 'C4'), ks))[who]:.4g}), so the "
           f"Hopf is {htype}. " if who else "the damper is linear, so the type is degenerate at the origin. ")
        + "The dead zone contributes nothing for |y| < delta and cannot decide the type."
    )
    return HopfCriteria(
        hopf_type=htype, deciding_coefficient=who, small_amplitude_coefficients=tuple(float(x) for x in ks),
        critical_speed_ms=vc, nonlinear_critical_speed_ms=float(vnl),
        fold_max_abs_y_m=float(eq.y_amplitude(afold)) if np.isfinite(afold) else float("nan"),
        contact_amplitude_a=float(ac), contact_max_abs_y_m=float(params.delta),
        contact_speed_ms=float(eq.speed_on_branch(ac)), dlambda_dV_real=float(eq.dlambda_dV.real),
        explanation=explanation,
    )


def _tangent(options):
    import dataclasses

    return dataclasses.replace(options, expansion="tangent", method="closed_form")


def limit_cycles(params: WheelsetParams, speed: float, *, options: AveragingOptions = AveragingOptions()) -> AveragingResult:
    """All nontrivial limit cycles predicted by first-order averaging at ``speed`` [m/s].

    Returns an :class:`AveragingResult` with one :class:`LimitCycleEstimate` per root a1 of H1 = 0
    (eq 14) for max|y| in [options.y_min_m, options.y_max_m], each with its stability (sign of
    dH1/da), frequency Omega (eq 16) and, via ``result.cycle(k)``, the cycle X(t) (eq 17).
    Status NOT_FOUND (with an empty ``amplitudes``) when averaging admits no cycle at that speed.
    Raises ParameterError for a non-positive speed or a parameter set without a Hopf point.

    Example: ``limit_cycles(load_preset("survey2012"), 170 / 3.6).amplitudes[-1].max_abs_y_m``.
    """
    speed = _WHEELSET.check_speed(speed)
    eq_t = amplitude_equations(params, options=_tangent(options))
    crit = hopf_criteria(params, options=options, equations=eq_t)
    eq = eq_t
    if options.expansion == "frozen":
        eq = amplitude_equations(params, speed, options=options)
    elif options.method != "closed_form":
        import dataclasses

        eq = dataclasses.replace(eq_t, method=options.method)
    roots, n_eval = _roots_of_h(eq, speed, options)
    ests = tuple(_estimate(eq, r, dh, speed) for r, dh in roots)
    vk = ms_to_kmh(speed)
    if ests:
        status, msg = Status.SUCCESS, f"{len(ests)} limit cycle(s) at {vk:.6g} km/h: " + ", ".join(
            f"max|y| = {c.max_abs_y_m * 1e3:.4g} mm ({'stable' if c.stable else 'unstable'})" for c in ests)
    else:
        status, msg = Status.NOT_FOUND, (f"averaging admits no limit cycle with max|y| in "
                                         f"[{options.y_min_m:g}, {options.y_max_m:g}] m at {vk:.6g} km/h")
    prov = Provenance.of(params, options, speed_ms=speed)
    return AveragingResult(speed, eq_t.reference_speed_ms, eq.omega_rad_s, ests, crit.hopf_type, crit, eq, status, msg,
                           prov, {"h_evaluations": int(n_eval), "expansion": options.expansion, "method": eq.method})


def amplitude_curve(params: WheelsetParams, speeds, *, options: AveragingOptions = AveragingOptions(),
                    n_branch: int = 800) -> AmplitudeCurveResult:
    """Amplitude–speed curve: the roots of H1 = 0 at each of ``speeds`` [m/s] and the branch V(a).

    ``n_branch`` amplitudes (log-spaced in [y_min_m, y_max_m]) sample the explicit tangent branch.
    """
    speeds = np.atleast_1d(np.asarray(speeds, float))
    if speeds.size == 0:
        raise ParameterError("speeds is empty; give at least one speed > 0 m/s")
    for v in speeds:
        _WHEELSET.check_speed(v, "speeds")
    eq_t = amplitude_equations(params, options=_tangent(options))
    crit = hopf_criteria(params, options=options, equations=eq_t)
    pts = []
    n_eval = 0
    for v in speeds:
        if options.expansion == "frozen":
            eq = amplitude_equations(params, float(v), options=options)
        else:
            import dataclasses

            eq = dataclasses.replace(eq_t, method=options.method)
        roots, n = _roots_of_h(eq, float(v), options)
        n_eval += n
        pts.extend((float(v), _estimate(eq, r, dh, float(v))) for r, dh in roots)
    a = np.unique(np.concatenate([eq_t.a_from_y(np.geomspace(options.y_min_m, options.y_max_m, int(n_branch))),
                                  [eq_t.contact_amplitude]]))
    vb = eq_t.speed_on_branch(a)
    # on the branch, stability = sign of dH1/da at fixed speed = -sign(dV/da) * sign(Re lambda')
    dvda = np.gradient(vb, a)
    stable = (dvda * eq_t.dlambda_dV.real) > 0
    prov = Provenance.of(params, options, speeds_ms=speeds, n_branch=n_branch)
    return AmplitudeCurveResult(speeds, tuple(pts), vb, eq_t.y_amplitude(a), stable, crit,
                                Status.SUCCESS if pts else Status.NOT_FOUND, prov, {"h_evaluations": int(n_eval)})


# ---------------------------------------------------------------------------------------------
# Fig 4: averaging cycle vs the numerically simulated one
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)  # holds arrays: identity comparison
class CycleComparison:
    """The averaging cycle (eq 17) and a simulated one at the same speed over one period each.

    ``t_s``/``x_avg`` are the averaging cycle; ``t_sim_s``/``x_sim`` the last simulated period,
    shifted so that both start at the maximum of y. ``simulator`` names what produced x_sim.
    """

    speed_ms: float
    averaging: AveragingResult
    t_s: np.ndarray
    x_avg: np.ndarray
    t_sim_s: np.ndarray
    x_sim: np.ndarray
    max_abs_y_avg_m: float
    max_abs_y_sim_m: float
    frequency_avg_hz: float
    frequency_sim_hz: float
    simulator: str
    status: Status
    message: str
    provenance: Provenance

    @property
    def relative_amplitude_error(self) -> float:
        return (self.max_abs_y_avg_m - self.max_abs_y_sim_m) / self.max_abs_y_sim_m

    def to_dict(self) -> dict:
        """The averaging result's dict (amplitudes, hopf_type, ...) plus a ``comparison`` entry."""
        d = self.averaging.to_dict()
        d["comparison"] = to_jsonable({
            "status": self.status, "message": self.message,
            "max_abs_y_avg_m": self.max_abs_y_avg_m, "max_abs_y_sim_m": self.max_abs_y_sim_m,
            "relative_amplitude_error": self.relative_amplitude_error,
            "frequency_avg_hz": self.frequency_avg_hz, "frequency_sim_hz": self.frequency_sim_hz,
            "simulator": self.simulator,
        })
        return d

    def plot(self, path=None, ax=None):
        from .plotting import fig4_comparison_plot

        return fig4_comparison_plot(self, path=path, ax=ax)


def _simulate(params, speed, x0, duration, rtol):
    """(t [s], states (n, 4), name, ok, message) of a run from x0 with railhopf.simulate."""
    from .simulation import IntegratorOptions, simulate

    save_dt = 1e-4  # ~2000 samples per hunting period: interpolation error in max|y| ~1e-7
    tr = simulate(params, speed, x0, duration, options=IntegratorOptions(rtol=rtol, atol=rtol * 1e-3, save_dt=save_dt))
    return (np.asarray(tr.t_s, float), np.asarray(tr.states, float), "railhopf.simulate", tr.status.ok,
            tr.status.value)


def compare_with_simulation(params: WheelsetParams, speed: float, *, options: AveragingOptions = AveragingOptions(),
                            duration: float = 20.0, rtol: float = 1e-9, cycle: int | None = None) -> CycleComparison:
    """The survey's Fig 4: the averaging cycle against a simulated one at ``speed`` [m/s].

    The simulation starts 2 % outside the averaging cycle number ``cycle`` (default: the largest
    stable one — a forward simulation can only settle on a stable cycle) and runs ``duration`` [s];
    its last period is compared. Status NOT_FOUND when averaging has no cycle at that speed,
    NOT_CONVERGED when the simulation does not end on an oscillation, DIVERGED when it fails.
    """
    if not duration > 0:
        raise ParameterError(f"duration={duration!r} must be > 0 s")
    res = limit_cycles(params, speed, options=options)
    if cycle is None:
        stable = [k for k, c in enumerate(res.amplitudes) if c.stable]
        cycle = stable[-1] if stable else -1
    prov = Provenance.of(params, options, speed_ms=speed, duration_s=duration, rtol=rtol)
    nan = float("nan")
    empty = np.zeros((0, 4))
    if not res.amplitudes:
        return CycleComparison(speed, res, np.zeros(0), empty, np.zeros(0), empty, nan, nan, nan, nan, "none",
                               Status.NOT_FOUND, res.message, prov)
    t, xa = res.cycle(cycle)
    x0 = xa[0] * 1.02
    ts_all, xs_all, name, ok, smsg = _simulate(params, float(speed), x0, float(duration), rtol)
    c = res.amplitudes[cycle]
    if not ok:
        return CycleComparison(speed, res, t, xa, np.zeros(0), empty, c.max_abs_y_m, nan, c.frequency_hz, nan, name,
                               Status.DIVERGED, f"simulation failed: {smsg}", prov)

    def dense(tt):
        return np.column_stack([np.interp(tt, ts_all, xs_all[:, j]) for j in range(4)])

    # the last few periods: period from successive upward zero crossings of y
    keep = ts_all >= ts_all[-1] - min(5.0, 0.5 * duration)
    tt, y = ts_all[keep], xs_all[keep, 0]
    up = np.where((y[:-1] < 0) & (y[1:] >= 0))[0]
    if up.size < 3:
        return CycleComparison(speed, res, t, xa, tt, xs_all[keep], c.max_abs_y_m, float(np.abs(y).max()),
                               c.frequency_hz, nan, name, Status.NOT_CONVERGED,
                               "the simulation did not settle on an oscillation (decayed to the centred run?)", prov)
    tc = tt[up] - y[up] * (tt[up + 1] - tt[up]) / (y[up + 1] - y[up])
    T = float(np.mean(np.diff(tc[-3:])))
    # one simulated period starting at its maximum of y, and the averaging cycle from its maximum
    seg = (ts_all >= tc[-2] - T) & (ts_all <= tc[-2])
    t0 = float(ts_all[seg][np.argmax(xs_all[seg, 0])])
    ts2 = np.linspace(t0, t0 + T, 401)
    xs = dense(ts2)
    om_a = 2 * math.pi * c.frequency_hz
    ka = int(np.argmax(xa[:, 0]))
    t_avg = np.linspace(0.0, 2 * math.pi / om_a, 401)
    xa = res.equations.cycle(c.a, om_a, t_avg + t[ka])
    ysim = float(np.abs(y[tt >= tc[-3]]).max())
    return CycleComparison(speed, res, t_avg, xa, ts2 - t0, xs, c.max_abs_y_m, ysim, c.frequency_hz, 1.0 / T, name,
                           Status.SUCCESS,
                           f"averaging max|y| {c.max_abs_y_m * 1e3:.4g} mm vs simulated {ysim * 1e3:.4g} mm", prov)


__all__ = [
    "AveragingOptions", "AmplitudeEquations", "AveragingResult", "AmplitudeCurveResult", "HopfCriteria",
    "LimitCycleEstimate", "CycleComparison", "amplitude_equations", "limit_cycles", "amplitude_curve",
    "hopf_criteria", "compare_with_simulation", "first_harmonic", "dead_zone_df", "damper_df", "speed_derivative",
]
