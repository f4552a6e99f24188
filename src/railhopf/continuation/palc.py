"""Pseudo-arclength continuation (Keller 1977; Seydel 2010, Ch. 4; Doedel's AUTO).

Predictor: a step ds along the unit tangent t_k (scaled variables w = z / z_scale), plus the
curvature term ds^2/2 (t_k - t_{k-1}) / s_{k-1} on a smooth stretch.
Corrector: the corrector of the branch's discretisation (``po``: single or multiple shooting,
the half-period equations), for single shooting the quasi-Newton one of newton.py (plain flows
from the previous cycle's Jacobian extrapolated along the branch, Broyden updates, one
variational flow for the check), on F(w) = 0 together with the plane t_k . (w - w_k) = ds,
which stays regular at a fold of cycles, so the branch turns around folds without any special
treatment. The loop does not know which discretisation it runs on.
Step control: ds grows (at most x2) so that consecutive tangents turn by about half of
``max_angle_rad`` after a corrector of at most ``target_iterations`` + 1 iterations, shrinks
after a slower one, is halved after a failure or when the tangents turn by more than
``max_angle_rad`` (unless the branch between the two cycles is a graph over a dominant state
component: the sharp turn just past a grazing point), and does not grow right after a
rejection. A step rejected past a grazing point is aimed just past it.
The new tangent solves [J_w; t_k^T] t = [0; 1], which keeps the orientation through folds.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..results import Status
from .floquet import FloquetResult, floquet_multipliers
from .newton import NewtonResult, tangent
from .reasons import StopReason
from .shooting import ShootingEval, settings_of


@dataclass
class BranchPoint:
    """A converged cycle on the branch with its tangent (scaled) and Floquet multipliers."""

    z: np.ndarray
    t: np.ndarray
    ev: ShootingEval
    floquet: FloquetResult
    iterations: int
    # the discretisation the cycle's branch is followed on (po), and what the cycle's corrector
    # kept of its own evaluation there (NewtonResult.disc_ev): its Jacobian gives the tangent
    # and the next corrector's start, and the half-period equations keep H = S dphi(T/2)/dx0
    disc: object = None
    disc_ev: object = None

    def lam(self) -> float:
        return float(self.z[-1])

    def period(self) -> float:
        return float(self.z[-2])

    def max_abs_y(self) -> float:
        return max(abs(self.ev.y_max), abs(self.ev.y_min))

    def amplitude_y(self) -> float:
        """Half the lateral channel's peak-to-peak range: the cycle's size about its centre. It is
        max|y| for a cycle symmetric about 0; in a curve the wheelsets' offset is no amplitude
        (an equilibrium there has max|y| = the offset and amplitude 0)."""
        return 0.5 * (self.ev.y_max - self.ev.y_min)


def jacobian_of(res: NewtonResult) -> np.ndarray:
    """The Jacobian whose null space is the branch's tangent: that of the equations the cycle was
    corrected on (the half-period equations' for a symmetric cycle on them, else the shooting
    Jacobian)."""
    return res.disc_ev.jacobian


def make_point(problem, res: NewtonResult, t_prev: np.ndarray | None, t: np.ndarray | None = None,
               disc=None) -> BranchPoint:
    """The branch point of a converged corrector ``res`` (on ``disc``'s branch; default the
    discretisation that corrected it), with its tangent ``t`` (or the one oriented along
    ``t_prev``)."""
    if t is None:
        try:
            t = tangent(problem, jacobian_of(res), t_prev)
        except np.linalg.LinAlgError:
            if t_prev is None:
                raise
            # exactly at a branch point the bordered system is singular and the tangent not
            # unique: the neighbour's stands in
            t = np.asarray(t_prev, float).copy()
    d = res.ev.monodromy.shape[0]
    f_end = res.ev.jacobian[:d, d]  # f(phi(T)) = f(x0) on the cycle: the trivial eigenvector
    return BranchPoint(res.z.copy(), t, res.ev, floquet_multipliers(res.ev.monodromy, f_end), res.iterations,
                       disc if disc is not None else res.disc, res.disc_ev)


def correct(disc, base: BranchPoint, ds: float, options, guess=None, prev: BranchPoint | None = None,
            reuse: bool = True) -> NewtonResult:
    """Corrector on the plane t_base . (w - w_base) = ds from the predictor (or ``guess``), on
    the discretisation ``disc.at(base)`` (the branch's ``disc``, or the one its policy picks
    for the step from ``base``).

    The predictor is the tangent step, plus the curvature term ds^2/2 (t_base - t_prev)/s_prev
    when the previous cycle ``prev`` is given (second-order extrapolation of the branch). With
    ``reuse`` the corrector starts from the base point's Jacobian (plain flows and Broyden
    updates, one variational flow at the end: ``newton.newton_reuse``), extrapolated along the
    branch where the discretisation allows it."""
    problem = disc.problem
    step = disc.at(base)
    S = problem.z_scale
    J0 = base.disc_ev.jacobian
    smooth = False
    if prev is not None:
        s_prev = float(np.linalg.norm((base.z - prev.z) / S))
        smooth = s_prev > 0 and float(base.t @ prev.t) > math.cos(options.max_angle_rad)
    if guess is None:
        z_pred = base.z + ds * base.t * S
        if smooth:
            z_pred = z_pred + 0.5 * ds * ds * (base.t - prev.t) / s_prev * S
    else:
        z_pred = guess
    if smooth and reuse and step.extrapolates:
        # the Jacobian extrapolated linearly along the branch: O(ds^2) off at the predictor
        # instead of O(ds), so the quasi-Newton iterations start closer
        J0 = J0 + (ds / s_prev) * (J0 - prev.disc_ev.jacobian)
    c = base.t / S
    return step.correct(z_pred, c, float(c @ base.z + ds), options, J0=J0 if reuse else None)


@dataclass(frozen=True)
class PalcRun:
    """One run of the continuation: its cycles and how it ended.

    ``stop`` is the stop condition that ended it (status SUCCESS); None when no stop condition
    did: the step fell below ds_min (STEP_TOO_SMALL) or max_points cycles were reached
    (MAX_STEPS), and ``detail`` says where and why (or, for a run the grazing bridge joined, its
    note)."""

    points: list
    status: Status
    stop: StopReason | None
    detail: str
    n_rejected: int
    n_newton: int
    n_rhs: int
    n_multiple: int = 0   # cycles accepted from the multiple-shooting corrector
    max_segments: int = 0

    @property
    def reason(self) -> str:
        """The run's end as ``CycleBranch.stats['end']`` records it: the stop's code, else the detail."""
        return self.stop.code if self.stop is not None else self.detail

    def message(self, lateral: str) -> str:
        """The run's end in words (``lateral``: see :meth:`StopReason.message`)."""
        return self.stop.message(lateral) if self.stop is not None else self.detail


