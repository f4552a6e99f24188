"""Many runs in one call, in parallel over the cores.

The compiled loop is declared ``nogil=True``, so plain threads run it truly in parallel with no
process start-up, no pickling and one copy of numba's compiled code. Every item is validated
before any runs (bad input raises at once); afterwards a numerical failure of one item is its own
``status`` and does not affect the others. Results come back in input order.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ..errors import ParameterError
from ..models.params import model_of
from .options import IntegratorOptions
from .simulation import _validate, simulate, steady_state


def default_workers() -> int:
    """Cores available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _broadcast(params_list_or_params, speeds, x0s):
    single = hasattr(type(params_list_or_params), "model")
    plist = [params_list_or_params] if single else list(params_list_or_params)
    if not plist:
        raise ParameterError("params is an empty list; give a parameter set or a list of them")
    dims = {model_of(p).dim for p in plist}
    if len(dims) != 1:
        raise ParameterError(f"the parameter sets belong to models with different state dimensions {sorted(dims)}")
    d = dims.pop()
    sp = np.atleast_1d(np.asarray(speeds, dtype=float))
    if sp.ndim != 1:
        raise ParameterError(f"speeds must be a number or a 1-D sequence of speeds [m/s], got shape {sp.shape}")
    xa = np.asarray(x0s, dtype=float)
    if xa.ndim == 1:
        xa = xa[None, :]
    if xa.ndim != 2 or xa.shape[1] != d:
        raise ParameterError(f"x0s must be one state ({d} numbers) or a list of states, got shape {np.shape(x0s)}")
    sizes = {len(plist), sp.size, xa.shape[0]} - {1}
    if len(sizes) > 1:
        raise ParameterError(f"cannot broadcast {len(plist)} parameter sets, {sp.size} speeds and {xa.shape[0]} "
                             "initial states: each must have length 1 or the common length")
    n = sizes.pop() if sizes else 1
    pick = lambda seq, i: seq[0] if len(seq) == 1 else seq[i]  # noqa: E731
    return [(pick(plist, i), float(pick(sp, i)), np.array(pick(xa, i))) for i in range(n)]


def simulate_batch(params_list_or_params, speeds, x0s, duration: float, *,
                   options: IntegratorOptions = IntegratorOptions(), workers: int | None = None,
                   steady: bool = False, tail_fraction: float = 0.25, switching: bool | None = None) -> list:
    """Run :func:`simulate` (or :func:`steady_state` with ``steady=True``) for many inputs.

    Parameters
    ----------
    params_list_or_params : a parameter set or a sequence of them (of models of one dimension)
    speeds : float or sequence of float
        Speeds [m/s].
    x0s : one state or a sequence of states
    duration : float
        Simulated time [s] of every run.
    options : IntegratorOptions
    workers : int or None
        Threads (default: all cores available). 1 runs serially.
    steady : bool
        Return ``SteadyState`` results (no time histories; the cheap mode for sweeps).
    tail_fraction : float
        Tail window of the steady measures (``steady=True`` only).

    Inputs of length 1 are broadcast to the common length.

    Returns
    -------
    list of Trajectory or SteadyState, in input order, each with its own ``status``.

    Raises
    ------
    ParameterError
        Inputs that cannot be broadcast, or any invalid item (checked before anything runs).
    """
    items = _broadcast(params_list_or_params, speeds, x0s)
    for prm, v, x in items:
        _validate(prm, v, x, duration, options, switching, 0.0, 0.0, None)
    if workers is None:
        workers = default_workers()
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ParameterError(f"workers={workers!r} must be an integer >= 1 or None (all cores)")

    if steady:
        def run(item):
            prm, v, x = item
            return steady_state(prm, v, x, duration, tail_fraction=tail_fraction, options=options,
                                switching=switching)
    else:
        def run(item):
            prm, v, x = item
            return simulate(prm, v, x, duration, options=options, switching=switching)

    if workers == 1 or len(items) == 1:
        return [run(it) for it in items]
    with ThreadPoolExecutor(max_workers=min(workers, len(items))) as pool:
        return list(pool.map(run, items))


__all__ = ["simulate_batch", "default_workers"]
