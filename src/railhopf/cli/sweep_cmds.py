"""Commands of the brute-force analyses: bifurcation, ramp, study, amplitude-map, and the
eigenvalue-only two-parameter map critical-speed-map.

Long runs show a progress bar on stderr (points done / total, elapsed, ETA); ``--json`` prints
only ``result.to_dict()`` on stdout. With ``--out DIR`` every finished point is appended to
``DIR/points.jsonl`` at once, so Ctrl-C, SIGTERM or kill -9 lose at most the points in flight,
and ``--resume`` continues without recomputing finished points.
"""

from __future__ import annotations

import contextlib
import dataclasses
import signal
import sys
from pathlib import Path
from typing import List, Optional

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table

from .. import sweep
from ..studies import maps, study
from ..units import from_ms, to_ms
from ._common import (
    ConfigOpt, JsonOpt, PresetOpt, SetOpt, UnitOpt, VariantOpt, console, err_console, fmt, handle_errors,
    kv_table, params_from_options, parse_speeds, parse_values, print_json,
)


def register(app: typer.Typer) -> None:
    app.command("bifurcation")(bifurcation_cmd)
    app.command("ramp")(ramp_cmd)
    app.command("study")(study_cmd)
    app.command("amplitude-map")(amplitude_map_cmd)
    app.command("critical-speed-map")(critical_speed_map_cmd)


# --- shared options --------------------------------------------------------------------------
DirectionOpt = typer.Option("both", "--direction", help="Sweep direction: up, down or both.")
SchedulerOpt = typer.Option(None, "--scheduler", help="Dask scheduler tcp://host:port, or 'threads' (default: local pool over all cores), 'processes' or 'serial'.")
WorkersOpt = typer.Option(None, "--workers", help="Local workers (default: all cores, at most one per chain).")
ResumeOpt = typer.Option(False, "--resume", help="Continue the run stored in --out without recomputing finished points.")
OverwriteOpt = typer.Option(False, "--overwrite", help="Discard the points stored in --out and start again.")
NoProgressOpt = typer.Option(False, "--no-progress", help="Do not show the progress bar.")
DisturbanceOpt = typer.Option(1e-3, "--disturbance", help="Initial lateral displacement y0 [m] of the up-sweep.")
MaxTimeOpt = typer.Option(None, "--max-time", help="Time cap per point [s] (default 60).")
WindowOpt = typer.Option(None, "--window", help="Amplitude window [s] (default 1).")
RtolOpt = typer.Option(None, "--rtol", help="Relative amplitude change between windows for convergence (default 1e-3).")
ThresholdOpt = typer.Option(None, "--threshold", help="Steady max|y| [m] above which the motion counts as hunting (default 1e-4).")


def _check_figure(path) -> None:
    """Fail before a long run, not after it, on a figure format we cannot write."""
    if path is not None and Path(path).suffix.lower() not in (".png", ".svg", ".pdf"):
        from ..errors import ConfigError

        raise ConfigError(f"figure file {str(path)!r}: unsupported extension {Path(path).suffix!r}; use .png, .svg or .pdf")


def _options(max_time, window, rtol, threshold) -> sweep.SweepOptions:
    changes = {k: v for k, v in (("max_time_s", max_time), ("window_s", window), ("rtol", rtol),
                                 ("hunting_threshold_m", threshold)) if v is not None}
    return dataclasses.replace(sweep.SweepOptions(), **changes)


@contextlib.contextmanager
def _progress(enabled: bool, what: str):
    """Rich progress bar on stderr; yields the progress(done, total) callback (or None)."""
    # SIGTERM -> KeyboardInterrupt: the runner then cancels queued points and shuts its pool down
    def on_term(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, on_term)
    try:
        if not enabled:
            yield None
            return
        bar = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TextColumn("points"),
                       TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), console=err_console,
                       transient=False)
        with bar:
            task = bar.add_task(what, total=None)

            def update(done, total):
                bar.update(task, completed=done, total=total)

            yield update
    finally:
        signal.signal(signal.SIGTERM, old)


def _show_progress(no_progress: bool) -> bool:
    return not no_progress and sys.stderr.isatty()


