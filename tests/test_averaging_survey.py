"""Averaging against the survey2012 wheelset's own periodic orbits.

The reference cycles are independent of railhopf: scipy's DOP853 (rtol 1e-11) on the plain-Python
model copy ``helpers.rhs_python``, either closed into a periodic orbit by single shooting (Newton
via scipy.optimize.fsolve on x(T) = x(0) with the section psid(0) = 0) — this also finds the
*unstable* small cycles of the subcritical Hopf, which a forward simulation cannot — or run
forward onto the stable flange-contact cycle.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from railhopf import averaging as av

from helpers import rhs_python, survey

SCALE = np.array([1e-3, 3e-2, 1e-4, 3e-3])  # typical y, yd, psi, psid of a hunting cycle


def shoot_cycle(params, speed, guess_x, guess_T):
    """Periodic orbit through the section psid = 0 near (guess_x, guess_T): (max|y| [m], f [Hz], residual)."""
    def f(t, x):
        return rhs_python(params, speed, x)

    def residual(z):
        x = np.array([z[0], z[1], z[2], 0.0])
        s = solve_ivp(f, (0.0, z[3]), x, method="DOP853", rtol=1e-11, atol=1e-14)
        return (s.y[:, -1] - x) / SCALE

    z, info, ier, msg = fsolve(residual, [guess_x[0], guess_x[1], guess_x[2], guess_T], full_output=True, xtol=1e-12)
    s = solve_ivp(f, (0.0, z[3]), [z[0], z[1], z[2], 0.0], method="DOP853", rtol=1e-11, atol=1e-14, dense_output=True)
    y = s.sol(np.linspace(0.0, z[3], 8001))[0]
    return float(np.abs(y).max()), 1.0 / z[3], float(np.abs(residual(z)).max()), ier


def _guess(res, k=0, push=0.0):
    """Initial shooting guess on averaging cycle k; ``push`` scales it (relative) away from a nearby cycle."""
    eq = res.equations
    c = res.amplitudes[k]
    ph = math.pi / 2 - np.angle(eq.xi[3])  # the phase at which psid = 0 on the averaging cycle
    return 2 * c.a * (1 + push) * np.real(eq.xi * np.exp(1j * ph)), 1.0 / c.frequency_hz


def test_averaging_error_shrinks_towards_the_critical_speed():
    """Subcritical branch below Vc: the relative amplitude error of averaging must fall as V -> Vc
    (first-order averaging: error O(|V - Vc|)), and the frequency must agree ever better too."""
    p = survey()
    vc = av.hopf_criteria(p).critical_speed_ms
    errs, ferrs = [], []
    for dv in (0.4, 0.2, 0.05):
        res = av.limit_cycles(p, vc - dv)
        assert not res.amplitudes[0].stable  # the small cycle of a subcritical Hopf is unstable
        x0, T0 = _guess(res)
        ymax, f, resid, ier = shoot_cycle(p, vc - dv, x0, T0)
        assert ier == 1 and resid < 1e-9, "shooting reference did not converge"
        assert ymax > 0.1 * res.amplitudes[0].max_abs_y_m  # a real cycle, not the trivial solution
        errs.append(abs(res.amplitudes[0].max_abs_y_m - ymax) / ymax)
        ferrs.append(abs(res.amplitudes[0].frequency_hz - f) / f)
    # measured (docs/averaging.md): 3.5 %, 1.7 %, 0.42 %: the error is about linear in V - Vc
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 0.4 * errs[1] and errs[2] < 0.01
    assert ferrs[0] > ferrs[2] and ferrs[2] < 1e-5


def test_supercritical_variant_has_its_small_cycle_above_vc():
    """With C2 = +5e4 averaging predicts a supercritical Hopf: a small cycle must exist *above* Vc
    (found by shooting) and averaging must give its amplitude to a few percent."""
    p = survey().replace(C2=5e4)
    crit = av.hopf_criteria(p)
    assert crit.hopf_type == "supercritical"
    v = crit.critical_speed_ms + 0.1
    res = av.limit_cycles(p, v)
    small = res.amplitudes[0]
    assert small.stable and small.max_abs_y_m < p.delta
    x0, T0 = _guess(res)
    ymax, f, resid, ier = shoot_cycle(p, v, x0, T0)
    assert ier == 1 and resid < 1e-9
    # first-order error at mu = 0.1 m/s on this branch: measured ~1 %
    assert small.max_abs_y_m == pytest.approx(ymax, rel=0.03)


def _floquet(params, speed, x0, T):
    """Floquet multipliers of the periodic orbit through x0 (period T) by a central-difference
    monodromy. The flow map is only piecewise smooth (flange and damper kinks, which solve_ivp
    steps across), so its noise is ~1e-9 of the scales whatever rtol: a step of 1e-4 of the
    scales keeps the noise at ~1e-5 and the O(h) error of a difference across a kink at ~1e-4
    at most (measured: trivial multipliers off by 1e-8 and 1.2e-7; the forward difference with
    1e-6 used before gave 2e-4 on one machine and 4.8e-3 on another)."""
    def f(t, x):
        return rhs_python(params, speed, x)

    def flow(x):
        return solve_ivp(f, (0.0, T), x, method="DOP853", rtol=1e-12, atol=1e-15).y[:, -1]

    M = np.empty((4, 4))
    for j in range(4):
        h = 1e-4 * SCALE[j]
        e = np.zeros(4)
        e[j] = h
        M[:, j] = (flow(x0 + e) - flow(x0 - e)) / (2 * h)
    return np.linalg.eigvals(M)


def test_averaging_stability_agrees_with_floquet_multipliers():
    """dH1/da < 0 (averaging) must match the Floquet multipliers of the true orbits: the small cycle
    below Vc has a multiplier outside the unit circle, the flange-contact cycle has none."""
    p = survey()
    v = av.hopf_criteria(p).critical_speed_ms - 0.3
    res = av.limit_cycles(p, v)
    assert [c.stable for c in res.amplitudes] == [False, True]
    for k, c in enumerate(res.amplitudes):
        x0, T0 = _guess(res, k, push=0.01 if c.stable else -0.01)
        def residual(z):
            x = np.array([z[0], z[1], z[2], 0.0])
            s = solve_ivp(lambda t, xx: rhs_python(p, v, xx), (0.0, z[3]), x, method="DOP853", rtol=1e-11, atol=1e-14)
            return (s.y[:, -1] - x) / SCALE
        z, info, ier, msg = fsolve(residual, [x0[0], x0[1], x0[2], T0], full_output=True, xtol=1e-12)
        assert ier == 1
        mults = _floquet(p, v, np.array([z[0], z[1], z[2], 0.0]), z[3])
        k1 = int(np.argmin(np.abs(mults - 1.0)))
        # the trivial multiplier is 1 to the difference's accuracy (see _floquet)
        assert abs(mults[k1] - 1.0) < 1e-5
        lead = np.delete(mults, k1)[np.argmax(np.abs(np.delete(mults, k1)))]
        # averaging's dH1/da is the Floquet exponent of the amplitude: ln|mu| / T. Measured:
        # 0.0641 vs 0.0612 1/s (unstable), -6.26 vs -5.58 1/s (stable); 15 % allows the O(mu) error
        assert math.log(abs(lead)) / z[3] == pytest.approx(c.dH1_da_per_s, rel=0.15)
        assert (abs(lead) < 1.0) == c.stable


@pytest.mark.slow
def test_fig4_flange_cycle_against_forward_simulation():
    """The survey's Fig 4 at 170 km/h: the stable (flange-contact) cycle from averaging against the
    one a forward simulation settles on. Strongly nonlinear (Kr/Ky ~ 30), so the tolerance is loose:
    measured 2 % in amplitude, 1 % in frequency."""
    cmp = av.compare_with_simulation(survey(), 170 / 3.6, duration=8.0)
    assert cmp.status.ok, cmp.message
    assert cmp.max_abs_y_avg_m == pytest.approx(cmp.max_abs_y_sim_m, rel=0.05)
    assert cmp.frequency_avg_hz == pytest.approx(cmp.frequency_sim_hz, rel=0.03)
    assert cmp.x_sim.shape[1] == 4 and cmp.x_avg.shape == cmp.x_sim.shape


def error_table(speeds_kmh=(156.6, 156.8, 157.5, 159.0, 159.6, 159.8, 159.95, 160.5, 165.0, 170.0, 185.0, 200.0, 250.0)):
    """Rows (V, V - Vc, branch, max|y| averaging tangent/frozen, reference, errors) for the
    averaging table of docs/validation.md."""
    import dataclasses

    p = survey()
    vc = av.hopf_criteria(p).critical_speed_ms
    rows = []
    for vk in speeds_kmh:
        v = vk / 3.6
        res = av.limit_cycles(p, v)
        fro = av.limit_cycles(p, v, options=dataclasses.replace(av.AveragingOptions(), expansion="frozen"))
        for k, c in enumerate(res.amplitudes):
            # near the fold the two cycles are close: push the guess 1 % away from the other one
            x0, T0 = _guess(res, k, push=(0.01 if c.stable else -0.01) if len(res.amplitudes) > 1 else 0.0)
            ymax, f, resid, ier = shoot_cycle(p, v, x0, T0)
            others = [d.max_abs_y_m for j, d in enumerate(res.amplitudes) if j != k]
            if ier != 1 or resid > 1e-8 or any(abs(ymax - o) < abs(ymax - c.max_abs_y_m) for o in others):
                ymax = f = float("nan")  # not converged, or converged onto the other cycle
            cf = [d for d in fro.amplitudes if d.stable == c.stable]
            yf = cf[0].max_abs_y_m if cf else float("nan")
            rows.append((vk, v - vc, "stable" if c.stable else "unstable", c.max_abs_y_m, yf, ymax,
                         (c.max_abs_y_m - ymax) / ymax, (yf - ymax) / ymax, c.frequency_hz, f))
    return rows


if __name__ == "__main__":  # python tests/test_averaging_survey.py  -> the averaging table of docs/validation.md
    print("| V [km/h] | V - Vc [m/s] | cycle | max|y| avg tangent [mm] | avg frozen [mm] | shooting [mm] "
          "| rel. err tangent | rel. err frozen | f avg [Hz] | f shooting [Hz] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in error_table():
        print(f"| {r[0]:.2f} | {r[1]:+.3f} | {r[2]} | {r[3] * 1e3:.4f} | {r[4] * 1e3:.4f} | {r[5] * 1e3:.4f} | "
              f"{r[6]:+.2%} | {r[7]:+.2%} | {r[8]:.4f} | {r[9]:.4f} |")
