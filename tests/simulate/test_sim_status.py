"""Statuses and input validation: a numerical failure is a status, bad input an exception."""

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import railhopf as rh
from railhopf.errors import ParameterError
from railhopf.results import Status
from railhopf.simulation import IntegratorOptions, simulate, steady_state

from helpers import rhs_python, survey


def _negative_damper():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # DamperWarning: negative dissipation is the point here
        return survey().replace(C1=0.0, C2=-5e5)


@pytest.mark.parametrize("speed_kmh", [250.0, 400.0])
def test_negative_dissipation_damper_diverges_quickly(speed_kmh):
    tr = simulate(_negative_damper(), speed_kmh / 3.6, (0.001, 0, 0, 0), 60.0)
    assert tr.status is Status.DIVERGED and tr.stop_reason == "diverged"
    # psid blows up in finite time (the damper force ~ -v|v| feeds energy): stopped at the limit,
    # after a fraction of a second of simulated time and a few hundred steps, not at 60 s
    assert tr.t_end_s < 1.0 and tr.n_steps < 1000
    assert abs(tr.final_state[3]) > rh.get_model("survey-wheelset").limits()[3]
    ss = steady_state(_negative_damper(), speed_kmh / 3.6, (0.001, 0, 0, 0), 60.0)
    assert ss.status is Status.DIVERGED and ss.t_end_s == tr.t_end_s


def test_displacement_limit_ends_the_run_where_it_is_crossed():
    opts = IntegratorOptions(divergence_limits={"y": 0.01})  # below the 10.48 mm hunting amplitude
    tr = simulate(survey(), 170 / 3.6, (0.005, 0, 0, 0), 20.0, options=opts)
    assert tr.status is Status.DIVERGED and tr.t_end_s < 20.0
    assert abs(tr.final_state[0]) > 0.01
    # the limit is checked at step ends (steps here are < 10 ms): before the last step it held
    assert np.abs(tr.y_m[tr.t_s < tr.t_end_s - 0.01]).max() <= 0.01


def test_step_cap_gives_max_steps():
    tr = simulate(survey(), 170 / 3.6, (0.02, 0, 0, 0), 20.0, options=IntegratorOptions(max_steps=50))
    assert tr.status is Status.MAX_STEPS and tr.n_steps == 50 and tr.t_end_s < 20.0
    assert tr.to_dict()["status"] == "max_steps"


def test_speed_ramp_matches_scipy_and_stops_at_v_stop():
    params = survey()
    V0, rate = 170 / 3.6, -2.0  # m/s, m/s^2
    te = np.linspace(0.0, 2.0, 201)
    tr = simulate(params, V0, (0.02, 0, 0, 0), 2.0, speed_rate=rate,
                  options=IntegratorOptions(rtol=1e-12, atol=1e-14, save_dt=0.01))
    ref = solve_ivp(lambda t, x: rhs_python(params, V0 + rate * t, x), (0, 2.0), np.array([0.02, 0, 0, 0]),
                    method="DOP853", rtol=1e-12, atol=1e-14, t_eval=te)
    scale = np.abs(ref.y.T).max(axis=0)
    assert (np.abs(tr.states - ref.y.T) / scale).max() < 1e-7  # as the constant-speed agreement test
    v_stop = V0 - 3.0
    tr = simulate(params, V0, (0.02, 0, 0, 0), 10.0, speed_rate=rate, v_stop=v_stop)
    assert tr.status.ok and tr.stop_reason == "v_stop"
    assert tr.t_end_s == pytest.approx(1.5, abs=1e-12)  # (V0 - v_stop) / |rate|
    assert tr.speed_at(tr.t_end_s) == pytest.approx(v_stop, abs=1e-9)


@pytest.mark.parametrize("kwargs, word", [
    (dict(speed=0.0), "speed"),
    (dict(speed=-3.0), "speed"),
    (dict(x0=(0.0, 0.0, 0.0)), "x0"),
    (dict(x0=(np.nan, 0, 0, 0)), "x0"),
    (dict(duration=-1.0), "duration"),
    (dict(speed_rate=-10.0), "v_stop"),  # reaches V <= 0 within the run
    (dict(speed_rate=1.0, v_stop=10.0), "v_stop"),  # never reached
])
def test_bad_input_raises_naming_the_argument(kwargs, word):
    args = dict(speed=40.0, x0=(0.005, 0, 0, 0), duration=10.0)
    args.update(kwargs)
    with pytest.raises(ParameterError, match=word):
        simulate(survey(), args.pop("speed"), args.pop("x0"), args.pop("duration"), **args)


def test_options_validate_and_reject_misspelt_names():
    with pytest.raises(ParameterError, match="rtol"):
        IntegratorOptions(rtol=2.0)
    with pytest.raises(ParameterError, match="save_dt"):
        IntegratorOptions(save_dt=0.0)
    with pytest.raises(ParameterError, match="did you mean 'rtol'"):
        IntegratorOptions().replace(rtoll=1e-8)
    assert IntegratorOptions().replace(rtol=1e-8).rtol == 1e-8


@pytest.mark.parametrize("big", [1e154, 1e200, 1e300])
def test_overflowing_state_ends_at_once_as_diverged(big):
    """A state whose derivative overflows made the first step size NaN, which no step test
    caught: the run never ended. Now the integrator stops at t0 with DIVERGED (a limit of
    10 s wall time stands for 'does not hang'; the run takes microseconds)."""
    import time

    t = time.perf_counter()
    tr = simulate(survey(), 45.0, (0.0, 0.0, 0.0, big), 1.0,
                  options=IntegratorOptions(divergence_limits={"psid": 1e308}))
    assert time.perf_counter() - t < 10.0
    assert tr.status is Status.DIVERGED and tr.t_end_s == 0.0


