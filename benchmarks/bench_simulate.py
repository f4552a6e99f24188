"""Benchmark of the simulation: ours vs scipy.integrate.solve_ivp side by side.

Baseline: solve_ivp(method="DOP853") with the plain-Python right-hand side of
tests/helpers.rhs_python, as a user would write it, at the same tolerances (rtol 1e-9,
atol 1e-12). Ours: railhopf.simulate.simulate with its defaults (switching on, 1 ms samples).

    python benchmarks/bench_simulate.py            # full (~1-2 min)
    python benchmarks/bench_simulate.py --quick    # smaller batch

Prints a Markdown table (copied into docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import railhopf as rh  # noqa: E402
from railhopf.simulation import simulate, simulate_batch  # noqa: E402

from helpers import rhs_python  # noqa: E402

RTOL, ATOL = 1e-9, 1e-12


def best_of(fn, n):
    best = np.inf
    out = None
    for _ in range(n):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def scipy_run(params, V, x0, T):
    return solve_ivp(lambda t, x: rhs_python(params, V, x), (0.0, T), np.asarray(x0, float), method="DOP853",
                     rtol=RTOL, atol=ATOL)


def cold_start_times():
    """(first call in a process with an empty numba cache, first call in a second process)."""
    code = (
        "import time; t0 = time.perf_counter();"
        "import railhopf as rh; from railhopf.simulation import simulate;"
        "t1 = time.perf_counter(); simulate(rh.load_preset('survey2012'), 170/3.6, (0.02,0,0,0), 20.0);"
        "t2 = time.perf_counter(); print(t1 - t0, t2 - t1)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = []
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            out.append([float(v) for v in r.stdout.split()])
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="16-speed batch with 2 s runs")
    args = ap.parse_args()
    params = rh.load_preset("survey2012")
    V = 170 / 3.6
    x0 = (0.02, 0.0, 0.0, 0.0)
    T = 20.0
    rows = []

    (imp1, first1), (imp2, first2) = cold_start_times()

    simulate(params, V, x0, T)  # warm-up
    t_ours, tr = best_of(lambda: simulate(params, V, x0, T), 5)
    t_sci, sol = best_of(lambda: scipy_run(params, V, x0, T), 1)
    amp_s = np.abs(sol.y[0][sol.t >= 0.75 * T]).max()
    rows.append(("one 20 s run at 170 km/h (rtol 1e-9)", t_sci, t_ours,
                 f"ours {tr.stats.n_rhs} RHS / {tr.n_switches} switches located; scipy {sol.nfev} RHS; "
                 f"max|y| {tr.max_abs_y() * 1e3:.5f} vs {amp_s * 1e3:.5f} mm (scipy from its steps)"))

    n, Tb = (16, 2.0) if args.quick else (64, 5.0)
    speeds = np.linspace(120.0, 250.0, n) / 3.6
    simulate_batch(params, speeds[:2], x0, 0.1, workers=2)  # warm-up of the thread pool path
    t_b1, _ = best_of(lambda: simulate_batch(params, speeds, x0, Tb, workers=1), 3)
    t_b2, _ = best_of(lambda: simulate_batch(params, speeds, x0, Tb, workers=2), 3)
    t_s1, _ = best_of(lambda: simulate_batch(params, speeds, x0, Tb, workers=1, steady=True), 3)
    t_s2, _ = best_of(lambda: simulate_batch(params, speeds, x0, Tb, workers=2, steady=True), 3)
    t0 = time.perf_counter()
    for v in speeds:
        scipy_run(params, v, x0, Tb)
    t_sb = time.perf_counter() - t0
    rows.append((f"batch of {n} speeds x {Tb:g} s, 1 core (stored histories)", t_sb, t_b1, ""))
    rows.append((f"batch of {n} speeds x {Tb:g} s, 2 cores (stored histories)", t_sb, t_b2,
                 f"speed-up 1 -> 2 cores: {t_b1 / t_b2:.2f}x"))
    rows.append((f"batch of {n} speeds x {Tb:g} s, 1 core, steady=True", t_sb, t_s1, ""))
    rows.append((f"batch of {n} speeds x {Tb:g} s, 2 cores, steady=True", t_sb, t_s2,
                 f"speed-up 1 -> 2 cores: {t_s1 / t_s2:.2f}x"))

    cpu = "unknown"
    try:
        cpu = [ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name")][0]
    except Exception:  # pragma: no cover
        pass
    print(f"Machine: {cpu}, {os.cpu_count()} cores; Python {platform.python_version()}, "
          f"numpy {np.__version__}, load average {os.getloadavg()[0]:.2f} at the end")
    print()
    print("| case | scipy solve_ivp [s] | railhopf [s] | ratio | notes |")
    print("|---|---:|---:|---:|---|")
    for name, ts, to, note in rows:
        print(f"| {name} | {ts:.3f} | {to:.4f} | {ts / to:.0f}x | {note} |")
    print()
    print(f"Cold start (fresh process, empty numba cache): import {imp1:.2f} s, first call (compiles) {first1:.2f} s")
    print(f"Second process (numba cache on disk): import {imp2:.2f} s, first call {first2:.2f} s "
          f"-> computing after {imp2 + first2:.2f} s")


if __name__ == "__main__":
    main()
