"""Continuation on the generalised Hopf (Bautin) normal form, whose cycles are known exactly.

r' = r (mu + c1 r^2 + c2 r^4), theta' = omega + d1 r^2. A cycle of radius r exists where
mu = -c1 r^2 - c2 r^4; its period is 2 pi / (omega + d1 r^2) and its nontrivial Floquet
multiplier exp(T g'(r)) with g'(r) = d/dr [r (mu + c1 r^2 + c2 r^4)] = 2 c1 r^2 + 4 c2 r^4 at the
cycle. The fold is where dmu/dr = 0: r^2 = -c1 / (2 c2), mu = c1^2 / (4 c2).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import railhopf as rh
from railhopf.continuation import ContinuationOptions, continue_cycles, cycle_problem

OMEGA, D1 = 1.0, 0.5


def _check_branch(br, c1, c2):
    r = br.max_abs_lateral_m  # x[0] over the cycle peaks at r
    mu = br.values
    # every cycle satisfies mu = -c1 r^2 - c2 r^4; the integrator runs at rtol 1e-10, the Newton
    # stops at a scaled update of 1e-9: 1e-6 (the target) leaves two decades of margin
    np.testing.assert_allclose(mu, -c1 * r**2 - c2 * r**4, atol=1e-6)
    np.testing.assert_allclose(br.period_s, 2 * math.pi / (OMEGA + D1 * r**2), rtol=1e-6)
    gprime = 2 * c1 * r**2 + 4 * c2 * r**4
    mult = np.exp(br.period_s * gprime)
    # the variational flow has relative accuracy ~1e-8 per unit exponent; the multipliers span
    # 1e-13 .. 1e4, and a tiny one is only known to rounding of the largest entry of Phi (~1e-12)
    np.testing.assert_allclose(br.floquet_multipliers[:, 1].real, mult, rtol=1e-5, atol=1e-10)
    assert np.all(br.trivial_error < 1e-7), br.trivial_error.max()  # the issue asks ~1e-8
    np.testing.assert_array_equal(br.stable, gprime < 0)
    folds = br.folds
    assert len(folds) == 1 and folds[0].status.ok
    f = folds[0]
    r_f = math.sqrt(-c1 / (2 * c2))
    assert f.value == pytest.approx(c1**2 / (4 * c2), abs=1e-6)
    assert f.max_abs_lateral_m == pytest.approx(r_f, abs=1e-6)
    assert f.period_s == pytest.approx(2 * math.pi / (OMEGA + D1 * r_f**2), abs=1e-6)
    return mult


def test_supercritical_bautin_branch_fold_and_floquet():
    """c1 = -2, c2 = 1: the Hopf at mu = 0 is supercritical, the stable small cycles r^2 = 1 - sqrt(1 - mu) meet the unstable large ones
    at the fold mu = 1, r = 1. Stopped at r = 1.2: beyond it the unstable multiplier exceeds 1e4
    and single shooting needs ever smaller steps (a known limit of single shooting)."""
    p = rh.load_preset(model="hopf-normal-form").replace(omega=OMEGA, c1=-2.0, c2=1.0, d1=D1)
    br = continue_cycles(cycle_problem(p), vmin=-0.5, vmax=1.5,
                         options=ContinuationOptions(max_amplitude=1.2))
    assert br.status.ok, br.message
    assert br.hopf.value == pytest.approx(0.0, abs=1e-10)  # eigenvalues mu +- i omega
    assert br.hopf_type == "supercritical" and br.hopf.first_cycle_stable
    _check_branch(br, -2.0, 1.0)
    assert br.max_abs_lateral_m.max() > 1.15  # the branch came back past the fold on the large cycles


def test_subcritical_bautin_branch_and_fold_at_mu_minus_one():
    """The brief's case c1 = 2, c2 = -1: subcritical Hopf at mu = 0, fold at mu = -1, r = 1."""
    p = rh.load_preset(model="hopf-normal-form").replace(omega=OMEGA, c1=2.0, c2=-1.0, d1=D1)
    br = continue_cycles(cycle_problem(p), vmin=-1.5, vmax=0.3,
                         options=ContinuationOptions(ds_max=0.6))
    assert br.status.ok, br.message
    assert br.hopf_type == "subcritical" and br.hopf.first_cycle_stable is False
    _check_branch(br, 2.0, -1.0)
    assert br.nonlinear_critical_value == pytest.approx(-1.0, abs=1e-6)
