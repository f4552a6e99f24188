"""railhopf: hunting of railway vehicles — Hopf bifurcation, limit cycles and critical speeds.

The public API (see the README and docs/):

>>> import railhopf as rh
>>> p = rh.load_preset("survey2012")
>>> round(rh.critical_speed(p).critical_speed_kmh, 2)
160.0
"""

from . import _aliases  # noqa: E402
from ._version import __version__  # noqa: E402
from .errors import ConfigError, ParameterError, RailhopfError  # noqa: E402
from .units import kmh_to_ms, ms_to_kmh  # noqa: E402

# the module names of railhopf.simulation before its rename (one release)
_aliases.install_placeholders()

# Everything that needs numpy, scipy or numba is imported on first use, so that `import railhopf`
# (and `railhopf --version`) stays light.
_LAZY = {
    "calibrate": "linear", "compare_variants": "linear", "critical_speed": "linear",
    "critical_speed_map": "linear", "eigen": "linear", "linear_matrix": "linear", "spectral_abscissa": "linear",
    "Kernels": "models", "Model": "models", "Parameter": "models", "State": "models", "Surface": "models",
    "apply_overrides": "models", "available_models": "models", "available_presets": "models",
    "get_model": "models", "load_config": "models", "load_preset": "models", "register_model": "models",
    "resolve_params": "models",
    "WheelsetParams": "models.wheelset", "VARIANTS": "models.wheelset.params",
    "Provenance": "results", "Status": "results",
    "simulate": "simulation", "steady_state": "simulation", "simulate_batch": "simulation",
    "IntegratorOptions": "simulation", "Trajectory": "simulation", "SteadyState": "simulation",
    "bifurcation_diagram": "sweep", "ramp": "sweep", "SweepOptions": "sweep",
    "parameter_study": "studies", "amplitude_map": "studies",
    "continue_hunting": "continuation", "ContinuationOptions": "continuation", "stability_map": "continuation",
    # the fold-based nonlinear_critical_speed stays in railhopf.continuation: this one follows attractors
    "nonlinear_critical_speed_by_attractors": "attractors", "AttractorOptions": "attractors",
    "limit_cycles": "averaging", "amplitude_curve": "averaging", "hopf_criteria": "averaging",
    "AveragingOptions": "averaging", "compare_with_simulation": "averaging",
    "reproduce": "report", "ReproduceOptions": "report",
}

_SUBPACKAGES = ("simulation", "continuation", "models", "execution", "studies", "uncertainty", "report", "cli",
                "wheelrail", "attractors", "linear", "sweep", "averaging", "sensitivity", "plotting", "results",
                "engines", "io")


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    if name in _SUBPACKAGES:  # rh.simulation, rh.continuation, ... as after `import railhopf.<name>`
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["__version__", "ConfigError", "ParameterError", "RailhopfError", "kmh_to_ms", "ms_to_kmh", *_LAZY]
