"""The nonlinear critical speed alone: the fold of cycles found directly from the Hopf point.

``nonlinear_critical_speed(params, vmin=, vmax=)`` is what a parameter study or an uncertainty
propagation needs from a branch of hunting cycles: one number, the lowest speed at which a
cycle exists. It runs the same pseudo-arclength continuation as ``continue_hunting`` (the same
start at the Hopf point, the same corrector and the same location of the fold), but

* with large steps (``FOLD_OPTIONS``: ds 0.2, ds_max 1.0 scaled units) and only the fold and
  grazing test functions evaluated,
* it stops at the first fold of cycles (a sign change of dlam/ds, the parameter component of the
  tangent) and locates only that one, past the grazing point when the fold follows it (the
  flange fold of the survey wheelset, docs/continuation.md);
* it builds no branch result.

The fold is located to the same tolerance as on the full branch, so the two agree to the
location tolerance (tests: 1e-9 relative on survey2012). For a supercritical Hopf point whose
cycles do not fold back below it, the nonlinear critical speed is the Hopf speed (``kind`` =
'hopf').

Why not a Newton solve of the fold defining system (shooting equations + tangent condition)? On
the wheelset the fold sits ~3e-7 m past grazing, where the shooting map is only C^1 (its second
derivative is unbounded at grazing), so Newton on the extended system has no quadratic
convergence to exploit; the secant on sqrt(penetration) used here needs 3-5 corrector solves.

Many samples of one model (an uncertainty study): the warm start
---------------------------------------------------------------------
``fold_warm_start(params, vmin=, vmax=)`` locates the fold of a nominal set once and keeps what
a search from it needs (:class:`FoldWarmStart`: the fold cycle, its shooting Jacobian, the
derivative of the cycle in every packed parameter, the secant's first slope).
``nonlinear_critical_speed(q, ..., warm_start=ws)`` then finds the fold of a nearby set q
without the branch from the Hopf point: the cycle with the amplitude fixed (the branch is a
graph over it there) is solved from the first-order predictor, and a secant on the fold test
h = dV/da (in u = sqrt(penetration) for a fold past grazing, where h is nearly linear in u)
moves the amplitude to the fold; since V is stationary there, a cycle is accepted when
|h (a - a*)| / 2 < 1e-8 V (``WARM_SPEED_RTOL``). One or two cycles (5-7 plain and 1-3
variational flows, ~1-3 ms on survey2012 under ±10 % tolerances against ~20-40 ms from the Hopf
point); the speed equals the full
branch's fold to <= 8e-9 relative in the tests. The Hopf point is the linear critical speed
of q (the fold must lie below it). Whatever fails (a corrector, a cycle whose flange contacts
differ from the nominal fold's -- asymmetric cycles with a lower speed lie next to the symmetric
branch --, a fold test whose slope changes sign, no convergence in 8 cycles) makes the search
from the Hopf point run instead, and ``stats['start']`` says 'fallback' with the reason.
Limitation: the warm start follows the nominal fold; a perturbed set whose branch from the Hopf
point has another, lower fold before it would need the search from the Hopf point to see it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .._aliases import renamed
from ..errors import ParameterError
from ..results import Status, to_jsonable
from ..units import ms_to_kmh
from . import equilibria
from .detection import changes_sign, locate
from .newton import _solve, newton, newton_reuse, scaled_jacobian
from .options import ContinuationOptions
from .palc import run, settings_of
from .po import SingleShooting, discretisation
from .problem import cycle_problem
from .reasons import StopReason
from .shooting import _flow, flow_counts
from .starts import cycle_at_hopf

#: the options of a fold search: large steps, only fold and grazing detection
FOLD_OPTIONS = ContinuationOptions(ds=0.2, ds_max=1.0, detect=("fold", "grazing"))


@dataclass(frozen=True)
class FoldResult:
    """The nonlinear critical speed (lowest speed of a cycle on the branch from the Hopf point).

    Attributes
    ----------
    status : Status
        SUCCESS (fold located, or supercritical Hopf without fold below it), BRACKETED (the fold
        only bracketed), NOT_FOUND (no Hopf point / no fold before the search ended),
        NEWTON_FAILED / STEP_TOO_SMALL (the continuation failed first). A failed warm start is
        not a status: the search from the Hopf point runs instead (``stats['start']``).
    reason : str
        What happened, in words (where and why on failure, and what to try).
    kind : str
        'fold' (a fold of cycles) or 'hopf' (the Hopf point is the lowest speed).
    speed_ms : float
        The nonlinear critical speed [m/s] (nan when not found).
    max_abs_lateral_m, period_s : float
        Amplitude [m] and period [s] of the cycle at the fold (nan for 'hopf').
    hopf_speed_ms : float
        The Hopf point (linear critical speed) [m/s].
    hopf_type : str
        'subcritical' or 'supercritical' ('unknown' when no cycle was computed near the Hopf
        point: a failed start, or a fold found from a warm start).
    grazing_speed_ms : float
        Grazing point passed on the way (nan if none, and from a warm start).
    stats : dict
        time_s, n_cycles, n_newton_iterations, n_flows_plain, n_flows_variational, and 'start':
        'hopf' (the search from the Hopf point; with locate_iterations of the fold location),
        'warm' (from a :class:`FoldWarmStart`; with speed_error_estimate_ms, the estimated
        distance of the speed from the fold's) or 'fallback' (the warm start failed, then the
        search from the Hopf point; with warm_start_failure, the reason).
    """

    status: Status
    reason: str
    kind: str
    speed_ms: float
    max_abs_lateral_m: float
    period_s: float
    hopf_speed_ms: float
    hopf_type: str
    grazing_speed_ms: float = float("nan")
    stats: dict = field(default_factory=dict)

    max_abs_y_m = renamed("max_abs_lateral_m")

    @property
    def speed_kmh(self) -> float:
        return ms_to_kmh(self.speed_ms)

    @property
    def hopf_speed_kmh(self) -> float:
        return ms_to_kmh(self.hopf_speed_ms)

    def to_dict(self) -> dict:
        return to_jsonable({"status": self.status, "reason": self.reason, "kind": self.kind,
                            "speed_ms": self.speed_ms, "speed_kmh": self.speed_kmh,
                            "max_abs_lateral_m": self.max_abs_lateral_m, "period_s": self.period_s,
                            "hopf_speed_ms": self.hopf_speed_ms, "hopf_speed_kmh": self.hopf_speed_kmh,
                            "hopf_type": self.hopf_type, "grazing_speed_ms": self.grazing_speed_ms,
                            "stats": self.stats})


def nonlinear_critical_speed(params, *, vmin: float, vmax: float, options: ContinuationOptions = FOLD_OPTIONS,
                             warm_start: FoldWarmStart | None = None) -> FoldResult:
    """The nonlinear critical speed [m/s] of the model of ``params``: the fold of the branch of
    hunting cycles that starts at the Hopf point in [vmin, vmax] (or the Hopf point itself when
    its cycles do not fold back below it).

    Parameters
    ----------
    params : parameter set of a model
    vmin, vmax : float
        Speed range [m/s], 0 < vmin < vmax (any vmin < vmax for a model whose parameter 'V' may
        be negative, such as the normal forms); the Hopf point must lie in it.
    options : ContinuationOptions
        Default ``FOLD_OPTIONS`` (large steps; ``detect`` must contain 'fold'). Its integrator
        and Newton tolerances also serve the warm start.
    warm_start : FoldWarmStart, optional
        The located fold of a nearby parameter set of the same model (:func:`fold_warm_start`,
        e.g. the nominal set of an uncertainty study). The fold is then searched from it
        directly (a few cycles at fixed amplitude, a secant on the fold test) instead of from
        the Hopf point: ``stats["start"]`` is 'warm'. When that fails (the fold is not of the
        nominal kind, a corrector failed, no convergence), the search from the Hopf point runs
        instead: ``stats["start"]`` is 'fallback' and ``stats["warm_start_failure"]`` says why.
        Without it ``stats["start"]`` is 'hopf'.

    Returns
    -------
    FoldResult (a numerical failure is its status, with the reason; never an exception).

    Raises
    ------
    ParameterError for an invalid range, options without fold detection, or a warm start of
    another model.

    Example
    -------
    >>> import railhopf as rh
    >>> from railhopf.continuation import nonlinear_critical_speed
    >>> r = nonlinear_critical_speed(rh.load_preset("survey2012"), vmin=100 / 3.6, vmax=260 / 3.6)
    >>> round(r.speed_kmh, 4)  # doctest: +SKIP
    156.531
    """
    clock = _Clock()
    problem, vmin, vmax = _check_range(params, vmin, vmax, options)
    if warm_start is not None and not isinstance(warm_start, FoldWarmStart):
        raise ParameterError(f"warm_start must be a FoldWarmStart (from fold_warm_start) or None, got "
                             f"{type(warm_start).__name__}")
    if warm_start is None:
        return _from_hopf(problem, vmin, vmax, options, clock)
    if warm_start.model_name != problem.model.name:
        raise ParameterError(f"warm_start is a fold of model {warm_start.model_name!r}, not of "
                             f"{problem.model.name!r}")
    if warm_start.ok:
        r, why = _from_warm_start(problem, warm_start, vmin, vmax, options, clock)
        if r is not None:
            return r
    else:
        why = f"the warm start is not usable: {warm_start.reason}"
    r = _from_hopf(problem, vmin, vmax, options, clock)
    return replace(r, stats={**r.stats, "start": "fallback", "warm_start_failure": why})


class _Clock:
    """Wall time and shooting flows since a start (the statistics of a result)."""

    def __init__(self):
        self.t0 = time.perf_counter()
        self.counts0 = flow_counts()

    def stats(self, **extra) -> dict:
        c = flow_counts()
        return {"time_s": time.perf_counter() - self.t0, "n_flows_plain": c[0] - self.counts0[0],
                "n_flows_variational": c[1] - self.counts0[1], **extra}


def _at(problem, v) -> str:
    """A parameter value as the user reads it."""
    return f"{v * 3.6:.9g} km/h" if problem.model.speed_positive else f"V = {v:.9g}"


def _from_hopf(problem, vmin, vmax, options, clock, out: dict | None = None) -> FoldResult:
    """The fold search from the Hopf point (``out['point']``: the located fold, when given)."""
    def at(v):
        return _at(problem, v)

    nan = float("nan")
    stats = clock.stats

    hopf = equilibria.find_hopf(problem, vmin, vmax)
    if not hopf.status.ok:
        return FoldResult(Status.NOT_FOUND, f"the equilibrium does not lose stability through a Hopf point in "
                          f"[{at(vmin)}, {at(vmax)}]: widen the range", "fold", nan, nan,
                          nan, nan, "unknown", stats=stats(start="hopf"))
    first, why = cycle_at_hopf(problem, hopf, options)
    if first is None:
        return FoldResult(Status.NEWTON_FAILED, f"{why} (at {at(hopf.value)}); try a smaller "
                          "start_amplitude in the options", "fold", nan, nan, nan, hopf.value, "unknown", stats=stats(start="hopf"))
    direction = math.copysign(1.0, first.t[-1])
    eq_stable = equilibria.spectral_abscissa(problem, first.lam()) < 0
    hopf_type = "subcritical" if eq_stable else "supercritical"
    i = problem.lateral_index
    amin = min(options.amplitude_floor * problem.x_scale[i], 0.5 * first.amplitude_y())  # as stops.bounds_stop
    st = problem.model.states[i]
    amax = min(options.max_amplitude * problem.x_scale[i], float(st.limit))
    # the remedy depends on which bound ends the search: the option, or the model's own limit
    remedy = ("widen [vmin, vmax] or raise max_amplitude" if amax < st.limit else
              f"widen [vmin, vmax]; the amplitude bound is the model's limit |{st.name}| = {st.limit:g} {st.unit}, "
              "beyond which a simulation derails")
    lowest = [min(hopf.value, first.lam())]

    def stop(pt):
        lowest[0] = min(lowest[0], pt.lam())
        if pt.t[-1] * direction < 0:
            return StopReason.FOLD
        if pt.lam() > vmax or pt.lam() < vmin:
            return StopReason.RANGE
        if pt.amplitude_y() < amin or pt.max_abs_y() > amax:
            return StopReason.AMPLITUDE
        if pt.floquet.max_modulus > pt.disc.multiplier_cap(options):
            return StopReason.MULTIPLIER_CAP
        return None

    r = run(discretisation(problem, options, first), first, options, stop)
    n_cycles = len(r.points)
    base = {"start": "hopf", "n_cycles": n_cycles, "n_newton_iterations": r.n_newton, "n_rejected_steps": r.n_rejected}
    if r.stop is not StopReason.FOLD:
        if r.status is not Status.SUCCESS:
            last = r.points[-1]
            return FoldResult(r.status, f"the continuation from the Hopf point stopped at {at(last.lam())}, "
                              f"max|y| {last.max_abs_y():.4g} m before any fold: {r.reason}; try "
                              "continue_hunting with the default (smaller) steps", "fold", nan, nan, nan, hopf.value,
                              hopf_type, stats=stats(**base))
        if hopf_type == "supercritical" and lowest[0] >= hopf.value - 1e-9 * max(1.0, hopf.value):
            return FoldResult(Status.SUCCESS, "supercritical Hopf point: the cycles do not fold back below it, the "
                              "nonlinear critical speed is the linear one", "hopf", hopf.value, nan, nan, hopf.value,
                              hopf_type, stats=stats(**base))
        return FoldResult(Status.NOT_FOUND, f"no fold of cycles before the search ended ({r.reason} at "
                          f"{at(r.points[-1].lam())}); {remedy}",
                          "fold", nan, nan, nan, hopf.value, hopf_type, stats=stats(**base))
    a, b = r.points[-2], r.points[-1]
    grazed = None
    graz_speed = nan
    if "grazing" in options.detect and problem._grazing and changes_sign("grazing", a, b, problem):
        g, gst, _, _ = locate("grazing", problem, a, b, options)
        if gst.ok:
            grazed, graz_speed = g, g.lam()
    pt, status, iters, _ = locate("fold", problem, a, b, options, after=grazed)
    if pt is None:
        return FoldResult(Status.NEWTON_FAILED, f"the fold between {at(a.lam())} and {at(b.lam())} "
                          "could not be located (corrector failed); try continue_hunting with default options",
                          "fold", nan, nan, nan, hopf.value, hopf_type, graz_speed, stats(**base))
    if out is not None:
        out["point"] = pt
    speed = min(pt.lam(), hopf.value) if hopf_type == "subcritical" else min(pt.lam(), lowest[0], hopf.value)
    kind = "fold" if speed == pt.lam() else "hopf"
    reason = f"fold of cycles located at {at(pt.lam())} ({hopf_type} Hopf point at {at(hopf.value)})"
    if not status.ok:
        reason = (f"fold of cycles only bracketed in [{at(min(a.lam(), b.lam()))}, {at(max(a.lam(), b.lam()))}] "
                  f"after {iters} iterations; raise locate_max_iter")
    return FoldResult(status, reason, kind, float(speed), pt.max_abs_y(), pt.period(), hopf.value, hopf_type,
                      graz_speed, stats(**base, locate_iterations=iters))


# ---------------------------------------------------------------------------------------------
# The fold from a nearby located fold (warm start)
#
# Near a fold the branch is a graph over the amplitude a = x0[lateral] (the located fold of the
# search from the Hopf point uses the same fact): the cycle with a fixed amplitude is a regular
# Newton problem, and along the branch V(a) has its minimum (a subcritical branch turning back;
# a maximum for one that turns up) at the fold, where h = dV/da, from the tangent of the
# converged cycle, vanishes. A fold just past the grazing of a switching surface (the flange
# fold of the survey wheelset, 3e-7 m past grazing) lies where the shooting map is only C^1 and
# h goes like the square root of the penetration g: h is nearly linear in u = sqrt(g), so the
# secant runs on u there and on a itself for a smooth fold. Since V is stationary at the fold,
# a cycle at amplitude a is off the fold's speed by only ~ |h (a - a*)| / 2, which is the
# convergence test. The first cycle is solved at the nominal fold's amplitude (shifted with the
# grazing level) from the first-order predictor z* + dz/dp dp + dz/da da (dz/dp at fixed amplitude
# from the linear system of the fold sensitivity of railhopf.sensitivity, [J; e_a] dz/dp =
# [-dF/dp; 0]) and the nominal shooting Jacobian, which the Broyden updates correct on the way.

#: a warm-started fold is accepted when the estimated distance of its speed from the fold's,
#: |dV/da (a - a*)| / 2, is below this times |V|: 100x below the 1e-6 asked of the V_nl of a UQ
#: sample, and a third less CPU than 1e-9 (fewer second cycles; measured on survey2012 under
#: ±10 %: the largest difference from the search from the Hopf point 1.0e-8 with 1e-8, 1.1e-9
#: with 1e-9)
WARM_SPEED_RTOL = 1e-8
#: cycles one warm-started search may solve (2-3 in practice on survey2012 under ±10 %)
WARM_MAX_CYCLES = 8
#: largest scaled shooting residual of a cycle accepted by a warm-started search (converged
#: cycles have 1e-12..1e-9; the stops that matter are at 1e-7 and more)
WARM_RESIDUAL_TOL = 1e-8
#: the overlap of each grazing surface, relative to the largest, must stay within this of the
#: nominal fold's (the same contacts, about as deep): next to the symmetric cycles of the survey
#: wheelset there are asymmetric ones, with one flange 40 % less deep and a lower speed, which a
#: corrector from a far predictor can land on; the branch from the Hopf point is the symmetric one
WARM_CONTACT_TOL = 0.1
#: the probes of fold_warm_start for the secant's first slope: this fraction of the fold's u
PROBE_FRACTION = 0.1
#: relative step of the central differences behind the predictor (dz/dp at the fold): a
#: predictor needs no more than a few digits; 1e-6 of delta is 3 % of the survey fold's
#: penetration, inside the range where the flow is nearly linear in it
PREDICTOR_REL_STEP = 1e-6


@dataclass(frozen=True, eq=False)
class FoldWarmStart:
    """A located fold of cycles of one parameter set (the nominal one of a study), from which
    the folds of nearby parameter sets of the same model are searched directly:
    ``nonlinear_critical_speed(params, ..., warm_start=ws)``. Build it with
    :func:`fold_warm_start`. Plain data (arrays and floats): picklable, so it travels with an
    evaluation to process and Dask workers.

    Attributes
    ----------
    status, reason : SUCCESS when usable; otherwise the status of the nominal fold search, or
        NOT_FOUND when the nominal nonlinear critical speed is a Hopf point, not a fold.
    model_name : str
        The model it belongs to (a warm start of another model is refused).
    z : ndarray (d + 2,)
        The fold cycle (x0, T [s], V [m/s]) (nan when not usable).
    jacobian : ndarray (d + 1, d + 2)
        The unscaled shooting Jacobian at it (the start of the Broyden updates).
    coordinate : str
        'penetration': the fold lies past the grazing of a switching surface and the secant runs
        on u = sqrt(penetration) [sqrt(m)]; 'amplitude': a smooth fold, secant on the amplitude [m].
    x : float
        The coordinate at the fold.
    slope : float
        d(dV/da)/dx at the fold [(m/s)/m per unit of x] (the secant's first step).
    kappa : float
        d(grazing test)/da at the fold [-] (1 when the largest excursion of the cycle is its
        start x0[lateral], as on the wheelset); 1 for 'amplitude'.
    grazing_level_m : float
        The model's grazing level at the nominal set (nan when it has none).
    speed_ms, hopf_speed_ms : float
        The nominal fold and Hopf speeds [m/s].
    packed : ndarray (n,)
        The nominal packed parameter vector (``model.pack``).
    tangent : ndarray (d + 2,)
        dz/da along the branch at the fold (unscaled).
    dz_dp : ndarray (d + 2, n)
        Derivative of the cycle at fixed amplitude with respect to each packed parameter
        (central differences of the flow, relative step ``PREDICTOR_REL_STEP``): the first-order
        predictor of a perturbed set's cycle. (The shooting Jacobian is not predicted: near
        grazing it is only continuous in the parameters, and a linear prediction of it over a
        10 % change is worse than the nominal one; the Broyden updates correct it.)
    contacts : ndarray (n_surfaces,) or None
        The overlap of each grazing surface relative to the largest at the fold ('penetration'):
        a perturbed set's cycles must keep this pattern within ``WARM_CONTACT_TOL``.
    stats : dict
        time_s and flows of its construction.
    """

    status: Status
    reason: str
    model_name: str
    z: np.ndarray = field(repr=False)
    jacobian: np.ndarray = field(repr=False)
    coordinate: str = "amplitude"
    x: float = float("nan")
    slope: float = float("nan")
    kappa: float = 1.0
    grazing_level_m: float = float("nan")
    speed_ms: float = float("nan")
    hopf_speed_ms: float = float("nan")
    packed: np.ndarray = field(default=None, repr=False)
    tangent: np.ndarray = field(default=None, repr=False)
    dz_dp: np.ndarray = field(default=None, repr=False)
    contacts: np.ndarray = field(default=None, repr=False)
    stats: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status.ok

    @property
    def speed_kmh(self) -> float:
        return ms_to_kmh(self.speed_ms)

    def to_dict(self) -> dict:
        return to_jsonable({"status": self.status, "reason": self.reason, "model": self.model_name,
                            "speed_ms": self.speed_ms, "speed_kmh": self.speed_kmh,
                            "hopf_speed_ms": self.hopf_speed_ms, "coordinate": self.coordinate, "x": self.x,
                            "slope": self.slope, "kappa": self.kappa, "grazing_level_m": self.grazing_level_m,
                            "z": self.z, "stats": self.stats})


@dataclass
class _AmplitudeCycle:
    """A converged cycle at a fixed amplitude, with dz/da along the branch and h = dV/da."""

    res: object     # NewtonResult (its ev holds the exact Jacobian at the cycle)
    t: np.ndarray   # dz/da (unscaled)
    g: float        # grazing test (penetration [m]; nan without grazing surfaces)

    @property
    def z(self) -> np.ndarray:
        return self.res.z

    @property
    def h(self) -> float:
        return float(self.t[-1])


def _amplitude_tangent(problem, J) -> np.ndarray:
    """dz/da along the branch from the shooting Jacobian J (unscaled): [J; e_a] t = [0; 1]."""
    d, i = problem.dim, problem.lateral_index
    S = problem.z_scale
    M = np.zeros((d + 2, d + 2))
    M[: d + 1] = scaled_jacobian(problem, J)
    M[d + 1, i] = 1.0
    rhs = np.zeros(d + 2)
    rhs[-1] = 1.0
    return _solve(M, rhs) * S / S[i]


def _residual_at(problem, z, p, settings):
    """The shooting residual at z with the packed parameters p, or None on a failed flow."""
    d = problem.dim
    x0 = np.ascontiguousarray(z[:d], dtype=np.float64)
    code, xT = _flow(problem.with_packed(p), x0, float(z[d]), float(z[d + 1]), settings, False)[:2]
    if int(code) != 0:
        return None
    F = np.empty(d + 1)
    F[:d] = np.asarray(xT) - x0
    F[d] = x0[problem.phase_index]
    return F


def _predictor(problem, z, J, settings):
    """dz/dp at fixed amplitude at the cycle z (shooting Jacobian J) for every packed parameter:
    [J; e_a] dz/dp = [-dF/dp; 0], dF/dp by central differences of the flow; None on a failure."""
    d, i = problem.dim, problem.lateral_index
    p0 = problem.p
    dz = np.zeros((d + 2, p0.size))
    M = np.zeros((d + 2, d + 2))
    M[: d + 1] = J
    M[d + 1, i] = 1.0
    for k in range(p0.size):
        h = PREDICTOR_REL_STEP * (abs(p0[k]) if p0[k] != 0.0 else 1.0)
        pp, pm = p0.copy(), p0.copy()
        pp[k] += h
        pm[k] -= h
        plus, minus = _residual_at(problem, z, pp, settings), _residual_at(problem, z, pm, settings)
        if plus is None or minus is None:
            return None
        rhs = np.zeros(d + 2)
        rhs[: d + 1] = -(plus - minus) / (2 * h)
        try:
            dz[:, k] = np.linalg.solve(M, rhs)
        except np.linalg.LinAlgError:
            return None
    return dz


def _overlaps(problem, tail) -> np.ndarray:
    """The overlap of the cycle with each grazing surface (> 0: in contact; problem.grazing_test
    is the largest)."""
    return np.array([tail[j, 0] - c if side < 0 else c - tail[j, 1] for _, j, c, side in problem._grazing])


def _contact_mismatch(problem, tail, g, contacts) -> str:
    """Why the contacts of a cycle past grazing differ from the nominal pattern ('' if they do not)."""
    ratio = _overlaps(problem, tail) / g
    for k, (r, r0) in enumerate(zip(ratio, contacts)):
        near = r0 > -1.0  # in contact at the nominal fold, or within its penetration of it
        if (near and abs(r - r0) > WARM_CONTACT_TOL) or (not near and r > -0.5):
            return (f"the contacts differ from the nominal fold's (overlap of surface {k} {r:.3g} of the largest, "
                    f"nominal {r0:.3g}): another branch of cycles")
    return ""


def _not_converged(problem, res) -> str:
    """Why a corrector's result is not a converged cycle ('' when it is). The corrector may stop
    at what it takes for the integrator's noise floor (updates that stop shrinking below 1e3 tol);
    just past grazing that can be an iteration that cycles instead: the residual decides."""
    if not res.converged:
        return res.reason or "the corrector did not converge"
    r = float(np.max(np.abs(res.ev.residual / problem.residual_scale)))
    if not r <= WARM_RESIDUAL_TOL:
        return f"the corrector stopped at a scaled residual of {r:.2g} (> {WARM_RESIDUAL_TOL:g})"
    return ""


def _cycle_at_amplitude(problem, guess, a, J0, settings, options, contacts=None):
    """(cycle, '') at the amplitude x0[lateral] = a with the speed free, or (None, why); with
    ``contacts``, a cycle past grazing must have the nominal fold's pattern of contacts."""
    d, i = problem.dim, problem.lateral_index
    c = np.zeros(d + 2)
    c[i] = 1.0
    zg = np.array(guess, float)
    zg[i] = a
    single = SingleShooting(problem, settings)
    res = newton_reuse(single, zg, c, float(a), J0, tol=options.newton_tol, max_iter=2 * options.newton_max_iter)
    why = _not_converged(problem, res)
    if why:
        # once more by exact Newton from the guess (a variational flow per iteration): the
        # quasi-Newton iterations from a Jacobian of another penetration can cycle just past
        # grazing, where the second derivative of the flow is unbounded
        res = newton(single, zg, c, float(a), tol=options.newton_tol, max_iter=2 * options.newton_max_iter)
        why2 = _not_converged(problem, res)
        if why2:
            return None, f"{why}; exact Newton: {why2}"
    try:
        t = _amplitude_tangent(problem, res.ev.jacobian)
    except np.linalg.LinAlgError:
        return None, "the branch is not a graph over the amplitude there (singular bordered Jacobian)"
    g = problem.grazing_test(res.ev.tail) if problem._grazing else float("nan")
    if contacts is not None and g > 0:
        why = _contact_mismatch(problem, res.ev.tail, g, contacts)
        if why:
            return None, why
    return _AmplitudeCycle(res, t, float(g)), ""


