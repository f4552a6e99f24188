"""Steady hunting amplitude at 170 km/h from y0 = 0.02 m against scipy (issue criterion 0.1 %)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from railhopf.simulation import simulate

from helpers import rhs_python, survey


@pytest.mark.slow
def test_hunting_amplitude_at_170_kmh_matches_scipy():
    params = survey()
    V = 170 / 3.6
    T = 20.0

    def yd_zero(t, x):  # extrema of y, located by scipy on its dense output
        return x[1]

    ref = solve_ivp(lambda t, x: rhs_python(params, V, x), (0.0, T), np.array([0.02, 0, 0, 0]), method="DOP853",
                    rtol=1e-12, atol=1e-14, events=[yd_zero])
    te, ye = ref.t_events[0], ref.y_events[0]
    amp_ref = np.abs(ye[te >= 0.75 * T][:, 0]).max()  # max |y| over the last quarter
    tr = simulate(params, V, (0.02, 0.0, 0.0, 0.0), T)  # default options (rtol 1e-9)
    assert tr.status.ok
    assert amp_ref > params.delta  # hunting with flange contact: the test exercises the switching
    assert tr.max_abs_y(0.25) == pytest.approx(amp_ref, rel=1e-3)  # issue criterion; measured 2e-11
    assert tr.is_converged_cycle()
