"""Where a vehicle simulation's time goes, and which integrator pays: the Cooperrider car.

    python benchmarks/bench_vehicle_integrators.py            # ~3 min on 2 cores
    python benchmarks/bench_vehicle_integrators.py --quick    # ours only, ~20 s
    python benchmarks/bench_vehicle_integrators.py --envelope # the attractor search's pair, ~1 min
    python benchmarks/bench_vehicle_integrators.py --smoothed # the table smoothed: ours only, ~40 s
    python benchmarks/bench_vehicle_integrators.py --frozen   # the wheels' bounce frozen (scipy's step counts), ~1 min
    python benchmarks/bench_vehicle_integrators.py --constrained  # the constrained normal contact: ours only, ~30 s

The car (``cooperrider-car --preset dytsi``, 66 states, DYTSI's tabulated contact) in the two
regimes of a speed sweep, at DYTSI's tolerances (rtol 1e-6, atol 1e-8), 10 s from the
equilibrium plus a 1e-4 m lateral offset of the leading wheelset (``bench_dytsi.py``'s protocol):
a decaying run below the linear critical speed (100 m/s) and hunting (120 and 126 m/s).

Printed, side by side in one run:

1. the fastest modes of the linearisation (what bounds an explicit step by stability);
2. railhopf's DOP853 and RK45: CPU, accepted and rejected steps, right-hand-side evaluations
   and the evaluation rate; also on the same car with the table interpolated by PCHIP (the
   default of a user's table), whose second derivative jumps at every node, and with DYTSI's
   table smoothed (every column replaced by the natural spline through every 10th node,
   sampled back at all nodes): what the hunting runs' step owes to the table's fine structure
   (a changed vehicle: its max|y| is printed beside the original's);
   with ``--frozen``, scipy's DOP853 and RK45 on the car with its wheelsets' vertical and roll
   coordinates frozen at the equilibrium (no bounce, no dynamic load transfer), and its linear
   critical speed: a proxy of the constrained normal contact without its load transfer; with
   ``--constrained``, railhopf's runs on the car and on the car with the constrained normal
   contact (``normal_contact = "constrained"``, docs/vehicles.md);
3. the same window integrated by scipy's implicit BDF and Radau with the analytic Jacobian
   (step counts only: their CPU is Python's), and by scipy's DOP853 and RK45 with the
   wheelsets' vertical and roll states left out of the error control (atol 1e-2 there): the
   steps an explicit method would take if the 250-270 Hz wheel bounce did not have to be
   resolved (a contact damping element, a quasi-static normal contact). Left undamped, the
   unresolved bounce can blow up, which is printed as "diverged".

``--envelope``: what the attractor search (``railhopf.attractors``) measures, the hunting's
envelope (max and min of ws1's lateral displacement over 4 s), on the car's cycles at 110, 90
and 75 m/s (carried down from a 5 mm start at 120 m/s) and on its non-periodic hunting at
56 m/s (the recorded state of tests/test_attractors.py), by DOP853 and RK45 at the search's
tolerances (rtol 1e-6, atol 1e-9) against DOP853 at rtol 1e-10: relative error and CPU.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from importlib import resources
from pathlib import Path

import numpy as np
from _cars import constrained_car  # benchmarks/, beside this script
from _machine import machine

RTOL, ATOL = 1e-6, 1e-8
Y0 = 1e-4


def _car_variant(suffix: str, replace: dict, folder: Path | None = None) -> str:
    """The built-in car's description with the texts of ``replace`` replaced, named
    ``cooperrider-car-<suffix>`` (a temporary file, in ``folder`` if given)."""
    text = resources.files("railhopf.models.vehicle").joinpath("vehicles/cooperrider_car.toml").read_text()
    for old, new in replace.items():
        text = text.replace(old, new)
    text = text.replace('name = "cooperrider-car"', f'name = "cooperrider-car-{suffix}"', 1)
    path = (folder or Path(tempfile.mkdtemp())) / f"cooperrider_car_{suffix}.toml"
    path.write_text(text)
    return str(path)


def _bounce_states(model) -> list[int]:
    """The wheelsets' vertical and roll coordinates and their rates: the 250-270 Hz bounce."""
    return [i for i, st in enumerate(model.states)
            if st.name.startswith("ws") and st.name.partition(".")[2] in ("z", "zd", "phi", "phid")]


