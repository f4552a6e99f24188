"""The critical speeds as UQ quantities: one sample -> (value [m/s], status).

This is the one module of :mod:`railhopf.uncertainty` that knows the models: it turns a
parameter set into the ``evaluate({name: value}) -> (value, status)`` callable that
:func:`~railhopf.uncertainty.run_uq` and :func:`~railhopf.uncertainty.sobol_indices` take.

* :func:`linear_critical_speed_quantity` -- Vc by ``railhopf.linear.critical_speed`` (~0.3 ms
  per sample on survey2012).
* :func:`nonlinear_critical_speed_quantity` -- V_nl, the lowest speed on the branch of cycles
  from the Hopf point, by the fold locator of the continuation package
  (``railhopf.continuation.nonlinear_critical_speed``). In a study (:class:`CriticalSpeedQuantity`,
  :func:`critical_speed_uq`) each sample's fold is searched from the fold of the nominal set
  (``FoldWarmStart``, located once and sent to the workers with the evaluation): ~1-3 ms per
  sample on survey2012 against ~20-40 ms from the Hopf point (docs/uncertainty.md), the same V_nl
  to 1e-8 relative. A warm start that fails falls back to the search from the Hopf point, and
  that one to the branch (``fast_options``, then the default options). How each sample was
  found is its info ``start``, counted in ``stats["vnl_start"]``.

A failed sample is a status, never an exception: ``"not_found"`` (no Hopf point in range),
``"bracketed"`` (the fold was only bracketed), or the continuation's status code.

Limitations: the branch is the one from the lowest Hopf point in [vmin, vmax]; a branch of
cycles that does not start there (an isolated one) is not seen, as in ``continue_hunting``.
"""

from __future__ import annotations

import math
import platform
import time
import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ParameterError, closest
from ..results import Status, to_jsonable
from ..units import ms_to_kmh

#: the fast branch stops at this factor times the Hopf speed (past the fold of a subcritical one)
FAST_VMAX_FACTOR = 1.01
QUANTITIES = ("vc", "vnl")


def fast_options():
    """ContinuationOptions tuned for V_nl alone (fold detection only, large steps, rtol 1e-8)."""
    from ..continuation import ContinuationOptions

    return ContinuationOptions(detect=("fold",), ds=0.4, ds_max=2.0, max_angle_rad=1.0, rtol=1e-8, atol=1e-10)


def linear_critical_speed_quantity(params, *, vmin: float = 1.0, vmax: float = 200.0,
                                   xtol: float = 1e-9) -> tuple[float, str]:
    """(Vc [m/s], status) of ``params``; status 'not_found' when there is no Hopf point in range."""
    from ..linear import critical_speed

    r = critical_speed(params, vmin=vmin, vmax=vmax, xtol=xtol)
    if not r.status.ok:
        return math.nan, r.status.code
    if r.kind != "hopf":
        return math.nan, Status.NOT_FOUND.code
    return float(r.critical_speed_ms), Status.SUCCESS.code


def nonlinear_critical_speed_quantity(params, *, vmin: float, vmax: float, options=None,
                                      warm_start=None) -> tuple[float, str]:
    """(V_nl [m/s], status): the lowest speed with a cycle on the branch from the Hopf point.

    ``options``: None (default) for the direct fold locator of the continuation package
    (``nonlinear_critical_speed``; from ``warm_start``, a :class:`~railhopf.continuation.FoldWarmStart`
    of a nearby parameter set, when given), with the branch of :func:`fast_options` and then of
    the default options as fallbacks; or ContinuationOptions of the branch, followed in
    [vmin, min(vmax, FAST_VMAX_FACTOR Vc)].
    """
    value, status, _ = _vnl_sample(params, vmin, vmax, options, warm_start)
    return value, status


