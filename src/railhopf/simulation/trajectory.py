"""Result objects of a simulation: ``Trajectory`` (a stored run), ``SteadyState`` (the measures
of a run without its time history), ``Crossing`` and ``IntegratorStats``."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._aliases import renamed
from ..results import Provenance, Status, to_jsonable
from ..units import ms_to_kmh
from . import measures as M

_SUFFIX = {"m": "m", "m/s": "ms", "rad": "rad", "rad/s": "rads", "-": "", "1/s": "per_s", "m/s^2": "ms2",
           "rad/s^2": "rads2"}


def state_keys(model) -> list[str]:
    """Output keys of the states with a unit suffix (``y_m``, ``yd_ms``, ``psi_rad``, ...)."""
    keys = []
    for st in model.states:
        suffix = _SUFFIX.get(st.unit, st.unit.replace("/", "_per_").replace(" ", "").replace("^", ""))
        keys.append(f"{st.name}_{suffix}" if suffix else st.name)
    return keys


def divergence_message(model, x, provenance=None) -> str:
    """Which state left its allowed region: the one farthest beyond (or closest to) its model limit
    (a run with its own ``divergence_limits`` may name none)."""
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)):
        bad = [model.states[i].name for i in np.nonzero(~np.isfinite(x))[0]]
        return f"{Status.DIVERGED.value} ({', '.join(bad[:3])} not finite)"
    limits = np.array([s.limit for s in model.states], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(limits), np.abs(x) / limits, 0.0)
    i = int(np.argmax(ratio))
    if ratio[i] < 0.5:
        return Status.DIVERGED.value
    st = model.states[i]
    msg = f"{Status.DIVERGED.value}: {st.name} = {x[i]:.6g} {st.unit} at its limit +-{limits[i]:g} {st.unit}"
    if "derailment" in st.description:
        msg += " (derailment: |y| beyond the wheel-rail contact table)"
    return msg


@dataclass(frozen=True)
class Crossing:
    """A crossing of a switching surface: time [s], surface name, direction (+1 if the switching
    function increases: y upwards through +-delta, psid from negative to positive)."""

    t_s: float
    surface: str
    direction: int

    def to_dict(self) -> dict:
        return {"t_s": self.t_s, "surface": self.surface, "direction": self.direction}


@dataclass(frozen=True)
class IntegratorStats:
    """Work done by the integrator: accepted and rejected steps, right-hand-side evaluations
    (including the three extra stages of each dense output) and surface crossings."""

    n_accepted: int
    n_rejected: int
    n_rhs: int
    n_switch: int

    def __add__(self, other: "IntegratorStats") -> "IntegratorStats":
        return IntegratorStats(self.n_accepted + other.n_accepted, self.n_rejected + other.n_rejected,
                               self.n_rhs + other.n_rhs, self.n_switch + other.n_switch)

    def to_dict(self) -> dict:
        return {"n_accepted": self.n_accepted, "n_rejected": self.n_rejected, "n_rhs": self.n_rhs,
                "n_switch": self.n_switch}


@dataclass(frozen=True)
class Trajectory:
    """A simulated run of a model; ``states[:, i]`` is the model's state i (``state_names``).

    ``t_s``/``states`` are the stored samples (uniform ``save_dt`` grid from the dense output, or
    every step end); the extrema of the lateral channel (``lateral_extrema_t_s``/``_m``: the model's
    ``lateral`` state, e.g. y of the leading wheelset) and of the yaw channel (``yaw_extrema_t_s``/
    ``_rad``: its ``yaw`` state, empty when it has none), and the Poincare points, were located by
    the integrator on its dense output. ``status`` says whether the run reached its end (``t_end_s`` is where it
    stopped; ``stop_reason`` is ``end_time``, ``v_stop``, ``diverged``, ``max_steps`` or
    ``step_too_small``). The speed at time t is ``speed_ms + speed_rate * (t - t0_s)``.
    """

    t_s: np.ndarray
    states: np.ndarray
    crossings: tuple
    stats: IntegratorStats
    status: Status
    stop_reason: str
    t0_s: float
    t_end_s: float
    duration_s: float
    x0: np.ndarray
    final_state: np.ndarray
    speed_ms: float
    speed_rate: float
    poincare_t_s: np.ndarray
    poincare_states: np.ndarray
    lateral_extrema_t_s: np.ndarray
    lateral_extrema_m: np.ndarray
    yaw_extrema_t_s: np.ndarray
    yaw_extrema_rad: np.ndarray
    provenance: Provenance = field(repr=False, default=None)
    model: object = field(repr=False, default=None)

    extrema_y_t_s = renamed("lateral_extrema_t_s")
    extrema_y_m = renamed("lateral_extrema_m")
    extrema_psi_t_s = renamed("yaw_extrema_t_s")
    extrema_psi_rad = renamed("yaw_extrema_rad")

    # --- convenience views ---
    @property
    def message(self) -> str:
        if self.status is Status.DIVERGED:
            return divergence_message(self.model, self.final_state, self.provenance)
        return self.status.value

    @property
    def state_names(self) -> tuple:
        return self.model.state_names

    def state(self, name: str) -> np.ndarray:
        """Samples of the state called ``name``."""
        return self.states[:, self.model.state_index(name)]

    @property
    def y_m(self) -> np.ndarray:
        """The lateral channel [m] (the model's ``lateral`` state)."""
        return self.states[:, self.model.lateral_index]

    @property
    def yd_ms(self) -> np.ndarray:
        """Its velocity [m/s] (the model's ``phase`` state)."""
        return self.states[:, self.model.phase_index]

    @property
    def psi_rad(self) -> np.ndarray:
        """The yaw channel [rad] (NaN when the model has none)."""
        iy = self.model.yaw_index
        return self.states[:, iy] if iy >= 0 else np.full(self.t_s.shape, np.nan)

    @property
    def speed_kmh(self) -> float:
        return float(ms_to_kmh(self.speed_ms))

    def speed_at(self, t) -> np.ndarray:
        """Speed [m/s] at time(s) t (constant unless a ramp ``speed_rate`` was given)."""
        return self.speed_ms + self.speed_rate * (np.asarray(t, float) - self.t0_s)

    @property
    def n_steps(self) -> int:
        return self.stats.n_accepted

    @property
    def n_switches(self) -> int:
        return self.stats.n_switch

    # --- measures (railhopf.simulation.measures) ---
    def max_abs_y(self, tail_fraction: float = 0.25) -> float:
        """max |y| [m] over the last ``tail_fraction`` of the run."""
        return M.max_abs_y(self, tail_fraction)

    def max_abs_psi(self, tail_fraction: float = 0.25) -> float:
        """max |psi| [rad] over the last ``tail_fraction`` of the run."""
        return M.max_abs_psi(self, tail_fraction)

    def rms(self, component: str = "y", tail_fraction: float = 0.25) -> float:
        return M.rms(self, component, tail_fraction)

    def dominant_frequency(self, tail_fraction: float = 0.5) -> float:
        """Dominant frequency [Hz] of y over the tail (Poincare times, FFT fallback)."""
        return M.dominant_frequency(self, tail_fraction)

    def poincare_points(self, tail_fraction: float | None = None):
        return M.poincare_points(self, tail_fraction)

    def is_converged_cycle(self, n_last: int = 6, rtol: float = 1e-3, min_amplitude_m: float = 1e-5) -> bool:
        return M.is_converged_cycle(self, n_last, rtol, min_amplitude_m)

    # --- output ---
    def columns(self) -> list[str]:
        """Column names of :meth:`rows`: time, speed and every state with its unit suffix."""
        return ["t_s", "speed_ms", *state_keys(self.model)]

    def rows(self) -> list[dict]:
        v = self.speed_at(self.t_s)
        keys = state_keys(self.model)
        return [{"t_s": float(t), "speed_ms": float(s), **{k: float(xi) for k, xi in zip(keys, x)}}
                for t, s, x in zip(self.t_s, v, self.states)]

    def to_csv(self, path) -> None:
        from ..io import write_csv

        write_csv(path, self.rows(), fieldnames=self.columns())

    def summary(self, tail_fraction: float = 0.25) -> dict:
        """The steady measures over the tail (the keys the CLI prints)."""
        return {
            "max_abs_lateral_m": self.max_abs_y(tail_fraction),
            "max_abs_yaw_rad": self.max_abs_psi(tail_fraction),
            "rms_lateral_m": self.rms("y", tail_fraction),
            "frequency_hz": self.dominant_frequency(min(1.0, 2 * tail_fraction)),
            "converged_cycle": self.is_converged_cycle(),
        }

    def to_dict(self) -> dict:
        counts = {}
        for c in self.crossings:
            counts[c.surface] = counts.get(c.surface, 0) + 1
        d = {
            "status": self.status,
            "message": self.message,
            "stop_reason": self.stop_reason,
            "speed_ms": self.speed_ms,
            "speed_kmh": self.speed_kmh,
            "speed_rate_ms2": self.speed_rate,
            "t0_s": self.t0_s,
            "duration_s": self.duration_s,
            "t_end_s": self.t_end_s,
            "x0": self.x0,
            "final_state": self.final_state,
            "tail_fraction": 0.25,
            **self.summary(0.25),
            "n_steps": self.stats.n_accepted,
            "n_rejected": self.stats.n_rejected,
            "n_rhs": self.stats.n_rhs,
            "n_switches": self.stats.n_switch,
            "switches_by_surface": counts,
            "n_poincare_points": int(self.poincare_t_s.size),
            "n_samples": int(self.t_s.size),
            "channels": M.channel_maxima(self, 0.25) if self.t_s.size else {},
            "provenance": self.provenance.to_dict() if self.provenance is not None else None,
        }
        return to_jsonable(d)

    def plot(self, path=None, ax=None, unit="kmh"):
        """Time histories and phase portrait; the speed in the title in ``unit`` ('kmh' or 'ms')."""
        from ..plotting import trajectory_plot

        return trajectory_plot(self, path=path, ax=ax, unit=unit)


@dataclass(frozen=True)
class SteadyState:
    """Steady measures of a run whose time history was not stored (``steady_state``).

    Over the tail window [``tail_start_s``, ``t_end_s``]: the extremes of the lateral channel
    (``lateral_max_m``, ``lateral_min_m``: the model's ``lateral`` state) and of the yaw channel
    (``yaw_max_rad``, ``yaw_min_rad``: its ``yaw`` state, nan when it has none), located on the
    dense output, and ``max_abs_lateral_m``, ``max_abs_yaw_rad`` from them; all
    Poincare points of the run (maxima of the lateral channel with a positive value) with their
    times; ``frequency_hz`` from the Poincare times in the tail;
    ``converged_cycle`` as :func:`railhopf.simulation.measures.is_converged_cycle`; every located
    extremum of the lateral channel (``lateral_extrema_t_s``, ``lateral_extrema_m``).
    """

    status: Status
    stop_reason: str
    speed_ms: float
    speed_rate: float
    t0_s: float
    t_end_s: float
    tail_start_s: float
    x0: np.ndarray
    final_state: np.ndarray
    lateral_max_m: float
    lateral_min_m: float
    yaw_max_rad: float
    yaw_min_rad: float
    poincare_t_s: np.ndarray
    poincare_states: np.ndarray
    stats: IntegratorStats
    provenance: Provenance = field(repr=False, default=None)
    model: object = field(repr=False, default=None)
    lateral_extrema_t_s: np.ndarray = field(repr=False, default_factory=lambda: np.empty(0))
    lateral_extrema_m: np.ndarray = field(repr=False, default_factory=lambda: np.empty(0))

    y_max_m = renamed("lateral_max_m")
    y_min_m = renamed("lateral_min_m")
    psi_max_rad = renamed("yaw_max_rad")
    psi_min_rad = renamed("yaw_min_rad")
    extrema_y_t_s = renamed("lateral_extrema_t_s")
    extrema_y_m = renamed("lateral_extrema_m")
    max_abs_y_m = renamed("max_abs_lateral_m")
    max_abs_psi_rad = renamed("max_abs_yaw_rad")

    @property
    def message(self) -> str:
        return self.status.value

    @property
    def max_abs_lateral_m(self) -> float:
        return max(abs(self.lateral_max_m), abs(self.lateral_min_m))

    @property
    def max_abs_yaw_rad(self) -> float:
        return max(abs(self.yaw_max_rad), abs(self.yaw_min_rad))

    @property
    def speed_kmh(self) -> float:
        return float(ms_to_kmh(self.speed_ms))

    @property
    def tail_poincare(self):
        sel = self.poincare_t_s >= self.tail_start_s
        return self.poincare_t_s[sel], self.poincare_states[sel]

    @property
    def frequency_hz(self) -> float:
        return M.frequency_from_poincare(self.tail_poincare[0])

    def is_converged_cycle(self, n_last: int = 6, rtol: float = 1e-3, min_amplitude_m: float = 1e-5) -> bool:
        return M.is_converged_cycle(self, n_last, rtol, min_amplitude_m)

    @property
    def converged_cycle(self) -> bool:
        return self.is_converged_cycle()

    def to_dict(self) -> dict:
        return to_jsonable({
            "status": self.status, "message": self.message, "stop_reason": self.stop_reason,
            "speed_ms": self.speed_ms, "speed_kmh": self.speed_kmh, "speed_rate_ms2": self.speed_rate,
            "t0_s": self.t0_s, "t_end_s": self.t_end_s, "tail_start_s": self.tail_start_s,
            "x0": self.x0, "final_state": self.final_state,
            "max_abs_lateral_m": self.max_abs_lateral_m, "max_abs_yaw_rad": self.max_abs_yaw_rad,
            "lateral_max_m": self.lateral_max_m, "lateral_min_m": self.lateral_min_m,
            "yaw_max_rad": self.yaw_max_rad, "yaw_min_rad": self.yaw_min_rad,
            "frequency_hz": self.frequency_hz, "converged_cycle": self.converged_cycle,
            "n_poincare_points": int(self.poincare_t_s.size),
            "n_steps": self.stats.n_accepted, "n_rejected": self.stats.n_rejected, "n_rhs": self.stats.n_rhs,
            "n_switches": self.stats.n_switch,
            "provenance": self.provenance.to_dict() if self.provenance is not None else None,
        })


__all__ = ["Trajectory", "SteadyState", "Crossing", "IntegratorStats", "state_keys"]
