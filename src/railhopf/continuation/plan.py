"""What ``continue_hunting`` does when only ``params`` is given: the speed range, the options
and the start, each derived from the model. ``railhopf continue`` passes what the user typed
and None (or ``'auto'``) for the rest, so the command and the API follow the same branch.

The rules:

* range: 100-260 km/h for the survey wheelset (the 2012 survey's range); for another model
  0.6-1.4 x its linear critical speed (searched in 1-200 m/s);
* options: ``ContinuationOptions()`` with the model's ``continuation_defaults``;
* start ``'auto'``: a model with a ``simulation_start`` f (a vehicle: 0.92) starts from the cycle
  simulated at f x its linear critical speed in the range and follows it each way to its first
  fold (``max_folds=1`` unless the options set one): the car's branch from its supercritical
  Hopf point folds at 113 m/s and then winds between 111 and 113 m/s at ~5 s per cycle, far
  from the large hunting cycle (docs/findings/vehicle-continuation.md). Every other model, and
  a parameter other than the speed, starts at the Hopf point; so does a vehicle without a linear
  critical speed in the range, or whose simulation decays (``continue_hunting`` then says so in
  ``stats['auto_start_failure']``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..errors import ParameterError
from ..models.params import model_of
from .options import ContinuationOptions
from .reasons import speed_text

#: the survey wheelset's default range [m/s]: the 2012 survey's 100-260 km/h
SURVEY_RANGE_MS = (100.0 / 3.6, 260.0 / 3.6)

#: the default range of another model, in units of its linear critical speed
RANGE_FACTORS = (0.6, 1.4)

#: values of ``start``
STARTS = ("auto", "hopf", "simulation", "cycle")


def default_speed_range(params) -> tuple[float, float]:
    """The default speed range [m/s] of the model of ``params``: the survey's 100-260 km/h for
    the survey wheelset, else :data:`RANGE_FACTORS` x its linear critical speed.

    Raises ParameterError when the model has no linear critical speed in 1-200 m/s (the range
    must then be given)."""
    from ..linear import critical_speed
    from ..models.registry import DEFAULT_MODEL

    model = model_of(params)
    if model.name == DEFAULT_MODEL:
        return SURVEY_RANGE_MS
    r = critical_speed(params)
    if not r.status.ok:
        raise ParameterError(f"no linear critical speed of {model.name!r} in 1-200 m/s ({r.message}) to take the "
                             "default speed range from: give vmin and vmax")
    return RANGE_FACTORS[0] * r.critical_speed_ms, RANGE_FACTORS[1] * r.critical_speed_ms


def default_options(params, **changes) -> ContinuationOptions:
    """``ContinuationOptions()`` with the model's ``continuation_defaults`` and then ``changes``
    (any field of ContinuationOptions)."""
    return ContinuationOptions(**{**dict(model_of(params).continuation_defaults), **changes})


@dataclass(frozen=True)
class HuntingPlan:
    """How ``continue_hunting`` runs: the range, the start and the options.

    Attributes
    ----------
    vmin, vmax : float   the range (m/s for the speed, SI for another parameter)
    start : 'hopf' | 'simulation' | 'cycle'
    start_value : float or None   the start's parameter value (m/s for the speed)
    options : ContinuationOptions
    automatic : bool   whether the model's ``simulation_start`` rule chose the start (start
        'auto' on a model that has one); the branch's ``stats['auto_start']`` then says what it chose
    factor : float or None   the model's ``simulation_start``, when the rule applied
    critical_speed_ms : float   the linear critical speed in the range the rule used (nan if none)
    note : str   one line: what the rule chose and why ('' when it did not apply)
    """

    vmin: float
    vmax: float
    start: str
    start_value: float | None
    options: ContinuationOptions
    automatic: bool = False
    factor: float | None = None
    critical_speed_ms: float = math.nan
    note: str = ""


def speed_range(params, vmin=None, vmax=None, *, param: str = "V") -> tuple[float, float]:
    """``(vmin, vmax)`` with an end that is None taken from :func:`default_speed_range`.

    Raises ParameterError for a parameter other than the speed without both ends (there is no
    default range of Kx or conicity)."""
    if vmin is not None and vmax is not None:
        return vmin, vmax
    if param != "V":
        raise ParameterError(f"param={param!r}: there is no default range of a parameter other than the speed V; "
                             f"give vmin and vmax (the range of {param}, SI)")
    lo, hi = default_speed_range(params)
    return (lo if vmin is None else vmin), (hi if vmax is None else vmax)


def hunting_plan(params, *, vmin=None, vmax=None, param: str = "V", start: str = "auto", start_value=None,
                 x0=None, ramp_from=None, options: ContinuationOptions | None = None) -> HuntingPlan:
    """The range, start and options ``continue_hunting`` runs with for these arguments (the same
    arguments, same defaults; see the module's rules). Costs up to two linear critical speed
    searches (a vehicle: about a second each), nothing for the survey wheelset.

    Raises ParameterError for an unknown ``start``, for ``start='auto'`` with a ``start_value``,
    ``x0`` or ``ramp_from`` (they belong to an explicit start) and where :func:`speed_range` does.
    """
    if start not in STARTS:
        raise ParameterError(f"start={start!r}; allowed: {', '.join(repr(s) for s in STARTS)}")
    vmin, vmax = speed_range(params, vmin, vmax, param=param)
    if options is None:
        options = default_options(params)
    if start != "auto":
        return HuntingPlan(vmin, vmax, start, start_value, options)
    for name, value in (("start_value", start_value), ("x0", x0), ("ramp_from", ramp_from)):
        if value is not None:
            raise ParameterError(f"{name}={value!r} with start='auto': give start='simulation' (or 'cycle' for x0) "
                                 "with it; 'auto' chooses the start itself")
    factor = model_of(params).simulation_start
    if factor is None or param != "V":
        return HuntingPlan(vmin, vmax, "hopf", None, options)
    from ..linear import critical_speed

    lin = critical_speed(params, vmin=vmin, vmax=vmax)
    if not lin.status.ok:
        return HuntingPlan(vmin, vmax, "hopf", None, options, True, factor,
                           note=f"the Hopf point: no linear critical speed in the range for the simulated start "
                                f"({lin.message})")
    vc = lin.critical_speed_ms
    v0 = factor * vc
    if not vmin <= v0 <= vmax:
        return HuntingPlan(vmin, vmax, "hopf", None, options, True, factor, vc,
                           note=f"the Hopf point: {factor:g} x the linear critical speed, {speed_text(v0)}, lies "
                                "outside the range")
    if options.max_folds is None:
        options = dataclasses.replace(options, max_folds=1)
    return HuntingPlan(vmin, vmax, "simulation", v0, options, True, factor, vc,
                       note=f"the cycle simulated at {factor:g} x the linear critical speed, at {speed_text(v0)}, "
                            f"followed each way to fold {options.max_folds}")


__all__ = ["SURVEY_RANGE_MS", "RANGE_FACTORS", "STARTS", "HuntingPlan", "default_speed_range", "default_options",
           "speed_range", "hunting_plan"]
