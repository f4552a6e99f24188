"""Would a linearly implicit (Rosenbrock) integrator make the car's simulations cheaper?

    python benchmarks/bench_rosenbrock.py             # ~40 s on 2 cores
    python benchmarks/bench_rosenbrock.py --quick     # 2 s per run instead of 10, ~10 s

The elastic car (``cooperrider-car --preset dytsi``, 66 states, DYTSI's physics) has 16 modes at
250-266 Hz, the wheelsets bouncing and rolling on the undamped Hertz contact, and the spin and
creep modes at -835 and -293 1/s. An explicit method must keep them stable; an L-stable
linearly implicit method need not. This script measures whether that pays, on
``bench_dytsi.py``'s protocol (10 s from the equilibrium plus a 1e-4 m lateral offset of the
leading wheelset, rtol 1e-6, atol 1e-8: DYTSI's tolerances) at 100 m/s (decaying) and at 120
and 126 m/s (hunting), side by side in one run:

* railhopf's compiled DOP853 and RK45 (the car's specialised engine);
* ROS34PW2 (Rang & Angermann 2005): a 4-stage Rosenbrock-W method of order 3 with an embedded
  order-2 estimate, L-stable; a W-method keeps its order with any matrix in place of the
  Jacobian, so the Jacobian is refreshed only every 20 accepted steps and after a rejection, and
  the step size is held while the controller would change it by less than 20 %, so that the LU
  factorisation of W = I/(h gamma) - J is reused;
* RODAS4 (Hairer & Wanner, *Solving ODEs II*, Sec. IV.7, the coefficients of ``rodas.f``): 6
  stages, order 4(3), stiffly accurate in both formulas (R(inf) = 0 for the solution and for the
  estimate, so the unresolved bounce does not pollute the error estimate); a classical
  Rosenbrock method needs the exact Jacobian at every step.

Both are written here in Hairer's transformed form ((I/(h gamma) - J) u_i = f(x + sum a_ij u_j)
+ sum c_ij u_j / h), with the same error norm (RMS of the estimate over atol + rtol max(|x|,
|x_new|)) and step control (0.9 err^(-1/(q+1)) within [0.2, 5], no increase after a rejection)
as railhopf's explicit pairs, the linear systems by railhopf's dense LU with partial pivoting
(``railhopf.compiled.linalg``; it skips zero multipliers, and the car's J is 7 % full: ~12 us per
factorisation). The right-hand side and the
Jacobian are the car's compiled kernels, called through function pointers (the generic engine's
calls, up to ~20 % slower than the specialised engine's inlined ones).

What decides is the number of right-hand-side evaluations: it is a lower bound on any
implementation's work (the Jacobians and the LU come on top), and it is printed with the
steps, the CPU, and the error of the final lateral displacement of the leading wheelset
against DOP853 at rtol 1e-11, relative to the run's amplitude (max |y| over the last 2 s).

Before the car, the two methods are checked on the van der Pol oscillator (mu = 1, 2 s from
(2, 0), fixed steps h = 0.1 ... 0.0125, exact Jacobian) against scipy's DOP853 at rtol 1e-13:
the observed orders of the two coarser pairs must be at least 2.7 and 3.7 (3 and 4 asymptotically), or the script stops.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from _machine import machine  # benchmarks/, beside this script
from numba import njit

import railhopf as rh
from railhopf.compiled.linalg import lu_factor, lu_solve
from railhopf.models import kernels as KS
from railhopf.models.interface import FunctionPointer

RTOL, ATOL = 1e-6, 1e-8
Y0 = 1e-4


# --- the two methods in Hairer's (alpha, gamma, b, b_hat) form -------------------------------
def _ros34pw2():
    g = 0.435866521508459
    alpha = np.zeros((4, 4))
    alpha[1, 0] = 0.87173304301691801
    alpha[2, :2] = [0.84457060015369423, -0.11299064236484185]
    alpha[3, :3] = [0.0, 0.0, 1.0]
    gam = g * np.eye(4)
    gam[1, 0] = -0.87173304301691801
    gam[2, :2] = [-0.90338057013044082, 0.054180672388095326]
    gam[3, :3] = [0.24212380706095346, -1.2232505839045147, 0.54526025533510214]
    b = np.array([0.24212380706095346, -1.2232505839045147, 1.5452602553351020, g])
    bh = np.array([0.37810903145819369, -0.096042292212423178, 0.5, 0.2179332607542295])
    return alpha, gam, b, bh, 2


def _rodas4():
    # rodas.f lists beta = alpha + gamma (strictly lower part); gamma_ii = 0.25
    g = 0.25
    alpha = np.zeros((6, 6))
    beta = np.zeros((6, 6))
    alpha[1, 0] = 0.386
    alpha[2, :2] = [0.1460747075254185, 0.0639252924745819]
    alpha[3, :3] = [-0.3308115036677222, 0.7111510251682822, 0.2496604784994390]
    alpha[4, :4] = [-4.552557186318003, 1.710181363241323, 4.014347332103149, -0.1719715090264703]
    alpha[5, :5] = [2.428633765466977, -0.3827487337647808, -1.855720330929572, 0.5598352992273752, 0.25]
    beta[1, 0] = 0.0317
    beta[2, :2] = [0.01247220225724355, 0.05102779774275723]
    beta[3, :3] = [1.196037669338736, 0.1774947364178279, -1.029732405756564]
    beta[4, :4] = [2.428633765466977, -0.3827487337647810, -1.855720330929572, 0.5598352992273752]
    beta[5, :5] = [0.3484442712860512, 0.2130136219118989, -0.1541025326623184, 0.4713207793914960,
                   -0.1286761399271284]
    gam = np.tril(beta - alpha, -1) + g * np.eye(6)
    b = np.append(beta[5, :5], g)        # stiffly accurate: the last stage's argument
    bh = np.append(beta[4, :4], [g, 0.0])
    return alpha, gam, b, bh, 3


def transformed(method):
    """(A, C, m, e, gamma, q) of the transformed form; q the estimate's order."""
    alpha, gam, b, bh, q = method
    gi = np.linalg.inv(gam)
    A = alpha @ gi
    C = np.diag(1.0 / np.diag(gam)) - gi
    return (np.ascontiguousarray(A), np.ascontiguousarray(C), b @ gi, (b - bh) @ gi, float(gam[0, 0]), q)


