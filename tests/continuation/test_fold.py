"""The fast nonlinear critical speed (continuation/fold.py) against the full branch and against
the exact fold of the Bautin normal form."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import railhopf as rh
from railhopf import linear
from railhopf.continuation import (
    ContinuationOptions,
    FoldWarmStart,
    continue_hunting,
    fold_warm_start,
    nonlinear_critical_speed,
)
from railhopf.continuation.fold import WARM_SPEED_RTOL
from railhopf.results import Status

from helpers import survey

VMIN, VMAX = 100 / 3.6, 260 / 3.6


def test_fold_equals_the_full_branch_fold_on_survey2012():
    br = continue_hunting(survey(), vmin=VMIN, vmax=VMAX)
    r = nonlinear_critical_speed(survey(), vmin=VMIN, vmax=VMAX)
    assert r.status.ok, r.reason
    assert r.kind == "fold" and r.hopf_type == "subcritical"
    # the same Illinois/secant location with the same 1e-10 (scaled) bracket on both runs, from
    # different bracketing cycles: 1e-9 relative (the brief asks 1e-6)
    assert r.speed_ms == pytest.approx(br.folds[0].value, rel=1e-9)
    assert r.max_abs_lateral_m == pytest.approx(br.folds[0].max_abs_lateral_m, rel=1e-9)
    assert r.grazing_speed_ms == pytest.approx(br.grazing[0].value, rel=1e-9)
    # the Hopf point is the linear critical speed (both Brent on the spectral abscissa, 1e-8 m/s)
    assert r.hopf_speed_ms == pytest.approx(linear.critical_speed(survey(), vmin=VMIN, vmax=VMAX).critical_speed_ms,
                                            abs=1e-8)
    # the value documented (docs/continuation.md) before the corrector and step control changed:
    # 156.531023 km/h to its 9 printed digits
    assert r.speed_kmh == pytest.approx(156.531023, abs=1e-6)
    assert r.stats["n_cycles"] < 12  # the fold search takes large steps (the full branch: ~27)


def test_subcritical_bautin_fold_is_exact():
    """c1 = 2, c2 = -1: the fold of cycles is at mu = c1^2 / (4 c2) = -1, r = 1 (exact)."""
    p = rh.load_preset(model="hopf-normal-form").replace(omega=1.0, c1=2.0, c2=-1.0, d1=0.5)
    r = nonlinear_critical_speed(p, vmin=-1.5, vmax=0.3)
    assert r.status.ok, r.reason
    assert r.kind == "fold" and r.hopf_type == "subcritical"
    # integrator rtol 1e-10, Newton 1e-9 scaled: the branch test's 1e-6 (measured ~1e-11)
    assert r.speed_ms == pytest.approx(-1.0, abs=1e-6)
    assert r.max_abs_lateral_m == pytest.approx(1.0, abs=1e-6)


def test_supercritical_bautin_reports_the_hopf_point():
    """c1 = -2, c2 = 1: the cycles grow from the supercritical Hopf point at mu = 0 to a fold at
    mu = 1 above it; no cycle exists below the Hopf point, which is then the critical value."""
    p = rh.load_preset(model="hopf-normal-form").replace(omega=1.0, c1=-2.0, c2=1.0, d1=0.5)
    r = nonlinear_critical_speed(p, vmin=-0.5, vmax=1.5)
    assert r.status.ok, r.reason
    assert r.kind == "hopf" and r.hopf_type == "supercritical"
    assert r.speed_ms == r.hopf_speed_ms
    assert r.speed_ms == pytest.approx(0.0, abs=1e-10)  # eigenvalues mu +- i omega: Brent to 1e-12


def test_failures_are_a_status_with_the_reason_and_a_remedy():
    r = nonlinear_critical_speed(survey(), vmin=100 / 3.6, vmax=150 / 3.6)  # below the Hopf point
    assert r.status is Status.NOT_FOUND
    assert "Hopf" in r.reason and "widen" in r.reason
    assert r.to_dict()["status"] == "not_found"  # JSON carries the code
    # a fold search that cannot reach the fold in the range says where it ended
    r = nonlinear_critical_speed(survey(), vmin=VMIN, vmax=VMAX,
                                 options=ContinuationOptions(max_amplitude=0.3, detect=("fold",)))
    assert r.status is Status.NOT_FOUND
    assert "km/h" in r.reason and "max_amplitude" in r.reason


def test_bad_input_raises():
    with pytest.raises(ValueError, match="vmin"):
        nonlinear_critical_speed(survey(), vmin=50.0, vmax=40.0)
    with pytest.raises(ValueError, match="fold"):
        nonlinear_critical_speed(survey(), vmin=VMIN, vmax=VMAX, options=ContinuationOptions(detect=("grazing",)))


def test_random_parameter_sets_fold_equals_the_full_branch():
    """Around survey2012 (every value scaled by 0.5..2): the fold search and the full branch
    give the same nonlinear critical speed. The fourth set is one where the branch steps over
    the flange turn in one step and the fold had to be located across it."""
    from helpers import random_params

    rng = np.random.default_rng(3)
    for _ in range(4):
        p = random_params(rng)
        br = continue_hunting(p, vmin=20 / 3.6, vmax=400 / 3.6)
        r = nonlinear_critical_speed(p, vmin=20 / 3.6, vmax=400 / 3.6)
        assert r.status.ok and br.status.ok, (r.reason, br.message)
        assert all(f.status.ok for f in br.folds)
        # both located to the 1e-10 (scaled) bracket, from different bracketing cycles; the fold
        # just past grazing is resolved to ~4e-8 relative (measured): the brief's 1e-6
        assert r.speed_ms == pytest.approx(br.nonlinear_critical_speed_ms, rel=1e-6)


# --- the fold from a warm start (the nominal fold of a study) -----------------------------------

# relative changes of survey2012 (each a factor of the nominal value), the kinds of a UQ sample:
# stiffnesses and dampers, conicity, the flange clearance (the fold moves with the grazing point),
# mass and geometry (a fold closer to grazing: the secant steps have to be halved)
PERTURBED = [dict(Kx=1.08, Cy=0.91, conicity=0.925), dict(Ky=1.07, C1=0.94, Kr=1.1), dict(delta=0.92),
             dict(m_w=1.1, b=0.95), dict(Kx=0.9, Ky=0.9, Cy=1.1, C1=1.1, conicity=1.1)]


@pytest.fixture(scope="module")
def nominal_fold():
    return fold_warm_start(survey(), vmin=VMIN, vmax=VMAX)


def _scaled(factors):
    p = survey()
    return p.replace(**{k: v * getattr(p, k) for k, v in factors.items()})


def test_warm_start_holds_the_nominal_fold(nominal_fold):
    ws = nominal_fold
    assert ws.ok and ws.model_name == survey().model.name
    # the fold 3.2e-7 m past flange contact: the secant runs on sqrt(penetration); the cycle's
    # largest excursion is its start, so the penetration grows one for one with the amplitude
    assert ws.coordinate == "penetration" and ws.x == pytest.approx(math.sqrt(3.215e-7), rel=1e-3)
    assert ws.kappa == pytest.approx(1.0, rel=1e-6) and ws.slope > 0
    assert ws.contacts == pytest.approx([1.0, 1.0], abs=1e-6)  # both flanges, as deep (a symmetric cycle)
    br = continue_hunting(survey(), vmin=VMIN, vmax=VMAX)
    assert ws.speed_ms == pytest.approx(br.nonlinear_critical_speed_ms, rel=1e-9)
    # from itself: one cycle, at the fold
    r = nonlinear_critical_speed(survey(), vmin=VMIN, vmax=VMAX, warm_start=ws)
    assert r.status.ok and r.stats["start"] == "warm" and r.stats["n_cycles"] == 1
    assert r.speed_ms == pytest.approx(br.nonlinear_critical_speed_ms, rel=1e-9)
    # plain data: a pickled copy (what a process or Dask worker receives) gives the same number
    r2 = nonlinear_critical_speed(survey(), vmin=VMIN, vmax=VMAX, warm_start=pickle.loads(pickle.dumps(ws)))
    assert r2.speed_ms == r.speed_ms
    assert ws.to_dict()["status"] == "success"


@pytest.mark.parametrize("factors", PERTURBED, ids=lambda f: ",".join(f"{k}x{v}" for k, v in f.items()))
def test_warm_start_fold_equals_the_full_branch_fold_on_perturbed_sets(nominal_fold, factors):
    q = _scaled(factors)
    r = nonlinear_critical_speed(q, vmin=VMIN, vmax=VMAX, warm_start=nominal_fold)
    br = continue_hunting(q, vmin=VMIN, vmax=VMAX)
    assert r.status.ok and br.status.ok, (r.reason, br.message)
    assert r.stats["start"] == "warm", r.stats.get("warm_start_failure")
    assert r.kind == "fold" and 1 <= r.stats["n_cycles"] <= 8
    # the brief's 1e-6 of the full branch's fold; measured 1e-11..8e-9 (the cycle is accepted
    # when its estimated distance from the fold's speed is below WARM_SPEED_RTOL = 1e-8 V; the
    # branch's fold is located to its 1e-10 bracket)
    assert r.speed_ms == pytest.approx(br.nonlinear_critical_speed_ms, rel=1e-6)
    assert r.stats["speed_error_estimate_ms"] <= WARM_SPEED_RTOL * r.speed_ms
    # V is stationary at the fold, the amplitude is not: the accepted cycle is within a fraction
    # of the penetration (~3e-7 m, 3.3e-5 of the amplitude) of the fold's (measured <= 6.7e-6)
    fold = min(br.folds, key=lambda f: f.value)
    assert r.max_abs_lateral_m == pytest.approx(fold.max_abs_lateral_m, rel=3.3e-5)
    assert r.hopf_speed_ms == pytest.approx(br.hopf.value, abs=1e-8)  # linear.critical_speed vs find_hopf


def test_warm_start_on_a_smooth_fold_of_the_bautin_normal_form():
    """c1 = 2, c2 = -1 -> c1 = 2.2, c2 = -1.1: the fold moves from mu = -1 to c1^2/(4 c2) = -1.1 at
    r = sqrt(-c1/(2 c2)) = 1 (exact); no switching surface: the secant runs on the amplitude."""
    p = rh.load_preset(model="hopf-normal-form").replace(omega=1.0, c1=2.0, c2=-1.0, d1=0.5)
    ws = fold_warm_start(p, vmin=-1.5, vmax=0.3)
    assert ws.ok and ws.coordinate == "amplitude" and ws.contacts is None
    r = nonlinear_critical_speed(p.replace(c1=2.2, c2=-1.1), vmin=-2.0, vmax=0.3, warm_start=ws)
    assert r.status.ok and r.stats["start"] == "warm"
    assert r.speed_ms == pytest.approx(-1.1, abs=1e-6)  # as the search from the Hopf point (measured 3e-12)
    assert r.max_abs_lateral_m == pytest.approx(1.0, abs=1e-6)


def test_failed_warm_start_falls_back_to_the_search_from_the_hopf_point(nominal_fold):
    # Kr = 1e9: the stiff flange puts the fold before grazing (Kr = 1e8 and below: after it), a
    # fold of another kind than the nominal one: refused, and the search from the Hopf point runs
    q = survey().replace(Kr=1e9)
    r = nonlinear_critical_speed(q, vmin=VMIN, vmax=VMAX, warm_start=nominal_fold)
    cold = nonlinear_critical_speed(q, vmin=VMIN, vmax=VMAX)
    assert r.status.ok and r.stats["start"] == "fallback"
    assert "not the nominal kind of fold" in r.stats["warm_start_failure"]
    assert r.speed_ms == cold.speed_ms and r.hopf_type == cold.hopf_type == "subcritical"
    assert cold.stats["start"] == "hopf"
    # a failure of the fallback is its status, with its reason (here: no Hopf point in the range)
    r = nonlinear_critical_speed(survey(), vmin=VMIN, vmax=150 / 3.6, warm_start=nominal_fold)
    assert r.status is Status.NOT_FOUND and "widen" in r.reason
    assert r.stats["start"] == "fallback" and "Hopf" in r.stats["warm_start_failure"]


def test_unusable_warm_start_says_why_and_is_not_tried():
    """Supercritical Bautin (c1 = -2, c2 = 1): the critical value is the Hopf point, no fold."""
    p = rh.load_preset(model="hopf-normal-form").replace(omega=1.0, c1=-2.0, c2=1.0, d1=0.5)
    ws = fold_warm_start(p, vmin=-0.5, vmax=1.5)
    assert not ws.ok and ws.status is Status.NOT_FOUND and "Hopf point" in ws.reason
    r = nonlinear_critical_speed(p, vmin=-0.5, vmax=1.5, warm_start=ws)
    assert r.status.ok and r.kind == "hopf" and r.stats["start"] == "fallback"
    assert "not usable" in r.stats["warm_start_failure"]


def test_warm_start_of_another_model_or_type_is_refused(nominal_fold):
    p = rh.load_preset(model="hopf-normal-form").replace(omega=1.0, c1=2.0, c2=-1.0, d1=0.5)
    with pytest.raises(ValueError, match="warm_start is a fold of model"):
        nonlinear_critical_speed(p, vmin=-1.5, vmax=0.3, warm_start=nominal_fold)
    with pytest.raises(ValueError, match="FoldWarmStart"):
        nonlinear_critical_speed(survey(), vmin=VMIN, vmax=VMAX, warm_start={"z": 1})
    assert isinstance(nominal_fold, FoldWarmStart)
