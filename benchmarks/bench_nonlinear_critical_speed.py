"""Benchmark: the nonlinear critical speed of the Cooperrider car (``dytsi`` preset, straight
track) by attractors (``railhopf.attractors``) against DYTSI's down-sweep for the same answer.

    python benchmarks/bench_nonlinear_critical_speed.py                 # default starts, 2 workers
    python benchmarks/bench_nonlinear_critical_speed.py --seeds 1,2,3   # one run per start set small, flange, asymmetric:SEED
    python benchmarks/bench_nonlinear_critical_speed.py --seeds 1,2 --alone   # one run per asymmetric start alone
    python benchmarks/bench_nonlinear_critical_speed.py --window 4      # the persistence tests' windows doubled
    python benchmarks/bench_nonlinear_critical_speed.py --path-window 4 # the path's windows doubled
    python benchmarks/bench_nonlinear_critical_speed.py --model survey-wheelset --resolution 0.02
    python benchmarks/bench_nonlinear_critical_speed.py --record-state 56    # the state tests/test_attractors.py starts from
    python benchmarks/bench_nonlinear_critical_speed.py --lyapunov off      # without the exponents (cost comparison)
    python benchmarks/bench_nonlinear_critical_speed.py --classify 66,62,58  # the exponents of the attractors there
    python benchmarks/bench_nonlinear_critical_speed.py --classify sweep --lyapunov-time 100   # of the sweep's own tests
    python benchmarks/bench_nonlinear_critical_speed.py --radius 1600 --cant 0.0734 --vmax 60 --threshold 1e-3

In a curve (``--radius``/``--cant``) the top speed is ``--vmax`` (the curve's linear critical
speed belongs to a mode whose oscillation stays sub-millimetre), and DYTSI's side is its curve
runs of dytsi_reference.json (``curve``: one run per speed from rest through its curve entry):
the highest speed without and the lowest with a persisting oscillation of millimetre size.

railhopf: wall and CPU time of the whole search (starts, down-sweep, refinement; all workers'
CPU), simulated seconds and tests, after one untimed warm-up that loads the compiled kernels.
DYTSI: its stepped down-sweep of benchmarks/dytsi_reference.json (``down_sweep``: 130 to 40 m/s
in 2 m/s steps, 10 s per speed, each from the previous final state; CPU per speed from DYTSI's
own clock), which puts the nonlinear critical speed between 54 and 56 m/s, and its refinement
from 56 m/s in 0.5 m/s steps (``refinement_from_56``: steady at 55.5, collapsing at 55.0 m/s).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import railhopf as rh
from railhopf.attractors import AttractorOptions, Start, nonlinear_critical_speed
from railhopf.execution.runners import make_runner
from railhopf.models import get_model, load_preset
from railhopf.simulation import simulate

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _machine import machine  # noqa: E402


def dytsi_cost() -> dict:
    d = json.loads((HERE / "dytsi_reference.json").read_text())["down_sweep"]
    runs, fine = d["runs"], d["refinement_from_56"]
    hunting = [r["speed_ms"] for r in runs if r["max_abs_y_m"] > 1e-3]
    return {"sweep_cpu_s": sum(r["cpu_s"] for r in runs), "refinement_cpu_s": sum(r["cpu_s"] for r in fine),
            "sweep_bracket_ms": (max(r["speed_ms"] for r in runs if r["speed_ms"] < min(hunting)), min(hunting)),
            "nonlinear_critical_speed_ms": d["nonlinear_critical_speed_ms"], "simulated_s": 10.01 * len(runs)}


def record_state(p, opts: AttractorOptions, speed: float, top: float | None = None) -> dict:
    """The state the search would carry to ``speed``: the flange start at the top speed (default
    1.05 Vc), the stepped down-sweep to the last step above ``speed + step``, then the ramp
    (railhopf.attractors.carry)."""
    from railhopf.attractors.carry import RampTask, carried_state, carry
    from railhopf.attractors.persistence import SpeedTask, equilibrium, run_speed
    from railhopf.attractors.search import ChainTask, follow_chain
    from railhopf.linear import critical_speed

    model = p.model
    vc = critical_speed(p).critical_speed_ms
    top, step = (opts.vmax_factor * vc if top is None else top), opts.step_fraction * vc
    x_top = equilibrium(model, p, top)[1]
    start = run_speed(SpeedTask(p, top, tuple(Start("flange").displacement(model, p, x_top)), True, "start", opts,
                                "flange"))
    speeds = tuple(v for v in (top - k * step for k in range(1, 100)) if v > speed + step)
    out = follow_chain(ChainTask(p, "flange", speeds, tuple(start["x_final"]), opts))
    if out["hi"] is None:
        raise SystemExit(f"the down-sweep died at its first speed, {out['lo']:g} m/s")
    # a sweep that died above the speed is carried on from its lowest hunting, as the refinement does
    rate = opts.ramp_rates[0] * step / opts.ramp_s
    ramp = carry(RampTask(p, "flange", out["hi"], speed - 0.01, rate, tuple(out["x_hi"]), opts))
    if ramp["extinction_ms"] is not None or ramp["speeds_ms"].size == 0 or ramp["speeds_ms"][0] > speed + 0.01:
        raise SystemExit(f"the ramp from {out['hi']:g} m/s collapsed at {ramp['extinction_ms']} m/s, above "
                         f"{speed:g} m/s")
    x, v = carried_state(ramp, speed)
    return {"model": model.name, "speed_ms": v, "ramp_from_ms": out["hi"], "rate_ms2": rate,
            "x": [float(c) for c in x]}


def dytsi_curve_bracket(mm: float = 0.5e-3) -> tuple:
    """(highest speed without, lowest with) an oscillation of ws1 over ``mm`` [m] in DYTSI's curve
    runs (max |y - mean(y)| over the last 10 s; 0.5 mm: the runs have 1.0-2.2 mm or < 0.05 mm)."""
    runs = json.loads((HERE / "dytsi_reference.json").read_text())["curve"]["runs"]
    hunting = [r["speed_ms"] for r in runs if r["ws1_osc_m"] > mm]
    low = min(hunting)
    return max(r["speed_ms"] for r in runs if r["speed_ms"] < low), low


def pair_crossings(p, lo: float, hi: float, band=(2.0, 6.0), step: float = 0.5, xtol: float = 0.01) -> list:
    """[(speed [m/s], 'unstable above'|'stable above')] where the least damped eigenvalue with a
    frequency in ``band`` [Hz] crosses the imaginary axis between ``lo`` and ``hi``: the bogies'
    lateral pair (hunting) apart from the wheels' 283 Hz bounce and the frames' 7.9 Hz pitch."""
    import numpy as np

    from railhopf import linear

    def re(v):
        ev = np.asarray(linear.eigen(p, [v]).eigenvalues[0])
        f = np.abs(ev.imag) / (2 * np.pi)
        return float(ev[(f > band[0]) & (f < band[1])].real.max())

    grid = np.arange(lo, hi + 1e-9, step)
    vals = [re(v) for v in grid]
    out = []
    for a, b, ra, rb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if (ra < 0) != (rb < 0):
            while b - a > xtol:
                m = 0.5 * (a + b)
                if (re(m) < 0) == (ra < 0):
                    a = m
                else:
                    b = m
            out.append((0.5 * (a + b), "unstable above" if ra < 0 else "stable above"))
    return out


#: label: (method, rtol, atol, Runge-Kutta pair); None: the search's own (RK45 at rtol 1e-6 on a vehicle)
CHECKS = {"tangent": ("tangent", None, None, None), "tangent_tight": ("tangent", 1e-10, 1e-13, "DOP853"),
          "separation_tight": ("separation", 1e-10, 1e-13, "DOP853"),
          "tangent_dop853": ("tangent", None, None, "DOP853")}
DEFAULT_CHECKS = ("tangent", "tangent_tight", "separation_tight")


def classify(p, opts: AttractorOptions, speeds, duration: float, top: float | None = None,
             checks=DEFAULT_CHECKS) -> list[dict]:
    """The attractor at each speed as the search carries it there (flange start at the top, the
    stepped down-sweep, a ramp from the sweep speed above at the first ramp rate, a sweep test at
    the speed), then its largest Lyapunov exponent from the test's final state: one tangent vector
    at the search's tolerances and at rtol 1e-10, and two nearby trajectories at rtol 1e-10.
    ``speeds`` None: the down-sweep's own non-periodic tests, from their final states (the states
    the search classifies)."""
    import dataclasses

    import numpy as np

    from railhopf.attractors.carry import RampTask, carried_state, carry
    from railhopf.attractors.persistence import SpeedTask, equilibrium, run_speed
    from railhopf.attractors.search import ChainTask, follow_chain
    from railhopf.linear import critical_speed
    from railhopf.simulation.lyapunov import lyapunov_exponents

    model = p.model
    plain = dataclasses.replace(opts, lyapunov_method="off")
    vc = critical_speed(p).critical_speed_ms
    top, step = (opts.vmax_factor * vc if top is None else top), opts.step_fraction * vc
    x_top = equilibrium(model, p, top)[1]
    start = run_speed(SpeedTask(p, top, tuple(Start("flange").displacement(model, p, x_top)), True, "start", plain,
                                "flange"))
    sweep = tuple(v for v in (top - k * step for k in range(1, 100)) if speeds is None or v > min(speeds))
    out = follow_chain(ChainTask(p, "flange", sweep, tuple(start["x_final"]), plain))
    above = {r["speed_ms"]: r["x_final"] for r in out["records"] if r["verdict"] == "persists"}
    above[top] = start["x_final"]
    rate = opts.ramp_rates[0] * step / opts.ramp_s
    integ = opts.integrator_for(model)
    if speeds is None:
        tests = [r for r in out["records"] if r["verdict"] == "persists" and r["motion"] == "non-periodic"]
    else:
        tests = []
        for v in sorted(speeds, reverse=True):
            v0 = min(u for u in above if u > v)
            ramp = carry(RampTask(p, "flange", v0, v - 0.01, rate, tuple(above[v0]), plain))
            x, _ = carried_state(ramp, v)
            tests.append(run_speed(SpeedTask(p, v, tuple(x), False, "sweep", plain, "classify")))
    rows = []
    for rec in tests:
        v = rec["speed_ms"]
        row = {k: rec[k] for k in ("speed_ms", "verdict", "motion", "amplitude_m", "frequency_hz")}
        x = np.asarray(rec["x_final"])
        for label in checks:
            method, rtol, atol, pair = CHECKS[label]
            c0 = time.process_time()
            lr = lyapunov_exponents(p, v, x, duration, renormalisation_interval=opts.window_s / 10,
                                    rtol=rtol or integ.rtol, atol=atol or integ.atol, method=method,
                                    **({"pair": pair or integ.method} if method == "tangent" else {}))
            # the states that carry the growth: the largest entries of the final unit tangent vector
            # in state scales
            u = np.abs(lr.direction / model.x_scale(p)[0])
            lead = [(model.state_names[i], round(float(u[i] / u.max()), 2)) for i in np.argsort(-u)[:3]]
            row[label] = {"largest_per_s": lr.largest_per_s, "spread_per_s": float(lr.spread_per_s[0]),
                          "status": lr.status.code, "cpu_s": time.process_time() - c0, "leading_states": lead}
        first = row[checks[0]]
        lam, spread = first["largest_per_s"], first["spread_per_s"]
        row["classified"] = "chaotic" if lam > 0 and lam > spread else "quasi-periodic"
        row["x"] = [float(c) for c in x]
        rows.append(row)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="cooperrider-car")
    ap.add_argument("--preset", default=None, help="default: dytsi for the Cooperrider models, else the model's own")
    ap.add_argument("--resolution", type=float, default=0.1, help="bracket width [m/s]")
    ap.add_argument("--window", type=float, default=AttractorOptions().window_s,
                    help="window length of the persistence tests [s]")
    ap.add_argument("--path-window", type=float, default=AttractorOptions().path_window_s,
                    help="window length of the starts, the down-sweep and the ramps [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", default=None,
                    help="comma-separated seeds: one run per seed, the default start set with asymmetric:SEED")
    ap.add_argument("--alone", action="store_true", help="with --seeds: the asymmetric start alone")
    ap.add_argument("--json", type=Path, default=None, help="write every result's to_dict() here")
    ap.add_argument("--record-state", type=float, default=None, metavar="SPEED",
                    help="print the hunting state carried to SPEED [m/s] (flange start, down-sweep, ramp) and stop")
    ap.add_argument("--contact-damping", type=float, default=None,
                    help="D_contact [N s/m]: damping of the wheel-rail normal contact (the preset's 0 leaves the "
                         "wheels' 283 Hz bounce undamped)")
    ap.add_argument("--radius", type=float, default=0.0, help="curve radius [m] (0: straight track)")
    ap.add_argument("--cant", type=float, default=0.0, help="track cant [rad] (with --radius)")
    ap.add_argument("--vmax", type=float, default=None, help="top speed [m/s] (default 1.05 Vc)")
    ap.add_argument("--vmin", type=float, default=None, help="bottom speed [m/s] (default 0.2 Vc)")
    ap.add_argument("--threshold", type=float, default=AttractorOptions().hunting_threshold_m,
                    help="hunting threshold [m] (AttractorOptions.hunting_threshold_m)")
    ap.add_argument("--lyapunov", default="auto", help="AttractorOptions.lyapunov_method: auto, variational, tangent, off")
    ap.add_argument("--classify", default=None, metavar="SPEEDS",
                    help="comma-separated speeds [m/s], or 'sweep' (the down-sweep's non-periodic tests): the "
                         "attractor carried to each and its largest Lyapunov exponent by the tangent method and by "
                         "two nearby trajectories, then stop")
    ap.add_argument("--lyapunov-time", type=float, default=AttractorOptions().lyapunov_time_s,
                    help="averaging time [s] of --classify")
    ap.add_argument("--checks", default=",".join(DEFAULT_CHECKS),
                    help=f"the estimates of --classify, comma-separated: {', '.join(CHECKS)}")
    a = ap.parse_args(argv)
    model = get_model(a.model)
    preset = a.preset or ("dytsi" if a.model.startswith("cooperrider") else None)
    p = load_preset(preset, model=model)
    track = "straight track"
    if a.contact_damping is not None:
        p = p.replace(D_contact=a.contact_damping)
        track += f", D_contact {a.contact_damping:g} N s/m"
    if a.radius:
        p = p.replace(curve_radius=a.radius, cant=a.cant)
        track = track.replace("straight track", f"curve R = {a.radius:g} m, cant {a.cant:g} rad")
    opts = AttractorOptions(window_s=a.window, path_window_s=a.path_window, hunting_threshold_m=a.threshold,
                            lyapunov_method=a.lyapunov)
    print(f"machine: {machine()}; railhopf {rh.__version__}; {a.model} ({preset}), {track}")
    print(f"options: window {opts.window_s:g} s (path {opts.path_window_s:g} s), refinement tests {opts.observe_windows} windows, sweep step "
          f"{opts.step_fraction:g} Vc, resolution {a.resolution:g} m/s, hunting threshold {opts.hunting_threshold_m:g} m, "
          f"Lyapunov exponents {opts.lyapunov_method} ({opts.lyapunov_for(model)}), {a.workers} workers (threads)")
    # warm-up: the compiled kernels load from numba's cache once per process
    simulate(p, 40.0, model.lateral_state(1e-3), 0.01)
    if a.record_state is not None:
        print(json.dumps(record_state(p, opts, a.record_state, a.vmax)))
        return 0
    if a.classify:
        speeds = None if a.classify == "sweep" else [float(v) for v in a.classify.split(",")]
        checks = tuple(a.checks.split(","))
        rows = classify(p, opts, speeds, a.lyapunov_time, a.vmax, checks)
        print(f"\nlargest Lyapunov exponent over {a.lyapunov_time:g} s [1/s] (spread of the running estimate over its "
              "last half; CPU; the states leading the tangent vector)")
        for r in rows:
            cells = "  ".join(f"{k} {r[k]['largest_per_s']:+.3f} ({r[k]['spread_per_s']:.3f}; {r[k]['cpu_s']:.1f} s; "
                              f"{', '.join(n for n, _ in r[k]['leading_states'])})" for k in checks)
            print(f"  {r['speed_ms']:7.3f} m/s: {r['verdict']}, {r['motion']}, {1e3 * r['amplitude_m']:.3f} mm, "
                  f"{r['frequency_hz']:.3f} Hz -> {r['classified']}; {cells}")
        if a.json:
            a.json.write_text(json.dumps(rows, indent=1))
        return 0
    runs = [("starts small, flange, asymmetric:1", None)]
    if a.seeds and a.alone:
        runs = [(f"start asymmetric:{s} alone", (f"asymmetric:{int(s)}",)) for s in a.seeds.split(",")]
    elif a.seeds:
        runs = [(f"starts small, flange, asymmetric:{int(s)}", ("small", "flange", f"asymmetric:{int(s)}"))
                for s in a.seeds.split(",")]
    out = []
    for label, starts in runs:
        runner = make_runner("threads", a.workers)
        kw = {} if starts is None else {"starts": starts}
        c0, w0 = time.process_time(), time.perf_counter()
        try:
            r = nonlinear_critical_speed(p, vmin=a.vmin, vmax=a.vmax, resolution_ms=a.resolution, runner=runner,
                                         options=opts, **kw)
        finally:
            runner.close()
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        lo, hi = r.bracket_ms
        low = r.lowest_attractor or {}
        lyap = [(row["speed_ms"], row["motion"], row["lyapunov_per_s"]) for row in r.attractors
                if row.get("lyapunov_per_s") is not None]
        print(f"\nrailhopf, {label}: {r.status.code}: {r.message}")
        print(f"  nonlinear critical speed {r.nonlinear_critical_speed_ms:.3f} m/s "
              f"({r.nonlinear_critical_speed_kmh:.2f} km/h), bracket [{lo:.4f}, {hi:.4f}] m/s (width {hi - lo:.3f})")
        print(f"  lowest attractor: {low.get('motion')}, amplitude {1e3 * (low.get('amplitude_m') or float('nan')):.3f} "
              f"mm, {low.get('frequency_hz') or float('nan'):.3f} Hz, flange clearance "
              f"{1e3 * (low.get('grazing_clearance_m') or float('nan')):.3f} mm ({low.get('grazing_surface')})")
        print(f"  cost: {wall:.1f} s wall, {cpu:.1f} s CPU (process), {r.cost['simulated_s']:.0f} s simulated in "
              f"{r.cost['n_tests']} tests; linear critical speed {r.linear_critical_speed_ms:.3f} m/s")
        for v, motion, lam in lyap:
            print(f"  {v:8.3f} m/s: {motion}, largest Lyapunov exponent {lam:+.3f} 1/s")
        out.append(r.to_dict())
    if a.model == "cooperrider-car" and preset == "dytsi" and a.radius:
        lo, hi = dytsi_curve_bracket()
        print(f"\nDYTSI's curve runs (R = 1600 m, from rest through a 20 s curve entry, 20 s at each speed): no "
              f"oscillation of millimetre size at {lo:g} m/s, hunting at {hi:g} m/s")
        cross = pair_crossings(p, 20.0, 60.0)
        print("railhopf's curving equilibrium, its 2-6 Hz pair (linear): " +
              ", ".join(f"{what} {v:.2f} m/s" for v, what in cross))
    elif a.model == "cooperrider-car" and preset == "dytsi":
        d = dytsi_cost()
        print(f"\nDYTSI down-sweep 130 -> 40 m/s, 2 m/s steps, 10 s each: {d['sweep_cpu_s']:.0f} s CPU, "
              f"{d['simulated_s']:.0f} s simulated; hunting dies in {d['sweep_bracket_ms']} m/s")
        print(f"DYTSI refinement from 56 m/s in 0.5 m/s steps: +{d['refinement_cpu_s']:.0f} s CPU -> "
              f"{d['nonlinear_critical_speed_ms']:g} m/s (steady at 55.5, collapsing at 55.0)")
    if a.json:
        a.json.write_text(json.dumps(out, indent=1, allow_nan=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
