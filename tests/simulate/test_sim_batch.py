"""simulate_batch: input order, per-item status, same results as one-by-one runs."""

import warnings

import numpy as np
import pytest

from railhopf.errors import ParameterError
from railhopf.results import Status
from railhopf.simulation import simulate, simulate_batch, steady_state

from helpers import survey


def test_batch_in_input_order_with_a_failing_item():
    base = survey()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bad = base.replace(C1=0.0, C2=-5e5)  # diverges
    params = [base, bad, base, base, base, base]
    speeds = np.array([150.0, 250.0, 160.0, 170.0, 180.0, 200.0]) / 3.6
    out = simulate_batch(params, speeds, (0.012, 0, 0, 0), 3.0, workers=2)
    assert [r.speed_ms for r in out] == list(speeds)
    assert out[1].status is Status.DIVERGED
    assert all(r.status.ok for i, r in enumerate(out) if i != 1)
    for prm, v, r in zip(params, speeds, out):  # threads do not change the arithmetic
        np.testing.assert_array_equal(r.final_state, simulate(prm, v, (0.012, 0, 0, 0), 3.0).final_state)


def test_steady_batch_broadcasts_states():
    x0s = [(0.001, 0, 0, 0), (0.02, 0, 0, 0)]
    out = simulate_batch(survey(), 158 / 3.6, x0s, 20.0, steady=True, workers=2)
    for x0, r in zip(x0s, out):
        assert r.max_abs_lateral_m == steady_state(survey(), 158 / 3.6, x0, 20.0).max_abs_lateral_m
    # subcritical Hopf: at 158 km/h (< Vc = 160) a small disturbance decays, a large one hunts
    assert out[0].max_abs_lateral_m < 0.5e-3 and not out[0].converged_cycle
    assert out[1].max_abs_lateral_m > survey().delta and out[1].converged_cycle


def test_batch_rejects_unbroadcastable_input_before_running():
    with pytest.raises(ParameterError, match="broadcast"):
        simulate_batch([survey()] * 2, [40.0, 41.0, 42.0], (0.01, 0, 0, 0), 1.0)
    with pytest.raises(ParameterError, match="speed"):
        simulate_batch(survey(), [40.0, -1.0], (0.01, 0, 0, 0), 1.0)
