"""Variants of the built-in Cooperrider car that several benchmarks run."""

from __future__ import annotations

import tempfile
from pathlib import Path


def constrained_car() -> str:
    """A temporary vehicle file of the car on the constrained (rigid) normal contact, written as a
    user would (docs/vehicles.md, "Constrained normal contact"): 50 states, no wheel bounce."""
    path = Path(tempfile.mkdtemp(prefix="railhopf-bench-")) / "cooperrider_car_constrained.toml"
    path.write_text('base = "cooperrider-car"\nname = "cooperrider-car-constrained"\nnormal_contact = "constrained"\n')
    return str(path)
