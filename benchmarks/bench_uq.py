"""Benchmark: the critical speeds as UQ samples, and a Saltelli analysis of V_nl (survey2012).

Ours and the baselines side by side, on the same machine, in one run:

1. time per sample of Vc: ours ``linear_critical_speed_quantity`` (compiled grid + Brent)
   vs a hand-written numpy baseline (``np.linalg.eigvals`` on a 400-speed grid, then scipy's
   brentq on the spectral abscissa, in Python);
2. time per V_nl at the nominal parameters: ours warm (``nonlinear_critical_speed`` from the
   nominal fold, ``fold_warm_start``: what every UQ sample uses) vs cold (the same function
   from the Hopf point, the previous method) vs the full default ``continue_hunting`` branch
   (100-260 km/h) vs the ramp method (``railhopf.sweep.ramp`` from 200 km/h down at 1 km/h per
   s, what users do today), with the value each gives;
3. the same over ``--n-samples`` perturbed parameter sets (Latin hypercube, ±10 % on Kx, Ky,
   Cy, C1 and conicity 0.18-0.22, the tolerances of the issue), with the largest difference of
   warm and cold from the full branch's fold and the number of warm starts that fell back;
4. a Saltelli analysis of V_nl over 6 parameters (those 5 and Kr ±10 %) with ``--n-base`` N
   base samples (N (d + 2) = 8 N runs) on ``--scheduler`` / ``--workers``, warm and cold
   (``warm_start=None``) side by side; with ``--full-saltelli`` the issue's run: N = 4096
   (32 768 runs), warm only, on 2 worker processes, timed end to end (pool start-up and the
   nominal fold included) against the 3-minute target.

Timings of 1-3 are medians over ``--repeats`` runs after a warm-up (numba caches loaded), the
methods interleaved (ours, baseline, ours, ...) so that a load change on a shared machine hits
both; the machine, its core count and the load average are printed.

Usage:  python benchmarks/bench_uq.py [--n-samples 40] [--n-base 32] [--workers 2]
        [--scheduler processes] [--repeats 5] [--no-ramp] [--full-saltelli] [--skip-saltelli]
"""

from __future__ import annotations

import argparse
import os
import platform
import time
import warnings

import numpy as np
from _machine import machine  # benchmarks/, beside this script
from scipy.optimize import brentq

import railhopf as rh
from railhopf.continuation import continue_hunting, fold_warm_start, nonlinear_critical_speed
from railhopf.uncertainty.quantities import critical_speed_uq, linear_critical_speed_quantity

VMIN, VMAX = 100 / 3.6, 260 / 3.6
TOL5 = {**{n: {"tolerance": "±10 %"} for n in ("Kx", "Ky", "Cy", "C1")},
        "conicity": {"dist": "uniform", "low": 0.18, "high": 0.22}}
SPEC5 = {"parameters": TOL5}
SPEC6 = {"parameters": {**TOL5, "Kr": {"tolerance": "±10 %"}}}
TARGET_S = 180.0


def load() -> str:
    try:
        return "load average %.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "load average n/a"


def interleaved(fns, repeats):
    """Median time [s] and last output of each callable, run in turn ``repeats`` times after one warm-up."""
    outs = [fn() for fn in fns]
    ts = [[] for _ in fns]
    for _ in range(repeats):
        for k, fn in enumerate(fns):
            t = time.perf_counter()
            outs[k] = fn()
            ts[k].append(time.perf_counter() - t)
    return [float(np.median(t)) for t in ts], outs


def numpy_vc(params, vmin=1.0, vmax=200.0, n=400):
    """Baseline: eigenvalues of A(V) by numpy on a grid, the first crossing refined by brentq."""
    def absc(v):
        return float(np.linalg.eigvals(rh.linear_matrix(params, v)).real.max())

    grid = np.linspace(vmin, vmax, n)
    vals = [absc(v) for v in grid]
    for k in range(n - 1):
        if vals[k] < 0 <= vals[k + 1]:
            return brentq(absc, grid[k], grid[k + 1], xtol=1e-9)
    return float("nan")


