"""The nonlinear critical speed of any model from its attractors: hunting is started from
several disturbances above the linear critical speed, followed down in speed like a down-sweep
(periodic, quasi-periodic or chaotic, symmetric or not, with or without flange contact), and
the speed where it dies is bracketed to a resolution with a persistence test on the envelope
of the lateral channel. See docs/sweeps.md ("The nonlinear critical speed of any vehicle").

Public API
----------
nonlinear_critical_speed(params, *, vmin=None, vmax=None, resolution_ms=0.1, starts=DEFAULT_STARTS,
                         runner=None, options=AttractorOptions()) -> NonlinearCriticalSpeedResult
nonlinear_critical_speed_by_attractors   the same function, under the name ``railhopf`` exports
                                         (``railhopf.continuation.nonlinear_critical_speed`` is
                                         the fold of cycles by continuation)
AttractorOptions, Start, DEFAULT_STARTS  how each speed is tested; where the starts come from
envelope_verdict(amplitudes, death_level, rtol)   the persistence test on window envelopes
"""

from .options import DEFAULT_STARTS, AttractorOptions, Start
from .persistence import Verdict, envelope_verdict, run_speed, trend_verdict
from .result import NonlinearCriticalSpeedResult
from .search import nonlinear_critical_speed

nonlinear_critical_speed_by_attractors = nonlinear_critical_speed

__all__ = ["nonlinear_critical_speed", "nonlinear_critical_speed_by_attractors", "AttractorOptions", "Start",
           "DEFAULT_STARTS", "NonlinearCriticalSpeedResult", "Verdict", "envelope_verdict", "trend_verdict", "run_speed"]
