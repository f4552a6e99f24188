import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


def pytest_configure(config):
    """With pytest-xdist, compile the two engines (the survey wheelset's specialised one and the
    generic one every other model runs on) once in the controller before the workers start:
    each worker would otherwise compile them itself, both at once, and the compilation (~40 s
    each on 2 cores, doubled when two compile side by side) would land in whichever test first
    touches an engine on each worker. The workers then load them from numba's on-disk cache."""
    if getattr(config.option, "numprocesses", None) in (None, 0) or hasattr(config, "workerinput"):
        return
    import time

    t = time.perf_counter()
    try:
        import numpy as np

        import railhopf as rh
        from railhopf.continuation import ContinuationOptions, continue_hunting
        from railhopf.simulation import simulate

        for params, lo, hi in ((rh.load_preset("survey2012"), 100 / 3.6, 260 / 3.6),
                               (rh.load_preset(model="hopf-normal-form"), -0.5, 0.5)):
            rh.critical_speed(params, vmin=lo, vmax=hi)
            simulate(params, 0.5 * (lo + hi), np.full(params.model.dim, 1e-4), 0.01)
            continue_hunting(params, vmin=lo, vmax=hi, start="hopf", options=ContinuationOptions(max_points=2))
    except Exception as exc:  # noqa: BLE001 - the tests themselves will show what is wrong
        print(f"engine warm-up failed ({type(exc).__name__}: {exc}); the tests compile as they go")
        return
    print(f"engines compiled (or loaded) once before the workers start: {time.perf_counter() - t:.1f} s")


@pytest.fixture(autouse=True)
def no_leaked_global_state():
    """Fail a test that leaves numba's thread count or matplotlib's rc changed."""
    import numba

    threads = numba.get_num_threads()
    rc = None
    try:
        import matplotlib

        rc = dict(matplotlib.rcParams)
    except ImportError:  # pragma: no cover
        pass
    yield
    assert numba.get_num_threads() == threads, "test changed numba's thread count"
    if rc is not None:
        import matplotlib

        changed = [k for k, v in matplotlib.rcParams.items() if k in rc and rc[k] != v and k != "backend"]
        assert not changed, f"test changed matplotlib rcParams: {changed[:5]}"


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler for a test of Ctrl-C, restored afterwards. A test run started in
    the background of a non-interactive shell (``cmd &``, nohup) inherits SIGINT ignored, and the
    interpreter then installs no handler: ``_thread.interrupt_main`` does nothing, and a subprocess
    ignores Ctrl-C too."""
    import signal

    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)
