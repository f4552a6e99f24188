"""``simulate`` (a stored run) and ``steady_state`` (measures only): validation, the call into the
compiled loop ``_loop.integrate``, and the assembly of the result objects."""

from __future__ import annotations

import math
import threading
import time

import numpy as np

from ..compiled import integrator as L
from ..compiled.engines import engine
from ..errors import ParameterError
from ..models.params import model_of
from ..results import Provenance, Status
from .options import IntegratorOptions, status_from_code
from .trajectory import Crossing, IntegratorStats, SteadyState, Trajectory

#: samples a stored run may hold (5 float64 each: 8 GB) — beyond that the allocation fails anyway
_MAX_SAMPLES = 2e8

_STOP = {L.STOP_END_TIME: "end_time", L.STOP_V_STOP: "v_stop"}


def _check_finite(value, name, positive=False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}={value!r} is not a number") from None
    if not math.isfinite(v) or (positive and v <= 0.0):
        raise ParameterError(f"{name}={value!r} is not allowed: need a finite number{' > 0' if positive else ''}")
    return v


def _validate(params, speed, x0, duration, options, switching, speed_rate, t0, v_stop):
    model = model_of(params)
    if not isinstance(options, IntegratorOptions):
        raise ParameterError(f"options must be an IntegratorOptions, not {type(options).__name__}")
    V0 = model.check_speed(speed)
    x = model.check_state(x0)
    T = _check_finite(duration, "duration", positive=True)
    if options.save_dt is not None and T / options.save_dt > _MAX_SAMPLES:
        raise ParameterError(f"duration={T:g} s with options.save_dt={options.save_dt:g} s would store "
                             f"{T / options.save_dt:.3g} samples (at most {_MAX_SAMPLES:.0e}); give a larger save_dt")
    rate = _check_finite(speed_rate, "speed_rate")
    t0 = _check_finite(t0, "t0")
    if switching is None:
        switching = options.switching
    elif not isinstance(switching, bool):
        raise ParameterError(f"switching={switching!r} must be True, False or None (use options.switching)")
    vs = 0.0
    if v_stop is not None:
        vs = model.check_speed(v_stop, "v_stop")
        if rate == 0.0 or (rate > 0) != (vs > V0):
            raise ParameterError(f"v_stop={v_stop!r} m/s is never reached from speed={V0:g} m/s with "
                                 f"speed_rate={rate:g} m/s^2; give a v_stop in the ramp's direction or none")
    v_end = V0 + rate * T
    if model.speed_positive and v_end <= 0.0 and (v_stop is None or vs <= 0.0):
        raise ParameterError(f"the speed ramp speed={V0:g} m/s, speed_rate={rate:g} m/s^2 reaches V <= 0 "
                             f"before duration={T:g} s; the creep forces need V > 0: give v_stop > 0 or a "
                             "shorter duration")
    return V0, x, T, rate, t0, switching, vs


#: a run of more state-seconds than this (states x simulated seconds: 4 s of the 66-state car, 50 s
#: of the 4-state wheelset) is integrated in a worker thread when called from the main thread, so
#: that Ctrl-C ends it within a step: the interpreter delivers a signal only to the main thread, and
#: only between bytecodes, never while compiled code runs there. Below it the thread's start
#: (~50 us) would be a noticeable part of the run.
_THREAD_ABOVE = 200.0


def _call(params, V0, x, T, rate, t0, vs, options, switching, record, t_tail):
    """(Run, interrupted): the compiled run, and whether Ctrl-C (a KeyboardInterrupt in the main
    thread) ended it early -- the Run then holds everything integrated up to that step."""
    model = params.model
    xlim = model.limits(options.divergence_limits)
    h0 = float(options.first_step) if options.first_step is not None else 0.0
    hmax = float(options.max_step) if options.max_step is not None else 0.0
    save_dt = float(options.save_dt) if options.save_dt is not None else 0.0
    eng = engine(model)
    args = (*eng.args, x.copy(), model.dim, False, float(t0), float(t0 + T), float(V0), float(rate), float(vs),
            model.pack(params), float(options.rtol), float(options.atol), h0, hmax, int(options.max_steps),
            bool(switching), xlim, int(record), save_dt, float(t_tail), options.method_code)
    stop = np.zeros(1, np.int64)
    if T * model.dim <= _THREAD_ABOVE or threading.current_thread() is not threading.main_thread():
        return L.Run._make(eng.loop.integrate(*args, stop)), False
    return _interruptible(eng.loop.integrate, args, stop)


