"""Where a run of the continuation stops, and what of it is kept: the stop conditions of a branch
in a parameter range, the point that triggered a stop dropped, the exact end at the range bound,
and the two runs from a start cycle (against and along its tangent)."""

from __future__ import annotations

import dataclasses

import numpy as np

from .palc import BranchPoint, PalcRun, make_point, run
from .po import discretisation
from .reasons import DROPPED, StopReason


def bounds_stop(problem, options, lmin, lmax, first: BranchPoint, progress=None, kept=None):
    """The stop condition ``stop(point) -> StopReason | None`` of a branch in [lmin, lmax] from
    ``first``: the range, the amplitude floor (or the branch through the Hopf point), the model's
    limit on the lateral state, the amplitude, period and multiplier caps. ``progress(n, lam,
    max_abs_y)`` and ``kept(point)`` are called for every cycle the branch keeps."""
    i = problem.lateral_index
    # at most half the first cycle's own amplitude: a Hopf mode with little of the lateral channel
    # in it (the car's in a curve) starts below the floor in y-scale units
    amin = min(options.amplitude_floor * problem.x_scale[i], 0.5 * first.amplitude_y())
    side = np.sign(first.z[i])
    amax = options.max_amplitude * problem.x_scale[i]
    # the model's own limit on the lateral state: beyond it a simulation reports divergence
    # (a wheelset that far out has derailed), so a cycle there is no motion the model describes
    limit = float(problem.model.states[i].limit)
    Tmax = options.max_period_factor * problem.T_scale

    count = [0]

    def stop(pt: BranchPoint):
        why = _why(pt)
        # a point past the range bound is replaced by the cycle at the bound, one past the floor
        # or the state limit dropped: the progress shows the cycles the branch keeps
        if why not in DROPPED:
            if progress is not None:
                count[0] += 1
                progress(count[0], pt.lam(), pt.max_abs_y())
            if kept is not None:
                kept(pt)
        return why

    def _why(pt: BranchPoint):
        if pt.lam() > lmax:
            return StopReason.UPPER
        if pt.lam() < lmin:
            return StopReason.LOWER
        # the lateral start value changing sign means the branch went through the Hopf point onto
        # the same cycles started at their other extremum (the phase condition holds at both)
        if pt.amplitude_y() < amin or np.sign(pt.z[i]) != side:
            return StopReason.AMPLITUDE_FLOOR
        if pt.max_abs_y() > limit:
            return StopReason.STATE_LIMIT
        if pt.max_abs_y() > amax:
            return StopReason.AMPLITUDE_CAP
        if pt.period() > Tmax:
            return StopReason.PERIOD_CAP
        if pt.floquet.max_modulus > pt.disc.multiplier_cap(options):
            return StopReason.MULTIPLIER_CAP
        return None

    return stop


def trim(r: PalcRun) -> PalcRun:
    """The run without the point that triggered the amplitude-floor stop (at or through the Hopf
    point) or the state-limit stop (beyond the model's limit)."""
    if r.stop in (StopReason.AMPLITUDE_FLOOR, StopReason.STATE_LIMIT) and len(r.points) > 1:
        return dataclasses.replace(r, points=r.points[:-1])
    return r


def clip_end(problem, pts, stop: StopReason | None, options, lmin, lmax):
    """Replace a last point beyond lmin/lmax (the run's ``stop`` UPPER or LOWER) by the cycle
    located exactly at the bound (one corrector with the parameter fixed, from the linear
    interpolation between the last two)."""
    if stop not in (StopReason.UPPER, StopReason.LOWER) or len(pts) < 2:
        return pts
    bound = lmax if stop is StopReason.UPPER else lmin
    a, b = pts[-2], pts[-1]
    frac = (bound - a.lam()) / (b.lam() - a.lam())
    c = np.zeros(a.z.size)
    c[-1] = 1.0
    near = a if frac < 0.5 else b
    guess = a.z + frac * (b.z - a.z)
    # on the branch's equations, quasi-Newton from the nearer cycle (without the Floquet check)
    res = a.disc.correct(guess, c, bound, options, J0=near.disc_ev.jacobian, floquet_check=False)
    if res.converged:
        return pts[:-1] + [make_point(problem, res, a.t, disc=a.disc)]
    return pts[:-1]


def backwards(points: list) -> list:
    """The cycles of a run in the opposite order, their tangents turned to match."""
    return [dataclasses.replace(p, t=-p.t) for p in reversed(points)]


def both_ways(problem, first: BranchPoint, options, vmin, vmax, progress, checkpoints=None):
    """The runs from ``first`` against and along its tangent (each with the amplitude-floor
    point dropped). ``checkpoints`` (``assemble.Checkpoints``) is told where each run starts and
    every cycle kept."""
    stop = bounds_stop(problem, options, vmin, vmax, first, progress,
                       checkpoints.kept if checkpoints is not None else None)
    disc = discretisation(problem, options, first)
    if checkpoints is not None:
        checkpoints.begin((), first, against=True)
    back = trim(run(disc, dataclasses.replace(first, t=-first.t), options, stop))
    if checkpoints is not None:
        checkpoints.begin(backwards(back.points[1:]), first)
    return back, trim(run(disc, first, options, stop))


__all__ = ["bounds_stop", "trim", "clip_end", "backwards", "both_ways"]
