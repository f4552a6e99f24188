"""Newton's method on the bordered equations of a periodic-orbit discretisation.

The equations F(w) = 0 of a discretisation (``po``: single shooting, d + 1 equations in the
d + 2 unknowns z = (x0, T, lam); multiple shooting; the half-period equations of a symmetric
cycle) are closed by one *linear* extra equation c . z = b: the pseudo-arclength plane
(t . (z - z_k) = ds, palc.py), a fixed amplitude x0[0] = eps (the start at a Hopf point) or a
fixed parameter lam = lam0 (a single cycle). Everything is solved in scaled variables
(the unknowns divided by the discretisation's ``z_scale``) so that a tolerance means the same
for y [m], T [s] and V [m/s]. The one exact and the one quasi-Newton (Broyden) iteration here
see a discretisation only through its protocol (``po.base.Discretisation``).

Convergence: the scaled Newton update is below ``tol`` (infinity norm), or below 1e3 tol and no
longer shrinking (the integrator's noise floor, reached for unstable cycles whose large
multipliers amplify the integration error). The point is then
evaluated once more, so that the monodromy matrix, the extrema of y and the Jacobian returned
belong to the converged point itself (Floquet multipliers and tangents are computed from them).

Floquet check (``trivial_tol``): the trivial multiplier of a converged point is 1 only at the
periodic orbit itself, and near a grazing of a stiff contact it moves by ~1e4 per unit of the
scaled update, so a point within ``tol`` of the orbit (or taken for the noise floor while the
updates still contract linearly) can be off by 1e-6 ... 1e-3. Such a point gets further exact
Newton iterations while their updates keep contracting (:func:`refine`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..compiled.linalg import solve as _kernel_solve
from ..simulation.options import status_from_code
from .floquet import floquet_multipliers
from .shooting import ShootingEval


def _solve(M, r):
    """The bordered system M x = r (compiled elimination; LinAlgError for a singular M, as numpy)."""
    x = _kernel_solve(np.ascontiguousarray(M, dtype=np.float64), np.ascontiguousarray(r, dtype=np.float64))
    if not np.isfinite(x).all():
        raise np.linalg.LinAlgError("singular bordered Jacobian")
    return x


@dataclass
class NewtonResult:
    """A corrector's result: the cycle z = (x0, T, lam), whether it converged, the iterations and
    right-hand-side evaluations spent, the reason of a failure, and ``ev``, the full-period
    evaluation of the cycle (monodromy, extremes; None where a failed discretisation has none).

    ``disc`` is the discretisation that corrected it and ``disc_ev`` that discretisation's own
    evaluation at the accepted cycle (None on failure): its ``jacobian``, of the discretisation's
    equations in z, gives the branch's tangent and the next corrector's start."""

    z: np.ndarray
    converged: bool
    iterations: int
    ev: ShootingEval | None
    n_rhs: int
    reason: str = ""
    disc: object = None
    disc_ev: object = None


def residual_scale(problem) -> np.ndarray:
    return problem.residual_scale


def scaled_jacobian(problem, J: np.ndarray) -> np.ndarray:
    """dR/dw with R = F / residual_scale and w = z / z_scale (``problem``: a CycleProblem or a
    discretisation, anything with the two scales; so are the ``problem`` of the helpers below)."""
    return (J / problem.residual_scale[:, None]) * problem.z_scale[None, :]


def bordered_matrix(problem, J: np.ndarray, c) -> np.ndarray:
    """[J_w; c_w]: the scaled Jacobian of the equations (``J`` unscaled: the shooting equations,
    the multiple-shooting or the half-period ones) bordered by the scaled extra equation c . z = b."""
    return np.vstack([scaled_jacobian(problem, J), (np.asarray(c, float) * problem.z_scale)[None, :]])


def bordered_update(problem, J: np.ndarray, r: np.ndarray, z, c, b: float):
    """The bordered matrix of the equations with Jacobian ``J`` and residual ``r`` (unscaled) at
    z and the Newton update there: (M, dw), dw None when M is singular."""
    M = bordered_matrix(problem, J, c)
    try:
        return M, quasi_update(M, r / problem.residual_scale, c, z, b)
    except np.linalg.LinAlgError:
        return M, None


def _exact_update(disc, e, w, c, b: float):
    """:func:`bordered_update` of a variational evaluation ``e`` of ``disc`` at w."""
    return bordered_update(disc, e.jacobian, e.residual, w, c, b)


def quasi_update(M: np.ndarray, R: np.ndarray, c, z, b: float) -> np.ndarray:
    """The (scaled) update from the bordered matrix M and the scaled residual R at z
    (LinAlgError when M is singular)."""
    return _solve(M, -np.concatenate([R, [c @ z - b]]))


def broyden_update(M: np.ndarray, R: np.ndarray, R_prev: np.ndarray, dw: np.ndarray) -> None:
    """Broyden's ("good") rank-one update, in place, of the equations' rows of the bordered
    matrix M (the border row c is exact) after the step dw changed the scaled residual from
    R_prev to R: afterwards M_rows dw = R - R_prev."""
    m = R.size
    y = R - R_prev - M[:m] @ dw
    M[:m] += np.outer(y, dw) / (dw @ dw)


def broyden_step(M: np.ndarray, R: np.ndarray, R_prev, dw, c, z, b: float, max_update: float):
    """One quasi-Newton step on the bordered matrix M at the scaled residual R: Broyden's update
    of M from the previous step (R_prev, dw; none on the first) and the scaled update solved from
    it. Returns (update, its max-norm), or None when M is singular or the update is not finite or
    exceeds ``max_update`` (the quasi-Newton iterations stop there)."""
    if R_prev is not None:
        broyden_update(M, R, R_prev, dw)
    try:
        dw_new = quasi_update(M, R, c, z, b)
    except np.linalg.LinAlgError:
        return None
    step = float(np.max(np.abs(dw_new)))
    if not np.isfinite(step) or step > max_update:
        return None
    return dw_new, step


def at_noise_floor(step: float, prev_step: float, tol: float) -> bool:
    """An exact Newton update that has stopped shrinking quadratically while already small: the
    integrator's noise, which the iterations cannot get below (unstable cycles with large
    multipliers amplify the integration error)."""
    return step < 1e3 * tol and step > 0.25 * prev_step


def quasi_stalled(step: float, ratio: float, tol: float, it: int) -> bool:
    """Quasi-Newton updates that contract by less than half while already small: a stall at the
    noise floor (taken only when a variational check follows)."""
    return it >= 3 and step < 1e2 * tol and ratio > 0.5


def trivial_error(ev: ShootingEval) -> float:
    """|mu_trivial - 1| of a variational evaluation (nan without a monodromy matrix)."""
    d = ev.monodromy.shape[0]
    if not np.all(np.isfinite(ev.monodromy)):
        return float("nan")
    return floquet_multipliers(ev.monodromy, ev.jacobian[:d, d]).trivial_error


def _accepted(disc, w, iterations: int, e, n_rhs: int) -> NewtonResult:
    """The converged result at w from the discretisation's variational evaluation ``e`` there."""
    ev = disc.cycle(w, e)
    if not ev.ok:
        return NewtonResult(disc.point(w), False, iterations, ev, n_rhs, "non-finite full-period evaluation", disc)
    return NewtonResult(disc.point(w), True, iterations, ev, n_rhs, "", disc, disc.local(e, ev))


