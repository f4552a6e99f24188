"""Driver: start a branch of cycles (at a Hopf point or from a simulated cycle), follow it by
pseudo-arclength continuation, detect and locate its special points, and build the result.

This is the one entry point of the package, ``continue_cycles(problem, ...)`` (BifurcationKit's
``continuation(problem, algorithm, options)``); ``continue_hunting(params, ...)`` builds the
problem of any model's parameter set and is what the CLI calls.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from ..errors import ParameterError
from ..models.params import model_of
from ..results import Provenance, Status
from ..simulate.options import status_from_code
from . import equilibria
from .branch import CycleBranch, HopfPoint, SpecialPoint
from .detection import changes_sign, locate
from .newton import newton, newton_reuse, null_tangent
from .options import ContinuationOptions
from .palc import BranchPoint, make_point, run, settings_of
from .problem import CycleProblem, cycle_problem
from .shooting import _flow, flow_counts, integrate


# --- starting cycles -----------------------------------------------------------------------
def cycle_at_hopf(problem: CycleProblem, hopf: HopfPoint, options: ContinuationOptions):
    """The small cycle of amplitude x0[i] = start_amplitude * x_scale[i] near a Hopf point (i the
    lateral channel), solved with the amplitude fixed (its parameter value is an unknown).
    Returns (point, reason)."""
    d = problem.dim
    i = problem.lateral_index
    x_eq = hopf.equilibrium if hopf.equilibrium is not None else np.zeros(d)
    # the first parameter guess is the Hopf value nudged up by 1e-9 of its scale: harmless for
    # Newton, and it keeps the guess off a parameter value of exactly 0 for the test systems
    lam_guess = hopf.value + 1e-9 * problem.lam_scale
    c = np.zeros(d + 2)
    c[i] = 1.0
    # a smaller first cycle where the linear guess is too far off: the car in a curve, whose
    # rear wheelsets' mode (2.82 Hz, -0.24 1/s) is nearly in 1:1 resonance with the hunting one
    # (2.80 Hz), converges from 0.002 of the y scale, not from 0.05 or 0.01
    for shrink in (1.0, 0.2, 0.04):
        eps = shrink * options.start_amplitude * problem.x_scale[i]
        z0 = np.concatenate([x_eq + eps * hopf.eigenvector.real,
                             [2 * math.pi / hopf.omega_rad_s, lam_guess]])
        z0[problem.phase_index] = x_eq[problem.phase_index]
        res = newton(problem, z0, c, x_eq[i] + eps, settings_of(options), tol=options.newton_tol,
                     max_iter=max(options.newton_max_iter, 12), max_update=50.0,
                     trivial_tol=options.trivial_tol)
        if res.converged:
            break
    if not res.converged:
        return None, f"no small cycle near the Hopf point: {res.reason}"
    t = null_tangent(problem, res.ev.jacobian)
    if t[i] < 0:  # orient towards growing amplitude
        t = -t
    return make_point(problem, res, None, t), ""


def cycle_at(problem: CycleProblem, lam: float, x0, period_guess: float, options: ContinuationOptions):
    """The cycle at parameter ``lam`` from an initial state on (or near) it; Newton with the
    parameter fixed. Returns (point, reason)."""
    d = problem.dim
    z0 = np.concatenate([np.asarray(x0, float), [period_guess, lam]])
    z0[problem.phase_index] = 0.0
    c = np.zeros(d + 2)
    c[-1] = 1.0
    res = newton(problem, z0, c, lam, settings_of(options), tol=options.newton_tol,
                 max_iter=max(options.newton_max_iter, 12), max_update=50.0, trivial_tol=options.trivial_tol)
    if not res.converged:
        return None, f"Newton from the simulated state did not converge: {res.reason}"
    t = null_tangent(problem, res.ev.jacobian)
    if t[-1] < 0:
        t = -t
    return make_point(problem, res, None, t), ""


def _section_crossing(problem, x, lam, dt, settings, max_chunks):
    """Integrate in chunks of dt until x[k] (k = phase index) crosses 0 downwards with the lateral
    channel > 0, refine the crossing time by the secant method. Returns (state on section, time)
    or None."""
    k = problem.phase_index
    i = problem.lateral_index
    t = 0.0
    for _ in range(max_chunks):
        ok, xn, _, _ = integrate(problem, x, dt, lam, settings)
        if not ok:
            return None
        if x[k] > 0 >= xn[k] and x[i] > 0:
            a, b, fa, fb = 0.0, dt, x[k], xn[k]
            xa = x
            xs = xn
            for _ in range(30):
                s = b - fb * (b - a) / (fb - fa)
                ok, xs, _, _ = integrate(problem, xa, s, lam, settings)
                if not ok:
                    return None
                if abs(xs[k]) <= 1e-13 * max(abs(problem.x_scale[k]), 1.0) or abs(b - a) < 1e-14:
                    break
                if xs[k] > 0:
                    a, fa = s, xs[k]
                    fb *= 0.5
                else:
                    b, fb = s, xs[k]
                    fa *= 0.5
            return xs, t + s
        x = xn
        t += dt
    return None


def cycle_from_simulation(problem: CycleProblem, lam: float, options: ContinuationOptions, x0=None):
    """Simulate from ``x0`` for ``transient_periods`` periods, take the state at the next maximum
    of the lateral channel and the time to the following one, and polish by Newton with lam
    fixed. Returns (point, reason).

    The default ``x0`` is the equilibrium with the lateral channel, and every other channel that
    has a grazing (flange) surface, displaced by twice its scale: a flange-touching disturbance
    of the survey wheelset, and of every wheelset of a vehicle. (A vehicle's leading wheelset
    alone is not enough: on the Cooperrider car at 100 m/s that disturbance dies out, all four
    wheelsets reach the 5.3 mm hunting cycle.)"""
    if x0 is not None:
        return _cycle_from_transient(problem, lam, options, np.asarray(x0, float))
    for x0 in _default_starts(problem, lam):
        pt, why = _cycle_from_transient(problem, lam, options, x0)
        if pt is not None or "transient simulation failed" not in why:
            return pt, why
    return pt, why


#: longest speed ramp of a ramp start [s of simulated time] (an hour: a typo in the rate is refused
#: instead of simulated)
MAX_RAMP_S = 3600.0

#: default disturbances of a simulation start, in units of each channel's scale (first first)
DISTURBANCES = (2.0, 1.6, 1.2)


def _default_starts(problem, lam, disturbances=DISTURBANCES):
    """The equilibrium with the lateral channel and every channel with a grazing surface
    displaced by each of ``DISTURBANCES`` times its scale. A transient that fails from the first
    is tried from the smaller ones (measured: the car at 100.09 m/s from 10 mm stops at 5 s with
    step_too_small; from 8 mm it does not)."""
    try:
        xe = np.array(problem.equilibrium(lam), float)
    except (ParameterError, np.linalg.LinAlgError):
        xe = np.zeros(problem.dim)
    channels = {problem.lateral_index} | {s.component for s in problem.model.surfaces if s.grazing}
    for factor in disturbances:
        x0 = xe.copy()
        for c in channels:
            x0[c] += factor * problem.x_scale[c]
        yield x0


def carried_state(problem: CycleProblem, v_from: float, v_to: float, rate: float, options: ContinuationOptions,
                  disturbances=DISTURBANCES):
    """A state of the motion that a speed ramp carries from ``v_from`` to ``v_to`` [m/s] at
    ``rate`` [m/s^2]: the hunting simulated at ``v_from`` from the default disturbance (as
    :func:`cycle_from_simulation`) until its amplitude settles, then the ramp. That is how a
    down-sweep reaches motion that no disturbance at ``v_to`` leads to: the Cooperrider car's
    asymmetric hunting below 77 m/s, carried down from its symmetric cycle at 100 m/s.
    Returns (state, reason): the state is None, with the reason, when the motion at ``v_from``
    dies out or a simulation fails. ``disturbances``: the default starts tried, in units of the
    channels' scales (:data:`DISTURBANCES`)."""
    from ..simulate import IntegratorOptions, steady_state

    x, why = None, "no start"
    T_lin = _linear_period(problem, v_from)
    for x0 in _default_starts(problem, v_from, disturbances):
        x, why = _settle(problem, v_from, options, x0, T_lin)
        if x is not None or "transient simulation failed" not in why:
            break
    if x is None:
        return None, f"at the ramp's start ({v_from:g} m/s): {why}"
    io = IntegratorOptions(rtol=max(options.rtol, 1e-8), atol=max(options.atol, 1e-10), max_steps=10_000_000)
    ss = steady_state(problem.params, v_from, x, abs(v_to - v_from) / rate,
                      speed_rate=math.copysign(rate, v_to - v_from), options=io)
    if not ss.status.ok:
        return None, f"the ramp from {v_from:g} to {v_to:g} m/s failed at t = {ss.t_end_s:.3g} s: {ss.status.value}"
    return np.array(ss.final_state, float), ""