def _coordinate(ws_coordinate: str, cyc: _AmplitudeCycle, lateral: int) -> float:
    if ws_coordinate == "penetration":
        return math.copysign(math.sqrt(abs(cyc.g)), cyc.g)
    return float(cyc.z[lateral])


def _amplitude_for(ws_coordinate: str, x_new: float, cyc: _AmplitudeCycle, lateral: int, kappa: float) -> float:
    """The amplitude whose coordinate is x_new, from the cycle's (linear in the penetration)."""
    a = float(cyc.z[lateral])
    if ws_coordinate == "penetration":
        return a + (math.copysign(x_new * x_new, x_new) - cyc.g) / kappa
    return float(x_new)


def _check_range(params, vmin, vmax, options):
    vmin, vmax = float(vmin), float(vmax)
    if not (math.isfinite(vmin) and math.isfinite(vmax) and vmin < vmax):
        raise ParameterError(f"need finite vmin < vmax [m/s], got vmin={vmin!r}, vmax={vmax!r}")
    if "fold" not in options.detect:
        raise ParameterError(f"options.detect={options.detect!r} must contain 'fold'")
    problem = cycle_problem(params)
    if problem.model.speed_positive and vmin <= 0:
        raise ParameterError(f"vmin={vmin!r} m/s: speeds must be > 0")
    return problem, vmin, vmax


