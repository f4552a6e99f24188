"""Path-following of periodic orbits (hunting limit cycles) and of the equilibrium branch.

Single shooting with the event-aware integrator of ``railhopf.simulation`` (variational equations
alongside), pseudo-arclength continuation with adaptive steps, Floquet multipliers, detection
and location of folds of cycles, period doubling, Neimark-Sacker, branch points (symmetry-breaking
pitchforks) and grazing (first flange contact), branch switching at branch points and period
doublings, the Hopf point of the equilibrium and its type, the nonlinear critical speed alone
(the fold of cycles, ``nonlinear_critical_speed``), and two-parameter stability maps, for any
model (``railhopf.models``).
See docs/continuation.md.

Public API
----------
continue_hunting(params, *, vmin=None, vmax=None, param='V', speed=None, start='auto', start_value=None,
                 x0=None, options=None) -> CycleBranch
hunting_plan(params, *, vmin=None, vmax=None, param='V', start='auto', ...) -> HuntingPlan
default_speed_range(params) -> (vmin, vmax);  default_options(params, **changes) -> ContinuationOptions
continue_cycles(problem, *, vmin, vmax, start='hopf', start_value=None, x0=None, period=None, options) -> CycleBranch
switch_branch(branch, point, *, vmin=None, vmax=None, ds=None, options=None) -> CycleBranch
cycle_problem(params, param='V', *, speed=None) -> CycleProblem
find_hopf(problem, lmin, lmax) -> HopfPoint
equilibrium_branch(problem, values) -> EquilibriumBranch
stability_map(params, name, values, *, vmin, vmax, options) -> StabilityMap
floquet_multipliers(monodromy) -> FloquetResult
nonlinear_critical_speed(params, *, vmin, vmax, options=FOLD_OPTIONS, warm_start=None) -> FoldResult
fold_warm_start(params, *, vmin, vmax, options=FOLD_OPTIONS) -> FoldWarmStart
"""

from .branch import CycleBranch, HopfPoint, SpecialPoint
from .driver import continue_cycles, continue_hunting
from .equilibria import EquilibriumBranch, equilibrium_branch, find_hopf
from .floquet import FloquetResult, floquet_multipliers
from .fold import FOLD_OPTIONS, FoldResult, FoldWarmStart, fold_warm_start, nonlinear_critical_speed
from .options import ContinuationOptions
from .plan import HuntingPlan, default_options, default_speed_range, hunting_plan
from .problem import CycleProblem, cycle_problem
from .reasons import StartFailure, StopReason
from .starts import MAX_RAMP_S, carried_state, cycle_at, cycle_at_hopf, cycle_from_simulation
from .switching import switch_branch
from .twoparam import StabilityMap, stability_map

__all__ = [
    "FOLD_OPTIONS", "MAX_RAMP_S", "carried_state", "FoldResult", "FoldWarmStart", "fold_warm_start", "nonlinear_critical_speed",
    "ContinuationOptions", "CycleBranch", "CycleProblem", "EquilibriumBranch", "FloquetResult", "HopfPoint",
    "SpecialPoint", "StabilityMap", "continue_cycles", "continue_hunting", "cycle_at", "cycle_at_hopf",
    "cycle_from_simulation", "cycle_problem", "equilibrium_branch", "find_hopf", "floquet_multipliers",
    "stability_map", "switch_branch", "StopReason", "StartFailure", "HuntingPlan", "default_options",
    "default_speed_range", "hunting_plan",
]