def _cycle_from_ramp(problem, v_from, v_to, rate, options):
    """The cycle at v_to from the motion carried there from v_from, trying the next default
    disturbance when the carried motion is not near a periodic orbit: which attractor a ramp
    reaches can depend on the start (the Cooperrider car carried from 100 to 70 m/s: from 10 mm
    non-periodic motion, from 8 mm the asymmetric cycle). Returns (point, reason)."""
    why = ""
    for factor in DISTURBANCES:
        x0, why = carried_state(problem, v_from, v_to, rate, options, (factor,))
        if x0 is None:
            if "transient simulation failed" in why:
                continue
            return None, why
        pt, why = cycle_from_simulation(problem, v_to, options, x0)
        if pt is not None:
            return pt, ""
        if "decayed to the equilibrium" in why:  # nothing is carried there: no other start helps
            break
    return None, f"after the ramp from {_speed_text(v_from)}: {why}"


def _speed_text(v: float) -> str:
    """A speed [m/s] in a message: km/h as the branch reports speeds, and the m/s given."""
    return f"{v * 3.6:.6g} km/h ({v:.6g} m/s)"


def _range_text(problem, lo: float, hi: float) -> str:
    """A parameter range in a message, with its unit: speeds in km/h and m/s, others in SI."""
    if problem.is_speed and problem.model.speed_positive:
        return f"{lo * 3.6:.6g}-{hi * 3.6:.6g} km/h ({lo:.6g}-{hi:.6g} m/s)"
    return f"{problem.param} in [{lo:.6g}, {hi:.6g}] (SI)"


