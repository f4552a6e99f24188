"""The names of the continuation driver, where they were first defined: the starts
(``starts.py``), the driver (``driver.py``) and the ramp-length cap. Import from
``railhopf.continuation`` (or the module that defines a name)."""

from __future__ import annotations

from .assemble import assemble_branch, special_points
from .bridge import BRIDGE_SPEEDS
from .driver import continue_cycles, continue_hunting
from .starts import (
    DISTURBANCES,
    MAX_RAMP_S,
    carried_state,
    cycle_at,
    cycle_at_hopf,
    cycle_from_ramp,
    cycle_from_simulation,
)

_cycle_from_ramp = cycle_from_ramp

__all__ = [
    "cycle_at_hopf", "cycle_at", "cycle_from_simulation", "carried_state", "continue_cycles", "continue_hunting",
    "MAX_RAMP_S", "DISTURBANCES", "BRIDGE_SPEEDS", "cycle_from_ramp", "special_points", "assemble_branch",
]
