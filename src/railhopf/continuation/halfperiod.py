"""Symmetric cycles and their half-period equations (a second discretisation of the same cycles).

A model may declare a reflection S (diagonal, S^2 = I) with f(S x) = S f(x). A cycle x(t) of
period T is spatio-temporally symmetric when x(t + T/2) = S x(t) (the hunting of a vehicle on
straight track, S = -I), pointwise symmetric when S x(t) = x(t) (Kuznetsov 2004, Sect. 7.4).

A spatio-temporally symmetric cycle solves the half-period equations

    S phi(T/2; x0, lam) - x0 = 0,   x0[k] = 0,

whose solutions are the symmetric cycles only: a symmetry-breaking pitchfork is a regular point
of them, where the full-period shooting equations have a second branch through it. The
monodromy is H^2, H = S dphi(T/2)/dx0 the half-period map. ``palc`` follows a branch on these
equations when its start was corrected on them (``ContinuationOptions.symmetric``); ``switching``
uses :func:`cycle_symmetry` to find the direction of the asymmetric branch.
"""

from __future__ import annotations

import numpy as np

from .newton import (
    NewtonResult,
    at_noise_floor,
    bordered_matrix,
    bordered_update,
    broyden_step,
    quasi_stalled,
)
from .shooting import ShootingEval, _flow, settings_of

#: relative mismatch below which a cycle counts as symmetric (the integrator's rtol is 1e-10)
SYMMETRY_TOL = 1e-6


def _mismatch(problem, a, b) -> float:
    """Largest scaled difference between two states."""
    return float(np.max(np.abs((np.asarray(a) - np.asarray(b)) / np.asarray(problem.x_scale, float))))


def cycle_symmetry(problem, z, settings, variational: bool = False):
    """The symmetry of the cycle z = (x0, T, lam) under the model's S: ('spatio-temporal', H) with
    the half-period map H = S Phi(T/2), ('pointwise', None), or ('none', None). H is only
    computed with ``variational`` (one variational flow over T/2)."""
    sym = problem.symmetry
    if sym is None:
        return "none", None
    S = np.asarray(sym, float)
    d = problem.dim
    x0, T, lam = np.asarray(z[:d], float), float(z[d]), float(z[d + 1])
    # a cycle is only as symmetric as it is accurate: the car's (rtol 1e-8, Newton 1e-7) maps
    # onto its mirror image to 1.5e-6..3.8e-6 of the scales
    tol = max(SYMMETRY_TOL, 1e3 * settings.rtol)
    if _mismatch(problem, S * x0, x0) < tol:
        return "pointwise", None
    out = _flow(problem, x0, 0.5 * T, lam, settings, variational)
    if int(out[0]) != 0:
        return "none", None
    if _mismatch(problem, np.asarray(out[1]), S * x0) < tol:
        return "spatio-temporal", (S[:, None] * np.asarray(out[2]) if variational else None)
    return "none", None


def _half_flow(problem, z, settings, variational: bool):
    """One flow over T/2 from x0 and the half-period residual [S phi(T/2) - x0, x0[k]] (and with
    ``variational`` its Jacobian, (d+1, d+2), and H = S dphi(T/2)/dx0). Returns (flow tuple,
    residual, J, H) or None when the period is not positive or the integration fails."""
    d, k = problem.dim, problem.phase_index
    Sm = np.asarray(problem.symmetry, float)
    x0, T, lam = np.asarray(z[:d], float), float(z[d]), float(z[d + 1])
    if not T > 0:
        return None
    out = _flow(problem, x0, 0.5 * T, lam, settings, variational)
    if int(out[0]) != 0:
        return None
    xh = np.asarray(out[1])
    r = np.concatenate([Sm * xh - x0, [x0[k]]])
    if not np.all(np.isfinite(r)):
        return None
    if not variational:
        return out, r, None, None
    H = Sm[:, None] * np.asarray(out[2])
    J = np.zeros((d + 1, d + 2))
    J[:d, :d] = H - np.eye(d)
    J[:d, d] = 0.5 * Sm * problem.vector_field(xh, lam)
    if problem.is_speed:
        J[:d, d + 1] = Sm * np.asarray(out[3])
    else:
        h = 1e-6 * max(abs(lam), 1e-12)
        xp = np.asarray(_flow(problem, x0, 0.5 * T, lam + h, settings, False)[1])
        xm = np.asarray(_flow(problem, x0, 0.5 * T, lam - h, settings, False)[1])
        J[:d, d + 1] = Sm * (xp - xm) / (2 * h)
    J[d, k] = 1.0
    return out, r, J, H


