"""Brute-force bifurcation diagrams (attractor following) and the ramp method.

A *bifurcation diagram by simulation* integrates the wheelset at each speed of a grid, starting
from the final state of the previous speed, discards the transient until the amplitude has
converged, and records the steady max|y|, max|psi|, frequency and Poincaré points. Sweeping the
speed up from a small disturbance and down from a hunting state exposes the hysteresis of a
subcritical Hopf bifurcation: on the down-sweep the hunting cycle survives below the linear
critical speed, down to the fold of cycles (the *nonlinear critical speed*).

The *ramp method* (industry practice, e.g. EN 14363 style on-track tests) runs once with the
speed decreasing linearly in time from a hunting state and reports the speed at which hunting
dies out; it tends to the fold speed as the ramp rate goes to zero (docs/sweeps.md).

Definitions used throughout (see docs/sweeps.md)
------------------------------------------------
* amplitude of a window = max|y| over the window; *converged* when two successive windows
  differ by at most ``rtol`` relative, or when the amplitude is below the hunting threshold and
  has decreased over the last two windows (decay to the centred run);
* *hunting* = converged with amplitude > ``hunting_threshold_m`` (default 1e-4 m, ~1 % of the
  survey2012 flange clearance, ten times below the default disturbance);
* when the previous point of a chain is not hunting (its attractor is the centred run), the
  next speed starts from the disturbance again: x = 0 is invariant, and a perturbation that has
  decayed to 1e-12 m would need an unbounded time to grow again above the critical speed;
* Poincaré section: yd = 0 with y > 0 (the maxima of y); a converged cycle is *periodic* when
  its section points agree to ``poincare_rtol``, else ``period-k`` or ``non-periodic``.

References: the survey (2012), Sect. 4 and Fig 5; Seydel, *Practical Bifurcation and
Stability Analysis* (2010), Ch. 2 (brute-force continuation and hysteresis); Polach,
*Veh. Syst. Dyn.* 44 (2006) (ramp method and nonlinear critical speed).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ._aliases import renamed, with_new_keys
from .errors import ParameterError
from .execution.store import point_key
from .models.params import model_of
from .results import Provenance, Status, to_jsonable
from .units import ms_to_kmh

DIRECTIONS = ("up", "down", "both")


def _sweep_integrator():
    from .simulation import IntegratorOptions

    # rtol 1e-8: the amplitude is converged to 1e-3 between windows, so the integrator's error
    # (~1e-8 relative) is negligible; tighter costs steps for nothing
    return IntegratorOptions(rtol=1e-8, atol=1e-11)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepOptions:
    """How each point of a brute-force diagram is computed. Change with ``dataclasses.replace``.

    Attributes
    ----------
    window_s : float
        Length of one amplitude window [s] (default 1.0, about five hunting periods).
    rtol : float
        Relative change of the window amplitude below which a point is converged (1e-3).
    min_windows : int
        Windows integrated before convergence is tested (2: the first is always transient).
    max_time_s : float
        Time cap per point [s] (60). A point that reaches it is reported ``converged=False``.
    hunting_threshold_m : float
        Steady max|y| above which the motion counts as hunting [m] (1e-4).
    poincare_rtol : float
        Relative spread of the Poincaré points below which a cycle is period-1 (1e-3).
    n_poincare : int
        Poincaré points kept per point for the figure (24).
    integrator : IntegratorOptions or None
        Options of :func:`railhopf.simulate` (None: its defaults).
    switching : bool
        Locate the flange / damper switching surfaces exactly (True).
    lyapunov_time_s : float
        Averaging time [s] of the largest Lyapunov exponent computed at every converged point
        whose Poincaré points do not repeat (0, the default: not computed, such a point stays
        'non-periodic'). With it such a point is 'chaotic' when the exponent exceeds its own
        finite-time spread, 'quasi-periodic' otherwise, and the exponent is recorded.
    """

    window_s: float = 1.0
    rtol: float = 1e-3
    min_windows: int = 2
    max_time_s: float = 60.0
    hunting_threshold_m: float = 1e-4
    poincare_rtol: float = 1e-3
    n_poincare: int = 24
    integrator: object = None
    switching: bool = True
    lyapunov_time_s: float = 0.0

    def __post_init__(self):
        for name in ("window_s", "rtol", "max_time_s", "hunting_threshold_m", "poincare_rtol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"SweepOptions.{name}={v!r} must be a finite number > 0")
        lt = self.lyapunov_time_s
        if not (isinstance(lt, (int, float)) and math.isfinite(lt) and lt >= 0):
            raise ParameterError(f"SweepOptions.lyapunov_time_s={lt!r} must be a finite number >= 0 (0: off)")
        if not (isinstance(self.min_windows, int) and self.min_windows >= 2):
            raise ParameterError(f"SweepOptions.min_windows={self.min_windows!r} must be an integer >= 2")
        if not (isinstance(self.n_poincare, int) and self.n_poincare >= 0):
            raise ParameterError(f"SweepOptions.n_poincare={self.n_poincare!r} must be an integer >= 0")
        if self.max_time_s < self.min_windows * self.window_s:
            raise ParameterError(
                f"SweepOptions.max_time_s={self.max_time_s!r} is shorter than min_windows*window_s="
                f"{self.min_windows * self.window_s:g} s")

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "integrator"}
        integ = self.integrator
        d["integrator"] = (to_jsonable(dataclasses.asdict(integ)) if dataclasses.is_dataclass(integ) else None)
        return d


# ---------------------------------------------------------------------------------------------
# The one place that calls the integrator (railhopf.simulation). Everything else in sweeps works
# on the window summary returned here.
@dataclass
class _Window:
    x_final: np.ndarray
    max_abs_y: float
    y_max: float
    y_min: float
    max_abs_psi: float
    poincare_t: np.ndarray
    poincare_y: np.ndarray
    status: Status
    message: str
    n_steps: int
    n_rhs: int


def hunting_peaks(t, v, level: float) -> tuple[np.ndarray, np.ndarray]:
    """The Poincaré points (times, values) of the lateral channel from its located extrema
    ``t``, ``v``: the largest maximum of each excursion above ``level`` (the equilibrium's
    lateral value: 0 on straight track). An excursion ends at the first extremum at or below the
    level, so a dip that stays above it opens no new oscillation: on a vehicle the wheels' ~280 Hz
    bounce puts micrometre maxima on the hunting peaks, and counted one by one they gave a wrong
    frequency and a spurious period-k. An excursion cut by the window's ends keeps its largest
    maximum inside the window."""
    t, v = np.asarray(t, float), np.asarray(v, float)
    n = v.size
    keep, best = [], -1
    for i in range(n):
        if v[i] > level:
            # a maximum: above its successor (extrema alternate), or above its predecessor at the end
            is_max = v[i] > v[i + 1] if i + 1 < n else (n == 1 or v[i] > v[i - 1])
            if is_max and (best < 0 or v[i] > v[best]):
                best = i
        elif best >= 0:
            keep.append(best)
            best = -1
    if best >= 0:
        keep.append(best)
    k = np.asarray(keep, dtype=int)
    return t[k], v[k]


def _window(params, speed, x0, duration, options: SweepOptions, speed_rate: float = 0.0,
            level: float = 0.0) -> _Window:
    """Integrate one window from x0 at ``speed`` [m/s] (V(t) = speed + speed_rate t, t from 0)
    with the integrator's non-recording steady-state mode; the measures cover the whole window,
    the Poincaré points are :func:`hunting_peaks` about ``level``."""
    from .simulation import IntegratorOptions, steady_state

    integ = options.integrator if options.integrator is not None else _sweep_integrator()
    if not isinstance(integ, IntegratorOptions):
        raise ParameterError(f"SweepOptions.integrator={integ!r} must be a railhopf.simulation.IntegratorOptions")
    ss = steady_state(params, speed, np.asarray(x0, float), duration, tail_fraction=1.0, options=integ,
                      switching=options.switching, speed_rate=speed_rate, t0=0.0)
    pt, py = hunting_peaks(ss.lateral_extrema_t_s - ss.t0_s, ss.lateral_extrema_m, level)
    return _Window(
        x_final=np.asarray(ss.final_state, float),
        max_abs_y=float(ss.max_abs_lateral_m),
        y_max=float(ss.lateral_max_m),
        y_min=float(ss.lateral_min_m),
        max_abs_psi=float(ss.max_abs_yaw_rad),
        poincare_t=pt,
        poincare_y=py,
        status=ss.status,
        message=ss.message,
        n_steps=int(ss.stats.n_accepted),
        n_rhs=int(ss.stats.n_rhs),
    )


# ---------------------------------------------------------------------------------------------
def classify_motion(poincare_y, amplitude_m: float, rtol: float, max_period: int = 8) -> str:
    """'periodic', 'period-k' (k <= max_period) or 'non-periodic' from Poincaré values y_k [m].

    The section points of a period-k cycle repeat with period k: y_{j+k} = y_j to ``rtol``
    relative to the amplitude. Fewer than k+2 points cannot show period k and it is not claimed.
    """
    y = np.asarray(poincare_y, float)
    if y.size < 2:
        return "unknown"
    tol = rtol * max(amplitude_m, 1e-300)
    for k in range(1, max_period + 1):
        if y.size < k + 2:
            break
        if np.max(np.abs(y[k:] - y[:-k])) <= tol:
            return "periodic" if k == 1 else f"period-{k}"
    return "non-periodic"


@dataclass(frozen=True)
class PointTask:
    """One speed of one chain: everything a worker needs (picklable)."""

    params: object
    speed_ms: float
    x0: tuple
    start: str  # 'start' | 'previous' | 'disturbance'
    direction: str
    parameter: str | None
    value: float | None
    options: SweepOptions
    key: str


def _chaos_or_torus(task, x, o) -> tuple[str, float]:
    """'chaotic' or 'quasi-periodic' from the largest Lyapunov exponent at the point's final state."""
    from .simulation.lyapunov import lyapunov_exponents

    integ = o.integrator or _sweep_integrator()
    res = lyapunov_exponents(task.params, task.speed_ms, x, o.lyapunov_time_s,
                             renormalisation_interval=o.window_s / 5, rtol=integ.rtol, atol=integ.atol)
    if not res.status.ok:
        return "non-periodic", float("nan")
    lam = res.largest_per_s
    # positive beyond its own fluctuation over the last half of the averaging time: chaos; a
    # torus has a neutral largest exponent, whose finite-time estimate scatters around 0
    return ("chaotic" if lam > float(res.spread_per_s[0]) and lam > 0 else "quasi-periodic"), lam


