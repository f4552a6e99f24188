"""Where the shared reference data live, and a skip when they are not there.

The data (Manchester benchmark files, EN 15302 reference cases) are not shipped with railhopf:
the CI clone has ``shared/`` beside the repository folder, a developer's checkout may not."""

from __future__ import annotations

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"


def shared_file(*parts: str) -> Path:
    """The path of a shared data file; skips the test with the path when it is absent."""
    p = SHARED.joinpath(*parts)
    if not p.exists():
        pytest.skip(f"shared reference data not found: {p} (the checkout needs shared/ beside the repository)")
    return p