def _failed(disc, w, iterations: int, e, n_rhs: int, reason: str) -> NewtonResult:
    return NewtonResult(disc.point(w), False, iterations, disc.as_eval(e) if e is not None else None, n_rhs, reason,
                        disc)


def _integration_failed(disc, e) -> str:
    return f"integration failed{disc.where}: {_flow_message(e.status_code)}"


def refine(disc, res: NewtonResult, c, b: float, trivial_tol: float | None, max_iter: int = 8) -> NewtonResult:
    """Exact Newton iterations beyond convergence for a point that fails the Floquet check.

    A converged ``res`` whose trivial multiplier is farther than ``trivial_tol`` from 1 is not yet
    the periodic orbit to the accuracy its monodromy needs: its exact update (from the evaluation
    it already has) is applied and the point re-evaluated, as long as the updates shrink at least
    by half (below that they are the integrator's noise, and more iterations cannot help) and the
    check still fails, at most ``max_iter`` times. Returns the point with the smallest update
    (``res`` itself when none improved), with the flows and iterations spent counted.
    """
    if (trivial_tol is None or not res.converged or res.ev is None
            or not trivial_error(res.ev) > trivial_tol):  # (nan: no monodromy, nothing to check)
        return res
    S = disc.z_scale
    c = disc.border(np.asarray(c, float))
    _, dw = _exact_update(disc, res.disc_ev, disc.unknowns(res.z), c, b)
    if dw is None or not np.all(np.isfinite(dw)):
        return res
    best, best_step = res, float(np.max(np.abs(dw)))
    n_rhs, iterations = res.n_rhs, res.iterations
    for _ in range(max_iter):
        w = disc.unknowns(best.z) + dw * S
        e = disc.evaluate(w, True)
        n_rhs += e.n_rhs
        iterations += 1
        if not e.ok:
            break
        _, dw_new = _exact_update(disc, e, w, c, b)
        if dw_new is None:
            break
        step = float(np.max(np.abs(dw_new)))
        if not step <= 0.5 * best_step:
            break
        best, best_step, dw = _accepted(disc, w, iterations, e, n_rhs), step, dw_new
        if trivial_error(best.ev) <= trivial_tol:
            break
    return NewtonResult(best.z, True, iterations, best.ev, n_rhs, best.reason, best.disc, best.disc_ev)


