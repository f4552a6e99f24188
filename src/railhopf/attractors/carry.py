"""Carry hunting down a slow speed ramp and keep its states: starts for the refinement tests
that need no jump in speed.

A stepped down-sweep jumps from one speed to the next, and a long jump can leave the basin of
an attractor that a short one keeps (the Cooperrider car's non-periodic hunting near 56-58 m/s
dies after some 1-2 m/s jumps and not after others). A ramp carries the motion continuously:
the state it passes at speed V is a hunting state at (nearly) V, and a persistence test at
constant V started from it asks only whether the hunting lives *at* V. The ramp lags behind the
attractor near a fold (docs/sweeps.md, "The ramp method"), so its own extinction speed is never
the answer; only the constant-speed tests are.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from .persistence import _centre, equilibrium


@dataclass(frozen=True)
class RampTask:
    """One ramp of one chain (picklable)."""

    params: object
    chain: str
    speed_from_ms: float
    speed_to_ms: float
    rate_ms2: float
    x0: tuple
    options: object   # AttractorOptions


def carry(task: RampTask) -> dict:
    """Ramp from ``speed_from_ms`` down to ``speed_to_ms`` at ``rate_ms2`` window by window until
    the envelope collapses (below ``death_fraction`` of the first window's, or the hunting
    threshold).

    Returns {'speeds_ms': ascending speeds of the carried states, 'states': the states (one row
    each), 'extinction_ms': the start speed of the window in which the motion collapsed (None:
    it reached ``speed_to_ms`` hunting), 'envelope_m': per window, 'simulated_s', 'cpu_s'}.
    """
    from ..simulation import simulate

    cpu0 = time.thread_time()
    o = task.options
    params, model = task.params, task.params.model
    lat = model.lateral_index
    integ = o.integrator_for(model)
    # ~100 states per window: the nearest is within rate * window / 100 of any speed (0.004 m/s
    # on the car), a jump far below every resolution
    integ = dataclasses.replace(integ, save_dt=o.path_window_s / 100)
    v, x = float(task.speed_from_ms), np.asarray(task.x0, float)
    speeds, states, env = [], [], []
    extinction, death, t_sim = None, None, 0.0
    while v > task.speed_to_ms + 1e-12:
        dur = min(o.path_window_s, (v - task.speed_to_ms) / task.rate_ms2)
        tr = simulate(params, v, x, dur, options=integ, speed_rate=-task.rate_ms2)
        t_sim += float(tr.t_end_s - tr.t0_s)
        if not tr.status.ok:
            extinction = v
            break
        found, x_eq = equilibrium(model, params, v - 0.5 * dur * task.rate_ms2)
        y = tr.states[:, lat]
        y_eq = _centre(found, x_eq, y, lat)
        a = max(float(y.max()) - y_eq, y_eq - float(y.min()))
        env.append(a)
        if death is None:
            death = max(o.hunting_threshold_m, o.death_fraction * a)
        if a < death:
            extinction = v
            break
        speeds.extend((v - task.rate_ms2 * (tr.t_s - tr.t0_s)).tolist())
        states.extend(tr.states)
        v, x = v - dur * task.rate_ms2, np.asarray(tr.final_state, float)
    order = np.argsort(speeds)
    return {"chain": task.chain, "speeds_ms": np.asarray(speeds, float)[order],
            "states": np.asarray(states, float).reshape(-1, model.dim)[order], "extinction_ms": extinction,
            "envelope_m": env, "simulated_s": t_sim, "cpu_s": time.thread_time() - cpu0,
            "rate_ms2": task.rate_ms2, "speed_from_ms": task.speed_from_ms}


def carried_state(ramp: dict, speed: float) -> tuple[np.ndarray, float]:
    """(state, its speed) of the ramp nearest to ``speed``."""
    s = ramp["speeds_ms"]
    k = int(np.argmin(np.abs(s - speed)))
    return ramp["states"][k], float(s[k])


__all__ = ["RampTask", "carry", "carried_state"]