def stability_at_infinity(method) -> tuple[float, float]:
    """|R(inf)| of the solution and of the embedded formula: R(z) = 1 + z b^T (I - z B)^-1 1."""
    alpha, gam, b, bh, _ = method
    big = alpha + gam
    z = 1e9j
    one = np.ones(len(b))
    r = [abs(1 + z * w @ np.linalg.solve(np.eye(len(b)) - z * big, one)) for w in (b, bh)]
    return r[0], r[1]


# --- compiled kernels --------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def rosenbrock(rhs, jac, x0, V, p, t1, rtol, atol, A, C, m, e, gamma, q, jac_every, hold, fixed_h, li, t_tail):
    """Integrate x' = f(x; V, p) from 0 to t1 by the transformed Rosenbrock method (A, C, m, e,
    gamma). ``fixed_h`` > 0: constant steps, no error control (the order check). Returns (x(t1),
    [accepted, rejected, rhs, jacobians, factorisations], max |x[li]| over the steps in
    [t_tail, t1], status 0 done / 1 gave up)."""
    n = x0.shape[0]
    s_n = m.shape[0]
    x = x0.copy()
    J = np.zeros((n, n))
    W = np.zeros((n, n))
    piv = np.zeros(n, np.int64)
    U = np.zeros((s_n, n))
    xi = np.zeros(n)
    fi = np.zeros(n)
    xn = np.zeros(n)
    stats = np.zeros(5, np.int64)
    t = 0.0
    h = fixed_h if fixed_h > 0.0 else 1e-4
    jac(x, V, p, J)
    stats[3] += 1
    h_lu = -1.0
    since = 0
    amax = 0.0
    rejected = False
    while t < t1:
        if t + h > t1:
            h = t1 - t
        if h != h_lu:
            for i in range(n):
                for j in range(n):
                    W[i, j] = -J[i, j]
                W[i, i] += 1.0 / (h * gamma)
            lu_factor(W, piv)
            stats[4] += 1
            h_lu = h
        for s in range(s_n):
            for k in range(n):
                a = x[k]
                for j in range(s):
                    a += A[s, j] * U[j, k]
                xi[k] = a
            rhs(xi, V, p, fi)
            stats[2] += 1
            for k in range(n):
                a = fi[k]
                for j in range(s):
                    a += C[s, j] * U[j, k] / h
                U[s, k] = a
            lu_solve(W, piv, U[s])
        err = 0.0
        for k in range(n):
            a = x[k]
            d = 0.0
            for j in range(s_n):
                a += m[j] * U[j, k]
                d += e[j] * U[j, k]
            xn[k] = a
            sc = atol + rtol * max(abs(x[k]), abs(a))
            err += (d / sc) ** 2
        err = math.sqrt(err / n)
        if fixed_h > 0.0:
            err = 0.0
        if err <= 1.0:
            t += h
            x[:] = xn
            stats[0] += 1
            since += 1
            if t >= t_tail:
                amax = max(amax, abs(x[li]))
            factor = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** (-1.0 / (q + 1))))
            if rejected:
                factor = min(1.0, factor)
            rejected = False
            if since >= jac_every:
                jac(x, V, p, J)
                stats[3] += 1
                since = 0
                h_lu = -1.0
            if hold and 1.0 <= factor <= 1.2:
                factor = 1.0
        else:
            stats[1] += 1
            rejected = True
            factor = max(0.2, 0.9 * err ** (-1.0 / (q + 1))) if math.isfinite(err) else 0.2
            if since > 0:
                jac(x, V, p, J)
                stats[3] += 1
                since = 0
            h_lu = -1.0
        if fixed_h <= 0.0:
            h *= factor
        if stats[0] + stats[1] > 2_000_000 or h < 1e-14:
            return x, stats, amax, 1
    return x, stats, amax, 0