def newton(disc, z0, c, b: float, *, tol: float = 1e-9, max_iter: int = 10, max_update: float = 2.0,
           trivial_tol: float | None = None, stall: bool = True) -> NewtonResult:
    """Solve the equations of ``disc`` and c . z = b from the cycle z0 by exact Newton (then
    :func:`refine` with ``trivial_tol``).

    Parameters
    ----------
    disc : po.base.Discretisation   the equations (and the integrator settings of their flows)
    z0 : ndarray (d+2,)  initial guess (x0, T, lam)
    c : ndarray (d+2,), b : float   the linear extra equation c . z = b (unscaled)
    tol : float   scaled update tolerance (infinity norm)
    max_iter : int   linear solves allowed
    max_update : float   a scaled update larger than this is taken as divergence
    stall : bool   an update that stops shrinking quadratically while already small counts as
        converged (the integrator's noise floor; unstable cycles with large multipliers amplify
        the integration error and cannot reach tol)

    Returns
    -------
    NewtonResult (``converged`` False with a ``reason`` on failure; never raises for that).
    """
    res = _newton(disc, z0, c, b, tol=tol, max_iter=max_iter, max_update=max_update, stall=stall)
    return refine(disc, res, c, b, trivial_tol, max_iter)


def _newton(disc, z0, c, b: float, *, tol: float, max_iter: int, max_update: float, stall: bool) -> NewtonResult:
    S = disc.z_scale
    w = disc.unknowns(z0)
    c = disc.border(np.asarray(c, float))
    n_rhs = 0
    e = None
    prev_step = np.inf
    for it in range(max_iter + 1):
        e = disc.evaluate(w, True)
        n_rhs += e.n_rhs
        if not e.ok:
            return _failed(disc, w, it, e, n_rhs, _integration_failed(disc, e))
        if it == max_iter:
            break
        _, dw = _exact_update(disc, e, w, c, b)
        if dw is None:
            return _failed(disc, w, it, e, n_rhs, "singular bordered Jacobian")
        if not np.all(np.isfinite(dw)):
            return _failed(disc, w, it, e, n_rhs, "non-finite Newton update")
        step = float(np.max(np.abs(dw)))
        if step > max_update:
            return _failed(disc, w, it, e, n_rhs, f"Newton update {step:.3g} (scaled) too large")
        w = w + dw * S
        noise_floor = stall and it >= 2 and at_noise_floor(step, prev_step, tol)
        prev_step = step
        if step < tol or noise_floor:
            e = disc.evaluate(w, True)
            n_rhs += e.n_rhs
            if not e.ok:
                return _failed(disc, w, it + 1, e, n_rhs, _integration_failed(disc, e))
            return _accepted(disc, w, it + 1, e, n_rhs)
    return _failed(disc, w, max_iter, e, n_rhs, f"no convergence in {max_iter} iterations")