def _vnl_sample(params, vmin, vmax, options, warm_start) -> tuple[float, str, dict]:
    """(V_nl, status, {"start": how it was found}) -- 'warm', 'fallback' (warm start failed, then
    from the Hopf point), 'hopf' (from the Hopf point), 'branch' (the fold locator failed, then
    the branch)."""
    from ..continuation import continue_hunting, nonlinear_critical_speed
    from ..linear import critical_speed

    if options is None:
        # the direct fold locator of the continuation package (from the warm start, or with large
        # steps from the Hopf point; the fold solved on its bracket); the branch below is the
        # fallback when it fails
        fr = nonlinear_critical_speed(params, vmin=vmin, vmax=vmax, warm_start=warm_start)
        if fr.status.ok and math.isfinite(fr.speed_ms):
            return float(fr.speed_ms), Status.SUCCESS.code, {"start": fr.stats.get("start", "hopf")}
    info = {"start": "branch"}
    cs = critical_speed(params, vmin=vmin, vmax=vmax, xtol=1e-9)
    if not cs.status.ok or cs.kind != "hopf":
        return math.nan, Status.NOT_FOUND.code, info
    from ..continuation import ContinuationOptions

    top = min(float(vmax), FAST_VMAX_FACTOR * cs.critical_speed_ms)
    br = continue_hunting(params, vmin=vmin, vmax=top, start="hopf", options=options or fast_options())
    if options is None and (br.values.size == 0 or any(not f.status.ok for f in br.folds)):
        # the large steps can leave a fold just past grazing only bracketed (its location's Newton
        # corrections fail there): once more with the default steps and tolerances
        br = continue_hunting(params, vmin=vmin, vmax=top, start="hopf", options=ContinuationOptions(detect=("fold",)))
    if br.values.size == 0:
        return math.nan, (br.status.code if not br.status.ok else Status.NOT_FOUND.code), info
    if any(not f.status.ok for f in br.folds):
        return math.nan, Status.BRACKETED.code, info
    v = br.nonlinear_critical_speed_ms
    if not math.isfinite(v):
        return math.nan, Status.NOT_FOUND.code, info
    return float(v), Status.SUCCESS.code, info


#: a study of V_nl with at least this many model runs starts each sample's fold search from the
#: nominal fold (``FoldWarmStart``, built once, ~0.15 s on survey2012) instead of the Hopf point
WARM_START_MIN_RUNS = 8


@dataclass(frozen=True, eq=False)
class CriticalSpeedQuantity:
    """``evaluate({name: value}) -> (speed [m/s], status)`` for ``run_uq``: the nominal
    ``params`` with the sampled values set (picklable: usable with the process runners).

    ``quantity``: 'vc' or 'vnl'; ``vmin``/``vmax``: speed range [m/s]; ``options``: the
    ContinuationOptions of a branch per V_nl sample (None: the fold locator, see
    :func:`nonlinear_critical_speed_quantity`).

    ``warm_start`` (V_nl with ``options`` None): 'auto' (default) searches each sample's fold
    from the fold of the nominal ``params``, located once (at the first sample, or by
    :meth:`prepare` before the object is sent to workers, which then receive it with the
    object); a :class:`~railhopf.continuation.FoldWarmStart`; or None (every sample from its
    Hopf point). A sample whose warm start fails is searched from its Hopf point; how each was
    found is the ``start`` of :meth:`sample`'s info.
    """

    params: object
    quantity: str = "vc"
    vmin: float = 1.0
    vmax: float = 200.0
    options: object = field(default=None)
    warm_start: object = "auto"

    def __post_init__(self):
        if self.quantity not in QUANTITIES:
            raise ParameterError(f"quantity={self.quantity!r} is unknown{closest(str(self.quantity), QUANTITIES)}; "
                                 f"allowed: {', '.join(QUANTITIES)}")
        from ..continuation import FoldWarmStart

        if not (self.warm_start is None or self.warm_start == "auto" or isinstance(self.warm_start, FoldWarmStart)):
            raise ParameterError(f"warm_start={self.warm_start!r}: allowed 'auto', None or a FoldWarmStart")

    def prepare(self):
        """Locate the nominal fold now (for 'vnl' with warm_start 'auto'); returns the
        FoldWarmStart in use, or None."""
        if self.quantity != "vnl" or self.options is not None or self.warm_start is None:
            return None
        if self.warm_start != "auto":
            return self.warm_start
        ws = self.__dict__.get("_nominal_fold")
        if ws is None:
            from ..continuation import fold_warm_start

            ws = fold_warm_start(self.params, vmin=self.vmin, vmax=self.vmax)
            object.__setattr__(self, "_nominal_fold", ws)  # kept in the pickled state
        return ws

    def __call__(self, values) -> tuple[float, str]:
        value, status, _ = self.sample(values)
        return value, status

    def sample(self, values) -> tuple[float, str, dict]:
        """(speed [m/s], status, info): info['start'] for V_nl says how the fold was found
        ('warm', 'fallback', 'hopf' or 'branch', see :func:`nonlinear_critical_speed_quantity`)."""
        try:
            p = self.params.replace(**values)
        except ParameterError:
            return math.nan, "invalid_parameters", {}
        if self.quantity == "vc":
            return (*linear_critical_speed_quantity(p, vmin=self.vmin, vmax=self.vmax), {})
        ws = self.prepare()
        return _vnl_sample(p, self.vmin, self.vmax, self.options, ws)


