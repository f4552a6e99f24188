"""Multiple shooting (continuation/multishoot.py): its Jacobian against finite differences of its
residual, and its solution and monodromy against single shooting on a mild survey2012 cycle."""

from __future__ import annotations

import numpy as np
import pytest

from railhopf.continuation import continue_hunting, cycle_problem, floquet_multipliers
from railhopf.continuation.multishoot import evaluate_multi, split
from railhopf.continuation.newton import newton
from railhopf.continuation.po import MultipleShooting
from railhopf.continuation.shooting import IntegratorSettings, evaluate

from helpers import survey

M = 4  # segments


@pytest.fixture(scope="module")
def cycle():
    br = continue_hunting(survey(), vmin=100 / 3.6, vmax=260 / 3.6)
    k = int(np.argmin(np.abs(br.speed_kmh - 200.0)))  # a stable flange-contact cycle, 6 switches
    return cycle_problem(survey()), np.concatenate([br.x0[k], [br.period_s[k], br.values[k]]])


def test_jacobian_equals_finite_differences(cycle):
    pr, z = cycle
    tight = IntegratorSettings(rtol=1e-12, atol=1e-14)
    Z = split(pr, z, M, tight)
    Z[3] += 1e-4 * pr.x_scale[3]  # off the cycle: a generic point, not a solution
    ev = evaluate_multi(pr, Z, M, tight)
    assert ev.ok
    S = np.concatenate([np.tile(pr.x_scale, M), [pr.T_scale, pr.lam_scale]])
    fd = np.empty_like(ev.jacobian)
    for j in range(Z.size):
        h = 1e-6 * S[j]
        e = np.zeros(Z.size)
        e[j] = h
        fd[:, j] = (evaluate_multi(pr, Z + e, M, tight, False).residual
                    - evaluate_multi(pr, Z - e, M, tight, False).residual) / (2 * h)
    # central differences of flows at rtol 1e-12: truncation ~h^2, rounding/step-selection noise
    # ~1e-14 / 1e-6 of the scale: 1e-5 of the largest entry (as the single-shooting FD test)
    np.testing.assert_allclose(ev.jacobian * S, fd * S, atol=1e-5 * np.abs(ev.jacobian * S).max())


def test_agrees_with_single_shooting_on_a_mild_cycle(cycle):
    pr, z = cycle
    st = IntegratorSettings()
    Z = split(pr, z, M, st)
    ev = evaluate_multi(pr, Z, M, st)
    # the single-shooting cycle cut into segments solves the multiple-shooting equations: the
    # residual is the integrator's error over a segment (rtol 1e-10 on states ~1e-2 .. 0.4)
    assert np.abs(ev.residual).max() < 1e-9
    single = evaluate(pr, z, st)
    # the product of the segments' monodromies is the one-flow monodromy (different steps:
    # both good to the integrator's ~1e-9 relative)
    np.testing.assert_allclose(ev.monodromy, single.monodromy, atol=1e-7 * np.abs(single.monodromy).max())
    mu_m = floquet_multipliers(ev.monodromy, single.jacobian[:4, 4])
    mu_s = floquet_multipliers(single.monodromy, single.jacobian[:4, 4])
    np.testing.assert_allclose(np.abs(mu_m.multipliers), np.abs(mu_s.multipliers), atol=1e-7)
    assert mu_m.trivial_error < 1e-7  # as on the single-shooting branch
    # Newton on the multiple-shooting system, speed fixed, from a perturbed start (cut into
    # segments along its own orbit): the same cycle
    c = np.zeros(z.size)
    c[-1] = 1.0
    z0 = z + 1e-3 * np.concatenate([pr.x_scale, [pr.T_scale, 0.0]]) * np.sin(np.arange(z.size))
    res = newton(MultipleShooting(pr, st, M), z0, c, z[-1], max_iter=12, max_update=np.inf, stall=False)
    assert res.converged and res.iterations <= 8, res.reason
    assert res.disc.segments == M and res.ev.monodromy.shape == (4, 4)
    # both solved to a scaled Newton update of 1e-9
    np.testing.assert_allclose(res.z[:4] / pr.x_scale, z[:4] / pr.x_scale, atol=1e-7)
    assert res.z[-2] == pytest.approx(z[-2], rel=1e-8)


def test_auto_switches_to_multiple_shooting_on_strongly_unstable_bautin_cycles():
    """Supercritical Bautin normal form (c1 = -2, c2 = 1): past the fold at mu = 1 the cycles are
    unstable with multiplier exp(T g'(r)), 1.4e4 at r = 1.2 (where single shooting is stopped
    by max_multiplier) and 8e6 at r = 1.3. With shooting='auto' the corrector switches to
    multiple shooting there, and the cycles still match the exact formulas."""
    import math

    import railhopf as rh
    from railhopf.continuation import ContinuationOptions, continue_cycles

    p = rh.load_preset(model="hopf-normal-form").replace(omega=1.0, c1=-2.0, c2=1.0, d1=0.5)
    single = continue_cycles(cycle_problem(p), vmin=-0.5, vmax=1.5,
                             options=ContinuationOptions(max_amplitude=1.3, shooting="single"))
    assert "max_multiplier" in single.message and single.stats["shooting"] == "single"
    assert 1.15 < single.max_abs_lateral_m.max() < 1.25
    br = continue_cycles(cycle_problem(p), vmin=-0.5, vmax=1.5,
                         options=ContinuationOptions(max_amplitude=1.3, shooting="auto"))
    assert br.status.ok, br.message
    assert br.stats["shooting"] == "single+multiple" and br.stats["n_cycles_multiple_shooting"] > 10
    r = br.max_abs_lateral_m
    assert r.max() > 1.29  # single shooting stops at 1.2
    # the same tolerances as the single-shooting normal-form test (test_normal_form.py)
    np.testing.assert_allclose(br.values, 2 * r**2 - r**4, atol=1e-6)
    np.testing.assert_allclose(br.period_s, 2 * math.pi / (1.0 + 0.5 * r**2), rtol=1e-6)
    mult = np.exp(br.period_s * (-4 * r**2 + 4 * r**4))
    assert mult.max() > 1e6
    np.testing.assert_allclose(br.floquet_multipliers[:, 1].real, mult, rtol=1e-5, atol=1e-10)
    assert br.trivial_error.max() < 1e-7
