"""The reproduction of the 2012 survey: every stage of ``stages.STAGES`` run on the stage engine
(``engine``: cached on disk under a key of exactly its inputs), the survey's claims checked, and
figures, CSV data, ``summary.json`` and ``report.html`` written.
"""

from __future__ import annotations

import importlib
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ParameterError
from ..io import atomic_write_bytes, write_json
from ..models.wheelset import WheelsetParams
from ..results import to_jsonable
from .engine import Progress, StageOutcome, run_stage


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ReproduceOptions:
    """How to run the reproduction.

    ``quick`` selects coarse grids (few speeds, two values per study, small maps) meant for a
    test that runs end to end in well under a minute; ``use_cache=False`` recomputes every stage;
    ``only`` restricts the run to the named stages (their upstream stages are added).
    ``scheduler`` / ``workers`` choose where the simulation chains run (as in
    :func:`railhopf.sweep.bifurcation_diagram`): None = one local process pool shared by all
    stages (``quick``: in-process, the pool's start-up would dominate), 'serial', or a Dask
    address. They change how, never what: they are not part of any cache key.
    """

    quick: bool = False
    use_cache: bool = True
    only: tuple[str, ...] = ()
    scheduler: object = None
    workers: int | None = None


@dataclass(frozen=True)
class ReproduceResult:
    """Everything one ``reproduce`` run produced; ``to_dict()`` is the content of summary.json.

    ``claims`` are the survey's statements checked; ``checks`` the report's own cross-checks
    (the fold of cycles against the brute-force down-sweeps), in the same form."""

    params: WheelsetParams
    outcomes: tuple[StageOutcome, ...]
    claims: tuple
    key_numbers: dict
    summary: dict
    out: Path
    run_time_s: float = 0.0
    files: dict = field(default_factory=dict)
    checks: tuple = ()  # the report's own cross-checks (claims.check_consistency), not the survey's claims

    def outcome(self, name: str) -> StageOutcome | None:
        return next((o for o in self.outcomes if o.name == name), None)

    def to_dict(self) -> dict:
        return self.summary


def software_versions() -> dict:
    from .._version import __version__

    vers = {"python": platform.python_version(), "railhopf": __version__}
    for mod in ("numpy", "scipy", "numba", "matplotlib"):
        try:
            vers[mod] = importlib.import_module(mod).__version__
        except ImportError:  # pragma: no cover
            vers[mod] = "not installed"
    vers["platform"] = platform.platform()
    return vers


def select_stages(stages, only):
    """The stages named in ``only`` plus every stage they depend on (all stages if ``only`` is empty)."""
    if not only:
        return list(stages)
    names = {s.name for s in stages}
    for n in only:
        if n not in names:
            from ..errors import closest

            raise ParameterError(f"only={n!r} is not a stage{closest(n, names)}; stages: {', '.join(sorted(names))}")
    by = {s.name: s for s in stages}
    keep: set[str] = set()

    def add(n):
        if n not in keep:
            keep.add(n)
            for d in by[n].depends:
                add(d)

    for n in only:
        add(n)
    return [s for s in stages if s.name in keep]


