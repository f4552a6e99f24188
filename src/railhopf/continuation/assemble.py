"""The result of a continuation: the special points located between the cycles of its runs, the
status and message, the statistics, and the ``CycleBranch`` that holds them; and the branch so
far, handed out while the runs go on (``checkpoint``), for a long run that may be stopped."""

from __future__ import annotations

import time

import numpy as np

from ..results import Provenance, Status
from . import floquet as FQ
from .branch import CycleBranch, SpecialPoint
from .detection import changes_sign, crossing_multiplier, locate, tracked_multiplier
from .halfperiod import cycle_symmetry
from .po import symmetric_corrector
from .shooting import flow_counts, settings_of
from .stops import backwards, clip_end


def provenance(problem, options, **extra) -> Provenance:
    return Provenance.of(problem.params, options, param=problem.param, **extra)


def empty_branch(problem, options, hopf, start, status, msg, prov, t_start, value_range) -> CycleBranch:
    """A branch without cycles: a start that failed, with its status and message."""
    e = np.zeros(0)
    d = problem.dim
    return CycleBranch(problem.param, e, np.zeros((0, d)), e, e, e, np.zeros((0, d), complex), e,
                       np.zeros(0, bool), np.zeros(0, int), (), hopf, start, status, msg, prov,
                       {"time_s": time.perf_counter() - t_start}, problem.speed, problem.grazing_level,
                       value_range, (problem, options))


def _fold_changes(problem, pts, k) -> bool:
    """Whether the fold test changes sign between cycles k-1 .. k+2 (a multiplier crossing +1
    there is the fold's, not a branch point's)."""
    for j in range(max(0, k - 1), min(len(pts) - 1, k + 2)):
        if changes_sign("fold", pts[j], pts[j + 1], problem):
            return True
    return False


def special_points(problem, pts, options) -> list:
    """Detect and locate the special points of ``options.detect`` between consecutive cycles."""
    specials = []
    has_grazing = bool(problem._grazing)
    symmetric = problem.symmetry is not None
    # grazing first: a fold in the same interval is then located past it (detection.locate)
    kinds = sorted(options.detect, key=lambda kd: kd != "grazing")
    for k in range(len(pts) - 1):
        a, b = pts[k], pts[k + 1]
        grazed = None
        for kind in kinds:
            if kind == "grazing" and not has_grazing:
                continue
            # on the full-period equations a multiplier through +1 next to a fold is the fold's;
            # on the half-period ones the symmetry-breaking test is the half-period map's own
            if kind == "branch_point" and (not symmetric or (a.disc.equations == "full-period"
                                                              and _fold_changes(problem, pts, k))):
                continue
            if changes_sign(kind, a, b, problem):
                corrector = None
                if kind == "branch_point":
                    # on a branch of symmetric cycles, locate on the half-period equations: the
                    # pitchfork is regular there, while the full-period corrector near it can
                    # land on the asymmetric cycles
                    if (a.disc.equations == "half-period"
                            or cycle_symmetry(problem, a.z, settings_of(options))[0] == "spatio-temporal"):
                        corrector = symmetric_corrector
                pt, status, iters, gabs = locate(kind, problem, a, b, options,
                                                 after=grazed if kind == "fold" else None, corrector=corrector)
                if kind == "grazing" and status.ok:
                    grazed = pt
                ref = pt if pt is not None else (a if abs(a.lam() - b.lam()) else b)
                # the bracket is the parameter range spanned by the two cycles and the located
                # point (a fold lies outside the range of its two neighbours: it is the extremum)
                lams = (a.lam(), b.lam(), ref.lam())
                extra = {}
                if kind in ("branch_point", "period_doubling", "neimark_sacker"):
                    # (of the equations the point was located on: a branch point located on the
                    # half-period equations has its multiplier from the half-period map)
                    mu = ref.disc.critical_multiplier(kind, ref)
                    if kind == "neimark_sacker":
                        # the pair nearest the circle can be another one that stays on it (an
                        # undamped mode): report the pair that crosses, followed to the located
                        # point (or, not located, at the end of the bracket nearer the circle)
                        pair = crossing_multiplier(a, b)
                        if pair is not None:
                            mu = (tracked_multiplier(ref, pair) if status.ok
                                  else min(pair, key=lambda m: abs(abs(m) - 1.0)))
                    extra["multiplier"] = mu
                    if kind == "neimark_sacker":
                        extra["torus_frequency_hz"] = FQ.torus_frequency(mu, ref.period())
                    if kind == "branch_point":
                        extra["symmetry"] = cycle_symmetry(problem, ref.z, settings_of(options))[0]
                specials.append(SpecialPoint(kind, ref.lam(), (min(lams), max(lams)), status,
                                             ref.max_abs_y(), ref.period(), ref.z[:problem.dim].copy(),
                                             ref.floquet.multipliers.copy(), k, gabs, iters, problem.param, **extra))
    # arclength order (two points may share a bracketing interval, e.g. grazing and the fold)
    specials.sort(key=lambda sp: (sp.index, float(pts[sp.index].t @ ((np.concatenate(
        [sp.x0, [sp.period_s, sp.value]]) - pts[sp.index].z) / problem.z_scale))))
    return specials


def _equations(pts) -> str:
    """'full-period' or 'half-period' when every cycle is on those equations (no cycle:
    'full-period'), else 'half- and full-period'."""
    kinds = {p.disc.equations for p in pts}
    if len(kinds) > 1:
        return "half- and full-period"
    return kinds.pop() if kinds else "full-period"