def nominal_values(params) -> dict:
    """{name: value} of every valued parameter (the nominal values of '±x %' tolerances)."""
    return {n: float(getattr(params, n)) for n in params.model.valued_parameters}


# ---------------------------------------------------------------------------------------------
#: methods of :func:`critical_speed_uq`: those of ``run_uq`` and 'saltelli' (Sobol' indices)
CS_UQ_METHODS = ("mc", "lhs", "sobol", "pce", "saltelli")


def _kmh_ci(ci):
    if ci is None:
        return None
    return {"low": ms_to_kmh(ci.low), "high": ms_to_kmh(ci.high), "level": ci.level, "method": ci.method}


@dataclass(frozen=True)
class CriticalSpeedUQ:
    """Uncertainty of a critical speed (``quantity`` 'vc' or 'vnl'), in km/h for display.

    ``samples`` / ``values_ms`` / ``sample_status`` hold every evaluated sample (failed ones
    too); the statistics exclude the ``n_failed`` failures. ``p_hunting`` = P(V < V_op) with its
    interval when an operating speed was given. ``uq`` is the underlying
    :class:`~railhopf.uncertainty.UQResult` (methods mc, lhs, sobol, pce); ``sobol`` the Sobol'
    indices (method 'saltelli', or from the PCE).
    """

    quantity: str
    method: str
    status: Status
    message: str
    n_samples: int
    n_failed: int
    mean_ms: float
    std_ms: float
    mean_ci_ms: object
    std_ci_ms: object
    quantiles_ms: dict
    quantiles_ci_ms: dict
    operating_speed_ms: float | None
    p_hunting: float | None
    p_hunting_ci: object
    names: tuple
    samples: np.ndarray = field(repr=False)
    values_ms: np.ndarray = field(repr=False)
    sample_status: tuple = field(repr=False)
    sobol: object = None
    uq: object = field(default=None, repr=False)
    provenance: dict = field(default_factory=dict, repr=False)
    stats: dict = field(default_factory=dict)

    @property
    def ok(self) -> np.ndarray:
        from .evaluation import ok_mask

        return ok_mask(self.values_ms, self.sample_status)

    @property
    def mean_kmh(self) -> float:
        return ms_to_kmh(self.mean_ms)

    @property
    def std_kmh(self) -> float:
        return ms_to_kmh(self.std_ms)

    def to_dict(self) -> dict:
        from .evaluation import status_counts

        return to_jsonable({
            "quantity": self.quantity, "method": self.method, "status": self.status.code, "message": self.message,
            "n_samples": self.n_samples, "n_ok": self.n_samples - self.n_failed, "n_failed": self.n_failed,
            "status_counts": status_counts(self.sample_status),
            "mean_kmh": self.mean_kmh, "mean_ci_kmh": _kmh_ci(self.mean_ci_ms),
            "std_kmh": self.std_kmh, "std_ci_kmh": _kmh_ci(self.std_ci_ms),
            "quantiles": {k: ms_to_kmh(v) for k, v in self.quantiles_ms.items()},
            "quantiles_ci": {k: _kmh_ci(v) for k, v in self.quantiles_ci_ms.items()},
            "operating_speed_kmh": None if self.operating_speed_ms is None else ms_to_kmh(self.operating_speed_ms),
            "p_hunting": self.p_hunting, "p_hunting_ci": None if self.p_hunting_ci is None else self.p_hunting_ci.to_dict(),
            "sobol": None if self.sobol is None else self.sobol.to_dict(),
            "pce": None if self.uq is None or self.uq.pce is None else self.uq.pce.to_dict(),
            "notes": [] if self.uq is None else list(self.uq.notes),
            "samples": {"names": list(self.names), "x": self.samples, "values_kmh": ms_to_kmh(self.values_ms),
                        "status": list(self.sample_status)},
            "stats": self.stats, "provenance": self.provenance,
        })

    def plot(self, path=None, ax=None):
        return uq_plot(self, path=path, ax=ax)


