"""Shared pieces of every result object: the ``Status`` enum, ``Provenance`` and JSON helpers.

Every result is a frozen dataclass that carries its data, a ``status`` whose value is the human
message, the numbers that say how it was computed, and a ``provenance`` (parameters, variant,
options, version). ``to_dict()`` is what the CLI prints with ``--json``; nothing else is.
"""

from __future__ import annotations

import dataclasses
import enum
import json
import math
import platform
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import ParameterError


class Status(enum.Enum):
    """Outcome of a numerical routine. The value is the message a user reads."""

    SUCCESS = "success"
    DIVERGED = "diverged: the state left the allowed region or became non-finite"
    MAX_STEPS = "max_steps: the step cap was reached before the end time"
    STEP_TOO_SMALL = "step_too_small: the step size fell below the floating-point resolution"
    NEWTON_FAILED = "newton_failed: the Newton corrector did not converge"
    NOT_CONVERGED = "not_converged: the iteration stopped before meeting its tolerance"
    NOT_FOUND = "not_found: nothing was found in the searched range"
    BRACKETED = "bracketed: located only to within a bracketing interval"
    INTERRUPTED = "interrupted: stopped by Ctrl-C or the wall-clock limit; the result holds what was computed"
    PARTIAL = "partial: some samples failed; they are excluded from the statistics and counted in n_failed"
    FAILED = "failed: too few samples succeeded to compute the statistics (see n_failed and notes)"
    CHECK_FAILED = "check_failed: a consistency check of the model did not hold (the message names what)"

    @property
    def ok(self) -> bool:
        return self is Status.SUCCESS

    @property
    def code(self) -> str:
        return self.value.split(":", 1)[0]

    @classmethod
    def from_code(cls, code: str) -> "Status":
        """The status whose :attr:`code` is ``code`` (as written to JSON, CSV and the stores)."""
        for s in cls:
            if s.code == code:
                return s
        raise ParameterError(f"status code {code!r} is unknown; allowed: "
                             + ", ".join(repr(s.code) for s in cls))


def _version() -> str:
    from ._version import __version__

    return __version__


@dataclass(frozen=True)
class Provenance:
    """What produced a result: parameters (SI), variant, options and software versions."""

    params: dict
    variant: str
    options: dict = field(default_factory=dict)
    preset: str | None = None
    railhopf_version: str = field(default_factory=_version)
    python_version: str = field(default_factory=platform.python_version)

    @classmethod
    def of(cls, params, options=None, **extra_options) -> "Provenance":
        opts = {}
        if options is not None:
            opts.update(to_jsonable(dataclasses.asdict(options)) if dataclasses.is_dataclass(options) else dict(options))
        opts.update(to_jsonable(extra_options))
        return cls(params=params.as_dict(), variant=params.variant, options=opts, preset=params.source)

    def to_dict(self) -> dict:
        return to_jsonable(dataclasses.asdict(self))


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, enums, dataclasses and non-finite floats to JSON values."""
    if isinstance(obj, enum.Enum):
        return obj.code if isinstance(obj, Status) else obj.value
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        if hasattr(obj, "to_dict"):
            return obj.to_dict()
        return to_jsonable(dataclasses.asdict(obj))
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    return obj


def dumps(obj: Any, **kw) -> str:
    """JSON text of a result or plain structure; NaN/inf become null so the output is valid JSON."""
    data = obj.to_dict() if hasattr(obj, "to_dict") else to_jsonable(obj)
    return json.dumps(data, indent=kw.pop("indent", 2), allow_nan=False, **kw)


__all__ = [
    "Status", "Provenance", "to_jsonable", "dumps",
]
