"""A running-stability dossier for any model: ``assess`` runs four cached stages on the stage
engine of the reproduction (:mod:`railhopf.report.engine`) and writes ``index.html``,
``summary.json``, figures and CSV data.

Stages
------
linear       linear critical speed and frequency, the unstable mode's shape at Vc (amplitude
             and phase of every displacement state relative to the lateral one, grouped by
             body), damping ratio of the least-damped modes versus speed
nonlinear    nonlinear critical speed from the attractors (bracket, method, attractor table)
sensitivity  elasticities d ln Vc / d ln p of the linear critical speed for every parameter
tolerances   (with a tolerance file) P(Vc < operating speed) with its confidence interval

The verdict per operating speed is derived from these results outside the stages, so that a
new operating speed recomputes only the tolerance stage (whose probability depends on it).
The HTML text lives in :mod:`.assess_html`, outside every stage's code digest: a change of
the page never recomputes a number.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._aliases import with_new_keys
from ..errors import ConfigError, ParameterError, closest
from ..io import atomic_write_bytes, write_json
from ..results import Status, to_jsonable
from ..units import ms_to_kmh
from .engine import Progress, Stage, StageOutcome, run_stage

#: resolution of the nonlinear critical speed [m/s]: the attractor search's default, and the
#: preview's (five times coarser: a quarter of the bisection tests)
RESOLUTION_MS = 0.1
QUICK_RESOLUTION_MS = 0.5
#: speeds of the damping-versus-speed scan, as fractions of Vc: from well below to past it
DAMPING_RANGE = (0.3, 1.3)
DAMPING_POINTS = 61
QUICK_DAMPING_POINTS = 21
#: how many least-damped oscillatory modes are kept per speed
N_LEAST_DAMPED = 6
#: below this frequency [Hz] a complex pair is not an oscillation worth a damping ratio
MIN_MODE_FREQUENCY_HZ = 0.05
TOLERANCE_METHODS = ("pce", "lhs")
#: samples of the tolerance study (PCE regression needs 1.5 per basis term at its degree, and
#: its Sobol' design a power of two)
TOLERANCE_SAMPLES = 64
QUICK_TOLERANCE_SAMPLES = 32
OWNED = ("summary.json", "index.html", ".cache")


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AssessOptions:
    """How to assess a model.

    ``operating_speeds_ms`` : speeds [m/s] to give a verdict for (each finite and > 0).
    ``tolerances`` : a TOML file of uncertain parameters (docs/uncertainty.md) or None.
    ``tolerance_method`` : 'pce' (default) or 'lhs'; ``samples``: model runs of that study
    (default 64, quick 32; a power of two for 'pce'). ``quick`` : coarser speeds, fewer samples, resolution 0.5 m/s.
    ``resolution_ms`` : bracket width of the nonlinear critical speed (default 0.1, quick 0.5).
    ``top_speed_ms`` : the speed [m/s] at which the attractor search starts hunting (default 1.05 times
    the linear critical speed; in a curve, give a speed where the vehicle hunts).
    ``hunting_threshold_m`` : the amplitude about the equilibrium below which motion is not hunting
    (default: the attractor search's, 1e-4 m).
    ``use_cache=False`` recomputes every stage.
    """

    operating_speeds_ms: tuple = ()
    tolerances: object = None
    tolerance_method: str = "pce"
    samples: int | None = None
    quick: bool = False
    resolution_ms: float | None = None
    top_speed_ms: float | None = None
    hunting_threshold_m: float | None = None
    seed: int = 0
    use_cache: bool = True

    def __post_init__(self):
        for v in self.operating_speeds_ms:
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"operating speed {v!r} m/s is not allowed: a speed must be finite and > 0")
        if self.tolerance_method not in TOLERANCE_METHODS:
            raise ParameterError(f"tolerance_method={self.tolerance_method!r} is unknown"
                                 f"{closest(str(self.tolerance_method), TOLERANCE_METHODS)}; allowed: "
                                 f"{', '.join(TOLERANCE_METHODS)}")
        if self.samples is not None and (not isinstance(self.samples, int) or self.samples < 8):
            raise ParameterError(f"samples={self.samples!r} must be an integer >= 8")
        if self.samples is not None and self.tolerance_method == "pce" and self.samples & (self.samples - 1):
            lo = 1 << (self.samples.bit_length() - 1)
            raise ParameterError(f"samples={self.samples} must be a power of two for tolerance_method='pce' (its "
                                 f"Sobol' design is balanced only then): {lo} or {2 * lo}, or use 'lhs'")
        if self.resolution_ms is not None and not (math.isfinite(self.resolution_ms) and self.resolution_ms > 0):
            raise ParameterError(f"resolution_ms={self.resolution_ms!r} must be finite and > 0 m/s")
        for name, unit in (("top_speed_ms", "m/s"), ("hunting_threshold_m", "m")):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ParameterError(f"{name}={v!r} is not allowed: it must be a finite number > 0 {unit}")

    @property
    def resolution(self) -> float:
        if self.resolution_ms is not None:
            return float(self.resolution_ms)
        return QUICK_RESOLUTION_MS if self.quick else RESOLUTION_MS

    @property
    def n_samples(self) -> int:
        if self.samples is not None:
            return int(self.samples)
        return QUICK_TOLERANCE_SAMPLES if self.quick else TOLERANCE_SAMPLES


@dataclass(frozen=True)
class AssessResult:
    """What one ``assess`` run produced; ``to_dict()`` is the content of summary.json."""

    summary: dict
    outcomes: tuple
    out: Path
    files: dict = field(default_factory=dict)

    @property
    def status(self) -> Status:
        return Status.from_code(self.summary["status"])

    def outcome(self, name: str) -> StageOutcome | None:
        return next((o for o in self.outcomes if o.name == name), None)

    def to_dict(self) -> dict:
        return self.summary


# ---------------------------------------------------------------------------------------------
def _body(state_name: str, model_name: str) -> str:
    """The body a state belongs to: the prefix before the '.' of a vehicle's state names; a model
    without prefixes is one body named after the model."""
    return state_name.split(".", 1)[0] if "." in state_name else model_name


def mode_shape(model, eigenvector) -> tuple[list[dict], list[dict]]:
    """Amplitude and phase of every non-velocity state of the critical eigenvector, relative to
    the model's lateral state (amplitude in [state unit per m of lateral motion], phase in degrees,
    lateral = 0), and one row per body (its largest translation and rotation).

    Velocity states are left out: at the Hopf point each is i*omega times its position state,
    so they carry no information of their own."""
    v = np.asarray(eigenvector, complex)
    ref = v[model.lateral_index]
    if not (np.all(np.isfinite(v)) and abs(ref) > 0):
        return [], []
    ratio = v / ref
    rows = []
    for k, s in enumerate(model.states):
        if s.kind == "velocity":
            continue
        a = float(abs(ratio[k]))
        rows.append({"state": s.name, "body": _body(s.name, model.name), "kind": s.kind, "unit": f"{s.unit}/m",
                     "amplitude": a, "phase_deg": float(np.degrees(np.angle(ratio[k]))) + 0.0 if a > 0 else 0.0,
                     "description": s.description})
    bodies: dict[str, dict] = {}
    for r in rows:
        b = bodies.setdefault(r["body"], {"body": r["body"], "translation_m_per_m": 0.0, "translation_state": None,
                                          "rotation_rad_per_m": 0.0, "rotation_state": None, "lateral_phase_deg": None})
        unit = r["unit"].split("/")[0]
        if unit == "m" and r["amplitude"] > b["translation_m_per_m"]:
            b["translation_m_per_m"], b["translation_state"] = r["amplitude"], r["state"]
        elif unit == "rad" and r["amplitude"] > b["rotation_rad_per_m"]:
            b["rotation_rad_per_m"], b["rotation_state"] = r["amplitude"], r["state"]
        if r["state"].split(".")[-1] == "y":
            b["lateral_phase_deg"] = r["phase_deg"]
    return rows, list(bodies.values())


def least_damped(eig_result, n: int = N_LEAST_DAMPED) -> list[dict]:
    """Per speed, the ``n`` oscillatory modes (one of each complex pair) with the smallest damping
    ratio, ranked 1 (least damped) to n."""
    rows = []
    for v, ev in zip(eig_result.speeds_ms, eig_result.eigenvalues):
        modes = [lam for lam in ev if lam.imag / (2 * math.pi) > MIN_MODE_FREQUENCY_HZ]
        modes.sort(key=lambda lam: -lam.real / abs(lam))
        for rank, lam in enumerate(modes[:n], 1):
            rows.append({"speed_ms": float(v), "speed_kmh": float(ms_to_kmh(v)), "rank": rank,
                         "damping_ratio": float(-lam.real / abs(lam)), "frequency_hz": float(lam.imag / (2 * math.pi)),
                         "real_per_s": float(lam.real)})
    return rows


def _linear_stage(ctx) -> dict:
    from .. import linear
    from . import assess_figures as F

    params, o = ctx.params, ctx.options
    model = params.model
    cs = linear.critical_speed(params)
    res = cs.to_dict()
    res.pop("provenance", None)
    vc = cs.critical_speed_ms if cs.status.ok else float("nan")
    if math.isfinite(vc):
        speeds = np.linspace(DAMPING_RANGE[0] * vc, DAMPING_RANGE[1] * vc, o["damping_points"])
    else:  # no crossing in range: the damping still shows how close the modes come to it
        speeds = np.linspace(cs.search_range_ms[0], cs.search_range_ms[1], o["damping_points"])
    damping = least_damped(linear.eigen(params, speeds))
    ctx.progress(1, 2)
    data = ctx.csv("damping", damping, "Damping ratio and frequency of the least-damped modes at each speed")
    ctx.figure("damping", F.damping_plot(damping, ms_to_kmh(vc)), "Damping ratio of the least-damped oscillatory "
               "modes versus speed (colour: frequency); the linear critical speed is where the first reaches 0.",
               data)
    states, bodies = mode_shape(model, cs.eigenvector) if cs.status.ok else ([], [])
    if states:
        ctx.csv("mode_shape", states, "The unstable mode at Vc: amplitude and phase per state, relative to the "
                f"lateral state {model.lateral}")
        ctx.csv("mode_bodies", bodies, "The unstable mode at Vc: largest translation and rotation per body")
        ctx.figure("mode_shape", F.mode_shape_plot(bodies, model.lateral),
                   f"The unstable mode at Vc: largest translation and rotation of each body, per metre of "
                   f"lateral motion of {model.lateral}", "data/mode_bodies.csv")
    res.update(mode_shape=states, mode_bodies=bodies, lateral_state=model.lateral,
               damping_speeds_ms=[float(v) for v in speeds])
    return res


def _nonlinear_stage(ctx) -> dict:
    from ..attractors import AttractorOptions, nonlinear_critical_speed
    from . import assess_figures as F

    o = AttractorOptions()
    if ctx.options.get("hunting_threshold_m") is not None:
        o = dataclasses.replace(o, hunting_threshold_m=ctx.options["hunting_threshold_m"])
    # the search's finished tests are kept in the stage's work folder: an interrupted dossier
    # resumes inside the search, the longest stage
    r = nonlinear_critical_speed(ctx.params, vmax=ctx.options.get("top_speed_ms"),
                                 resolution_ms=ctx.options["resolution_ms"], options=o, journal=ctx.work_dir())
    d = r.to_dict()
    d.pop("provenance", None)
    d["cost"].pop("journal", None)   # a path of this run's cache, not part of the result
    rows = list(d["attractors"])
    if rows:
        data = ctx.csv("attractors", rows, "Attractor table: every tested speed, its verdict and the motion")
        ctx.figure("attractors", F.attractor_plot(rows, d), "Hunting amplitude max|y − y_eq| of the attractors "
                   "versus speed (filled: hunting persists; open: it dies); the nonlinear critical speed is the "
                   "lowest speed at which it persists.", data)
    return d


def sensitivity_names(params) -> tuple[tuple, tuple]:
    """(parameters to differentiate, parameters at zero). The elasticity p/V dV/dp of a parameter
    whose value is 0 is 0 by definition, and a central difference about 0 would step some of
    them (a damping, a clearance) to a negative value the model refuses."""
    from .. import sensitivity as S

    names = S.check_names(params, None)
    zero = tuple(n for n in names if float(getattr(params, n)) == 0.0)
    return tuple(n for n in names if n not in zero), zero


def _sensitivity_stage(ctx) -> dict:
    from .. import sensitivity as S

    params = ctx.params
    names, zero = sensitivity_names(params)
    r = S.critical_speed_sensitivity(params, names)
    d = r.to_dict()
    d.pop("provenance", None)
    d["zero_parameters"] = list(zero)
    d["elasticities"] = {**d["elasticities"], **{n: 0.0 for n in zero}} if r.status.ok else d["elasticities"]
    if r.status.ok:
        units = {p.name: p.unit for p in params.model.parameters}
        rows = r.ranked() + [{"name": n, "unit": units.get(n, ""), "value": 0.0, "derivative": None,
                              "derivative_kmh": None, "elasticity": 0.0} for n in zero]
        data = ctx.csv("elasticities", rows, "Elasticities d ln Vc / d ln p of the linear critical speed "
                       "(ranked by magnitude; parameters at 0 have elasticity 0)")
        ctx.figure("tornado", S.tornado_plot(r, top=15), "Which parameters move the linear critical speed: "
                   "the 15 largest elasticities d ln Vc / d ln p (+0.5: 10 % more of the parameter, 5 % more Vc).",
                   data)
        d["ranked"] = rows
    return d


def _tolerances_stage(ctx) -> dict:
    from ..uncertainty.quantities import critical_speed_uq, uq_plot

    o = ctx.options
    spec = tomllib.loads(o["tolerances_text"])
    ops = o["operating_speeds_ms"] or [None]
    results = []
    first = None
    for k, v_op in enumerate(ops):
        r = critical_speed_uq(ctx.params, spec, quantity="vc", method=o["method"], n_samples=o["samples"],
                              seed=o["seed"], operating_speed=v_op, runner="serial")
        first = first or r
        d = r.to_dict()
        results.append({"operating_speed_ms": v_op, "operating_speed_kmh": None if v_op is None else ms_to_kmh(v_op),
                        "p_hunting": d["p_hunting"], "p_hunting_ci": d["p_hunting_ci"], "status": d["status"],
                        "message": d["message"]})
        ctx.progress(k + 1, len(ops))
    d = first.to_dict()
    samples = d.pop("samples")
    d.pop("provenance", None)
    rows = [dict(zip(samples["names"], x), critical_speed_kmh=v, status=s)
            for x, v, s in zip(np.asarray(samples["x"]).tolist(), samples["values_kmh"], samples["status"])]
    data = ctx.csv("tolerance_samples", rows, "Tolerance study: the sampled parameters and each sample's Vc")
    ctx.figure("tolerances", uq_plot(first), "Distribution of the linear critical speed over the tolerances "
               f"({o['method']}, {o['samples']} model runs)", data)
    d["per_operating_speed"] = results
    return d


def assess_stages(with_tolerances: bool) -> list[Stage]:
    models = ("railhopf.models", "railhopf.linear", "railhopf.compiled.linear", "railhopf.wheelrail")
    stages = [
        Stage("linear", "Linear stability: Vc, mode shape, damping", _linear_stage,
              code=models + ("railhopf.report.assess", "railhopf.report.assess_figures"), weight=1.0),
        Stage("nonlinear", "Nonlinear critical speed (attractors)", _nonlinear_stage,
              code=models + ("railhopf.attractors", "railhopf.simulation", "railhopf.continuation",
                             "railhopf.execution", "railhopf.report.assess_figures"), weight=20.0),
        Stage("sensitivity", "Elasticities of the linear critical speed", _sensitivity_stage,
              code=models + ("railhopf.sensitivity", "railhopf.report.assess"), weight=2.0),
    ]
    if with_tolerances:
        stages.append(Stage("tolerances", "Tolerances: P(Vc < operating speed)", _tolerances_stage,
                            code=models + ("railhopf.uncertainty",), weight=5.0))
    return stages


# ---------------------------------------------------------------------------------------------
def _model_identity(model) -> dict:
    """What names the model in a cache key: its name and, for a model read from a file, a digest
    of that file (an edited vehicle description with unchanged parameter values recomputes)."""
    ident = {"model": model.name, "origin": str(getattr(model, "origin", ""))}
    path = Path(str(ident["origin"]).split(":", 1)[0])
    try:
        if path.is_file():
            ident["origin_sha256"] = hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        pass
    return ident


def _read_tolerances(path) -> str:
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"tolerances {str(path)!r}: no such file (a TOML file of uncertain parameters, "
                          "see docs/uncertainty.md)")
    text = path.read_text(encoding="utf-8")
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"tolerances {str(path)!r} is not valid TOML: {exc}") from None
    if not isinstance(spec.get("parameters"), dict) or not spec["parameters"]:
        raise ConfigError(f"tolerances {str(path)!r} has no [parameters.NAME] table (see docs/uncertainty.md)")
    return text


def _stage_options(name: str, options: AssessOptions, ident: dict, tol_text) -> dict:
    o = dict(ident)
    if name == "linear":
        o["damping_points"] = QUICK_DAMPING_POINTS if options.quick else DAMPING_POINTS
    elif name == "nonlinear":
        o["resolution_ms"] = options.resolution
        # only when given, so that a dossier cached before these options existed stays valid
        for key in ("top_speed_ms", "hunting_threshold_m"):
            if getattr(options, key) is not None:
                o[key] = float(getattr(options, key))
    elif name == "tolerances":
        o.update(tolerances_text=tol_text, method=options.tolerance_method, samples=options.n_samples,
                 seed=options.seed, operating_speeds_ms=[float(v) for v in options.operating_speeds_ms])
    return o


def assess(params, out, *, options: AssessOptions = AssessOptions(), progress: Progress | None = None) -> AssessResult:
    """Assess the running stability of ``params`` and write ``out/index.html``, ``summary.json``,
    ``figures/*.png``, ``data/*.csv`` (stage cache in ``out/.cache``).

    Parameters
    ----------
    params : resolved parameters of any model (``railhopf.resolve_params(model=..., preset=...)``)
    out : output folder (created)
    options : :class:`AssessOptions`
    progress : a :class:`~railhopf.report.engine.Progress` sink

    Returns an :class:`AssessResult`; ``to_dict()`` equals summary.json. A stage that fails is
    reported (status, reason) and its numbers are null; it never raises.

    Raises
    ------
    ParameterError / ConfigError for a bad operating speed, tolerance file or method.
    """
    from . import assess_html

    tol_text = _read_tolerances(options.tolerances) if options.tolerances is not None else None
    if tol_text is not None:
        from ..uncertainty.quantities import _spec_names

        allowed = params.model.valued_parameters
        for n in _spec_names(tomllib.loads(tol_text)):
            if n not in allowed:
                raise ParameterError(f"tolerances: {n!r} is not a parameter of model {params.model.name!r}"
                                     f"{closest(n, allowed)}")
    progress = progress or Progress()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    ident = _model_identity(params.model)
    stages = assess_stages(tol_text is not None)
    outcomes: dict[str, StageOutcome] = {}
    keys: dict[str, str] = {}
    for i, st in enumerate(stages):
        progress.start_stage(i, len(stages), st)
        oc = run_stage(st, params, _stage_options(st.name, options, ident, tol_text), outcomes, keys, out, progress,
                       options.use_cache)
        outcomes[st.name] = oc
        keys[st.name] = oc.key if oc.ok else None
        progress.end_stage(oc)
    summary = build_summary(params, list(outcomes.values()), options, time.perf_counter() - t0)
    write_json(out / "summary.json", summary)
    html = assess_html.render(params, list(outcomes.values()), summary, out)
    atomic_write_bytes(out / "index.html", html.encode("utf-8"))
    return AssessResult(summary, tuple(outcomes.values()), out,
                        {"summary": str(out / "summary.json"), "report": str(out / "index.html")})


# ---------------------------------------------------------------------------------------------
def _ok(outcomes, name):
    o = next((o for o in outcomes if o.name == name), None)
    return o.result if o is not None and o.ok else None


def verdicts(linear: dict | None, nonlinear: dict | None, operating_speeds_ms, tolerances: dict | None = None) -> list:
    """One verdict per operating speed (one general statement without any).

    Stable: the operating speed lies below the bracket of the nonlinear critical speed (hunting,
    however started, dies there), with the margin to V_nl and the method's resolution. Not
    stable: at or above the bracket's top, hunting persists. Inside the bracket: undecided at
    this resolution. Without a nonlinear critical speed, no verdict is given (its reason is)."""
    out = []
    nl_ok = nonlinear is not None and nonlinear.get("status") == "success"
    vnl = nonlinear.get("nonlinear_critical_speed_ms") if nl_ok else None
    lo, hi = (nonlinear.get("nonlinear_bracket_ms") or [None, None]) if nl_ok else (None, None)
    res = nonlinear.get("resolution_ms") if nonlinear else None
    vc = linear.get("critical_speed_ms") if linear and linear.get("status") == "success" else None
    res_txt = f"resolution {res:g} m/s = {ms_to_kmh(res):.2f} km/h; {nonlinear.get('method')}" if nl_ok else ""
    per_op = {r["operating_speed_ms"]: r for r in (tolerances or {}).get("per_operating_speed", [])}
    for v in (list(operating_speeds_ms) or [None]):
        row = {"operating_speed_ms": v, "operating_speed_kmh": None if v is None else ms_to_kmh(v), "stable": None,
               "margin_kmh": None, "margin_ms": None, "resolution_ms": res}
        if not nl_ok:
            why = nonlinear.get("message") if nonlinear else "the nonlinear stage did not run"
            row["text"] = f"no verdict: the nonlinear critical speed was not found ({why})"
        elif v is None:
            row["text"] = (f"hunting, once started, persists above V_nl = {ms_to_kmh(vnl):.2f} km/h "
                           f"({res_txt}); give --operating-speed for a verdict")
        else:
            margin = vnl - v
            row.update(margin_ms=margin, margin_kmh=ms_to_kmh(margin))
            if lo is not None and math.isfinite(lo) and v < lo:
                row["stable"] = True
                row["text"] = (f"stable at {ms_to_kmh(v):.1f} km/h with a margin of {ms_to_kmh(margin):.1f} km/h to "
                               f"the nonlinear critical speed {ms_to_kmh(vnl):.2f} km/h ({res_txt})")
            elif v >= hi:
                row["stable"] = False
                row["text"] = (f"not stable at {ms_to_kmh(v):.1f} km/h: hunting persists above V_nl = "
                               f"{ms_to_kmh(vnl):.2f} km/h ({res_txt})"
                               + (" and the straight run is linearly unstable (above Vc)" if vc and v >= vc else ""))
            else:
                row["text"] = (f"undecided at {ms_to_kmh(v):.1f} km/h: inside the bracket of the nonlinear critical "
                               f"speed [{ms_to_kmh(lo):.2f}, {ms_to_kmh(hi):.2f}] km/h ({res_txt})")
        tol = per_op.get(v)
        if tol is not None and tol.get("p_hunting") is not None:
            ci = tol.get("p_hunting_ci") or {}
            row.update(p_linear_unstable=tol["p_hunting"], p_linear_unstable_ci=[ci.get("low"), ci.get("high")])
            row["text"] += (f"; over the tolerances P(Vc < {ms_to_kmh(v):.1f} km/h) = {tol['p_hunting']:.3g}"
                            + (f" [{ci.get('low'):.3g}, {ci.get('high'):.3g}]" if ci.get("low") is not None else ""))
        out.append(row)
    return out


def track(params, operating_speeds_ms, vc_ms) -> dict | None:
    """Radius, cant and the cant deficiency [m/s^2] at each operating speed and at Vc (a vehicle
    model; None for a model without a track)."""
    model = params.model
    if "curve_radius" not in model.parameter_names:
        return None
    from ..models.vehicle.builder import cant_deficiency

    radius, cant = float(params.curve_radius), float(params.cant)
    g = float(getattr(params, "g", 9.81))
    rows = [{"speed_ms": float(v), "speed_kmh": ms_to_kmh(float(v)),
             "cant_deficiency_m_s2": cant_deficiency(float(v), radius, cant, g)}
            for v in operating_speeds_ms]
    return {"curve_radius_m": radius, "cant_rad": cant, "straight": radius == 0,
            "at_operating_speed": rows,
            "cant_deficiency_at_vc_m_s2": None if vc_ms is None else cant_deficiency(vc_ms, radius, cant, g)}


def build_summary(params, outcomes, options: AssessOptions, run_time: float) -> dict:
    from .reproduce import software_versions

    lin, nl = _ok(outcomes, "linear"), _ok(outcomes, "nonlinear")
    sens, tol = _ok(outcomes, "sensitivity"), _ok(outcomes, "tolerances")
    model = params.model
    vc = lin.get("critical_speed_ms") if lin and lin.get("status") == "success" else None
    numeric = [d for d in (lin, nl, sens, tol) if d is not None]
    if any(not o.ok for o in outcomes):
        status = Status.FAILED if all(not o.ok for o in outcomes) else Status.PARTIAL
    elif any(d.get("status") not in ("success", Status.SUCCESS.code) for d in numeric):
        status = Status.NOT_FOUND
    else:
        status = Status.SUCCESS
    from .._version import __version__

    summary = {
        "model": model.name,
        "preset": params.source,
        "variant": params.variant,
        "quick": options.quick,
        "states": [{"name": s.name, "unit": s.unit, "kind": s.kind, "description": s.description}
                   for s in model.states],
        "params": params.table(),
        "track": track(params, options.operating_speeds_ms, vc),
        "critical_speed_ms": vc,
        "critical_speed_kmh": None if vc is None else ms_to_kmh(vc),
        "frequency_hz": lin.get("frequency_hz") if vc is not None else None,
        "wavelength_m": lin.get("wavelength_m") if vc is not None else None,
        "linear_message": lin.get("message") if lin else None,
        "mode_shape": lin.get("mode_shape") if lin else None,
        "mode_bodies": lin.get("mode_bodies") if lin else None,
        "nonlinear_critical_speed_ms": nl.get("nonlinear_critical_speed_ms") if nl else None,
        "nonlinear_critical_speed_kmh": nl.get("nonlinear_critical_speed_kmh") if nl else None,
        "nonlinear_bracket_ms": nl.get("nonlinear_bracket_ms") if nl else None,
        "nonlinear_bracket_kmh": [ms_to_kmh(v) if v is not None else None for v in nl["nonlinear_bracket_ms"]]
        if nl and nl.get("nonlinear_bracket_ms") else None,
        "resolution_ms": nl.get("resolution_ms") if nl else options.resolution,
        "method": nl.get("method") if nl else None,
        "nonlinear_message": nl.get("message") if nl else None,
        "fold_check": nl.get("fold_check") if nl else None,
        "lowest_attractor": with_new_keys(nl["lowest_attractor"]) if nl and nl.get("lowest_attractor") else None,
        "attractors": [with_new_keys(r) for r in nl["attractors"]] if nl and nl.get("attractors") is not None else None,
        "elasticities": sens.get("elasticities") if sens else None,
        "elasticities_ranked": sens.get("ranked") if sens else None,
        "zero_parameters": sens.get("zero_parameters") if sens else None,
        "tolerances": None if tol is None else {k: tol.get(k) for k in (
            "method", "n_samples", "n_ok", "n_failed", "mean_kmh", "mean_ci_kmh", "std_kmh", "std_ci_kmh",
            "quantiles", "per_operating_speed", "status", "message")},
        "operating_speeds_ms": list(options.operating_speeds_ms),
        "verdict": verdicts(lin, nl, options.operating_speeds_ms, tol),
        "status": status.code,
        "status_message": status.value,
        "stages": [o.to_dict() for o in outcomes],
        "cost_s": {o.name: o.compute_seconds for o in outcomes},
        "figures": [{"path": f["path"], "caption": f["caption"], "data": f.get("data"), "stage": o.name}
                    for o in outcomes for f in o.files if f["kind"] == "figure"],
        "provenance": {"params": params.as_dict(), "model": _model_identity(model), "preset": params.source,
                       "variant": params.variant, "railhopf_version": __version__,
                       "options": {"quick": options.quick, "resolution_ms": options.resolution,
                                   "tolerances": None if options.tolerances is None else str(options.tolerances),
                                   "tolerance_method": options.tolerance_method, "samples": options.n_samples,
                                   "seed": options.seed, "top_speed_ms": options.top_speed_ms,
                                   "hunting_threshold_m": options.hunting_threshold_m},
                       "versions": software_versions()},
        "run_time_s": run_time,
        "compute_time_s": sum(o.compute_seconds for o in outcomes),
    }
    return to_jsonable(summary)


__all__ = ["AssessOptions", "AssessResult", "assess", "assess_stages", "mode_shape", "least_damped", "verdicts",
           "track", "build_summary", "sensitivity_names", "OWNED", "RESOLUTION_MS", "QUICK_RESOLUTION_MS"]
