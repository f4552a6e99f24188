"""Parameter studies (one and two parameters), their runners and their resumable store.

* :mod:`.study` — one bifurcation diagram per value of a parameter (the survey's Figs 6–11);
* :mod:`.maps` — two-parameter maps: the linear critical speed over two parameters, and the
  brute-force hunting amplitude over (speed, parameter);
* :mod:`.runners` — local thread pool (default), process pool or Dask cluster (``--scheduler``);
* :mod:`.store` — one record per finished point on disk, atomic final outputs, ``--resume``.
"""

# lazy: railhopf.sweep imports .store and .runners, and .study imports railhopf.sweep
_WHERE = {
    "AmplitudeMap": "maps", "amplitude_map": "maps", "critical_speed_map": "maps",
    "DaskRunner": "runners", "LocalRunner": "runners", "ThreadRunner": "runners", "SerialRunner": "runners", "make_runner": "runners",
    "ResultStore": "store", "Study": "study", "parameter_study": "study",
}
__all__ = list(_WHERE)


def __getattr__(name):
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
