import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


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
