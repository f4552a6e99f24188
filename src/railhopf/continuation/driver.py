"""Driver: start a branch of cycles (at a Hopf point or from a simulated cycle), follow it by
pseudo-arclength continuation, and build the result.

This is the one entry point of the package, ``continue_cycles(problem, ...)`` (BifurcationKit's
``continuation(problem, algorithm, options)``); ``continue_hunting(params, ...)`` builds the
problem of any model's parameter set, with the range, start and options of ``plan`` where they
are not given, and is what the CLI calls. The pieces: ``starts`` (the
first cycle), ``palc`` (one run), ``stops`` (where a run ends), ``bridge`` (past a grazing
point), ``assemble`` (special points and the ``CycleBranch``).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..errors import ParameterError
from ..models.params import model_of
from ..results import Status
from . import equilibria
from .assemble import Checkpoints, assemble_branch, empty_branch, provenance
from .branch import CycleBranch, HopfPoint
from .bridge import bridge_grazing
from .options import ContinuationOptions
from .palc import BranchPoint, run
from .plan import default_options, hunting_plan
from .po import discretisation
from .problem import CycleProblem, cycle_problem
from .reasons import StopReason, range_text, speed_text
from .shooting import flow_counts
from .starts import MAX_RAMP_S, cycle_at, cycle_at_hopf, cycle_from_ramp, cycle_from_simulation, on_half_period
from .stops import backwards, both_ways, bounds_stop, clip_end, trim


def _classify_hopf(problem, hopf: HopfPoint, small: BranchPoint) -> HopfPoint:
    """Sub/supercritical from the small cycles: subcritical when they coexist with the stable
    equilibrium (and are then unstable), supercritical when they coexist with the unstable one."""
    if hopf is None or not hopf.status.ok:
        return hopf
    direction = float(np.sign(small.lam() - hopf.value))
    eq_stable = equilibria.spectral_abscissa(problem, small.lam()) < 0
    kind = "subcritical" if eq_stable else "supercritical"
    return dataclasses.replace(hopf, hopf_type=kind, direction=direction, first_cycle_stable=small.floquet.stable)


def continue_cycles(problem: CycleProblem, *, vmin: float, vmax: float, start="hopf", start_value=None, x0=None,
                    period: float | None = None, ramp_from: float | None = None, ramp_rate: float = 1.0,
                    options: ContinuationOptions = ContinuationOptions(), progress=None,
                    checkpoint=None) -> CycleBranch:
    """Branch of periodic orbits of ``problem`` for the parameter in [vmin, vmax].

    Parameters
    ----------
    problem : CycleProblem   (``cycle_problem(params, param)``)
    vmin, vmax : float       parameter range (m/s for the speed)
    start : 'hopf' | 'simulation' | 'cycle'
        'hopf': find the Hopf point of the equilibrium in [vmin, vmax] and start from the small
        cycle along its critical eigenvector. 'simulation': simulate at ``start_value`` from
        ``x0`` (default a flange-touching disturbance) and continue both ways from that cycle.
        'cycle': ``x0`` is a state on (or near) a cycle at ``start_value`` of period about
        ``period`` (default the model's period scale); Newton with the parameter fixed, then
        both ways (no equilibrium or Hopf point is computed).
    ramp_from, ramp_rate : float, optional
        With start='simulation' and the speed as parameter: simulate the hunting at ``ramp_from``
        [m/s] and carry it to ``start_value`` by a speed ramp at ``ramp_rate`` [m/s^2]
        (:func:`carried_state`); the cycle is then taken from that motion. For cycles that only a
        down-sweep reaches (hysteresis: no disturbance at ``start_value`` leads there).
    options : ContinuationOptions
    progress : callable or None
        ``progress(n_cycles, lam, max_abs_y)`` after every accepted cycle (a progress display;
        the continuation of a vehicle takes minutes).
    checkpoint : callable or None
        ``checkpoint(branch)`` with the branch so far, once the start cycle is found and after
        every cycle kept: a CycleBranch with status INTERRUPTED, the cycles computed in arclength
        order and no special points located. What a run stopped there (Ctrl-C, a killed job)
        would hold; ``railhopf continue --out`` writes it. While the grazing bridge runs it
        stays at the cycles up to the grazing point.

    Returns
    -------
    CycleBranch with the cycles, their Floquet multipliers and stability, the located special
    points (fold, period_doubling, neimark_sacker, grazing, branch_point), the Hopf point and its
    type. A numerical failure is a status on the result (never an exception).

    Raises
    ------
    ParameterError for an invalid range, start, start_value, x0 or period.

    References: Keller (1977); Seydel, *Practical Bifurcation and Stability Analysis* (2010);
    Kuznetsov, *Elements of Applied Bifurcation Theory* (2004); Doedel et al., AUTO-07p manual.
    """
    vmin, vmax = float(vmin), float(vmax)
    if not (np.isfinite(vmin) and np.isfinite(vmax) and vmax > vmin):
        raise ParameterError(f"need finite vmin < vmax, got vmin={vmin!r}, vmax={vmax!r}")
    if problem.is_speed and problem.model.speed_positive and vmin <= 0:
        raise ParameterError(f"vmin={vmin!r} m/s: speeds must be > 0")
    if start not in ("hopf", "simulation", "cycle"):
        raise ParameterError(f"start={start!r}; allowed: 'hopf', 'simulation' or 'cycle'")
    if start != "hopf" and (start_value is None or not (vmin <= float(start_value) <= vmax)):
        raise ParameterError(f"start_value={start_value!r} must lie in [vmin, vmax] = [{vmin:g}, {vmax:g}]")
    if ramp_from is not None:
        if start != "simulation" or not problem.is_speed or x0 is not None:
            raise ParameterError("ramp_from: only with start='simulation', the speed as parameter and no x0 "
                                 "(the ramp makes the start state)")
        ramp_from, ramp_rate = float(ramp_from), float(ramp_rate)
        if not (math.isfinite(ramp_from) and ramp_from > 0 and ramp_from != float(start_value)):
            raise ParameterError(f"ramp_from={ramp_from!r} m/s must be a speed > 0 other than start_value")
        if not (math.isfinite(ramp_rate) and ramp_rate > 0):
            raise ParameterError(f"ramp_rate={ramp_rate!r} m/s^2 must be > 0")
        if abs(ramp_from - float(start_value)) / ramp_rate > MAX_RAMP_S:
            raise ParameterError(f"a ramp from {ramp_from:g} to {float(start_value):g} m/s at {ramp_rate:g} m/s^2 "
                                 f"takes {abs(ramp_from - float(start_value)) / ramp_rate:.3g} s of simulated time; "
                                 f"allowed: up to {MAX_RAMP_S:g} s (raise ramp_rate)")
    if start == "cycle":
        if x0 is None or np.shape(x0) != (problem.dim,) or not np.all(np.isfinite(np.asarray(x0, float))):
            raise ParameterError(f"start='cycle' needs x0, {problem.dim} finite numbers (a state on the cycle); "
                                 f"got x0={x0!r}")
        if period is not None and not (np.isfinite(period) and period > 0):
            raise ParameterError(f"period={period!r} must be a number > 0 (s)")
    t_start = time.perf_counter()
    counts0 = flow_counts()
    hopf = None
    if start == "hopf":
        hopf = equilibria.find_hopf(problem, vmin, vmax)
    elif start == "simulation":
        # only to classify the Hopf point if the branch ends there; a model without an equilibrium
        # where it is defined (the cycle-period-doubling model at x = 0) has none
        try:
            hopf = equilibria.find_hopf(problem, vmin, vmax)
        except (ParameterError, np.linalg.LinAlgError):
            hopf = None
    ramp = {} if ramp_from is None else {"ramp_from": ramp_from, "ramp_rate": ramp_rate}
    prov = provenance(problem, options, vmin=vmin, vmax=vmax, start=start, start_value=start_value, **ramp)

    def failed(status, msg, hopf_=hopf):
        return empty_branch(problem, options, hopf_, start, status, msg, prov, t_start, (vmin, vmax))

    def checkpoints(hopf_):
        return Checkpoints(checkpoint, problem, options, hopf_, start, prov, t_start, counts0, (vmin, vmax))

    runs = []
    if start == "hopf":
        if not hopf.status.ok:
            return failed(Status.NOT_FOUND, f"no Hopf point of the equilibrium in {range_text(problem, vmin, vmax)}")
        first, why = cycle_at_hopf(problem, hopf, options)
        if first is None:
            return failed(Status.NEWTON_FAILED, why)
        hopf = _classify_hopf(problem, hopf, first)
        first, note = on_half_period(problem, first, options)
        saved = checkpoints(hopf)
        saved.begin((), first)
        runs.append(trim(run(discretisation(problem, options, first), first, options,
                             bounds_stop(problem, options, vmin, vmax, first, progress, saved.kept))))
        pts = runs[0].points
        why_end = runs[0].reason
        bridge = bridge_grazing(problem, options, runs[0], vmin, vmax, progress)
        if bridge is not None:
            runs, pts, why_end = bridge
    else:
        if start == "simulation":
            if ramp_from is None:
                first, why = cycle_from_simulation(problem, float(start_value), options, x0)
            else:
                first, why = cycle_from_ramp(problem, ramp_from, float(start_value), ramp_rate, options)
                if first is None:
                    return failed(Status.NOT_FOUND, why)
        else:
            first, why = cycle_at(problem, float(start_value), x0, float(period or problem.T_scale), options)
        if first is None:
            return failed(Status.NOT_FOUND if start == "simulation" else Status.NEWTON_FAILED, why)
        first, note = on_half_period(problem, first, options)
        r1, r2 = both_ways(problem, first, options, vmin, vmax, progress, checkpoints(hopf))
        runs = [r1, r2]
        r1_pts = clip_end(problem, r1.points, r1.stop, options, vmin, vmax)
        pts = backwards(r1_pts[1:]) + r2.points
        why_end = f"{r1.reason} / {r2.reason}"
        if r1.stop is StopReason.AMPLITUDE_FLOOR and hopf is not None and hopf.status.ok:
            hopf = _classify_hopf(problem, hopf, r1.points[-1])
    msg_head = (f"started at the Hopf point ({hopf.hopf_type}); "
                if hopf is not None and hopf.status.ok and start == "hopf" else "")
    if ramp_from is not None:
        msg_head = (f"started from the motion carried from {speed_text(ramp_from)} to "
                    f"{speed_text(float(start_value))} by a ramp at {ramp_rate:.6g} m/s^2; ")
    return assemble_branch(problem, options, pts, runs, hopf, start, prov, t_start, counts0, (vmin, vmax), why_end,
                           msg_head + note)


def continue_hunting(params, *, vmin: float | None = None, vmax: float | None = None, param: str = "V",
                     speed: float | None = None, start: str = "auto", start_value: float | None = None, x0=None,
                     ramp_from: float | None = None, ramp_rate: float = 1.0,
                     options: ContinuationOptions | None = None, progress=None, checkpoint=None) -> CycleBranch:
    """Branch of hunting cycles of the model of ``params`` between vmin and vmax; what
    ``railhopf continue`` computes, with the same defaults.

    Parameters
    ----------
    params : parameter set of a model
    vmin, vmax : float or None
        ``param='V'``: the speed range [m/s]; None takes that end from
        :func:`~.plan.default_speed_range` (the survey wheelset: 100-260 km/h; another model:
        0.6-1.4 x its linear critical speed). Otherwise the range of the named parameter (SI),
        both ends required.
    param : str          'V' or a parameter of the model, continued at the fixed ``speed`` [m/s]
    start : 'auto' | 'hopf' | 'simulation' | 'cycle'
        'auto' (default): the Hopf point, except on a model with a ``simulation_start`` f (a
        vehicle: 0.92) continued in the speed: the cycle simulated at f x its linear critical
        speed in the range, followed each way to its first fold (``max_folds=1`` unless
        ``options`` set one); when that simulation finds no cycle the branch starts at the Hopf
        point instead and ``stats['auto_start_failure']`` says why. ``stats['auto_start']`` says
        what the rule chose. The other starts as in :func:`continue_cycles`:
        'simulation' simulates at ``start_value`` (a speed for 'V'), or with ``ramp_from``
        carries the hunting there from that speed by a ramp at ``ramp_rate`` [m/s^2].
    options : ContinuationOptions or None
        None: ``ContinuationOptions()`` with the model's ``continuation_defaults`` (a vehicle:
        integrator tolerances 1e-8 / 1e-10 and longer steps, see docs/vehicles.md);
        :func:`~.plan.default_options` builds them with changes.
    x0, ramp_from, ramp_rate, progress, checkpoint : see :func:`continue_cycles`

    :func:`~.plan.hunting_plan` returns the range, start and options this call runs with,
    without running it.

    Raises
    ------
    ParameterError for an invalid range, start or start value, a parameter range without both
    ends, or a speed range left to a model without a linear critical speed in 1-200 m/s.

    Example
    -------
    >>> import railhopf as rh
    >>> from railhopf.continuation import continue_hunting
    >>> br = continue_hunting(rh.load_preset("survey2012"))  # 100-260 km/h, from the Hopf point
    >>> br.hopf_type, round(br.nonlinear_critical_speed_kmh, 1)  # doctest: +SKIP
    """
    if param != "V" and param in model_of(params).parameter_names:
        # the ends of a parameter range must be allowed values of that parameter (Kx >= 0, ...)
        for arg, v in (("vmin", vmin), ("vmax", vmax)):
            if v is None:
                continue
            try:
                params.replace(**{param: float(v)})
            except (TypeError, ValueError) as exc:
                raise ParameterError(f"{arg}={v!r} is not an allowed value of {param}: {exc}") from None
    plan = hunting_plan(params, vmin=vmin, vmax=vmax, param=param, start=start, start_value=start_value, x0=x0,
                        ramp_from=ramp_from, options=options)
    problem = cycle_problem(params, param, speed=speed)
    br = continue_cycles(problem, vmin=plan.vmin, vmax=plan.vmax, start=plan.start, start_value=plan.start_value,
                         x0=x0, ramp_from=ramp_from, ramp_rate=ramp_rate, options=plan.options, progress=progress,
                         checkpoint=checkpoint)
    if not plan.automatic:
        return br
    if plan.start == "simulation" and br.status is Status.NOT_FOUND:
        # the simulation decayed (or never oscillated): the branch that exists is the Hopf point's,
        # with the caller's options (the fold limit came with the simulated start)
        failure = f"{plan.note}: {br.message}; started at the Hopf point instead"
        br = continue_cycles(problem, vmin=plan.vmin, vmax=plan.vmax, start="hopf",
                             options=options if options is not None else default_options(params),
                             progress=progress, checkpoint=checkpoint)
        br.stats["auto_start"] = "the Hopf point: the simulated start found no cycle"
        br.stats["auto_start_failure"] = failure
    else:
        br.stats["auto_start"] = plan.note
    return br


__all__ = ["continue_cycles", "continue_hunting"]
