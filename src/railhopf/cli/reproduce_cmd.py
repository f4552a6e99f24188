"""``railhopf reproduce``: the whole survey in one command (cached stages, report.html, summary.json)."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from ..report import ReproduceOptions, reproduce
from ..report.reproduce import Progress as _Progress, select_stages
from ._common import (
    ConfigOpt, JsonOpt, PresetOpt, SetOpt, VariantOpt, console, err_console, fmt, handle_errors, kv_table,
    params_from_options, print_json,
)

VERDICT_STYLE = {"supported": "green", "not supported": "red", "partly supported": "yellow", "not checked": "dim"}
STATUS_STYLE = {"computed": "green", "cached": "cyan", "not available": "yellow", "failed": "red"}


def register(app: typer.Typer) -> None:
    app.command("reproduce")(reproduce_cmd)


class RichProgress(_Progress):
    """An overall bar (stages, weighted by expected run time) and a bar for the current stage."""

    def __init__(self, stages, enabled: bool):
        self.weights = {s.name: s.weight for s in stages}
        self.total = sum(self.weights.values()) or 1.0
        self.done = 0.0
        self.bar = Progress(TextColumn("{task.description:<52}"), BarColumn(), TextColumn("{task.percentage:>5.1f} %"),
                            TimeElapsedColumn(), console=err_console, disable=not enabled, transient=False)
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
        if outcome.status not in ("computed", "cached"):
            self.bar.console.print(f"  [yellow]{outcome.name}: {outcome.status}[/yellow] — {outcome.reason}",
                                   markup=True, highlight=False)


@handle_errors
def reproduce_cmd(
    preset: Optional[str] = PresetOpt,
    config: Optional[Path] = ConfigOpt,
    set_: Optional[List[str]] = SetOpt,
    variant: Optional[str] = VariantOpt,
    out: Path = typer.Option(Path("results"), "--out", "-o", help="Output folder (figures/, data/, summary.json, "
                                                                  "report.html, .cache/)."),
    quick: bool = typer.Option(False, "--quick", help="Coarse grids (few speeds, two values per study): a smoke run."),
    no_cache: bool = typer.Option(False, "--no-cache", help="Recompute every stage even if its inputs are unchanged."),
    only: Optional[List[str]] = typer.Option(None, "--only", help="Run only this stage (and what it needs); repeatable."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Where simulation chains run: 'serial' or a "
                                            "Dask address tcp://host:port (default: one local process pool)."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Size of the local process pool (default: cores)."),
    json_: bool = JsonOpt,
):
    """Reproduce the survey: critical speeds, diagrams, studies, continuation, claims table and report.html."""
    from ..report.stages import STAGES

    params = params_from_options(preset, config, set_, variant)
    opts = ReproduceOptions(quick=quick, use_cache=not no_cache, only=tuple(only or ()), scheduler=scheduler,
                            workers=workers)
    enabled = (not json_) and err_console.is_terminal
    stages = select_stages(STAGES, opts.only)
    with RichProgress(stages, enabled) as prog:
        res = reproduce(params, out, options=opts, progress=prog)
    if json_:
        print_json(res.summary)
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
    t = Table(title="Claims of the survey", show_lines=True)
    t.add_column("claim", ratio=3)
    t.add_column("verdict", no_wrap=True)
    t.add_column("evidence", ratio=5)
    for c in res.claims:
        st = VERDICT_STYLE.get(c.verdict, "")
        t.add_row(c.claim, f"[{st}]{c.verdict}[/{st}]" if st else c.verdict, c.evidence)
    console.print(t)
    st_t = Table(title="Stages")
    for col in ("stage", "status", "time [s]", "detail"):
        st_t.add_column(col)
    for o in res.outcomes:
        sty = STATUS_STYLE.get(o.status, "")
        st_t.add_row(o.name, f"[{sty}]{o.status}[/{sty}]", f"{o.seconds:.1f}", o.reason)
    console.print(st_t)
    console.print(f"report: {res.files['report']}\nsummary: {res.files['summary']}")