def _pchip_car() -> str:
    """The built-in car's description with its table interpolated by PCHIP (a temporary file)."""
    return _car_variant("pchip", {'interpolation = "spline"': 'interpolation = "pchip"'})


def _smoothed_car(every: int = 10) -> str:
    """The built-in car on DYTSI's table smoothed: each column (not y) replaced by the natural
    cubic spline through every ``every``-th node, sampled back at all nodes (temporary files)."""
    from scipy.interpolate import CubicSpline

    raw = resources.files("railhopf.models.vehicle").joinpath("data/RSGEO_1o40.dat").read_text().splitlines()
    head = [ln for ln in raw if ln.startswith(("#", '"'))]
    rows = np.array([[float(v) for v in ln.split()] for ln in raw if ln.strip() and not ln.startswith(("#", '"'))])
    idx = np.unique(np.r_[np.arange(0, len(rows), every), len(rows) - 1])
    smooth = rows.copy()
    smooth[:, 1:] = CubicSpline(rows[idx, 0], rows[idx, 1:], axis=0, bc_type="natural")(rows[:, 0])
    folder = Path(tempfile.mkdtemp())
    table = folder / "RSGEO_smoothed.dat"
    table.write_text("\n".join(head + [" ".join(f"{v:.10e}" for v in r) for r in smooth]) + "\n")
    return _car_variant("smoothed", {'table = "RSGEO_1o40"': f'table = "{table}"'}, folder)


def frozen_side(rh, speeds, duration: float) -> None:
    """scipy's DOP853 and RK45 (step counts) on the car as it is and with its wheelsets' vertical
    and roll coordinates frozen at the equilibrium (their derivatives set to 0: no bounce, and each
    wheel keeps the normal load of its lateral position, without dynamic load transfer), and the
    linear critical speed of both (the crossing of the largest real part of the eigenvalues)."""
    from scipy.integrate import solve_ivp

    from railhopf.models.vehicle.kernels import vehicle_rhs

    model = rh.get_model("cooperrider-car")
    params = rh.load_preset("dytsi", model="cooperrider-car")
    packed = model.pack(params)
    frozen = _bounce_states(model)
    keep = [i for i in range(model.dim) if i not in frozen]

    def growth(v, reduced):
        J = model.jacobian(params, v, model.equilibrium_state(params, v))
        if reduced:
            J = J[np.ix_(keep, keep)]
        w = np.linalg.eigvals(J)
        # the hunting pair (29.5 rad/s at Vc); the car body's undamped 49.8 rad/s pair has real part 0
        return float(np.max(w.real[(np.abs(w.imag) > 15.0) & (np.abs(w.imag) < 45.0)]))

    grid = np.arange(104.0, 114.01, 1.0)
    for reduced in (False, True):
        g = np.array([growth(v, reduced) for v in grid])
        k = int(np.argmax(g > 0))
        vc = grid[k - 1] - g[k - 1] * (grid[k] - grid[k - 1]) / (g[k] - g[k - 1])
        print(f"  linear critical speed (the hunting pair's crossing, interpolated on a 1 m/s grid), "
              f"{'bounce frozen' if reduced else 'as it is'}: {vc:.3f} m/s", flush=True)
    print("\n| V [m/s] | scipy method | RHS evaluations, as it is / bounce frozen | max\\|y\\| last 2 s [m], the same |")
    print("|---:|---|---:|---:|")
    for v in speeds:
        x0 = model.equilibrium_state(params, v) + model.lateral_state(Y0)
        for method in ("DOP853", "RK45"):
            cells = []
            for fr in (False, True):
                def f(t, x, fr=fr):
                    d = np.empty_like(x)
                    vehicle_rhs(x, v, packed, d)   # the compiled field: model.rhs checks its inputs at every call
                    if fr:
                        d[frozen] = 0.0
                    return d
                sol = solve_ivp(f, (0.0, duration), x0, method=method, rtol=RTOL, atol=ATOL,
                                t_eval=np.arange(0.0, duration, 0.01))
                y = sol.y[model.lateral_index][sol.t >= duration - 2.0]
                cells.append((sol.nfev, float(np.abs(y).max())))
            print(f"| {v:g} | {method} | {cells[0][0]} / {cells[1][0]} | {cells[0][1]:.4e} / {cells[1][1]:.4e} |",
                  flush=True)