def uq_plot(result: CriticalSpeedUQ, path=None, ax=None):
    """Histogram and ECDF of the successful samples [km/h] (with the PCE surrogate's ECDF for
    method 'pce' and the operating speed as a line). ``ax``: a pair of axes, or None."""
    from ..plotting import _mpl, finish

    plt = _mpl()
    if ax is None:
        fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    fig = ax[0].figure
    y = ms_to_kmh(result.values_ms[result.ok])
    label = "V_c" if result.quantity == "vc" else "V_nl"
    ax[0].hist(y, bins=max(10, min(60, int(np.sqrt(max(y.size, 1))))), density=True, color="tab:blue", alpha=0.7)
    ax[0].set_xlabel(f"{label} [km/h]")
    ax[0].set_ylabel("density [1/(km/h)]")
    ys = np.sort(y)
    ax[1].step(ys, np.arange(1, ys.size + 1) / max(ys.size, 1), where="post", label=f"{ys.size} model runs")
    if result.uq is not None and result.uq.pce is not None:
        from .sampling import sample

        xs = sample(result.uq.inputs, 20000, "mc", 1)
        ss = np.sort(ms_to_kmh(result.uq.pce(xs)))
        ax[1].plot(ss, np.arange(1, ss.size + 1) / ss.size, "--", label="PCE surrogate")
    if result.operating_speed_ms is not None:
        for a in ax:
            a.axvline(ms_to_kmh(result.operating_speed_ms), color="tab:red", lw=1.0, label="operating speed")
    ax[1].set_xlabel(f"{label} [km/h]")
    ax[1].set_ylabel("P(V <= v)")
    ax[1].legend(loc="best", fontsize=8)
    ax[0].set_title(f"{result.method}: mean {result.mean_kmh:.2f} km/h, std {result.std_kmh:.2f} km/h")
    return finish(fig, path)


def _spec_names(spec) -> tuple:
    """The parameter names of a spec (checked against the model before the distributions are
    read, so that a misspelt name is reported as such, not as a missing nominal value)."""
    import tomllib
    from pathlib import Path

    from .distributions import UncertainInputs

    if isinstance(spec, UncertainInputs):
        return spec.names
    if isinstance(spec, (str, Path)):
        try:
            spec = tomllib.loads(Path(spec).read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError):
            return ()  # as_inputs reports it
    table = spec.get("parameters") if hasattr(spec, "get") else None
    return tuple(table) if isinstance(table, dict) else ()