# --- the order check on van der Pol ------------------------------------------------------------
@njit(KS.RHS_SIG, cache=True)
def _vdp_rhs(x, V, p, out):
    out[0] = x[1]
    out[1] = p[0] * (1.0 - x[0] ** 2) * x[1] - x[0]


@njit(KS.JAC_SIG, cache=True)
def _vdp_jac(x, V, p, out):
    out[0, 0] = 0.0
    out[0, 1] = 1.0
    out[1, 0] = -2.0 * p[0] * x[0] * x[1] - 1.0
    out[1, 1] = p[0] * (1.0 - x[0] ** 2)


def order_check(methods) -> None:
    from scipy.integrate import solve_ivp

    rhs, jac = FunctionPointer(_vdp_rhs, KS.RHS_SIG), FunctionPointer(_vdp_jac, KS.JAC_SIG)
    p = np.array([1.0])
    x0 = np.array([2.0, 0.0])
    ref = solve_ivp(lambda t, x: [x[1], (1 - x[0] ** 2) * x[1] - x[0]], (0, 2.0), x0, method="DOP853",
                    rtol=1e-13, atol=1e-13).y[:, -1]
    print("order check, van der Pol mu = 1, 2 s, fixed steps, exact Jacobian:")
    for name, (meth, need) in methods.items():
        tab = transformed(meth)
        errs = []
        for h in (0.1, 0.05, 0.025, 0.0125):
            x, *_ = rosenbrock(rhs, jac, x0, 0.0, p, 2.0, 1.0, 1.0, *tab, 1, False, h, 0, 0.0)
            errs.append(np.abs(x - ref).max())
        orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
        r_inf = stability_at_infinity(meth)
        print(f"  {name}: errors {', '.join(f'{v:.2e}' for v in errs)}; observed orders "
              f"{', '.join(f'{v:.2f}' for v in orders)}; |R(inf)| solution {r_inf[0]:.1e}, estimate {r_inf[1]:.2f}")
        if orders[:2].min() < need:
            raise SystemExit(f"{name}: observed order {orders[:2].min():.2f} < {need}: the coefficients or the "
                             "step are wrong, the comparison below would mean nothing")