def ours(rh, name: str, speeds, duration: float) -> None:
    from railhopf.simulation import IntegratorOptions, simulate

    model = rh.get_model(name)
    params = rh.load_preset("dytsi", model=name)
    print(f"\n{model.name}: railhopf, {duration:g} s per run (CPU: best of 2)")
    print("| V [m/s] | method | CPU [s] | accepted | rejected | RHS evaluations | RHS / s of CPU | max\\|y\\| last 2 s [m] |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|")
    for v in speeds:
        x0 = model.equilibrium_state(params, v) + model.lateral_state(Y0)
        for method in ("DOP853", "RK45"):
            opts = IntegratorOptions(rtol=RTOL, atol=ATOL, save_dt=0.01, method=method)
            simulate(params, v, x0, 0.05, options=opts)  # compile or load
            best = np.inf
            for _ in range(2):
                c = time.process_time()
                tr = simulate(params, v, x0, duration, options=opts)
                best = min(best, time.process_time() - c)
            s = tr.stats
            y = tr.states[tr.t_s >= duration - 2.0, model.lateral_index]
            print(f"| {v:g} | {method} | {best:.3f} | {s.n_accepted} | {s.n_rejected} | {s.n_rhs} | "
                  f"{s.n_rhs / best:.3g} | {np.abs(y).max():.4e} |", flush=True)


def modes(rh, v: float) -> None:
    model = rh.get_model("cooperrider-car")
    params = rh.load_preset("dytsi", model="cooperrider-car")
    J = model.jacobian(params, v, model.equilibrium_state(params, v))
    w, vec = np.linalg.eig(J)
    names = [s.name for s in model.states]
    order = np.argsort(-np.abs(w))
    print(f"\nfastest modes at {v:g} m/s (|lambda| [1/s], the state that dominates the mode):")
    seen = set()
    for k in order:
        key = (round(w[k].real, 1), round(abs(w[k].imag), 1))
        if key in seen:
            continue
        seen.add(key)
        print(f"  lambda = {w[k].real:9.2f} {abs(w[k].imag):+9.2f}i  |lambda| {abs(w[k]):7.1f}  "
              f"({abs(w[k].imag) / 2 / np.pi:5.1f} Hz)  {names[int(np.argmax(np.abs(vec[:, k])))]}")
        if len(seen) >= 5:
            break


def scipy_side(rh, v: float, window: float) -> None:
    from scipy.integrate import solve_ivp

    from railhopf.simulation import IntegratorOptions, simulate

    model = rh.get_model("cooperrider-car")
    params = rh.load_preset("dytsi", model="cooperrider-car")
    x0 = model.equilibrium_state(params, v) + model.lateral_state(Y0)
    xs = simulate(params, v, x0, 8.0, options=IntegratorOptions(rtol=RTOL, atol=ATOL)).final_state
    f = lambda t, x: model.rhs(params, v, x)  # noqa: E731
    jac = lambda t, x: model.jacobian(params, v, x)  # noqa: E731
    loose = np.full(model.dim, ATOL)
    loose[_bounce_states(model)] = 1e-2
    tr = simulate(params, v, xs, window, options=IntegratorOptions(rtol=RTOL, atol=ATOL, save_dt=None))
    print(f"\n{v:g} m/s, hunting, {window:g} s from the state reached after 8 s: steps (accepted + rejected for ours)")
    print("| integrator | steps | RHS evaluations |")
    print("|---|---:|---:|")
    print(f"| railhopf DOP853 | {tr.stats.n_accepted} + {tr.stats.n_rejected} | {tr.stats.n_rhs} |")
    runs = [("scipy DOP853", "DOP853", ATOL, None), ("scipy RK45", "RK45", ATOL, None),
            ("scipy DOP853, bounce out of the error control", "DOP853", loose, None),
            ("scipy RK45, bounce out of the error control", "RK45", loose, None),
            ("scipy BDF, analytic Jacobian", "BDF", ATOL, jac), ("scipy Radau, analytic Jacobian", "Radau", ATOL, jac)]
    for label, method, atol, J in runs:
        kw = {"jac": J} if J is not None else {}
        try:
            sol = solve_ivp(f, (0.0, window), xs, method=method, rtol=RTOL, atol=atol, **kw)
        except rh.ParameterError:  # a non-finite state reached the model: the run blew up
            print(f"| {label} | diverged (a non-finite state) | - |", flush=True)
            continue
        print(f"| {label} | {len(sol.t) - 1} | {sol.nfev} |", flush=True)


