"""Benchmark against DYTSI: the Cooperrider car on straight track, DYTSI vs railhopf side by side.

DYTSI (DYnamics Train SImulator, D. Bigoni, DTU, LGPL-3.0-or-later) is a separate C++ program.
It is not part of railhopf and this script does not build it: build DYTSI yourself from its
public source (GitHub ``daniele-bigoni/dytsi``) following its own README, then give the path
of the executable you built:

    python benchmarks/bench_dytsi.py --dytsi /path/to/your/DYTSI [--vmin 96 --vmax 130 --step 2]
    python benchmarks/bench_dytsi.py            # railhopf only; DYTSI's side from dytsi_reference.json
    python benchmarks/bench_dytsi.py --curve [--dytsi /path/to/your/DYTSI --speeds 20,30,40 --record]
    python benchmarks/bench_dytsi.py --method RK45 --contact-damping 8.5e4   # railhopf's hunting-study setting
    python benchmarks/bench_dytsi.py --method RK45 --normal-contact constrained  # rigid normal contact

Protocol (DYTSI's published straight-track bifurcation input, restricted to the chosen speeds):
each speed is a fresh run of ``--duration`` s (default 10) from the all-zero state with the
leading wheelset of the leading bogie displaced laterally by 1e-4 m; DYTSI runs GSL's BDF with
abs 1e-8 / rel 1e-6 and stores every 0.01 s. The measure is max |y| of that wheelset over the
last ``--tail`` s (default 2) of the stored 0.01 s samples, for both programs (railhopf samples
on the same 0.01 s grid and runs over the span DYTSI actually integrates: its time loop adds one
0.01 s interval, so a 10 s input ends at t = 10.01 s). CPU time is the child process's user+sys
time for DYTSI (one process per speed: the RSGEO table is read and splined each time, ~0.1 s)
and ``time.process_time`` of each ``simulate`` call for railhopf (after one untimed warm-up call
that compiles the kernels).

Curve (``--curve``; DYTSI's inputBifurcation-Cooperrider-1600m.xml, R = 1600 m, cant
0.0733992 rad, one speed per run): from the zero state on straight track DYTSI enters the curve
in ``--entry`` s (default 20; curvature and cant ramped linearly, at the run's speed), then runs
``--duration`` s at constant curve. Its published input uses SDIRK; this script runs the same
input with BDF, the straight input's solver, at the same tolerances: SDIRK costs DYTSI 15x more
CPU here (a 5 s entry and 5 s at 35 m/s: 172 s against 11 s).
Compared: DYTSI's mean of every state over the last ``--tail`` s against railhopf's equilibrium
in the curve (a Newton solve, the quasi-static curving position), and, run for run, railhopf
from DYTSI's state at the end of its entry (railhopf has no curve transition) over the same
span: the leading wheelset's oscillation about its mean, max |y - mean(y)|, over the tail.
``--record`` writes DYTSI's numbers into dytsi_reference.json, which the tests read.

This script only writes DYTSI's XML input files (configuration) into a temporary folder, with
the wheel-rail table shipped in railhopf (``models/vehicle/data/RSGEO_1o40.dat``, DYTSI's table
unchanged), runs the given executable there and reads its ``output.dat``.

The railhopf half needs the built-in model ``cooperrider-car`` with its preset ``dytsi``; its
leading-wheelset lateral state is the model's ``lateral`` channel, and the initial state is
``model.lateral_state(1e-4)`` (as in DYTSI, the all-zero state is the equilibrium on straight track:
the vertical springs are preloaded).
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _cars import constrained_car  # benchmarks/, beside this script
from _machine import machine

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
REFERENCE = HERE / "dytsi_reference.json"
Y0 = 1e-4  # initial lateral offset of the leading wheelset [m]
DT_STORE = 0.01  # DYTSI's StoreFrequency [s]
#: railhopf's side: integrator and contact damping (main() sets them from the command line)
RAILHOPF = {"method": "DOP853", "contact_damping": 0.0, "normal_contact": "elastic"}
LL_Y = "Leading Bogie - Leading Wheelset[ID 3]::Y"  # DYTSI's output column of that wheelset's y

# DYTSI's straight-track bifurcation input (inputBifurcation-Cooperrider-straight.xml) with one
# speed, the output folder and the table path filled in; {V}, {T}, {NAME} are substituted.
_WHEELSET = """<{tag}><Y>{y}</Y><YDOT>0.0</YDOT><Z>0.0</Z><ZDOT>0.0</ZDOT><PSI>0.0</PSI><PSIDOT>0.0</PSIDOT>
<BETA>0.0</BETA><PHI>0.0</PHI><PHIDOT>0.0</PHIDOT></{tag}>"""
_BODY = """<{tag}><Y>0.0</Y><YDOT>0.0</YDOT><Z>0.0</Z><ZDOT>0.0</ZDOT><PSI>0.0</PSI><PSIDOT>0.0</PSIDOT>
<PHI>0.0</PHI><PHIDOT>0.0</PHIDOT><CHI>0.0</CHI><CHIDOT>0.0</CHIDOT></{tag}>"""
XML = """<?xml version="1.0" encoding="ISO-8859-1"?>
<input OutputFolder="./Output">
  <Bifurcation TestName="{NAME}">
    <Solver Name="{SOLVER}">
      <AbsPrecision>1e-8</AbsPrecision>
      <RelPrecision>1e-6</RelPrecision>
      <InitStepLength>1e-6</InitStepLength>
      <StoreFrequency>0.01</StoreFrequency>
      <JacStoreFrequency>10.0</JacStoreFrequency>
    </Solver>
    <Output><Format>TAB</Format><Plotting>GNUPlot</Plotting></Output>
    <Model>
      <CooperriderOrthogonalModel>
        <RSGEO_Path Interp="cspline">RSGEO.dat</RSGEO_Path>
        <r0>0.425</r0> <h1>0.0762</h1> <h2>1.5584</h2> <a>0.75</a>
        <l1>0.30</l1> <l2>0.30</l2> <l3>0.30</l3>
        <v1>0.6488</v1> <v2>0.30</v2> <v3>0.30</v3> <v4>0.3096</v4>
        <u1>7.5</u1> <u2>1.074</u2> <x1>0.349</x1>
        <s1>0.62</s1> <s2>0.6584</s2> <s3>0.68</s3> <s4>0.759</s4>
        <k1>1823000.0</k1> <k2>3646000.0</k2> <k3>3646000.0</k3>
        <k4>182300.0</k4> <k5>333300.0</k5> <k6>903350.0</k6>
        <D1>20000.0</D1> <D2>29200.0</D2> <D3>0.0</D3> <D4>0.0</D4> <D5>0.0</D5> <D6>166669.0</D6>
      </CooperriderOrthogonalModel>
    </Model>
    <TSpan><StartValue>0.0</StartValue><EndValue>{T}</EndValue></TSpan>
    <SpeedRange><StartValue>{V}</StartValue><EndValue>{V}</EndValue><StepSize>1.0</StepSize></SpeedRange>
    {TRACK}
    <StartingValues type="{SV}">
      <CarBody>
        {CB}
        <LeadingBogieFrame>
          {LBF}
          <LeadingWheelSet>{LL}</LeadingWheelSet>
          <TrailingWheelSet>{LT}</TrailingWheelSet>
        </LeadingBogieFrame>
        <TrailingBogieFrame>
          {TBF}
          <LeadingWheelSet>{TL}</LeadingWheelSet>
          <TrailingWheelSet>{TT}</TrailingWheelSet>
        </TrailingBogieFrame>
      </CarBody>
    </StartingValues>
  </Bifurcation>