def _equilibrium(params, speed: float) -> np.ndarray:
    """The model's equilibrium at ``speed``: 0 on straight track for a model with f(0) = 0, the
    quasi-static curving position in a curve (0 where Newton finds none)."""
    m = params.model
    ok, x = m.equilibrium_packed(float(speed), m.pack(params))
    return np.asarray(x, float) if ok else np.zeros(m.dim)


def run_point(task: PointTask) -> dict:
    """Integrate one speed until the amplitude has converged (or the cap); return its record.

    The amplitude is max |y - y_eq| of the lateral channel about its equilibrium value y_eq
    (0 on straight track; in a curve the wheelset's curving offset, which is no hunting). A start
    that is not the previous point's final state (``task.start`` 'start' or 'disturbance') is a
    displacement from the equilibrium: in a curve the run starts curving, not from the straight
    track's zero state.

    The record is a JSON-able dict (what the store writes): key, parameter, value, direction,
    speed_ms, max_abs_lateral_m, amplitude_y_m, equilibrium_y_m, max_abs_yaw_rad, frequency_hz,
    converged, hunting, motion, poincare_y_m, simulated_time_s, status (code), message, x_final,
    start, n_steps, n_rhs.
    """
    o = task.options
    x_eq = _equilibrium(task.params, task.speed_ms)
    y_eq = float(x_eq[task.params.model.lateral_index])
    x = np.asarray(task.x0, float) + (x_eq if task.start != "previous" else 0.0)
    amps: list[float] = []
    abs_y: list[float] = []
    psis: list[float] = []
    pts_t: list[np.ndarray] = []
    pts_y: list[np.ndarray] = []
    t = 0.0
    converged = False
    status, message = Status.SUCCESS, "success"
    n_steps = n_rhs = 0
    n_max = max(o.min_windows, int(math.ceil(o.max_time_s / o.window_s - 1e-9)))
    for k in range(n_max):
        w = _window(task.params, task.speed_ms, x, o.window_s, o, level=y_eq)
        n_steps += w.n_steps
        n_rhs += w.n_rhs
        if not (isinstance(w.status, Status) and w.status.ok) or not np.all(np.isfinite(w.x_final)):
            status = w.status if isinstance(w.status, Status) else Status.DIVERGED
            message = f"{w.message} (at t = {t:.3g}..{t + o.window_s:.3g} s of this point)"
            break
        pts_t.append(w.poincare_t + t)
        pts_y.append(w.poincare_y)
        t += o.window_s
        x = w.x_final
        amps.append(max(w.y_max - y_eq, y_eq - w.y_min))
        abs_y.append(w.max_abs_y)
        psis.append(w.max_abs_psi)
        if len(amps) >= o.min_windows:
            a1, a0 = amps[-1], amps[-2]
            steady = abs(a1 - a0) <= o.rtol * max(a1, a0)
            decaying = (len(amps) >= 3 and a1 < o.hunting_threshold_m and a1 < a0 * (1 - o.rtol)
                        and a0 < amps[-3] * (1 - o.rtol))
            if steady and len(amps) < o.min_windows + 2 and w.poincare_y.size >= 3 and (
                    classify_motion(w.poincare_y, a1, o.poincare_rtol) == "non-periodic"):
                # amplitude settled but the section points still drift: allow two more windows so
                # that a transient is not reported as quasi-periodic motion
                steady = False
            if steady or decaying or a1 == 0.0:
                converged = True
                break
    amp = amps[-1] if amps else float("nan")
    lyap = float("nan")
    if not converged and status.ok and o.lyapunov_time_s > 0 and amps and amp > o.hunting_threshold_m:
        # bounded motion whose window maxima never settle: a chaotic attractor is steady only in
        # the statistical sense, which its positive exponent shows
        kind, lyap = _chaos_or_torus(task, x, o)
        if kind == "chaotic":
            converged = True
            amp = max(amps[-2:])
            abs_y[-1] = max(abs_y[-2:])
    hunting = bool(converged and status.ok and amp > o.hunting_threshold_m)
    # the section points and the frequency come from the last window only: the window before it
    # can still hold the tail of a slow approach (its max|y| already equals the cycle's, since the
    # max of a window of growing peaks is its last peak) and would be misread as non-periodic
    py = pts_y[-1] if pts_y else np.empty(0)
    ptt = pts_t[-1] if pts_t else np.empty(0)
    if hunting:
        motion = classify_motion(py, amp, o.poincare_rtol)
        if np.isfinite(lyap):
            motion = "chaotic"
        elif motion == "non-periodic" and o.lyapunov_time_s > 0:
            motion, lyap = _chaos_or_torus(task, x, o)
    elif status.ok and converged:
        motion = "equilibrium"
    else:
        motion = "transient" if status.ok else "failed"
    freq = float((ptt.size - 1) / (ptt[-1] - ptt[0])) if ptt.size >= 3 and ptt[-1] > ptt[0] else float("nan")
    if status.ok and not converged:
        status = Status.NOT_CONVERGED
        message = (f"amplitude not converged after {t:g} s (last windows {amps[-2]:.4g} -> {amps[-1]:.4g} m, "
                   f"rtol {o.rtol:g})")
    return {
        "key": task.key,
        "parameter": task.parameter,
        "value": task.value,
        "direction": task.direction,
        "speed_ms": task.speed_ms,
        "speed_kmh": ms_to_kmh(task.speed_ms),
        "max_abs_lateral_m": abs_y[-1] if abs_y else float("nan"),
        "amplitude_y_m": amp,
        "equilibrium_y_m": y_eq,
        "max_abs_yaw_rad": psis[-1] if psis else float("nan"),
        "frequency_hz": freq,
        "converged": bool(converged),
        "hunting": hunting,
        "motion": motion,
        "lyapunov_per_s": lyap,
        "poincare_y_m": [float(v) for v in py[-o.n_poincare:]] if o.n_poincare else [],
        "simulated_time_s": t,
        "status": status.code,
        "message": message,
        "x_final": [float(v) for v in x],
        "start": task.start,
        "n_steps": n_steps,
        "n_rhs": n_rhs,
    }


