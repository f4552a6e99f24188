"""The branch so far (``checkpoint``): what a stopped run keeps is exactly the cycles the complete
run computes first, in arclength order, with status INTERRUPTED."""

from __future__ import annotations

import json

import numpy as np

from railhopf.continuation import continue_hunting
from railhopf.results import Status, dumps

from helpers import survey

VMIN, VMAX = 100 / 3.6, 260 / 3.6


def _same_cycles(part, full, n):
    """The first n cycles of ``full`` are those of ``part``, bit for bit."""
    for name in ("values", "x0", "period_s", "lateral_max_m", "lateral_min_m", "floquet_multipliers", "stable",
                 "grazing_overlap_m"):
        np.testing.assert_array_equal(getattr(part, name)[:n], getattr(full, name)[:n], err_msg=name)


def test_checkpoints_from_the_hopf_point_grow_by_one_cycle():
    saved = []
    full = continue_hunting(survey(), vmin=VMIN, vmax=VMAX, checkpoint=saved.append)
    assert full.status.ok
    # one at the start cycle, then one per cycle kept: every cycle of the branch but the last,
    # which is the cycle located at 260 km/h in place of the step beyond it
    assert [b.values.size for b in saved] == list(range(1, full.values.size))
    for b in saved:
        assert b.status is Status.INTERRUPTED and b.special_points == () and b.hopf == full.hopf
        assert b.stats["end"] == "interrupted" and f"the {b.values.size} cycle" in b.message
    _same_cycles(saved[-1], full, full.values.size - 1)
    d = json.loads(dumps(saved[-1]))  # a valid, complete JSON document (no NaN)
    assert d["status"] == "interrupted" and len(d["branch"]) == full.values.size - 1


def test_checkpoints_of_a_start_from_simulation_keep_arclength_order():
    """Both runs from a simulated cycle: while the first (against the tangent, towards the Hopf
    point) runs, its cycles come before the start; the second run's follow it."""
    saved = []
    full = continue_hunting(survey(), vmin=VMIN, vmax=VMAX, start="simulation", start_value=200 / 3.6,
                            checkpoint=saved.append)
    assert full.status.ok
    last = saved[-1]
    # the first run ends at the amplitude floor (that point dropped), the second past 260 km/h
    # (replaced by the cycle at the bound): the rest is the branch
    assert last.values.size == full.values.size - 1
    _same_cycles(last, full, last.values.size)
    # one cycle more each time, but once: the second run begins where the first left the branch
    # (the same cycles, the start cycle last); while the first ran, the start was the last cycle
    sizes = [b.values.size for b in saved]
    steps = np.diff(sizes)
    assert sizes[0] == 1 and set(steps) == {0, 1} and list(steps).count(0) == 1
    k = int(np.flatnonzero(steps == 0)[0]) + 1
    np.testing.assert_array_equal(saved[k].x0, saved[k - 1].x0)
    assert all(np.array_equal(b.x0[-1], saved[0].x0[0]) for b in saved[:k + 1])


def test_checkpoints_of_a_switched_branch():
    """switch_branch hands out the new branch so far the same way (cycle-pitchfork: the
    asymmetric cycles from its branch point at mu = 0, test_switching)."""
    import railhopf as rh
    from railhopf.continuation import continue_cycles, cycle_problem, switch_branch

    p = rh.load_preset(model="cycle-pitchfork")
    br = continue_cycles(cycle_problem(p), vmin=-0.4, vmax=0.2, start="cycle", start_value=-0.3, x0=[1.0, 0.0, 0.0])
    saved = []
    nb = switch_branch(br, br.branch_points[0], checkpoint=saved.append)
    assert nb.status.ok and saved and all(b.start == "branch_point" for b in saved)
    assert [b.values.size for b in saved] == list(range(1, len(saved) + 1))
    # the new branch ends where it rejoins the symmetric one (that cycle dropped) or at a range
    # bound (the cycle there located in place of the step beyond it)
    clipped = nb.stats["end"] in ("upper", "lower")
    assert saved[-1].values.size == nb.values.size - clipped
    _same_cycles(saved[-1], nb, saved[-1].values.size)