def _linear_period(problem, lam) -> float:
    """Period of the least stable oscillatory mode of the equilibrium at lam (the model's period
    scale where there is none)."""
    try:
        w = np.linalg.eigvals(equilibria.equilibrium_jacobian(problem, lam))
    except (ParameterError, np.linalg.LinAlgError):  # no equilibrium, or none where the model is defined
        w = np.zeros(0)
    w = w[np.abs(w.imag) > 1e-9]
    return 2 * math.pi / np.abs(w.imag[np.argmax(w.real)]) if w.size else problem.T_scale


def _cycle_from_transient(problem, lam, options, x0):
    T_lin = _linear_period(problem, lam)
    x, why = _settle(problem, lam, options, x0, T_lin)
    if x is None:
        return None, why
    settings = settings_of(options)
    c1 = _section_crossing(problem, x, lam, T_lin / 40, settings, 400)
    if c1 is None:
        return None, "the simulated motion does not cross the Poincaré section (not oscillating)"
    xs, _ = c1
    # leave the section by a quarter of the linear period first, so that the start is not taken
    # for the next crossing
    ok, xq, _, _ = integrate(problem, xs, 0.25 * T_lin, lam, settings)
    c2 = _section_crossing(problem, xq, lam, T_lin / 40, settings, 400) if ok else None
    if c2 is None:
        return None, "the simulated motion does not return to the Poincaré section"
    period = 0.25 * T_lin + c2[1]
    return cycle_at(problem, lam, xs, period, options)