def newton_reuse(disc, z0, c, b: float, J0: np.ndarray | None, *, tol: float = 1e-9, max_iter: int = 10,
                 max_update: float = 2.0, check: bool = True, restarts: int = 0, refresh: bool = True,
                 carry_floor: bool = True, trivial_tol: float | None = None) -> NewtonResult:
    """Solve the equations of ``disc`` and c . z = b from z0, reusing the Jacobian ``J0`` of a
    nearby point (then :func:`refine` with ``trivial_tol``).

    Quasi-Newton phase: every iteration costs one *plain* flow (no variational equations, ~3-4x
    cheaper), the bordered matrix starts from ``J0`` and is improved by Broyden's ("good")
    rank-one update of its equations' rows after each step (the border row c is exact). When the
    scaled update is below ``tol`` (or stalls at the integrator's noise floor), the point is
    evaluated once with the variational equations; the exact Newton update there is the
    convergence check (below ``tol``: accepted, and the monodromy matrix and the Jacobian
    returned belong to the accepted point). Otherwise, or if the quasi-Newton phase does not
    converge in ``max_iter`` flows, exact Newton iterations (each a variational flow) take over
    from the last iterate; without ``J0`` only those run.

    ``refresh``: a quasi-Newton phase that contracts slowly (the reused Jacobian is too far off)
    gets the exact Jacobian of one variational flow at its iterate, once, before Broyden goes on.

    ``restarts`` > 0: when the variational check does not confirm convergence, take its exact
    Newton update and go back to quasi-Newton iterations from that exact Jacobian, up to
    ``restarts`` times, before exact Newton takes over. For a model whose variational flow costs
    tens of plain ones (a vehicle: 66 + 66^2 equations, the Jacobian by complex steps) this
    spends plain flows where exact Newton would spend variational ones.

    ``carry_floor``: the exact phase goes on from the quasi-Newton phase's last update, so a
    quasi-Newton stall at the noise floor and a first exact update that does not shrink below it
    count as converged; without it the exact phase starts its own history (the noise floor only
    from its third update on).

    Parameters and return as :func:`newton`; ``J0`` is the unscaled Jacobian of the equations of
    ``disc`` at a point close to the solution (e.g. the previous cycle of the branch).
    ``check=False``: return the quasi-Newton result as it is, with the *plain* evaluation of its
    last iterate (no monodromy; for iterations that only need the cycle itself, such as the
    location of grazing, whose test function is the cycle's amplitude). Should the quasi-Newton
    phase stall, the exact iterations still take over (and their evaluation has the monodromy).
    """
    res = _newton_reuse(disc, z0, c, b, J0, tol=tol, max_iter=max_iter, max_update=max_update, check=check,
                        restarts=restarts, refresh=refresh, carry_floor=carry_floor)
    return refine(disc, res, c, b, trivial_tol, max_iter)


