"""The pseudo-arclength step's guard against a corrector that lands on another part of the
solution set (geometry only: the chord to the new cycle against the step on the plane)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from railhopf.continuation.palc import _jumped


def _setup(n=4):
    problem = SimpleNamespace(z_scale=np.ones(n))
    e = np.eye(n)
    base = SimpleNamespace(z=np.zeros(n), t=e[0])
    return problem, base, e


def test_a_step_along_a_smooth_branch_is_kept():
    problem, base, e = _setup()
    ds = 0.01
    # a curved branch: the chord leaves the tangent by ds^2 kappa / 2 (kappa = 5)
    z = ds * e[0] + 0.5 * 5.0 * ds**2 * e[1]
    t = (e[0] + 5.0 * ds * e[1]) / math.hypot(1.0, 5.0 * ds)
    assert not _jumped(problem, base, z, t, ds)


def test_a_landing_far_along_the_plane_is_rejected():
    """The tangent at the landing point is parallel to the base's (a far part of the same
    branch), but the cycle is 10 steps away on the plane."""
    problem, base, e = _setup()
    ds = 0.01
    assert _jumped(problem, base, ds * e[0] + 10 * ds * e[2], e[0], ds)


def test_a_sharp_corner_within_the_step_is_kept():
    """Past a grazing point the branch turns by up to ~80 degrees within a step: the chord to
    the plane is ds / cos(a), which the allowance 3 ds / cos(a) covers."""
    problem, base, e = _setup()
    ds = 0.01
    a = math.radians(80.0)
    t = math.cos(a) * e[0] + math.sin(a) * e[1]
    z = ds * e[0] + ds * math.tan(a) * e[1]
    assert not _jumped(problem, base, z, t, ds)
    # the same corner 4 times farther out is not a corner
    assert _jumped(problem, base, ds * e[0] + 4 * ds * math.tan(a) * e[1] / math.cos(a), t, ds)