def lateral_text(problem) -> str:
    """The lateral state and its limit, as a stop's message names them: ``y (|y| = 0.1 m)``."""
    st = problem.model.states[problem.lateral_index]
    return f"{st.name} (|{st.name}| = {st.limit:g} {st.unit})"


def assemble_branch(problem, options, pts, runs, hopf, start, prov, t_start, counts0, value_range, why_end,
                    msg_head="") -> CycleBranch:
    """The CycleBranch of the continuation runs ``runs`` whose cycles, in arclength order, are
    ``pts``: the end clipped to the range bound, the special points located, the statistics."""
    vmin, vmax = value_range
    # exact end at the range bound
    pts = clip_end(problem, pts, runs[-1].stop, options, vmin, vmax)
    specials = special_points(problem, pts, options)

    status = Status.SUCCESS
    codes = [r.status for r in runs]
    if Status.STEP_TOO_SMALL in codes:
        status = Status.STEP_TOO_SMALL
    elif Status.MAX_STEPS in codes:
        status = Status.MAX_STEPS
    lateral = lateral_text(problem)
    msg = msg_head + "; ".join(r.message(lateral) for r in runs)

    stats = {
        "time_s": time.perf_counter() - t_start,
        "n_cycles": len(pts),
        "n_rejected_steps": sum(r.n_rejected for r in runs),
        "n_newton_iterations": sum(r.n_newton for r in runs),
        "n_rhs_continuation": sum(r.n_rhs for r in runs),
        "n_special_points": len(specials),
        # the discretisation of the periodic orbits: single shooting, and multiple shooting on
        # the badly conditioned cycles when options.shooting == 'auto'
        "shooting": "single" if not sum(r.n_multiple for r in runs) else "single+multiple",
        "n_cycles_multiple_shooting": sum(r.n_multiple for r in runs),
        "max_segments": max(r.max_segments for r in runs),
        # the symmetric cycles on their half-period equations (ContinuationOptions.symmetric)
        "equations": _equations(pts),
        "n_flows_plain": flow_counts()[0] - counts0[0],
        "n_flows_variational": flow_counts()[1] - counts0[1],
        "end": why_end,
    }
    return _branch_of(problem, options, pts, specials, hopf, start, status, msg, prov, stats, (vmin, vmax))


def _branch_of(problem, options, pts, specials, hopf, start, status, msg, prov, stats, value_range,
               flanges=None) -> CycleBranch:
    """The CycleBranch of the cycles ``pts`` (arclength order). ``flanges``: the (overlap [m],
    surface) of each cycle where already known."""
    fl = [p.floquet for p in pts]
    if flanges is None:
        flanges = [problem.nearest_flange(p.ev.tail) for p in pts]
    return CycleBranch(
        problem.param,
        np.array([p.lam() for p in pts]),
        np.array([p.z[:problem.dim] for p in pts]),
        np.array([p.period() for p in pts]),
        np.array([p.ev.y_max for p in pts]),
        np.array([p.ev.y_min for p in pts]),
        np.array([f.multipliers for f in fl]),
        np.array([f.trivial_error for f in fl]),
        np.array([f.stable for f in fl]),
        np.array([p.iterations for p in pts]),
        tuple(specials), hopf, start, status, msg, prov, stats, problem.speed, problem.grazing_level,
        value_range, (problem, options),
        grazing_overlap_m=np.array([g for g, _ in flanges], dtype=float),
        grazing_surface=tuple(name for _, name in flanges),
    )


class Checkpoints:
    """The branch so far, handed to ``checkpoint(branch)`` when a run starts and after every cycle
    it keeps: a ``CycleBranch`` with status INTERRUPTED (what a run stopped there would hold), the
    cycles in arclength order, no special points located (that needs correctors between them).

    ``begin(head, first, against)`` starts a run from ``first`` after the cycles ``head``
    (arclength order); ``against`` for a run that goes against the arclength (the first of two
    runs from a start cycle: its cycles come before the start)."""

    def __init__(self, checkpoint, problem, options, hopf, start, prov, t_start, counts0, value_range):
        self._emit = checkpoint
        self._args = (problem, options, hopf, start, prov, t_start, counts0, value_range)
        self._head, self._run, self._against = [], [], False
        self._flanges = {}  # per cycle (keyed by its evaluation, which backwards() keeps)

    def begin(self, head, first, against: bool = False) -> None:
        self._head, self._run, self._against = list(head), [first], against
        self._send()

    def kept(self, pt) -> None:
        self._run.append(pt)
        self._send()

    def _send(self) -> None:
        if self._emit is None:
            return
        pts = self._head + (backwards(self._run) if self._against else self._run)
        self._emit(self.branch(pts))

    def branch(self, pts) -> CycleBranch:
        problem, options, hopf, start, prov, t_start, counts0, value_range = self._args
        flanges = []
        for p in pts:
            key = id(p.ev)
            if key not in self._flanges:
                self._flanges[key] = (p.ev, problem.nearest_flange(p.ev.tail))  # the ev keeps its id unique
            flanges.append(self._flanges[key][1])
        n = len(pts)
        msg = (f"interrupted: the {n} cycle{'s' if n != 1 else ''} computed before the run was stopped, in "
               "arclength order; the special points between them are not located")
        stats = {"time_s": time.perf_counter() - t_start, "n_cycles": n,
                 "n_flows_plain": flow_counts()[0] - counts0[0],
                 "n_flows_variational": flow_counts()[1] - counts0[1], "end": "interrupted"}
        return _branch_of(problem, options, pts, (), hopf, start, Status.INTERRUPTED, msg, prov, stats, value_range,
                          flanges)


__all__ = ["provenance", "empty_branch", "special_points", "lateral_text", "assemble_branch", "Checkpoints"]