@dataclass
class SweepChain:
    """One attractor-following chain: speeds in sweep order, each starting from the previous."""

    chain_id: str
    params: object
    direction: str
    speeds_ms: tuple
    start_state: tuple
    disturbance: tuple
    options: SweepOptions
    parameter: str | None = None
    value: float | None = None
    keys: list = field(default_factory=list)

    def __post_init__(self):
        self.keys = [point_key(self.parameter, self.value, self.direction, v) for v in self.speeds_ms]

    def task(self, index: int, previous: dict | None) -> PointTask:
        if previous is None:
            x0, start = self.start_state, "start"
        elif (previous.get("status") in ("success", "not_converged")
              and _f(previous.get("amplitude_y_m", with_new_keys(previous).get("max_abs_lateral_m")))
              > self.options.hunting_threshold_m):
            # follow the attractor: also from a point that hit the time cap, whose state is on its way to it
            x0, start = tuple(previous["x_final"]), "previous"
        else:
            x0, start = self.disturbance, "disturbance"
        return PointTask(self.params, float(self.speeds_ms[index]), tuple(float(v) for v in x0), start,
                         self.direction, self.parameter, self.value, self.options, self.keys[index])


def _state(model, x, name, default_y):
    """A start state: None gives the lateral channel at ``default_y``, a number the lateral channel
    at that value (every other state 0), a sequence a full state."""
    if x is None:
        return tuple(model.lateral_state(default_y))
    if np.ndim(x) == 0:
        return tuple(model.lateral_state(model.check_state([x] * model.dim, name)[0]))
    return tuple(float(v) for v in model.check_state(x, name))


