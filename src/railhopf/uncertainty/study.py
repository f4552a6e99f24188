"""One uncertainty study: sample the inputs, evaluate, summarise -- ``run_uq`` and ``UQResult``.

``run_uq(evaluate, spec, method, n_samples, seed)`` draws the design of ``method`` (Monte Carlo,
Latin hypercube, scrambled Sobol', or the training design of a polynomial chaos), evaluates every
sample through the study runners (serial by default; threads, processes, Dask) with each finished
sample written to the resumable store when a folder is given, and returns a frozen
:class:`UQResult`: mean, std and quantiles with confidence intervals, the probability that the
quantity is below (or above) an operating value, the samples with their per-sample status, and,
for ``method="pce"``, the expansion and its Sobol' indices.

Failed samples (status other than ``"success"`` or a non-finite value) are kept in the result
with their status, excluded from every statistic, and counted in ``n_failed``.

For the MC vs QMC vs PCE comparison on a cheap function, :func:`convergence_study` repeats the
estimate over several sample counts and independent seeds and fits the error slopes.
"""

from __future__ import annotations

import math
import platform
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from ..errors import ParameterError, closest
from ..results import Status, to_jsonable
from .distributions import UncertainInputs
from .evaluation import SUCCESS, evaluate_samples, ok_mask, status_counts
from .pce import PCEOptions, PolynomialChaos, bootstrap_coefficients, fit_pce, pce_design
from .sampling import SAMPLING_METHODS, sample
from .sobol import SobolIndices, sobol_from_pce
from .statistics import (
    EXCEED_SIDES,
    PROPORTION_CI_METHODS,
    QUANTILE_LEVELS,
    Interval,
    error_slope,
    exceedance,
    mean_ci,
    quantiles_ci,
    std_ci,
)

UQ_METHODS = SAMPLING_METHODS + ("pce",)


#: the outcome of a study is a :class:`railhopf.results.Status` (SUCCESS, PARTIAL, FAILED); the old
#: name stays for code written against it
UQStatus = Status


@dataclass(frozen=True)
class UQOptions:
    """How the statistics are computed (every default documented).

    Attributes
    ----------
    level : confidence level of every interval (0.95).
    quantile_levels : quantiles reported, in percent ((5, 50, 95)); keys '5', '50', '95'.
    exceed_side : 'below' (default: P(Q < threshold), e.g. the critical speed below the operating
        speed, i.e. hunting) or 'above'.
    ci_method : interval of the exceedance probability: 'wilson' (default) or 'clopper-pearson'.
    n_boot : bootstrap resamples for the std and quantile intervals (500) and PCE refits (100 max).
    pce : :class:`~.pce.PCEOptions` for method='pce'.
    n_surrogate : Monte Carlo samples of the PCE surrogate for its quantiles and exceedance (20000).
    n_validation : extra Monte Carlo evaluations of the model for a hold-out PCE error (0 = none;
        a regression always reports its leave-one-out error).
    """

    level: float = 0.95
    quantile_levels: tuple[float, ...] = QUANTILE_LEVELS
    exceed_side: str = "below"
    ci_method: str = "wilson"
    n_boot: int = 500
    pce: PCEOptions = field(default_factory=PCEOptions)
    n_surrogate: int = 20000
    n_validation: int = 0

    def __post_init__(self):
        if not 0.0 < self.level < 1.0:
            raise ParameterError(f"level={self.level!r} must be in (0, 1)")
        if self.exceed_side not in EXCEED_SIDES:
            raise ParameterError(f"exceed_side={self.exceed_side!r} is unknown{closest(str(self.exceed_side), EXCEED_SIDES)}; "
                                 "allowed: below, above")
        if self.ci_method not in PROPORTION_CI_METHODS:
            raise ParameterError(f"ci_method={self.ci_method!r} is unknown{closest(str(self.ci_method), PROPORTION_CI_METHODS)}; "
                                 f"allowed: {', '.join(PROPORTION_CI_METHODS)}")
        for name in ("n_boot", "n_surrogate"):
            if getattr(self, name) < 10:
                raise ParameterError(f"{name}={getattr(self, name)!r} must be >= 10")
        if self.n_validation < 0:
            raise ParameterError(f"n_validation={self.n_validation!r} must be >= 0")

    def to_dict(self) -> dict:
        return to_jsonable({**{k: getattr(self, k) for k in ("level", "quantile_levels", "exceed_side", "ci_method",
                                                           "n_boot", "n_surrogate", "n_validation")},
                            "pce": self.pce.to_dict()})


