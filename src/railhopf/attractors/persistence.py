"""Does hunting persist at one speed? The envelope of the lateral channel over successive
windows, and what kind of attractor it is.

The verdict reads the *envelope* A_k = max|y - y_eq| of window k (y_eq the lateral channel at
the equilibrium: 0 on straight track, the curving offset in a curve; where the window's half
range is below the hunting threshold, that half range: a motion at rest elsewhere is not
hunting), never one window alone:

1. collapsed: A_k below the death level (a fraction of the envelope the test started with, or
   the hunting threshold) -> dies;
2. otherwise, over the last windows split in three equal thirds with means a1, a2, a3 and a
   noise floor from the scatter inside the thirds (non-periodic motion) or ``rtol`` a3:
   * no decrease beyond the noise (steady or growing) -> persists;
   * a drop of more than 5 % that is not slowing down (a collapse under way) -> dies;
   * a decay that slows down: its geometric (Aitken) limit a3 - d2^2 / (d1 - d2), d = the
     decrements; a limit above half the envelope is a cycle being approached -> persists, one
     near rest a slowly decaying transient -> dies;
   * anything else (a slow steady drift) is undecided: the observation is doubled, up to
     ``max_extensions`` times, and then the sign of the trend decides -- a slowly decaying
     transient is not hunting, a slowly growing or steady one is.

A refinement test ends at a collapse, or after half its windows when their envelope shows no
decrease at all (rule 2's first case on them); a sweep or start test also when two successive
windows agree to ``rtol``.

Every rule compares envelopes, not times, so the verdict does not depend on the window length;
what the window length sets is how long the test looks (a ghost of a cycle that has just
disappeared at a fold of cycles holds the envelope for a time ~ 1/sqrt(V_fold - V)): the tests
show that doubling it moves the nonlinear critical speed by less than its resolution.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass

import numpy as np

from ..results import Status
from ..sweep import classify_motion, hunting_peaks


class Verdict(enum.StrEnum):
    """What a persistence test concluded about the hunting at its speed (not a numerical outcome:
    that is the record's ``status``); the values are what the attractor table and JSON show."""

    PERSISTS = "persists"
    DIES = "dies"
    UNDECIDED = "undecided"


PERSISTS, DIES, UNDECIDED = Verdict.PERSISTS, Verdict.DIES, Verdict.UNDECIDED

#: a drop of the envelope beyond this fraction, not slowing down, is a collapse under way
COLLAPSE_DROP = 0.05


def envelope_verdict(amplitudes, death_level: float, rtol: float = 1e-3) -> tuple[str, str]:
    """(verdict, reason) of a sequence of window envelopes [m] (see the module docstring).

    ``verdict`` is 'persists', 'dies' or 'undecided'. Fewer than three windows can only be
    collapsed or undecided.
    """
    A = np.asarray(amplitudes, float)
    if A.size == 0:
        return UNDECIDED, "no window"
    if not np.isfinite(A[-1]) or A[-1] < death_level:
        return DIES, f"collapsed: envelope {A[-1]:.3g} m below the death level {death_level:.3g} m"
    if A.size < 3:
        return UNDECIDED, "fewer than three windows"
    k = A.size // 3
    parts = (A[A.size - 3 * k:A.size - 2 * k], A[A.size - 2 * k:A.size - k], A[A.size - k:])
    a1, a2, a3 = (float(np.mean(p)) for p in parts)
    # the scatter of the window maxima of non-periodic motion, from the second differences (a
    # smooth trend has almost none: the scatter about a block's mean would count the trend as
    # noise); three standard errors of the difference of two block means
    d2nd = np.abs(np.diff(A, 2))
    sigma = 1.4826 * float(np.median(d2nd)) / math.sqrt(6.0) if d2nd.size else 0.0
    tol = max(3.0 * sigma * math.sqrt(2.0 / k), rtol * a3)
    d1, d2 = a1 - a2, a2 - a3
    if d1 <= tol and d2 <= tol:
        return PERSISTS, f"steady or growing envelope ({a1:.4g}, {a2:.4g}, {a3:.4g} m)"
    drop = (a1 - a3) / a1 if a1 > 0 else 0.0
    if drop > COLLAPSE_DROP and d2 >= d1 - tol:
        return DIES, f"collapse under way: envelope {a1:.4g} -> {a3:.4g} m, not slowing down"
    if d1 - d2 > tol:
        limit = a3 - d2 * d2 / (d1 - d2) if d2 > 0 else a3
        if limit > max(death_level, 0.5 * a1):
            return PERSISTS, f"envelope levelling off at {limit:.4g} m ({a1:.4g}, {a2:.4g}, {a3:.4g} m)"
        return DIES, f"decaying towards rest (geometric limit {limit:.3g} m)"
    return UNDECIDED, f"slow drift of the envelope ({a1:.4g}, {a2:.4g}, {a3:.4g} m)"


def trend_verdict(amplitudes) -> tuple[str, str]:
    """The last word on an undecided envelope: the sign of its least-squares trend over the
    second half (decaying: dies; steady or growing: persists)."""
    A = np.asarray(amplitudes, float)
    h = A[A.size // 2:]
    slope = float(np.polyfit(np.arange(h.size), h, 1)[0]) if h.size >= 2 else 0.0
    if slope < 0:
        return DIES, f"slowly decaying envelope ({slope:.3g} m per window over the second half)"
    return PERSISTS, f"steady or slowly growing envelope ({slope:+.3g} m per window over the second half)"


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SpeedTask:
    """One speed to test (picklable: what a runner's worker needs)."""

    params: object
    speed_ms: float
    x0: tuple
    displacement: bool       # x0 is a displacement from the equilibrium (a start), not a state
    mode: str                # 'start', 'sweep' or 'refine'
    options: object          # AttractorOptions
    tag: str = ""
    #: give a non-periodic attractor its largest Lyapunov exponent now (False: the caller
    #: classifies the records it keeps, with :func:`classify`)
    classify: bool = True


def equilibrium(model, params, speed) -> tuple[bool, np.ndarray]:
    """(found, x) of the equilibrium at ``speed``: 0 on straight track, the quasi-static curving
    position in a curve."""
    ok, x = model.equilibrium_packed(float(speed), model.pack(params))
    return bool(ok), np.asarray(x, float)


def _centre(found: bool, x_eq, y, lat) -> float:
    """The value of the lateral channel the envelope is measured from: its equilibrium value, or
    where Newton found no equilibrium (a curve at a cant deficiency that presses a wheelset into
    its flange) the middle of the window's range -- never 0, which in a curve is no rest position."""
    if found:
        return float(x_eq[lat])
    return 0.5 * (float(np.max(y)) + float(np.min(y))) if np.size(y) else 0.0


def _lateral_range(y, extrema) -> tuple[float, float]:
    """(max, min) [m] of the lateral channel over a window's samples and its located extrema."""
    hi, lo = float(y.max()), float(y.min())
    if extrema.size:
        hi, lo = max(hi, float(extrema.max())), min(lo, float(extrema.min()))
    return hi, lo


def _window_envelope(y, extrema, y_eq: float, threshold: float) -> float:
    """The envelope [m] of one window: max|y - y_eq| over its samples and located extrema, or,
    where the window's oscillation (half its range) is below the hunting threshold, that half
    range. A motion that has come to rest away from the equilibrium Newton found (in a curve,
    another quasi-static position of a wheelset near the table's contact-point jumps: the car
    in the 1600 m curve sits 0.1-0.4 mm off it below 36 m/s) is at rest, not hunting."""
    hi, lo = _lateral_range(y, extrema)
    half_range = 0.5 * (hi - lo)
    if half_range < threshold:
        return half_range
    return max(hi - y_eq, y_eq - lo, 0.0)


def _clearances(model, params, states):
    """(smallest clearance [m] to a grazing surface over the window, that surface's name): the
    surface offset minus the largest excursion towards it, at the integrator's steps."""
    if not model.n_surfaces or states.size == 0:
        return float("nan"), ""
    c = model.surface_offsets(params)
    best, name = math.inf, ""
    for k, s in enumerate(model.surfaces):
        if not s.grazing:
            continue
        col = states[:, s.component]
        gap = float(c[k] - col.max()) if c[k] > 0 else float(col.min() - c[k])
        if gap < best:
            best, name = gap, s.name
    return (best, name) if math.isfinite(best) else (float("nan"), "")


def run_speed(task: SpeedTask) -> dict:
    """Integrate window after window at ``task.speed_ms`` until the envelope verdict; return the
    record (JSON-able dict) of the test and of the attractor seen in its last window."""
    from ..simulation import simulate
    from ..simulation.lyapunov import lyapunov_exponents

    cpu0 = time.thread_time()
    o = task.options
    params, model = task.params, task.params.model
    integ = o.integrator_for(model)
    found, x_eq = equilibrium(model, params, task.speed_ms)
    lat = model.lateral_index
    y_eq = float(x_eq[lat]) if found else None
    x = np.asarray(task.x0, float) + (x_eq if (task.displacement and found) else 0.0)
    base = {"sweep": o.sweep_windows, "refine": o.observe_windows, "start": o.start_windows}[task.mode]
    window = o.window_s if task.mode == "refine" else o.path_window_s
    amps: list[float] = []
    verdict, reason = UNDECIDED, ""
    status = Status.SUCCESS
    last = None
    t = 0.0
    limit = base
    extensions = 0
    death = None
    n_steps = 0
    while True:
        tr = simulate(params, task.speed_ms, x, window, options=integ)
        n_steps += tr.stats.n_accepted
        if not tr.status.ok or not np.all(np.isfinite(tr.final_state)):
            status = tr.status if not tr.status.ok else Status.DIVERGED
            verdict, reason = DIES, f"the simulation failed at t = {t + tr.t_end_s:.4g} s of this test: {status.value}"
            break
        t += window
        x = np.asarray(tr.final_state, float)
        y = tr.states[:, lat]
        if y_eq is None:
            y_eq = _centre(False, x_eq, y, lat)
        a = _window_envelope(y, tr.lateral_extrema_m, y_eq, o.hunting_threshold_m)
        amps.append(a)
        last = tr
        if death is None:
            # the envelope the test starts from: the first window's (the start's own size for a
            # start, whose first window may still be growing)
            ref = a if task.mode != "start" else max(a, abs(float(task.x0[lat])))
            death = max(o.hunting_threshold_m, o.death_fraction * ref)
            if task.mode == "start":
                death = o.hunting_threshold_m
        if a < death:
            verdict, reason = envelope_verdict(amps, death, o.rtol)
            break
        n = len(amps)
        if task.mode == "refine" and n == max(3, o.observe_windows // 2):
            # an envelope without any decrease over half the observation is taken as it is; a
            # ghost of a lost cycle shows its decay from the start (DYTSI's 55.0 m/s: 8.49, 8.41,
            # 8.36 mm ... in its first seconds)
            v, why = envelope_verdict(amps, death, o.rtol)
            if v == PERSISTS and why.startswith("steady"):
                verdict, reason = v, why + f" over the first {t:g} s"
                break
        if task.mode != "refine" and n >= 2 and abs(amps[-1] - amps[-2]) <= o.rtol * amps[-1] and (
                task.mode == "sweep" or a > o.hunting_threshold_m):
            verdict, reason = PERSISTS, f"settled: two windows agree to {o.rtol:g} ({amps[-2]:.5g}, {amps[-1]:.5g} m)"
            break
        if n >= limit:
            verdict, reason = envelope_verdict(amps, death, o.rtol)
            if verdict != UNDECIDED:
                break
            if extensions >= o.max_extensions:
                verdict, reason = trend_verdict(amps)
                reason += f" after {t:g} s"
                break
            extensions += 1
            limit *= 2
    rec = {
        "speed_ms": float(task.speed_ms), "mode": task.mode, "tag": task.tag, "verdict": verdict, "reason": reason,
        "status": status.code, "envelope_m": [float(v) for v in amps], "simulated_s": t, "n_steps": n_steps,
        "equilibrium_y_m": y_eq if y_eq is not None else float("nan"), "equilibrium_found": found,
        "x_final": [float(v) for v in x], "death_level_m": death,
        "amplitude_m": amps[-1] if amps else float("nan"),
    }
    rec.update(_describe(task, last, rec["equilibrium_y_m"], verdict == PERSISTS, o, integ, lyapunov_exponents))
    rec["cpu_s"] = time.thread_time() - cpu0
    return rec


def _describe(task, tr, y_eq, hunting, o, integ, lyapunov_exponents) -> dict:
    """The attractor of the last window: motion type, frequency, period, symmetry, grazing (flange) contact."""
    nan = float("nan")
    out = {"motion": "rest" if not hunting else "unknown", "frequency_hz": nan, "period_s": nan,
           "lateral_max_m": nan, "lateral_min_m": nan, "symmetric": None, "lean_m": nan,
           "grazing_clearance_m": nan, "grazing_surface": "", "grazing_contact": None, "lyapunov_per_s": nan}
    if tr is None:
        return out
    params, model = task.params, task.params.model
    y = tr.states[:, model.lateral_index]
    ymax, ymin = _lateral_range(y, tr.lateral_extrema_m)
    out.update(lateral_max_m=ymax, lateral_min_m=ymin)
    gap, surface = _clearances(model, params, tr.states)
    crossed = any(c.surface in {s.name for s in model.surfaces if s.grazing} for c in tr.crossings)
    out.update(grazing_clearance_m=gap, grazing_surface=surface,
               grazing_contact=(bool(crossed or gap <= 0) if surface else None))
    if not hunting:
        return out
    amp = max(ymax - y_eq, y_eq - ymin)
    lean = (ymax - y_eq) + (ymin - y_eq)
    if model.symmetry_for(params) is not None:
        out.update(symmetric=bool(abs(lean) <= 10 * o.rtol * amp), lean_m=lean)
    pt, py = hunting_peaks(tr.lateral_extrema_t_s, tr.lateral_extrema_m, y_eq)
    motion = classify_motion(py, amp, o.poincare_rtol)
    freq = float((pt.size - 1) / (pt[-1] - pt[0])) if pt.size >= 3 and pt[-1] > pt[0] else nan
    out["frequency_hz"] = freq
    if motion == "periodic" or motion.startswith("period-"):
        k = 1 if motion == "periodic" else int(motion.split("-")[1])
        out["period_s"] = k / freq if freq > 0 else nan
    elif motion == "non-periodic" and task.classify and o.lyapunov_for(model) is not None:
        motion, out["lyapunov_per_s"] = _by_exponent(params, task.speed_ms, tr.final_state, o, integ,
                                                     lyapunov_exponents)
    out["motion"] = motion
    return out


def _by_exponent(params, speed, x, o, integ, lyapunov_exponents) -> tuple[str, float]:
    """(motion, largest exponent [1/s]) of a non-periodic attractor through state x."""
    how = o.lyapunov_for(params.model)
    res = lyapunov_exponents(params, speed, np.asarray(x, float), o.lyapunov_time_s,
                             renormalisation_interval=o.window_s / 10, rtol=integ.rtol, atol=integ.atol,
                             method=how, pair=integ.method if how == "tangent" else "DOP853")
    if not res.status.ok:
        return "non-periodic", float("nan")
    lam = res.largest_per_s
    # positive beyond the scatter of its own running estimate: chaos; a torus has a neutral
    # largest exponent, whose finite-time estimate scatters around 0
    return ("chaotic" if lam > 0 and lam > float(res.spread_per_s[0]) else "quasi-periodic"), lam


@dataclass(frozen=True)
class ClassifyTask:
    """The Lyapunov exponent of one record's attractor (picklable)."""

    params: object
    speed_ms: float
    x: tuple
    options: object          # AttractorOptions


def classify(task: ClassifyTask) -> dict:
    """{'motion', 'lyapunov_per_s', 'cpu_s'} of the non-periodic attractor through ``task.x``
    (the record's final state), as a test with ``classify=True`` gives it."""
    from ..simulation.lyapunov import lyapunov_exponents

    cpu0 = time.thread_time()
    o = task.options
    motion, lam = _by_exponent(task.params, task.speed_ms, task.x, o, o.integrator_for(task.params.model),
                               lyapunov_exponents)
    return {"motion": motion, "lyapunov_per_s": lam, "cpu_s": time.thread_time() - cpu0}


__all__ = ["Verdict", "envelope_verdict", "trend_verdict", "run_speed", "SpeedTask", "classify", "ClassifyTask",
           "equilibrium", "PERSISTS", "DIES", "UNDECIDED", "COLLAPSE_DROP"]