def _settle(problem, lam, options, x0, T_lin):
    """Simulate from x0 at lam for up to ``transient_periods`` linear periods ``T_lin``, until the
    motion has died out or its amplitude settled. Returns (state, '') or (None, reason)."""
    i = problem.lateral_index
    # the transient only has to land near the attractor: moderate tolerances, many steps allowed
    transient = dataclasses.replace(settings_of(options), rtol=max(options.rtol, 1e-8),
                                    atol=max(options.atol, 1e-10), max_steps=10_000_000)
    # in chunks of 20 periods: stop early once the motion has died out (nothing to continue) or
    # its amplitude has settled (the attractor is reached)
    amin = options.amplitude_floor * problem.x_scale[i]
    try:
        y_eq = float(problem.equilibrium(lam)[i])
    except (ParameterError, np.linalg.LinAlgError):
        y_eq = 0.0
    x = x0
    elapsed, amp_prev, amp = 0.0, np.inf, np.inf
    while elapsed < options.transient_periods * T_lin:
        chunk = min(20 * T_lin, options.transient_periods * T_lin - elapsed)
        res = _flow(problem, x, chunk, lam, transient, False)
        code, x, ymax, ymin = res[0], np.array(res[1]), res[4], res[5]
        if int(code) != 0:
            return None, f"the transient simulation failed after {elapsed:.3g} s: {status_from_code(code).value}"
        elapsed += chunk
        # about the equilibrium's lateral value: in a curve the offset is no motion
        amp = max(abs(ymax - y_eq), abs(ymin - y_eq))
        if amp < amin or abs(amp - amp_prev) <= 1e-7 * amp:
            break
        amp_prev = amp
    if amp < amin:
        return None, (f"the simulation decayed to the equilibrium (max|{problem.model.lateral} - its equilibrium "
                      f"value| = {amp:.3g} after "
                      f"{elapsed:.3g} s): "
                      "no stable cycle reached from this disturbance")
    return x, ""


# --- the continuation driver ----------------------------------------------------------------
def _bounds_stop(problem, options, lmin, lmax, first: BranchPoint, progress=None):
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
        if progress is not None and why not in ("upper", "lower", "amplitude_floor", "state_limit"):
            count[0] += 1
            progress(count[0], pt.lam(), pt.max_abs_y())
        return why

    def _why(pt: BranchPoint):
        if pt.lam() > lmax:
            return "upper"
        if pt.lam() < lmin:
            return "lower"
        # the lateral start value changing sign means the branch went through the Hopf point onto
        # the same cycles started at their other extremum (the phase condition holds at both)
        if pt.amplitude_y() < amin or np.sign(pt.z[i]) != side:
            return "amplitude_floor"
        if pt.max_abs_y() > limit:
            return "state_limit"
        if pt.max_abs_y() > amax:
            return "amplitude_cap"
        if pt.period() > Tmax:
            return "period_cap"
        if pt.floquet.max_modulus > options.multiplier_cap(problem, pt):
            return "multiplier_cap"
        return None

    return stop


