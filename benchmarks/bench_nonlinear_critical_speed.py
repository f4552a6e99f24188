"""Benchmark: the nonlinear critical speed of the Cooperrider car (``dytsi`` preset, straight
track) by attractors (``railhopf.attractors``) against DYTSI's down-sweep for the same answer.

    python benchmarks/bench_nonlinear_critical_speed.py                 # default starts, 2 workers
    python benchmarks/bench_nonlinear_critical_speed.py --seeds 1,2     # one run per asymmetric seed alone
    python benchmarks/bench_nonlinear_critical_speed.py --window 4      # every window doubled
    python benchmarks/bench_nonlinear_critical_speed.py --model survey-wheelset --resolution 0.02
    python benchmarks/bench_nonlinear_critical_speed.py --record-state 56    # the state tests/test_attractors.py starts from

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
from railhopf.simulate import simulate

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


def record_state(p, opts: AttractorOptions, speed: float) -> dict:
    """The state the search would carry to ``speed``: the flange start at 1.05 Vc, the stepped
    down-sweep to the last step above ``speed + step``, then the ramp (railhopf.attractors.carry)."""
    from railhopf.attractors.carry import RampTask, carried_state, carry
    from railhopf.attractors.persistence import SpeedTask, run_speed
    from railhopf.attractors.search import ChainTask, follow_chain
    from railhopf.linear import critical_speed

    model = p.model
    vc = critical_speed(p).critical_speed_ms
    top, step = opts.vmax_factor * vc, opts.step_fraction * vc
    start = run_speed(SpeedTask(p, top, tuple(Start("flange").displacement(model, p)), True, "start", opts, "flange"))
    speeds = tuple(v for v in (top - k * step for k in range(1, 100)) if v > speed + step)
    out = follow_chain(ChainTask(p, "flange", speeds, tuple(start["x_final"]), opts))
    if out["lo"] is not None:
        raise SystemExit(f"the down-sweep died at {out['lo']:g} m/s, above {speed:g} m/s")
    rate = opts.ramp_rates[0] * step / opts.ramp_s
    ramp = carry(RampTask(p, "flange", out["hi"], speed - 0.01, rate, tuple(out["x_hi"]), opts))
    x, v = carried_state(ramp, speed)
    return {"model": model.name, "speed_ms": v, "ramp_from_ms": out["hi"], "rate_ms2": rate,
            "x": [float(c) for c in x]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", default="cooperrider-car")
    ap.add_argument("--preset", default=None, help="default: dytsi for the Cooperrider models, else the model's own")
    ap.add_argument("--resolution", type=float, default=0.1, help="bracket width [m/s]")
    ap.add_argument("--window", type=float, default=AttractorOptions().window_s, help="window length [s]")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", default=None, help="comma-separated seeds: one run per seed, its asymmetric start alone")
    ap.add_argument("--json", type=Path, default=None, help="write every result's to_dict() here")
    ap.add_argument("--record-state", type=float, default=None, metavar="SPEED",
                    help="print the hunting state carried to SPEED [m/s] (flange start, down-sweep, ramp) and stop")
    a = ap.parse_args(argv)
    model = get_model(a.model)
    preset = a.preset or ("dytsi" if a.model.startswith("cooperrider") else None)
    p = load_preset(preset, model=model)
    opts = AttractorOptions(window_s=a.window)
    print(f"machine: {machine()}; railhopf {rh.__version__}; {a.model} ({preset}), straight track")
    print(f"options: window {opts.window_s:g} s, refinement tests {opts.observe_windows} windows, sweep step "
          f"{opts.step_fraction:g} Vc, resolution {a.resolution:g} m/s, {a.workers} workers (threads)")
    # warm-up: the compiled kernels load from numba's cache once per process
    simulate(p, 40.0, model.lateral_state(1e-3), 0.01)
    if a.record_state is not None:
        print(json.dumps(record_state(p, opts, a.record_state)))
        return 0
    runs = [("starts small, flange, asymmetric:1", None)]
    if a.seeds:
        runs = [(f"start asymmetric:{s} alone", (f"asymmetric:{int(s)}",)) for s in a.seeds.split(",")]
    out = []
    for label, starts in runs:
        runner = make_runner("threads", a.workers)
        kw = {} if starts is None else {"starts": starts}
        c0, w0 = time.process_time(), time.perf_counter()
        try:
            r = nonlinear_critical_speed(p, resolution_ms=a.resolution, runner=runner, options=opts, **kw)
        finally:
            runner.close()
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
        lo, hi = r.bracket_ms
        low = r.lowest_attractor or {}
        print(f"\nrailhopf, {label}: {r.status.code}: {r.message}")
        print(f"  nonlinear critical speed {r.nonlinear_critical_speed_ms:.3f} m/s "
              f"({r.nonlinear_critical_speed_kmh:.2f} km/h), bracket [{lo:.4f}, {hi:.4f}] m/s (width {hi - lo:.3f})")
        print(f"  lowest attractor: {low.get('motion')}, amplitude {1e3 * (low.get('amplitude_m') or float('nan')):.3f} "
              f"mm, {low.get('frequency_hz') or float('nan'):.3f} Hz, flange clearance "
              f"{1e3 * (low.get('flange_clearance_m') or float('nan')):.3f} mm ({low.get('flange_surface')})")
        print(f"  cost: {wall:.1f} s wall, {cpu:.1f} s CPU (process), {r.cost['simulated_s']:.0f} s simulated in "
              f"{r.cost['n_tests']} tests; linear critical speed {r.linear_critical_speed_ms:.3f} m/s")
        out.append(r.to_dict())
    if a.model == "cooperrider-car" and preset == "dytsi":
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
