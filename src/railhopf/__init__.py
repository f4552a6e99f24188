"""railhopf: hunting of a railway wheelset — Hopf bifurcation, limit cycles and critical speeds.

The public API (see the README and docs/):

>>> import railhopf as rh
>>> p = rh.load_preset("survey2012")
>>> round(rh.critical_speed(p).critical_speed_kmh, 2)
160.0
"""

__version__ = "0.1.0"

from .errors import ConfigError, ParameterError, RailhopfError  # noqa: E402
from .params import (  # noqa: E402
    VARIANTS,
    WheelsetParams,
    apply_overrides,
    available_presets,
    load_config,
    load_preset,
    resolve_params,
)
from .results import Provenance, Status  # noqa: E402
from .linear import (  # noqa: E402
    calibrate,
    compare_variants,
    critical_speed,
    critical_speed_map,
    eigen,
    linear_matrix,
    spectral_abscissa,
)
from .units import kmh_to_ms, ms_to_kmh  # noqa: E402

__all__ = [
    "__version__", "ConfigError", "ParameterError", "RailhopfError", "VARIANTS", "WheelsetParams",
    "apply_overrides", "available_presets", "load_config", "load_preset", "resolve_params", "Provenance",
    "Status", "calibrate", "compare_variants", "critical_speed", "critical_speed_map", "eigen",
    "linear_matrix", "spectral_abscissa", "kmh_to_ms", "ms_to_kmh",
]