_REASONS = {
    "upper": "reached the upper end of the parameter range",
    "lower": "reached the lower end of the parameter range",
    "amplitude_floor": "the cycles shrank back to the equilibrium (amplitude floor)",
    "amplitude_cap": "the amplitude exceeded max_amplitude",
    "state_limit": ("the cycles reached the model's limit on {lateral}, beyond which a simulation "
                    "reports divergence (a wheelset that far out has derailed): the branch beyond is not computed"),
    "period_cap": "the period exceeded max_period_factor times its scale (approach to a homoclinic orbit?)",
    "fold_limit": "stopped just past the fold (max_folds): the cycles beyond it are not followed",
    "symmetric": "the cycles became symmetric again (the branch rejoined the symmetric one at a branch point)",
    "multiplier_cap": ("a Floquet multiplier exceeded its cap (max_multiplier where only single shooting is "
                       "used: on the half-period equations, in a parameter other than the speed, or with "
                       "shooting='single'; 1e12 where multiple shooting takes over): the cycles are too unstable "
                       "to continue accurately (the branch beyond is not computed); not tried: shooting='auto' "
                       "(railhopf continue --shooting auto) if it was 'single', a larger "
                       "max_multiplier with tighter integrator tolerances (rtol 1e-12), or a start='simulation' "
                       "on a stable part of the branch beyond"),
}


def _trim(r):
    """Drop the point that triggered the amplitude-floor stop (at or through the Hopf point) or
    the state-limit stop (beyond the model's limit)."""
    if r.reason in ("amplitude_floor", "state_limit") and len(r.points) > 1:
        r.points = r.points[:-1]
    return r


def _clip_end(problem, pts, why, options, lmin, lmax):
    """Replace a last point beyond lmin/lmax by the cycle located exactly at the bound (one
    corrector with the parameter fixed, from the linear interpolation between the last two)."""
    if why not in ("upper", "lower") or len(pts) < 2:
        return pts
    bound = lmax if why == "upper" else lmin
    a, b = pts[-2], pts[-1]
    frac = (bound - a.lam()) / (b.lam() - a.lam())
    c = np.zeros(a.z.size)
    c[-1] = 1.0
    near = a if frac < 0.5 else b
    guess = a.z + frac * (b.z - a.z)
    if a.half_map is not None:  # a branch of symmetric cycles stays on their half-period equations
        from .switching import symmetric_solve

        res = symmetric_solve(problem, guess, c, bound, options, J0=near.half_jacobian)
    else:
        res = newton_reuse(problem, guess, c, bound, settings_of(options), near.ev.jacobian,
                           tol=options.newton_tol, max_iter=options.newton_max_iter,
                           restarts=options.quasi_newton_restarts)
    if res.converged:
        return pts[:-1] + [make_point(problem, res, a.t)]
    return pts[:-1]


def _classify_hopf(problem, hopf: HopfPoint, small: BranchPoint) -> HopfPoint:
    """Sub/supercritical from the small cycles: subcritical when they coexist with the stable
    equilibrium (and are then unstable), supercritical when they coexist with the unstable one."""
    if hopf is None or not hopf.status.ok:
        return hopf
    direction = float(np.sign(small.lam() - hopf.value))
    eq_stable = equilibria.spectral_abscissa(problem, small.lam()) < 0
    kind = "subcritical" if eq_stable else "supercritical"
    return dataclasses.replace(hopf, hopf_type=kind, direction=direction, first_cycle_stable=small.floquet.stable)


def _provenance(problem, options, **extra):
    return Provenance.of(problem.params, options, param=problem.param, **extra)


