"""Commands of the linear analysis: critical-speed, eigen, calibrate, params."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from .. import linear
from ..errors import ParameterError
from ..units import from_ms, normalise_unit
from . import _guard
from ._common import (
    RANGE_HELP,
    ForceOpt,
    JsonOpt,
    MaxPointsOpt,
    ParamsSpec,
    UnitOpt,
    console,
    fmt,
    handle_errors,
    kv_table,
    parse_speeds,
    print_json,
    scheduler_option,
    speed_arg,
    threshold_arg,
    vmax_option,
    vmin_option,
    warn,
    with_option_groups,
    workers_option,
    written,
)


def register(app: typer.Typer) -> None:
    app.command("critical-speed")(critical_speed_cmd)
    app.command("eigen")(eigen_cmd)
    app.command("calibrate")(calibrate_cmd)
    app.command("params")(params_cmd)


@handle_errors
@with_option_groups
def critical_speed_cmd(
    params_spec: ParamsSpec = ParamsSpec(),
    vmin: float = vmin_option("Lowest speed searched (in --unit: km/h or m/s)."),
    vmax: float = vmax_option("Highest speed searched (in --unit: km/h or m/s)."),
    unit: str = UnitOpt,
    nonlinear: bool = typer.Option(False, "--nonlinear", help="Also the nonlinear critical speed: hunting started "
                                   "from several disturbances above the linear critical speed and followed down "
                                   "until it dies (any attractor; railhopf.attractors). --json is then that result."),
    resolution: float = typer.Option(0.1, "--resolution", help="With --nonlinear: width of the bracket of the "
                                     "nonlinear critical speed, in m/s (default 0.1)."),
    top: Optional[float] = typer.Option(None, "--top", help="With --nonlinear: the speed at which hunting is started "
                                        "(in --unit; default 1.05 times the linear critical speed). In a curve, "
                                        "give a speed where the vehicle hunts."),
    threshold: Optional[float] = typer.Option(None, "--threshold", help="With --nonlinear: the amplitude [m] "
                                              "about the equilibrium below which motion is not hunting; a motion "
                                              "whose half range is below it is at rest (default 1e-4)."),
    journal: Optional[str] = typer.Option(None, "--journal", help="With --nonlinear: a folder that keeps every "
                                          "finished test; the same command given the same folder again resumes "
                                          "an interrupted search where it stopped, with the same result."),
    scheduler: Optional[str] = scheduler_option("With --nonlinear: 'threads' (default: local pool over all cores), "
                                                "'processes', 'serial' or a Dask tcp://host:port."),
    workers: Optional[int] = workers_option("With --nonlinear: local workers (default: all cores)."),
    json_: bool = JsonOpt,
):
    """Linear critical speed (Hopf point of the centred run), hunting frequency and wavelength;
    with --nonlinear also the nonlinear critical speed (the lowest speed at which hunting persists)."""
    if nonlinear:
        _guard.check_scheduler(scheduler, workers)
        if not (math.isfinite(resolution) and resolution > 0):
            raise ParameterError(f"--resolution={resolution!r} m/s is not allowed: the bracket width is a finite "
                                 "number > 0 m/s (e.g. 0.1)")
        threshold_arg(threshold)
    elif top is not None or threshold is not None or journal is not None:
        raise ParameterError("--top, --threshold and --journal belong to --nonlinear: add --nonlinear")
    params = params_spec.resolve()
    lo, hi = speed_arg(vmin, unit, "--vmin"), speed_arg(vmax, unit, "--vmax")
    if not hi > lo:
        raise ParameterError(f"--vmax={vmax:g} must be above --vmin={vmin:g} (both in {unit})")
    res = linear.critical_speed(params, vmin=lo, vmax=hi)
    if not res.status.ok:
        warn(f"no critical speed found: {res.message}")
    if nonlinear:
        top_ms = speed_arg(top, unit, "--top") if top is not None else None
        return _nonlinear(params, res, lo, hi, resolution, scheduler, workers, json_, top_ms, threshold, journal)
    if json_:
        print_json(res)
        return
    rows = [
        ("status", _status_text(params, res)),
        ("critical speed", f"{fmt(res.critical_speed_kmh, '.4f', 'km/h')}  ({fmt(res.critical_speed_ms, '.5f', 'm/s')})"),
        ("hunting frequency", fmt(res.frequency_hz, ".4f", "Hz")),
        ("wavelength", fmt(res.wavelength_m, ".4f", "m")),
        ("restabilising speed", fmt(res.restabilising_speed_kmh, ".4f", "km/h")),
    ]
    if "curve_radius" in params.model.parameter_names:
        track = "straight" if not params.curve_radius else f"curve R = {params.curve_radius:g} m, cant {params.cant:g} rad"
        if "cant_deficiency_m_s2" in res.stats:
            track += f"; cant deficiency at the critical speed {res.stats['cant_deficiency_m_s2']:.3f} m/s^2"
        rows.insert(0, ("track", track))
    if len(params.model.variants) > 1:  # a model without variants has nothing to say here
        rows.insert(0, ("variant", params.variant))
    console.print(kv_table(f"Linear critical speed — {params.model.name}, {params.source or 'custom parameters'}",
                           rows))


#: below this damping ratio a mode whose real part changes sign is "almost undamped": its sign is a
#: growth or decay over hours, not hunting (the Cooperrider frames' pitch in a canted curve: 1e-6)
_NEUTRAL_ZETA = 1e-3


def _status_text(params, res) -> str:
    """The result's message, with the 'stable from V' of a search that starts unstable said for
    what it is: which mode is unstable below V, and how weakly."""
    vr = res.stats.get("stable_from_ms")
    head, sep, _ = res.message.partition(" (stable from")
    if vr is None or not sep:
        return res.message
    lo = 0.5 * (res.search_range_ms[0] + vr)
    hi = 0.5 * (vr + res.critical_speed_ms)
    below = linear.eigen(params, [lo]).eigenvalues[0]
    lam = max(below, key=lambda z: (z.real, z.imag))
    above = linear.eigen(params, [hi]).eigenvalues[0]
    lam_hi = min(above, key=lambda z: abs(z - lam))
    f = abs(lam.imag) / (2 * math.pi)
    zeta = -lam.real / abs(lam) if abs(lam) > 0 else math.nan
    mode = f"a {f:.4g} Hz mode" if f > 0 else "a non-oscillating mode"
    if abs(zeta) < _NEUTRAL_ZETA:
        return (f"{head}; stable from {vr * 3.6:.6g} km/h up to it only because an almost undamped {mode[2:]} "
                f"(damping ratio {-lam_hi.real / abs(lam_hi):.1g} at {hi * 3.6:.4g} km/h) changes the sign of its "
                f"real part at {vr * 3.6:.6g} km/h: below, its real part is {lam.real:+.2g} 1/s ({lo * 3.6:.4g} km/h; "
                f"growth time {1 / lam.real:.3g} s), neutral in practice, not hunting")
    return (f"{head}; below {vr * 3.6:.6g} km/h the equilibrium is unstable: {mode} has the real part "
            f"{lam.real:+.3g} 1/s at {lo * 3.6:.4g} km/h")


def _nonlinear(params, lin, lo, hi, resolution, scheduler, workers, json_, top_ms=None, threshold=None, journal=None):
    """The nonlinear critical speed of --nonlinear: the search runs between the attractor search's
    default multiples of the linear critical speed (0.2 and 1.05, AttractorOptions) within
    --vmin/--vmax, or over --vmin/--vmax without one; --top sets the start speed, --threshold
    the hunting amplitude, --journal the folder of finished tests."""
    import dataclasses

    from ..attractors import AttractorOptions, nonlinear_critical_speed
    from ..execution.runners import managed_runner

    o = AttractorOptions()
    if threshold is not None:
        o = dataclasses.replace(o, hunting_threshold_m=float(threshold))
    vc = lin.critical_speed_ms if lin.status.ok else float("nan")
    if top_ms is not None:
        top = top_ms
    else:
        top = min(hi, o.vmax_factor * vc) if math.isfinite(vc) else hi
    bottom = max(lo, o.vmin_factor * vc) if math.isfinite(vc) else lo
    if not bottom < top:
        raise ParameterError(f"--nonlinear: the speed range {bottom:g}..{top:g} m/s is empty (the search runs from "
                             "1.05 times the linear critical speed down to 0.2 times it, within --vmin/--vmax)")
    # the API's own default top when it lies within --vmax: then the API may raise it where no
    # start hunts there (a vehicle in a curve)
    default_top = top_ms is None and math.isfinite(vc) and o.vmax_factor * vc <= hi
    with managed_runner(scheduler, workers) as runner:
        r = nonlinear_critical_speed(params, vmin=bottom, vmax=None if default_top else top, resolution_ms=resolution,
                                     runner=runner, options=o, journal=journal)
    if not r.status.ok:
        warn(f"no nonlinear critical speed: {r.message} (exit code {_guard.EXIT_FAILED})")
    if json_:
        print_json(r)
    else:
        low = r.lowest_attractor or {}
        b = r.bracket_ms
        fc = r.fold_check
        rows = [
            ("linear critical speed", f"{fmt(lin.critical_speed_kmh, '.4f', 'km/h')}  "
                                      f"({fmt(lin.critical_speed_ms, '.5f', 'm/s')}), {fmt(lin.frequency_hz, '.4f', 'Hz')}"),
            ("nonlinear critical speed", f"{fmt(r.nonlinear_critical_speed_kmh, '.4f', 'km/h')}  "
                                         f"({fmt(r.nonlinear_critical_speed_ms, '.4f', 'm/s')}), by {r.method}"),
            ("bracket", f"[{fmt(b[0], '.4f')}, {fmt(b[1], '.4f')}] m/s: hunting dies at the first, persists at the "
                        "second"),
            ("lowest attractor", (f"{low.get('motion')}, amplitude {fmt(low.get('amplitude_m'), '.4g', 'm')}, "
                                  f"{fmt(low.get('frequency_hz'), '.3f', 'Hz')}, flange clearance "
                                  f"{fmt(low.get('grazing_clearance_m'), '.3g', 'm')}") if low else "—"),
            ("fold by continuation", "not computed" if fc is None else
             (f"{fmt(fc.get('speed_kmh'), '.4f', 'km/h')} ({'agrees' if fc.get('agrees') else 'does not agree'})"
              if fc.get("status") == "success" else fc.get("status", ""))),
            ("status", r.message),
            ("cost", f"{r.cost['wall_s']:.1f} s wall, {r.cost['cpu_s']:.1f} s CPU, {r.cost['simulated_s']:.0f} s "
                     f"simulated, {r.cost['n_tests']} tests"),
        ]
        if "journal" in r.cost:
            j = r.cost["journal"]
            rows.append(("journal", f"{j['reused_tasks']} tasks taken from {j['path']}, {j['computed_tasks']} "
                                    "computed (the cost counts the taken ones as first spent)"))
        console.print(kv_table(f"Critical speeds — {params.model.name}, {params.source or 'custom parameters'}", rows))
    if not r.status.ok:
        raise typer.Exit(code=_guard.EXIT_FAILED)


#: default speeds of eigen: this many, from 0.25 to 1.25 times the linear critical speed
_EIGEN_POINTS, _EIGEN_SPAN = 41, (0.25, 1.25)


@handle_errors
@with_option_groups
def eigen_cmd(
    speeds: Optional[str] = typer.Option(None, "--speeds", help=f"Speeds: {RANGE_HELP} (in --unit). Default: "
                                         f"{_EIGEN_POINTS} speeds from {_EIGEN_SPAN[0]:g} to {_EIGEN_SPAN[1]:g} times "
                                         "the model's linear critical speed."),
    unit: str = UnitOpt,
    params_spec: ParamsSpec = ParamsSpec(),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the root-locus figure (.png/.svg/.pdf)."),
    csv: Optional[Path] = typer.Option(None, "--csv", help="Write eigenvalues vs speed as CSV."),
    force: bool = ForceOpt,
    max_points: Optional[int] = MaxPointsOpt,
    json_: bool = JsonOpt,
):
    """Eigenvalues of the linearised model vs speed (root locus); the table follows the mode that
    crosses at the linear critical speed (the hunting mode) when that speed is in range."""
    import numpy as np

    _guard.check_limit_option(max_points, "--max-points")
    _guard.check_distinct(csv=csv, plot=plot)
    _guard.check_output_file(csv, "--csv", force=force)
    _guard.check_figure(plot, force=force)
    params = params_spec.resolve()
    u = normalise_unit(unit)
    shown = "km/h" if u == "kmh" else "m/s"
    lin = linear.critical_speed(params)
    vc = lin.critical_speed_ms if lin.status.ok else math.nan
    if speeds is not None:
        v = parse_speeds(speeds, unit, limit=max_points or _guard.MAX_EIGEN_POINTS)
    elif math.isfinite(vc):
        # around the model's own critical speed: a fixed range misses the car's 392 km/h
        v = np.linspace(_EIGEN_SPAN[0] * vc, _EIGEN_SPAN[1] * vc, _EIGEN_POINTS)
    else:
        lo, hi = lin.search_range_ms
        v = np.linspace(lo, hi, _EIGEN_POINTS)
    res = linear.eigen(params, v)
    in_range = math.isfinite(vc) and float(v.min()) <= vc <= float(v.max())
    if not math.isfinite(vc):
        warn(f"no eigenvalue crosses the imaginary axis in the speeds shown: {lin.message}")
    elif not in_range:
        warn(f"no eigenvalue crosses the imaginary axis in the speeds given: the linear critical speed is "
             f"{from_ms(vc, u):.5g} {shown} (omit --speeds for a range around it)")
    excluded = linear.undamped_everywhere(res.eigenvalues)
    if in_range:
        lead = linear.followed_mode(res.speeds_ms, res.eigenvalues, lin.eigenvalue, vc)
        what = f"hunting mode (the one that crosses at {from_ms(vc, u):.5g} {shown})"
    else:
        lead = [linear.least_damped(ev, excluded) for ev in res.eigenvalues]
        what = "least-damped eigenvalue" + (
            f", without {len(excluded)} mode(s) undamped at every speed "
            f"({', '.join(f'{w / (2 * math.pi):.4g} Hz' for w in excluded)})" if excluded else "")
    if csv:
        res.to_csv(csv)
    if plot:
        from ..plotting import root_locus_plot

        root_locus_plot(res, plot, unit=unit, lead=np.array(lead), lead_name=what.split(" (")[0].split(",")[0])
    if json_:
        print_json(res)
        return
    t = Table(title=f"{what[0].upper() + what[1:]} vs speed ({params.variant})")
    t.add_column(f"speed [{shown}]", justify="right")
    t.add_column("Re [1/s]", justify="right")
    t.add_column("f [Hz]", justify="right")
    t.add_column("damping ratio [-]", justify="right")
    for v, lam in zip(res.speeds_ms, lead):
        t.add_row(f"{from_ms(v, u):.2f}", f"{lam.real:+.4f}", f"{abs(lam.imag) / 6.283185307179586:.4f}",
                  f"{-lam.real / abs(lam):+.4f}" if abs(lam) > 0 else "—")
    console.print(t)
    for what, path in (("CSV", csv), ("figure", plot)):
        if path:
            written(what, path)


@handle_errors
@with_option_groups
def calibrate_cmd(
    name: str = typer.Argument(..., help="Parameter to calibrate, e.g. Kx."),
    target: float = typer.Option(..., "--target", help="Target linear critical speed (in --unit: km/h or m/s)."),
    unit: str = UnitOpt,
    lower: Optional[float] = typer.Option(None, "--min", help="Lower bound of the parameter, SI units (default value/10)."),
    upper: Optional[float] = typer.Option(None, "--max", help="Upper bound of the parameter, SI units (default value*10)."),
    params_spec: ParamsSpec = ParamsSpec(),
    json_: bool = JsonOpt,
):
    """Value of one parameter that gives a target linear critical speed."""
    params = params_spec.resolve()
    bounds = None
    if lower is not None or upper is not None:
        v = getattr(params, name) if hasattr(params, name) else 1.0
        bounds = (lower if lower is not None else v / 10, upper if upper is not None else v * 10)
    res = linear.calibrate(params, name, speed_arg(target, unit, "--target"), bounds=bounds)
    if json_:
        print_json(res)
        return
    spec = next((p for p in params.model.parameters if p.name == name), None)
    si = f" {spec.unit}" if spec is not None and spec.unit not in ("", "-") else ""
    u = normalise_unit(unit)
    shown = "km/h" if u == "kmh" else "m/s"
    console.print(kv_table(f"Calibration of {name}", [
        ("value", f"{res.value:.8g}{si}"),
        ("target critical speed", f"{from_ms(res.target_speed_ms, u):.6f} {shown}"),
        ("achieved critical speed", f"{from_ms(res.achieved_speed_ms, u):.6f} {shown}"),
        ("bounds searched", f"[{res.bounds[0]:.6g}, {res.bounds[1]:.6g}]{si}"),
    ]))


@handle_errors
@with_option_groups
def params_cmd(
    params_spec: ParamsSpec = ParamsSpec(),
    json_: bool = JsonOpt,
):
    """The resolved parameter set with units and provenance (of the --model, default survey-wheelset)."""
    params = params_spec.resolve()
    model = params.model
    rows = params.table()
    derived = model.derived(params) if model.derived is not None else {}
    if json_:
        print_json({"model": model.name, "source": params.source, "variant": params.variant, "derived": derived,
                    "params": rows})
        return
    t = Table(title=f"Parameters of {model.name} — {params.source or 'custom'} ({params.variant})")
    for c in ("name", "value", "unit", "description", "provenance"):
        t.add_column(c)
    for r in rows:
        t.add_row(r["name"], "default" if r["value"] is None else f"{r['value']:.6g}", r["unit"],
                  r["description"], r["provenance"])
    for k, v in derived.items():
        t.add_row(k, f"{v:.6g}", "", "derived", "")
    console.print(t)


__all__ = [
    "register", "critical_speed_cmd", "eigen_cmd", "calibrate_cmd", "params_cmd",
]
