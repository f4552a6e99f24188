"""railhopf: hunting of railway vehicles — Hopf bifurcation, limit cycles and critical speeds.

The public API (see the README and docs/):

>>> import railhopf as rh
>>> p = rh.load_preset("survey2012")
>>> round(rh.critical_speed(p).critical_speed_kmh, 2)
160.0
"""

__version__ = "0.3.0"

from .errors import ConfigError, ParameterError, RailhopfError  # noqa: E402
from .linear import (  # noqa: E402
    calibrate,
    compare_variants,
    critical_speed,
    critical_speed_map,
    eigen,
    linear_matrix,
    spectral_abscissa,
)
from .models import (  # noqa: E402
    Kernels,
    Model,
    Parameter,
    State,
    Surface,
    apply_overrides,
    available_models,
    available_presets,
    get_model,
    load_config,
    load_preset,
    register_model,
    resolve_params,
)
from .models.wheelset import WheelsetParams  # noqa: E402
from .models.wheelset.params import VARIANTS  # noqa: E402
from .results import Provenance, Status  # noqa: E402
from .units import kmh_to_ms, ms_to_kmh  # noqa: E402

# The nonlinear layers are imported on first use, so that `import railhopf` stays light.
# (`simulate` is not aliased: it is the name of the subpackage; use railhopf.simulate.simulate.)
_LAZY = {
    "steady_state": "simulate", "simulate_batch": "simulate",
    "IntegratorOptions": "simulate", "Trajectory": "simulate",
    "bifurcation_diagram": "sweep", "ramp": "sweep", "SweepOptions": "sweep",
    "parameter_study": "studies", "amplitude_map": "studies",
    "continue_hunting": "continuation", "ContinuationOptions": "continuation", "stability_map": "continuation",
    # the fold-based nonlinear_critical_speed stays in railhopf.continuation: this one follows attractors
    "nonlinear_critical_speed_by_attractors": "attractors", "AttractorOptions": "attractors",
    "limit_cycles": "averaging", "amplitude_curve": "averaging", "hopf_criteria": "averaging",
    "AveragingOptions": "averaging", "compare_with_simulation": "averaging",
    "reproduce": "report", "ReproduceOptions": "report",
}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "__version__", "ConfigError", "ParameterError", "RailhopfError", "VARIANTS", "WheelsetParams", "Model", "State",
    "Parameter", "Surface", "Kernels", "register_model", "get_model", "available_models",
    "apply_overrides", "available_presets", "load_config", "load_preset", "resolve_params", "Provenance",
    "Status", "calibrate", "compare_variants", "critical_speed", "critical_speed_map", "eigen",
    "linear_matrix", "spectral_abscissa", "kmh_to_ms", "ms_to_kmh", *_LAZY,
]