def check_speeds(speeds, model=None) -> np.ndarray:
    s = np.atleast_1d(np.asarray(speeds, dtype=float))
    if s.size == 0:
        raise ParameterError("speeds is empty; give at least one speed > 0 m/s")
    from .models import get_model

    m = model if model is not None else get_model("survey-wheelset")
    for v in s:
        m.check_speed(v, "speeds")
    return np.unique(s)


def default_hunting_state(params) -> float:
    """Initial lateral displacement [m] of the down-sweep: 1.5 times the flange clearance (in
    flange contact; the nearest grazing surface of the lateral channel), or 10 mm without one."""
    level = params.model.grazing_level(params)
    return 1.5 * level if np.isfinite(level) and level > 0 else 1e-2


def make_chains(params, speeds, direction="both", *, disturbance=1e-3, hunting_state=None,
                options: SweepOptions = SweepOptions(), parameter=None, value=None) -> list[SweepChain]:
    """The independent chains of one diagram: 'up' ascending from ``disturbance``, 'down'
    descending from ``hunting_state`` (default y = :func:`default_hunting_state`). Both are
    displacements from the model's equilibrium at the speed (x = 0 on straight track for a model
    with f(0) = 0; the curving position in a curve)."""
    if direction not in DIRECTIONS:
        raise ParameterError(f"direction={direction!r}; allowed: 'up', 'down' or 'both'")
    if not isinstance(options, SweepOptions):
        raise ParameterError(f"options={options!r} must be a SweepOptions")
    model = model_of(params)
    speeds = check_speeds(speeds, model)
    dist = _state(model, disturbance, "disturbance", 1e-3)
    if not any(dist):
        raise ParameterError("disturbance is zero: the centred run x = 0 never leaves itself; give e.g. 1e-3 (m)")
    hunt = _state(model, hunting_state, "hunting_state", default_hunting_state(params))
    tag = "" if parameter is None else f"{parameter}={value!r}:"
    chains = []
    if direction in ("up", "both"):
        chains.append(SweepChain(tag + "up", params, "up", tuple(speeds), dist, dist, options, parameter, value))
    if direction in ("down", "both"):
        chains.append(SweepChain(tag + "down", params, "down", tuple(speeds[::-1]), hunt, dist, options, parameter, value))
    return chains


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class BifurcationPoint:
    """One point of a brute-force diagram (SI; km/h in ``speed_kmh``)."""

    speed_ms: float
    direction: str
    max_abs_lateral_m: float
    max_abs_yaw_rad: float
    frequency_hz: float
    converged: bool
    hunting: bool
    motion: str
    poincare_y_m: tuple
    simulated_time_s: float
    status: Status
    message: str
    start: str
    x_final: tuple
    lyapunov_per_s: float = float("nan")   # largest exponent where computed (SweepOptions.lyapunov_time_s)
    amplitude_y_m: float = float("nan")    # max |y - equilibrium_y_m|: max_abs_lateral_m on straight track
    equilibrium_y_m: float = 0.0           # the lateral channel at the equilibrium (curving offset)

    max_abs_y_m = renamed("max_abs_lateral_m")
    max_abs_psi_rad = renamed("max_abs_yaw_rad")

    @property
    def speed_kmh(self) -> float:
        return ms_to_kmh(self.speed_ms)

    @classmethod
    def from_record(cls, r: dict) -> "BifurcationPoint":
        """The point of a store record (also one written before the generic key names)."""
        r = with_new_keys(r)
        status = Status.from_code(r["status"])
        return cls(float(r["speed_ms"]), r["direction"], _f(r["max_abs_lateral_m"]), _f(r["max_abs_yaw_rad"]),
                   _f(r["frequency_hz"]), bool(r["converged"]), bool(r["hunting"]), r["motion"],
                   tuple(r.get("poincare_y_m") or ()), float(r["simulated_time_s"]), status, r.get("message", ""),
                   r.get("start", ""), tuple(r.get("x_final") or ()), _f(r.get("lyapunov_per_s")),
                   _f(r.get("amplitude_y_m", r["max_abs_lateral_m"])), _f(r.get("equilibrium_y_m", 0.0)))

    def row(self) -> dict:
        return {
            "speed_kmh": self.speed_kmh, "speed_ms": self.speed_ms, "direction": self.direction,
            "max_abs_lateral_m": self.max_abs_lateral_m, "amplitude_y_m": self.amplitude_y_m,
            "equilibrium_y_m": self.equilibrium_y_m, "max_abs_yaw_rad": self.max_abs_yaw_rad,
            "frequency_hz": self.frequency_hz, "converged": self.converged, "hunting": self.hunting,
            "motion": self.motion, "lyapunov_per_s": self.lyapunov_per_s,
            "simulated_time_s": self.simulated_time_s, "status": self.status.code,
        }


def _f(v) -> float:
    return float("nan") if v is None else float(v)