def fold_warm_start(params, *, vmin: float, vmax: float, options: ContinuationOptions = FOLD_OPTIONS) -> FoldWarmStart:
    """Locate the fold of cycles of ``params`` (from the Hopf point, as :func:`nonlinear_critical_speed`)
    and keep what a search from it needs, for the folds of nearby parameter sets.

    Parameters and raises as :func:`nonlinear_critical_speed`. Two more cycles are solved next to
    the fold (at ±10 % of its penetration past grazing, or of a small amplitude step for a smooth
    fold) for the secant's first slope; ~30 ms on survey2012.

    Returns
    -------
    FoldWarmStart; ``ok`` False (with the reason) when the nominal set has no located fold (a
    failed search, or a supercritical Hopf point as critical speed): a search given it then runs
    from the Hopf point.

    Example
    -------
    >>> p = rh.load_preset("survey2012")  # doctest: +SKIP
    >>> ws = fold_warm_start(p, vmin=100 / 3.6, vmax=260 / 3.6)  # doctest: +SKIP
    >>> nonlinear_critical_speed(p.replace(Kx=1.05 * p.Kx), vmin=100 / 3.6, vmax=260 / 3.6, warm_start=ws)  # doctest: +SKIP
    """
    problem, vmin, vmax = _check_range(params, vmin, vmax, options)
    clock = _Clock()
    nan = float("nan")
    d, i = problem.dim, problem.lateral_index
    name = problem.model.name

    def unusable(status, reason):
        return FoldWarmStart(status, reason, name, np.full(d + 2, nan), np.full((d + 1, d + 2), nan),
                             hopf_speed_ms=r.hopf_speed_ms, stats=clock.stats())

    out = {}
    r = _from_hopf(problem, vmin, vmax, options, clock, out)
    pt = out.get("point")
    if not r.status.ok or pt is None:
        return unusable(r.status if not r.status.ok else Status.NOT_FOUND, f"no fold of cycles located: {r.reason}")
    if r.kind != "fold":
        return unusable(Status.NOT_FOUND, f"the nonlinear critical speed is the Hopf point, not a fold: {r.reason}")
    settings = settings_of(options)
    base, why = _cycle_at_amplitude(problem, pt.z, float(pt.z[i]), pt.ev.jacobian, settings, options)
    if base is None:
        return unusable(Status.NEWTON_FAILED, f"the fold cycle could not be solved at fixed amplitude: {why}")
    pen = bool(problem._grazing) and base.g > 0
    coordinate = "penetration" if pen else "amplitude"
    x0 = _coordinate(coordinate, base, i)
    probes = []
    for sign in (-1.0, 1.0):
        if pen:
            a = _amplitude_for(coordinate, x0 * (1 + sign * PROBE_FRACTION), base, i, 1.0)
        else:
            a = x0 + sign * 1e-3 * problem.x_scale[i]
        cyc, why = _cycle_at_amplitude(problem, base.z + (a - base.z[i]) * base.t, a, base.res.ev.jacobian,
                                       settings, options)
        if cyc is None:
            return unusable(Status.NEWTON_FAILED, f"a cycle next to the fold could not be solved: {why}")
        probes.append(cyc)
    lo, hi = probes
    xl, xh = _coordinate(coordinate, lo, i), _coordinate(coordinate, hi, i)
    slope = (hi.h - lo.h) / (xh - xl)
    kappa = (hi.g - lo.g) / (float(hi.z[i]) - float(lo.z[i])) if pen else 1.0
    if not (math.isfinite(slope) and slope != 0.0 and math.isfinite(kappa) and kappa > 0):
        return unusable(Status.NOT_FOUND, f"the fold test does not cross zero regularly there (slope {slope:.3g}, "
                        f"d(penetration)/d(amplitude) {kappa:.3g})")
    pred = _predictor(problem, base.z, base.res.ev.jacobian, settings)
    if pred is None:
        return unusable(Status.NEWTON_FAILED, "a flow with perturbed parameters failed at the fold (predictor)")
    return FoldWarmStart(Status.SUCCESS, f"fold of cycles at {_at(problem, float(base.z[-1]))} ({coordinate} "
                         "coordinate)", name, base.z.copy(), base.res.ev.jacobian.copy(), coordinate, float(x0),
                         float(slope), float(kappa), float(problem.grazing_level), float(base.z[-1]),
                         r.hopf_speed_ms, problem.p.copy(), base.t.copy(), pred,
                         _overlaps(problem, base.res.ev.tail) / base.g if pen else None, clock.stats(nominal=r.to_dict()))