def _stuck_message(problem, base: BranchPoint, res: NewtonResult, options) -> str:
    """Where and why the continuation stopped, and the remedies it did not try itself."""
    lam = base.lam()
    where = (f"{lam * 3.6:.7g} km/h" if problem.is_speed and problem.model.speed_positive
             else f"{problem.param} = {lam:.7g}")
    i = problem.lateral_index
    amp = base.max_abs_y()
    msg = (f"the arclength step fell below ds_min={options.ds_min:g} at {where} (max|{problem.model.lateral}| = "
           f"{amp:.6g}, period {base.period():.6g} s) "
           f"({res.reason or 'the tangent turned by more than max_angle_rad at every step tried'})")
    hints = []
    g = problem.grazing_test(base.ev.tail) if problem._grazing else float("nan")
    if math.isfinite(g) and abs(g) < 1e-3 * problem.x_scale[i]:
        hints.append("the cycle is at a grazing point, where the branch turns sharply for a stiff contact: "
                     f"tighter integrator tolerances (rtol={options.rtol:g} now, try 1e-12) or a start on the "
                     "other side of it (start='simulation' at a speed on the flange-contact branch)")
    if base.floquet.max_modulus > 1e2:
        hints.append(f"the cycle is strongly unstable (largest multiplier {base.floquet.max_modulus:.3g}): "
                     "single shooting amplifies the integration error by it; tighter tolerances help")
    if not hints:
        hints.append(f"a larger max_angle_rad (now {options.max_angle_rad:g}) or newton_max_iter (now "
                     f"{options.newton_max_iter}), or tighter integrator tolerances (rtol={options.rtol:g})")
    return msg + "; not tried: " + "; ".join(hints)


def _graph_step(problem, t_a: np.ndarray, t_b: np.ndarray, least: float = 0.5) -> bool:
    """True when some state component dominates both tangents with the same sign (|t_j| >= least):
    the branch between the two cycles is then a graph over that component, so a corrector on the
    plane cannot have jumped to another branch even though the tangent turned by more than
    max_angle_rad. This lets the continuation pass the sharp turn of the branch just past a
    grazing point (the fold at the flange) in a few steps instead of many tiny ones."""
    for j in range(problem.dim):
        if j != problem.phase_index and t_a[j] * t_b[j] > 0 and min(abs(t_a[j]), abs(t_b[j])) >= least:
            return float(t_a @ t_b) > 0.0
    return False


def _jumped(problem, base: BranchPoint, z_new: np.ndarray, t_new: np.ndarray, ds: float) -> bool:
    """True when the corrector landed much farther from ``base`` than the step ``ds``: on the
    plane t . (w - w_base) = ds the chord to a cycle of the same branch is about ds / cos(a), a
    the angle between the tangents, so a chord beyond 3 ds / max(cos a, 0.1) is another part of
    the solution set met by the plane (measured on the Cooperrider car near its 78.72 m/s fold: a
    corrector from 78.73 m/s converged onto the branch at 79 m/s, with a tangent parallel to
    the base's, and the detection took the two for the ends of a fold)."""
    chord = float(np.linalg.norm((z_new - base.z) / problem.z_scale))
    return chord > 3.0 * abs(ds) / max(float(t_new @ base.t), 0.1)