@dataclass(frozen=True)
class UQResult:
    """Result of :func:`run_uq`. ``to_dict()`` is the JSON form (what a CLI prints).

    ``samples`` (n, d) in ``names`` order, ``values`` (n,) and ``sample_status`` (n,) hold every
    evaluated sample, failed ones included. The statistics use the ``n_ok`` successful ones (for
    method='pce': the surrogate, see ``pce``). ``p_exceed`` is P(Q < threshold) for
    exceed_side='below' (None when no threshold was given). ``sample_info`` (n,) holds the info
    dict of each sample when ``evaluate`` returned (value, status, info), else None.
    """

    quantity: str
    method: str
    status: UQStatus
    n_samples: int
    n_failed: int
    mean: float
    mean_ci: Interval
    std: float
    std_ci: Interval
    quantiles: dict[str, float]
    quantiles_ci: dict[str, Interval]
    threshold: float | None
    exceed_side: str
    p_exceed: float | None
    p_exceed_ci: Interval | None
    names: tuple[str, ...]
    samples: np.ndarray = field(repr=False)
    values: np.ndarray = field(repr=False)
    sample_status: tuple[str, ...] = field(repr=False)
    inputs: UncertainInputs = field(repr=False)
    seed: int | None = None
    options: UQOptions = field(default_factory=UQOptions, repr=False)
    sensitivity: SobolIndices | None = None
    pce: PolynomialChaos | None = field(default=None, repr=False)
    notes: tuple[str, ...] = ()
    elapsed_s: float = 0.0
    n_resumed: int = 0
    runner: dict = field(default_factory=dict)
    sample_info: tuple = field(default=(), repr=False)

    @property
    def n_ok(self) -> int:
        return self.n_samples - self.n_failed

    @property
    def ok(self) -> np.ndarray:
        return ok_mask(self.values, self.sample_status)

    def to_dict(self) -> dict:
        from .._version import __version__

        ci = lambda i: None if i is None else i.to_dict()  # noqa: E731
        d = {
            "quantity": self.quantity, "method": self.method, "status": self.status.code,
            "message": self.status.value,
            "n_samples": self.n_samples, "n_ok": self.n_ok, "n_failed": self.n_failed,
            "status_counts": status_counts(self.sample_status),
            "mean": self.mean, "mean_ci": ci(self.mean_ci), "std": self.std, "std_ci": ci(self.std_ci),
            "quantiles": dict(self.quantiles), "quantiles_ci": {k: ci(v) for k, v in self.quantiles_ci.items()},
            "threshold": self.threshold, "exceed_side": self.exceed_side,
            "p_exceed": self.p_exceed, "p_exceed_ci": ci(self.p_exceed_ci),
            "sensitivity": None if self.sensitivity is None else self.sensitivity.to_dict(),
            "pce": None if self.pce is None else self.pce.to_dict(),
            "notes": list(self.notes),
            "samples": {"names": list(self.names), "x": self.samples, "values": self.values,
                        "status": list(self.sample_status)},
            "provenance": {"inputs": self.inputs.to_dict(), "seed": self.seed, "options": self.options.to_dict(),
                           "railhopf_version": __version__, "python_version": platform.python_version()},
            "stats": {"elapsed_s": self.elapsed_s, "n_resumed": self.n_resumed, "runner": self.runner},
        }
        return to_jsonable(d)


# ---------------------------------------------------------------------------------------------
def as_inputs(spec, nominal: Mapping[str, float] | None = None) -> UncertainInputs:
    """``spec``: UncertainInputs, a parsed TOML dict, or the path of a TOML file."""
    if isinstance(spec, UncertainInputs):
        return spec
    if isinstance(spec, (str, Path)):
        return UncertainInputs.from_toml(spec, nominal=nominal)
    if isinstance(spec, Mapping):
        return UncertainInputs.from_dict(spec, nominal=nominal)
    raise ParameterError(f"spec={spec!r} must be UncertainInputs, a dict or the path of a TOML file")