def _interruptible(fn, args, stop):
    """fn(*args, stop) in a worker thread (fn releases the GIL); a KeyboardInterrupt while the
    main thread waits sets stop[0], and fn ends at its next step with what it has."""
    out, done = {}, threading.Event()

    def work():
        try:
            out["run"] = fn(*args, stop)
        except BaseException as exc:  # noqa: BLE001 - re-raised in the calling thread
            out["error"] = exc
        finally:
            done.set()

    worker = threading.Thread(target=work, name="railhopf-integrate", daemon=True)
    worker.start()
    interrupted = False
    # an Event, not Thread.join(timeout): a KeyboardInterrupt inside join can leave the thread
    # marked as ended while it still runs
    while not done.is_set():
        try:
            done.wait(0.25)
        except KeyboardInterrupt:
            stop[0] = 1
            interrupted = True
    worker.join()
    if "error" in out:
        raise out["error"]
    return L.Run._make(out["run"]), interrupted


def _stop_reason(code, stop):
    st = status_from_code(code)
    return _STOP[int(stop)] if st.ok else st.code


def _provenance(params, options, switching, **extra):
    return Provenance.of(params, options, switching_effective=switching, **extra)


def simulate(params, speed: float, x0, duration: float, *,
             options: IntegratorOptions = IntegratorOptions(), switching: bool | None = None,
             speed_rate: float = 0.0, t0: float = 0.0, v_stop: float | None = None,
             progress=None) -> Trajectory:
    """Simulate the model of ``params`` from ``x0`` for ``duration`` seconds.

    Parameters
    ----------
    params : parameter set of a model (e.g. ``railhopf.load_preset("survey2012")``)
    speed : float
        Forward speed [m/s] (> 0); with ``speed_rate`` the speed at t0.
    x0 : sequence of floats
        Initial state, one entry per state of the model (survey wheelset: y [m], yd [m/s],
        psi [rad], psid [rad/s]).
    duration : float
        Simulated time [s] (> 0).
    options : IntegratorOptions
        Tolerances, step limits, divergence limits, sampling (``save_dt``).
    switching : bool or None
        Overrides ``options.switching`` when given.
    speed_rate : float
        dV/dt [m/s^2] for a speed ramp V(t) = speed + speed_rate (t - t0) (default 0).
    t0 : float
        Start time [s].
    v_stop : float or None
        End the ramp (status SUCCESS, ``stop_reason='v_stop'``) when V reaches it [m/s].
    progress : callable or None
        ``progress(t_done_s, duration_s)`` is called after each of ~50 chunks; the run is then
        integrated chunk by chunk (each restart re-selects the first step, which changes the
        result only at the level of the tolerances). In chunks, ``options.max_wall_s`` ends the
        run with ``Status.INTERRUPTED`` and the chunks done.

    Ctrl-C during a long run (more than a few state-seconds, called from the main thread) ends it
    within a step: ``Status.INTERRUPTED``, ``stop_reason='interrupted'``, with every sample
    integrated so far (the compiled loop runs in a worker thread and stops at its next step).

    Returns
    -------
    Trajectory
        Samples, located crossings, extrema and Poincare points, statistics, ``status``.
        A divergent run (a state beyond its divergence limit, or non-finite) ends with
        ``Status.DIVERGED`` at ``t_end_s``; the step cap with ``Status.MAX_STEPS``.

    Raises
    ------
    ParameterError
        Bad input: non-positive speed or duration, a state that is not one finite number per
        state of the model, a ramp that reaches V <= 0, a v_stop that is never reached.

    Example
    -------
    >>> import railhopf as rh
    >>> tr = rh.simulate(rh.load_preset("survey2012"), 170 / 3.6, (0.02, 0, 0, 0), 5.0)
    >>> tr.status.ok
    True
    """
    V0, x, T, rate, t0, switching, vs = _validate(params, speed, x0, duration, options, switching, speed_rate,
                                                  t0, v_stop)
    record = L.REC_GRID if options.save_dt is not None else L.REC_STEPS
    if progress is None and options.max_wall_s is None:
        chunks = [(t0, T)]
    else:
        n = 50
        step = T / n
        if options.save_dt is not None:
            step = max(options.save_dt, math.ceil(step / options.save_dt) * options.save_dt)
        edges = [t0 + k * step for k in range(int(math.ceil(T / step - 1e-9)))] + [t0 + T]
        chunks = [(a, b - a) for a, b in zip(edges[:-1], edges[1:]) if b - a > 0]

    model = params.model
    d = model.dim
    ts, xs, cr_t, cr_k, cr_d, pt, px, et, ek, ev = ([] for _ in range(10))
    stats = IntegratorStats(0, 0, 0, 0)
    state = x
    code, stop, t_end = L.ST_SUCCESS, L.STOP_END_TIME, t0
    interrupted = None
    wall0 = time.perf_counter()
    for i, (a, dur) in enumerate(chunks):
        if i > 0 and options.max_wall_s is not None and time.perf_counter() - wall0 > options.max_wall_s:
            interrupted = f"the wall-clock limit max_wall_s={options.max_wall_s:g} s was reached"
            break
        Va = V0 + rate * (a - t0)
        try:
            res, hit = _call(params, Va, state, dur, rate, a, vs, options, switching, record, a)
        except KeyboardInterrupt:
            if len(chunks) == 1:
                raise
            interrupted = "Ctrl-C"
            break
        if hit:
            interrupted = "Ctrl-C"
        code, stop, t_end, z = int(res.status), int(res.stop_reason), float(res.t_end), res.z_end
        s = res.stats
        stats = stats + IntegratorStats(int(s[0]), int(s[1]), int(s[2]), int(s[3]))
        first = 0 if i == 0 else 1  # a chunk's first sample repeats the previous chunk's last
        ts.append(res.ts[first:])
        xs.append(res.xs[first:])
        cr_t.append(res.cross_t)
        cr_k.append(res.cross_k)
        cr_d.append(res.cross_dir)
        pt.append(res.poinc_t)
        px.append(res.poinc_x)
        et.append(res.ext_t)
        ek.append(res.ext_k)
        ev.append(res.ext_v)
        state = z[:d].copy()
        if progress is not None:
            try:
                progress(t_end - t0, T)
            except KeyboardInterrupt:  # Ctrl-C while the progress bar was drawn: keep this chunk
                interrupted = "Ctrl-C"
                break
        if code != L.ST_SUCCESS or stop == L.STOP_V_STOP or interrupted is not None:
            break
    status = status_from_code(code) if interrupted is None else Status.INTERRUPTED
    if interrupted is not None:
        stop = -1
    names = [srf.name for srf in model.surfaces]
    crossings = tuple(Crossing(float(t), names[int(k)], int(dn))
                      for t, k, dn in zip(np.concatenate(cr_t), np.concatenate(cr_k), np.concatenate(cr_d)))
    et, ek, ev = np.concatenate(et), np.concatenate(ek), np.concatenate(ev)
    lat, yaw = _extrema_of(et, ek, ev, 0), _extrema_of(et, ek, ev, 1 if model.yaw is not None else -1)
    return Trajectory(
        t_s=np.concatenate(ts), states=np.concatenate(xs).reshape(-1, d), crossings=crossings, stats=stats,
        status=status, stop_reason="interrupted" if interrupted else _stop_reason(code, stop), t0_s=t0, t_end_s=t_end, duration_s=T, x0=x,
        final_state=state, speed_ms=V0, speed_rate=rate,
        poincare_t_s=np.concatenate(pt), poincare_states=np.concatenate(px).reshape(-1, d),
        lateral_extrema_t_s=lat[0], lateral_extrema_m=lat[1], yaw_extrema_t_s=yaw[0], yaw_extrema_rad=yaw[1],
        provenance=_provenance(params, options, switching, speed_ms=V0, speed_rate_ms2=rate, t0_s=t0,
                               duration_s=T, x0=x, v_stop_ms=v_stop),
        model=model,
    )