def run(disc, first: BranchPoint, options, stop) -> PalcRun:
    """Follow the branch from ``first`` along ``first.t`` on the discretisation ``disc`` (``po``)
    until ``stop(point) -> StopReason | None`` returns a reason, the step falls below ``ds_min``
    or ``max_points`` cycles are on the branch. Every cycle of the run carries ``disc``."""
    problem = disc.problem
    pts = [dataclasses.replace(first, disc=disc)]
    ds = options.ds
    cos_max = math.cos(options.max_angle_rad)
    n_rej = n_newton = n_rhs = 0
    i = problem.lateral_index
    S = problem.z_scale
    just_rejected = False
    n_multi = max_seg = 0
    n_folds = 0
    graze = bool(problem._grazing)
    while len(pts) < options.max_points:
        base = pts[-1]
        # towards the equilibrium (amplitude shrinking), at most halve the amplitude per step, so
        # that the branch ends close to the Hopf point rather than jumping through it
        a, ta = base.z[i] / S[i], base.t[i]
        if a * ta < 0:
            ds = max(options.ds_min, min(ds, 0.5 * abs(a / ta)))
        res = correct(disc, base, ds, options, prev=pts[-2] if len(pts) > 1 else None)
        n_newton += res.iterations
        n_rhs += res.n_rhs
        ok = res.converged
        if ok:
            try:
                t_new = tangent(problem, jacobian_of(res), base.t)
            except np.linalg.LinAlgError:
                ok = False
            else:
                ok = bool(np.all(np.isfinite(t_new))) and (float(t_new @ base.t) >= cos_max
                                                            or _graph_step(problem, base.t, t_new))
                ok = ok and not _jumped(problem, base, res.z, t_new, ds)
                # a corrector that collapses onto the equilibrium (x0 = 0 solves the shooting
                # equations for every period) has jumped off the branch: the guard above lets
                # the amplitude at most halve per step
                amp = 0.5 * (res.ev.y_max - res.ev.y_min)
                ok = ok and not amp < 0.25 * base.amplitude_y()
        if not ok:
            n_rej += 1
            just_rejected = True
            ds_try = ds
            ds *= 0.5
            if res.converged and graze:
                # the trial went past a grazing point, where the branch has its sharp turn: aim
                # the next trial just past the grazing point (linear estimate of where the
                # grazing test vanishes), where the branch is still a graph over the amplitude
                g0, g1 = problem.grazing_test(base.ev.tail), problem.grazing_test(res.ev.tail)
                if g0 < 0 < g1:
                    ds = min(ds, ds_try * g0 / (g0 - g1) + 1e-4)
            if ds < options.ds_min:
                return PalcRun(pts, Status.STEP_TOO_SMALL, None, _stuck_message(problem, base, res, options),
                               n_rej, n_newton, n_rhs, n_multi, max_seg)
            continue
        pt = make_point(problem, res, base.t, t_new, disc)
        pts.append(pt)
        seg = res.disc.segments
        if seg:
            n_multi += 1
            max_seg = max(max_seg, seg)
        why = stop(pt)
        if why is not None:
            return PalcRun(pts, Status.SUCCESS, why, "", n_rej, n_newton, n_rhs, n_multi, max_seg)
        if options.max_folds is not None and t_new[-1] * base.t[-1] < 0:
            n_folds += 1
            if n_folds >= options.max_folds:
                return PalcRun(pts, Status.SUCCESS, StopReason.FOLD_LIMIT, "", n_rej, n_newton, n_rhs, n_multi,
                               max_seg)
        # the quasi-Newton corrector spends one more (cheap) flow than exact Newton would; the
        # tangent angle sets the step where the branch curves (aim at half the largest angle)
        target = options.target_iterations + 1
        angle = math.acos(min(1.0, float(t_new @ base.t)))
        if res.iterations <= target:
            factor = min(2.0, 0.5 * options.max_angle_rad / max(angle, 1e-12))
        else:
            factor = target / res.iterations
        if just_rejected:  # the step was just cut: do not grow it straight back into the failure
            factor = min(factor, 1.0)
        just_rejected = False
        ds = min(options.ds_max, ds * max(0.5, factor))
    return PalcRun(pts, Status.MAX_STEPS, None, f"max_points={options.max_points} cycles reached", n_rej, n_newton,
                   n_rhs, n_multi, max_seg)


__all__ = [
    "BranchPoint", "settings_of", "jacobian_of", "make_point", "correct", "PalcRun", "run",
]
