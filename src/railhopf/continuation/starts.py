"""The first cycle of a branch: at a Hopf point, from a state on a cycle, from a simulation, or
from the motion a speed ramp carries to the start; and the start cycle on the half-period
equations of a symmetric cycle.

Each start returns an :class:`~.reasons.Outcome`: the cycle (a ``BranchPoint``; for
:func:`carried_state` a state), or None with the :class:`~.reasons.StartFailure` and a message
that names the numbers. It unpacks as ``(point, message)``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import ParameterError
from ..simulation import IntegratorOptions, steady_state
from ..simulation.options import status_from_code
from . import equilibria
from .branch import HopfPoint
from .halfperiod import cycle_symmetry
from .newton import newton, null_tangent
from .options import ContinuationOptions
from .palc import BranchPoint, make_point
from .po import HalfPeriod, SingleShooting
from .problem import CycleProblem
from .reasons import Outcome, StartFailure, speed_text
from .shooting import _flow, integrate, settings_of

#: longest speed ramp of a ramp start [s of simulated time] (an hour: a typo in the rate is refused
#: instead of simulated)
MAX_RAMP_S = 3600.0

#: default disturbances of a simulation start, in units of each channel's scale (first first)
DISTURBANCES = (2.0, 1.6, 1.2)


def cycle_at_hopf(problem: CycleProblem, hopf: HopfPoint, options: ContinuationOptions) -> Outcome:
    """The small cycle of amplitude x0[i] = start_amplitude * x_scale[i] near a Hopf point (i the
    lateral channel), solved with the amplitude fixed (its parameter value is an unknown).
    Returns an Outcome (point, reason)."""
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
        res = newton(SingleShooting(problem, settings_of(options)), z0, c, x_eq[i] + eps, tol=options.newton_tol,
                     max_iter=max(options.newton_max_iter, 12), max_update=50.0,
                     trivial_tol=options.trivial_tol)
        if res.converged:
            break
    if not res.converged:
        return Outcome.failed(StartFailure.NEWTON, f"no small cycle near the Hopf point: {res.reason}")
    t = null_tangent(problem, res.ev.jacobian)
    if t[i] < 0:  # orient towards growing amplitude
        t = -t
    return Outcome(make_point(problem, res, None, t))


def cycle_at(problem: CycleProblem, lam: float, x0, period_guess: float, options: ContinuationOptions) -> Outcome:
    """The cycle at parameter ``lam`` from an initial state on (or near) it; Newton with the
    parameter fixed. Returns an Outcome (point, reason)."""
    d = problem.dim
    z0 = np.concatenate([np.asarray(x0, float), [period_guess, lam]])
    z0[problem.phase_index] = 0.0
    c = np.zeros(d + 2)
    c[-1] = 1.0
    res = newton(SingleShooting(problem, settings_of(options)), z0, c, lam, tol=options.newton_tol,
                 max_iter=max(options.newton_max_iter, 12), max_update=50.0, trivial_tol=options.trivial_tol)
    if not res.converged:
        return Outcome.failed(StartFailure.NEWTON, f"Newton from the simulated state did not converge: {res.reason}")
    t = null_tangent(problem, res.ev.jacobian)
    if t[-1] < 0:
        t = -t
    return Outcome(make_point(problem, res, None, t))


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


def cycle_from_simulation(problem: CycleProblem, lam: float, options: ContinuationOptions, x0=None) -> Outcome:
    """Simulate from ``x0`` for ``transient_periods`` periods, take the state at the next maximum
    of the lateral channel and the time to the following one, and polish by Newton with lam
    fixed. Returns an Outcome (point, reason).

    The default ``x0`` is the equilibrium with the lateral channel, and every other channel that
    has a grazing (flange) surface, displaced by twice its scale: a flange-touching disturbance
    of the survey wheelset, and of every wheelset of a vehicle. (A vehicle's leading wheelset
    alone is not enough: on the Cooperrider car at 100 m/s that disturbance dies out, all four
    wheelsets reach the 5.3 mm hunting cycle.) A transient simulation that fails is tried from
    the next, smaller, disturbance of :data:`DISTURBANCES`."""
    if x0 is not None:
        return _cycle_from_transient(problem, lam, options, np.asarray(x0, float))
    for x0 in _default_starts(problem, lam):
        out = _cycle_from_transient(problem, lam, options, x0)
        if out.value is not None or out.failure is not StartFailure.TRANSIENT_FAILED:
            return out
    return out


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
                  disturbances=DISTURBANCES) -> Outcome:
    """A state of the motion that a speed ramp carries from ``v_from`` to ``v_to`` [m/s] at
    ``rate`` [m/s^2]: the hunting simulated at ``v_from`` from the default disturbance (as
    :func:`cycle_from_simulation`) until its amplitude settles, then the ramp. That is how a
    down-sweep reaches motion that no disturbance at ``v_to`` leads to: the Cooperrider car's
    asymmetric hunting below 77 m/s, carried down from its symmetric cycle at 100 m/s.
    Returns an Outcome (state, reason): the state is None, with the reason, when the motion at
    ``v_from`` dies out or a simulation fails. ``disturbances``: the default starts tried, in
    units of the channels' scales (:data:`DISTURBANCES`)."""
    disturbances = tuple(disturbances)
    if not disturbances:
        raise ParameterError("disturbances=(): give at least one disturbance (in units of the channels' scales)")
    T_lin = _linear_period(problem, v_from)
    for x0 in _default_starts(problem, v_from, disturbances):
        settled = _settle(problem, v_from, options, x0, T_lin)
        if settled.value is not None or settled.failure is not StartFailure.TRANSIENT_FAILED:
            break
    if settled.value is None:
        return settled.prefixed(f"at the ramp's start ({v_from:g} m/s): ")
    io = IntegratorOptions(rtol=max(options.rtol, 1e-8), atol=max(options.atol, 1e-10), max_steps=10_000_000)
    ss = steady_state(problem.params, v_from, settled.value, abs(v_to - v_from) / rate,
                      speed_rate=math.copysign(rate, v_to - v_from), options=io)
    if not ss.status.ok:
        return Outcome.failed(StartFailure.RAMP_FAILED, f"the ramp from {v_from:g} to {v_to:g} m/s failed at "
                              f"t = {ss.t_end_s:.3g} s: {ss.status.value}")
    return Outcome(np.array(ss.final_state, float))