@dataclass(frozen=True)
class BifurcationDiagram:
    """Result of :func:`bifurcation_diagram`.

    ``points`` are ordered up-sweep (ascending speed) then down-sweep (descending). Summary:
    ``linear_critical_speed_ms`` (eigenvalues), ``hunting_onset_ms`` (lowest up-sweep speed
    that hunts), ``nonlinear_critical_speed_ms`` (lowest speed down to which hunting survives
    continuously on the down-sweep; resolution = the step to the next lower speed,
    ``nonlinear_critical_interval_ms``), ``subcritical`` (hunting survives below the linear
    critical speed: True; not: False; no down-sweep: None) and ``hysteresis`` (some speed has
    up = centred and down = hunting). ``status`` is NOT_CONVERGED when some point hit its time
    cap (listed in ``message``), DIVERGED / ... when a point failed.
    """

    points: tuple
    direction: str
    linear_critical_speed_ms: float
    hunting_onset_ms: float
    hunting_onset_interval_ms: tuple
    nonlinear_critical_speed_ms: float
    nonlinear_critical_interval_ms: tuple
    subcritical: object
    hysteresis: object
    status: Status
    message: str
    options: SweepOptions
    provenance: Provenance
    parameter: str | None = None
    value: float | None = None
    stats: dict = field(default_factory=dict)

    # -- conveniences ---------------------------------------------------------------------
    @property
    def linear_critical_speed_kmh(self) -> float:
        return ms_to_kmh(self.linear_critical_speed_ms)

    @property
    def hunting_onset_kmh(self) -> float:
        return ms_to_kmh(self.hunting_onset_ms)

    @property
    def nonlinear_critical_speed_kmh(self) -> float:
        return ms_to_kmh(self.nonlinear_critical_speed_ms)

    @property
    def grazing_level_m(self) -> float:
        """The offset of the model's nearest grazing surface of the lateral channel [m] (the flange
        clearance delta of the survey wheelset); nan without one."""
        # None where the model has no flange (its grazing level is not a number); a diagram
        # written before the generic names has it as flange_clearance_m
        o = self.provenance.options
        v = o["grazing_level_m"] if "grazing_level_m" in o else o.get("flange_clearance_m")
        return float("nan") if v is None else float(v)

    delta_m = renamed("grazing_level_m")

    def branch(self, direction: str) -> tuple:
        """Points of one sweep ('up' or 'down'), in ascending speed."""
        pts = [p for p in self.points if p.direction == direction]
        return tuple(sorted(pts, key=lambda p: p.speed_ms))

    def point(self, speed: float, direction: str = "down") -> BifurcationPoint:
        """The point of ``direction`` nearest to ``speed`` [m/s]."""
        pts = self.branch(direction)
        if not pts:
            raise ParameterError(f"direction={direction!r}: this diagram has no {direction}-sweep")
        return min(pts, key=lambda p: abs(p.speed_ms - speed))

    def amplitude_at(self, speed: float, direction: str = "down") -> float:
        """Steady amplitude max |y - y_eq| [m] (max|y| on straight track) at the grid speed nearest
        to ``speed`` [m/s] (nan if not converged)."""
        p = self.point(speed, direction)
        return p.amplitude_y_m if p.converged and p.status.ok else float("nan")

    @property
    def not_converged(self) -> tuple:
        return tuple(p for p in self.points if not p.converged)

    def rows(self) -> list[dict]:
        extra = {} if self.parameter is None else {"parameter": self.parameter, "value": self.value}
        return [{**extra, **p.row()} for p in self.points]

    def summary(self) -> dict:
        kmh = lambda v: ms_to_kmh(v) if v is not None and np.isfinite(v) else None  # noqa: E731
        return {
            "linear_critical_speed_kmh": kmh(self.linear_critical_speed_ms),
            "hunting_onset_kmh": kmh(self.hunting_onset_ms),
            "hunting_onset_interval_kmh": [kmh(v) for v in self.hunting_onset_interval_ms],
            "nonlinear_critical_speed_kmh": kmh(self.nonlinear_critical_speed_ms),
            "nonlinear_critical_interval_kmh": [kmh(v) for v in self.nonlinear_critical_interval_ms],
            "nonlinear_critical_resolution_kmh": _width_kmh(self.nonlinear_critical_interval_ms),
            "subcritical": self.subcritical,
            "hysteresis": self.hysteresis,
            "n_points": len(self.points),
            "n_not_converged": len(self.not_converged),
            "not_converged_kmh": [p.speed_kmh for p in self.not_converged],
        }

    def to_dict(self) -> dict:
        d = {"status": self.status, "message": self.message, "direction": self.direction}
        if self.parameter is not None:
            d.update(parameter=self.parameter, value=self.value)
        d.update(self.summary())
        d["grazing_level_m"] = self.grazing_level_m
        d["hunting_threshold_m"] = self.options.hunting_threshold_m
        d["points"] = [{**p.row(), "poincare_y_m": list(p.poincare_y_m)} for p in self.points]
        d["stats"] = self.stats
        d["provenance"] = self.provenance
        return to_jsonable(d)

    def to_csv(self, path):
        from .io import write_csv

        return write_csv(path, self.rows())

    def plot(self, path=None, ax=None, unit="kmh"):
        """The diagram over speed in ``unit`` ('kmh' or 'ms')."""
        from .plotting import bifurcation_diagram_plot

        return bifurcation_diagram_plot(self, path=path, ax=ax, unit=unit)


def _width_kmh(interval):
    a, b = interval
    if a is None or b is None or not (np.isfinite(a) and np.isfinite(b)):
        return None
    return ms_to_kmh(abs(b - a))


