"""Starts of a branch: what a failed start reports, and that the enum beside its message (not the
message's wording) decides what is tried next."""

from __future__ import annotations

import numpy as np
import pytest

from railhopf.continuation import ContinuationOptions, StartFailure, cycle_from_simulation, cycle_problem, starts
from railhopf.continuation.reasons import Outcome

from helpers import survey


def test_a_start_below_the_fold_decays_and_says_so():
    """Below the survey's fold of cycles (156.53 km/h, test_wheelset) no stable cycle exists: the
    simulated motion decays, and the outcome says so, with the enum and the numbers."""
    out = cycle_from_simulation(cycle_problem(survey()), 140 / 3.6, ContinuationOptions())
    assert out.value is None and out.failure is StartFailure.DECAYED
    assert out.message.startswith("the simulation decayed to the equilibrium (max|y - its equilibrium value| = ")
    pt, why = out  # the (point, message) pair
    assert pt is None and why == out.message


def test_a_failed_transient_is_tried_from_the_next_disturbance(monkeypatch):
    """A transient that fails is retried from the next, smaller, default disturbance; any other
    failure ends the start. The messages are swapped against their enums here: only the enums
    may steer."""
    problem = cycle_problem(survey())
    tried = []

    def settle(problem_, lam, options, x0, T_lin):
        tried.append(float(x0[problem_.lateral_index]))
        if len(tried) == 1:
            return Outcome.failed(StartFailure.TRANSIENT_FAILED, "the simulation decayed to the equilibrium")
        return Outcome.failed(StartFailure.DECAYED, "the transient simulation failed")

    monkeypatch.setattr(starts, "_settle", settle)
    out = cycle_from_simulation(problem, 200 / 3.6, ContinuationOptions())
    assert out.failure is StartFailure.DECAYED and out.message == "the transient simulation failed"
    # the survey's equilibrium on straight track is y = 0 exactly: the disturbances are 2 and 1.6
    # lateral scales (starts.DISTURBANCES), nothing else is tried
    scale = problem.x_scale[problem.lateral_index]
    np.testing.assert_allclose(tried, [2.0 * scale, 1.6 * scale], rtol=0, atol=1e-15)


def test_a_ramp_start_stops_at_motion_that_decays(monkeypatch):
    """cycle_from_ramp goes on to the next disturbance after a failed transient at the ramp's
    start, and stops when the carried motion decays (no other start carries anything there)."""
    calls = []

    def carried(problem, v_from, v_to, rate, options, disturbances):
        calls.append(disturbances)
        if len(calls) == 1:
            return Outcome.failed(StartFailure.TRANSIENT_FAILED, "first")
        return Outcome(np.zeros(problem.dim))

    monkeypatch.setattr(starts, "carried_state", carried)
    monkeypatch.setattr(starts, "cycle_from_simulation",
                        lambda *a, **k: Outcome.failed(StartFailure.DECAYED, "decayed"))
    out = starts.cycle_from_ramp(cycle_problem(survey()), 200 / 3.6, 150 / 3.6, 10 / 3.6, ContinuationOptions())
    assert out.failure is StartFailure.DECAYED
    assert out.message == "after the ramp from 200 km/h (55.5556 m/s): decayed"
    assert calls == [(2.0,), (1.6,)]


def test_carried_state_needs_a_disturbance():
    with pytest.raises(ValueError, match=r"disturbances=\(\)"):
        starts.carried_state(cycle_problem(survey()), 200 / 3.6, 150 / 3.6, 1.0, ContinuationOptions(), ())