def _newton_reuse(disc, z0, c, b: float, J0, *, tol: float, max_iter: int, max_update: float, check: bool,
                  restarts: int, refresh: bool, carry_floor: bool) -> NewtonResult:
    S = disc.z_scale
    Sr = disc.residual_scale
    w = disc.unknowns(z0)
    c = disc.border(np.asarray(c, float))
    n_rhs = 0
    prev_step = np.inf
    floor = False
    it = 0
    if J0 is not None:
        M = bordered_matrix(disc, J0, c)
        R_prev = None
        dw = None
        refreshes = 0
        budget = max_iter
        while True:
            while it < budget:
                it += 1
                e = disc.evaluate(w, False)
                n_rhs += e.n_rhs
                if not e.ok:
                    break
                R = e.residual / Sr
                bs = broyden_step(M, R, R_prev, dw, c, w, b, max_update)
                if bs is None:
                    break
                dw_new, step = bs
                w = w + dw_new * S
                R_prev, dw = R, dw_new
                ratio = step / prev_step if np.isfinite(prev_step) else 1.0
                # (a stall is only taken for the noise floor when the variational check follows)
                noise_floor = check and quasi_stalled(step, ratio, tol, it)
                prev_step = step
                # the update to come is about ratio * step (superlinear convergence): stop when that is
                # below tol; the variational evaluation below checks it
                if step < tol or step * min(ratio, 1.0) < tol or noise_floor:
                    floor = noise_floor
                    if not check:
                        e = disc.evaluate(w, False)
                        return NewtonResult(disc.point(w), e.ok, it, disc.as_eval(e), n_rhs + e.n_rhs,
                                            "" if e.ok else "integration failed", disc)
                    break
                if refresh and ratio > 0.5 and it >= 2 and check:
                    # slow contraction: the reused Jacobian is too far off. Refresh it once with a
                    # variational flow at the current iterate (then Broyden again), else the exact
                    # phase (without the check, the plain iterations go on: Broyden catches up)
                    if refreshes >= 1:
                        break
                    refreshes += 1
                    ej = disc.evaluate(w, True)
                    n_rhs += ej.n_rhs
                    if not ej.ok:
                        break
                    M, dw_new = _exact_update(disc, ej, w, c, b)
                    R_prev, dw, prev_step = None, None, np.inf
                    if dw_new is None:
                        break
                    step = float(np.max(np.abs(dw_new)))
                    if not np.isfinite(step) or step > max_update:
                        break
                    if step < tol:
                        return _accepted(disc, w, it, ej, n_rhs)
                    w = w + dw_new * S
                    prev_step = step
            if restarts <= 0 or not check:
                break
            # the check as a restart point: exact update, then quasi-Newton again from its Jacobian
            e = disc.evaluate(w, True)
            n_rhs += e.n_rhs
            if not e.ok:
                break
            Mx, dw_x = _exact_update(disc, e, w, c, b)
            if dw_x is None:
                break
            step = float(np.max(np.abs(dw_x)))
            if step < tol or (floor and at_noise_floor(step, prev_step, tol)):
                return _accepted(disc, w, it, e, n_rhs)
            if not np.isfinite(step) or step > max_update:
                break
            restarts -= 1
            w = w + dw_x * S
            M = Mx
            R_prev, dw, prev_step, floor = None, None, step, False
            budget = it + max_iter
    if not carry_floor:
        prev_step, floor = np.inf, False
    # exact phase: variational flows; the first one checks the quasi-Newton result
    e = None
    for k in range(max_iter + 1):
        e = disc.evaluate(w, True)
        n_rhs += e.n_rhs
        if not e.ok:
            return _failed(disc, w, it + k, e, n_rhs, _integration_failed(disc, e))
        _, dw = _exact_update(disc, e, w, c, b)
        if dw is None:
            return _failed(disc, w, it + k, e, n_rhs, "singular bordered Jacobian")
        step = float(np.max(np.abs(dw)))
        if not np.isfinite(step):
            return _failed(disc, w, it + k, e, n_rhs, "non-finite Newton update")
        if step < tol or ((floor or k >= 2) and at_noise_floor(step, prev_step, tol)):
            return _accepted(disc, w, it + k, e, n_rhs)
        if step > max_update:
            return _failed(disc, w, it + k, e, n_rhs, f"Newton update {step:.3g} (scaled) too large")
        if k == max_iter:
            break
        w = w + dw * S
        prev_step = step
    return _failed(disc, w, it + max_iter, e, n_rhs, f"no convergence in {max_iter} iterations")


def tangent(problem, J: np.ndarray, t_prev: np.ndarray) -> np.ndarray:
    """Unit tangent (scaled variables) of the solution curve at a point with shooting Jacobian J,
    oriented along ``t_prev`` (solves [J_w; t_prev^T] t = [0; 1])."""
    Jw = scaled_jacobian(problem, J)
    M = np.vstack([Jw, t_prev[None, :]])
    rhs = np.zeros(M.shape[0])
    rhs[-1] = 1.0
    t = _solve(M, rhs)
    return t / np.linalg.norm(t)


def null_tangent(problem, J: np.ndarray) -> np.ndarray:
    """Unit null vector of the scaled Jacobian (orientation arbitrary): the last right singular vector."""
    _, _, vt = np.linalg.svd(scaled_jacobian(problem, J))
    return vt[-1] / np.linalg.norm(vt[-1])


def _flow_message(code: int) -> str:
    """The message of an integrator status code (-1: the shooting unknowns themselves were invalid)."""
    if code < 0:
        return "non-finite unknowns or a period <= 0"
    return status_from_code(code).value


__all__ = [
    "NewtonResult", "residual_scale", "scaled_jacobian", "bordered_matrix", "bordered_update", "quasi_update",
    "broyden_update", "broyden_step", "at_noise_floor", "quasi_stalled", "trivial_error", "refine", "newton",
    "newton_reuse", "tangent",
    "null_tangent",
]