def critical_speed_uq(params, spec, *, quantity: str = "vc", method: str = "mc", n_samples: int | None = 256,
                      seed: int = 0, operating_speed: float | None = None, vmin: float = 1.0, vmax: float = 200.0,
                      uq_options=None, continuation_options=None, runner=None, workers: int | None = None,
                      store=None, resume: bool = False, overwrite: bool = False, progress=None,
                      warm_start="auto") -> CriticalSpeedUQ:
    """Propagate the parameter uncertainty of ``spec`` to a critical speed of ``params``.

    Parameters
    ----------
    params : nominal parameter set (the nominal values of '±x %' tolerances)
    spec : UncertainInputs, dict or TOML path (:mod:`railhopf.uncertainty.distributions`); every
        name must be a valued parameter of the model
    quantity : 'vc' or 'vnl'
    method : 'mc', 'lhs', 'sobol', 'pce' (run_uq) or 'saltelli' (Sobol' indices; ``n_samples``
        is then the base count N, a power of two, and N (d + 2) model runs are made; the summary
        statistics come from the 2 N rows of its A and B matrices)
    operating_speed : [m/s]; then ``p_hunting`` = P(V < operating_speed)
    vmin, vmax : speed range [m/s] of each sample's critical speed
    runner, workers, store, resume, overwrite, progress : as in :func:`railhopf.uncertainty.run_uq`
    warm_start : for 'vnl' (without ``continuation_options``): 'auto' (default) locates the fold of
        the nominal ``params`` once, before the samples run, when the study makes at least
        ``WARM_START_MIN_RUNS`` model runs, and searches every sample's fold from it (it travels
        to the workers with the evaluation); None searches every sample from its Hopf point; or a
        :class:`~railhopf.continuation.FoldWarmStart`. A sample whose warm start fails is searched
        from its Hopf point. ``stats["vnl_start"]`` counts how the samples were found ('warm',
        'fallback', 'hopf', 'branch'), ``stats["warm_start"]`` describes the nominal fold used.

    Warnings raised while the samples are built (e.g. the wheelset's DamperWarning for a sampled
    yaw damper with a negative slope) are collected, not printed per sample: their counts and
    first message are in ``stats["warnings"]``.

    Raises
    ------
    ParameterError / ConfigError for an unknown parameter, method or a bad spec.
    """
    from .study import UQOptions, as_inputs

    t0 = time.perf_counter()
    if method not in CS_UQ_METHODS:
        raise ParameterError(f"method={method!r} is unknown{closest(str(method), CS_UQ_METHODS)}; allowed: "
                             f"{', '.join(CS_UQ_METHODS)}")
    allowed = params.model.valued_parameters
    for n in _spec_names(spec):
        if n not in allowed:
            raise ParameterError(f"uncertain parameter {n!r} is not a parameter of model {params.model.name!r}"
                                 f"{closest(n, allowed)}; allowed: {', '.join(allowed)}")
    inputs = as_inputs(spec, nominal_values(params))
    if warm_start == "auto" and quantity == "vnl" and continuation_options is None:
        runs = (int(n_samples) * (inputs.dim + 2) if method == "saltelli" else int(n_samples)) if n_samples else None
        if runs is not None and runs < WARM_START_MIN_RUNS:
            warm_start = None
    evaluate = CriticalSpeedQuantity(params, quantity, float(vmin), float(vmax), continuation_options, warm_start)
    opt = uq_options or UQOptions()
    from .._version import __version__

    prov = to_jsonable({"params": params.as_dict(), "variant": params.variant, "preset": params.source,
                        "model": params.model.name, "inputs": inputs.to_dict(), "seed": seed, "method": method,
                        "vmin_ms": vmin, "vmax_ms": vmax,
                        "continuation_options": None if continuation_options is None else repr(continuation_options),
                        "railhopf_version": __version__,
                        "python_version": platform.python_version()})
    thr = None if operating_speed is None else float(operating_speed)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = _critical_speed_uq(evaluate, inputs, quantity, method, n_samples, seed, thr, opt, prov, t0, runner,
                                 workers, store, resume, overwrite, progress)
    if caught:
        counts = {}
        for w in caught:
            key = w.category.__name__
            counts.setdefault(key, [0, str(w.message)])[0] += 1
        res = replace(res, stats={**res.stats, "warnings": {k: {"count": c, "first": m} for k, (c, m) in counts.items()}})
    return res


def _critical_speed_uq(evaluate, inputs, quantity, method, n_samples, seed, thr, opt, prov, t0, runner, workers, store,
                       resume, overwrite, progress):
    from .evaluation import info_counts
    from .study import run_uq

    # the store's manifest must name the nominal vehicle and the speed range too: a resumed run with
    # other --set values (same sampled rows) must be refused, not given the stored speeds
    label = f"{quantity}_ms [{_digest(prov)}]"
    extra = {}
    if quantity == "vnl":
        # the nominal fold is located here, once: the evaluation carries it to every worker
        t_ws = time.perf_counter()
        ws = evaluate.prepare()
        if ws is not None:
            extra["warm_start"] = {"status": ws.status.code, "reason": ws.reason, "speed_kmh": ws.speed_kmh,
                                   "time_s": time.perf_counter() - t_ws}
    if method != "saltelli":
        r = run_uq(evaluate.sample, inputs, method, n_samples, seed, quantity=label, threshold=thr, options=opt,
                   runner=runner, workers=workers, store=store, resume=resume, overwrite=overwrite, progress=progress)
        if quantity == "vnl":
            extra["vnl_start"] = info_counts(r.sample_info, "start")
        return CriticalSpeedUQ(quantity, method, r.status, r.status.value, r.n_samples, r.n_failed, r.mean, r.std,
                               r.mean_ci, r.std_ci, dict(r.quantiles), dict(r.quantiles_ci), thr, r.p_exceed,
                               r.p_exceed_ci, r.names, r.samples, r.values, r.sample_status, r.sensitivity, r,
                               prov, {"elapsed_s": time.perf_counter() - t0, "n_resumed": r.n_resumed,
                                      "runner": r.runner, "time_per_sample_s": r.elapsed_s / max(r.n_samples, 1),
                                      **extra})
    return _saltelli(evaluate.sample, inputs, n_samples, seed, thr, opt, prov, t0, quantity, label,
                     dict(runner=runner, workers=workers, store=store, resume=resume, overwrite=overwrite,
                          progress=progress), extra)


