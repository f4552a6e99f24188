"""Uncertainty of the critical speeds of survey2012: the PCE against a large Monte Carlo run,
Saltelli indices against the PCE's analytic ones, and failed samples counted, never hidden."""

from __future__ import annotations

import math

import numpy as np
import pytest

import railhopf as rh
from railhopf.results import Status
from railhopf.uncertainty.quantities import CriticalSpeedQuantity, critical_speed_uq

SPEC = {"parameters": {"Kx": {"tolerance": "±10 %"}, "Cy": {"tolerance": "±10 %"},
                       "conicity": {"dist": "uniform", "low": 0.19, "high": 0.21}}}


@pytest.fixture(scope="module")
def survey():
    return rh.load_preset("survey2012")


@pytest.fixture(scope="module")
def mc(survey):
    # 4000 samples of Vc at ~0.3 ms each
    return critical_speed_uq(survey, SPEC, quantity="vc", method="mc", n_samples=4000, seed=11,
                             operating_speed=155 / 3.6)


def test_pce_mean_std_of_vc_match_a_large_monte_carlo(survey, mc):
    pce = critical_speed_uq(survey, SPEC, quantity="vc", method="pce", n_samples=64, seed=3,
                            operating_speed=155 / 3.6)
    assert pce.status is Status.SUCCESS and mc.n_failed == 0
    # MC's own standard errors: std/sqrt(n) for the mean, ~std/sqrt(2 n) for the std; the PCE
    # (degree chosen by leave-one-out on 64 runs of a smooth function) is far more accurate than
    # both, so 4 standard errors of the MC bound the difference (false alarm ~6e-5)
    se_mean = mc.std_ms / math.sqrt(mc.n_samples)
    se_std = mc.std_ms / math.sqrt(2 * mc.n_samples)
    assert abs(pce.mean_ms - mc.mean_ms) < 4 * se_mean
    assert abs(pce.std_ms - mc.std_ms) < 4 * se_std
    # P(Vc < 155 km/h): binomial standard error of the MC estimate, 4 of them
    p = mc.p_hunting
    assert abs(pce.p_hunting - p) < 4 * math.sqrt(p * (1 - p) / mc.n_samples) + 1e-3
    # the MC mean's interval is the one of statistics.mean_ci, in m/s, around the sample mean
    assert mc.mean_ci_ms.covers(mc.mean_ms)


def test_saltelli_indices_agree_with_the_pce(survey):
    sal = critical_speed_uq(survey, SPEC, quantity="vc", method="saltelli", n_samples=512, seed=2)
    pce = critical_speed_uq(survey, SPEC, quantity="vc", method="pce", n_samples=64, seed=3)
    for n in SPEC["parameters"]:
        # SALib's bootstrap half-width at N = 512 is ~0.02-0.05 for these indices; 0.05 absolute
        assert sal.sobol.total[n] == pytest.approx(pce.sobol.total[n], abs=0.05)
        assert sal.sobol.first_order[n] == pytest.approx(pce.sobol.first_order[n], abs=0.05)
    # the response is nearly additive: total ~ first order for every input (PCE, exact on the fit)
    assert sum(pce.sobol.first_order.values()) > 0.98


def test_failed_samples_are_counted_and_excluded(survey):
    # a range that holds the Hopf point only for the softer yaw springs: the others fail
    spec = {"parameters": {"Kx": {"dist": "uniform", "low": 0.5e6, "high": 1.3e6}}}
    vmax = rh.critical_speed(survey).critical_speed_ms  # Vc grows with Kx
    r = critical_speed_uq(survey, spec, quantity="vc", method="lhs", n_samples=40, seed=0, vmin=1.0, vmax=vmax)
    assert 0 < r.n_failed < r.n_samples and r.status is Status.PARTIAL
    bad = ~r.ok
    assert all(s == "not_found" for s, b in zip(r.sample_status, bad) if b)
    assert np.all(r.samples[bad, 0] > survey.Kx)  # exactly the stiffer springs failed
    assert r.mean_ms == pytest.approx(np.mean(r.values_ms[r.ok]), rel=1e-12)
    assert r.to_dict()["status_counts"]["not_found"] == r.n_failed


def test_sample_warnings_are_collected(survey):
    spec = {"parameters": {"C1": {"dist": "uniform", "low": 1.6e4, "high": 1.8e4}}}  # negative-slope dampers
    r = critical_speed_uq(survey, spec, quantity="vc", method="mc", n_samples=8)
    assert r.stats["warnings"]["DamperWarning"]["count"] == 8


def test_quantity_is_picklable(survey):
    import pickle

    f = pickle.loads(pickle.dumps(CriticalSpeedQuantity(survey, "vnl", 100 / 3.6, 200 / 3.6)))
    v, st = f({"Kx": survey.Kx})
    assert st == "success" and v * 3.6 == pytest.approx(156.531, abs=1e-3)
    # the nominal fold, located once by prepare(), travels with the pickled quantity (what the
    # process and Dask workers receive): the worker's samples start from it
    q = CriticalSpeedQuantity(survey, "vnl", 100 / 3.6, 200 / 3.6)
    ws = q.prepare()
    assert ws.ok and q.prepare() is ws
    w = pickle.loads(pickle.dumps(q))
    assert w.__dict__["_nominal_fold"].speed_ms == ws.speed_ms
    v2, st2, info = w.sample({"Kx": 1.05 * survey.Kx})
    assert st2 == "success" and info == {"start": "warm"}
    cold = CriticalSpeedQuantity(survey, "vnl", 100 / 3.6, 200 / 3.6, warm_start=None)
    v3, st3, info3 = cold.sample({"Kx": 1.05 * survey.Kx})
    assert info3 == {"start": "hopf"} and v2 == pytest.approx(v3, rel=1e-6)  # measured ~1e-10


def test_vnl_study_starts_its_samples_from_the_nominal_fold(survey):
    """A Saltelli design of V_nl (N = 2, 3 inputs: 10 runs >= WARM_START_MIN_RUNS): every sample
    from the nominal fold, counted; the same values (1e-6 relative, the brief's bound) as the
    search of every sample from its Hopf point."""
    kw = dict(quantity="vnl", method="saltelli", n_samples=2, seed=4, vmin=100 / 3.6, vmax=200 / 3.6)
    warm = critical_speed_uq(survey, SPEC, **kw)
    cold = critical_speed_uq(survey, SPEC, warm_start=None, **kw)
    assert warm.n_failed == cold.n_failed == 0
    assert warm.stats["vnl_start"] == {"warm": 10} and cold.stats["vnl_start"] == {"hopf": 10}
    assert warm.stats["warm_start"]["status"] == "success" and "warm_start" not in cold.stats
    np.testing.assert_allclose(warm.values_ms, cold.values_ms, rtol=1e-6)
    # a study too small to pay for the nominal fold does without it
    small = critical_speed_uq(survey, SPEC, quantity="vnl", method="mc", n_samples=2, vmin=100 / 3.6, vmax=200 / 3.6)
    assert small.stats["vnl_start"] == {"hopf": 2}


def test_unknown_parameter_in_spec(survey):
    with pytest.raises(rh.ParameterError, match="did you mean 'Kx'"):
        critical_speed_uq(survey, {"parameters": {"kx": {"tolerance": "±10 %"}}})
