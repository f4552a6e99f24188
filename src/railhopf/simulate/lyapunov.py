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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..compiled import integrator as L
from ..compiled.engines import engine
from ..errors import ParameterError
from ..models.params import model_of
from ..results import Provenance, Status, to_jsonable
from .options import status_from_code

__all__ = ["LyapunovResult", "lyapunov_exponents"]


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
            "provenance": self.provenance,
        })


def lyapunov_exponents(params, speed: float, x0, duration: float, *, n_exponents: int = 1,
                       renormalisation_interval: float = 0.1, transient: float = 0.0, alignment_intervals: int = 10,
                       rtol: float = 1e-9, atol: float = 1e-12) -> LyapunovResult:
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
        How many exponents (1 ... state dimension).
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
    if not (isinstance(n_exponents, int) and 1 <= n_exponents <= d):
        raise ParameterError(f"n_exponents={n_exponents!r} must be an integer from 1 to {d} (the state dimension)")
    n_int = int(math.ceil(duration / renormalisation_interval - 1e-9))
    if n_int > 10_000_000:
        raise ParameterError(f"duration / renormalisation_interval = {n_int} intervals; allowed at most 1e7")
    eng = engine(model)
    p = model.pack(params)
    prov = Provenance.of(params, speed_ms=V, x0=x, duration_s=duration, transient_s=transient,
                         renormalisation_interval_s=renormalisation_interval, n_exponents=n_exponents,
                         rtol=rtol, atol=atol)

    def run(x_start, T, variational):
        return L.Flow._make(eng.loop.flow(*eng.args, np.ascontiguousarray(x_start, dtype=float), float(T), V, p,
                                          rtol, atol, 0.0, 0.0, 10_000_000, True, variational))

    if transient > 0:
        fl = run(x, transient, False)
        if fl.status != L.ST_SUCCESS:
            st = status_from_code(fl.status)
            return LyapunovResult(np.full(n_exponents, np.nan), np.zeros(0), np.zeros((0, n_exponents)), V, 0.0,
                                  renormalisation_interval, np.asarray(fl.xT), st,
                                  f"the transient failed: {st.value}", prov)
        x = np.asarray(fl.xT)
    Q = np.eye(d)[:, :n_exponents]
    sums = np.zeros(n_exponents)
    hist_t, hist = [], []
    t = 0.0
    h = duration / n_int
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
                          renormalisation_interval, x, status, message, prov)