def reproduce(params: WheelsetParams, out, *, options: ReproduceOptions = ReproduceOptions(),
              progress: Progress | None = None) -> ReproduceResult:
    """Run every stage of the survey's reproduction and write figures, CSV, summary.json, report.html.

    Parameters
    ----------
    params : the resolved wheelset parameters (SI), e.g. ``load_preset("survey2012")``.
    out : output folder (created); figures go to ``out/figures``, data to ``out/data``, the
        stage cache to ``out/.cache``.
    options : :class:`ReproduceOptions` (``quick`` grids, cache use, stage selection).
    progress : a :class:`Progress` sink (the CLI's shows a stage bar and an overall bar).

    Returns a :class:`ReproduceResult`; ``to_dict()`` equals the written summary.json (with
    ``claim_counts``, the verdict tally of the claims and of their statements, and ``checks``). A stage
    that is not available or fails is reported in it with the reason; it does not raise.
    """
    from . import claims as claims_mod
    from . import html as html_mod
    from .stages import STAGES, grids

    if not isinstance(params, WheelsetParams):
        model = getattr(getattr(params, "model", None), "name", None)
        raise ParameterError("reproduce recomputes the 2012 survey, on the survey-wheelset model only"
                             + (f" (these parameters are of model {model!r})" if model else
                                f" (got {type(params).__name__}; load them with railhopf.load_preset('survey2012'))"))
    # checked here, before the folder is made, even when --quick runs serially and never uses them
    if options.workers is not None and (not isinstance(options.workers, int) or options.workers < 1):
        raise ParameterError(f"workers={options.workers!r} must be an integer >= 1")
    if isinstance(options.scheduler, str) and options.scheduler not in ("", "threads", "processes", "serial") \
            and ":" not in options.scheduler:
        raise ParameterError(f"scheduler={options.scheduler!r}: use 'serial', 'threads', 'processes' or a Dask "
                             "address tcp://host:port")
    select_stages(STAGES, options.only)  # a misspelt stage is refused before anything is written
    progress = progress or Progress()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    g = grids(options.quick)
    stages = select_stages(STAGES, options.only)
    outcomes: dict[str, StageOutcome] = {}
    keys: dict[str, str] = {}
    shared = {}

    def runner():
        if "runner" not in shared:
            from ..execution.runners import make_runner

            sched = options.scheduler if options.scheduler is not None else ("serial" if options.quick else None)
            shared["runner"] = make_runner(sched, options.workers, n_tasks=None)
        return shared["runner"]

    try:
        for i, st in enumerate(stages):
            progress.start_stage(i, len(stages), st)
            oc = run_stage(st, params, g.get(st.name, {}), outcomes, keys, out, progress, options.use_cache, runner)
            outcomes[st.name] = oc
            # an unusable stage contributes no key: dependants see "absent", not a stale hash
            keys[st.name] = oc.key if oc.ok else None
            progress.end_stage(oc)
    finally:
        if "runner" in shared and hasattr(shared["runner"], "close"):
            shared["runner"].close()
    claim_list = claims_mod.check_claims(params, outcomes)
    checks = claims_mod.check_consistency(params, outcomes)
    key_numbers = claims_mod.key_numbers(params, outcomes)
    run_time = time.perf_counter() - t0
    summary = build_summary(params, list(outcomes.values()), claim_list, key_numbers, run_time, options, checks)
    write_json(out / "summary.json", summary)
    html = html_mod.render_report(params, list(outcomes.values()), claim_list, summary, out, checks)
    atomic_write_bytes(out / "report.html", html.encode("utf-8"))
    return ReproduceResult(params, tuple(outcomes.values()), tuple(claim_list), key_numbers, summary, out, run_time,
                           {"summary": str(out / "summary.json"), "report": str(out / "report.html")}, tuple(checks))


def build_summary(params, outcomes, claim_list, key_numbers, run_time, options, checks=()) -> dict:
    summary = {
        "preset": params.source,
        "variant": params.variant,
        "quick": options.quick,
    }
    from .claims import claim_counts
    from .html import numbered_figures

    summary.update(key_numbers)
    summary["claims"] = [c.to_dict() for c in claim_list]
    summary["claim_counts"] = claim_counts(claim_list)
    summary["checks"] = [c.to_dict() for c in checks]
    summary["stages"] = [o.to_dict() for o in outcomes]
    # "number" is the figure's number in report.html (the survey's own figure numbers are in the captions)
    summary["figures"] = [
        {"number": k, "path": f["path"], "caption": f["caption"], "data": f.get("data"), "stage": o.name}
        for k, o, f in numbered_figures(outcomes)
    ]
    summary["params"] = params.table()
    summary["versions"] = software_versions()
    summary["run_time_s"] = run_time
    summary["compute_time_s"] = sum(o.compute_seconds for o in outcomes)
    return to_jsonable(summary)


__all__ = [
    "ReproduceOptions", "ReproduceResult", "software_versions", "select_stages", "reproduce", "build_summary",
]