def _subcritical(down, vnl, vnl_iv, vc, notes):
    """True: hunting survives below the linear critical speed (bistability, so the Hopf is
    subcritical); False: the down-sweep amplitude goes to zero continuously at the onset (A^2
    extrapolated linearly through the two lowest hunting speeds vanishes within the last speed
    step, as for a supercritical Hopf, A^2 ~ V - Vc); None: not decidable at this resolution."""
    if not down or not (np.isfinite(vnl) and np.isfinite(vc)):
        return None
    if vnl < vc * (1 - 1e-9):
        return True
    hunting = sorted((p for p in down if p.hunting), key=lambda p: p.speed_ms)
    lower = vnl_iv[0]
    if len(hunting) >= 2 and np.isfinite(lower) and hunting[0].speed_ms == vnl:
        v1, a1 = hunting[0].speed_ms, hunting[0].amplitude_y_m
        v2, a2 = hunting[1].speed_ms, hunting[1].amplitude_y_m
        if a2 > a1:
            v0 = v1 - a1 ** 2 * (v2 - v1) / (a2 ** 2 - a1 ** 2)
            if v0 >= lower:
                return False
    notes.append(f"sub/supercritical not decidable: the lowest hunting speed {ms_to_kmh(vnl):.6g} km/h is not below "
                 f"the linear critical speed {ms_to_kmh(vc):.8g} km/h; refine the speed step near it")
    return None


def diagram_from_records(params, direction, records_by_dir: dict, options: SweepOptions, *,
                         linear_vc_ms: float | None = None, parameter=None, value=None,
                         stats=None, extra_provenance=None) -> BifurcationDiagram:
    """Assemble a :class:`BifurcationDiagram` from the chain records (sweep order)."""
    nan = float("nan")
    up = [BifurcationPoint.from_record(r) for r in records_by_dir.get("up", [])]
    down = [BifurcationPoint.from_record(r) for r in records_by_dir.get("down", [])]
    if linear_vc_ms is None:
        from .linear import critical_speed

        res = critical_speed(params)
        linear_vc_ms = res.critical_speed_ms if res.status.ok else nan
    # up-sweep: first speed that hunts (ascending order)
    onset, onset_iv = nan, (nan, nan)
    for i, p in enumerate(up):
        if p.hunting:
            onset = p.speed_ms
            onset_iv = (up[i - 1].speed_ms if i > 0 else nan, p.speed_ms)
            break
    # down-sweep: hunting from the top, continuously, down to the last hunting speed
    vnl, vnl_iv = nan, (nan, nan)
    notes = []
    if down:
        if not down[0].hunting:
            note = f"no hunting at the top speed {down[0].speed_kmh:.5g} km/h of the down-sweep"
            if np.isfinite(linear_vc_ms) and down[0].speed_ms < linear_vc_ms:
                note += (f": it is below the linear critical speed {ms_to_kmh(linear_vc_ms):.5g} km/h, where the "
                         "equilibrium is stable; start the down-sweep above it")
            notes.append(note)
        else:
            j = 0
            while j + 1 < len(down) and down[j + 1].hunting:
                j += 1
            vnl = down[j].speed_ms
            lower = down[j + 1].speed_ms if j + 1 < len(down) else nan
            vnl_iv = (lower, vnl)
            if j + 1 == len(down):
                notes.append("hunting survives down to the lowest speed: the nonlinear critical speed is below the range")
    subcritical = _subcritical(down, vnl, vnl_iv, linear_vc_ms, notes)
    hysteresis = None
    if up and down:
        upd = {round(p.speed_ms, 12): p for p in up}
        hysteresis = any(
            p.hunting and (q := upd.get(round(p.speed_ms, 12))) is not None and q.converged and not q.hunting
            for p in down
        )
    failed = [p for p in up + down if not p.status.ok and p.status is not Status.NOT_CONVERGED]
    unconv = [p for p in up + down if p.status is Status.NOT_CONVERGED]
    if failed:
        status = failed[0].status
        notes.insert(0, f"{len(failed)} point(s) failed, first at {failed[0].speed_kmh:.5g} km/h "
                        f"({failed[0].direction}): {failed[0].message}")
    elif unconv:
        status = Status.NOT_CONVERGED
        notes.insert(0, f"{len(unconv)} point(s) did not converge within the time cap "
                        f"({options.max_time_s:g} s): " + ", ".join(f"{p.speed_kmh:.5g} km/h {p.direction}" for p in unconv[:8])
                     + (" ..." if len(unconv) > 8 else ""))
    else:
        status = Status.SUCCESS
    message = "; ".join(notes) if notes else "success"
    prov = Provenance.of(params, options=None, sweep=options.to_dict(),
                         grazing_level_m=params.model.grazing_level(params), **(extra_provenance or {}))
    return BifurcationDiagram(tuple(up + down), direction, float(linear_vc_ms), onset, onset_iv, vnl, vnl_iv,
                              subcritical, hysteresis, status, message, options, prov, parameter, value,
                              stats or {})


