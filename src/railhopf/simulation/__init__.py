"""Nonlinear time simulation of any model: compiled DOP853 with exact switching.

>>> import railhopf as rh
>>> tr = rh.simulate(rh.load_preset("survey2012"), 170 / 3.6, (0.02, 0, 0, 0), 5.0)
>>> tr.status.ok and tr.max_abs_y() > 0.0091
True

Public API
----------
IntegratorOptions            tolerances, step limits, switching, divergence limits, sampling
simulate(...)                -> Trajectory (time history, crossings, Poincare points, measures)
steady_state(...)            -> SteadyState (steady measures only; the mode for sweeps)
simulate_batch(...)          many runs in parallel, in input order
lyapunov_exponents(...)      -> LyapunovResult (largest exponents, variational flow + QR)
Trajectory, SteadyState, Crossing, IntegratorStats   result records
measures                     max_abs_y, max_abs_psi, rms, dominant_frequency, poincare_points,
                             is_converged_cycle (functions of a Trajectory)
status_from_code             kernel status code -> railhopf.results.Status

The compiled kernels are in ``railhopf.compiled.integrator`` (``flow`` for shooting with the
variational equations, ``integrate`` for everything else); see docs/integrator.md.
"""

from .. import _aliases
from . import measures
from .batch import default_workers, simulate_batch
from .lyapunov import LyapunovResult, lyapunov_exponents
from .options import IntegratorOptions, status_from_code
from .simulation import simulate, steady_state
from .trajectory import Crossing, IntegratorStats, SteadyState, Trajectory

# every submodule is imported above: the old names railhopf.simulate[.<module>] become these modules
_aliases.alias_simulation()

__all__ = [
    "IntegratorOptions", "simulate", "steady_state", "simulate_batch", "Trajectory", "SteadyState", "Crossing",
    "IntegratorStats", "measures", "status_from_code", "default_workers", "lyapunov_exponents", "LyapunovResult",
]
