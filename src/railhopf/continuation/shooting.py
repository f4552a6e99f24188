"""Single shooting: the periodic-orbit residual, its Jacobian and the monodromy matrix.

For z = (x0, T, lam) the residual is

    F(z) = [ phi(T; x0, lam) - x0 ;  x0[k] ]          (d + 1 equations, d + 2 unknowns)

with phi the flow of the event-aware integrator (``flow`` of the model's engine,
``railhopf.compiled.engines``) and the Poincaré phase condition x0[k] = 0 (k = ``problem.phase_index``,
the velocity of the lateral channel: the orbit starts at an extremum of it). The Jacobian is assembled from the variational equations
integrated alongside the orbit:

    dF/dx0 = [Phi - I ; e_k^T],  dF/dT = [f(phi(T)) ; 0],  dF/dlam = [dphi/dlam ; 0]

Phi = dphi/dx0 is the monodromy matrix at a solution. The models' vector fields are continuous
across their switching surfaces (for the survey wheelset |y| = delta, psid = 0) — only the
Jacobian jumps — so the variational equations need no saltation matrix there; the integrator only has to restart its
step at each switch so that every step sees one smooth piece (docs/continuation.md).

dphi/dlam comes from the variational equation for V when the parameter is the speed; for any
other parameter it is a central difference of two flows (relative step 1e-6).
"""

from __future__ import annotations

import math
import threading
import warnings
from dataclasses import dataclass

import numpy as np

_FLOW = None  # set_flow's process-wide flow (deprecated); None: the problem's own
_COUNTS = threading.local()  # flows per thread: plain and variational (statistics of a run)


def flow_counts() -> tuple[int, int]:
    """(plain, variational) shooting flows integrated so far in this thread."""
    return getattr(_COUNTS, "plain", 0), getattr(_COUNTS, "variational", 0)


def set_flow(fn) -> None:
    """Deprecated: give the problem its flow instead (``CycleProblem.flow``,
    ``problem.with_flow(fn)``). Replaces, process-wide, the flow kernel of every problem that
    has none of its own by ``fn`` (the signature of ``CycleProblem.flow``); None restores the
    compiled one."""
    global _FLOW
    if fn is not None:
        warnings.warn("shooting.set_flow is deprecated: give the problem its flow (CycleProblem.flow, "
                      "problem.with_flow(fn)); a process-wide flow is wrong under the thread runner",
                      DeprecationWarning, stacklevel=2)
    _FLOW = fn


@dataclass(frozen=True)
class IntegratorSettings:
    """Tolerances handed to the flow kernel (defaults: tight, the branch is located to ~1e-8)."""

    rtol: float = 1e-10
    atol: float = 1e-12
    max_steps: int = 200_000


def settings_of(options) -> IntegratorSettings:
    """The flow tolerances of ``ContinuationOptions`` (its ``rtol``, ``atol``)."""
    return IntegratorSettings(rtol=options.rtol, atol=options.atol)


@dataclass
class ShootingEval:
    """One evaluation of the shooting residual at z = (x0, T, lam)."""

    ok: bool
    status_code: int
    residual: np.ndarray      # (d+1,)
    jacobian: np.ndarray      # (d+1, d+2)
    monodromy: np.ndarray     # (d, d)
    xT: np.ndarray
    y_max: float
    y_min: float
    n_rhs: int
    n_steps: int
    n_switch: int
    tail: np.ndarray          # (n_tracked, 2): max and min of each tracked component over the orbit


def _flow(problem, x0, T, lam, s: IntegratorSettings, variational: bool):
    """The integrator's flow (a plain tuple with the fields of ``railhopf.compiled.integrator.Flow``):
    the problem's own flow kernel when it has one, else the compiled engine's."""
    V, p = problem.evaluate_at(lam)
    c = _COUNTS
    if variational:
        c.variational = getattr(c, "variational", 0) + 1
    else:
        c.plain = getattr(c, "plain", 0) + 1
    T = float(T)
    x0 = np.ascontiguousarray(x0, dtype=np.float64)
    rest = (T, float(V), p, s.rtol, s.atol, min(1e-3, T / 100.0), T / 8.0, s.max_steps, True, variational)
    fn = problem.flow if problem.flow is not None else _FLOW
    if fn is not None:
        return tuple(fn(problem.model, x0, *rest))
    eng = problem.__dict__.get("_engine")
    if eng is None:
        from ..compiled.engines import engine

        eng = engine(problem.model)
        object.__setattr__(problem, "_engine", eng)
    return eng.loop.flow(*eng.args, x0, *rest)


def _invalid(problem) -> ShootingEval:
    d, nan = problem.dim, float("nan")
    return ShootingEval(False, -1, np.full(d + 1, np.inf), np.full((d + 1, d + 2), nan), np.full((d, d), nan),
                        np.full(d, nan), nan, nan, 0, 0, 0, np.full((problem.model.tracked.size, 2), nan))


def evaluate(problem, z, settings: IntegratorSettings, jacobian: bool = True) -> ShootingEval:
    """Residual (and Jacobian) of the shooting problem at z = (x0, T, lam)."""
    d = problem.dim
    z = np.asarray(z, float)
    T = float(z[d])
    lam = float(z[d + 1])
    if not (T > 0 and math.isfinite(float(z.sum()))):
        return _invalid(problem)
    x0 = z[:d].copy()
    code, xT, Phi, dxdV, ymax, ymin, nacc, nrej, nrhs, nsw, tail = _flow(problem, x0, T, lam, settings, jacobian)
    xT = np.asarray(xT)
    r = np.empty(d + 1)
    r[:d] = xT - x0
    r[d] = x0[problem.phase_index]
    ok = int(code) == 0 and math.isfinite(float(xT.sum()))
    J = np.zeros((d + 1, d + 2))
    Phi = np.asarray(Phi)
    if jacobian and ok:
        J[:d, :d] = Phi
        J[range(d), range(d)] -= 1.0
        J[:d, d] = problem.vector_field(xT, lam)
        if problem.is_speed:
            J[:d, d + 1] = dxdV
        else:
            h = 1e-6 * max(abs(lam), 1e-12)
            outp = _flow(problem, x0, T, lam + h, settings, False)
            outm = _flow(problem, x0, T, lam - h, settings, False)
            nrhs += int(outp[8]) + int(outm[8])
            J[:d, d + 1] = (np.asarray(outp[1]) - np.asarray(outm[1])) / (2 * h)
        J[d, problem.phase_index] = 1.0
        ok = math.isfinite(float(J.sum()))
    return ShootingEval(bool(ok), int(code), r, J, Phi, xT, float(ymax), float(ymin), int(nrhs), int(nacc + nrej),
                        int(nsw), np.asarray(tail))


def integrate(problem, x0, duration: float, lam: float, settings: IntegratorSettings):
    """Plain flow (no variational equations) for ``duration`` [s]: (ok, x_end, y_max, y_min)."""
    res = _flow(problem, x0, duration, lam, settings, False)
    code, xT, ymax, ymin = res[0], res[1], res[4], res[5]
    return int(code) == 0, np.array(xT), float(ymax), float(ymin)


__all__ = [
    "set_flow", "flow_counts", "IntegratorSettings", "settings_of", "ShootingEval", "evaluate", "integrate",
]
