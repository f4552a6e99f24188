"""Lyapunov exponents of a model's attractor: the variational equations integrated with the
trajectory through every switch, renormalised by QR factorisation (Benettin et al. 1980; Wolf
et al., Physica D 16, 1985).

The integrator's ``flow`` advances x and Phi = dx(t)/dx(0) together over each renormalisation
interval; since the vector fields are continuous across their switching surfaces no saltation
matrix is needed, and the integrator restarts its step at every switch so that Phi is the exact
derivative of the discrete flow. With Q_k orthonormal, Phi_k Q_k = Q_{k+1} R_k and the
exponents are the time averages of log |diag R_k|.

A positive largest exponent means chaos; 0 (to the averaging time) a periodic or quasi-periodic
attractor, whose direction along the flow is neutral; the largest exponent of a stable
equilibrium is the spectral abscissa of its Jacobian.

Three methods (``method``):

* ``'variational'`` (default): the full d x d variational matrix, any number of exponents. A
  stage costs the Jacobian and a product over its nonzeros with d columns: about 40 right-hand
  sides on the 66-state Cooperrider car.
* ``'tangent'``: the largest exponent only, from one tangent vector v integrated with the
  trajectory, v' = J(x) v, with J v as the directional derivative (f(x + s v) - f(x)) / s (one
  extra right-hand side per stage, no Jacobian), renormalised every interval (Benettin). The
  step s v moves each state by ``sqrt(eps)`` of its typical size (``Model.x_scale``): the
  difference quotient is then accurate to ~1e-8 relative, far below the scatter of a
  finite-time exponent. Its own adaptive DOP853 or RK45 loop (the compiled integrator's
  tableaux, error norms and step-size control, the error on x only) steps over the switches
  without locating them: f is continuous there, so the step control only shortens the steps that straddle a
  kink. About twice a plain simulation.
* ``'separation'``: two nearby trajectories, each by the compiled integrator's plain flow, their
  difference rescaled to ``separation`` (relative to the state scales) every interval (Wolf et
  al. 1985). No derivative at all: the independent check of the other two, valid while the
  separation stays far above the integration error (tight tolerances) and far below the scale
  of the nonlinearity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from ..compiled import integrator as L
from ..compiled import tableaux as TB
from ..compiled.engines import engine
from ..errors import ParameterError, closest
from ..models.params import model_of
from ..results import Provenance, Status, to_jsonable
from .options import status_from_code

__all__ = ["LyapunovResult", "lyapunov_exponents", "METHODS"]

#: the methods of :func:`lyapunov_exponents` (see the module docstring)
METHODS = ("variational", "tangent", "separation")


@dataclass(frozen=True)
class LyapunovResult:
    """Lyapunov exponents [1/s], largest first, and their running estimates.

    ``history_t_s`` are the times (after the transient) at the end of each renormalisation
    interval and ``history`` the running estimates there (one column per exponent): their spread
    over the last half is a practical error bar (``spread_per_s``).
    """

    exponents_per_s: np.ndarray
    history_t_s: np.ndarray
    history: np.ndarray
    speed_ms: float
    averaging_time_s: float
    renormalisation_interval_s: float
    final_state: np.ndarray
    status: Status
    message: str
    provenance: Provenance = field(repr=False, default=None)
    method: str = "variational"
    #: the unit tangent vector of the largest exponent at the end (state units; scaled to unit
    #: length in state scales by 'tangent' and 'separation'): which states carry the growth
    direction: np.ndarray | None = field(repr=False, default=None)

    @property
    def largest_per_s(self) -> float:
        return float(self.exponents_per_s[0]) if self.exponents_per_s.size else float("nan")

    @property
    def spread_per_s(self) -> np.ndarray:
        """max - min of the running estimates over the last half of the averaging time."""
        if self.history.shape[0] < 2:
            return np.full(self.exponents_per_s.shape, np.nan)
        half = self.history[self.history.shape[0] // 2:]
        return half.max(axis=0) - half.min(axis=0)

    def to_dict(self) -> dict:
        return to_jsonable({
            "status": self.status, "message": self.message, "speed_ms": self.speed_ms,
            "lyapunov_exponents_per_s": self.exponents_per_s, "largest_per_s": self.largest_per_s,
            "spread_per_s": self.spread_per_s, "averaging_time_s": self.averaging_time_s,
            "renormalisation_interval_s": self.renormalisation_interval_s, "final_state": self.final_state,
            "method": self.method, "direction": self.direction, "provenance": self.provenance,
        })


# --- the tangent method's integrator ---------------------------------------------------------
_A = np.ascontiguousarray(TB.A, dtype=np.float64)
_B = np.ascontiguousarray(TB.B, dtype=np.float64)
_NST = 12
_A45 = np.ascontiguousarray(TB.RK45_A, dtype=np.float64)
_B45 = np.ascontiguousarray(TB.RK45_B, dtype=np.float64)
_NST45 = TB.RK45_N_STAGES
#: the Runge-Kutta pairs of the tangent method (``IntegratorOptions.method``)
PAIRS = ("DOP853", "RK45")
#: the relative size of the difference step of J v (the square root of the float64 epsilon: the
#: truncation error of the one-sided quotient and its rounding error are then both ~1e-8)
FD_STEP = 1.4901161193847656e-08


@njit(cache=True, inline="always", error_model="numpy", _nrt=False)
def _tangent_rhs(rhs, d, z, V, p, w, out, xp, fp):
    """out[:d] = f(x), out[d:] = J(x) v by a one-sided difference along v (z = [x, v]); 2 RHS."""
    rhs(z, V, p, out)
    s = 0.0
    for i in range(d):
        a = abs(z[d + i]) / w[i]
        if a > s:
            s = a
    if not (s > 0.0):  # v = 0 (or not finite: the caller sees the NaN)
        for i in range(d):
            out[d + i] = 0.0 if s == 0.0 else math.nan
        return
    h = FD_STEP / s
    for i in range(d):
        xp[i] = z[i] + h * z[d + i]
    rhs(xp, V, p, fp)
    for i in range(d):
        out[d + i] = (fp[i] - out[i]) / h


@njit(cache=True, error_model="numpy", _nrt=False)
def _wnorm(z, d, w):
    s = 0.0
    for i in range(d):
        q = z[d + i] / w[i]
        s += q * q
    return math.sqrt(s)


@njit(cache=True, nogil=True, error_model="numpy")
def _tangent_lyapunov(rhs, x0, v0, w, V, p, interval, n_intervals, rtol, atol, max_steps, pair):
    """Integrate x' = f(x), v' = J(x) v over ``n_intervals`` intervals of ``interval`` [s] with
    DOP853 or Dormand and Prince's 5(4) pair (``pair``: the compiled integrator's
    ``METHOD_DOP853`` / ``METHOD_RK45``), with its error norm (on x only) and step-size control,
    renormalising v to unit w-scaled length at the end of each; returns (status, intervals done,
    x, v, log growth per interval, accepted, rejected, right-hand sides)."""
    rk45 = pair == L.METHOD_RK45
    nst = _NST45 if rk45 else _NST
    expo = L.ERR_EXP45 if rk45 else L.ERR_EXP
    A = _A45 if rk45 else _A   # the pair's tableau, chosen once rather than per stage coefficient
    B = _B45 if rk45 else _B
    d = x0.shape[0]
    n = 2 * d
    z = np.empty(n)
    for i in range(d):
        z[i] = x0[i]
        z[d + i] = v0[i]
    logs = np.full(n_intervals, np.nan)
    K = np.empty((_NST + 1, n))
    f = np.empty(n)
    tmp = np.empty(n)
    znew = np.empty(n)
    xp = np.empty(d)
    fp = np.empty(d)
    n_acc, n_rej, n_rhs = 0, 0, 0
    nv = _wnorm(z, d, w)
    for i in range(d):
        z[d + i] /= nv
    _tangent_rhs(rhs, d, z, V, p, w, f, xp, fp)
    n_rhs += 2
    for i in range(n):
        if not math.isfinite(f[i]):
            return L.ST_DIVERGED, 0, z[:d].copy(), z[d:].copy(), logs, n_acc, n_rej, n_rhs
    # first step (Hairer et al. II.4, as the compiled integrator's, on x)
    d0, d1 = 0.0, 0.0
    for i in range(d):
        sc = atol + abs(z[i]) * rtol
        d0 += (z[i] / sc) ** 2
        d1 += (f[i] / sc) ** 2
    d0, d1 = math.sqrt(d0 / d), math.sqrt(d1 / d)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(n):
        tmp[i] = z[i] + h0 * f[i]
    _tangent_rhs(rhs, d, tmp, V, p, w, znew, xp, fp)
    n_rhs += 2
    d2 = 0.0
    for i in range(d):
        d2 += ((znew[i] - f[i]) / (atol + abs(z[i]) * rtol)) ** 2
    d2 = math.sqrt(d2 / d) / h0
    h1 = max(1e-6, h0 * 1e-3) if (d1 <= 1e-15 and d2 <= 1e-15) else (0.01 / max(d1, d2)) ** (-expo)
    h = min(100.0 * h0, h1, interval)
    status = L.ST_SUCCESS
    k = 0
    t = 0.0   # time within the current interval
    rejected = False
    while k < n_intervals:
        rem = interval - t
        last = h >= rem
        hs = rem if last else h
        if not (hs >= 10.0 * abs(np.nextafter(t + k * interval, np.inf) - (t + k * interval))):
            status = L.ST_STEP_TOO_SMALL if math.isfinite(hs) else L.ST_DIVERGED
            break
        for i in range(n):
            K[0, i] = f[i]
        for s in range(1, nst):
            for i in range(n):
                acc = 0.0
                for j in range(s):
                    acc += A[s, j] * K[j, i]
                tmp[i] = z[i] + hs * acc
            _tangent_rhs(rhs, d, tmp, V, p, w, K[s], xp, fp)
        for i in range(n):
            acc = 0.0
            for j in range(nst):
                acc += B[j] * K[j, i]
            znew[i] = z[i] + hs * acc
        _tangent_rhs(rhs, d, znew, V, p, w, K[nst], xp, fp)
        n_rhs += 2 * nst
        # the norm over x alone (the first d components)
        err = (L._error_norm45(K, hs, z, znew, rtol, atol, d) if rk45 else
               L._error_norm(K, hs, z, znew, rtol, atol, d))
        accepted, h_retry, h_next = L._control_step(err, hs, rejected, pair)
        if accepted:
            ok = True
            for i in range(n):
                z[i] = znew[i]
                f[i] = K[nst, i]
                if not math.isfinite(z[i]) or abs(z[i]) > 1e10 and i < d:
                    ok = False
            if not ok:
                status = L.ST_DIVERGED
                break
            n_acc += 1
            rejected = False
            # a step shortened to land on the interval's end says nothing against the proposal
            h = max(h, h_next) if last else h_next
            if last:
                nv = _wnorm(z, d, w)
                if not (nv > 0.0 and math.isfinite(nv)):
                    status = L.ST_DIVERGED
                    break
                logs[k] = math.log(nv)
                for i in range(d, n):
                    z[i] /= nv
                    f[i] /= nv   # J v is linear in v
                k += 1
                t = 0.0
            else:
                t += hs
            if n_acc >= max_steps:
                status = L.ST_MAX_STEPS
                break
        else:
            n_rej += 1
            h = h_retry
            rejected = True
    return status, k, z[:d].copy(), z[d:].copy(), logs, n_acc, n_rej, n_rhs


def _start_direction(d: int, w: np.ndarray) -> np.ndarray:
    """A fixed tangent vector with a component along every state (in units of its scale): a
    start along one state alone can lie near a slow direction and need long to turn."""
    return w * np.random.default_rng(20240607).standard_normal(d)


#: the variational flows take at least this many steps per renormalisation interval
MIN_STEPS_PER_INTERVAL = 20


def lyapunov_exponents(params, speed: float, x0, duration: float, *, n_exponents: int = 1,
                       renormalisation_interval: float = 0.1, transient: float = 0.0, alignment_intervals: int = 10,
                       rtol: float = 1e-9, atol: float = 1e-12, method: str = "variational",
                       separation: float = 1e-6, pair: str = "DOP853") -> LyapunovResult:
    """The ``n_exponents`` largest Lyapunov exponents [1/s] at ``speed`` [m/s] from ``x0``.

    Parameters
    ----------
    params : parameter set of a model
    speed : float
        Speed [m/s] (the bifurcation parameter V of the model).
    x0 : sequence of float
        Initial state (one entry per state of the model).
    duration : float
        Averaging time [s] after the ``transient`` [s] (which is simulated without variational
        equations and discarded).
    n_exponents : int
        How many exponents (1 ... state dimension; 1 with the 'tangent' and 'separation' methods).
    renormalisation_interval : float
        Time [s] between QR renormalisations; short enough that Phi does not overflow or lose
        its smaller directions to rounding (a few periods of the motion at most).
    alignment_intervals : int
        Renormalisation intervals run before the averaging starts (not counted in ``duration``),
        so that the tangent vectors have turned into the Oseledets directions: otherwise the
        projection of the initial vectors on them adds log(projection) / T to the estimates, a
        1/T error that is large when the directions are far from orthogonal (a hunting cycle).
    rtol, atol : float
        Integrator tolerances.
    method : str
        'variational' (the full variational matrix and QR; any ``n_exponents``), 'tangent' (the
        largest exponent from one tangent vector with a difference-quotient J v: about twice a
        simulation, whatever the state dimension) or 'separation' (two nearby trajectories; the
        independent check). See the module docstring.
    separation : float
        With 'separation': the distance of the two trajectories after each renormalisation, in
        units of the state scales (default 1e-6): far above the integration error (give tight
        tolerances) and far below the size of the motion.
    pair : str
        With 'tangent': the Runge-Kutta pair, 'DOP853' (default) or 'RK45' (the
        ``IntegratorOptions.method`` of the simulations whose attractor it measures; cheaper
        where the steps are held short by the vector field's features, as on a vehicle's contact
        table). The other methods integrate with the compiled flow's DOP853.

    Returns
    -------
    LyapunovResult; a failed integration is a status (DIVERGED, MAX_STEPS, ...) with the
    estimates up to that point, never an exception.

    Raises
    ------
    ParameterError for invalid input.
    """
    model = model_of(params)
    V = model.check_speed(speed)
    x = model.check_state(x0)
    d = model.dim
    for name, val in (("duration", duration), ("renormalisation_interval", renormalisation_interval)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ParameterError(f"{name}={val!r} s must be a finite number > 0")
    if not (isinstance(transient, (int, float)) and math.isfinite(transient) and transient >= 0):
        raise ParameterError(f"transient={transient!r} s must be a finite number >= 0")
    if not (isinstance(alignment_intervals, int) and alignment_intervals >= 0):
        raise ParameterError(f"alignment_intervals={alignment_intervals!r} must be an integer >= 0")
    if method not in METHODS:
        raise ParameterError(f"method={method!r} is not a method of lyapunov_exponents"
                             f"{closest(str(method), METHODS)}; allowed: {', '.join(METHODS)}")
    if not (isinstance(n_exponents, int) and 1 <= n_exponents <= d):
        raise ParameterError(f"n_exponents={n_exponents!r} must be an integer from 1 to {d} (the state dimension)")
    if method != "variational" and n_exponents != 1:
        raise ParameterError(f"n_exponents={n_exponents!r} with method={method!r}: that method gives the largest "
                             "exponent only (n_exponents=1); use method='variational' for more")
    if pair not in PAIRS:
        raise ParameterError(f"pair={pair!r} is not a Runge-Kutta pair of the tangent method{closest(str(pair), PAIRS)}; "
                             f"allowed: {', '.join(PAIRS)}")
    if pair != "DOP853" and method != "tangent":
        raise ParameterError(f"pair={pair!r} with method={method!r}: only the 'tangent' method has a choice of pair "
                             "(the others integrate with the compiled flow's DOP853)")
    if not (isinstance(separation, (int, float)) and math.isfinite(separation) and 0 < separation < 1e-2):
        raise ParameterError(f"separation={separation!r} must be a finite number in (0, 1e-2) (state scales)")
    n_int = int(math.ceil(duration / renormalisation_interval - 1e-9))
    if n_int > 10_000_000:
        raise ParameterError(f"duration / renormalisation_interval = {n_int} intervals; allowed at most 1e7")
    eng = engine(model)
    p = model.pack(params)
    prov = Provenance.of(params, speed_ms=V, x0=x, duration_s=duration, transient_s=transient,
                         renormalisation_interval_s=renormalisation_interval, n_exponents=n_exponents,
                         rtol=rtol, atol=atol, method=method,
                         **({"separation": separation} if method == "separation" else {}),
                         **({"pair": pair} if method == "tangent" else {}))

    # the flow controls its step on the state alone: at (or within atol of) an equilibrium it
    # sees no error and would cross an interval in a few growing steps, leaving Phi, whose
    # directions are the whole point here, integrated with steps of the interval's length
    hmax = renormalisation_interval / MIN_STEPS_PER_INTERVAL

    def run(x_start, T, variational):
        return L.Flow._make(eng.loop.flow(*eng.args, np.ascontiguousarray(x_start, dtype=float), float(T), V, p,
                                          rtol, atol, 0.0, hmax if variational else 0.0, 10_000_000, True,
                                          variational))

    if transient > 0:
        fl = run(x, transient, False)
        if fl.status != L.ST_SUCCESS:
            st = status_from_code(fl.status)
            return LyapunovResult(np.full(n_exponents, np.nan), np.zeros(0), np.zeros((0, n_exponents)), V, 0.0,
                                  renormalisation_interval, np.asarray(fl.xT), st,
                                  f"the transient failed: {st.value}", prov, method)
        x = np.asarray(fl.xT)
    h = duration / n_int
    if method == "tangent":
        return _by_tangent(model, params, eng, p, V, x, h, n_int, alignment_intervals, rtol, atol, prov,
                           L.METHOD_RK45 if pair == "RK45" else L.METHOD_DOP853)
    if method == "separation":
        return _by_separation(model, params, run, V, x, h, n_int, alignment_intervals, separation, prov)
    Q = np.eye(d)[:, :n_exponents]
    sums = np.zeros(n_exponents)
    hist_t, hist = [], []
    t = 0.0
    status, message = Status.SUCCESS, f"{n_int} renormalisations over {duration:g} s"
    for k in range(alignment_intervals + n_int):
        fl = run(x, h, True)
        if fl.status != L.ST_SUCCESS or not np.all(np.isfinite(fl.Phi)):
            status = status_from_code(fl.status) if fl.status != L.ST_SUCCESS else Status.DIVERGED
            message = f"stopped at t = {t:.6g} s of the averaging: {status.value}"
            break
        Qn, R = np.linalg.qr(np.asarray(fl.Phi) @ Q)
        r = np.abs(np.diag(R))
        if np.any(r == 0.0):
            status, message = Status.NOT_CONVERGED, f"a tangent direction collapsed at t = {t:.6g} s; shorten the interval"
            break
        # keep the orientation of Q continuous (QR fixes it only up to signs)
        Q = Qn * np.sign(np.diag(R))
        x = np.asarray(fl.xT)
        if k < alignment_intervals:
            continue
        sums += np.log(r)
        t += h
        hist_t.append(t)
        hist.append(sums / t)
    exps = sums / t if t > 0 else np.full(n_exponents, np.nan)
    return LyapunovResult(exps, np.array(hist_t), np.array(hist).reshape(-1, n_exponents), V, t,
                          renormalisation_interval, x, status, message, prov, method, Q[:, 0].copy())


def _averaged(logs, h, n_align, V, interval, x, status, message, prov, method, direction) -> LyapunovResult:
    """The running average of the log growths after the alignment intervals."""
    g = np.asarray(logs, float)[n_align:]
    g = g[np.isfinite(g)]
    t = h * np.arange(1, g.size + 1)
    hist = np.cumsum(g) / t if g.size else np.zeros(0)
    lam = float(hist[-1]) if g.size else float("nan")
    return LyapunovResult(np.array([lam]), t, hist.reshape(-1, 1), V, float(t[-1]) if g.size else 0.0, interval,
                          np.asarray(x, float), status, message, prov, method, np.asarray(direction, float))


def _by_tangent(model, params, eng, p, V, x, h, n_int, n_align, rtol, atol, prov, pair) -> LyapunovResult:
    w = np.ascontiguousarray(model.x_scale(params)[0], dtype=float)
    v0 = _start_direction(model.dim, w)
    st, k, xe, v_end, logs, n_acc, n_rej, n_rhs = _tangent_lyapunov(
        model.pointers[0], np.ascontiguousarray(x, dtype=float), v0, w, float(V), p, float(h), n_align + n_int,
        float(rtol), float(atol), 10_000_000, pair)
    status = status_from_code(st)
    if status.ok:
        message = f"{n_int} renormalisations over {n_int * h:g} s ({n_acc} steps, {n_rej} rejected, {n_rhs} RHS)"
    else:
        message = f"stopped at t = {max(0, k - n_align) * h:.6g} s of the averaging: {status.value}"
    return _averaged(logs[:k], h, n_align, V, h, xe, status, message, prov, "tangent", v_end)


def _by_separation(model, params, run, V, x, h, n_int, n_align, separation, prov) -> LyapunovResult:
    w = model.x_scale(params)[0]
    u = _start_direction(model.dim, w)
    u = u / np.linalg.norm(u / w)
    logs = []
    status, message = Status.SUCCESS, f"{n_int} renormalisations over {n_int * h:g} s (separation {separation:g})"
    for k in range(n_align + n_int):
        a, b = run(x, h, False), run(x + separation * u, h, False)
        if a.status != L.ST_SUCCESS or b.status != L.ST_SUCCESS:
            status = status_from_code(a.status if a.status != L.ST_SUCCESS else b.status)
            message = f"stopped at t = {max(0, k - n_align) * h:.6g} s of the averaging: {status.value}"
            break
        dx = (np.asarray(b.xT) - np.asarray(a.xT)) / separation
        g = float(np.linalg.norm(dx / w))
        if not (g > 0 and math.isfinite(g)):
            status, message = Status.NOT_CONVERGED, f"the two trajectories met or diverged at interval {k}"
            break
        logs.append(math.log(g))
        u, x = dx / g, np.asarray(a.xT)
    return _averaged(logs, h, n_align, V, h, x, status, message, prov, "separation", u)