@dataclass(frozen=True)
class UQStudy:
    """What is computed: the model, its uncertain inputs, the method and its size (see run_uq)."""

    evaluate: Callable = field(repr=False)
    inputs: UncertainInputs
    method: str = "mc"
    n_samples: int | None = None
    seed: int = 0
    quantity: str = "value"
    threshold: float | None = None
    options: UQOptions = field(default_factory=UQOptions)

    def __post_init__(self):
        if self.method not in UQ_METHODS:
            raise ParameterError(f"method={self.method!r} is unknown{closest(str(self.method), UQ_METHODS)}; "
                                 f"allowed: {', '.join(UQ_METHODS)}")
        needs_n = self.method != "pce" or self.options.pce.fit == "regression"
        if needs_n and (self.n_samples is None or isinstance(self.n_samples, bool)
                        or not isinstance(self.n_samples, (int, np.integer)) or self.n_samples < 2):
            raise ParameterError(f"n_samples={self.n_samples!r} must be an integer >= 2 for method={self.method!r}")
        if not needs_n and self.n_samples is not None:
            raise ParameterError(f"n_samples={self.n_samples!r}: with PCEOptions(fit='quadrature') the rule sets the "
                                 "number of evaluations ((quadrature_order + 1) ** d); pass n_samples=None")
        if self.threshold is not None and not math.isfinite(float(self.threshold)):
            raise ParameterError(f"threshold={self.threshold!r} must be finite (or None)")

    def manifest(self) -> dict:
        return to_jsonable({"kind": "uq", "quantity": self.quantity, "method": self.method,
                            "n_samples": self.n_samples, "seed": self.seed, "inputs": self.inputs.to_dict(),
                            "pce": self.options.pce.to_dict() if self.method == "pce" else None,
                            "n_validation": self.options.n_validation if self.method == "pce" else 0})

    def run(self, *, runner=None, workers: int | None = None, store=None, resume: bool = False,
            overwrite: bool = False, progress=None) -> UQResult:
        return _run(self, runner=runner, workers=workers, store=store, resume=resume, overwrite=overwrite,
                    progress=progress)