def bifurcation_diagram(
    params,
    speeds,
    direction: str = "both",
    *,
    disturbance=1e-3,
    hunting_state=None,
    options: SweepOptions = SweepOptions(),
    scheduler=None,
    workers: int | None = None,
    store=None,
    progress=None,
) -> BifurcationDiagram:
    """Brute-force bifurcation diagram: steady amplitude vs speed by attractor following.

    Parameters
    ----------
    params : parameter set of a model
    speeds : array of float
        Speeds [m/s] (> 0; sorted and de-duplicated). The up-sweep visits them ascending, the
        down-sweep descending.
    direction : 'up', 'down' or 'both'
        'both' runs the up and the down chain (in parallel, on two workers when available).
    disturbance : float or 4-vector
        Start of the up-sweep, and restart of any speed that follows a centred point: y0 [m]
        (float: the lateral channel, every other state 0) or a full state. Default 1e-3 m.
    hunting_state : float or 4-vector or None
        Start of the down-sweep at the highest speed (default: the lateral channel at 1.5 times
        the flange clearance, in flange contact).
    options : SweepOptions
        Windows, tolerances, time cap, hunting threshold, integrator options.
    scheduler : None, 'threads', 'processes', 'serial', 'tcp://host:port', a distributed.Client or a runner
        Where the chains run (default: a local thread pool over all cores — the integrator
        kernel releases the GIL — when there are >= 2 chains and cores).
    workers : int or None
        Size of the local pool (default: cores, at most the number of chains).
    store : ResultStore or None
        Write each finished point at once and skip points already stored (resume).
    progress : callable(done, total) or None

    Returns
    -------
    BifurcationDiagram
        Points, summary (linear / onset / nonlinear critical speeds, subcritical, hysteresis),
        status (NOT_CONVERGED lists the points that hit their time cap).

    Raises
    ------
    ParameterError
        Bad speeds, direction, disturbance or options.

    Limitations
    -----------
    A brute-force diagram only sees attractors: the unstable cycle of a subcritical Hopf
    bifurcation is invisible (use the continuation module), and the fold is only bracketed to
    the speed step. Near the fold and near the critical speed transients are slow; points that
    hit ``max_time_s`` are reported, not hidden.

    Example
    -------
    >>> import numpy as np, railhopf as rh
    >>> from railhopf.sweep import bifurcation_diagram
    >>> d = bifurcation_diagram(rh.load_preset("survey2012"), np.arange(100, 262, 2) / 3.6)
    >>> round(d.nonlinear_critical_speed_kmh), round(d.linear_critical_speed_kmh), d.subcritical
    (158, 160, True)
    """
    from .execution.runners import Timer, managed_runner, run_chains

    chains = make_chains(params, speeds, direction, disturbance=disturbance, hunting_state=hunting_state,
                         options=options)
    timer = Timer()
    with managed_runner(scheduler, workers, n_tasks=len(chains)) as runner:
        recs = run_chains(chains, run_point, runner, store=store, progress=progress)
    by_dir = {c.direction: recs[c.chain_id] for c in chains}
    stats = {"wall_time_s": timer.elapsed_s, **runner.describe(),
             "simulated_time_s": float(sum(r["simulated_time_s"] for rs in recs.values() for r in rs))}
    return diagram_from_records(params, direction, by_dir, options, stats=stats)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RampResult:
    """Result of :func:`ramp`: the speed at which hunting dies out for one ramp rate.

    ``peak_speeds_ms`` / ``peak_y_m`` are the Poincaré points (maxima of y, measured from the
    equilibrium's y at their speed: the curving offset in a curve, 0 on straight track) of the
    ramp run and the speed at which each was reached; ``start_amplitude_m`` is the settled
    amplitude max |y - y_eq| at the start speed; ``extinction_speed_ms`` is where the peaks fall below
    ``threshold_m`` (linear interpolation between the two peaks around it). Status NOT_FOUND
    if the run does not hunt at the start speed or hunting persists to ``speed_to``.
    """

    speed_from_ms: float
    speed_to_ms: float
    rate_ms2: float
    threshold_m: float
    extinction_speed_ms: float
    start_amplitude_m: float
    peak_speeds_ms: np.ndarray
    peak_y_m: np.ndarray
    status: Status
    message: str
    provenance: Provenance
    stats: dict = field(default_factory=dict)

    @property
    def extinction_speed_kmh(self) -> float:
        return ms_to_kmh(self.extinction_speed_ms)

    @property
    def rate_kmh_per_s(self) -> float:
        return ms_to_kmh(self.rate_ms2)

    def to_dict(self) -> dict:
        return to_jsonable({
            "status": self.status, "message": self.message,
            "speed_from_kmh": ms_to_kmh(self.speed_from_ms), "speed_to_kmh": ms_to_kmh(self.speed_to_ms),
            "rate_kmh_per_s": self.rate_kmh_per_s, "rate_ms2": self.rate_ms2,
            "threshold_m": self.threshold_m,
            "extinction_speed_kmh": ms_to_kmh(self.extinction_speed_ms),
            "extinction_speed_ms": self.extinction_speed_ms,
            "start_amplitude_m": self.start_amplitude_m,
            "n_peaks": int(self.peak_y_m.size),
            "stats": self.stats, "provenance": self.provenance,
        })

    def plot(self, path=None, ax=None, unit="kmh"):
        """The peaks over speed in ``unit`` ('kmh' or 'ms')."""
        from .plotting import ramp_plot

        return ramp_plot(self, path=path, ax=ax, unit=unit)


#: simulated time a ramp may take [s] (~30 min of wall time): a smaller rate is refused up front
_MAX_RAMP_DURATION_S = 1e6