def _extrema_of(et, ek, ev, slot):
    """(times, values) of the located extrema of tracked slot ``slot`` (empty for slot < 0)."""
    sel = ek == slot
    return et[sel].copy(), ev[sel].copy()


def steady_state(params, speed: float, x0, duration: float, *, tail_fraction: float = 0.25,
                 options: IntegratorOptions = IntegratorOptions(), switching: bool | None = None,
                 speed_rate: float = 0.0, t0: float = 0.0, v_stop: float | None = None) -> SteadyState:
    """Run like :func:`simulate` but keep only the steady measures (no time history stored).

    The extremes of the lateral and yaw channels (the model's ``lateral`` and ``yaw`` states) over
    the last ``tail_fraction`` of the run, every Poincare point (a maximum of the lateral channel
    with a positive value) and the final state are located inside the compiled loop, so the cost is
    that of the integration alone -- the mode for sweeps and bifurcation diagrams.

    Returns
    -------
    SteadyState
        ``lateral_max_m``/``lateral_min_m``, ``yaw_max_rad``/``yaw_min_rad``, ``max_abs_lateral_m``,
        ``max_abs_yaw_rad``, ``frequency_hz``, ``converged_cycle``,
        ``poincare_t_s``/``poincare_states``, ``final_state``, ``status``, ``stats``.

    Raises
    ------
    ParameterError
        As :func:`simulate`, or ``tail_fraction`` outside (0, 1].
    """
    V0, x, T, rate, t0, switching, vs = _validate(params, speed, x0, duration, options, switching, speed_rate,
                                                  t0, v_stop)
    f = float(tail_fraction) if isinstance(tail_fraction, (int, float)) else None
    if f is None or not (0.0 < f <= 1.0):
        raise ParameterError(f"tail_fraction={tail_fraction!r} must be in (0, 1]")
    t_end_planned = t0 + T
    if vs > 0.0 and rate != 0.0:
        t_end_planned = min(t_end_planned, t0 + (vs - V0) / rate)
    t_tail = t_end_planned - f * (t_end_planned - t0)
    res, hit = _call(params, V0, x, T, rate, t0, vs, options, switching, L.REC_NONE, t_tail)
    if hit:
        raise KeyboardInterrupt  # a steady state measured on part of its window is none
    model = params.model
    code, stop, t_end, z, s, tail = int(res.status), int(res.stop_reason), float(res.t_end), res.z_end, res.stats, res.tail
    iy = model.yaw_index
    if t_end < t_end_planned:  # stopped early: the window is the last fraction of what was run
        t_tail = t_end - f * (t_end - t0)
        # extremes in the shortened window from the located extrema (the kernel's window was later)
        tail = np.empty((2, 2))
        for slot, c in ((0, model.lateral_index), (1, iy)):
            if c < 0:
                continue
            sel = (res.ext_k == slot) & (res.ext_t >= t_tail)
            v = np.concatenate([res.ext_v[sel], [z[c]]])
            tail[slot] = v.max(), v.min()
    ext_y = _extrema_of(res.ext_t, res.ext_k, res.ext_v, 0)
    nan = float("nan")
    psi = (float(tail[1, L.TAIL_MAX]), float(tail[1, L.TAIL_MIN])) if iy >= 0 else (nan, nan)
    return SteadyState(
        status=status_from_code(code), stop_reason=_stop_reason(code, stop), speed_ms=V0, speed_rate=rate,
        t0_s=t0, t_end_s=t_end, tail_start_s=t_tail, x0=x, final_state=z[:model.dim].copy(),
        lateral_max_m=float(tail[0, L.TAIL_MAX]), lateral_min_m=float(tail[0, L.TAIL_MIN]),
        yaw_max_rad=psi[0], yaw_min_rad=psi[1],
        poincare_t_s=res.poinc_t.copy(), poincare_states=res.poinc_x.copy(),
        stats=IntegratorStats(int(s[0]), int(s[1]), int(s[2]), int(s[3])),
        provenance=_provenance(params, options, switching, speed_ms=V0, speed_rate_ms2=rate, t0_s=t0,
                               duration_s=T, x0=x, v_stop_ms=v_stop, tail_fraction=f),
        model=model,
        lateral_extrema_t_s=ext_y[0], lateral_extrema_m=ext_y[1],
    )


__all__ = ["simulate", "steady_state"]