def cpu_s() -> float:
    """CPU seconds of this process and of its finished children (the worker processes)."""
    import resource

    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def saltelli(p, n_base, scheduler, workers, warm):
    t, c = time.perf_counter(), cpu_s()
    r = critical_speed_uq(p, SPEC6, quantity="vnl", method="saltelli", n_samples=n_base, seed=0, vmin=VMIN, vmax=VMAX,
                          runner=scheduler, workers=workers, warm_start="auto" if warm else None)
    return time.perf_counter() - t, cpu_s() - c, r


def print_saltelli(label, dt, cpu, r):
    bad = {k: v for k, v in r.to_dict()["status_counts"].items() if k != "success"}
    print(f"   {label:5s} {dt:8.1f} s wall, {1e3 * dt / r.n_samples:6.2f} ms per run; CPU {cpu:.1f} s "
          f"({1e3 * cpu / r.n_samples:.2f} ms per run, parent and workers, pool start-up included); "
          f"{r.n_failed} failed runs {bad}, found: {r.stats.get('vnl_start')}, chunk {r.stats['runner'].get('chunk', 1)}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-samples", type=int, default=40)
    ap.add_argument("--n-base", type=int, default=32)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--scheduler", default="processes")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-ramp", action="store_true")
    ap.add_argument("--full-saltelli", action="store_true",
                    help="the issue's run: N = 4096 base samples (32768 runs) over 6 parameters, 2 processes")
    ap.add_argument("--skip-saltelli", action="store_true")
    a = ap.parse_args()
    print(f"machine: {machine()}, python {platform.python_version()}, railhopf {rh.__version__}; {load()}")
    p = rh.load_preset("survey2012")

    print("\n1. time per sample of Vc (median of", a.repeats, "interleaved runs)")
    (t_ours, t_np), ((vc, _), vc_np) = interleaved([lambda: linear_critical_speed_quantity(p), lambda: numpy_vc(p)],
                                                   max(1, a.repeats))
    print(f"   ours  linear_critical_speed_quantity   {1e3 * t_ours:9.3f} ms   Vc = {3.6 * vc:.6f} km/h")
    print(f"   base  numpy eigvals grid + brentq      {1e3 * t_np:9.3f} ms   Vc = {3.6 * vc_np:.6f} km/h"
          f"   ({t_np / t_ours:.0f}x ours)")

    print(f"\n2. time per V_nl, nominal parameters (median of {a.repeats} interleaved runs; {load()})")
    t = time.perf_counter()
    ws = fold_warm_start(p, vmin=VMIN, vmax=VMAX)
    t_ws = time.perf_counter() - t
    print(f"   (the nominal fold for the warm start, once per study: {1e3 * t_ws:.0f} ms including the first calls)")
    (t_w, t_c, t_f), (rw, rc, br) = interleaved([
        lambda: nonlinear_critical_speed(p, vmin=VMIN, vmax=VMAX, warm_start=ws),
        lambda: nonlinear_critical_speed(p, vmin=VMIN, vmax=VMAX),
        lambda: continue_hunting(p, vmin=VMIN, vmax=VMAX)], a.repeats)
    full = br.nonlinear_critical_speed_ms
    print(f"   ours  warm start (from the nominal fold)  {1e3 * t_w:8.2f} ms   V_nl = {3.6 * rw.speed_ms:.9f} km/h "
          f"(rel. to the full branch {rw.speed_ms / full - 1:+.1e})")
    print(f"   base  cold (from the Hopf point)          {1e3 * t_c:8.2f} ms   V_nl = {3.6 * rc.speed_ms:.9f} km/h "
          f"(rel. {rc.speed_ms / full - 1:+.1e}; {t_c / t_w:.1f}x ours)")
    print(f"   base  continue_hunting, full branch       {1e3 * t_f:8.2f} ms   V_nl = {3.6 * full:.9f} km/h "
          f"({t_f / t_w:.1f}x ours)")
    if not a.no_ramp:
        from railhopf.sweep import ramp

        (t_r,), (rr,) = interleaved([lambda: ramp(p, 200 / 3.6, 120 / 3.6, 1 / 3.6)], 1)
        v_ramp = getattr(rr, "extinction_speed_kmh", float("nan"))
        print(f"   base  ramp 200 -> 120 km/h at 1 km/h/s   {1e3 * t_r:8.2f} ms   V_nl ~ {v_ramp:.3f} km/h "
              f"({t_r / t_w:.1f}x ours; the ramp's lag)")

    print(f"\n3. V_nl over {a.n_samples} perturbed parameter sets (Latin hypercube, ±10 % Kx Ky Cy C1, conicity "
          f"0.18-0.22; per set the median of {a.repeats} interleaved runs; {load()})")
    from railhopf.uncertainty import UncertainInputs, sample

    inputs = UncertainInputs.from_dict(SPEC5, nominal={n: float(getattr(p, n)) for n in p.model.valued_parameters})
    xs = sample(inputs, a.n_samples, "lhs", 0)
    tw, tc, tf, dw, dc, starts = [], [], [], [], [], {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for row in xs:
            q = p.replace(**dict(zip(inputs.names, map(float, row))))
            (a1, a2, a3), (r1, r2, b3) = interleaved([
                lambda: nonlinear_critical_speed(q, vmin=VMIN, vmax=VMAX, warm_start=ws),
                lambda: nonlinear_critical_speed(q, vmin=VMIN, vmax=VMAX),
                lambda: continue_hunting(q, vmin=VMIN, vmax=VMAX)], a.repeats)
            tw.append(a1)
            tc.append(a2)
            tf.append(a3)
            starts[r1.stats["start"]] = starts.get(r1.stats["start"], 0) + 1
            ref = b3.nonlinear_critical_speed_ms
            dw.append(abs(r1.speed_ms / ref - 1) if r1.status.ok else np.inf)
            dc.append(abs(r2.speed_ms / ref - 1) if r2.status.ok else np.inf)

    def row(label, ts, extra=""):
        ts = 1e3 * np.asarray(ts)
        print(f"   {label:34s} median {np.median(ts):7.2f} ms, mean {np.mean(ts):7.2f} ms, max {np.max(ts):7.2f} ms{extra}")

    row("ours  warm start", tw, f"; max |rel. diff.| to the full branch {max(dw):.1e}; {starts}")
    row("base  cold (from the Hopf point)", tc, f"; max |rel. diff.| {max(dc):.1e}")
    row("base  continue_hunting, full branch", tf)
    print(f"   ratio of the medians: cold / warm {np.median(tc) / np.median(tw):.1f}x, full / warm "
          f"{np.median(tf) / np.median(tw):.1f}x; warm per set <= 20 ms: {np.median(tw) <= 0.020}")

    if a.skip_saltelli:
        return
    print(f"\n4. Saltelli analysis of V_nl over 6 parameters (+ Kr ±10 %), N = {a.n_base} ({a.n_base * 8} runs), "
          f"{a.scheduler} x {a.workers}, end to end ({load()})")
    dt_w, cpu_w, r_w = saltelli(p, a.n_base, a.scheduler, a.workers, True)
    print_saltelli("warm", dt_w, cpu_w, r_w)
    dt_c, cpu_c, r_c = saltelli(p, a.n_base, a.scheduler, a.workers, False)
    print_saltelli("cold", dt_c, cpu_c, r_c)
    ok = r_w.ok & r_c.ok
    print(f"   cold / warm {dt_c / dt_w:.1f}x; max |rel. diff.| of the runs {np.max(np.abs(r_w.values_ms[ok] / r_c.values_ms[ok] - 1)):.1e}")
    print("   total indices (warm): " + ", ".join(f"{n} {v:.3f}" for n, v in r_w.sobol.total.items()))
    print(f"   N = 4096 (32768 runs) extrapolated linearly from the warm run: {dt_w * 4096 / a.n_base:.0f} s "
          f"(pool start-up included, so an upper bound; target {TARGET_S:.0f} s on 2 cores; --full-saltelli runs it)")
    if a.full_saltelli:
        print(f"\n5. the issue's run: Saltelli, N = 4096 (32768 runs), 6 parameters, processes x 2 ({load()})")
        dt, cpu, r = saltelli(p, 4096, "processes", 2, True)
        print_saltelli("warm", dt, cpu, r)
        print("   total indices: " + ", ".join(f"{n} {v:.3f}" for n, v in r.sobol.total.items()))
        print(f"   {dt:.1f} s against the target of {TARGET_S:.0f} s: {'met' if dt < TARGET_S else 'NOT met'} ({load()})")


if __name__ == "__main__":
    main()
