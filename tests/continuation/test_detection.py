"""Location of a special point between two cycles: a zero of the test function is located, a
jump of it is not (the Illinois iteration closes its bracket on either). The corrector is
replaced by a known map from the arclength to the parameter, so the test function is known."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from railhopf.continuation import detection
from railhopf.continuation.palc import BranchPoint
from railhopf.results import Status

#: the discretisation the fake cycles are on (the location only asks which equations)
DISC = SimpleNamespace(equations="full-period")


def _locate(monkeypatch, lam_of_s, bound):
    def correct(disc, a, s, options, guess=None):
        return SimpleNamespace(converged=True, z=np.array([0.0, lam_of_s(s)]))

    def make_point(problem, res, t_prev, t=None):
        return BranchPoint(res.z, np.asarray(t_prev, float), None, None, 0, DISC)

    monkeypatch.setattr(detection, "correct", correct)
    monkeypatch.setattr(detection, "make_point", make_point)
    problem = SimpleNamespace(z_scale=np.ones(2))
    options = SimpleNamespace(locate_max_iter=60, locate_tol=1e-10)
    t = np.array([0.0, 1.0])
    a = BranchPoint(np.array([0.0, lam_of_s(0.0)]), t, None, None, 0, DISC)
    b = BranchPoint(np.array([0.0, 2.0]), t, None, None, 0, DISC)  # arclength 2 from a along t
    return detection.locate("bound", problem, a, b, options, bound=bound)


def test_a_zero_of_the_test_function_is_located(monkeypatch):
    pt, status, _, g = _locate(monkeypatch, lambda s: s, 1.2)
    assert status is Status.SUCCESS
    assert pt.lam() == pytest.approx(1.2, abs=1e-9) and g < 1e-9


def test_a_jump_of_the_test_function_is_only_bracketed(monkeypatch):
    """lam(s) jumps from 0.5 to 1.5 at s = 1: the test lam - 1.2 changes sign there without a
    zero, and the bracket closes on s = 1 with |g| >= 0.3."""
    pt, status, _, g = _locate(monkeypatch, lambda s: 0.5 * s if s < 1.0 else s + 0.5, 1.2)
    assert status is Status.BRACKETED
    assert g >= 0.3 - 1e-9