</input>
"""


STRAIGHT = """<RadiusRange><StartValue>1e99</StartValue><EndValue>1e99</EndValue></RadiusRange>
    <Phi_seRange><StartValue>0.0</StartValue><EndValue>0.0</EndValue></Phi_seRange>"""
# DYTSI's curve input (inputBifurcation-Cooperrider-1600m.xml): from straight track at t = 0 the
# curvature 1/R and the cant grow linearly to their final values in {E} s, at the run's speed,
# before the TSpan at constant curve begins
CURVE = """<RadiusRange><StartValue>{R}</StartValue><EndValue>{R}</EndValue></RadiusRange>
    <TransientRadius type="lin"><StartValue>1e99</StartValue><EndValue>{R}</EndValue><TransientTime>{E}</TransientTime></TransientRadius>
    <Phi_seRange><StartValue>{PHI}</StartValue><EndValue>{PHI}</EndValue></Phi_seRange>
    <TransientPhi_se type="lin"><StartValue>0.0</StartValue><EndValue>{PHI}</EndValue><TransientTime>{E}</TransientTime></TransientPhi_se>"""


def dytsi_xml(speed: float, duration: float, name: str, track: str = STRAIGHT, y_ll: float = Y0,
              solver: str = "bdf") -> str:
    # type="all" starts every speed from the given state, which would drop a curve entry's final
    # state; with one speed per run, type="first" starts the TSpan from it
    return XML.format(
        NAME=name, V=f"{speed:.6g}", T=f"{duration:.6g}", TRACK=track, SOLVER=solver,
        SV="all" if track == STRAIGHT else "first",
        CB=_BODY.format(tag="CarBodyValues"), LBF=_BODY.format(tag="LeadingBogieFrameValues"),
        TBF=_BODY.format(tag="TrailingBogieFrameValues"),
        LL=_WHEELSET.format(tag="LLWheelSetValues", y=y_ll), LT=_WHEELSET.format(tag="LTWheelSetValues", y=0.0),
        TL=_WHEELSET.format(tag="TLWheelSetValues", y=0.0), TT=_WHEELSET.format(tag="TTWheelSetValues", y=0.0))


def speeds_of(args) -> list[float]:
    n = int(round((args.vmax - args.vmin) / args.step))
    return [round(args.vmin + k * args.step, 6) for k in range(n + 1)]


def tail_max(t: np.ndarray, y: np.ndarray, tail: float) -> float:
    sel = t >= t.max() - tail - 1e-9
    return float(np.max(np.abs(y[sel])))


# --- DYTSI -----------------------------------------------------------------------------------
def table_path() -> Path:
    p = ROOT / "src" / "railhopf" / "models" / "vehicle" / "data" / "RSGEO_1o40.dat"
    if not p.is_file():
        import railhopf

        p = Path(railhopf.__file__).parent / "models" / "vehicle" / "data" / "RSGEO_1o40.dat"
    return p


def read_table(path: Path) -> tuple[list, np.ndarray]:
    """(column names, rows) of a DYTSI output.dat."""
    with open(path) as f:
        header = [h.strip('"') for h in f.readline().rstrip("\n").split("\t") if h]
        rows = [[float(x) for x in line.split("\t") if x.strip()] for line in f if line.strip()]
    return header, np.asarray(rows)


def read_output(path: Path, tail: float) -> tuple[float, float]:
    """(max |y| of the leading wheelset over the last ``tail`` s, last stored time) of one run."""
    header, a = read_table(path)
    t, y = a[:, header.index("Time")], a[:, header.index(LL_Y)]
    return tail_max(t, y, tail), float(t.max())


def dytsi_workdir(exe: str, prefix: str) -> tuple[str, str]:
    """(the executable's absolute path, a new temporary folder holding the wheel-rail table)."""
    tmp = tempfile.mkdtemp(prefix=prefix)
    Path(tmp, "RSGEO.dat").write_bytes(table_path().read_bytes())
    return str(Path(exe).resolve()), tmp


def run_one(exe: str, tmp: str, name: str, xml: str, v: float) -> tuple[Path, float, str]:
    """Run DYTSI on one input in ``tmp``: (its output.dat, child CPU time [s], its stdout)."""
    Path(tmp, f"{name}.xml").write_text(xml)
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run([exe, "-T", "-nt", f"{name}.xml"], cwd=tmp, capture_output=True, text=True)
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    res = Path(tmp, "Output", name, "output.dat")
    if proc.returncode != 0 or not res.is_file():
        sys.exit(f"DYTSI failed at V = {v:g} m/s (exit {proc.returncode}); its output is in {tmp}")
    return res, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), proc.stdout


