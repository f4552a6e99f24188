"""Commands of the brute-force analyses: bifurcation, ramp, study, amplitude-map, and the
eigenvalue-only two-parameter map critical-speed-map.

Long runs show a progress bar on stderr (points done / total, elapsed, ETA); ``--json`` prints
only ``result.to_dict()`` on stdout. With ``--out DIR`` every finished point is appended to
``DIR/points.jsonl`` at once, so Ctrl-C, SIGTERM or kill -9 lose at most the points in flight,
and ``--resume`` continues without recomputing finished points.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from collections import Counter
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from .. import sweep
from ..execution.store import MANIFEST_FILE
from ..studies import maps, study
from ..units import from_ms, normalise_unit, to_ms
from . import _guard
from ._common import (
    RANGE_HELP,
    ForceOpt,
    JsonOpt,
    NoProgressOpt,
    ParamsSpec,
    UnitOpt,
    console,
    fmt,
    handle_errors,
    kv_table,
    option,
    overwrite_option,
    parse_speeds,
    parse_values,
    print_json,
    progress_bar,
    resume_option,
    scheduler_option,
    warn,
    with_option_groups,
    workers_option,
    written,
)


def register(app: typer.Typer) -> None:
    app.command("bifurcation")(bifurcation_cmd)
    app.command("ramp")(ramp_cmd)
    app.command("study")(study_cmd)
    app.command("amplitude-map")(amplitude_map_cmd)
    app.command("critical-speed-map")(critical_speed_map_cmd)


# --- shared options --------------------------------------------------------------------------
DirectionOpt = typer.Option("both", "--direction", help="Sweep direction: up, down or both.")
SchedulerOpt = scheduler_option("Dask scheduler tcp://host:port, or 'threads' (default: local pool over all cores), "
                                "'processes' or 'serial'.")
WorkersOpt = workers_option("Local workers (default: all cores, at most one per chain).")
ResumeOpt = resume_option("Continue the run stored in --out without recomputing finished points.")
OverwriteOpt = overwrite_option("Discard the points stored in --out and start again.")
DisturbanceOpt = typer.Option(1e-3, "--disturbance", help="Initial lateral displacement y0 [m] of the up-sweep.")
SweepMaxPointsOpt = typer.Option(None, "--max-points", help=f"Raise the limit on simulated points (values x speeds x directions; default {_guard.MAX_SWEEP_POINTS}).")
MaxTimeOpt = typer.Option(None, "--max-time", help="Simulated-time cap per point [s] (default 60, at most 3600).")
WindowOpt = typer.Option(None, "--window", help="Amplitude window [s] (default 1).")
RtolOpt = typer.Option(None, "--rtol", help="Relative amplitude change between windows for convergence (default 1e-3).")
ThresholdOpt = typer.Option(None, "--threshold", help="Steady max|y| [m] above which the motion counts as hunting (default 1e-4).")
ValuesOpt = typer.Option(..., "--values", help=f"Values of the parameter, SI units (Kx in N/m, delta in m): {RANGE_HELP}.")
LyapunovOpt = typer.Option(None, "--lyapunov-time", help="Averaging time [s] of the largest Lyapunov exponent at each hunting point whose Poincaré points do not repeat: it is then 'chaotic' (exponent above its spread) or 'quasi-periodic' (default 0: not computed, 'non-periodic').")


def _check_sweep_inputs(n_speeds: int, direction: str, n_values: int, max_points, max_time, disturbance) -> None:
    """Bound the work of a brute-force run before anything starts."""
    from ..errors import ParameterError

    _guard.check_limit_option(max_points, "--max-points")
    if direction not in ("up", "down", "both"):
        raise ParameterError(f"--direction={direction!r}; allowed: up, down or both")
    n = n_speeds * n_values * (2 if direction == "both" else 1)
    _guard.check_count(float(n), max_points or _guard.MAX_SWEEP_POINTS,
                       f"the number of simulated points ({n_values} value(s) x {n_speeds} speeds x "
                       f"{2 if direction == 'both' else 1} direction(s))")
    if max_time is not None:
        _guard.check_duration(max_time, None, "--max-time")
    if disturbance is not None and not math.isfinite(disturbance):
        raise ParameterError(f"--disturbance={disturbance} m must be a finite number")
    if disturbance is not None and abs(disturbance) > 0.1:
        warn(f"--disturbance {disturbance:g} m is more than 0.1 m: lengths are in metres — did you mean "
             f"{disturbance:g} mm = {disturbance * 1e-3:g} m?")


def _warn_diagram(d) -> bool:
    """Terminal warnings for the caveats of a diagram; True if a point failed (exit code 3)."""
    s = d.summary()
    if s["n_not_converged"]:
        warn(f"{s['n_not_converged']} of {s['n_points']} points did not converge within --max-time "
             "(grey squares in the figure; not used in the summary)")
    failed = not d.status.ok and d.status.code != "not_converged"
    if failed:
        warn(f"the diagram has failed points: {d.message} (exit code 3)")
    return failed


def _options(max_time, window, rtol, threshold, lyapunov_time=None) -> sweep.SweepOptions:
    changes = {k: v for k, v in (("max_time_s", max_time), ("window_s", window), ("rtol", rtol),
                                 ("hunting_threshold_m", threshold), ("lyapunov_time_s", lyapunov_time))
               if v is not None}
    return dataclasses.replace(sweep.SweepOptions(), **changes)


def _show_progress(no_progress: bool) -> bool:
    return not no_progress and sys.stderr.isatty()


def _motion_counts(d) -> Counter:
    """Points per kind of motion (equilibrium, periodic, period-k, quasi-periodic, chaotic, ...)."""
    return Counter(p.motion for p in d.points)


def _speed_text(v_ms: float, unit: str, spec: str = ".2f") -> str:
    """A speed [m/s] as the user asked for it (--unit)."""
    u = normalise_unit(unit)
    return fmt(from_ms(v_ms, u) if v_ms is not None else None, spec, "km/h" if u == "kmh" else "m/s")


def _diagram_table(d, unit: str = "kmh") -> Table:
    s = d.summary()
    res = s["nonlinear_critical_resolution_kmh"]
    res_text = f"  (resolution {_speed_text(res / 3.6, unit, '.3g')})" if res else ""
    rows = [
        ("status", d.message),
        ("linear critical speed", _speed_text(d.linear_critical_speed_ms, unit)),
        ("hunting onset (up-sweep)", _speed_text(d.hunting_onset_ms, unit)),
        ("nonlinear critical speed (down-sweep)", _speed_text(d.nonlinear_critical_speed_ms, unit) + res_text),
        ("loss of stability", {True: "subcritical (hysteresis)", False: "supercritical", None: "—"}[s["subcritical"]]),
        ("points", f"{s['n_points']} ({s['n_not_converged']} not converged)"),
        ("motion", ", ".join(f"{k} {n}" for k, n in _motion_counts(d).items()) or "—"),
        ("wall time", fmt(d.stats.get("wall_time_s"), ".2f", "s") + f" on {d.stats.get('workers', 1)} worker(s) ({d.stats.get('runner', '')})"),
    ]
    return kv_table("Bifurcation diagram (brute force)", rows)


# --- bifurcation ---------------------------------------------------------------------------------
@handle_errors
@with_option_groups
def bifurcation_cmd(
    speeds: str = typer.Option("100:260:2", "--speeds", help=f"Speeds: {RANGE_HELP} (in --unit)."),
    unit: str = UnitOpt,
    direction: str = DirectionOpt,
    params_spec: ParamsSpec = ParamsSpec(),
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
    lyapunov_time: Optional[float] = LyapunovOpt,
    no_progress: bool = NoProgressOpt,
    force: bool = ForceOpt,
    max_points: Optional[int] = SweepMaxPointsOpt,
    json_: bool = JsonOpt,
):
    """Bifurcation diagram by simulation (attractor following up and/or down in speed).

    Exit code 3 when a point failed (diverged, step cap); points that hit --max-time are a warning."""
    v = parse_speeds(speeds, unit, limit=_guard.HARD_CEILING)
    _check_sweep_inputs(v.size, direction, 1, max_points, max_time, disturbance)
    if lyapunov_time is not None and not (math.isfinite(lyapunov_time) and 0 <= lyapunov_time <= _guard.MAX_DURATION_S):
        from ..errors import ParameterError

        raise ParameterError(f"--lyapunov-time={lyapunov_time:g} s is not allowed: 0 (off) up to "
                             f"{_guard.MAX_DURATION_S:g} s of averaging per point")
    _guard.check_scheduler(scheduler, workers)
    again = force or resume or overwrite
    _guard.check_distinct(csv=csv, plot=plot, out=out)
    _guard.check_output_file(csv, "--csv", force=again)
    _guard.check_figure(plot, force=again)
    _guard.check_output_dir(out, "--out", force=force, owned=(MANIFEST_FILE,))
    params = params_spec.resolve()
    opts = _options(max_time, window, rtol, threshold, lyapunov_time)
    store = None
    with _guard.clean_on_failure(out):
        if out is not None:
            manifest = study.study_manifest("bifurcation", params, None, None, sweep.check_speeds(v), direction,
                                            disturbance, None, opts)
            store = study.open_store(out, manifest, resume=resume, overwrite=overwrite)
        try:
            with progress_bar(_show_progress(no_progress), "bifurcation") as cb:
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
        d.plot(plot, unit=unit)
    failed = _warn_diagram(d)
    top = float(v.max())
    if direction != "up" and math.isfinite(d.linear_critical_speed_ms) and top < d.linear_critical_speed_ms:
        warn(f"the down-sweep starts at {_speed_text(top, unit, '.5g')}, below the linear critical speed "
             f"{_speed_text(d.linear_critical_speed_ms, unit, '.5g')}: it can only follow a subcritical cycle; "
             "start it above the linear critical speed")
    if not json_:
        console.print(_diagram_table(d, unit))
        for what, path in (("CSV", csv), ("figure", plot), ("results", out)):
            if path:
                written(what, path)
    else:
        print_json(d)
    if failed:
        raise typer.Exit(code=_guard.EXIT_FAILED)


# --- ramp ----------------------------------------------------------------------------------------
@handle_errors
@with_option_groups
def ramp_cmd(
    speed_from: float = typer.Option(..., "--from", help="Start speed (in --unit), where the vehicle hunts: above "
                                     "the linear critical speed (see 'railhopf critical-speed')."),
    speed_to: float = typer.Option(..., "--to", help="End speed (in --unit)."),
    rate: float = typer.Option(1.0, "--rate", help="Deceleration in --unit per second (e.g. km/h per s)."),
    unit: str = UnitOpt,
    threshold: float = typer.Option(1e-3, "--threshold", help="Peak y [m] below which hunting has died out."),
    max_duration: Optional[float] = typer.Option(None, "--max-duration", help=f"Raise the limit on the ramp's simulated time (from - to) / rate [s] (default {_guard.MAX_DURATION_S:g} s)."),
    params_spec: ParamsSpec = ParamsSpec(),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the envelope figure (.png/.svg/.pdf)."),
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
):
    """Ramp method: one run with the speed decreasing linearly; where does hunting die out?

    Exit code 3 when the run failed or hunting did not die out before --to."""
    from ..errors import ParameterError
    from ._common import speed_arg

    _guard.check_limit_option(max_duration, "--max-duration")
    v0, v1 = speed_arg(speed_from, unit, "--from"), speed_arg(speed_to, unit, "--to")
    if not v1 < v0:
        raise ParameterError(f"--to={speed_to:g} must be below --from={speed_from:g} (the ramp decelerates)")
    if not (math.isfinite(rate) and rate > 0):
        raise ParameterError(f"--rate={rate!r} must be a deceleration > 0 ({unit} per second)")
    shown = "km/h" if normalise_unit(unit) == "kmh" else "m/s"
    _guard.check_duration((speed_from - speed_to) / rate, max_duration,
                          f"the ramp ({speed_from:g} -> {speed_to:g} {shown} at --rate {rate:g} {shown}/s)")
    _guard.check_figure(plot, force=force)
    params = params_spec.resolve()
    r = sweep.ramp(params, v0, v1, to_ms(rate, unit), threshold_m=threshold)
    failed = not r.status.ok
    message = r.message
    if not r.stats.get("start_hunting", True) and r.message.startswith("no hunting"):
        # the API's reason, in the user's unit
        message = (f"no hunting at --from {speed_from:g} {shown} (steady amplitude max|y - y_eq| = "
                   f"{r.start_amplitude_m:.3g} m)")
        vc = r.stats.get("linear_critical_speed_ms")
        if vc is not None:
            message += (f"; --from is below the linear critical speed {from_ms(vc, unit):.5g} {shown}: start the "
                        "ramp above it, where the vehicle hunts")
    # without a single peak the figure would be empty axes
    drawn = plot is not None and r.peak_y_m.size > 0
    if drawn:
        r.plot(plot, unit=unit)
    if failed:
        warn(f"no extinction speed: {message} (exit code 3)")
        if plot is not None and not drawn:
            warn(f"no figure written to {plot}: the ramp has no hunting peaks to draw")
    else:
        warn("at a finite rate the extinction speed lags below the fold of cycles (the nonlinear critical speed); "
             "repeat at --rate / 2 and / 4 to extrapolate")
    if json_:
        print_json(r)
        if failed:
            raise typer.Exit(code=_guard.EXIT_FAILED)
        return
    console.print(kv_table("Ramp method", [
        ("status", message),
        ("ramp", f"{from_ms(r.speed_from_ms, unit):.4g} -> {from_ms(r.speed_to_ms, unit):.4g} {shown} at {rate:g} {shown}/s"),
        ("hunting amplitude at start", fmt(r.start_amplitude_m * 1e3, ".3f", "mm")),
        ("extinction speed", _speed_text(r.extinction_speed_ms, unit, ".3f")),
    ]))
    if drawn:
        written("figure", plot)
    if failed:
        raise typer.Exit(code=_guard.EXIT_FAILED)


# --- study / amplitude-map -----------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class StudyRun:
    """How the points of a study or an amplitude map run: the stored run in --out, the runners,
    the sweep options and the progress bar."""

    resume: bool = option(ResumeOpt, False)
    overwrite: bool = option(OverwriteOpt, False)
    scheduler: Optional[str] = option(SchedulerOpt)
    workers: Optional[int] = option(WorkersOpt)
    max_time: Optional[float] = option(MaxTimeOpt)
    window: Optional[float] = option(WindowOpt)
    rtol: Optional[float] = option(RtolOpt)
    threshold: Optional[float] = option(ThresholdOpt)
    disturbance: float = option(DisturbanceOpt, 1e-3)
    no_progress: bool = option(NoProgressOpt, False)


def _study_table(st) -> Table:
    """Fits 80 columns: short headers with units, the status never truncated (it wraps)."""
    from ..plotting import eng_label, engineering

    scale = engineering(st.parameter)[0]
    t = Table(title=f"Study of {eng_label(st.parameter)}")
    for c in (eng_label(st.parameter), "linear Vc [km/h]", "onset ↑ [km/h]", "nonlin. Vc ↓ [km/h]",
              f"max|y| at {st.reference_speed_kmh:.4g} km/h [mm]", "subcrit.", "status"):
        t.add_column(c, justify="right", overflow="fold")
    for r in st.table():
        a = r["amplitude_at_reference_m"]
        res = r["nonlinear_critical_resolution_kmh"]
        t.add_row(f"{r['value'] * scale:.4g}", fmt(r["linear_critical_speed_kmh"], ".2f"),
                  fmt(r["hunting_onset_kmh"], ".2f"),
                  fmt(r["nonlinear_critical_speed_kmh"], ".2f") + (f" ±{res:.2g}" if res else ""),
                  fmt(a * 1e3 if a is not None else None, ".3f"),
                  {True: "yes", False: "no", None: "—"}.get(r["subcritical"], str(r["subcritical"])), r["status"])
    return t


def _run_study(kind, name, values, speeds, unit, direction, reference_speed, out, plot, run: StudyRun,
               params_spec: ParamsSpec, force=False, max_points=None):
    from ._common import speed_arg

    vals = parse_values(values, limit=_guard.HARD_CEILING)
    v = parse_speeds(speeds, unit, limit=_guard.HARD_CEILING)
    _check_sweep_inputs(v.size, direction, vals.size, max_points, run.max_time, run.disturbance)
    _guard.check_scheduler(run.scheduler, run.workers)
    ref = speed_arg(reference_speed, unit, "--reference-speed") if reference_speed is not None else None
    # every output is checked before the first point: the folder, and the figure (default OUT/...)
    _guard.check_distinct(out=out, plot=plot)
    _guard.check_output_dir(out, "--out", force=force, owned=(MANIFEST_FILE,))
    if plot is None:
        plot = Path(out) / ("study.png" if kind == "study" else "amplitude_map.png")
    elif Path(plot).parent.resolve() == Path(out).resolve():
        # inside the study folder: the folder's --resume/--overwrite semantics apply
        if Path(plot).suffix.lower() not in _guard.FIGURE_SUFFIXES or Path(plot).is_dir():
            _guard.check_figure(plot)
    else:
        _guard.check_figure(plot, force=force or run.resume or run.overwrite)
    params = params_spec.resolve()
    opts = _options(run.max_time, run.window, run.rtol, run.threshold)
    kw = dict(disturbance=run.disturbance, options=opts, scheduler=run.scheduler, workers=run.workers, out=out,
              resume=run.resume, overwrite=run.overwrite)
    with _guard.clean_on_failure(out):
        with progress_bar(_show_progress(run.no_progress), f"{kind} {name}") as cb:
            if kind == "study":
                res = study.parameter_study(params, name, vals, v, direction=direction, reference_speed=ref,
                                            progress=cb, **kw)
            else:
                res = maps.amplitude_map(params, name, vals, v, direction=direction, progress=cb, **kw)
    res.plot(plot)
    if kind != "study":
        from ..io import write_json

        res.to_csv(out / "amplitude_map.csv")
        write_json(out / "amplitude_map.json", res)
    return res, plot


@handle_errors
@with_option_groups
def study_cmd(
    name: str = typer.Argument(..., help="Parameter to vary, e.g. Kx, Kr, delta, Cy, Ky, conicity."),
    values: str = ValuesOpt,
    speeds: str = typer.Option("100:260:2", "--speeds", help=f"Speeds: {RANGE_HELP} (in --unit)."),
    unit: str = UnitOpt,
    direction: str = DirectionOpt,
    reference_speed: Optional[float] = typer.Option(None, "--reference-speed", help="Speed of the amplitude column (in --unit; default 200 km/h)."),
    out: Path = typer.Option(..., "--out", help="Output folder (points.jsonl, points.csv, table.csv, summary.json, study.png)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Figure file (default OUT/study.png; .png/.svg/.pdf)."),
    run: StudyRun = StudyRun(),
    params_spec: ParamsSpec = ParamsSpec(),
    force: bool = ForceOpt,
    max_points: Optional[int] = SweepMaxPointsOpt,
    json_: bool = JsonOpt,
):
    """Parameter study: one bifurcation diagram per value, in one figure, plus a table.

    Exit code 3 when a point failed; points that hit --max-time are a warning."""
    res, plot = _run_study("study", name, values, speeds, unit, direction, reference_speed, out, plot, run,
                           params_spec, force, max_points)
    failed = _warn_study(res)
    if json_:
        print_json(res)
    else:
        console.print(_study_table(res))
        console.print(f"results written to {out} (points.csv, table.csv, summary.json); figure {plot}")
    if failed:
        raise typer.Exit(code=_guard.EXIT_FAILED)


def _warn_study(res) -> bool:
    n_nc = sum(d.summary()["n_not_converged"] for d in res.diagrams)
    if n_nc:
        warn(f"{n_nc} points did not converge within --max-time (not used in the table)")
    failed = not res.status.ok and res.status.code != "not_converged"
    if failed:
        warn(f"failed points: {res.message} (exit code 3)")
    return failed


@handle_errors
@with_option_groups
def amplitude_map_cmd(
    name: str = typer.Argument(..., help="Parameter of the map's vertical axis, e.g. Kx."),
    values: str = ValuesOpt,
    speeds: str = typer.Option("100:260:4", "--speeds", help=f"Speeds: {RANGE_HELP} (in --unit)."),
    unit: str = UnitOpt,
    direction: str = typer.Option("down", "--direction", help="Sweep shown: down (hunting branch, default), up or both."),
    out: Path = typer.Option(..., "--out", help="Output folder (points.jsonl, amplitude_map.csv/.json, amplitude_map.png)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Figure file (default OUT/amplitude_map.png)."),
    run: StudyRun = StudyRun(),
    params_spec: ParamsSpec = ParamsSpec(),
    force: bool = ForceOpt,
    max_points: Optional[int] = SweepMaxPointsOpt,
    json_: bool = JsonOpt,
):
    """Hunting amplitude over (speed, parameter) from brute force, with the linear Vc curve.

    Exit code 3 when a point failed; points that hit --max-time are a warning."""
    res, plot = _run_study("map", name, values, speeds, unit, direction, None, out, plot, run, params_spec,
                           force, max_points)
    failed = _warn_study(res.study) if res.study is not None else False
    if json_:
        print_json(res)
        if failed:
            raise typer.Exit(code=_guard.EXIT_FAILED)
        return
    from ..plotting import eng_label, engineering

    t = Table(title=f"Amplitude map over {eng_label(res.parameter)}")
    for c in (eng_label(res.parameter), "linear Vc [km/h]", "nonlinear Vc [km/h]", "largest max|y| [mm]"):
        t.add_column(c, justify="right", overflow="fold")
    import numpy as np

    for i, v in enumerate(res.values):
        row = res.amplitude_m[i]
        t.add_row(f"{v * engineering(res.parameter)[0]:.4g}", fmt(res.linear_critical_speed_ms[i] * 3.6, ".2f"),
                  fmt(res.nonlinear_critical_speed_ms[i] * 3.6, ".2f"),
                  fmt(float(np.nanmax(row)) * 1e3 if np.isfinite(row).any() else None, ".3f"))
    console.print(t)
    console.print(f"results written to {out}; figure {plot}")
    if failed:
        raise typer.Exit(code=_guard.EXIT_FAILED)


@handle_errors
@with_option_groups
def critical_speed_map_cmd(
    name1: str = typer.Argument(..., help="First parameter (horizontal axis), e.g. Kx."),
    name2: str = typer.Argument(..., help="Second parameter (vertical axis), e.g. Ky."),
    values1: str = typer.Option(..., "--values1", help=f"Values of the first parameter, SI units: {RANGE_HELP}."),
    values2: str = typer.Option(..., "--values2", help=f"Values of the second parameter, SI units: {RANGE_HELP}."),
    params_spec: ParamsSpec = ParamsSpec(),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Contour plot (.png/.svg/.pdf)."),
    csv: Optional[Path] = typer.Option(None, "--csv", help="One row per grid point as CSV."),
    force: bool = ForceOpt,
    max_points: Optional[int] = typer.Option(None, "--max-points", help=f"Raise the limit on grid points (values1 x values2; default {_guard.MAX_MAP_POINTS})."),
    json_: bool = JsonOpt,
):
    """Linear critical speed over a grid of two parameters (eigenvalues only; contour plot)."""
    _guard.check_limit_option(max_points, "--max-points")
    limit = max_points or _guard.MAX_MAP_POINTS
    v1 = parse_values(values1, "--values1", limit=limit)
    v2 = parse_values(values2, "--values2", limit=limit)
    _guard.check_count(float(v1.size) * v2.size, limit, f"the number of grid points ({v1.size} x {v2.size})")
    _guard.check_distinct(csv=csv, plot=plot)
    _guard.check_output_file(csv, "--csv", force=force)
    _guard.check_figure(plot, force=force)
    params = params_spec.resolve()
    res = maps.critical_speed_map(params, name1, v1, name2, v2)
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
    if (~np.isfinite(vc)).any():
        warn(f"{int((~np.isfinite(vc)).sum())} grid points have no critical speed in the searched range (blank in the figure)")
    console.print(kv_table(f"Linear critical speed over {name1} x {name2}", [
        ("grid", f"{res.values1.size} x {res.values2.size}"),
        ("critical speed range", f"{np.nanmin(vc):.2f} .. {np.nanmax(vc):.2f} km/h" if np.isfinite(vc).any() else "—"),
        ("points without a crossing in range", str(int((~np.isfinite(vc)).sum()))),
    ]))
    for what, path in (("CSV", csv), ("figure", plot)):
        if path:
            written(what, path)


__all__ = [
    "register", "bifurcation_cmd", "ramp_cmd", "study_cmd", "amplitude_map_cmd", "critical_speed_map_cmd",
]
