"""Linear critical speed: ours (compiled Hurwitz scan + Brent on eigenvalues) vs a plain
numpy/scipy implementation a user would write (eigvals on a grid + scipy.optimize.brentq).

Run: python benchmarks/bench_linear.py
"""

import os
import platform
import time

import numpy as np
from scipy.optimize import brentq

import railhopf as rh


def baseline_vc(p, vmin=1.0, vmax=200.0, n=400):
    f = lambda v: np.linalg.eigvals(rh.linear_matrix(p, v)).real.max()  # noqa: E731
    vs = np.linspace(vmin, vmax, n)
    s = [f(v) for v in vs]
    for k in range(n - 1):
        if s[k] < 0 <= s[k + 1]:
            return brentq(f, vs[k], vs[k + 1], xtol=1e-9)
    return float("nan")


def main():
    p = rh.load_preset()
    t0 = time.perf_counter()
    rh.critical_speed(p)
    first = time.perf_counter() - t0
    n = 200
    t0 = time.perf_counter()
    for _ in range(n):
        r = rh.critical_speed(p)
    ours = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(5):
        vb = baseline_vc(p)
    base = (time.perf_counter() - t0) / 5
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores")
    print(f"first call (import + JIT or cache load): {first:.2f} s")
    print(f"one critical speed: ours {ours * 1e3:.3f} ms, numpy+brentq {base * 1e3:.2f} ms, "
          f"ratio {base / ours:.0f}x; Vc ours {r.critical_speed_kmh:.6f} km/h, baseline {vb * 3.6:.6f} km/h")
    kx = np.linspace(5e5, 2e6, 100)
    cy = np.linspace(1e3, 2e4, 100)
    rh.critical_speed_map(p, "Kx", kx[:2], "Cy", cy[:2])  # warm-up
    t0 = time.perf_counter()
    m = rh.critical_speed_map(p, "Kx", kx, "Cy", cy)
    grid = time.perf_counter() - t0
    print(f"100x100 grid of critical speeds (Kx x Cy): {grid:.2f} s "
          f"(baseline estimate {base * 1e4:.0f} s), {np.isfinite(m.critical_speed_ms).sum()} points found")


if __name__ == "__main__":
    main()