def continue_cycles(problem: CycleProblem, *, vmin: float, vmax: float, start="hopf", start_value=None, x0=None,
                    period: float | None = None, ramp_from: float | None = None, ramp_rate: float = 1.0,
                    options: ContinuationOptions = ContinuationOptions(), progress=None) -> CycleBranch:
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
    prov = _provenance(problem, options, vmin=vmin, vmax=vmax, start=start, start_value=start_value, **ramp)

    def failed(status, msg, hopf_=hopf):
        return _empty_branch(problem, options, hopf_, start, status, msg, prov, t_start, (vmin, vmax))

    runs = []
    if start == "hopf":
        if not hopf.status.ok:
            return failed(Status.NOT_FOUND, f"no Hopf point of the equilibrium in {_range_text(problem, vmin, vmax)}")
        first, why = cycle_at_hopf(problem, hopf, options)
        if first is None:
            return failed(Status.NEWTON_FAILED, why)
        hopf = _classify_hopf(problem, hopf, first)
        first, note = _on_half_period(problem, first, options)
        runs.append(_trim(run(problem, first, options, _bounds_stop(problem, options, vmin, vmax, first, progress))))
        pts = runs[0].points
        why_end = runs[0].reason
        bridge = _bridge_grazing(problem, options, runs[0], vmin, vmax, progress)
        if bridge is not None:
            runs, pts, why_end = bridge
    else:
        if start == "simulation":
            if ramp_from is None:
                first, why = cycle_from_simulation(problem, float(start_value), options, x0)
            else:
                first, why = _cycle_from_ramp(problem, ramp_from, float(start_value), ramp_rate, options)
                if first is None:
                    return failed(Status.NOT_FOUND, why)
        else:
            first, why = cycle_at(problem, float(start_value), x0, float(period or problem.T_scale), options)
        if first is None:
            return failed(Status.NOT_FOUND if start == "simulation" else Status.NEWTON_FAILED, why)
        first, note = _on_half_period(problem, first, options)
        r1, r2 = _both_ways(problem, first, options, vmin, vmax, progress)
        runs = [r1, r2]
        r1_pts = _clip_end(problem, r1.points, r1.reason, options, vmin, vmax)
        pts = _backwards(r1_pts[1:]) + r2.points
        why_end = f"{r1.reason} / {r2.reason}"
        if r1.reason == "amplitude_floor" and hopf is not None and hopf.status.ok:
            hopf = _classify_hopf(problem, hopf, r1.points[-1])
    msg_head = (f"started at the Hopf point ({hopf.hopf_type}); "
                if hopf is not None and hopf.status.ok and start == "hopf" else "")
    if ramp_from is not None:
        msg_head = (f"started from the motion carried from {_speed_text(ramp_from)} to "
                    f"{_speed_text(float(start_value))} by a ramp at {ramp_rate:.6g} m/s^2; ")
    return assemble_branch(problem, options, pts, runs, hopf, start, prov, t_start, counts0, (vmin, vmax), why_end,
                           msg_head + note)


def _on_half_period(problem, first: BranchPoint, options):
    """With ``options.symmetric``: the start cycle corrected on the half-period equations (the
    branch from it then stays on them), and '' — or the start unchanged and the reason it is
    followed on the full-period equations."""
    if not options.symmetric:
        return first, ""
    from .switching import cycle_symmetry, symmetric_solve

    full = "followed on the full-period equations; "
    if problem.symmetry is None:
        return first, f"model {problem.model.name!r} declares no symmetry: " + full
    settings = settings_of(options)
    kind, _ = cycle_symmetry(problem, first.z, settings)
    if kind != "spatio-temporal":
        return first, f"the start cycle is not spatio-temporally symmetric ({kind}): " + full
    c = first.t / problem.z_scale
    res = symmetric_solve(problem, first.z, c, float(c @ first.z), options, settings=settings)
    if not res.converged:
        return first, f"the start cycle does not converge on the half-period equations ({res.reason}): " + full
    return make_point(problem, res, first.t), ""


def _both_ways(problem, first: BranchPoint, options, vmin, vmax, progress):
    """The runs from ``first`` against and along its tangent (each with the amplitude-floor
    point dropped)."""
    stop = _bounds_stop(problem, options, vmin, vmax, first, progress)
    back = _trim(run(problem, dataclasses.replace(first, t=-first.t), options, stop))
    return back, _trim(run(problem, first, options, stop))


def _backwards(points: list) -> list:
    """The cycles of a run in the opposite order, their tangents turned to match."""
    return [dataclasses.replace(p, t=-p.t) for p in reversed(points)]


#: where, between the stop and the far end of the range, the bridge simulates (first try first)
BRIDGE_SPEEDS = (0.25, 0.6)