def run_dytsi(exe: str, speeds, duration: float, tail: float, keep: bool) -> dict:
    exe, tmp = dytsi_workdir(exe, "bench_dytsi_")
    out = {}
    for v in speeds:
        name = f"V{v:g}"
        res, cpu, stdout = run_one(exe, tmp, name, dytsi_xml(v, duration, name), v)
        ymax, t_end = read_output(res, tail)
        derailed = "Derailment detected" in stdout
        out[v] = {"max_abs_y_m": ymax, "cpu_s": cpu, "t_end_s": t_end, "derailed": derailed}
        print(f"  DYTSI     V = {v:6.1f} m/s  max|y| = {ymax:.4e} m  cpu {cpu:6.2f} s"
              + ("  (derailed)" if derailed else ""), flush=True)
        if not keep:
            shutil.rmtree(Path(tmp, "Output", name), ignore_errors=True)
    if keep:
        print(f"  DYTSI inputs and outputs kept in {tmp}")
    else:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


# --- railhopf --------------------------------------------------------------------------------
def railhopf_setup():
    sys.path.insert(0, str(ROOT / "src"))
    import railhopf as rh
    from railhopf.errors import ConfigError

    try:
        model = rh.get_model("cooperrider-car")
    except ConfigError:
        sys.exit("railhopf has no model 'cooperrider-car' registered (yet): the railhopf half of this benchmark "
                 f"needs it and its preset 'dytsi'. Available models: {', '.join(rh.available_models())}")
    if RAILHOPF["normal_contact"] == "constrained":
        model = rh.get_model(constrained_car())
    params = rh.load_preset("dytsi", model=model)
    if RAILHOPF["contact_damping"]:
        params = params.replace(D_contact=RAILHOPF["contact_damping"])
    return rh, model, params


