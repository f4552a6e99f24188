"""Benchmark: brute-force bifurcation diagram ('both', 100-260 km/h step 2: 81 speeds, 162 points)
on survey2012, ours vs a scipy.solve_ivp loop written as a user would, side by side; and the
scaling of a 3-value study from 1 to 2 workers.

    python benchmarks/bench_sweep.py            # baseline on every 4th point
    python benchmarks/bench_sweep.py --full     # baseline on all 162 points (~5 min)

The baseline integrates a fixed 20 s per speed with scipy's DOP853 (rtol 1e-8, atol 1e-10)
and a plain-Python right-hand side, continues from the final state, and takes max|y| over
the last 5 s: what one writes without a convergence test. By default it is timed on every 4th
point of each sweep and its time per point is scaled to 162 points (printed as such).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import railhopf as rh
from railhopf.studies import parameter_study
from railhopf.sweep import bifurcation_diagram

# the baseline's right-hand side: the plain-Python model of the tests, as a user would write it
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from _machine import machine  # noqa: E402  (benchmarks/, beside this script)

from helpers import rhs_python  # noqa: E402

KMH = 1 / 3.6


def user_sweep(P, speeds, x0, T=20.0, tail=5.0):
    x = np.asarray(x0, float)
    amps = []
    for V in speeds:
        sol = solve_ivp(lambda t, z: rhs_python(P, V, z), (0.0, T), x, method="DOP853", rtol=1e-8, atol=1e-10,
                        t_eval=np.linspace(T - tail, T, 1001))
        amps.append(np.abs(sol.y[0]).max())
        x = sol.y[:, -1]
        if amps[-1] < 1e-4:  # re-seed a centred run, as ours does
            x = np.asarray(x0, float)
    return np.array(amps)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="time the baseline on all 162 points")
    ap.add_argument("--every", type=int, default=4, help="baseline on every k-th point (default 4)")
    args = ap.parse_args()
    every = 1 if args.full else args.every

    P = rh.load_preset("survey2012")
    speeds = np.arange(100.0, 260.0 + 1e-9, 2.0) * KMH
    print(f"machine: {machine()}; railhopf {rh.__version__}")

    # warm-up: compile/load the numba cache in this process and a short pool run
    bifurcation_diagram(P, speeds[::20], "both", scheduler="serial")

    t = time.perf_counter()
    d = bifurcation_diagram(P, speeds, "both", workers=2)
    ours = time.perf_counter() - t
    s = d.summary()
    print(f"ours: 162 points, 2 threads (default): {ours:.2f} s wall, simulated {d.stats['simulated_time_s']:.0f} s, "
          f"{s['n_not_converged']} not converged")
    print(f"      linear Vc {s['linear_critical_speed_kmh']:.2f} km/h, onset {s['hunting_onset_kmh']} km/h, "
          f"nonlinear Vc {s['nonlinear_critical_speed_kmh']} km/h, subcritical {s['subcritical']}")

    t = time.perf_counter()
    bifurcation_diagram(P, speeds, "both", scheduler="serial")
    ours1 = time.perf_counter() - t
    print(f"ours: 162 points, serial in-process: {ours1:.2f} s wall")
    t = time.perf_counter()
    bifurcation_diagram(P, speeds, "both", scheduler="processes", workers=2)
    print(f"ours: 162 points, 2 worker processes (spawn): {time.perf_counter() - t:.2f} s wall (incl. process start)")

    up = speeds[::every]
    down = speeds[::-1][::every]
    t = time.perf_counter()
    user_sweep(P, up, [1e-3, 0, 0, 0])  # timed only; the down-sweep is compared below
    a_down = user_sweep(P, down, [1.5 * P.delta, 0, 0, 0])
    base = time.perf_counter() - t
    n = up.size + down.size
    base162 = base / n * 162
    label = "measured" if every == 1 else f"timed on {n} points, scaled to 162"
    print(f"baseline (solve_ivp DOP853, 20 s per point, 1 core): {base:.1f} s for {n} points -> {base162:.1f} s for 162 ({label})")
    print(f"speed-up: {base162 / ours:.0f}x (ours on 2 threads), {base162 / ours1:.0f}x (ours serial)")
    sim_ours = d.stats["simulated_time_s"]
    per_base = base / (n * 20.0)
    per_ours = ours1 / sim_ours
    print(f"per simulated second: baseline {per_base * 1e3:.1f} ms, ours {per_ours * 1e3:.2f} ms (serial) -> "
          f"{per_base / per_ours:.0f}x from the compiled integrator; {162 * 20.0 / sim_ours:.1f}x less simulated "
          f"time from the convergence test ({sim_ours:.0f} s instead of {162 * 20:.0f} s)")
    # agreement of the two on the hunting branch
    ref = {round(p.speed_ms, 9): p.max_abs_lateral_m for p in d.branch("down")}
    errs = [abs(a - ref[round(v, 9)]) / ref[round(v, 9)] for v, a in zip(down, a_down) if ref[round(v, 9)] > 1e-3]
    print(f"max relative difference of max|y| on the down-sweep hunting branch: {max(errs):.2e} over {len(errs)} speeds")

    # study scaling: 3 values of Kx, 41 speeds each, both directions = 6 chains
    vals = [0.6e6, 0.9e6, 1.2e6]
    sp = np.arange(100.0, 260.0 + 1e-9, 4.0) * KMH
    times = {}
    for w in (1, 2):
        t = time.perf_counter()
        parameter_study(P, "Kx", vals, sp, workers=w)
        times[w] = time.perf_counter() - t
        print(f"study Kx x3 (246 points, 6 chains): {w} worker(s) ({'serial' if w == 1 else 'threads'}): {times[w]:.2f} s wall")
    print(f"study scaling 1 -> 2 workers: {times[1] / times[2]:.2f}x")


if __name__ == "__main__":
    main()