def _at_grazing(problem, pt: BranchPoint) -> bool:
    if not problem._grazing:
        return False
    g = problem.grazing_test(pt.ev.tail)
    return math.isfinite(g) and abs(g) < 1e-3 * problem.x_scale[problem.lateral_index]


def _bridge_grazing(problem, options, first_run, vmin, vmax, progress):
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
            or not _at_grazing(problem, end)):
        return None
    # the contact branch lies on the side of the stop away from the Hopf point (where the
    # subcritical branch came from)
    far = vmax if end.lam() < pts[0].lam() else vmin
    for frac in BRIDGE_SPEEDS:
        lam = end.lam() + frac * (far - end.lam())
        start, _why = cycle_from_simulation(problem, lam, options)
        if start is None:
            continue
        r1, r2 = _both_ways(problem, start, options, vmin, vmax, progress)
        gap = [abs((r.points[-1].z[-1] - end.z[-1]) / problem.z_scale[-1]) for r in (r1, r2)]
        k = int(np.argmin(gap))
        toward, away = (r1, r2) if k == 0 else (r2, r1)
        if gap[k] > 1e-3 or not _at_grazing(problem, toward.points[-1]):
            continue
        away_pts = _clip_end(problem, away.points, away.reason, options, vmin, vmax)
        joined = pts + _backwards(toward.points) + away_pts[1:]
        lo, hi = sorted((end.lam(), toward.points[-1].lam()))
        kmh = problem.is_speed and problem.model.speed_positive
        where = f"[{lo * 3.6:.10g}, {hi * 3.6:.10g}] km/h" if kmh else f"{problem.param} in [{lo:.10g}, {hi:.10g}]"
        at = f"{lam * 3.6:.6g} km/h" if kmh else f"{problem.param} = {lam:.6g}"
        note = (f"bridged the grazing point {where} from a cycle simulated at {at}: the branch turns there "
                "within the integrator's projection window, single shooting steps through it from neither side")
        bridged = [dataclasses.replace(first_run, status=Status.SUCCESS, reason=note),
                   dataclasses.replace(toward, status=Status.SUCCESS, reason="grazing (from the far side)"),
                   away]
        return bridged, joined, f"{note} / {away.reason}"
    return None


def _empty_branch(problem, options, hopf, start, status, msg, prov, t_start, value_range):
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
    from . import floquet as FQ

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
            # on the half-period ones (half_map) the symmetry-breaking test is the map's own
            if kind == "branch_point" and (not symmetric or (a.half_map is None and _fold_changes(problem, pts, k))):
                continue
            if changes_sign(kind, a, b, problem):
                corrector = None
                if kind == "branch_point":
                    from .switching import cycle_symmetry, symmetric_corrector

                    # on a branch of symmetric cycles, locate on the half-period equations: the
                    # pitchfork is regular there, while the full-period corrector near it can
                    # land on the asymmetric cycles
                    if a.half_map is not None or cycle_symmetry(problem, a.z, settings_of(options))[0] == "spatio-temporal":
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
                    mu = FQ.critical_multiplier(kind, ref.floquet)
                    if kind == "branch_point" and ref.half_map is not None:
                        # nu^2 of H's eigenvalue nearest -1: on a cycle whose monodromy is only
                        # accurate to ~1e-3 (the car) the trivial and the critical multiplier, both
                        # near +1, can merge into a complex pair; H keeps them apart (+1 and -1)
                        nu = np.linalg.eigvals(ref.half_map)
                        mu = complex(nu[int(np.argmin(np.abs(nu + 1.0)))] ** 2)
                    if kind == "neimark_sacker":
                        # the pair nearest the circle can be another one that stays on it (an
                        # undamped mode): report the pair that crosses, followed to the located
                        # point (or, not located, at the end of the bracket nearer the circle)
                        from .detection import crossing_multiplier, tracked_multiplier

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


