"""2-core scaling of simulate_batch against the machine's own ceiling, side by side.

The ceiling is a bare numba ``nogil`` loop split over 1 and 2 threads; the batch is 64 steady
runs (20 s each) of survey2012 between 120 and 250 km/h. Run: python benchmarks/bench_threads.py
"""

import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numba import njit

import railhopf as rh
from railhopf.simulation import simulate_batch


@njit(nogil=True, cache=True)
def _work(n):
    s = 0.0
    for i in range(n):
        s += np.sin(i * 1e-3)
    return s


def best(f, repeats=5):
    t = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main():
    _work(10)
    n = 30_000_000
    ceil = {w: best(lambda w=w: list(ThreadPoolExecutor(w).map(_work, [n // w] * w)), 3) for w in (1, 2)}
    p = rh.load_preset()
    speeds = np.linspace(120, 250, 64) / 3.6
    simulate_batch(p, speeds[:2], [0.01, 0, 0, 0], 1.0, workers=2, steady=True)  # warm-up
    batch = {w: best(lambda w=w: simulate_batch(p, speeds, [0.01, 0, 0, 0], 20.0, workers=w, steady=True))
             for w in (1, 2)}
    print(f"bare nogil loop: 1 thread {ceil[1]:.3f} s, 2 threads {ceil[2]:.3f} s, speed-up {ceil[1] / ceil[2]:.2f}x")
    print(f"simulate_batch 64 x 20 s steady: 1 thread {batch[1]:.3f} s, 2 threads {batch[2]:.3f} s, "
          f"speed-up {batch[1] / batch[2]:.2f}x")


if __name__ == "__main__":
    main()
