"""The continuation driver's names in one module: the starts (defined in ``starts.py``), the
driver (``driver.py``), the grazing bridge's speeds (``bridge.py``) and the branch assembly
(``assemble.py``). ``railhopf.continuation`` exports the public ones."""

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