def full_period_eval(problem, z, half) -> ShootingEval:
    """The full-period shooting evaluation of a symmetric cycle from its half-period flow
    ``half`` (from :func:`_half_flow` with the variational equations), by the symmetry: the
    flow from x(T/2) = S x0 + e is S phi(T/2) S applied to it, so

        monodromy = H H,   d x(T)/d lam = S Phi S v + S v  (v = d x(T/2)/d lam),
        x(T) = S x(T/2) + S Phi S e  (to first order in the half-period residual e),

    and the extremes over the period are those of the first half and their mirror images
    (S = -1 swaps a component's max and -min). Equal to a full-period variational flow to the
    integrator's accuracy (test), at half its cost."""
    out, r, J, H = half
    d = problem.dim
    Sm = np.asarray(problem.symmetry, float)
    x0, lam = np.asarray(z[:d], float), float(z[d + 1])
    xh, Phi, dxdV = np.asarray(out[1]), np.asarray(out[2]), np.asarray(out[3])
    SPS = Sm[:, None] * Phi * Sm[None, :]
    e = xh - Sm * x0
    xT = Sm * xh + SPS @ e
    M = H @ H
    Jf = np.zeros((d + 1, d + 2))
    Jf[:d, :d] = M - np.eye(d)
    Jf[:d, d] = problem.vector_field(xT, lam)
    if problem.is_speed:
        Jf[:d, d + 1] = SPS @ dxdV + Sm * dxdV
    else:  # the half-period column is S v; the full one S Phi S v + S v = (S Phi + I) S v
        Sv = J[:d, d + 1]
        Jf[:d, d + 1] = Sm * (Phi @ Sv) + Sv
    Jf[d, problem.phase_index] = 1.0
    i = problem.lateral_index
    ymax, ymin = float(out[4]), float(out[5])
    if Sm[i] < 0:
        ymax, ymin = max(ymax, -ymin), min(ymin, -ymax)
    tail = np.array(out[10], float)
    St = Sm[np.asarray(problem.model.tracked, int)] if tail.size else np.zeros(0)
    for j in range(tail.shape[0]):
        if St[j] < 0:
            tail[j] = (max(tail[j, 0], -tail[j, 1]), min(tail[j, 1], -tail[j, 0]))
    res = np.concatenate([xT - x0, [x0[problem.phase_index]]])
    ok = bool(np.all(np.isfinite(Jf)) and np.all(np.isfinite(res)))
    return ShootingEval(ok, int(out[0]), res, Jf, M, xT, ymax, ymin, int(out[8]), int(out[6]) + int(out[7]),
                        int(out[9]), tail)


