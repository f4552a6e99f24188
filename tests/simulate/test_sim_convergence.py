"""Order of convergence with and without locating the switches (docs/integrator.md has the
numbers). Run: survey2012 at 170 km/h from y0 = 0.02 m for 2 s -- 64 crossings of the flange and
damper surfaces. Reference: solve_ivp DOP853 at rtol 1e-13 restarted at every crossing."""

import numpy as np
import pytest
from sim_reference import scipy_reference

from railhopf.simulation import IntegratorOptions, simulate

from helpers import survey

T = 2.0
N = 200


@pytest.fixture(scope="module")
def reference():
    params = survey()
    te = np.linspace(0.0, T, N + 1)
    _, xs, cross, _ = scipy_reference(params, 170 / 3.6, (0.02, 0, 0, 0), T, t_eval=te, rtol=1e-13, atol=1e-16)
    assert cross.size > 50
    return params, xs


def _err(params, ref, switching, **opts):
    tr = simulate(params, 170 / 3.6, (0.02, 0, 0, 0), T, options=IntegratorOptions(save_dt=T / N, **opts),
                  switching=switching)
    assert tr.status.ok
    return float((np.abs(tr.states - ref) / np.abs(ref).max(axis=0)).max())


def test_fixed_step_order_is_eight_only_with_switch_location(reference):
    params, ref = reference
    # rtol/atol so loose that every step is accepted: the steps are h (shortened only to end on
    # a switching surface), so the global error shows the order of the method directly
    hs = np.array([8e-3, 4e-3, 2e-3, 1e-3])
    on = np.array([_err(params, ref, True, rtol=0.5, atol=1e3, first_step=h, max_step=h) for h in hs])
    off = np.array([_err(params, ref, False, rtol=0.5, atol=1e3, first_step=h, max_step=h) for h in hs])
    slope_on = np.polyfit(np.log(hs), np.log(on), 1)[0]
    slope_off = np.polyfit(np.log(hs), np.log(off), 1)[0]
    assert slope_on > 7.0  # measured 7.8 (order 8; the last point nears the reference's 1e-12)
    assert slope_off < 3.5  # measured ~2.5: steps across a kink of f' are O(h^3) locally
    assert on[-1] < 1e-10 < off[-1]


def test_adaptive_error_follows_tolerance_only_with_switch_location(reference):
    params, ref = reference
    for rtol in (1e-7, 1e-9, 1e-11):
        e_on = _err(params, ref, True, rtol=rtol, atol=rtol * 1e-3)
        e_off = _err(params, ref, False, rtol=rtol, atol=rtol * 1e-3)
        # with switching the global error is ~1x rtol (tolerance proportionality) ...
        assert e_on < 20 * rtol
        # ... without it the kinks leave an error many times larger at the same tolerance
        assert e_off > 5 * e_on