def assemble_branch(problem, options, pts, runs, hopf, start, prov, t_start, counts0, value_range, why_end,
                    msg_head="") -> CycleBranch:
    """The CycleBranch of the continuation runs ``runs`` whose cycles, in arclength order, are
    ``pts``: the end clipped to the range bound, the special points located, the statistics."""
    vmin, vmax = value_range
    # exact end at the range bound
    last_reason = runs[-1].reason
    pts = _clip_end(problem, pts, last_reason, options, vmin, vmax)
    specials = special_points(problem, pts, options)

    status = Status.SUCCESS
    codes = [r.status for r in runs]
    if Status.STEP_TOO_SMALL in codes:
        status = Status.STEP_TOO_SMALL
    elif Status.MAX_STEPS in codes:
        status = Status.MAX_STEPS
    st = problem.model.states[problem.lateral_index]
    msg = msg_head + "; ".join(_REASONS.get(r.reason, r.reason).replace(
        "{lateral}", f"{st.name} (|{st.name}| = {st.limit:g} {st.unit})") for r in runs)

    fl = [p.floquet for p in pts]
    flanges = [problem.nearest_flange(p.ev.tail) for p in pts]  # (overlap [m], surface) per cycle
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
        "equations": ("half-period" if pts and all(p.half_map is not None for p in pts)
                      else "full-period" if not any(p.half_map is not None for p in pts) else "half- and full-period"),
        "n_flows_plain": flow_counts()[0] - counts0[0],
        "n_flows_variational": flow_counts()[1] - counts0[1],
        "end": why_end,
    }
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
        (vmin, vmax), (problem, options),
        flange_overlap_m=np.array([g for g, _ in flanges], dtype=float),
        flange_surface=tuple(name for _, name in flanges),
    )


def continue_hunting(params, *, vmin: float, vmax: float, param: str = "V", speed: float | None = None,
                     start: str = "hopf", start_value: float | None = None, x0=None,
                     ramp_from: float | None = None, ramp_rate: float = 1.0,
                     options: ContinuationOptions | None = None, progress=None) -> CycleBranch:
    """Branch of hunting cycles of the model of ``params`` between vmin and vmax.

    ``param='V'``: vmin/vmax are speeds [m/s]; otherwise the range of the named parameter (SI) at
    the fixed ``speed`` [m/s]. ``start='simulation'`` simulates at ``start_value`` (a speed for
    'V'), or with ``ramp_from`` carries the hunting there from that speed by a ramp at ``ramp_rate``
    [m/s^2]. See :func:`continue_cycles`. ``options`` default to ``ContinuationOptions()`` with the
    model's ``continuation_defaults`` (a vehicle: integrator tolerances 1e-8 / 1e-10 and longer
    steps, see docs/vehicles.md).

    Example
    -------
    >>> import railhopf as rh
    >>> from railhopf.continuation import continue_hunting
    >>> br = continue_hunting(rh.load_preset("survey2012"), vmin=100/3.6, vmax=260/3.6)
    >>> br.hopf_type, round(br.nonlinear_critical_speed_kmh, 1)  # doctest: +SKIP
    """
    if param != "V" and param in model_of(params).parameter_names:
        # the ends of a parameter range must be allowed values of that parameter (Kx >= 0, ...)
        for arg, v in (("vmin", vmin), ("vmax", vmax)):
            try:
                params.replace(**{param: float(v)})
            except (TypeError, ValueError) as exc:
                raise ParameterError(f"{arg}={v!r} is not an allowed value of {param}: {exc}") from None
    if options is None:
        options = ContinuationOptions(**dict(model_of(params).continuation_defaults))
    problem = cycle_problem(params, param, speed=speed)
    return continue_cycles(problem, vmin=vmin, vmax=vmax, start=start, start_value=start_value, x0=x0,
                           ramp_from=ramp_from, ramp_rate=ramp_rate, options=options, progress=progress)


__all__ = [
    "cycle_at_hopf", "cycle_at", "cycle_from_simulation", "carried_state", "continue_cycles", "continue_hunting",
]