def envelope(rh) -> None:
    import sys

    from railhopf.simulation import IntegratorOptions, simulate

    p = rh.load_preset("dytsi", model="cooperrider-car")
    m = p.model
    lat = m.lateral_index
    ok, x = m.equilibrium_packed(120.0, m.pack(p))
    x = np.array(x, float)
    x[lat] += 5e-3
    carry = IntegratorOptions(rtol=1e-8, atol=1e-11)
    tr = simulate(p, 120.0, x, 10.0, options=carry)
    ref = IntegratorOptions(rtol=1e-10, atol=1e-13)
    pairs = [("DOP853", IntegratorOptions(rtol=1e-6, atol=1e-9)), ("RK45", IntegratorOptions(rtol=1e-6, atol=1e-9,
                                                                                             method="RK45"))]
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from test_attractors import CAR_STATE_56

    starts = []
    for V in (110.0, 90.0, 75.0):
        tr = simulate(p, V, tr.final_state, 10.0, options=carry)
        starts.append((V, np.asarray(tr.final_state)))
    starts.append((56.0, np.asarray(CAR_STATE_56, float)))
    print("\n| V [m/s] | max y, rtol 1e-10 [m] | DOP853: rel. error of max / min, CPU [s] | RK45: the same | "
          "CPU RK45 / DOP853 |\n|---:|---:|---|---|---:|")
    for V, x0 in starts:
        r0 = simulate(p, V, x0, 4.0, options=ref)
        y0 = r0.states[:, lat]
        cells, cpu = [], []
        for _, o in pairs:
            simulate(p, V, x0, 0.01, options=o)
            t0 = time.process_time()
            r = simulate(p, V, x0, 4.0, options=o)
            cpu.append(time.process_time() - t0)
            y = r.states[:, lat]
            cells.append(f"{abs(y.max() - y0.max()) / abs(y0.max()):.1e} / {abs(y.min() - y0.min()) / abs(y0.min()):.1e}, "
                         f"{cpu[-1]:.2f}")
        print(f"| {V:g} | {y0.max():.6e} | {cells[0]} | {cells[1]} | {cpu[1] / cpu[0]:.2f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="railhopf's runs only, 126 m/s and 100 m/s")
    ap.add_argument("--window", type=float, default=0.25, help="scipy's hunting window [s] (default 0.25)")
    ap.add_argument("--scipy-only", action="store_true", help="only part 3 (the step counts against scipy)")
    ap.add_argument("--envelope", action="store_true", help="only the hunting envelope by DOP853 and RK45")
    ap.add_argument("--smoothed", action="store_true", help="only railhopf's runs on the original and the smoothed table")
    ap.add_argument("--frozen", action="store_true", help="only scipy's step counts with and without the wheels' bounce")
    ap.add_argument("--constrained", action="store_true", help="only railhopf's runs on the elastic and the constrained normal contact")
    args = ap.parse_args()
    import railhopf as rh

    if args.envelope:
        print(f"machine: {machine()}")
        envelope(rh)
        return
    print(f"machine: {machine()}; rtol {RTOL:g}, atol {ATOL:g}")
    if args.scipy_only:
        scipy_side(rh, 120.0, args.window)
        return
    if args.smoothed:
        for name in ("cooperrider-car", _smoothed_car()):
            ours(rh, name, (100.0, 120.0, 126.0), 10.01)
        return
    if args.frozen:
        frozen_side(rh, (100.0, 120.0, 126.0), 10.01)
        return
    if args.constrained:
        for name in ("cooperrider-car", constrained_car()):
            ours(rh, name, (100.0, 120.0, 126.0), 10.01)
        return
    modes(rh, 100.0)
    ours(rh, "cooperrider-car", (100.0, 126.0) if args.quick else (100.0, 120.0, 126.0), 10.01)
    if not args.quick:
        ours(rh, _pchip_car(), (100.0, 120.0, 126.0), 10.01)
        ours(rh, _smoothed_car(), (100.0, 120.0, 126.0), 10.01)
        scipy_side(rh, 120.0, args.window)


if __name__ == "__main__":
    main()
