"""The bridge over a grazing point at which the branch from a Hopf point stopped: the far side is
continued from a cycle simulated there and joined to the first part."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..results import Status
from .palc import BranchPoint
from .starts import cycle_from_simulation
from .stops import backwards, both_ways, clip_end

#: where, between the stop and the far end of the range, the bridge simulates (first try first)
BRIDGE_SPEEDS = (0.25, 0.6)


def at_grazing(problem, pt: BranchPoint) -> bool:
    """Whether the cycle's grazing test is within 1e-3 of the lateral scale of zero."""
    if not problem._grazing:
        return False
    g = problem.grazing_test(pt.ev.tail)
    return math.isfinite(g) and abs(g) < 1e-3 * problem.x_scale[problem.lateral_index]


def bridge_grazing(problem, options, first_run, vmin, vmax, progress):
    """Go on past a grazing point at which the branch from the Hopf point stopped.

    A stiff contact (the survey's flange at Kr = 1e10) turns the branch at the grazing point
    within ~1e-9 m of amplitude, less than the integrator's projection window: the flows of the
    cycles there are erratic and the corrector cannot step through. The far side is reached
    from a simulation on the contact branch (at 25 %, else 60 %, of the way from the stop to the
    end of the range the branch was heading away from), continued back to the grazing point and
    on to the end of the range. Joined when both sides stop at the same grazing point (within
    1e-3 of the parameter scale); the special points between the two sides are then bracketed
    by them (their location may still fail there: status 'bracketed').
    Returns (runs, points, why_end) or None (no stop at grazing, no cycle found, not joined).
    """
    pts = first_run.points
    end = pts[-1]
    if (not options.bridge_grazing or first_run.status != Status.STEP_TOO_SMALL or len(pts) < 2
            or not at_grazing(problem, end)):
        return None
    # the contact branch lies on the side of the stop away from the Hopf point (where the
    # subcritical branch came from)
    far = vmax if end.lam() < pts[0].lam() else vmin
    for frac in BRIDGE_SPEEDS:
        lam = end.lam() + frac * (far - end.lam())
        start = cycle_from_simulation(problem, lam, options).value
        if start is None:
            continue
        r1, r2 = both_ways(problem, start, options, vmin, vmax, progress)
        gap = [abs((r.points[-1].z[-1] - end.z[-1]) / problem.z_scale[-1]) for r in (r1, r2)]
        k = int(np.argmin(gap))
        toward, away = (r1, r2) if k == 0 else (r2, r1)
        if gap[k] > 1e-3 or not at_grazing(problem, toward.points[-1]):
            continue
        away_pts = clip_end(problem, away.points, away.stop, options, vmin, vmax)
        joined = pts + backwards(toward.points) + away_pts[1:]
        lo, hi = sorted((end.lam(), toward.points[-1].lam()))
        kmh = problem.is_speed and problem.model.speed_positive
        where = f"[{lo * 3.6:.10g}, {hi * 3.6:.10g}] km/h" if kmh else f"{problem.param} in [{lo:.10g}, {hi:.10g}]"
        at = f"{lam * 3.6:.6g} km/h" if kmh else f"{problem.param} = {lam:.6g}"
        note = (f"bridged the grazing point {where} from a cycle simulated at {at}: the branch turns there "
                "within the integrator's projection window, single shooting steps through it from neither side")
        bridged = [dataclasses.replace(first_run, status=Status.SUCCESS, stop=None, detail=note),
                   dataclasses.replace(toward, status=Status.SUCCESS, stop=None, detail="grazing (from the far side)"),
                   away]
        return bridged, joined, f"{note} / {away.reason}"
    return None


__all__ = ["BRIDGE_SPEEDS", "at_grazing", "bridge_grazing"]
