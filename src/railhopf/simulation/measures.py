"""Steady-state measures of a simulated run: amplitude, RMS, frequency, Poincare section, and a
test of convergence to a limit cycle.

All take a :class:`~railhopf.simulation.trajectory.Trajectory` and a *tail* window, the last
``tail_fraction`` of the simulated time, where the transient is assumed to have died out.
y is the model's lateral channel (its ``lateral`` state) and psi its yaw channel. Extremes come
from the extrema the integrator located on its dense output (zeros of their rates, Brent to
1e-13 s), not from the stored samples, so they do not depend on ``save_dt``. The frequency
comes from the times of the Poincare points (the maxima of y with y > 0), which is exact for a
periodic orbit; a Fourier estimate is the fallback when the
window holds fewer than three such points.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError


def _check_fraction(tail_fraction) -> float:
    try:
        f = float(tail_fraction)
    except (TypeError, ValueError):
        raise ParameterError(f"tail_fraction={tail_fraction!r} is not a number in (0, 1]") from None
    if not (0.0 < f <= 1.0):
        raise ParameterError(f"tail_fraction={tail_fraction!r} must be in (0, 1] (the last part of the run)")
    return f


def tail_window(traj, tail_fraction: float = 0.25) -> tuple[float, float]:
    """(start, end) [s] of the last ``tail_fraction`` of the time actually simulated."""
    f = _check_fraction(tail_fraction)
    t_end = traj.t_end_s
    return t_end - f * (t_end - traj.t0_s), t_end


def _value_at(traj, t: float, c: int) -> float:
    """State component c at time t from the stored samples (linear interpolation)."""
    ts = traj.t_s
    if ts.size == 0:
        return float(traj.final_state[c])
    return float(np.interp(t, ts, traj.states[:, c]))


def _max_abs(traj, ext_t, ext_v, c, tail_fraction):
    a, b = tail_window(traj, tail_fraction)
    cand = [abs(_value_at(traj, a, c)), abs(float(traj.final_state[c]))]
    sel = (ext_t >= a) & (ext_t <= b)
    if np.any(sel):
        cand.append(float(np.abs(ext_v[sel]).max()))
    return max(cand)


def max_abs_y(traj, tail_fraction: float = 0.25) -> float:
    """max |y| [m] over the tail window (located extrema, window ends included)."""
    return _max_abs(traj, traj.lateral_extrema_t_s, traj.lateral_extrema_m, traj.model.lateral_index, tail_fraction)


def channel_maxima(traj, tail_fraction: float = 0.25) -> dict:
    """max |x_i| of every state over the tail window, from the stored samples (and the tracked
    channels' located extrema): ``{state name: {"max_abs": value, "unit": unit}}``."""
    a, b = tail_window(traj, tail_fraction)
    ts = traj.t_s
    sel = (ts >= a) & (ts <= b)
    out = {}
    for i, st in enumerate(traj.model.states):
        v = abs(float(traj.final_state[i]))
        if np.any(sel):
            v = max(v, float(np.abs(traj.states[sel, i]).max()))
        out[st.name] = {"max_abs": v, "unit": st.unit}
    out[traj.model.lateral]["max_abs"] = max(out[traj.model.lateral]["max_abs"], max_abs_y(traj, tail_fraction))
    return out


def max_abs_psi(traj, tail_fraction: float = 0.25) -> float:
    """max |psi| [rad] over the tail window (located extrema, window ends included)."""
    if traj.model.yaw_index < 0:
        return float("nan")
    return _max_abs(traj, traj.yaw_extrema_t_s, traj.yaw_extrema_rad, traj.model.yaw_index, tail_fraction)


def rms(traj, component: str = "y", tail_fraction: float = 0.25) -> float:
    """Root mean square of a state component over the tail window, by the trapezoidal rule on the
    stored samples (SI unit of the component). ``component``: a state name of the model, or
    ``"y"`` / ``"psi"`` for its lateral / yaw channel."""
    model = traj.model
    if component in model.state_names:
        c = model.state_index(component)
    elif component == "y":
        c = model.lateral_index
    elif component == "psi" and model.yaw_index >= 0:
        c = model.yaw_index
    else:
        raise ParameterError(f"component={component!r} is not a state component; use one of "
                             f"{list(model.state_names)}")
    a, b = tail_window(traj, tail_fraction)
    ts = traj.t_s
    sel = (ts >= a) & (ts <= b)
    if np.count_nonzero(sel) < 2 or not b > a:
        return float("nan")
    t = ts[sel]
    v = traj.states[sel, c]
    return float(math.sqrt(np.trapezoid(v * v, t) / (t[-1] - t[0])))


def poincare_points(traj, tail_fraction: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and states of the Poincare points (yd = 0 from + to -, y > 0), optionally only
    those in the tail window."""
    t = traj.poincare_t_s
    x = traj.poincare_states
    if tail_fraction is None:
        return t, x
    a, b = tail_window(traj, tail_fraction)
    sel = (t >= a) & (t <= b)
    return t[sel], x[sel]


def frequency_from_poincare(times: np.ndarray) -> float:
    """Mean frequency [Hz] from successive section times; NaN with fewer than 3 points."""
    times = np.asarray(times, float)
    if times.size < 3:
        return float("nan")
    return float((times.size - 1) / (times[-1] - times[0]))


def dominant_frequency(traj, tail_fraction: float = 0.5) -> float:
    """Dominant frequency [Hz] of y over the tail window.

    From the Poincare times when the window holds at least 3 of them (exact for a periodic
    orbit); otherwise the peak of the Hann-windowed spectrum of y (refined by parabolic
    interpolation; resolution limited by the window length). NaN if y does not oscillate.
    """
    pt, _ = poincare_points(traj, tail_fraction)
    f = frequency_from_poincare(pt)
    if math.isfinite(f):
        return f
    a, b = tail_window(traj, tail_fraction)
    ts = traj.t_s
    sel = (ts >= a) & (ts <= b)
    if np.count_nonzero(sel) < 16:
        return float("nan")
    t = ts[sel]
    n = t.size
    tu = np.linspace(t[0], t[-1], n)
    y = np.interp(tu, t, traj.states[sel, traj.model.lateral_index])
    y = y - y.mean()
    if not np.any(y):
        return float("nan")
    nfft = 8 * int(2 ** math.ceil(math.log2(n)))
    spec = np.abs(np.fft.rfft(y * np.hanning(n), nfft))
    k = int(np.argmax(spec[1:])) + 1
    if 1 <= k < spec.size - 1:
        y0, y1, y2 = spec[k - 1], spec[k], spec[k + 1]
        den = y0 - 2 * y1 + y2
        k = k + (0.5 * (y0 - y2) / den if den != 0 else 0.0)
    return float(k / (nfft * (tu[1] - tu[0])))


def cycle_spread(traj, n_last: int = 6) -> tuple[float, float]:
    """Relative spread (max - min) / mean of the last ``n_last`` Poincare amplitudes y and of
    the last ``n_last - 1`` periods. (inf, inf) when there are fewer than ``n_last`` points."""
    t = traj.poincare_t_s
    if int(n_last) < 3:
        raise ParameterError(f"n_last={n_last!r}: need at least 3 Poincare points to compare periods")
    if t.size < n_last:
        return float("inf"), float("inf")
    y = traj.poincare_states[-n_last:, traj.model.lateral_index]
    per = np.diff(t[-n_last:])
    return float(np.ptp(y) / abs(y.mean())), float(np.ptp(per) / per.mean())


def is_converged_cycle(traj, n_last: int = 6, rtol: float = 1e-3, min_amplitude_m: float = 1e-5) -> bool:
    """True if the run ends on a limit cycle: the last ``n_last`` Poincare points agree in
    amplitude and period to ``rtol`` (relative), the amplitude exceeds ``min_amplitude_m`` (a
    decayed run is at rest, not on a cycle), and the run ended successfully."""
    if not traj.status.ok:
        return False
    t = traj.poincare_t_s
    if t.size < n_last:
        return False
    if float(traj.poincare_states[-1, traj.model.lateral_index]) < min_amplitude_m:
        return False
    sa, sp = cycle_spread(traj, n_last)
    return sa <= rtol and sp <= rtol


__all__ = [
    "tail_window", "max_abs_y", "max_abs_psi", "rms", "poincare_points", "frequency_from_poincare",
    "dominant_frequency", "cycle_spread", "is_converged_cycle",
]