def _diagram_table(d) -> Table:
    s = d.summary()
    res = s["nonlinear_critical_resolution_kmh"]
    rows = [
        ("status", d.message),
        ("linear critical speed", fmt(s["linear_critical_speed_kmh"], ".2f", "km/h")),
        ("hunting onset (up-sweep)", fmt(s["hunting_onset_kmh"], ".2f", "km/h")),
        ("nonlinear critical speed (down-sweep)",
         fmt(s["nonlinear_critical_speed_kmh"], ".2f", "km/h") + (f"  (resolution {res:.3g} km/h)" if res else "")),
        ("loss of stability", {True: "subcritical (hysteresis)", False: "supercritical", None: "—"}[s["subcritical"]]),
        ("points", f"{s['n_points']} ({s['n_not_converged']} not converged)"),
        ("wall time", fmt(d.stats.get("wall_time_s"), ".2f", "s") + f" on {d.stats.get('workers', 1)} worker(s) ({d.stats.get('runner', '')})"),
    ]
    return kv_table("Bifurcation diagram (brute force)", rows)


# --- bifurcation ---------------------------------------------------------------------------------
@handle_errors
def bifurcation_cmd(
    speeds: str = typer.Option("100:260:2", "--speeds", help="start:stop:step or a,b,c (in --unit)."),
    unit: str = UnitOpt,
    direction: str = DirectionOpt,
    preset: Optional[str] = PresetOpt,
    config: Optional[Path] = ConfigOpt,
    set_: Optional[List[str]] = SetOpt,
    variant: Optional[str] = VariantOpt,
    disturbance: float = DisturbanceOpt,
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the Fig 5 analogue (.png/.svg/.pdf)."),
    csv: Optional[Path] = typer.Option(None, "--csv", help="Write one row per point as CSV."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder for the incremental point log (enables --resume)."),
    resume: bool = ResumeOpt,
    overwrite: bool = OverwriteOpt,
    scheduler: Optional[str] = SchedulerOpt,
    workers: Optional[int] = WorkersOpt,
    max_time: Optional[float] = MaxTimeOpt,
    window: Optional[float] = WindowOpt,
    rtol: Optional[float] = RtolOpt,
    threshold: Optional[float] = ThresholdOpt,
    no_progress: bool = NoProgressOpt,
    json_: bool = JsonOpt,
):
    """Bifurcation diagram by simulation (attractor following up and/or down in speed)."""
    _check_figure(plot)
    params = params_from_options(preset, config, set_, variant)
    v = parse_speeds(speeds, unit)
    opts = _options(max_time, window, rtol, threshold)
    store = None
    if out is not None:
        manifest = study.study_manifest("bifurcation", params, None, None, sweep.check_speeds(v), direction,
                                        disturbance, None, opts)
        store = study.open_store(out, manifest, resume=resume, overwrite=overwrite)
    try:
        with _progress(_show_progress(no_progress), "bifurcation") as cb:
            d = sweep.bifurcation_diagram(params, v, direction, disturbance=disturbance, options=opts,
                                          scheduler=scheduler, workers=workers, store=store, progress=cb)
    finally:
        if store is not None:
            store.close()
    if out is not None:
        from ..io import write_json

        d.to_csv(out / "points.csv")
        write_json(out / "summary.json", d)
    if csv:
        d.to_csv(csv)
    if plot:
        d.plot(plot)
    if json_:
        print_json(d)
        return
    console.print(_diagram_table(d))
    for what, path in (("CSV", csv), ("figure", plot), ("results", out)):
        if path:
            console.print(f"{what} written to {path}")


# --- ramp ----------------------------------------------------------------------------------------
@handle_errors
def ramp_cmd(
    speed_from: float = typer.Option(..., "--from", help="Start speed (in --unit), where the vehicle hunts."),
    speed_to: float = typer.Option(..., "--to", help="End speed (in --unit)."),
    rate: float = typer.Option(1.0, "--rate", help="Deceleration in --unit per second (e.g. km/h per s)."),
    unit: str = UnitOpt,
    threshold: float = typer.Option(1e-3, "--threshold", help="Peak y [m] below which hunting has died out."),
    preset: Optional[str] = PresetOpt,
    config: Optional[Path] = ConfigOpt,
    set_: Optional[List[str]] = SetOpt,
    variant: Optional[str] = VariantOpt,
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the envelope figure (.png/.svg/.pdf)."),
    json_: bool = JsonOpt,
):
    """Ramp method: one run with the speed decreasing linearly; where does hunting die out?"""
    _check_figure(plot)
    params = params_from_options(preset, config, set_, variant)
    r = sweep.ramp(params, to_ms(speed_from, unit), to_ms(speed_to, unit), to_ms(rate, unit), threshold_m=threshold)
    if plot:
        r.plot(plot)
    if json_:
        print_json(r)
        return
    console.print(kv_table("Ramp method", [
        ("status", r.message),
        ("ramp", f"{from_ms(r.speed_from_ms, unit):.4g} -> {from_ms(r.speed_to_ms, unit):.4g} {unit} at {rate:g} {unit}/s"),
        ("hunting amplitude at start", fmt(r.start_amplitude_m * 1e3, ".3f", "mm")),
        ("extinction speed", fmt(r.extinction_speed_kmh, ".3f", "km/h")),
    ]))
    if plot:
        console.print(f"figure written to {plot}")


# --- study / amplitude-map -----------------------------------------------------------------------
def _study_table(st) -> Table:
    t = Table(title=f"Study of {st.parameter}")
    for c in ("value", "linear Vc [km/h]", "onset (up) [km/h]", "nonlinear Vc (down) [km/h]", "± [km/h]",
              f"max|y| at {st.reference_speed_kmh:.4g} km/h [mm]", "subcritical", "status"):
        t.add_column(c, justify="right")
    for r in st.table():
        a = r["amplitude_at_reference_m"]
        t.add_row(f"{r['value']:.6g}", fmt(r["linear_critical_speed_kmh"], ".2f"), fmt(r["hunting_onset_kmh"], ".2f"),
                  fmt(r["nonlinear_critical_speed_kmh"], ".2f"), fmt(r["nonlinear_critical_resolution_kmh"], ".2g"),
                  fmt(a * 1e3 if a is not None else None, ".3f"), str(r["subcritical"]), r["status"])
    return t


def _run_study(kind, name, values, speeds, unit, direction, reference_speed, out, plot, resume, overwrite,
               scheduler, workers, max_time, window, rtol, threshold, disturbance, no_progress,
               preset, config, set_, variant):
    _check_figure(plot)
    params = params_from_options(preset, config, set_, variant)
    vals = parse_values(values)
    v = parse_speeds(speeds, unit)
    opts = _options(max_time, window, rtol, threshold)
    ref = to_ms(reference_speed, unit) if reference_speed is not None else None
    kw = dict(disturbance=disturbance, options=opts, scheduler=scheduler, workers=workers, out=out,
              resume=resume, overwrite=overwrite)
    with _progress(_show_progress(no_progress), f"{kind} {name}") as cb:
        if kind == "study":
            res = study.parameter_study(params, name, vals, v, direction=direction, reference_speed=ref,
                                        progress=cb, **kw)
        else:
            res = maps.amplitude_map(params, name, vals, v, direction=direction, progress=cb, **kw)
    if plot is None:
        plot = out / ("study.png" if kind == "study" else "amplitude_map.png")
    res.plot(plot)
    if kind != "study":
        from ..io import write_json

        res.to_csv(out / "amplitude_map.csv")
        write_json(out / "amplitude_map.json", res)
    return res, plot


@handle_errors
def study_cmd(
    name: str = typer.Argument(..., help="Parameter to vary, e.g. Kx, Kr, delta, Cy, Ky, conicity."),
    values: str = typer.Option(..., "--values", help="a,b,c or start:stop:count (SI units of the parameter)."),
    speeds: str = typer.Option("100:260:2", "--speeds", help="start:stop:step or a,b,c (in --unit)."),
    unit: str = UnitOpt,
    direction: str = DirectionOpt,
    reference_speed: Optional[float] = typer.Option(None, "--reference-speed", help="Speed of the amplitude column (in --unit; default 200 km/h)."),
    out: Path = typer.Option(..., "--out", help="Output folder (points.jsonl, points.csv, table.csv, summary.json, study.png)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Figure file (default OUT/study.png; .png/.svg/.pdf)."),
    resume: bool = ResumeOpt,
    overwrite: bool = OverwriteOpt,
    scheduler: Optional[str] = SchedulerOpt,
    workers: Optional[int] = WorkersOpt,
    max_time: Optional[float] = MaxTimeOpt,
    window: Optional[float] = WindowOpt,
    rtol: Optional[float] = RtolOpt,
    threshold: Optional[float] = ThresholdOpt,
    disturbance: float = DisturbanceOpt,
    no_progress: bool = NoProgressOpt,
    preset: Optional[str] = PresetOpt,
    config: Optional[Path] = ConfigOpt,
    set_: Optional[List[str]] = SetOpt,
    variant: Optional[str] = VariantOpt,
    json_: bool = JsonOpt,
):
    """Parameter study: one bifurcation diagram per value, in one figure, plus a table."""
    res, plot = _run_study("study", name, values, speeds, unit, direction, reference_speed, out, plot, resume,
                           overwrite, scheduler, workers, max_time, window, rtol, threshold, disturbance,
                           no_progress, preset, config, set_, variant)
    if json_:
        print_json(res)
        return
    console.print(_study_table(res))
    console.print(f"results written to {out} (points.csv, table.csv, summary.json); figure {plot}")


@handle_errors
def amplitude_map_cmd(
    name: str = typer.Argument(..., help="Parameter of the map's vertical axis, e.g. Kx."),
    values: str = typer.Option(..., "--values", help="a,b,c or start:stop:count (SI units of the parameter)."),
    speeds: str = typer.Option("100:260:4", "--speeds", help="start:stop:step or a,b,c (in --unit)."),
    unit: str = UnitOpt,
    direction: str = typer.Option("down", "--direction", help="Sweep shown: down (hunting branch, default), up or both."),
    out: Path = typer.Option(..., "--out", help="Output folder (points.jsonl, amplitude_map.csv/.json, amplitude_map.png)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Figure file (default OUT/amplitude_map.png)."),
    resume: bool = ResumeOpt,
    overwrite: bool = OverwriteOpt,
    scheduler: Optional[str] = SchedulerOpt,
    workers: Optional[int] = WorkersOpt,
    max_time: Optional[float] = MaxTimeOpt,
    window: Optional[float] = WindowOpt,
    rtol: Optional[float] = RtolOpt,
    threshold: Optional[float] = ThresholdOpt,
    disturbance: float = DisturbanceOpt,
    no_progress: bool = NoProgressOpt,
    preset: Optional[str] = PresetOpt,
    config: Optional[Path] = ConfigOpt,
    set_: Optional[List[str]] = SetOpt,
    variant: Optional[str] = VariantOpt,
    json_: bool = JsonOpt,
):
    """Hunting amplitude over (speed, parameter) from brute force, with the linear Vc curve."""
    res, plot = _run_study("map", name, values, speeds, unit, direction, None, out, plot, resume, overwrite,
                           scheduler, workers, max_time, window, rtol, threshold, disturbance, no_progress,
                           preset, config, set_, variant)
    if json_:
        print_json(res)
        return
    t = Table(title=f"Amplitude map over {res.parameter}")
    for c in ("value", "linear Vc [km/h]", "nonlinear Vc [km/h]", "max max|y| [mm]"):
        t.add_column(c, justify="right")
    import numpy as np

    for i, v in enumerate(res.values):
        row = res.amplitude_m[i]
        t.add_row(f"{v:.6g}", fmt(res.linear_critical_speed_ms[i] * 3.6, ".2f"),
                  fmt(res.nonlinear_critical_speed_ms[i] * 3.6, ".2f"),
                  fmt(float(np.nanmax(row)) * 1e3 if np.isfinite(row).any() else None, ".3f"))
    console.print(t)
    console.print(f"results written to {out}; figure {plot}")


@handle_errors
def critical_speed_map_cmd(
    name1: str = typer.Argument(..., help="First parameter (horizontal axis), e.g. Kx."),
    name2: str = typer.Argument(..., help="Second parameter (vertical axis), e.g. Ky."),
    values1: str = typer.Option(..., "--values1", help="Values of the first parameter: a,b,c or start:stop:count (SI)."),
    values2: str = typer.Option(..., "--values2", help="Values of the second parameter: a,b,c or start:stop:count (SI)."),
    preset: Optional[str] = PresetOpt,
    config: Optional[Path] = ConfigOpt,
    set_: Optional[List[str]] = SetOpt,
    variant: Optional[str] = VariantOpt,
    plot: Optional[Path] = typer.Option(None, "--plot", help="Contour plot (.png/.svg/.pdf)."),
    csv: Optional[Path] = typer.Option(None, "--csv", help="One row per grid point as CSV."),
    json_: bool = JsonOpt,
):
    """Linear critical speed over a grid of two parameters (eigenvalues only; contour plot)."""
    _check_figure(plot)
    params = params_from_options(preset, config, set_, variant)
    res = maps.critical_speed_map(params, name1, parse_values(values1, "--values1"), name2,
                                  parse_values(values2, "--values2"))
    if csv:
        from ..io import write_csv

        write_csv(csv, res.rows())
    if plot:
        res.plot(plot)
    if json_:
        print_json(res)
        return
    import numpy as np

    vc = res.critical_speed_kmh
    console.print(kv_table(f"Linear critical speed over {name1} x {name2}", [
        ("grid", f"{res.values1.size} x {res.values2.size}"),
        ("critical speed range", f"{np.nanmin(vc):.2f} .. {np.nanmax(vc):.2f} km/h" if np.isfinite(vc).any() else "—"),
        ("points without a crossing in range", str(int((~np.isfinite(vc)).sum()))),
    ]))
    for what, path in (("CSV", csv), ("figure", plot)):
        if path:
            console.print(f"{what} written to {path}")
