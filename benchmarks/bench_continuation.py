"""Benchmark: the survey2012 branch of hunting cycles, from the Hopf point to 260 km/h.

Ours (single shooting on the exact nonsmooth model + pseudo-arclength, railhopf.continuation)
vs AUTO-07p (orthogonal collocation on a smoothed model, benchmarks/auto07p/) in one run on the
same machine:

1. our branch ``continue_hunting(params, vmin=100 km/h, vmax=260 km/h, start='hopf')``, timed
   ``--repeats`` times after a warm-up (numba cache), minimum reported;
2. AUTO-07p: the model is compiled once (timed separately), then for every smoothing level s of
   ``--auto-s`` (flange smoothing width ey = s * delta, damper smoothing width ev = s * 0.2 m/s, see
   auto07p/wheelset.f90) the equilibrium branch from 100 km/h with its Hopf point (HB) and the
   periodic branch from the HB to 260 km/h with its fold (LP): the smoothing study;
3. AUTO-07p timed ``--repeats`` times at the finest s that converged (LP found and 260 km/h
   reached), minimum reported; both times, both fold speeds, the ratio.

AUTO-07p runs single-threaded (OMP_NUM_THREADS=1): Debian builds it with OpenMP, and on this
2-core machine shared with other jobs two threads made its cycle runs 20-30 times slower
(busy-waiting threads); our code is single-threaded too.

When ``auto-07p`` (Debian package auto-07p) or ``gfortran`` (AUTO compiles each model) is missing,
the AUTO part is skipped with a message: ``apt-get install auto-07p gfortran``.

Optional cross-checks:
``--smoothing 1e-2,1e-3``  continue AUTO's *smoothed* model with our own shooting code (scipy
    DOP853 flows, slow) to show that, for the same s, both codes find the same fold;
``--sweep``  brute-force down-sweep in speed by simulation.

Usage:  python benchmarks/bench_continuation.py [--auto-s 1e-1,...,1e-6] [--ntst 200]
        [--ncol 4] [--repeats 3] [--smoothing 1e-2] [--sweep]
Prints times [s] and fold speeds [km/h]; docs/benchmarks.md ("Continuation") quotes its output.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from _machine import machine  # benchmarks/, beside this script

import railhopf as rh
from railhopf.continuation import continue_hunting, nonlinear_critical_speed
from railhopf.continuation.problem import cycle_problem
from railhopf.continuation.shooting import IntegratorSettings, integrate

HERE = Path(__file__).resolve().parent
AUTO_FILES = ("wheelset.f90", "c.wheelset.eq", "c.wheelset.po", "wheelset.auto")
VMIN, VMAX = 100 / 3.6, 260 / 3.6
VD = 0.2  # damper-velocity scale of the smoothing [m/s]: b*psid at the fold is 0.217 m/s
DEFAULT_S = "1e-1,3e-2,1e-2,3e-3,1e-3,1e-4,1e-5,1e-6"


# --- ours ------------------------------------------------------------------------------------
def ours(params, repeats):
    continue_hunting(params, vmin=VMIN, vmax=VMAX, start="hopf")  # compile / load the numba cache
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        br = continue_hunting(params, vmin=VMIN, vmax=VMAX, start="hopf")
        times.append(time.perf_counter() - t0)
    return br, times


def ours_fold(params, repeats):
    """The nonlinear critical speed alone (continuation/fold.py), after a warm-up."""
    nonlinear_critical_speed(params, vmin=VMIN, vmax=VMAX)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = nonlinear_critical_speed(params, vmin=VMIN, vmax=VMAX)
        times.append(time.perf_counter() - t0)
    return r, times


# --- AUTO-07p --------------------------------------------------------------------------------
def auto_available():
    """(auto-07p executable or None, gfortran or None)."""
    return shutil.which("auto-07p"), shutil.which("gfortran")


def read_b(path):
    """Rows (pt, ty, lab, [PAR(1), ...]) of an AUTO b-file (11 significant digits)."""
    rows = []
    for line in Path(path).read_text().splitlines():
        t = line.split()
        if len(t) < 5 or t[0] == "0":
            continue
        try:
            rows.append((int(t[1]), int(t[2]), int(t[3]), [float(v.replace("D", "E")) for v in t[4:]]))
        except ValueError:
            continue
    return rows


# AUTO's point types in the b-file: HB = 3, LP of cycles = 5, UZ/end = -4 (UZSTOP), MX = -9
TY_HB, TY_LP_PO, TY_UZ, TY_MX = 3, 5, -4, -9


class AutoRunner:
    """A scratch copy of benchmarks/auto07p/ in which AUTO-07p compiles the model once."""

    def __init__(self, ntst, ncol, dsmax=0.5):
        self.tmp = tempfile.TemporaryDirectory(prefix="railhopf_auto_")
        self.dir = Path(self.tmp.name)
        for f in AUTO_FILES:
            shutil.copy(HERE / "auto07p" / f, self.dir)
        self.ntst, self.ncol, self.dsmax = ntst, ncol, dsmax

    def close(self):
        self.tmp.cleanup()

    def run(self, s_list, repeat=1):
        """Run wheelset.auto; returns (wall time of the whole call [s], list of result dicts)."""
        env = dict(os.environ, OMP_NUM_THREADS="1", RAILHOPF_AUTO_S=",".join(repr(s) for s in s_list),
                   RAILHOPF_AUTO_VD=repr(VD), RAILHOPF_AUTO_NTST=str(self.ntst), RAILHOPF_AUTO_NCOL=str(self.ncol),
                   RAILHOPF_AUTO_DSMAX=repr(self.dsmax), RAILHOPF_AUTO_REPEAT=str(repeat))
        t0 = time.perf_counter()
        out = subprocess.run(["auto-07p", "wheelset.auto"], cwd=self.dir, env=env, capture_output=True, text=True,
                             timeout=1800)
        wall = time.perf_counter() - t0
        totals = [float(v) for v in re.findall(r"Total Time\s+([-+0-9.Ee]+)", out.stdout)]
        results = []
        for line in re.findall(r"^RESULT (.*)$", out.stdout, re.M):
            kv = dict(item.split("=", 1) for item in line.split())
            r = {"s": float(kv["s"])}
            if "b" not in kv:
                r.update(status=kv.get("status", "failed"))
                results.append(r)
                continue
            eq, po = read_b(self.dir / kv["eq"]), read_b(self.dir / kv["b"])
            hb = [v[0] for _, ty, _, v in eq if ty == TY_HB]
            lp = [v for _, ty, _, v in po if ty == TY_LP_PO]
            end = po[-1] if po else None
            reached = end is not None and end[1] == TY_UZ and abs(end[3][0] - VMAX) < 1e-6
            r.update(t_eq_s=float(kv["t_eq_s"]), t_po_s=float(kv["t_po_s"]), n_points=len(po),
                     hopf_ms=hb[0] if hb else float("nan"),
                     fold_ms=min(v[0] for v in lp) if lp else float("nan"),
                     fold_ymax_m=min(lp, key=lambda v: v[0])[-1] if lp else float("nan"),
                     min_speed_ms=min(v[0] for *_, v in po) if po else float("nan"),
                     reached_vmax=reached,
                     status="ok" if (lp and reached) else ("MX (no convergence)" if end and end[1] == TY_MX
                                                           else "no fold / did not reach 260 km/h"))
            results.append(r)
        # AUTO's own time report of the two runs of each level (Fortran only: no Python, no file
        # I/O); only attributable when every level made both runs
        paired = len(totals) == 2 * len(results)
        for k, r in enumerate(results):
            r["auto_total_s"] = sum(totals[2 * k:2 * k + 2]) if paired else float("nan")
        if not results:
            raise RuntimeError("AUTO-07p produced no result:\n" + out.stdout[-3000:] + out.stderr[-3000:])
        return wall, results


# --- cross-check: AUTO's smoothed model continued by our shooting ------------------------------
def smoothed_problem(params, s):
    """survey2012 with the dead zone and |v| smoothed exactly as in auto07p/wheelset.f90 (level s),
    as a CycleProblem with a Python vector field and Jacobian, plus a scipy flow for it."""
    import dataclasses

    from railhopf.continuation.problem import CycleProblem
    from railhopf.models.wheelset import kernels as K

    base = cycle_problem(params)
    m, iz, b, kr, dl = params.m_w, params.I_wz, params.b, params.Kr, params.delta
    c1, c2, c3, c4 = params.C1, params.C2, params.C3, params.C4
    ey, ev = s * dl, s * VD
    k0 = kr * (1 - dl / np.hypot(dl, ey))

    def ft_s(y):
        a1, a2 = np.hypot(y - dl, ey), np.hypot(y + dl, ey)
        return (0.5 * kr * ((y - dl) + a1) + 0.5 * kr * ((y + dl) - a2) - k0 * y,
                0.5 * kr * (1 + (y - dl) / a1) + 0.5 * kr * (1 - (y + dl) / a2) - k0)

    def fd_s(v):
        v2 = v * v
        s2 = v2 + ev * ev
        rs = np.sqrt(s2)
        f = c1 * v + c2 * v * v2 / rs + c3 * v * v2 + c4 * v * v2 * v2 / rs
        df = (c1 + c2 * (2 * v2 * v2 + 3 * v2 * ev * ev) / (s2 * rs) + 3 * c3 * v2
              + c4 * (4 * v2 ** 3 + 5 * v2 * v2 * ev * ev) / (s2 * rs))
        return f, df

    @dataclasses.dataclass(frozen=True, eq=False)
    class Smoothed(CycleProblem):
        def vector_field(self, x, lam):
            out = CycleProblem.vector_field(self, x, lam)
            ft, _ = ft_s(x[0])
            fd, _ = fd_s(b * x[3])
            out[1] += (K.flange_force(x[0], kr, dl) - ft) / m
            out[3] += 2 * b * (K.yaw_damper_force(b * x[3], c1, c2, c3, c4) - fd) / iz
            return out

        def jacobian(self, x, lam):
            J = CycleProblem.jacobian(self, x, lam)
            _, dft = ft_s(x[0])
            _, dfd = fd_s(b * x[3])
            kt = kr if abs(x[0]) > dl else 0.0
            J[1, 0] += (kt - dft) / m
            J[3, 3] += 2 * b * b * (K.yaw_damper_slope(b * x[3], c1, c2, c3, c4) - dfd) / iz
            return J

    prob = Smoothed(**{f.name: getattr(base, f.name) for f in dataclasses.fields(CycleProblem)})

    def flow(model, x0, T, V, p, rtol, atol, h0, hmax, max_steps, switching, variational):
        from scipy.integrate import solve_ivp

        d = 4
        fv = np.empty(d)

        def aug(t, z):
            x = z[:d]
            out = np.empty_like(z)
            out[:d] = prob.vector_field(x, V)
            if variational:
                J = prob.jacobian(x, V)
                K.wheelset_dfdV(x, V, p, fv)  # the smoothed terms do not depend on V
                out[d:d + 16] = (J @ z[d:d + 16].reshape(d, d)).ravel()
                out[d + 16:] = J @ z[d + 16:] + fv
            return out

        z0 = np.concatenate([x0, np.eye(d).ravel(), np.zeros(d)]) if variational else np.array(x0, float)
        ev_ = lambda t, z: z[1]  # noqa: E731  (extrema of y)
        sol = solve_ivp(aug, (0, T), z0, method="DOP853", rtol=max(rtol, 1e-11), atol=atol, events=ev_)
        z = sol.y[:, -1]
        ys = np.concatenate([[x0[0], z[0]], [e[0] for e in sol.y_events[0]]])
        Phi = z[d:d + 16].reshape(d, d) if variational else np.full((d, d), np.nan)
        s_ = z[d + 16:] if variational else np.full(d, np.nan)
        tail = np.array([[ys.max(), ys.min()], [np.nan, np.nan]])  # the yaw channel's extremes are not needed
        return (0 if sol.status == 0 else 1, z[:d], Phi, s_, ys.max(), ys.min(), sol.t.size, 0, sol.nfev, 0, tail)

    return prob, flow


def smoothing_study_ours(params, s_list, auto_rows):
    """Fold of AUTO's smoothed model found by our shooting (scipy flows), next to AUTO's."""
    from railhopf.continuation import ContinuationOptions, continue_cycles

    auto_fold = {r["s"]: r.get("fold_ms", float("nan")) for r in auto_rows}
    for s in s_list:
        prob, flow = smoothed_problem(params, s)
        t0 = time.perf_counter()
        br = continue_cycles(prob.with_flow(flow), vmin=VMIN, vmax=165 / 3.6,
                             options=ContinuationOptions(detect=("fold",)))
        dt = time.perf_counter() - t0
        f = min((p.speed_kmh for p in br.folds), default=float("nan"))
        fa = auto_fold.get(s, float("nan")) * 3.6
        print(f"  smoothed model s={s:g} by our shooting (scipy DOP853): Hopf {br.hopf.value * 3.6:.6f} km/h, "
              f"fold {f:.6f} km/h; AUTO-07p {fa:.6f} km/h (difference {f - fa:+.2e} km/h); "
              f"{dt:.1f} s [{br.status.code}]")


def down_sweep(params, v_start_kmh=158.0, v_end_kmh=155.0, dv_kmh=0.02, settle_s=20.0):
    """Brute force: lower the speed in steps of dv, simulate settle_s at each from the previous
    end state, and report the last speed at which the cycle still touches the flange."""
    pr = cycle_problem(params)
    st = IntegratorSettings(rtol=1e-9, atol=1e-12)
    x = np.array([0.012, 0.0, 0.0, 0.0])
    t0 = time.perf_counter()
    last_alive = float("nan")
    for kmh in np.arange(v_start_kmh, v_end_kmh - 1e-9, -dv_kmh):
        ok, x, _, _ = integrate(pr, x, settle_s, kmh / 3.6, st)
        ok, _, ymax, ymin = integrate(pr, x, 0.5, kmh / 3.6, st)
        if max(abs(ymax), abs(ymin)) > params.delta:
            last_alive = kmh
        else:
            break
    return last_alive, time.perf_counter() - t0


def time_auto(runner, s, repeats):
    """Minimum over ``repeats`` of AUTO's (equilibrium + cycle) run() wall times at level s."""
    _, rep = runner.run([s], repeat=repeats)
    ok = [r for r in rep if r.get("status") == "ok"]
    if not ok:
        return None
    return {"t_wall": [r["t_eq_s"] + r["t_po_s"] for r in rep], "t_cpu": [r["auto_total_s"] for r in rep],
            "fold_kmh": ok[0]["fold_ms"] * 3.6, "n_points": ok[0]["n_points"]}