def run_railhopf(speeds, durations: dict, tail: float, rtol: float, atol: float, start: str = "equilibrium",
                 sequential: bool = False) -> dict:
    """railhopf's half: each speed from the start state (or, ``sequential``, from the previous
    speed's final state, DYTSI's type="first")."""
    rh, model, params = railhopf_setup()
    from railhopf.simulation import IntegratorOptions, simulate

    opts = IntegratorOptions(rtol=rtol, atol=atol, save_dt=DT_STORE, method=RAILHOPF["method"])
    il = model.lateral_index
    print(f"  railhopf: model {model.name!r} ({model.dim} states), preset 'dytsi', lateral channel "
          f"{model.lateral!r}, rtol {rtol:g}, atol {atol:g}, {RAILHOPF['method']}, "
          f"D_contact {params.D_contact:g} N s/m, {RAILHOPF['normal_contact']} normal contact, start {start}"
          f"{', each speed from the previous final state' if sequential else ''}", flush=True)
    t = time.process_time()
    simulate(params, speeds[0], model.lateral_state(Y0), 0.05, options=opts)  # warm-up: compile or load
    print(f"  railhopf warm-up (compile / cache load): {time.process_time() - t:.2f} s cpu", flush=True)
    out = {}
    x_prev = None
    for v in speeds:
        c0 = time.process_time()
        if sequential and x_prev is not None:
            x0 = x_prev
        elif start == "equilibrium":
            # the same lateral disturbance from the model's equilibrium (5e-8 m below the zero state:
            # the table's static load is 0.1 % above the car's axle load); from the zero state the
            # 270 Hz wheel-rail modes ring at that amplitude and cost 3x the steps, without
            # changing max|y| (to 1e-5 relative at 100 m/s)
            x0 = model.equilibrium_state(params, v) + model.lateral_state(Y0)
        else:
            x0 = model.lateral_state(Y0)
        tr = simulate(params, v, x0, durations[v], options=opts)
        x_prev = tr.final_state
        cpu = time.process_time() - c0
        ymax = tail_max(tr.t_s, tr.states[:, il], tail)
        out[v] = {"max_abs_y_m": ymax, "cpu_s": cpu, "status": tr.status.name}
        print(f"  railhopf  V = {v:6.1f} m/s  max|y| = {ymax:.4e} m  cpu {cpu:7.3f} s  {tr.status.name}", flush=True)
    return out


