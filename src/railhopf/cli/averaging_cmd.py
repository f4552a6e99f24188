"""The ``averaging`` command: limit cycles by Bogoliubov–Mitropolsky averaging (the survey's eqs 10–17)."""

from __future__ import annotations

import csv as _csv
from pathlib import Path
from typing import List, Optional

import numpy as np
import typer
from rich.table import Table

from .. import averaging as av
from ..errors import ParameterError
from ..units import from_ms, normalise_unit, to_ms
from . import _guard
from ._common import (
    RANGE_HELP,
    ForceOpt,
    JsonOpt,
    ParamsSpec,
    UnitOpt,
    console,
    fmt,
    handle_errors,
    kv_table,
    parse_speeds,
    print_json,
    speed_arg,
    warn,
    with_option_groups,
    written,
)

#: speeds of an amplitude-speed curve (closed form: fast; with --brute-force each is a sweep point)
MAX_CURVE_POINTS = 5_000


def register(app: typer.Typer) -> None:
    app.command("averaging")(averaging_cmd)


def _read_overlay(path: Path) -> dict:
    """CSV with a speed column (speed_kmh or speed_ms) and an amplitude column (max_abs_lateral_m,
    max_abs_y_m, amplitude_m, lateral_max_m, or the older y_max_m or max_y_m); an optional 'stable' column (true/false/1/0)."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(_csv.DictReader(fh))
    except UnicodeDecodeError:
        raise ParameterError(f"--overlay {path}: not a text CSV file") from None
    except _csv.Error as exc:
        raise ParameterError(f"--overlay {path}: malformed CSV ({exc})") from None
    if not rows:
        raise ParameterError(f"--overlay {path}: the file has no data rows")
    cols = [c for c in rows[0].keys() if c is not None]
    sk = "speed_kmh" if "speed_kmh" in cols else "speed_ms" if "speed_ms" in cols else None
    yk = next((k for k in ("max_abs_lateral_m", "max_abs_y_m", "amplitude_m", "lateral_max_m", "y_max_m", "max_y_m")
               if k in cols), None)
    if sk is None or yk is None:
        raise ParameterError(f"--overlay {path}: need a speed_kmh or speed_ms column and a max_abs_lateral_m column; "
                             f"found {', '.join(cols)}")

    def num(x):
        try:
            return float(x)
        except (TypeError, ValueError):
            return float("nan")

    s = np.array([num(r[sk]) for r in rows]) / (3.6 if sk == "speed_kmh" else 1.0)
    y = np.array([num(r[yk]) for r in rows])
    out = {"speeds_ms": s, "max_abs_y_m": y}
    if "stable" in cols:
        out["stable"] = np.array([str(r["stable"]).strip().lower() in ("1", "true", "yes") for r in rows])
    return out


@handle_errors
@with_option_groups
def averaging_cmd(
    speed: Optional[float] = typer.Option(None, "--speed", help="One speed (in --unit): its limit cycles."),
    speeds: Optional[str] = typer.Option(None, "--speeds", help=f"Speeds ({RANGE_HELP}, in --unit): amplitude-speed curve."),
    unit: str = UnitOpt,
    expansion: str = typer.Option("tangent", "--expansion", help="tangent (the survey: about Vc) or frozen (eigenvectors at V)."),
    method: str = typer.Option("closed_form", "--method", help="closed_form (describing functions) or quadrature (eq 13)."),
    y_max: float = typer.Option(0.1, "--y-max", help="Largest max|y| searched for cycles, in metres."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="With --speed: the Fig-4 comparison with a simulation; "
                                        "with --speeds: the amplitude-speed curve (.png/.svg/.pdf)."),
    overlay: Optional[List[Path]] = typer.Option(None, "--overlay", help="CSV of brute-force/continuation amplitudes "
                                                 "(speed_kmh|speed_ms, max_abs_lateral_m[, stable]) drawn on the curve (repeatable)."),
    brute_force: bool = typer.Option(False, "--brute-force", help="With --speeds --plot: overlay a brute-force "
                                     "sweep (railhopf.sweep) over the same speeds (slow)."),
    continuation: bool = typer.Option(False, "--continuation", help="With --speeds --plot: overlay the continued "
                                      "cycle branch (railhopf.continuation) over the speed range (slow)."),
    duration: float = typer.Option(20.0, "--duration", help="Simulated time for the Fig-4 comparison, in seconds."),
    csv: Optional[Path] = typer.Option(None, "--csv", help="With --speeds: write the roots per speed as CSV."),
    params_spec: ParamsSpec = ParamsSpec(),
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
):
    """Limit cycles near the critical speed by Bogoliubov–Mitropolsky averaging (survey eqs 10–17).

    Amplitudes, their stability and frequency, the Hopf type, the nonlinear critical speed (fold of the averaged branch) and the amplitude at which flange contact begins.
    """
    if (speed is None) == (speeds is None):
        raise ParameterError("give exactly one of --speed (one speed) or --speeds (a curve)")
    import math

    if not (math.isfinite(y_max) and 0 < y_max <= 1.0):
        raise ParameterError(f"--y-max={y_max!r} m must be in (0, 1] m")
    if speed is not None:
        speed_arg(speed, unit, "--speed")
        if plot:
            _guard.check_duration(duration, None, "--duration")
        if csv:
            raise ParameterError("--csv writes the roots of a curve: use it with --speeds")
    vs = parse_speeds(speeds, unit, limit=MAX_CURVE_POINTS) if speeds is not None else None
    _guard.check_distinct(csv=csv, plot=plot)
    _guard.check_output_file(csv, "--csv", force=force)
    _guard.check_figure(plot, force=force)
    for o in overlay or []:
        _guard.check_input_file(o, "--overlay")
    params = params_spec.resolve()
    options = av.AveragingOptions(expansion=expansion, method=method, y_max_m=y_max)
    u = normalise_unit(unit)
    ulab = "km/h" if u == "kmh" else "m/s"
    if speed is not None:
        if not (np.isfinite(speed) and speed > 0):
            raise ParameterError(f"--speed={speed!r} {ulab} is not allowed: a speed must be finite and > 0")
        v = to_ms(speed, unit)
        if plot:
            cmp = av.compare_with_simulation(params, v, options=options, duration=duration)
            res = cmp.averaging
            if cmp.t_s.size:
                cmp.plot(plot)
        else:
            cmp, res = None, av.limit_cycles(params, v, options=options)
        if not res.status.ok:
            warn(res.message)
        if cmp is not None and not cmp.status.ok:
            warn(f"Fig 4 comparison: {cmp.message}")
        if json_:
            print_json(cmp if cmp is not None else res)
            return
        _print_criteria(res.criteria, u, ulab)
        t = Table(title=f"Averaging limit cycles at {from_ms(v, u):.4g} {ulab} ({res.message})")
        for c in ("a", "max|y| [mm]", "max|psi| [mrad]", "stable", "dH1/da [1/s]", "frequency [Hz]", "flange contact"):
            t.add_column(c, justify="right")
        for c in res.amplitudes:
            t.add_row(f"{c.a:.6g}", f"{c.max_abs_y_m * 1e3:.4f}", f"{c.max_abs_psi_rad * 1e3:.4f}", "yes" if c.stable else "no",
                      f"{c.dH1_da_per_s:+.4g}", f"{c.frequency_hz:.4f}", "yes" if c.flange_contact else "no")
        console.print(t)
        if cmp is not None:
            console.print(f"Fig 4: {cmp.message} ({cmp.status.code}; simulator: {cmp.simulator})", markup=False)
            if cmp.t_s.size:
                written("figure", plot)
            else:
                warn(f"no figure written: {cmp.message}")
        return
    res = av.amplitude_curve(params, vs, options=options)
    if csv:
        res.to_csv(csv)
    if plot:
        ov = {p.stem: _read_overlay(p) for p in (overlay or [])}
        ov.update(_computed_overlays(params, vs, brute_force, continuation))
        res.plot(plot, overlays=ov)
    if not res.status.ok:
        warn(f"no limit cycle on the averaged curve at these speeds (max|y| up to --y-max {y_max:g} m)")
    if json_:
        print_json(res)
        return
    _print_criteria(res.criteria, u, ulab)
    t = Table(title=f"Averaging amplitude-speed curve ({options.expansion} expansion)")
    for c in (f"speed [{ulab}]", "max|y| [mm]", "stable", "frequency [Hz]"):
        t.add_column(c, justify="right")
    for v, c in res.points:
        t.add_row(f"{from_ms(v, u):.2f}", f"{c.max_abs_y_m * 1e3:.4f}", "yes" if c.stable else "no", f"{c.frequency_hz:.4f}")
    console.print(t)
    for what, path in (("CSV", csv), ("figure", plot)):
        if path:
            written(what, path)


def _print_criteria(cr, u, ulab):
    console.print(kv_table("Analytical criteria (averaging about Vc)", [
        ("Hopf type", f"{cr.hopf_type}" + (f" (decided by {cr.deciding_coefficient})" if cr.deciding_coefficient else "")),
        ("linear critical speed Vc", fmt(from_ms(cr.critical_speed_ms, u), ".4f", ulab)),
        ("nonlinear critical speed (averaging)", fmt(from_ms(cr.nonlinear_critical_speed_ms, u), ".4f", ulab)),
        ("flange contact begins", f"max|y| = delta = {cr.contact_max_abs_y_m * 1e3:.4g} mm, on the branch at "
                                  f"{fmt(from_ms(cr.contact_speed_ms, u), '.4f', ulab)}"),
        ("small-amplitude coefficients k2, k3, k4", ", ".join(f"{k:.4g}" for k in cr.small_amplitude_coefficients)),
    ]))


def _computed_overlays(params, vs, brute_force: bool, continuation: bool) -> dict:
    """Brute-force and continuation results for the same axes; a failure is reported, not fatal."""
    from ..cli._common import err_console

    out = {}
    if brute_force:
        try:
            from .. import sweep

            out["brute force"] = sweep.bifurcation_diagram(params, vs, "both")
        except Exception as exc:  # noqa: BLE001 - an optional overlay must not kill the curve
            err_console.print(f"brute-force overlay unavailable: {exc}", markup=False)
    if continuation:
        try:
            from .. import continuation as cont

            out["continuation"] = cont.continue_hunting(params, vmin=float(vs.min()), vmax=float(vs.max()))
        except Exception as exc:  # noqa: BLE001
            err_console.print(f"continuation overlay unavailable: {exc}", markup=False)
    return out


__all__ = [
    "MAX_CURVE_POINTS", "register", "averaging_cmd",
]