def _digest(prov: dict) -> str:
    """Short hash of what a sample's value depends on besides its sampled values."""
    import hashlib
    import json

    keep = {k: prov[k] for k in ("params", "variant", "model", "vmin_ms", "vmax_ms", "continuation_options")}
    return hashlib.sha256(json.dumps(keep, sort_keys=True).encode()).hexdigest()[:16]


def _saltelli(evaluate, inputs, n_base, seed, thr, opt, prov, t0, quantity, label, run_kw, extra) -> CriticalSpeedUQ:
    from .evaluation import evaluate_samples, info_counts, ok_mask
    from .sampling import saltelli_design
    from .sobol import sobol_from_outputs
    from .statistics import exceedance, mean_ci, quantiles_ci, std_ci

    if n_base is None:
        raise ParameterError("method='saltelli' needs n_samples (the base count N, a power of two)")
    x = saltelli_design(inputs, int(n_base), seed)
    manifest = {"kind": "uq-saltelli", "quantity": label, "n_base": int(n_base), "seed": seed,
                "inputs": inputs.to_dict()}
    ev = evaluate_samples(evaluate, inputs.names, x, manifest=manifest, prefix="saltelli", **run_kw)
    if quantity == "vnl":
        extra = {**extra, "vnl_start": info_counts(ev.infos, "start")}
    ok = ok_mask(ev.values, ev.statuses)
    sob = sobol_from_outputs(inputs, ev.values, ok, level=opt.level, seed=seed)
    d = inputs.dim
    rows = np.arange(ev.values.size).reshape(-1, d + 2)[:, [0, d + 1]].ravel()  # the A and B matrices
    y = ev.values[rows][ok[rows]]
    n_failed = int((~ok).sum())
    nan_ci = None
    if y.size >= 2:
        m, mci = mean_ci(y, opt.level)
        s, sci = std_ci(y, opt.level, n_boot=opt.n_boot, seed=seed)
        q, qci = quantiles_ci(y, opt.quantile_levels, opt.level, n_boot=opt.n_boot, seed=seed)
        p = pci = None
        if thr is not None:
            p, pci, _ = exceedance(y, thr, side="below", level=opt.level, method=opt.ci_method)
        status = Status.SUCCESS if n_failed == 0 else Status.PARTIAL
        msg = "success" if n_failed == 0 else f"partial: {n_failed} samples failed (excluded, counted in n_failed)"
    else:
        m = s = math.nan
        mci = sci = nan_ci
        q, qci, p, pci = {format(float(k), "g"): math.nan for k in opt.quantile_levels}, {}, None, None
        status, msg = Status.FAILED, "failed: fewer than 2 samples of the A and B matrices succeeded"
    return CriticalSpeedUQ(quantity, "saltelli", status, msg, int(ev.values.size), n_failed, m, s, mci, sci, q, qci,
                           thr, p, pci, tuple(inputs.names), x, ev.values, ev.statuses, sob, None, prov,
                           {"elapsed_s": time.perf_counter() - t0, "n_resumed": ev.n_resumed, "runner": ev.runner,
                            "n_base": int(n_base), "n_statistics_samples": int(y.size),
                            "time_per_sample_s": (time.perf_counter() - t0) / max(ev.values.size, 1), **extra})


__all__ = ["CS_UQ_METHODS", "CriticalSpeedUQ", "uq_plot", "critical_speed_uq", "FAST_VMAX_FACTOR", "fast_options", "linear_critical_speed_quantity", "nonlinear_critical_speed_quantity",
           "CriticalSpeedQuantity", "nominal_values", "WARM_START_MIN_RUNS"]