# --- report ----------------------------------------------------------------------------------
def load_reference(speeds) -> tuple[dict, dict]:
    ref = json.loads(REFERENCE.read_text())
    rows = {float(r["speed_ms"]): r for r in ref["runs"]}
    missing = [v for v in speeds if v not in rows]
    if missing:
        print(f"note: {REFERENCE.name} has no DYTSI numbers at {', '.join(f'{v:g}' for v in missing)} m/s")
    return {v: {k: rows[v][k] for k in ("max_abs_y_m", "cpu_s", "t_end_s")} for v in speeds if v in rows}, ref


def report(speeds, dy: dict, rh_: dict, source: str):
    print()
    print(f"DYTSI numbers: {source}")
    print("| V [m/s] | DYTSI max\\|y\\| [m] | railhopf max\\|y\\| [m] | difference [m] | rel. diff | "
          "DYTSI cpu [s] | railhopf cpu [s] | DYTSI/railhopf |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    tot_d = tot_r = 0.0
    for v in speeds:
        d, r = dy.get(v), rh_.get(v)
        yd = d["max_abs_y_m"] if d else float("nan")
        yr = r["max_abs_y_m"] if r else float("nan")
        cd = d["cpu_s"] if d else float("nan")
        cr = r["cpu_s"] if r else float("nan")
        if d and r:
            tot_d += cd
            tot_r += cr
        rel = (yr - yd) / yd if yd else float("nan")
        ratio = cd / cr if cr else float("nan")
        print(f"| {v:g} | {yd:.4e} | {yr:.4e} | {yr - yd:+.3e} | {rel:+.2%} | {cd:.2f} | {cr:.2f} | {ratio:.2f} |")
    if tot_r > 0:
        print(f"\ntotal cpu over the common speeds: DYTSI {tot_d:.1f} s, railhopf {tot_r:.1f} s, "
              f"speed ratio DYTSI/railhopf = {tot_d / tot_r:.2f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dytsi", help="path to a DYTSI executable you built from its public source (optional)")
    ap.add_argument("--vmin", type=float, default=96.0)
    ap.add_argument("--vmax", type=float, default=130.0)
    ap.add_argument("--step", type=float, default=2.0)
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time per speed [s] (default 10)")
    ap.add_argument("--tail", type=float, default=2.0, help="max|y| over the last TAIL s (default 2)")
    ap.add_argument("--rtol", type=float, default=1e-6, help="railhopf rtol (default 1e-6, DYTSI's)")
    ap.add_argument("--atol", type=float, default=1e-8, help="railhopf atol (default 1e-8, DYTSI's)")
    ap.add_argument("--method", choices=("DOP853", "RK45"), default="DOP853", help="railhopf's integrator (default DOP853)")
    ap.add_argument("--contact-damping", type=float, default=0.0,
                    help="railhopf's D_contact [N s/m per wheel] (default 0: DYTSI's undamped contact; 8.5e4: ~5 %% on the bounce)")
    ap.add_argument("--normal-contact", choices=("elastic", "constrained"), default="elastic",
                    help="railhopf's normal contact (default elastic: DYTSI's; constrained: rigid, the wheelsets "
                         "without bounce and roll)")
    ap.add_argument("--dytsi-only", action="store_true", help="run only the DYTSI half (needs --dytsi)")
    ap.add_argument("--keep", action="store_true", help="keep DYTSI's temporary inputs and outputs")
    ap.add_argument("--start", choices=("equilibrium", "zero"), default="equilibrium",
                    help="railhopf's start: the 1e-4 m disturbance added to its equilibrium (default) or to the "
                         "zero state as DYTSI does")
    ap.add_argument("--down", action="store_true",
                    help="down-sweep from --vmax to --vmin, each speed from the previous one's final state, against "
                         "DYTSI's recorded down-sweep (130 -> 40 m/s); shows the nonlinear critical speed")
    ap.add_argument("--curve", action="store_true",
                    help="the 1600 m curve with cant, DYTSI's curve input one speed per run (give --speeds): "
                         "quasi-static curving against railhopf's equilibrium, and the run from the end of DYTSI's "
                         "curve entry side by side")
    ap.add_argument("--speeds", help="comma-separated speeds [m/s] (with --curve; default: the recorded ones)")
    ap.add_argument("--entry", type=float, default=20.0, help="with --curve: time to enter the curve [s] (default 20)")
    ap.add_argument("--record", action="store_true",
                    help=f"with --curve and --dytsi: write DYTSI's curve numbers into {REFERENCE.name}")
    args = ap.parse_args(argv)
    RAILHOPF.update(method=args.method, contact_damping=args.contact_damping, normal_contact=args.normal_contact)
    if args.step <= 0 or args.vmax < args.vmin:
        ap.error("need --step > 0 and --vmax >= --vmin")
    speeds = speeds_of(args)
    if args.curve:
        if args.speeds:
            try:
                speeds = [float(s) for s in args.speeds.split(",")]
            except ValueError:
                ap.error(f"--speeds {args.speeds!r}: give comma-separated speeds in m/s, e.g. 20,26,30")
        else:
            speeds = [float(r["speed_ms"]) for r in json.loads(REFERENCE.read_text()).get("curve", {}).get("runs", [])]
        if not speeds or min(speeds) <= 0:
            ap.error("--curve needs --speeds, positive speeds in m/s")
        if args.record and not args.dytsi:
            ap.error("--record needs --dytsi")
        return curve(args, speeds)
    if args.down:
        return down_sweep(args, speeds[::-1])
    print(f"machine: {machine()}; speeds {speeds[0]:g}..{speeds[-1]:g} m/s step {args.step:g}, "
          f"{args.duration:g} s each, max|y| over the last {args.tail:g} s")

    if args.dytsi:
        dy = run_dytsi(args.dytsi, speeds, args.duration, args.tail, args.keep)
        source = f"measured now with {args.dytsi}"
    else:
        if args.dytsi_only:
            ap.error("--dytsi-only needs --dytsi")
        if args.duration != 10.0 or args.tail != 2.0:
            ap.error(f"{REFERENCE.name} holds 10 s runs measured over the last 2 s: give --dytsi to compare other "
                     "--duration / --tail values")
        dy, ref = load_reference(speeds)
        source = (f"recorded in {REFERENCE.name} (DYTSI commit {ref['dytsi_commit'][:12]}, {ref['machine']}, "
                  f"{ref['date']})")
    # the span DYTSI integrated (t_end of its output, 10.01 s for a 10 s input); without a DYTSI
    # number at a speed, the same one extra 0.01 s interval
    durations = {v: dy[v]["t_end_s"] if v in dy else args.duration + DT_STORE for v in speeds}
    rh_ = {} if args.dytsi_only else run_railhopf(speeds, durations, args.tail, args.rtol, args.atol, args.start)
    report(speeds, dy, rh_, source)


def down_sweep(args, speeds):
    ref = json.loads(REFERENCE.read_text())["down_sweep"]
    rows = {float(r["speed_ms"]): r for r in ref["runs"]}
    print(f"machine: {machine()}; down-sweep {speeds[0]:g} -> {speeds[-1]:g} m/s, {args.duration:g} s each, "
          f"each speed from the previous final state; DYTSI: recorded ({ref['protocol']})")
    durations = {v: args.duration + DT_STORE for v in speeds}
    rh_ = run_railhopf(speeds, durations, args.tail, args.rtol, args.atol, args.start, sequential=True)
    dy = {v: {"max_abs_y_m": rows[v]["max_abs_y_m"], "cpu_s": rows[v]["cpu_s"]} for v in speeds if v in rows}
    report(speeds, dy, rh_, "recorded down-sweep in " + REFERENCE.name)
    hunting = [v for v in speeds if rh_[v]["max_abs_y_m"] > 1e-3]
    if hunting:
        print(f"\nrailhopf: lowest speed still hunting {min(hunting):g} m/s; DYTSI: "
              f"{ref.get('nonlinear_critical_speed_ms', float('nan')):g} m/s ({ref.get('nonlinear_critical_speed_note', '')})")


# --- the 1600 m curve ------------------------------------------------------------------------
CURVE_RADIUS = 1600.0  # [m], DYTSI's curve input
CURVE_CANT = 0.073399221302151  # [rad], DYTSI's curve input (110 mm)
# DYTSI's output names its bodies; railhopf's cooperrider-car names them car, frame1/2, ws1..4
# (the same order, the same sign conventions: the curve's equilibria agree state by state)
_DYTSI_BODY = {"car": "Car Body[ID 0]", "frame1": "Leading Bogie Frame[ID 1]",
               "frame2": "Trailing Bogie Frame[ID 2]", "ws1": "Leading Bogie - Leading Wheelset[ID 3]",
               "ws2": "Leading Bogie - Trailing Wheelset[ID 4]", "ws3": "Trailing Bogie - Leading Wheelset[ID 5]",
               "ws4": "Trailing Bogie - Trailing Wheelset[ID 6]"}
_DYTSI_COORD = {"y": "Y", "yd": "YDOT", "z": "Z", "zd": "ZDOT", "phi": "PHI", "phid": "PHIDOT", "chi": "CHI",
                "chid": "CHIDOT", "psi": "PSI", "psid": "PSIDOT", "beta": "BETA"}
# the curving states compared with the equilibrium: each wheelset's and frame's lateral
# displacement and yaw
CURVING = tuple(f"{b}.{q}" for b in ("ws1", "ws2", "ws3", "ws4", "frame1", "frame2") for q in ("y", "psi"))


def dytsi_column(state: str) -> str:
    body, coord = state.split(".")
    return f"{_DYTSI_BODY[body]}::{_DYTSI_COORD[coord]}"


def curve_measures(t: np.ndarray, states: np.ndarray, names, tail: float) -> dict:
    """What both programs report of one constant-curve run: the mean of every position state over
    the last ``tail`` s (the quasi-static curving position, if the motion has settled) and the
    leading wheelset's oscillation about its mean there, max |y - mean(y)|."""
    sel = t >= t.max() - tail - 1e-9
    mean = {n: float(states[sel, k].mean()) for k, n in enumerate(names) if not n.endswith("d")}
    y = states[sel, list(names).index("ws1.y")]
    return {"mean": mean, "ws1_osc_m": float(np.abs(y - y.mean()).max()), "t_end_s": float(t.max())}


def run_dytsi_curve(exe: str, speeds, entry: float, duration: float, tail: float, names) -> dict:
    """DYTSI's curve input, one fresh run per speed: from the zero state on straight track the
    curve is entered in ``entry`` s at that speed, then ``duration`` s at constant curve."""
    exe, tmp = dytsi_workdir(exe, "bench_dytsi_curve_")
    track = CURVE.format(R=f"{CURVE_RADIUS:.10g}", PHI=f"{CURVE_CANT:.15g}", E=f"{entry:.6g}")
    out = {}
    for v in speeds:
        name = f"C{v:g}"
        res, cpu, stdout = run_one(exe, tmp, name, dytsi_xml(v, duration, name, track=track, y_ll=0.0), v)
        if "Derailment detected" in stdout:
            sys.exit(f"DYTSI derailed at V = {v:g} m/s; its output is in {tmp}")
        header, a = read_table(res)
        run = a[a[:, header.index("Index")] == 1]  # index 0 is the curve entry
        cols = [header.index(dytsi_column(n)) for n in names]
        m = curve_measures(run[:, header.index("Time")], run[:, cols], names, tail)
        # the entry's final state, as DYTSI prints it (10 digits): the start of both runs
        m.update(entry_state=dict(zip(names, (float(x) for x in run[0, cols]))), cpu_s=cpu, speed_ms=v)
        out[v] = m
        print(f"  DYTSI     V = {v:5.1f} m/s  ws1.y mean {m['mean']['ws1.y'] * 1e3:.6f} mm  "
              f"osc {m['ws1_osc_m']:.3e} m  cpu {cpu:6.2f} s", flush=True)
        shutil.rmtree(Path(tmp, "Output", name), ignore_errors=True)
    shutil.rmtree(tmp, ignore_errors=True)
    return out


def curve(args, speeds):
    rh, model, params = railhopf_setup()
    from railhopf.models.vehicle import cant_deficiency
    from railhopf.simulation import IntegratorOptions, simulate

    names = model.state_names
    pc = params.replace(curve_radius=CURVE_RADIUS, cant=CURVE_CANT)
    print(f"machine: {machine()}; 1600 m curve, cant {CURVE_CANT:.6f} rad, speeds {speeds[0]:g}..{speeds[-1]:g} "
          f"m/s; DYTSI: entry {args.entry:g} s, then {args.duration:g} s, BDF abs 1e-8 / rel 1e-6; means and ws1's "
          f"oscillation over the last {args.tail:g} s")
    if args.dytsi:
        dy = run_dytsi_curve(args.dytsi, speeds, args.entry, args.duration, args.tail, names)
        source = f"measured now with {args.dytsi}"
        if args.record:
            ref = json.loads(REFERENCE.read_text())
            ref["curve"] = {
                "protocol": (f"DYTSI's curve input inputBifurcation-Cooperrider-1600m.xml (R = {CURVE_RADIUS:g} m, "
                             f"cant {CURVE_CANT!r} rad; with GSL msbdf abs 1e-8 / rel 1e-6 in place of its sdirkNT1, 15x slower here; 0.01 s samples), one fresh "
                             f"run per speed: from the zero state the curvature and the cant ramp linearly from "
                             f"straight track in {args.entry:g} s at that speed, then {args.duration:g} s at constant "
                             f"curve; mean of every position state and max |y - mean(y)| of the leading wheelset "
                             f"over the last {args.tail:g} s; entry_state is the state at the end of the entry as "
                             f"DYTSI prints it (10 digits), in railhopf's state names"),
                "entry_s": args.entry, "duration_s": args.duration, "tail_s": args.tail,
                "radius_m": CURVE_RADIUS, "cant_rad": CURVE_CANT, "machine": machine(),
                "date": time.strftime("%Y-%m-%d"),
                "runs": [dy[v] for v in speeds]}
            REFERENCE.write_text(json.dumps(ref, indent=1) + "\n")
            print(f"  recorded in {REFERENCE.name}")
    else:
        ref = json.loads(REFERENCE.read_text()).get("curve")
        if ref is None:
            sys.exit(f"{REFERENCE.name} has no curve runs: give --dytsi")
        rows = {float(r["speed_ms"]): r for r in ref["runs"]}
        dy = {v: rows[v] for v in speeds if v in rows}
        source = f"recorded in {REFERENCE.name} ({ref['machine']}, {ref['date']}; {ref['protocol']})"
    opts = IntegratorOptions(rtol=args.rtol, atol=args.atol, save_dt=DT_STORE, method=RAILHOPF["method"])
    simulate(pc, speeds[0], model.equilibrium_state(pc, speeds[0]), 0.05, options=opts)  # warm-up
    print()
    print(f"DYTSI numbers: {source}")
    print("| V [m/s] | cant deficiency [m/s²] | ws1.y DYTSI mean [mm] | ws1.y railhopf equilibrium [mm] | "
          "curving states: max \\|diff\\| / max \\|value\\| | ws1 osc DYTSI [m] | ws1 osc railhopf [m] | "
          "DYTSI cpu [s] | railhopf cpu [s] |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for v in speeds:
        if v not in dy:
            print(f"| {v:g} | no DYTSI run |")
            continue
        d = dy[v]
        xe = model.equilibrium_state(pc, v)
        eq = dict(zip(names, xe))
        # each difference against the largest value of its coordinate (y or psi) over the bodies
        scale = {q: max(abs(d["mean"][n]) for n in CURVING if n.endswith(q)) for q in (".y", ".psi")}
        worst = max(abs(d["mean"][n] - eq[n]) / scale[n[n.index("."):]] for n in CURVING)
        c0 = time.process_time()
        x0 = np.array([d["entry_state"][n] for n in names])
        tr = simulate(pc, v, x0, d["t_end_s"], options=opts)
        cpu = time.process_time() - c0
        if not tr.status.ok:
            print(f"| {v:g} | railhopf's run from DYTSI's entry state: {tr.status.name}: {tr.message} |")
            continue
        r = curve_measures(tr.t_s, tr.states, names, args.tail)
        print(f"| {v:g} | {cant_deficiency(v, CURVE_RADIUS, CURVE_CANT):+.3f} | {d['mean']['ws1.y'] * 1e3:.6f} | "
              f"{eq['ws1.y'] * 1e3:.6f} | {worst:.1e} | {d['ws1_osc_m']:.3e} | {r['ws1_osc_m']:.3e} "
              f"({tr.status.name}) | {d['cpu_s']:.1f} | {cpu:.2f} |", flush=True)


if __name__ == "__main__":
    main()