def run_uq(
    evaluate: Callable,
    spec,
    method: str = "mc",
    n_samples: int | None = None,
    seed: int = 0,
    *,
    quantity: str = "value",
    threshold: float | None = None,
    options: UQOptions = UQOptions(),
    nominal: Mapping[str, float] | None = None,
    runner=None,
    workers: int | None = None,
    store=None,
    resume: bool = False,
    overwrite: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> UQResult:
    """Propagate the input uncertainty of ``spec`` through ``evaluate``.

    Parameters
    ----------
    evaluate : callable
        ``evaluate({name: value}) -> (value, status)``; status 'success' or a failure code
        (see :mod:`railhopf.uncertainty.evaluation`). For the critical speed: the value in m/s.
    spec : UncertainInputs, dict or TOML path
        The uncertain inputs (:mod:`railhopf.uncertainty.distributions`).
    method : 'mc', 'lhs', 'sobol' (n_samples a power of two) or 'pce'.
    n_samples : number of model evaluations (for 'pce' with fit='quadrature': set by the rule).
    seed : seeds the design, the bootstrap and the surrogate sample; same seed, same result.
    quantity : name of the output (for the record), e.g. 'critical_speed_ms'.
    threshold : operating value; then ``p_exceed`` = P(Q < threshold) (options.exceed_side).
    options : :class:`UQOptions`.
    nominal : nominal values for ``tolerance = '±p %'`` entries of a TOML/dict spec.
    runner, workers : where samples run (default: serial in this thread); see
        ``railhopf.execution.runners.make_runner``.
    store : folder of the resumable store (None: nothing on disk); ``resume=True`` continues an
        interrupted run in the same folder, ``overwrite=True`` starts it again.

    Returns
    -------
    UQResult

    Raises
    ------
    ParameterError / ConfigError (both ValueError) for a bad method, size, spec or store.

    Example
    -------
    >>> res = run_uq(lambda v: (v["Kx"] * 1e-4, "success"),
    ...              {"parameters": {"Kx": {"dist": "uniform", "low": 0.8e6, "high": 1.0e6}}},
    ...              "sobol", 256, seed=1)
    >>> round(res.mean, 3)
    90.0
    """
    inputs = as_inputs(spec, nominal)
    study = UQStudy(evaluate, inputs, method, n_samples, seed, quantity, threshold, options)
    return study.run(runner=runner, workers=workers, store=store, resume=resume, overwrite=overwrite,
                     progress=progress)


def _run(study: UQStudy, *, runner, workers, store, resume, overwrite, progress) -> UQResult:
    t0 = time.perf_counter()
    inputs, opt, method = study.inputs, study.options, study.method
    weights = None
    notes = []
    if method == "pce":
        x, weights = pce_design(inputs, opt.pce, study.n_samples, study.seed)
        if opt.n_validation:
            xv = sample(inputs, opt.n_validation, "mc", np.random.SeedSequence([study.seed, 2]))
            x = np.vstack([x, xv])
    else:
        x = sample(inputs, study.n_samples, method, study.seed)
    ev = evaluate_samples(
        study.evaluate, inputs.names, x, runner=runner, workers=workers, store=store, manifest=study.manifest(),
        resume=resume, overwrite=overwrite, prefix="uq", progress=progress)
    y, statuses = ev.values, ev.statuses
    ok = ok_mask(y, statuses)
    n_failed = int((~ok).sum())
    base = dict(quantity=study.quantity, method=method, n_samples=int(y.size), n_failed=n_failed,
                threshold=None if study.threshold is None else float(study.threshold), exceed_side=opt.exceed_side,
                names=tuple(inputs.names), samples=x, values=y, sample_status=tuple(statuses), inputs=inputs,
                seed=study.seed, options=opt, n_resumed=ev.n_resumed, runner=ev.runner, sample_info=ev.infos)
    nan_ci = Interval(math.nan, math.nan, opt.level, "none")

    def failed(note):
        keys = [format(float(p), "g") for p in opt.quantile_levels]
        return UQResult(**base, status=Status.FAILED, mean=math.nan, mean_ci=nan_ci, std=math.nan, std_ci=nan_ci,
                        quantiles={k: math.nan for k in keys}, quantiles_ci={k: nan_ci for k in keys},
                        p_exceed=None, p_exceed_ci=None, notes=tuple(notes) + (note,),
                        elapsed_s=time.perf_counter() - t0)

    if ok.sum() < 2:
        return failed(f"only {int(ok.sum())} of {y.size} samples succeeded")
    status = Status.SUCCESS if n_failed == 0 else Status.PARTIAL
    if method == "pce":
        try:
            stats = _pce_statistics(study, x, y, ok, weights, notes)
        except ParameterError as exc:
            if n_failed == 0:
                raise  # bad options (e.g. a degree with more terms than samples): the caller's to fix
            # the failures left too few samples for the expansion: a numerical outcome, not bad input
            return failed(f"the polynomial chaos could not be fitted on the {int(ok.sum())} successful samples: {exc}")
    else:
        stats = _sample_statistics(study, y[ok])
    return UQResult(**base, **stats, status=status, notes=tuple(notes), elapsed_s=time.perf_counter() - t0)


def _sample_statistics(study: UQStudy, y: np.ndarray) -> dict:
    opt = study.options
    m, mci = mean_ci(y, opt.level)
    s, sci = std_ci(y, opt.level, n_boot=opt.n_boot, seed=study.seed)
    q, qci = quantiles_ci(y, opt.quantile_levels, opt.level, n_boot=opt.n_boot, seed=study.seed)
    p = pci = None
    if study.threshold is not None:
        p, pci, _ = exceedance(y, study.threshold, side=opt.exceed_side, level=opt.level, method=opt.ci_method)
    return dict(mean=m, mean_ci=mci, std=s, std_ci=sci, quantiles=q, quantiles_ci=qci, p_exceed=p, p_exceed_ci=pci)


def _pce_statistics(study: UQStudy, x, y, ok, weights, notes: list) -> dict:
    inputs, opt = study.inputs, study.options
    n_val = opt.n_validation
    n_train = x.shape[0] - n_val
    xt, yt, okt = x[:n_train], y[:n_train], ok[:n_train]
    validation = None
    if n_val:
        okv = ok[n_train:]
        validation = (x[n_train:][okv], y[n_train:][okv])
    popt = opt.pce
    if popt.fit == "quadrature" and not okt.all():
        degree = popt.degree if popt.degree is not None else popt.max_degree
        popt = replace(popt, fit="regression", degree=None, max_degree=degree)
        notes.append(f"{int((~okt).sum())} quadrature nodes failed: the expansion was fitted by least squares on "
                     "the remaining nodes instead of by quadrature")
        weights = None
    pce = fit_pce(inputs, xt[okt], yt[okt], popt, weights=weights, validation=validation)
    level = opt.level
    xs = sample(inputs, opt.n_surrogate, "mc", np.random.SeedSequence([study.seed, 1]))
    phi_s = pce.design_matrix(xs)
    ys = phi_s @ pce.coefficients
    # intervals of the surrogate's own Monte Carlo error (widened below by the fit's)
    q, q_mc = quantiles_ci(ys, opt.quantile_levels, level, n_boot=min(opt.n_boot, 100), seed=study.seed)
    keys = list(q)
    p = p_mc = None
    if study.threshold is not None:
        p, p_mc, _ = exceedance(ys, study.threshold, side=opt.exceed_side, level=level, method=opt.ci_method)
    lo_q, hi_q = 0.5 - level / 2, 0.5 + level / 2
    if pce.fit == "regression":
        # bootstrap refits over the training samples: the spread of each statistic over the refits
        n_fit, n_terms = int(okt.sum()), int(pce.coefficients.size)
        if (1 - math.exp(-1)) * n_fit < n_terms:
            notes.append(f"the intervals of the mean and std may be too wide or too narrow: a bootstrap resample of "
                         f"{n_fit} samples holds about {int((1 - math.exp(-1)) * n_fit)} distinct ones, fewer than "
                         f"the {n_terms} terms (use more samples or a lower max_degree)")
        coefs = bootstrap_coefficients(pce, xt[okt], yt[okt], n_boot=min(opt.n_boot, 100), seed=study.seed)
        means = coefs[:, 0]
        stds = np.sqrt(np.sum(coefs[:, 1:] ** 2, axis=1))
        ysb = phi_s @ coefs.T  # (n_surrogate, B)
        qb = np.quantile(ysb, np.array(opt.quantile_levels) / 100.0, axis=0)  # (L, B)
        ci = lambda v: Interval(*map(float, np.quantile(v, [lo_q, hi_q])), level, "bootstrap-refit")  # noqa: E731

        def union(a: Interval, b: Interval) -> Interval:
            return Interval(min(a.low, b.low), max(a.high, b.high), level, f"{a.method}+{b.method}")

        mean_i, std_i = ci(means), ci(stds)
        q_i = {k: union(ci(qb[j]), q_mc[k]) for j, k in enumerate(keys)}
        p_i = None
        if p is not None:
            side = ysb < study.threshold if opt.exceed_side == "below" else ysb > study.threshold
            p_i = union(ci(side.mean(axis=0)), p_mc)
    else:
        nan = Interval(math.nan, math.nan, level, "none")
        mean_i, std_i = nan, nan
        q_i, p_i = q_mc, p_mc
        notes.append("quadrature PCE: no interval for the mean and std (the rule is deterministic; see pce.error); "
                     "the quantile and p_exceed intervals cover only the surrogate's Monte Carlo error")
    notes.append(f"quantiles and p_exceed from {opt.n_surrogate} Monte Carlo samples of the surrogate; their "
                 "intervals join the refit bootstrap and the surrogate sample's own interval")
    return dict(mean=pce.mean, mean_ci=mean_i, std=pce.std, std_ci=std_i, quantiles=q, quantiles_ci=q_i,
                p_exceed=p, p_exceed_ci=p_i, sensitivity=sobol_from_pce(pce), pce=pce)


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConvergenceStudy:
    """Errors of the mean and std estimates against a reference, per method and sample count.

    ``mean_rmse[method]`` / ``std_rmse[method]``: root-mean-square error over ``replicates``
    independent seeds at each n in ``ns``; ``mean_slope`` / ``std_slope``: least-squares slopes of
    log(rmse) vs log(n) (-0.5 is the Monte Carlo rate).
    """

    ns: tuple[int, ...]
    methods: tuple[str, ...]
    replicates: int
    reference_mean: float
    reference_std: float
    mean_rmse: dict[str, np.ndarray]
    std_rmse: dict[str, np.ndarray]
    mean_slope: dict[str, float]
    std_slope: dict[str, float]

    def to_dict(self) -> dict:
        return to_jsonable({k: getattr(self, k) for k in self.__dataclass_fields__})


def _vector_evaluate(function, inputs, x, vectorized):
    if vectorized:
        out, st = function({n: x[:, j] for j, n in enumerate(inputs.names)})
        y = np.asarray(out, dtype=float).ravel()
        st = np.broadcast_to(np.asarray(st, dtype=object), y.shape)
        return y, tuple(str(s) for s in st)
    outs = [function(v) for v in inputs.as_dicts(x)]
    return np.array([float(o[0]) for o in outs]), tuple(str(o[1]) for o in outs)


def convergence_study(
    function: Callable,
    spec,
    ns,
    *,
    methods=("mc", "lhs", "sobol", "pce"),
    replicates: int = 20,
    seed: int = 0,
    reference: tuple[float, float] | None = None,
    vectorized: bool = False,
    pce_options: PCEOptions = PCEOptions(),
) -> ConvergenceStudy:
    """Mean/std error against sample count for several methods (cheap functions only).

    Every (method, n, replicate) uses a fresh design (seed derived from ``seed``, the method
    index and the replicate); the function is called in this thread, without store. ``function``
    is ``evaluate(values) -> (value, status)`` or, with ``vectorized=True``, the same on a dict of
    arrays returning (array, status). ``reference`` = (mean, std); default: a 2**16-point scrambled
    Sobol' estimate. Failed samples are excluded as in :func:`run_uq`.
    """
    inputs = as_inputs(spec)
    methods = tuple(methods)
    for m in methods:
        if m not in UQ_METHODS:
            raise ParameterError(f"method {m!r} is unknown{closest(str(m), UQ_METHODS)}; allowed: {', '.join(UQ_METHODS)}")
    ns = tuple(int(n) for n in ns)
    if replicates < 2:
        raise ParameterError(f"replicates={replicates!r} must be >= 2")
    if reference is None:
        xr = sample(inputs, 2 ** 16, "sobol", np.random.SeedSequence([seed, 99]))
        yr, sr = _vector_evaluate(function, inputs, xr, vectorized)
        good = ok_mask(yr, sr)
        reference = (float(np.mean(yr[good])), float(np.std(yr[good], ddof=1)))
    mref, sref = map(float, reference)
    mean_rmse, std_rmse, mean_slope, std_slope = {}, {}, {}, {}
    for mi, m in enumerate(methods):
        em = np.zeros((len(ns), replicates))
        es = np.zeros_like(em)
        for a, n in enumerate(ns):
            for r in range(replicates):
                ss = np.random.SeedSequence([seed, mi, n, r])
                x = sample(inputs, n, pce_options.sampling if m == "pce" else m, ss)
                y, st = _vector_evaluate(function, inputs, x, vectorized)
                good = ok_mask(y, st)
                if m == "pce":
                    pce = fit_pce(inputs, x[good], y[good], pce_options)
                    mu, sd = pce.mean, pce.std
                else:
                    mu, sd = float(np.mean(y[good])), float(np.std(y[good], ddof=1))
                em[a, r], es[a, r] = mu - mref, sd - sref
        mean_rmse[m] = np.sqrt(np.mean(em ** 2, axis=1))
        std_rmse[m] = np.sqrt(np.mean(es ** 2, axis=1))
        mean_slope[m] = error_slope(ns, np.maximum(mean_rmse[m], 1e-300))
        std_slope[m] = error_slope(ns, np.maximum(std_rmse[m], 1e-300))
    return ConvergenceStudy(ns, methods, replicates, mref, sref, mean_rmse, std_rmse, mean_slope, std_slope)


__all__ = ["UQ_METHODS", "UQOptions", "UQResult", "UQStatus", "UQStudy", "run_uq", "ConvergenceStudy",
           "convergence_study", "as_inputs", "SUCCESS"]
