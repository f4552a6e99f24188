"""Steady-state measures and their consistency with independent evaluations."""

import numpy as np
import pytest

from railhopf.simulation import IntegratorOptions, measures, simulate, steady_state

from helpers import rhs_python, survey


@pytest.fixture(scope="module")
def hunting():
    return simulate(survey(), 170 / 3.6, (0.02, 0, 0, 0), 10.0, options=IntegratorOptions(save_dt=2e-4))


def test_poincare_points_lie_on_the_section(hunting):
    t, x = hunting.poincare_points()
    assert t.size > 40
    assert np.all(np.abs(x[:, 1]) < 1e-8)  # yd = 0 to root-finding accuracy (|yd| ~ 0.3 m/s scale)
    assert np.all(x[:, 0] > 0)
    # maxima: ydd < 0 there (plain-Python model, independent of the kernels)
    assert all(rhs_python(survey(), hunting.speed_ms, xi)[1] < 0 for xi in x)


def test_located_amplitude_bounds_the_samples(hunting):
    a, b = measures.tail_window(hunting, 0.25)
    sel = hunting.t_s >= a
    sampled = np.abs(hunting.y_m[sel]).max()
    # samples 0.2 ms apart miss the peak by at most ydd dt^2 / 8 ~ 10 * 4e-8 / 8 = 5e-8 m
    assert 0.0 <= hunting.max_abs_y() - sampled < 1e-7
    sampled_psi = np.abs(hunting.psi_rad[sel]).max()
    assert 0.0 <= hunting.max_abs_psi() - sampled_psi < 1e-7


def test_frequency_from_poincare_matches_spectrum(hunting):
    f_p = hunting.dominant_frequency(0.5)
    # FFT of the last 5 s: resolution 0.2 Hz, parabolic peak interpolation to ~1 % of that
    y = hunting.y_m[hunting.t_s >= 5.0]
    y = y - y.mean()
    n = 1 << 20
    spec = np.abs(np.fft.rfft(y * np.hanning(y.size), n))
    f_fft = np.argmax(spec) / (n * 2e-4)
    assert f_p == pytest.approx(f_fft, abs=0.01)
    assert 4.0 < f_p < 6.0


def test_converged_cycle_test(hunting):
    assert hunting.is_converged_cycle()
    short = simulate(survey(), 170 / 3.6, (0.02, 0, 0, 0), 0.6)  # still in the transient
    assert not short.is_converged_cycle(rtol=1e-6)
    decaying = simulate(survey(), 130 / 3.6, (0.005, 0, 0, 0), 10.0)  # stable: goes to rest
    assert not decaying.is_converged_cycle()
    assert decaying.max_abs_y() < 1e-4


def test_steady_state_equals_simulate(hunting):
    """Same kernel, no storage: identical steps, hence identical measures and final state."""
    ss = steady_state(survey(), 170 / 3.6, (0.02, 0, 0, 0), 10.0)
    tr = simulate(survey(), 170 / 3.6, (0.02, 0, 0, 0), 10.0)
    np.testing.assert_array_equal(ss.final_state, tr.final_state)
    assert ss.max_abs_lateral_m == pytest.approx(tr.max_abs_y(0.25), rel=1e-14)
    assert ss.max_abs_yaw_rad == pytest.approx(tr.max_abs_psi(0.25), rel=1e-14)
    assert ss.stats.n_accepted == tr.stats.n_accepted
    assert ss.converged_cycle and ss.frequency_hz == pytest.approx(tr.dominant_frequency(0.25), rel=1e-12)
    np.testing.assert_array_equal(ss.poincare_t_s, tr.poincare_t_s)