def car(speeds, duration: float, methods) -> None:
    from railhopf.simulation import IntegratorOptions, simulate

    name = "cooperrider-car"
    model = rh.get_model(name)
    params = rh.load_preset("dytsi", model=name)
    rhs, jac = model.pointers[0], model.pointers[1]
    li = model.lateral_index
    p = model.pack(params)
    t_tail = duration - 2.0
    print(f"\n{name} --preset dytsi, {duration:g} s from the equilibrium + {Y0:g} m, rtol {RTOL:g}, atol {ATOL:g}")
    print("| V [m/s] | method | accepted + rejected steps | RHS evaluations | Jacobians | LU | CPU [s] | "
          "max\\|y\\| last 2 s [m] | final y error / amplitude |")
    print("|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    for v in speeds:
        x0 = model.equilibrium_state(params, v) + model.lateral_state(Y0)
        ref = simulate(params, v, x0, duration, options=IntegratorOptions(rtol=1e-11, atol=1e-13, save_dt=1e-3))
        amp = np.abs(ref.states[ref.t_s >= t_tail, li]).max()
        for meth in ("DOP853", "RK45"):
            opts = IntegratorOptions(rtol=RTOL, atol=ATOL, method=meth, save_dt=1e-3)
            simulate(params, v, x0, 0.05, options=opts)  # compile or load
            c = time.process_time()
            tr = simulate(params, v, x0, duration, options=opts)
            cpu = time.process_time() - c
            s = tr.stats
            a = np.abs(tr.states[tr.t_s >= t_tail, li]).max()
            print(f"| {v:g} | railhopf {meth} | {s.n_accepted} + {s.n_rejected} | {s.n_rhs} | - | - | {cpu:.3f} | "
                  f"{a:.5e} | {abs(tr.final_state[li] - ref.final_state[li]) / amp:.1e} |", flush=True)
        for label, (meth, jac_every, hold) in methods.items():
            tab = transformed(meth)
            rosenbrock(rhs, jac, x0, v, p, 1e-3, RTOL, ATOL, *tab, jac_every, hold, 0.0, li, 0.0)  # compile
            c = time.process_time()
            x, st, a, status = rosenbrock(rhs, jac, x0, v, p, duration, RTOL, ATOL, *tab, jac_every, hold, 0.0, li,
                                          t_tail)
            cpu = time.process_time() - c
            tail = "gave up" if status else f"{abs(x[li] - ref.final_state[li]) / amp:.1e}"
            print(f"| {v:g} | {label} | {st[0]} + {st[1]} | {st[2]} | {st[3]} | {st[4]} | {cpu:.3f} | {a:.5e} "
                  f"(at the steps) | {tail} |", flush=True)
        print(f"| {v:g} | reference (DOP853, rtol 1e-11) | | | | | | {amp:.5e} | |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="2 s per run instead of 10")
    args = ap.parse_args()
    print(f"machine: {machine()}")
    order_check({"ROS34PW2": (_ros34pw2(), 2.7), "RODAS4": (_rodas4(), 3.7)})
    methods = {"ROS34PW2, J every 20 steps, h held": (_ros34pw2(), 20, True),
               "RODAS4, exact J every step": (_rodas4(), 1, False)}
    car((100.0, 120.0, 126.0), 2.0 if args.quick else 10.0, methods)


if __name__ == "__main__":
    main()