def test_collapsing_step_size_ends_as_step_too_small():
    """At t0 = 1e12 s a time step can be no finer than 10 ulp of t = 1.2e-3 s, far coarser than
    rtol 1e-13 allows for a hunting motion: STEP_TOO_SMALL at once, not an endless loop."""
    opts = IntegratorOptions(rtol=1e-13, atol=1e-20, save_dt=None)
    tr = simulate(survey(), 45.0, (0.02, 0.0, 0.0, 0.0), 1.0, t0=1e12, options=opts)
    assert tr.status is Status.STEP_TOO_SMALL, tr.status


def test_wall_clock_limit_and_ctrl_c_end_with_what_was_computed():
    """A run that passes its wall-clock limit, or is interrupted (Ctrl-C arrives as a
    KeyboardInterrupt between chunks), ends INTERRUPTED with the chunks done, consistent with a
    run of that length (the same states where both have samples, to the chunk-restart level)."""
    p = survey()
    opts = IntegratorOptions(max_wall_s=1e-9)
    tr = simulate(p, 170 / 3.6, (0.02, 0.0, 0.0, 0.0), 20.0, options=opts)
    assert tr.status is Status.INTERRUPTED and tr.stop_reason == "interrupted"
    assert 0.0 < tr.t_end_s < 20.0 and tr.t_s[-1] == pytest.approx(tr.t_end_s)
    calls = []

    def progress(done, total):
        calls.append(done)
        if len(calls) == 3:
            raise KeyboardInterrupt

    tr2 = simulate(p, 170 / 3.6, (0.02, 0.0, 0.0, 0.0), 20.0, progress=progress)
    assert tr2.status is Status.INTERRUPTED and tr2.t_end_s == pytest.approx(calls[-1])
    full = simulate(p, 170 / 3.6, (0.02, 0.0, 0.0, 0.0), tr2.t_end_s)
    # chunk restarts re-select the first step: agreement to the tolerance level (rtol 1e-9)
    np.testing.assert_allclose(tr2.states[-1], full.states[-1], atol=1e-7)


def _interrupt_after(seconds):
    """Ctrl-C as the interpreter delivers it: a KeyboardInterrupt in the main thread."""
    import _thread
    import threading

    timer = threading.Timer(seconds, _thread.interrupt_main)
    timer.start()
    return timer


def test_ctrl_c_during_one_long_compiled_run_ends_it_within_a_step(python_sigint):
    """One long run (no chunks) runs its compiled loop in a worker thread: Ctrl-C stops it at its
    next step, well before the end, with every sample so far -- the same samples, bit for bit,
    as an uninterrupted run (the same steps up to there)."""
    import time as _time

    p = survey()
    x0 = (0.02, 0.0, 0.0, 0.0)
    duration = 5000.0  # about 2.5 s of compiled work for the 4-state wheelset
    timer = _interrupt_after(0.3)
    t = _time.perf_counter()
    try:
        tr = simulate(p, 170 / 3.6, x0, duration)
        wall = _time.perf_counter() - t
    except KeyboardInterrupt:  # delivered after the run ended: the machine was too fast or too slow
        pytest.fail("the interrupt did not reach the run")
    finally:
        timer.cancel()
    assert tr.status is Status.INTERRUPTED and tr.stop_reason == "interrupted"
    assert 0.0 < tr.t_end_s < duration and wall < 0.3 + 1.0
    assert tr.t_s[-1] <= tr.t_end_s and tr.states.shape[0] == tr.t_s.shape[0]
    full = simulate(p, 170 / 3.6, x0, float(tr.t_s[-1]) + 1.0)
    k = tr.t_s.shape[0] - 1  # the samples before the last step, which the shorter run also takes
    np.testing.assert_array_equal(tr.states[:k], full.states[:k])


def test_a_short_run_stays_in_the_calling_thread():
    """Below the threshold no worker thread is started (its start would be a noticeable part of
    a short run); from a worker thread the loop is called directly too."""
    import threading

    from railhopf.simulation import simulation as S

    seen = []
    real = S._interruptible
    S._interruptible = lambda *a: (seen.append(threading.current_thread().name), real(*a))[1]
    try:
        simulate(survey(), 170 / 3.6, (0.02, 0.0, 0.0, 0.0), 1.0)
        assert seen == []
        simulate(survey(), 170 / 3.6, (0.02, 0.0, 0.0, 0.0), 60.0)
        assert seen == ["MainThread"]
        th = threading.Thread(target=simulate, args=(survey(), 170 / 3.6, (0.02, 0.0, 0.0, 0.0), 60.0))
        th.start()
        th.join()
        assert seen == ["MainThread"]
    finally:
        S._interruptible = real


def test_steady_state_interrupted_raises(python_sigint):
    """A steady state measured on part of its window is none: Ctrl-C propagates."""
    timer = _interrupt_after(0.3)
    try:
        with pytest.raises(KeyboardInterrupt):
            steady_state(survey(), 170 / 3.6, (0.02, 0.0, 0.0, 0.0), 5000.0)
    finally:
        timer.cancel()