def symmetric_newton(problem, z0, c, b: float, settings, *, tol: float = 1e-9, max_iter: int = 12,
                     max_update: float = 2.0, J0: np.ndarray | None = None) -> NewtonResult:
    """Newton on the half-period equations of a spatio-temporally symmetric cycle,

        S phi(T/2; x0, lam) - x0 = 0,   x0[k] = 0,   c . z = b,

    whose solutions are the symmetric cycles only: a symmetry-breaking pitchfork is a regular
    point of these equations (it is one of the full-period shooting equations, where the plane
    through a neighbour also cuts the asymmetric branch).

    With ``J0`` (the half-period Jacobian of a nearby cycle, e.g. the previous one on the
    branch) the iterations start as quasi-Newton ones: one plain flow over T/2 each, Broyden
    updates of the bordered matrix, as :func:`newton.newton_reuse` on the full period (a
    vehicle's variational flow costs ~40 plain ones). Then exact Newton steps, each a
    variational flow over T/2, whose first one checks the quasi-Newton result. Converged when
    the exact update is below ``tol``, or at the integrator's noise floor (the car's half-period
    map at rtol 1e-8 is reproducible to ~2e-7 of the scales, so its updates stall at ~1e-5
    instead of shrinking below 1e-7). The accepted cycle's full-period evaluation (monodromy,
    multipliers, extremes) comes from its half-period flow (:func:`full_period_eval`); the result
    carries as ``half_jacobian`` the Jacobian of the half-period equations there (d+1 rows, the
    shape of the shooting Jacobian: its tangent is the symmetric branch's, regular at the
    pitchfork) and as ``half_map`` H = S dphi(T/2)/dx0."""
    Sz, Sr = problem.z_scale, problem.residual_scale
    z = np.array(z0, float)
    c = np.asarray(c, float)
    n_rhs = 0
    it = 0
    if J0 is not None:
        B = bordered_matrix(problem, J0, c)
        R_prev = dw = None
        prev_step = np.inf
        while it < max_iter:
            it += 1
            half = _half_flow(problem, z, settings, False)
            if half is None:
                break
            n_rhs += int(half[0][8])
            R = half[1] / Sr
            bs = broyden_step(B, R, R_prev, dw, c, z, b, max_update)
            if bs is None:
                break
            dw_new, step = bs
            z = z + dw_new * Sz
            R_prev, dw = R, dw_new
            ratio = step / prev_step if np.isfinite(prev_step) else 1.0
            prev_step = step
            if step < tol or step * min(ratio, 1.0) < tol or quasi_stalled(step, ratio, tol, it):
                break
    prev_step = np.inf
    for k in range(max_iter + 1):
        half = _half_flow(problem, z, settings, True)
        if half is None:
            return NewtonResult(z, False, it + k, None, n_rhs, "integration failed on the half period")
        n_rhs += int(half[0][8])
        _, r, J, H = half
        _, dw = bordered_update(problem, J, r, z, c, b)
        if dw is None:
            return NewtonResult(z, False, it + k, None, n_rhs, "singular half-period Jacobian")
        step = float(np.max(np.abs(dw)))
        if not np.isfinite(step):
            return NewtonResult(z, False, it + k, None, n_rhs, "non-finite half-period Newton update")
        if step < tol or (k >= 2 and at_noise_floor(step, prev_step, tol)):
            ev = full_period_eval(problem, z, half)
            if not ev.ok:
                return NewtonResult(z, False, it + k, ev, n_rhs, "non-finite full-period evaluation")
            res = NewtonResult(z, True, it + k + 1, ev, n_rhs)
            res.half_jacobian, res.half_map = J, H
            return res
        if step > max_update:
            return NewtonResult(z, False, it + k, None, n_rhs, f"half-period Newton update {step:.3g} (scaled) too large")
        if k == max_iter:
            break
        z = z + dw * Sz
        prev_step = step
    return NewtonResult(z, False, it + max_iter, None, n_rhs, f"no convergence in {max_iter} half-period iterations")


def symmetric_solve(problem, guess, c, b: float, options, *, J0=None, settings=None) -> NewtonResult:
    """:func:`symmetric_newton` with the continuation options' integrator tolerances, Newton
    tolerance and at least 12 iterations (``settings`` overrides the options' tolerances)."""
    return symmetric_newton(problem, guess, c, b, settings or settings_of(options), tol=options.newton_tol,
                            max_iter=max(12, options.newton_max_iter), J0=J0)


def symmetric_corrector(problem, a, s: float, guess, options) -> NewtonResult:
    """The symmetric cycle on the plane t_a . (w - w_a) = s (for locating a branch point on a
    branch of spatio-temporally symmetric cycles)."""
    c = a.t / problem.z_scale
    return symmetric_solve(problem, guess, c, float(c @ a.z + s), options, J0=getattr(a, "half_jacobian", None))


__all__ = ["SYMMETRY_TOL", "cycle_symmetry", "full_period_eval", "symmetric_newton", "symmetric_solve",
           "symmetric_corrector"]