def run_auto(a, params, f_o, t_o):
    """AUTO-07p: smoothing study at the reference mesh, then the two timed configurations."""
    s_list = [float(v) for v in a.auto_s.split(",")]
    runner = AutoRunner(a.ntst, a.ncol, a.dsmax)
    try:
        t_compile, _ = runner.run([s_list[0]])  # the first call compiles wheelset.f90 (make)
        print(f"AUTO-07p: compile + first run {t_compile:.2f} s (once; excluded from the timings); "
              f"reference mesh NTST={a.ntst}, NCOL={a.ncol}, DSMAX={a.dsmax:g}, OMP_NUM_THREADS=1")
        _, rows = runner.run(s_list)
        print(f"AUTO-07p smoothing study (ey = s*{params.delta:g} m, ev = s*{VD:g} m/s); ours: fold {f_o:.6f} km/h")
        print(f"  {'s':>7} {'Hopf [m/s]':>12} {'fold [km/h]':>12} {'AUTO-ours [km/h]':>17} {'[%]':>10} "
              f"{'max y [mm]':>10} {'points':>6} {'t [s]':>6}  status")
        for r in rows:
            if "fold_ms" not in r:
                print(f"  {r['s']:7.0e}  {r['status']}")
                continue
            fa = r["fold_ms"] * 3.6
            print(f"  {r['s']:7.0e} {r['hopf_ms']:12.6f} {fa:12.6f} {fa - f_o:+17.2e} "
                  f"{(fa - f_o) / f_o * 100:+10.1e} {r['fold_ymax_m'] * 1e3:10.5f} {r['n_points']:6d} "
                  f"{r['t_eq_s'] + r['t_po_s']:6.2f}  {r['status']}")
        good = [r for r in rows if r.get("status") == "ok"]
        if not good:
            print("AUTO-07p: no smoothing level converged; no timing comparison")
            return rows
        fine = min(good, key=lambda r: r["s"])
        configs = [(f"reference mesh, finest converged s={fine['s']:g}", runner, fine["s"])]
        fast = AutoRunner(a.fast_ntst, a.ncol, a.fast_dsmax)
        try:
            fast.run([a.fast_s])  # compile in its own scratch copy
            configs.append((f"coarse mesh NTST={a.fast_ntst}, DSMAX={a.fast_dsmax:g}, s={a.fast_s:g}", fast, a.fast_s))
            for label, rn, s in configs:
                res = time_auto(rn, s, a.repeats)
                if res is None:
                    print(f"AUTO-07p ({label}): did not converge")
                    continue
                t_a, t_c, fa = min(res["t_wall"]), min(res["t_cpu"]), res["fold_kmh"]
                print(f"AUTO-07p ({label}): {res['n_points']} points, times {', '.join(f'{t:.3f}' for t in res['t_wall'])} s"
                      f" (equilibrium + cycles, its run() calls), min {t_a:.3f} s; Fortran 'Total Time' min {t_c:.3f} s")
                print(f"SUMMARY [{label}] fold: ours {f_o:.6f} km/h, AUTO-07p {fa:.6f} km/h, ours - AUTO "
                      f"{(f_o - fa) / fa * 100:+.1e} % (target |.| < 0.1 %); time: ours {t_o:.3f} s, AUTO-07p "
                      f"{t_a:.3f} s, AUTO/ours = {t_a / t_o:.2f}")
        finally:
            fast.close()
    finally:
        runner.close()
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--auto-s", default=DEFAULT_S, help="AUTO smoothing levels s (ey = s*delta, ev = s*0.2 m/s)")
    ap.add_argument("--ntst", type=int, default=200, help="AUTO mesh intervals of the cycle run")
    ap.add_argument("--ncol", type=int, default=4, help="AUTO collocation points per interval")
    ap.add_argument("--dsmax", type=float, default=0.5, help="AUTO maximum step of the cycle run")
    ap.add_argument("--fast-ntst", type=int, default=20, help="coarse AUTO mesh for the second timing")
    ap.add_argument("--fast-dsmax", type=float, default=2.0, help="AUTO maximum step for the second timing")
    ap.add_argument("--fast-s", type=float, default=1e-4, help="smoothing level for the second timing")
    ap.add_argument("--repeats", type=int, default=3, help="timing repeats (minimum reported)")
    ap.add_argument("--smoothing", default="", help="also continue AUTO's smoothed model with our shooting, e.g. 1e-2")
    ap.add_argument("--sweep", action="store_true", help="also run the brute-force down-sweep")
    a = ap.parse_args()
    params = rh.load_preset("survey2012")
    print(f"machine: {machine()}")
    print("branch: survey2012, equilibrium from 100 km/h, cycles from the Hopf point to 260 km/h")

    br, t_ours = ours(params, a.repeats)
    fold = br.folds[0]
    t_o = min(t_ours)
    print(f"ours: {br.values.size} cycles, {br.stats['n_newton_iterations']} Newton iterations, status "
          f"{br.status.code}; times {', '.join(f'{t:.3f}' for t in t_ours)} s, min {t_o:.3f} s")
    st = br.stats
    print(f"ours: {st['n_flows_plain']} plain + {st['n_flows_variational']} variational flows, "
          f"{st['n_rejected_steps']} rejected steps, max trivial-multiplier error {br.trivial_error.max():.1e}")
    print(f"ours: Hopf {br.hopf.value:.6f} m/s = {br.hopf.value * 3.6:.6f} km/h ({br.hopf_type}), fold "
          f"{fold.value:.6f} m/s = {fold.speed_kmh:.9f} km/h (max|y| {fold.max_abs_lateral_m * 1e3:.5f} mm, "
          f"{fold.status.code}), grazing {br.grazing[0].speed_kmh:.9f} km/h")
    fr, t_fold = ours_fold(params, max(a.repeats, 5))
    print(f"ours, nonlinear_critical_speed only: {fr.speed_kmh:.9f} km/h ({fr.status.code}; full branch - this "
          f"{(fold.value - fr.speed_ms) / fold.value:+.1e} relative), {fr.stats['n_cycles']} cycles, "
          f"{fr.stats['n_flows_plain']} plain + {fr.stats['n_flows_variational']} variational flows; times "
          f"{', '.join(f'{t * 1e3:.1f}' for t in t_fold)} ms, min {min(t_fold) * 1e3:.1f} ms")

    exe, fc = auto_available()
    auto_rows = []
    if not (exe and fc):
        why = ([] if exe else ["no auto-07p executable"]) + \
              ([] if fc else ["no Fortran compiler gfortran (AUTO-07p compiles every model)"])
        print("AUTO-07p: skipped (" + "; ".join(why) + "); install with: apt-get install auto-07p gfortran")
    else:
        try:
            auto_rows = run_auto(a, params, fold.speed_kmh, t_o)
        except (RuntimeError, OSError, subprocess.SubprocessError) as exc:
            print(f"AUTO-07p: FAILED ({type(exc).__name__}): {exc}")

    if a.smoothing:
        smoothing_study_ours(params, [float(e) for e in a.smoothing.split(",")], auto_rows)
    if a.sweep:
        v_alive, t_sweep = down_sweep(params)
        print(f"brute-force down-sweep (0.02 km/h steps, 20 s settling each): hunting survives down to "
              f"{v_alive:.2f} km/h; fold from continuation {fold.speed_kmh:.4f} km/h; sweep time {t_sweep:.2f} s")


if __name__ == "__main__":
    main()
