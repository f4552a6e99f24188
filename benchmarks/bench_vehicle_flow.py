"""Benchmark: one shooting flow of the Cooperrider car (66 states), plain and with the
variational equations (66 + 66^2 + 66 states), as the continuation integrates them.

    python benchmarks/bench_vehicle_flow.py [--repeats 5]

Run it in two source trees (PYTHONPATH=old/src python benchmarks/bench_vehicle_flow.py) to
compare; it prints the CPU time of each flow (minimum of the repeats, after a warm-up), its
steps and right-hand sides, and the ratio variational / plain.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _machine import machine  # benchmarks/, beside this script

import railhopf as rh
from railhopf.continuation.problem import cycle_problem
from railhopf.continuation.shooting import IntegratorSettings, evaluate


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {machine()}; railhopf {rh.__version__}")
    p = rh.load_preset("dytsi", model="cooperrider-car")
    pr = cycle_problem(p, "V")
    x = np.zeros(pr.dim)
    x[pr.lateral_index] = 1e-3  # 1 mm on the leading wheelset, one hunting period at 110 m/s
    z = np.concatenate([x, [0.2108, 110.0]])
    s = IntegratorSettings(rtol=1e-8, atol=1e-10)  # the vehicles' continuation tolerances
    times = {}
    for jac in (False, True):
        evaluate(pr, z, s, jac)
        best = np.inf
        for _ in range(args.repeats):
            t = time.process_time()
            ev = evaluate(pr, z, s, jac)
            best = min(best, time.process_time() - t)
        times[jac] = best
        print(f"{'variational' if jac else 'plain':>11}: {best * 1e3:8.1f} ms CPU, {ev.n_steps} steps, {ev.n_rhs} "
              f"right-hand sides, {best / ev.n_rhs * 1e6:.1f} us each")
    print(f"variational / plain: {times[True] / times[False]:.1f}")


if __name__ == "__main__":
    main()