def ramp(
    params,
    speed_from: float,
    speed_to: float,
    rate: float,
    *,
    hunting_state=None,
    threshold_m: float = 1e-3,
    options: SweepOptions = SweepOptions(),
) -> RampResult:
    """Ramp method: V decreases linearly in time from a hunting state; where does hunting die?

    The run first settles on the attractor at ``speed_from`` (as one point of a down-sweep),
    then integrates with V(t) = speed_from - rate t down to ``speed_to``.

    Parameters
    ----------
    speed_from, speed_to : float
        Start and end speed [m/s], speed_from > speed_to (> 0).
    rate : float
        Deceleration [m/s^2] (> 0). 1 km/h per s = 0.2778 m/s^2.
    hunting_state : float or 4-vector or None
        Start of the settling run (default: the lateral channel at 1.5 times the flange clearance).
    threshold_m : float
        Peak max y below which hunting counts as extinct [m] (default 1e-3 m: a tenth of the
        survey2012 cycle at the fold; the extinction speed depends on it only through the short
        decay after the collapse, see docs/sweeps.md).
    options : SweepOptions
        Window length and integrator options (the settle uses its convergence rules).

    Returns
    -------
    RampResult (``extinction_speed_ms``; tends to the fold of cycles as rate -> 0).
    """
    model = model_of(params)
    v0 = model.check_speed(speed_from, "speed_from")
    v1 = model.check_speed(speed_to, "speed_to")
    if not v1 < v0:
        raise ParameterError(f"speed_to={v1:g} m/s must be below speed_from={v0:g} m/s (the ramp decelerates)")
    if not (np.isfinite(rate) and rate > 0):
        raise ParameterError(f"rate={rate!r} must be a deceleration > 0 m/s^2")
    if not (np.isfinite(threshold_m) and threshold_m > 0):
        raise ParameterError(f"threshold_m={threshold_m!r} must be > 0 m")
    if (v0 - v1) / rate > _MAX_RAMP_DURATION_S:
        raise ParameterError(f"the ramp {v0:g} -> {v1:g} m/s at rate={rate:g} m/s^2 lasts {(v0 - v1) / rate:.3g} s "
                             f"of simulated time (at most {_MAX_RAMP_DURATION_S:.0e} s); give a larger rate")
    from .execution.runners import Timer

    timer = Timer()
    x0 = _state(model, hunting_state, "hunting_state", default_hunting_state(params))
    settle = run_point(PointTask(params, v0, x0, "start", "down", None, None, options, point_key(None, None, "down", v0)))
    prov = Provenance.of(params, sweep=options.to_dict(), speed_from_ms=v0, speed_to_ms=v1, rate_ms2=float(rate),
                         threshold_m=threshold_m)
    nan = float("nan")
    empty = np.empty(0)
    if not settle["hunting"] or settle["amplitude_y_m"] <= threshold_m:
        stats = {"wall_time_s": timer.elapsed_s, "start_hunting": False}
        if settle["status"] != "success":
            why = settle["message"]
        else:
            why = (f"no hunting at speed_from = {ms_to_kmh(v0):.5g} km/h (steady amplitude max|y - y_eq| = "
                   f"{settle['amplitude_y_m']:.3g} m)")
            from .linear import critical_speed

            # the usual cause: a start below Vc, where only a subcritical cycle (if any) hunts
            lin = critical_speed(params)
            if lin.status.ok and v0 < lin.critical_speed_ms:
                stats["linear_critical_speed_ms"] = lin.critical_speed_ms
                why += (f"; speed_from is below the linear critical speed {lin.critical_speed_kmh:.5g} km/h: "
                        "start the ramp above it, where the vehicle hunts")
        return RampResult(v0, v1, float(rate), threshold_m, nan, settle["amplitude_y_m"], empty, empty,
                          Status.NOT_FOUND, why, prov, stats)
    x = np.asarray(settle["x_final"], float)
    duration = (v0 - v1) / rate
    t = 0.0
    ps, py = [], []
    status, message = Status.NOT_FOUND, f"hunting persists down to speed_to = {ms_to_kmh(v1):.5g} km/h"
    ext = nan
    n_steps = 0
    while t < duration - 1e-12:
        h = min(options.window_s, duration - t)
        lat = model.lateral_index
        w = _window(params, v0 - rate * t, x, h, options, speed_rate=-rate,
                    level=_equilibrium(params, v0 - rate * (t + 0.5 * h))[lat])
        n_steps += w.n_steps
        if not w.status.ok:
            status, message = w.status, f"{w.message} (at V = {ms_to_kmh(v0 - rate * t):.5g} km/h)"
            break
        sp_w = v0 - rate * (t + w.poincare_t)
        ps.append(sp_w)
        # peaks above the equilibrium at their speed: in a curve the offset is no hunting
        py.append(w.poincare_y - np.array([_equilibrium(params, v)[lat] for v in sp_w]))
        x = w.x_final
        t += h
        allp = np.concatenate(py)
        below = np.nonzero(allp < threshold_m)[0]
        if below.size:
            k = int(below[0])
            sp = np.concatenate(ps)
            if k == 0:
                ext = float(sp[0])
            else:
                # linear interpolation in the peak amplitude between the last peak above and the first below
                a_hi, a_lo = allp[k - 1], allp[k]
                s = (a_hi - threshold_m) / (a_hi - a_lo)
                ext = float(sp[k - 1] + s * (sp[k] - sp[k - 1]))
            status, message = Status.SUCCESS, "success"
            break
    sp = np.concatenate(ps) if ps else empty
    yp = np.concatenate(py) if py else empty
    return RampResult(v0, v1, float(rate), threshold_m, ext, settle["amplitude_y_m"], sp, yp, status, message, prov,
                      {"wall_time_s": timer.elapsed_s, "settle_time_s": settle["simulated_time_s"],
                       "ramp_time_s": t, "n_steps": n_steps})


def extrapolate_extinction(rates, extinction_speeds) -> float:
    """Limit of the ramp extinction speed as the rate goes to zero [m/s] (Aitken's delta^2).

    ``rates`` must be three decelerations in geometric progression (e.g. 1, 0.5, 0.25 km/h/s,
    any unit) and ``extinction_speeds`` the corresponding :attr:`RampResult.extinction_speed_ms`.
    The lag behind the fold behaves like c * rate^alpha (slow passage through a saddle-node of
    cycles: alpha = 2/3 in the limit, plus the decay to the threshold), so the differences of
    successive values form a geometric sequence and Aitken's formula removes the lag. Returns nan
    if the values are not monotone (no geometric convergence to extrapolate).
    """
    r = np.asarray(rates, float)
    v = np.asarray(extinction_speeds, float)
    if r.size != 3 or v.size != 3:
        raise ParameterError("extrapolate_extinction needs exactly three rates and three extinction speeds")
    q = r[1] / r[0]
    if not (0 < q < 1 and np.isclose(r[2] / r[1], q, rtol=1e-6)):
        raise ParameterError(f"rates={r.tolist()} must decrease in geometric progression (e.g. 1, 0.5, 0.25)")
    d1, d2 = v[1] - v[0], v[2] - v[1]
    if not (np.all(np.isfinite(v)) and d1 * d2 > 0 and abs(d2) < abs(d1)):
        return float("nan")
    return float(v[2] + d2 * d2 / (d1 - d2))


__all__ = [
    "DIRECTIONS", "SweepOptions", "classify_motion", "PointTask", "run_point", "SweepChain", "check_speeds",
    "default_hunting_state", "make_chains", "BifurcationPoint", "BifurcationDiagram", "diagram_from_records",
    "bifurcation_diagram", "RampResult", "ramp", "extrapolate_extinction",
]
