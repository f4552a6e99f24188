"""Detection and location of special points between consecutive cycles of a branch.

Each kind has a test function g(point) that changes sign at the special point:

    fold             the parameter component of the unit tangent, dlam/ds
    period_doubling  prod (mu_i + 1) over the nontrivial Floquet multipliers
    neimark_sacker   prod over i < j of (mu_i mu_j - 1) over the nontrivial multipliers
                     (continuous where two real multipliers meet and turn complex; a sign change
                     counts only where a complex multiplier crosses the unit circle by more than
                     the monodromy's accuracy)
    branch_point     prod (mu_i - 1) over the nontrivial Floquet multipliers (a multiplier
                     crossing +1; only where the fold test keeps its sign: the symmetry-breaking
                     pitchfork of cycles of a model with a symmetry); on symmetric cycles
                     followed on their half-period equations prod (nu_i + 1) over the
                     eigenvalues of the half-period map (a nu crossing -1), fold or not
    grazing          the largest overlap of the cycle with a grazing surface of the model (for
                     the survey wheelset max|y| - delta: the cycle first touches the flange). The
                     Jacobian of the vector field jumps there (Kr switches on), so the branch has
                     a kink in its slope; smooth continuation codes, which see no singularity,
                     cannot flag it.
    bound            lam - lam_bound (the end of the requested parameter range)

Location: the Illinois variant of regula falsi on the arclength s of the plane
t_k . (w - w_k) = s between the bracketing cycles k and k+1 (for a fold: on a component of z
that is monotone across it, usually the amplitude), each evaluation a full Newton correction. A point is SUCCESS when the arclength bracket is below ``locate_tol``
and |g| there is below 1 % of its value at the bracketing cycles, or g vanishes to rounding;
BRACKETED otherwise (never reported as located then: a bracket can close on a jump of g).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..results import Status
from . import floquet as FQ
from .newton import NewtonResult, newton_reuse
from .palc import BranchPoint, correct, make_point
from .po import SingleShooting
from .shooting import settings_of


def test_function(kind: str, pt: BranchPoint, problem, bound: float = float("nan")) -> float:
    """The test function of special point ``kind`` at a cycle (it changes sign at the point)."""
    if kind == "fold":
        return float(pt.t[-1])
    if kind == "period_doubling":
        return FQ.period_doubling_test(pt.floquet)
    if kind == "neimark_sacker":
        return FQ.neimark_sacker_test(pt.floquet)
    if kind == "branch_point":
        return pt.disc.branch_point_test(pt)
    if kind == "grazing":
        return problem.grazing_test(pt.ev.tail)
    if kind == "bound":
        return pt.lam() - bound
    raise KeyError(kind)


# pytest collects module-level names that start with "test" when a test module imports them
test_function.__test__ = False


def changes_sign(kind: str, a: BranchPoint, b: BranchPoint, problem, bound=float("nan")) -> bool:
    if kind == "branch_point" and a.disc.equations != b.disc.equations:
        return False  # two different test functions
    ga, gb = test_function(kind, a, problem, bound), test_function(kind, b, problem, bound)
    if not (np.isfinite(ga) and np.isfinite(gb)):
        return False
    if kind == "neimark_sacker" and ga * gb < 0 and not _ns_beyond_noise(a, b):
        return False
    return ga * gb < 0


def _ns_beyond_noise(a: BranchPoint, b: BranchPoint) -> bool:
    """Whether a complex multiplier really crosses the unit circle between a and b: it is
    inside at one and outside at the other, and at one of them farther from the circle than the
    monodromy's accuracy (ten times the larger trivial-multiplier error, at least 1e-6). An
    undamped mode (the Cooperrider frames' pitch) keeps a pair on the circle, which the
    integration error moves across it by ~1e-6 back and forth: not a torus."""
    return crossing_multiplier(a, b) is not None


def crossing_multiplier(a: BranchPoint, b: BranchPoint):
    """(mu at a, mu at b) of the complex multiplier (Im > 0) that crosses the unit circle between
    a and b by more than the noise of ``_ns_beyond_noise`` (the largest such crossing), or None."""
    noise = max(1e-6, 10.0 * max(a.floquet.trivial_error, b.floquet.trivial_error))
    mb = b.floquet.nontrivial
    mb = mb[mb.imag > 1e-12]
    best, span = None, 0.0
    for mu in a.floquet.nontrivial:
        if mu.imag <= 1e-12 or mb.size == 0:
            continue
        nu = mb[int(np.argmin(np.abs(mb - mu)))]
        da, db = abs(mu) - 1.0, abs(nu) - 1.0
        if da * db < 0 and max(abs(da), abs(db)) > noise and abs(da - db) > span:
            best, span = (complex(mu), complex(nu)), abs(da - db)
    return best


def tracked_multiplier(pt: BranchPoint, pair) -> complex:
    """The complex multiplier (Im > 0) of ``pt`` nearest either end of a crossing ``pair`` (from
    :func:`crossing_multiplier`): the pair that crosses, followed between the bracketing cycles."""
    mu = pt.floquet.nontrivial
    mu = mu[mu.imag > 1e-12]
    if mu.size == 0:
        return complex("nan")
    dist = np.minimum(np.abs(mu - pair[0]), np.abs(mu - pair[1]))
    return complex(mu[int(np.argmin(dist))])


def _tracked_test(kind: str, a: BranchPoint, b: BranchPoint):
    """For a torus: the test |mu| - 1 of the pair that crosses between a and b, or None. The
    bialternate product also vanishes where another pair is on the circle (the Cooperrider frames'
    undamped pitch, moved across it by ~1e-6 by the integration error), so locating on it can
    converge onto that pair instead of the crossing one."""
    if kind != "neimark_sacker":
        return None
    pair = crossing_multiplier(a, b)
    if pair is None:
        return None
    return lambda pt: abs(tracked_multiplier(pt, pair)) - 1.0


def _monotone_coordinate(problem, a: BranchPoint, b: BranchPoint) -> int:
    """A state/period component that is monotone between a and b (same tangent sign, |t_j| >= 0.1
    at both): a fold in the parameter is a regular point in it. -1 if there is none."""
    best, j_best = 0.1, -1
    for j in range(problem.dim + 1):
        if j == problem.phase_index or a.t[j] * b.t[j] <= 0:
            continue
        m = min(abs(a.t[j]), abs(b.t[j]))
        if m >= best:
            best, j_best = m, j
    return j_best


def _correct_plain(problem, a, b, s, s_hi, options):
    """Cycle on the plane through a at arclength s, from the linear guess between a and b, by
    plain flows only (a test function of the cycle itself, such as grazing's, needs no
    monodromy until the point is located)."""
    S = problem.z_scale
    frac = s / s_hi if s_hi != 0 else 0.5
    c = a.t / S
    near = a if frac < 0.5 else b
    return newton_reuse(SingleShooting(problem, settings_of(options)), a.z + frac * (b.z - a.z), c,
                        float(c @ a.z + s), near.ev.jacobian, tol=options.newton_tol,
                        max_iter=2 * options.newton_max_iter, check=False)


def _finish(problem, a, res, options):
    """The located point as a branch point: one variational evaluation (monodromy, tangent)."""
    disc = SingleShooting(problem, settings_of(options))
    ev = disc.evaluate(res.z, True)
    if not ev.ok:
        return None
    return make_point(problem, NewtonResult(res.z, True, res.iterations, ev, res.n_rhs + ev.n_rhs, "", disc, ev), a.t)


def _correct_at_coordinate(problem, a, b, j, value, options):
    """Cycle with z[j] = value, from the linear guess between a and b (Newton, parameter free)."""
    frac = (value - a.z[j]) / (b.z[j] - a.z[j])
    c = np.zeros(a.z.size)
    c[j] = 1.0
    # more iterations than on the branch: just past grazing the shooting map is only C^1 with a
    # huge second derivative (Kr), and Newton converges linearly there
    near = a if frac < 0.5 else b
    return newton_reuse(SingleShooting(problem, settings_of(options)), a.z + frac * (b.z - a.z), c, float(value),
                        near.ev.jacobian, tol=options.newton_tol, max_iter=4 * options.newton_max_iter,
                        restarts=options.quasi_newton_restarts)


def locate(kind: str, problem, a: BranchPoint, b: BranchPoint, options, bound=float("nan"),
           after: BranchPoint | None = None, corrector=None):
    """Locate the zero of the ``kind`` test function between cycles a and b.

    The iteration variable is the arclength on the plane through a — except for a fold, where a
    component that is monotone across it (usually the amplitude x0[0]) is used: the branch is a
    graph over it there, so every iterate is unique even where the branch turns sharply (the
    fold just past grazing, where the plane through a can cut the branch twice).

    ``after``: a grazing point located between a and b. When the fold test has the same sign at
    it as at a, the fold lies past the grazing point, where the branch bends like the square
    root of the penetration (a jump in the Jacobian of the vector field makes the correction of
    the flow map O(penetration^(3/2)), so its slope goes like penetration^(1/2)): the secant then
    runs on u = sqrt(|z_j - z_j(grazing)|), in which the fold test is nearly linear (2-4
    iterations instead of ~20 of regula falsi on a step-like function).

    ``corrector(problem, a, s, guess, options) -> NewtonResult``: the corrector on the plane
    through a (default ``palc.correct``; a branch point on symmetric cycles uses the
    half-period equations, ``po.symmetric_corrector``).

    Returns (point or None, status, iterations, final |g|).
    """
    S = problem.z_scale
    j = _monotone_coordinate(problem, a, b) if kind == "fold" else -1
    g_of = _tracked_test(kind, a, b) or (lambda pt: test_function(kind, pt, problem, bound))
    glo, ghi = g_of(a), g_of(b)
    best, best_g = (a, glo) if abs(glo) < abs(ghi) else (b, ghi)
    best_out = best  # what is returned for best: with its half-period map, if it has one
    g_scale = max(abs(glo), abs(ghi))
    root_origin = None
    start = a
    if j >= 0:
        lo, hi = float(a.z[j]), float(b.z[j])
        if after is not None and min(lo, hi) < after.z[j] < max(lo, hi):
            g_after = g_of(after)
            if np.isfinite(g_after) and g_after * glo > 0:
                root_origin = (float(after.z[j]), float(np.sign(hi - after.z[j])))
                lo, glo, start = 0.0, g_after, after
                hi = math.sqrt(abs(float(b.z[j]) - root_origin[0]))
        s_hi = hi - lo
    else:
        s_hi = float(a.t @ ((b.z - a.z) / S))
        lo, hi = 0.0, s_hi

    plain = kind == "grazing"

    def _done(p):  # a plain iterate becomes a branch point (one variational flow)
        return p if isinstance(p, BranchPoint) else _finish(problem, a, p, options)

    def coordinate(u):
        return root_origin[0] + root_origin[1] * u * u if root_origin is not None else u

    side = 0
    it = 0
    s_prev = None
    for it in range(1, options.locate_max_iter + 1):
        s = hi - ghi * (hi - lo) / (ghi - glo)
        if not (min(lo, hi) < s < max(lo, hi)):
            s = 0.5 * (lo + hi)
        for _retry in range(4):
            if j >= 0:
                res = _correct_at_coordinate(problem, start, b, j, coordinate(s), options)
            elif plain:
                res = _correct_plain(problem, a, b, s, s_hi, options)
            else:
                # a linear guess between the two bracketing cycles is closer than the tangent predictor
                frac = s / s_hi if s_hi != 0 else 0.5
                if corrector is not None:
                    res = corrector(problem, a, s, a.z + frac * (b.z - a.z), options)
                else:
                    res = correct(a.disc, a, s, options, guess=a.z + frac * (b.z - a.z))
            if res.converged:
                break
            # the corrector failed far from the start of the bracket (a poor linear guess across
            # a sharp turn of the branch): retry closer to the end it was last solved at
            s = 0.5 * (s + lo) if side == -1 or s_prev is None else 0.5 * (s + hi)
        if not res.converged:
            break
        if plain:
            pt = res
            g = problem.grazing_test(res.ev.tail)
        else:
            pt = out = make_point(problem, res, a.t)
            if a.disc.equations == "full-period" and pt.disc.equations == "half-period":
                # the symmetric corrector on a full-period branch: keep the branch's test function,
                # and return the located cycle with its half-period map (its multiplier is
                # reported from it, as on a half-period branch)
                pt = dataclasses.replace(pt, disc=a.disc, disc_ev=pt.ev)
            g = g_of(pt)
        if plain:
            out = pt
        if abs(g) < abs(best_g):
            best, best_g, best_out = pt, g, out
        if g == 0.0:
            return _done(out), Status.SUCCESS, it, 0.0
        if g * ghi < 0:
            lo, glo = hi, ghi
            hi, ghi = s, g
            side = 0
        else:
            hi, ghi = s, g
            if side == -1:
                glo *= 0.5  # Illinois: keep the stale end from stalling the secant
            side = -1
        tol = options.locate_tol * (S[j] if j >= 0 else 1.0)
        width = abs(coordinate(hi) - coordinate(lo))
        step = abs(coordinate(s) - coordinate(s_prev)) if s_prev is not None else np.inf
        if width < tol or step < tol:
            # a bracket that closes on a jump of the test function, not on its zero (a tracked
            # multiplier that changes identity, a corrector that changes sheets) is no location
            if abs(best_g) > 1e-2 * g_scale:
                return _done(best_out), Status.BRACKETED, it, abs(best_g)
            return _done(best_out), Status.SUCCESS, it, abs(best_g)
        s_prev = s
    return _done(best_out), Status.BRACKETED, it, abs(best_g)


__all__ = [
    "test_function", "changes_sign", "crossing_multiplier", "tracked_multiplier", "locate",
]
