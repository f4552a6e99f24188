"""``railhopf reproduce``: the whole survey in one command (cached stages, report.html, summary.json).

The terminal gets the headline only — the key numbers, one line per claim (its verdict and its
one number; a claim of two statements gets one verdict each) and a final summary; the evidence
stays in report.html. When stderr is not a terminal (a CI log, a pipe) the progress bar is
replaced by one line per stage. Exit code 3 when a stage that was asked for failed or was not
available (the report is still written and says why).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import List, Optional

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.text import Text

from ..report import ReproduceOptions, reproduce
from ..report.engine import StageState
from ..report.reproduce import Progress as _Progress
from ..report.reproduce import select_stages
from . import _guard
from ._common import (
    JsonOpt,
    ParamsSpec,
    console,
    err_console,
    fmt,
    handle_errors,
    kv_table,
    print_json,
    warn,
    with_option_groups,
)

VERDICT_STYLE = {"supported": "green", "contradicted": "red", "not checked": "dim"}
STATUS_STYLE = {StageState.COMPUTED: "green", StageState.CACHED: "cyan", StageState.NOT_AVAILABLE: "yellow",
                StageState.FAILED: "red"}
#: files whose presence marks a folder as an earlier reproduce output (reused through the cache)
OWNED = ("summary.json", "report.html", ".cache")


def register(app: typer.Typer) -> None:
    app.command("reproduce")(reproduce_cmd)


class RichProgress(_Progress):
    """An overall bar (stages, weighted by expected run time) and a bar for the current stage."""

    def __init__(self, stages, enabled: bool):
        self.weights = {s.name: s.weight for s in stages}
        self.total = sum(self.weights.values()) or 1.0
        self.done = 0.0
        self.bar = Progress(TextColumn("{task.description:<52}", markup=False), BarColumn(),
                            TextColumn("{task.percentage:>5.1f} %"), TimeElapsedColumn(), console=err_console,
                            disable=not enabled, transient=False)
        self.overall = self.bar.add_task("overall", total=self.total)
        self.current = self.bar.add_task("", total=1.0)
        self.stage = None

    def __enter__(self):
        self.bar.__enter__()
        return self

    def __exit__(self, *exc):
        return self.bar.__exit__(*exc)

    def start_stage(self, index, count, stage):
        self.stage = stage
        self.bar.update(self.current, description=f"[{index + 1}/{count}] {stage.title[:44]}", completed=0.0, total=1.0)
        self.bar.update(self.overall, description=f"overall ({index}/{count} stages done)")

    def update(self, done, total):
        frac = min(max(float(done) / float(total), 0.0), 1.0) if total else 0.0
        self.bar.update(self.current, completed=frac)
        w = self.weights.get(self.stage.name, 1.0) if self.stage else 0.0
        self.bar.update(self.overall, completed=self.done + w * frac)

    def end_stage(self, outcome):
        self.done += self.weights.get(outcome.name, 1.0)
        self.bar.update(self.current, completed=1.0)
        self.bar.update(self.overall, completed=self.done)
        if outcome.status not in (StageState.COMPUTED, StageState.CACHED):
            self.bar.console.print(Text.assemble("  ", (f"{outcome.name}: {outcome.status}", "yellow"),
                                                 f" — {outcome.reason}"))


class LineProgress(_Progress):
    """One line per stage on stderr, for logs and pipes (no bar, no control characters)."""

    def __init__(self):
        self.t0 = time.perf_counter()
        self.count = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def start_stage(self, index, count, stage):
        self.count = count
        self.index = index
        err_console.print(f"[{index + 1}/{count}] {stage.title} ...", soft_wrap=True)

    def end_stage(self, outcome):
        err_console.print(f"[{self.index + 1}/{self.count}] {outcome.name}: {outcome.status} ({outcome.reason}); "
                          f"{time.perf_counter() - self.t0:.0f} s elapsed", soft_wrap=True)


def _claim_lines(claims):
    """One entry per claim: verdict, the statement, the one number; a claim of two statements gets
    one entry (and one verdict) per statement. A grid, so that long lines wrap under the text
    (80 columns) instead of running off the terminal."""
    from rich.table import Table

    grid = Table.grid(padding=(0, 1))
    grid.add_column(no_wrap=True)
    grid.add_column(overflow="fold")
    for c in claims:
        if len(c.part_verdicts) <= 1:
            items = [(c.verdict, c.id, c.claim, next(iter(c.headlines.values()), ""))]
        else:
            items = [(v, f"{c.id}.{k}", c.statements.get(k, k), c.headlines.get(k, ""))
                     for k, v in c.part_verdicts.items()]
        for verdict, cid, statement, head in items:
            grid.add_row(Text(verdict, style=VERDICT_STYLE.get(verdict, "")),
                         Text.assemble((cid, "bold"), ": ", statement.rstrip("."), (f" — {head}" if head else "")))
    return grid


@handle_errors
@with_option_groups
def reproduce_cmd(
    params_spec: ParamsSpec = ParamsSpec(),
    out: Path = typer.Option(Path("results"), "--out", "-o", help="Output folder (figures/, data/, summary.json, "
                                                                  "report.html, .cache/)."),
    quick: bool = typer.Option(False, "--quick", help="Coarse grids (few speeds, two values per study): a smoke run."),
    no_cache: bool = typer.Option(False, "--no-cache", help="Recompute every stage even if its inputs are unchanged."),
    only: Optional[List[str]] = typer.Option(None, "--only", help="Run only this stage (and what it needs); repeatable."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Where simulation chains run: 'serial' or a "
                                            "Dask address tcp://host:port (default: one local process pool)."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Size of the local process pool (default: cores)."),
    force: bool = typer.Option(False, "--force", help="Write into an --out folder that holds other files."),
    json_: bool = JsonOpt,
):
    """Reproduce the survey: critical speeds, diagrams, studies, continuation, claims table and report.html.

    Exit code 3 when a stage failed or was not available (the report says why)."""
    from ..report.stages import STAGES

    stages = select_stages(STAGES, tuple(only or ()))
    _guard.check_scheduler(scheduler, workers)
    _guard.check_output_dir(out, "--out", force=force, owned=OWNED)
    params = params_spec.resolve()
    opts = ReproduceOptions(quick=quick, use_cache=not no_cache, only=tuple(only or ()), scheduler=scheduler,
                            workers=workers)
    bar = (not json_) and err_console.is_terminal
    prog = RichProgress(stages, True) if bar else LineProgress()
    with _guard.clean_on_failure(out):
        with prog:
            res = reproduce(params, out, options=opts, progress=prog)
    bad = [o for o in res.outcomes if not o.ok]
    for o in bad:
        warn(f"stage {o.name}: {o.status} — {o.reason}")
    if json_:
        print_json(res.summary)
        if bad:
            raise typer.Exit(code=_guard.EXIT_FAILED)
        return
    s = res.summary
    rows = [
        ("parameters", f"{params.source or 'custom'} ({params.variant})"),
        ("linear critical speed", fmt(s.get("linear_critical_speed_kmh"), ".2f", "km/h")),
        ("hunting frequency", fmt(s.get("hunting_frequency_hz"), ".3f", "Hz")),
        ("without gyroscopic term", fmt(s.get("linear_critical_speed_yang_ahmadian_kmh"), ".2f", "km/h")),
        ("gyroscopic shift", fmt(s.get("gyroscopic_shift_kmh"), "+.2f", "km/h")),
        ("Hopf type", s.get("hopf_type") or "—"),
        ("nonlinear critical speed (continuation)", fmt(s.get("nonlinear_critical_speed_kmh"), ".2f", "km/h")),
        ("nonlinear critical speed (brute force)", fmt(s.get("nonlinear_critical_speed_bruteforce_kmh"), ".2f", "km/h")),
        ("nonlinear critical speed (averaging)", fmt(s.get("nonlinear_critical_speed_averaging_kmh"), ".2f", "km/h")),
        ("grazing speed", fmt(s.get("grazing_speed_kmh"), ".2f", "km/h")),
    ]
    for key, src in (("amplitude_m_at_kmh", "brute force"), ("continuation_amplitude_m_at_kmh", "continuation"),
                     ("averaging_amplitude_m_at_kmh", "averaging")):
        for v, a in (s.get(key) or {}).items():
            rows.append((f"amplitude at {v} km/h ({src})", fmt(a * 1e3 if a is not None else None, ".3f", "mm")))
    rows.append(("run time", f"{s['run_time_s']:.1f} s (computing all stages: {s['compute_time_s']:.1f} s)"))
    console.print(kv_table("Key numbers", rows))
    console.print(Text("Claims of the survey (evidence in report.html)", style="bold"))
    console.print(_claim_lines(res.claims))
    counts = {}
    for c in res.claims:
        for v in (c.part_verdicts.values() if c.part_verdicts else [c.verdict]):
            counts[v] = counts.get(v, 0) + 1
    n_ok = sum(o.ok for o in res.outcomes)
    console.print(f"summary: {len(res.claims)} claims ({sum(counts.values())} statements: "
                  + ", ".join(f"{n} {v}" for v, n in counts.items()) + f"); {n_ok} of {len(res.outcomes)} stages "
                  "computed or cached" + (f", {len(bad)} failed or not available (exit code 3)" if bad else ""),
                  soft_wrap=True)
    console.print(f"report: {res.files['report']}\nsummary: {res.files['summary']}")
    if bad:
        raise typer.Exit(code=_guard.EXIT_FAILED)


__all__ = [
    "VERDICT_STYLE", "STATUS_STYLE", "OWNED", "register", "RichProgress", "LineProgress", "reproduce_cmd",
]
