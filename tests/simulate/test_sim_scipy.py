"""Agreement with scipy.integrate.solve_ivp on the survey2012 wheelset.

Reference right-hand side: tests/helpers.rhs_python (plain Python, written independently of the
kernels). Relative error = max over samples of |ours - ref| / (max-norm of the reference
trajectory, per component): the state components differ in scale (m, m/s, rad, rad/s) and all
cross zero, so a pointwise relative error would be meaningless.

* plain solve_ivp (DOP853, rtol 1e-12, atol 1e-14; it knows nothing of the kinks): 1e-7, the
  issue's criterion. At this tolerance scipy's own error across the kinks is ~1e-9 (its error
  control shrinks the steps there), so it is a valid reference at 1e-7.
* solve_ivp restarted at every crossing (each surface a terminal event): smooth pieces, so a
  much better reference: we require 1e-9 and the crossing times to 1e-9 s.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from sim_reference import scipy_reference

from railhopf.simulation import IntegratorOptions, simulate

from helpers import rhs_python, survey

T = 2.0
N = 400
X0S = [(0.02, 0.0, 0.0, 0.0), (0.005, 0.1, 0.002, -0.1), (-0.012, 0.0, 0.003, 0.2)]
TIGHT = IntegratorOptions(rtol=1e-12, atol=1e-14, save_dt=T / N)


def _rel_err(ours, ref):
    scale = np.abs(ref).max(axis=0)
    return float((np.abs(ours - ref) / scale).max())


@pytest.mark.parametrize("speed_kmh", [150.0, 165.0, 200.0])
def test_states_agree_with_plain_solve_ivp(speed_kmh):
    params = survey()
    V = speed_kmh / 3.6
    te = np.linspace(0.0, T, N + 1)
    n_flange = 0
    for x0 in X0S:
        ours = simulate(params, V, x0, T, options=TIGHT)
        # every run crosses the damper surface twice a period, and the set crosses the flange often
        assert ours.status.ok and ours.n_switches >= 15
        n_flange += sum(c.surface.startswith("flange") for c in ours.crossings)
        ref = solve_ivp(lambda t, x: rhs_python(params, V, x), (0.0, T), np.array(x0), method="DOP853",
                        rtol=1e-12, atol=1e-14, t_eval=te)
        np.testing.assert_allclose(ours.t_s, te, rtol=0, atol=1e-12)
        assert _rel_err(ours.states, ref.y.T) < 1e-7
    assert n_flange >= 10


@pytest.mark.parametrize("speed_kmh, x0", [(150.0, X0S[1]), (165.0, X0S[2]), (200.0, X0S[0])])
def test_states_and_crossings_agree_with_event_restart_reference(speed_kmh, x0):
    params = survey()
    V = speed_kmh / 3.6
    te = np.linspace(0.0, T, N + 1)
    ts, xs, cross, _ = scipy_reference(params, V, x0, T, t_eval=te)
    ours = simulate(params, V, x0, T, options=TIGHT)
    assert _rel_err(ours.states, xs) < 1e-9
    ct = np.array([c.t_s for c in ours.crossings])
    cross = cross[cross > 0.0]  # the reference also reports psid = 0 at t = 0 when x0 has psid = 0
    assert ct.size == cross.size
    # both locate the roots on a 7th-order interpolant of a ~1e-12 accurate solution
    np.testing.assert_allclose(ct, cross, rtol=0, atol=1e-9)
    # the recorded direction is the sign of dg/dt at the crossing: yd for the flange surfaces,
    # psidd (central difference of the reference samples, 5 ms apart) for psid = 0
    for c in ours.crossings:
        if c.surface.startswith("flange"):
            slope = np.interp(c.t_s, ts, xs[:, 1])
        else:
            slope = np.interp(c.t_s + 2.5e-3, ts, xs[:, 3]) - np.interp(c.t_s - 2.5e-3, ts, xs[:, 3])
        assert np.sign(slope) == c.direction


@pytest.mark.parametrize("rtol", [1e-10, 1e-13])
def test_shallow_stiff_flange_touch_entered_with_the_free_step(rtol):
    """Kr = 1e10 N/m, a cycle just past grazing (156.53108 km/h, one period): a left-flange touch
    1.8e-9 m deep and 4.2e-5 s long, entered with a step of the free motion (~3 ms, 8 periods of
    the 2.6 kHz flange mode). That trial's error estimate was ~1e13 and the exit located on its
    interpolant at 98 % of the step; the aims ran out and, at rtol 1e-13, the step was taken across
    the exit (left 4.4e-5 s late). Reference: solve_ivp restarted at every crossing, with steps of
    at most 1 us around the touch so that its event check sees it."""
    params = survey().replace(Kr=1e10)
    V = 43.48085460235916
    x0 = (0.009100001244341094, 0.0, -0.00022931386126741113, -0.21739250669910654)
    T1 = 0.20975071483501728
    te = np.linspace(0.0, T1, 21)
    _, xs, cross, _ = scipy_reference(params, V, x0, T1, t_eval=te, rtol=1e-13, atol=1e-16,
                                      fine=(0.1045, 0.1052, 1e-6))
    ours = simulate(params, V, x0, T1, options=IntegratorOptions(rtol=rtol, atol=rtol * 1e-3, save_dt=T1 / 20))
    assert ours.status.ok
    ct = np.array([c.t_s for c in ours.crossings])
    assert ct.size == cross.size == 6  # the touch: crossings 3 and 4
    # measured 2.6e-9 s (rtol 1e-10: the entry, at 1.7e-4 m/s, is where a 4e-13 m error shows)
    # and 2.6e-12 s (rtol 1e-13)
    np.testing.assert_allclose(ct, cross, rtol=0, atol=1e-8 if rtol > 1e-12 else 1e-10)
    assert _rel_err(ours.states, xs) < 1e2 * rtol  # measured 9.6e-10 (rtol 1e-10), 1.3e-12 (1e-13)