def _from_warm_start(problem, ws: FoldWarmStart, vmin, vmax, options, clock):
    """(FoldResult, '') of the fold searched from ``ws``, or (None, why it failed)."""
    from .. import linear

    cs = linear.critical_speed(problem.params, vmin=vmin, vmax=vmax, xtol=1e-10)
    if not cs.status.ok or cs.kind != "hopf":
        return None, f"no Hopf point in the range ({cs.message})"
    vc = float(cs.critical_speed_ms)
    settings = settings_of(options)
    i = problem.lateral_index
    pen = ws.coordinate == "penetration"
    a = float(ws.z[i])
    level = problem.grazing_level if pen else float("nan")
    da = 0.0
    if math.isfinite(level) and math.isfinite(ws.grazing_level_m):
        da = (level - ws.grazing_level_m) / ws.kappa  # the fold moves with the grazing point
    a += da
    dp = problem.p - ws.packed
    # the first-order predictor of the cycle at the shifted amplitude
    guess = ws.z + ws.dz_dp @ dp + da * ws.tangent
    J = ws.jacobian
    hist = []
    n_newton = n_before = n_halved = n_cycles = 0
    err = float("inf")
    last = target = None  # the last converged cycle, the coordinate aimed at
    while True:
        if n_cycles >= WARM_MAX_CYCLES:
            return None, f"no convergence in {WARM_MAX_CYCLES} cycles (speed error estimate {err:.3g} m/s)"
        cyc, why = _cycle_at_amplitude(problem, guess, a, J, settings, options, ws.contacts)
        n_cycles += 1
        if cyc is None:
            # a secant step that went too far towards grazing (the corrector's guess was off by
            # more than the penetration): halve the step from the last cycle, at most 3 times
            if last is None or n_halved >= 3:
                return None, f"the cycle with amplitude {a:.9g} did not converge ({why})"
            n_halved += 1
            target = 0.5 * (target + _coordinate(ws.coordinate, last, i))
            a = _amplitude_for(ws.coordinate, target, last, i, ws.kappa)
            guess = last.z + (a - float(last.z[i])) * last.t
            J = last.res.ev.jacobian
            continue
        n_newton += cyc.res.iterations
        last = cyc
        if pen and not cyc.g > 0:
            # before grazing (the grazing point moved more than predicted): aim at the nominal
            # fold's penetration past it
            n_before += 1
            if n_before > 2:
                return None, "the cycles stay before the grazing point: the fold is not of the nominal kind"
            target = ws.x
        else:
            x = _coordinate(ws.coordinate, cyc, i)
            hist.append((x, cyc.h))
            slope = ws.slope if len(hist) == 1 else (hist[-1][1] - hist[-2][1]) / (hist[-1][0] - hist[-2][0])
            if not (math.isfinite(slope) and slope * ws.slope > 0):
                return None, (f"the fold test's slope {slope:.3g} has not the nominal's sign: not the nominal kind "
                              "of fold")
            target = x - cyc.h / slope
            if pen and not target > 0:
                return None, "the fold would lie before the grazing point (not the nominal kind of fold)"
        a_new = _amplitude_for(ws.coordinate, target, cyc, i, ws.kappa)
        if not pen or cyc.g > 0:
            err = 0.5 * abs(cyc.h * (a_new - float(cyc.z[i])))
            if err <= WARM_SPEED_RTOL * abs(float(cyc.z[-1])):
                break
        guess = cyc.z + (a_new - float(cyc.z[i])) * cyc.t
        J = cyc.res.ev.jacobian
        a = a_new
    speed = float(cyc.z[-1])
    if not vmin <= speed <= vmax:
        return None, f"the fold found at {_at(problem, speed)} is outside the range"
    if not speed < vc:
        return None, (f"the fold found at {_at(problem, speed)} is not below the Hopf point at {_at(problem, vc)}: "
                      "the branch of this set may differ from the nominal one")
    ev = cyc.res.ev
    return FoldResult(Status.SUCCESS, f"fold of cycles located at {_at(problem, speed)} (warm start from the fold at "
                      f"{_at(problem, float(ws.z[-1]))}; Hopf point at {_at(problem, vc)})", "fold", speed,
                      max(abs(ev.y_max), abs(ev.y_min)), float(cyc.z[-2]), vc, "unknown",
                      stats=clock.stats(start="warm", n_cycles=n_cycles, n_newton_iterations=n_newton,
                                        speed_error_estimate_ms=err)), ""

__all__ = ["FOLD_OPTIONS", "FoldResult", "FoldWarmStart", "fold_warm_start", "nonlinear_critical_speed"]
