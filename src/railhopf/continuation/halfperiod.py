"""Symmetric cycles and their half-period equations (a second discretisation of the same cycles).

A model may declare a reflection S (diagonal, S^2 = I) with f(S x) = S f(x). A cycle x(t) of
period T is spatio-temporally symmetric when x(t + T/2) = S x(t) (the hunting of a vehicle on
straight track, S = -I), pointwise symmetric when S x(t) = x(t) (Kuznetsov 2004, Sect. 7.4).

A spatio-temporally symmetric cycle solves the half-period equations

    S phi(T/2; x0, lam) - x0 = 0,   x0[k] = 0,

whose solutions are the symmetric cycles only: a symmetry-breaking pitchfork is a regular point
of them, where the full-period shooting equations have a second branch through it. The
monodromy is H^2, H = S dphi(T/2)/dx0 the half-period map. This module evaluates these
equations (:func:`half_eval`, and the full-period view of a symmetric cycle from them,
:func:`full_period_eval`); ``po.half_period.HalfPeriod`` is their discretisation, on which a
branch is followed when its start was corrected on them (``ContinuationOptions.symmetric``).
``switching`` uses :func:`cycle_symmetry` to find the direction of the asymmetric branch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .shooting import ShootingEval, _flow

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


@dataclass
class HalfEval:
    """One evaluation of the half-period equations at z = (x0, T, lam): the residual
    [S phi(T/2) - x0, x0[k]] and, from a variational flow, its Jacobian (d+1, d+2) and the
    half-period map H = S dphi(T/2)/dx0 (else None). ``flow`` is the integrator's tuple over T/2
    (None when the period was not positive); ``status_code`` that of ``shooting.ShootingEval``."""

    ok: bool
    status_code: int
    residual: np.ndarray
    jacobian: np.ndarray | None
    half_map: np.ndarray | None
    flow: tuple | None
    n_rhs: int


def half_eval(problem, z, settings, variational: bool) -> HalfEval:
    """One flow over T/2 from x0 and the half-period residual (with ``variational`` also its
    Jacobian and H). A period that is not positive, a failed integration or a non-finite
    residual is an evaluation that is not ``ok`` (and counts no right-hand sides)."""
    d, k = problem.dim, problem.phase_index
    Sm = np.asarray(problem.symmetry, float)
    x0, T, lam = np.asarray(z[:d], float), float(z[d]), float(z[d + 1])
    if not T > 0:
        return HalfEval(False, -1, np.full(d + 1, np.inf), None, None, None, 0)
    out = _flow(problem, x0, 0.5 * T, lam, settings, variational)
    if int(out[0]) != 0:
        return HalfEval(False, int(out[0]), np.full(d + 1, np.inf), None, None, out, 0)
    xh = np.asarray(out[1])
    r = np.concatenate([Sm * xh - x0, [x0[k]]])
    if not np.all(np.isfinite(r)):
        return HalfEval(False, -1, r, None, None, out, 0)
    if not variational:
        return HalfEval(True, 0, r, None, None, out, int(out[8]))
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
    return HalfEval(True, 0, r, J, H, out, int(out[8]))


def full_period_eval(problem, z, half: HalfEval) -> ShootingEval:
    """The full-period shooting evaluation of a symmetric cycle from its half-period evaluation
    ``half`` (from :func:`half_eval` with the variational equations), by the symmetry: the
    flow from x(T/2) = S x0 + e is S phi(T/2) S applied to it, so

        monodromy = H H,   d x(T)/d lam = S Phi S v + S v  (v = d x(T/2)/d lam),
        x(T) = S x(T/2) + S Phi S e  (to first order in the half-period residual e),

    and the extremes over the period are those of the first half and their mirror images
    (S = -1 swaps a component's max and -min). Equal to a full-period variational flow to the
    integrator's accuracy (test), at half its cost."""
    out, J, H = half.flow, half.jacobian, half.half_map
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


__all__ = ["SYMMETRY_TOL", "cycle_symmetry", "HalfEval", "half_eval", "full_period_eval"]