def cycle_from_ramp(problem, v_from, v_to, rate, options) -> Outcome:
    """The cycle at v_to from the motion carried there from v_from, trying the next default
    disturbance when the carried motion is not near a periodic orbit: which attractor a ramp
    reaches can depend on the start (the Cooperrider car carried from 100 to 70 m/s: from 10 mm
    non-periodic motion, from 8 mm the asymmetric cycle). Returns an Outcome (point, reason)."""
    out = Outcome(None)
    for factor in DISTURBANCES:
        out = carried_state(problem, v_from, v_to, rate, options, (factor,))
        if out.value is None:
            if out.failure is StartFailure.TRANSIENT_FAILED:
                continue
            return out
        out = cycle_from_simulation(problem, v_to, options, out.value)
        if out.value is not None:
            return out
        if out.failure is StartFailure.DECAYED:  # nothing is carried there: no other start helps
            break
    return out.prefixed(f"after the ramp from {speed_text(v_from)}: ")


def _linear_period(problem, lam) -> float:
    """Period of the least stable oscillatory mode of the equilibrium at lam (the model's period
    scale where there is none)."""
    try:
        w = np.linalg.eigvals(equilibria.equilibrium_jacobian(problem, lam))
    except (ParameterError, np.linalg.LinAlgError):  # no equilibrium, or none where the model is defined
        w = np.zeros(0)
    w = w[np.abs(w.imag) > 1e-9]
    return 2 * math.pi / np.abs(w.imag[np.argmax(w.real)]) if w.size else problem.T_scale


def _cycle_from_transient(problem, lam, options, x0) -> Outcome:
    T_lin = _linear_period(problem, lam)
    settled = _settle(problem, lam, options, x0, T_lin)
    if settled.value is None:
        return settled
    x = settled.value
    settings = settings_of(options)
    c1 = _section_crossing(problem, x, lam, T_lin / 40, settings, 400)
    if c1 is None:
        return Outcome.failed(StartFailure.NO_SECTION,
                              "the simulated motion does not cross the Poincaré section (not oscillating)")
    xs, _ = c1
    # leave the section by a quarter of the linear period first, so that the start is not taken
    # for the next crossing
    ok, xq, _, _ = integrate(problem, xs, 0.25 * T_lin, lam, settings)
    c2 = _section_crossing(problem, xq, lam, T_lin / 40, settings, 400) if ok else None
    if c2 is None:
        return Outcome.failed(StartFailure.NO_SECTION, "the simulated motion does not return to the Poincaré section")
    period = 0.25 * T_lin + c2[1]
    return cycle_at(problem, lam, xs, period, options)


def _settle(problem, lam, options, x0, T_lin) -> Outcome:
    """Simulate from x0 at lam for up to ``transient_periods`` linear periods ``T_lin``, until the
    motion has died out or its amplitude settled. Returns an Outcome (state, reason)."""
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
            return Outcome.failed(StartFailure.TRANSIENT_FAILED, f"the transient simulation failed after "
                                  f"{elapsed:.3g} s: {status_from_code(code).value}")
        elapsed += chunk
        # about the equilibrium's lateral value: in a curve the offset is no motion
        amp = max(abs(ymax - y_eq), abs(ymin - y_eq))
        if amp < amin or abs(amp - amp_prev) <= 1e-7 * amp:
            break
        amp_prev = amp
    if amp < amin:
        return Outcome.failed(StartFailure.DECAYED, (
            f"the simulation decayed to the equilibrium (max|{problem.model.lateral} - its equilibrium "
            f"value| = {amp:.3g} after "
            f"{elapsed:.3g} s): "
            "no stable cycle reached from this disturbance"))
    return Outcome(x)


def on_half_period(problem, first: BranchPoint, options):
    """With ``options.symmetric``: the start cycle corrected on the half-period equations (the
    branch from it then stays on them), and '' — or the start unchanged and the reason it is
    followed on the full-period equations."""
    if not options.symmetric:
        return first, ""
    full = "followed on the full-period equations; "
    if problem.symmetry is None:
        return first, f"model {problem.model.name!r} declares no symmetry: " + full
    settings = settings_of(options)
    kind, _ = cycle_symmetry(problem, first.z, settings)
    if kind != "spatio-temporal":
        return first, f"the start cycle is not spatio-temporally symmetric ({kind}): " + full
    c = first.t / problem.z_scale
    res = HalfPeriod(problem, settings).correct(first.z, c, float(c @ first.z), options)
    if not res.converged:
        return first, f"the start cycle does not converge on the half-period equations ({res.reason}): " + full
    return make_point(problem, res, first.t), ""


__all__ = ["MAX_RAMP_S", "DISTURBANCES", "cycle_at_hopf", "cycle_at", "cycle_from_simulation", "carried_state",
           "cycle_from_ramp", "on_half_period"]
