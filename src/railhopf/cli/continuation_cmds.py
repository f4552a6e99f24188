"""Commands of the continuation: ``continue`` (branch of hunting cycles) and ``stability-map``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from .. import continuation as C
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
    err_console,
    fmt,
    handle_errors,
    is_interrupt,
    kv_table,
    parse_speeds,
    print_json,
    sigterm_as_interrupt,
    speed_arg,
    warn,
    with_option_groups,
    written,
)

#: simulations of the --brute-force overlay (10 s each) and parameter values of a stability map
#: (one continuation each, seconds to a minute)
MAX_OVERLAY_POINTS = 400
MAX_MAP_VALUES = 200


def register(app: typer.Typer) -> None:
    app.command("continue")(continue_cmd)
    app.command("stability-map")(stability_map_cmd)


#: --switch values and the special point each switches at
SWITCH_KINDS = {"pitchfork": "branch_point", "period-doubling": "period_doubling"}


class _BranchProgress:
    """A live line (stderr, appears after a second, gone at the end): cycles so far, where the
    branch is and how long it has run. The branch runs back and forth in the parameter, so there
    is no total to draw a bar against."""

    def __init__(self, param: str, unit: str, is_speed: bool):
        import time

        self._time = time.perf_counter
        self.start = self._time()
        self.param, self.is_speed = param, is_speed
        self.unit = normalise_unit(unit) if is_speed else ""
        self.bar = self.task = None
        self._last = self.start  # time of the last plain line (logs)

    def __call__(self, n: int, lam: float, amp: float) -> None:
        now = self._time()
        if not err_console.is_terminal:
            # a log, not a terminal: a plain line every 30 s instead of a live one
            if now - self._last >= 30.0:
                self._last = now
                err_console.print(f"continuation: {self._text(n, lam, amp)} ({now - self.start:.0f} s)")
            return
        if self.bar is None:
            if now - self.start < 1.0:
                return
            from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

            self.bar = Progress(SpinnerColumn(), TextColumn("{task.description}", markup=False), TimeElapsedColumn(),
                                console=err_console, transient=True)
            self.bar.start()
            self.task = self.bar.add_task("", total=None)
        self.bar.update(self.task, description=f"continuation: {self._text(n, lam, amp)}")

    def _text(self, n: int, lam: float, amp: float) -> str:
        where = (f"{from_ms(lam, self.unit):.2f} {'km/h' if self.unit == 'kmh' else 'm/s'}" if self.is_speed
                 else f"{self.param} = {lam:.5g}")
        return f"cycle {n} at {where}, max|y| {amp * 1e3:.3f} mm"

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


class _BranchFile:
    """The branch so far (``checkpoint`` of the continuation), kept for an interrupted run and,
    with --out, written there at most every ``EVERY_S`` seconds while the cycles come: a run
    that is killed leaves a readable branch with status 'interrupted'."""

    EVERY_S = 1.0

    def __init__(self, path: Optional[Path]):
        import time

        self.path, self.latest = path, None
        self._clock, self._written = time.monotonic, -math.inf

    def __call__(self, branch) -> None:
        self.latest = branch
        if self.path is not None and self._clock() - self._written >= self.EVERY_S:
            self.write(branch)

    def write(self, branch) -> None:
        from ..io import write_json

        write_json(self.path, branch)
        self._written = self._clock()


def _keep_interrupted(saved: _BranchFile, csv: Optional[Path], json_: bool):
    """Ctrl-C or SIGTERM during the continuation: the cycles computed so far go to --out and --csv
    (and stdout with --json), status 'interrupted'; exit code 130."""
    br = saved.latest
    if br is None:
        err_console.print("interrupted before the first cycle: no branch to write")
        raise typer.Exit(code=_guard.EXIT_INTERRUPTED)
    kept = [str(path) for path in (saved.path, csv) if path is not None]
    if saved.path is not None:
        saved.write(br)
    if csv is not None:
        br.to_csv(csv)
    if json_:
        print_json(br)
    err_console.print(f"interrupted: {br.values.size} cycles computed"
                      + (f", written to {' and '.join(kept)} (status interrupted)" if kept else ""), soft_wrap=True)
    raise typer.Exit(code=_guard.EXIT_INTERRUPTED)


def _multiplier_note(s) -> str:
    """The critical multiplier of a branch point / period doubling / torus point (and the torus
    frequency), for the special-points table."""
    import cmath

    if s.kind not in ("branch_point", "period_doubling", "neimark_sacker") or not cmath.isfinite(s.multiplier):
        return ""
    m = s.multiplier
    txt = f"{m.real:.6f}{m.imag:+.6f}i" if m.imag else f"{m.real:.6f}"
    if s.kind == "neimark_sacker":
        txt += f" (torus {s.torus_frequency_hz:.6g} Hz)"
    if s.kind == "branch_point" and s.symmetry:
        txt += f" ({s.symmetry})"
    return txt


def _shooting_text(stats: dict) -> str:
    """Which discretisation the cycles were computed with."""
    n = stats.get("n_cycles_multiple_shooting", 0)
    if not n:
        return "single shooting"
    return f"multiple shooting on {n} of them, up to {stats.get('max_segments')} segments"


def _lowest_text(br, sv_, failed: bool) -> str:
    """The nonlinear critical speed row: a fold, or the Hopf point of a branch that does not fold
    back below it, is one; the lowest speed of a branch with neither is only where it ends."""
    v = br.nonlinear_critical_value
    at_hopf = br.hopf is not None and br.hopf.status.ok and v == br.hopf.value
    if not math.isfinite(v):
        return "— (no cycles)"
    if br.folds or at_hopf:
        return sv_(v)
    why = "the branch stopped there" if failed else "lowest speed on the branch in the range"
    return f"not found: no fold ({why}: {sv_(v)})"


def _grazing_text(fc: dict, sv_) -> str:
    """Where the branch's cycles first touch a flange, or how far they stay from one."""
    if fc["has_grazing"] is None:
        return "—"
    if not fc["has_grazing"]:
        return "— (the model has no flange surface)"
    first = fc["first_contact"]
    n, m = fc["n_cycles_in_contact"], fc["n_cycles"]
    if first:
        how = "" if first[0].status.ok else f" ({first[0].status.code})"
        return f"first at {sv_(first[0].value)}{how} (grazing); {n} of {m} cycles in contact"
    if n == m:
        return f"every cycle on the branch is in flange contact ({m})"
    if n:
        return f"{n} of {m} cycles in contact; no grazing point located"
    where = f"{fc['min_clearance_surface']}, " if fc["min_clearance_surface"] else ""
    return (f"none on the branch: smallest flange clearance {fc['min_clearance_m'] * 1e3:.4g} mm "
            f"({where}at {sv_(fc['min_clearance_at'])})")


def _parse_range(text: str, name: str):
    """'lo:hi' or 'lo:hi/n' -> (lo, hi, n or None)."""
    import math

    head, sep, count = str(text).strip().partition("/")
    try:
        a, b = (float(x) for x in head.split(":"))
        n = int(count) if sep else None
    except ValueError:
        raise ParameterError(f"{name}={text!r} is not a range: use lo:hi or lo:hi/n, e.g. 0.5e6:2e6/7") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ParameterError(f"{name}={text!r}: lo and hi must be finite numbers")
    if not b > a:
        raise ParameterError(f"{name}={text!r}: need lo < hi")
    return a, b, n


@handle_errors
@with_option_groups
def continue_cmd(
    params_spec: ParamsSpec = ParamsSpec(),
    from_: Optional[str] = typer.Option(None, "--from", help="Start: 'hopf' (the small cycle at the Hopf point). "
                                        "Default: hopf; for a vehicle the cycle simulated at 0.92 x its linear "
                                        "critical speed, followed each way to its first fold."),
    max_folds: Optional[int] = typer.Option(None, "--max-folds", help="Stop each way after this many folds "
                                            "(default: none; 1 with a vehicle's default start)."),
    from_simulation: Optional[float] = typer.Option(None, "--from-simulation",
                                                    help="Start from the cycle simulated at this speed (in --unit)."),
    ramp_from: Optional[float] = typer.Option(None, "--ramp-from", help="With --from-simulation: simulate the hunting "
                                              "at this speed (in --unit) and carry it to the start speed by a speed "
                                              "ramp, as a down-sweep does (for cycles no disturbance at the start "
                                              "speed reaches)."),
    ramp_rate: float = typer.Option(1.0, "--ramp-rate", help="Rate of the --ramp-from ramp in --unit per second."),
    vmin: Optional[float] = typer.Option(None, "--vmin", help="Lower end of the range (speed in --unit, or the "
                                         "parameter). Default: 100 km/h for the survey wheelset, 0.6 x the linear "
                                         "critical speed for another model."),
    vmax: Optional[float] = typer.Option(None, "--vmax", help="Upper end of the range (default 260 km/h for the "
                                         "survey wheelset, 1.4 x the linear critical speed for another model)."),
    unit: str = UnitOpt,
    param: str = typer.Option("V", "--param", help="Continuation parameter: V (speed) or e.g. Kx."),
    speed: Optional[float] = typer.Option(None, "--speed", help="Fixed speed (in --unit) when --param is not V."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Branch figure (.png/.svg/.pdf)."),
    floquet_plot: Optional[Path] = typer.Option(None, "--floquet-plot", help="Floquet multipliers figure."),
    csv: Optional[Path] = typer.Option(None, "--csv", help="Branch as CSV."),
    out: Optional[Path] = typer.Option(None, "--out", help="Branch as JSON (as --json prints it), rewritten while "
                                       "the cycles come: a run stopped by Ctrl-C, SIGTERM or a kill leaves the "
                                       "cycles computed so far there, with status 'interrupted'."),
    brute_force: Optional[str] = typer.Option(
        None, "--brute-force", help=f"Speeds (in --unit; {RANGE_HELP}) to simulate from a "
        "flange-touching disturbance (y = 2 delta, 10 s; the last quarter is measured) and overlay on --plot."),
    symmetric: bool = typer.Option(False, "--symmetric", help="Follow symmetric hunting cycles (y(t + T/2) = "
                                   "-y(t), straight track) on their half-period equations, where a "
                                   "symmetry-breaking branch point is a regular point (found and located; on the "
                                   "full-period equations the branch can reverse there). Slower per cycle."),
    shooting: Optional[str] = typer.Option(
        None, "--shooting", help="Discretisation of the cycles: 'single' (default; stop at a Floquet multiplier "
        "of 1e4) or 'auto' (multiple shooting on cycles whose largest multiplier exceeds 1e3, up to 1e12; "
        "slow there)."),
    switch: Optional[str] = typer.Option(
        None, "--switch", help="Switch at the first located 'pitchfork' (branch point of cycles) or "
        "'period-doubling' of the branch and report the new branch (asymmetric / doubled cycles) instead."),
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
):
    """Branch of hunting limit cycles (pseudo-arclength continuation): folds, grazing, Hopf type.

    Exit code 3 when the continuation stopped early (step too small, point cap) or --switch found
    no point to switch at; 130 when interrupted (the cycles computed so far are written to --out
    and --csv)."""
    _guard.check_distinct(csv=csv, plot=plot, floquet_plot=floquet_plot, out=out)
    _guard.check_output_file(csv, "--csv", force=force)
    _guard.check_output_file(out, "--out", force=force, suffixes=(".json",))
    _guard.check_figure(plot, force=force)
    _guard.check_figure(floquet_plot, "--floquet-plot", force=force)
    overlay_speeds = None
    if brute_force:
        if param != "V":
            raise ParameterError("--brute-force overlays simulations at speeds: only with --param V")
        if not plot:
            raise ParameterError("--brute-force is drawn on the figure: give --plot too")
        overlay_speeds = parse_speeds(brute_force, unit, "--brute-force", limit=MAX_OVERLAY_POINTS)
    params = params_spec.resolve()
    for nm, val in (("--vmin", vmin), ("--vmax", vmax)):
        if val is not None and not math.isfinite(val):
            raise ParameterError(f"{nm}={val} must be a finite number")
    if vmin is not None and vmax is not None and not vmax > vmin:
        raise ParameterError(f"--vmax={vmax:g} must be above --vmin={vmin:g}")
    if switch is not None and switch not in SWITCH_KINDS:
        raise ParameterError(f"--switch={switch!r}; allowed: {', '.join(SWITCH_KINDS)}")
    if from_ is not None and from_ not in ("hopf", "simulation"):
        raise ParameterError(f"--from={from_!r}; allowed: hopf (or use --from-simulation SPEED)")
    if from_ == "simulation" and from_simulation is None:
        raise ParameterError("--from simulation needs the speed: use --from-simulation SPEED")
    if ramp_from is not None and from_simulation is None:
        raise ParameterError("--ramp-from carries the hunting to the start speed: give --from-simulation SPEED too")
    if not (math.isfinite(ramp_rate) and ramp_rate > 0):
        raise ParameterError(f"--ramp-rate={ramp_rate!r} must be a rate > 0 ({unit} per second)")
    if max_folds is not None and max_folds < 1:
        raise ParameterError(f"--max-folds={max_folds}: must be an integer >= 1")
    # what the user gave, in SI; the rest (range, start, options) is the API's default
    if param == "V" and not params.model.speed_positive:
        # a reference system whose "speed" is a parameter mu of any sign: taken as given, no unit
        lo, hi, sp, sv = vmin, vmax, None, from_simulation
    elif param == "V":
        lo = speed_arg(vmin, unit, "--vmin") if vmin is not None else None
        hi = speed_arg(vmax, unit, "--vmax") if vmax is not None else None
        sp = None
        sv = speed_arg(from_simulation, unit, "--from-simulation") if from_simulation is not None else None
    else:
        if speed is None:
            raise ParameterError(f"--param {param} needs --speed (the fixed speed, in --unit)")
        lo, hi, sp = vmin, vmax, speed_arg(speed, unit, "--speed")
        sv = from_simulation
    start = "simulation" if from_simulation is not None else (from_ or "auto")
    ramp = {}
    if ramp_from is not None:
        if param != "V" or not params.model.speed_positive:
            raise ParameterError("--ramp-from ramps the speed: only with --param V")
        ramp = dict(ramp_from=speed_arg(ramp_from, unit, "--ramp-from"), ramp_rate=float(to_ms(ramp_rate, unit)))
    overrides = {**({"max_folds": int(max_folds)} if max_folds is not None else {}),
                 **({"symmetric": True} if symmetric else {}),
                 **({"shooting": shooting} if shooting is not None else {})}
    options = C.default_options(params, **overrides) if overrides else None
    request = dict(vmin=lo, vmax=hi, param=param, start=start, start_value=sv, options=options)
    if not json_ and start == "auto":
        # the start the API will choose, said before a run of minutes (a vehicle's critical
        # speed searches, about a second each, are then done twice)
        plan = C.hunting_plan(params, **request)
        if plan.automatic and plan.start == "simulation":
            console.print(f"start: the cycle simulated at {plan.factor:g} x the linear critical speed "
                          f"({from_ms(plan.start_value, unit):.2f} {'km/h' if normalise_unit(unit) == 'kmh' else 'm/s'}), "
                          f"followed each way to fold {plan.options.max_folds}; --from hopf for the branch from the "
                          "Hopf point")
        elif plan.automatic:
            console.print(f"start: {plan.note}")
    saved = _BranchFile(out)
    with sigterm_as_interrupt():
        try:
            br, switched_from = _compute(params, request, unit, sp, ramp, switch, json_, saved)
        except (KeyboardInterrupt, SystemError) as exc:
            if not is_interrupt(exc):
                raise
            _keep_interrupted(saved, csv, json_)
    if out:
        saved.write(br)
    if csv:
        br.to_csv(csv)
    if plot:
        overlay = None
        if overlay_speeds is not None:
            from ..simulation import steady_state
            from ..sweep import default_hunting_state
            from ..units import ms_to_kmh

            speeds = overlay_speeds
            start = params.model.lateral_state(default_hunting_state(params) * 4 / 3)  # 2 delta, in flange contact
            amps = [steady_state(params, v, start, 10.0) for v in speeds]
            ok = [k for k, a in enumerate(amps) if a.status.ok]
            overlay = ([ms_to_kmh(speeds[k]) for k in ok],
                       [amps[k].max_abs_lateral_m for k in ok])
        br.plot(plot, brute_force=overlay)
    if floquet_plot:
        br.plot_multipliers(floquet_plot)
    failed = not br.status.ok
    if failed:
        warn(f"the continuation stopped early: {br.message} (exit code 3)")
    elif (param == "V" and params.model.speed_positive and not br.folds
          and not (br.hopf is not None and br.hopf.status.ok and br.nonlinear_critical_value == br.hopf.value)):
        # a branch that does not fold back below its Hopf point has its critical speed there: no
        # range can show more
        warn("no fold of cycles in the range: the nonlinear critical speed shown is the lowest speed on the branch "
             "inside [--vmin, --vmax]; widen the range")
    if json_:
        print_json(br)
        if failed:
            raise typer.Exit(code=_guard.EXIT_FAILED)
        return
    u = normalise_unit(unit)
    us = "km/h" if u == "kmh" else "m/s"

    def sv_(v):
        from ..plotting import engineering

        if param == "V" and not params.model.speed_positive:
            return f"{v:.9g}"
        if param == "V":
            return f"{from_ms(v, u):.4f} {us}"
        scale, eu = engineering(param)
        return f"{v * scale:.6g} {eu}".rstrip()

    rows = [("status", f"{br.status.code}: {br.message}"),
            *([("switched at", f"{switched_from.kind} at {sv_(switched_from.value)}")] if switched_from else []),
            ("Hopf point", (sv_(br.hopf.value) + f"  ({br.hopf_type}, {br.hopf.frequency_hz:.4f} Hz)")
             if br.hopf is not None and br.hopf.status.ok else "—"),
            ("nonlinear critical speed" if param == "V" else f"nonlinear critical {param}",
             _lowest_text(br, sv_, failed) if param == "V" else
             (f"{sv_(br.nonlinear_critical_value)} ({'first fold' if br.folds else 'Hopf point'})"
              if math.isfinite(br.nonlinear_critical_value) else "not found: no fold or Hopf point in the range")),
            ("cycles on the branch", f"{br.values.size} ({br.stats.get('equations', 'full-period')} equations, "
             f"{_shooting_text(br.stats)})" if br.values.size else "0"),
            *([("flange contact", _grazing_text(br.grazing_contact(), sv_))] if br.values.size else []),
            ("max |trivial multiplier - 1|", fmt(float(br.trivial_error.max()) if br.values.size else None, ".1e")),
            ("time", fmt(br.stats.get("time_s"), ".3f", "s"))]
    console.print(kv_table(f"Continuation of hunting cycles in {param}", rows))
    if br.special_points:
        t = Table(title="Special points")
        from ..plotting import eng_label

        label = eng_label(param) if param != "V" else (f"speed [{us}]" if params.model.speed_positive else "V")
        for c in ("kind", label, "max|y| [mm]", "period [s]",
                  "status", "multiplier"):
            t.add_column(c, overflow="fold")
        for s in br.special_points:
            t.add_row(s.kind, sv_(s.value), f"{s.max_abs_lateral_m * 1e3:.4f}", f"{s.period_s:.6f}", s.status.code,
                      _multiplier_note(s))
        console.print(t)
    for what, path in (("CSV", csv), ("JSON", out), ("figure", plot), ("figure", floquet_plot)):
        if path:
            written(what, path)
    if failed:
        raise typer.Exit(code=_guard.EXIT_FAILED)


def _compute(params, request: dict, unit, sp, ramp, switch, json_, saved: _BranchFile):
    """The branch of ``continue`` (and, with --switch, the one switched to) with every
    intermediate branch handed to ``saved``; returns (branch, the point switched at or None)."""
    param = request["param"]
    shown = _BranchProgress(param, unit, param == "V" and params.model.speed_positive)
    try:
        br = C.continue_hunting(params, **request, speed=sp, progress=shown, checkpoint=saved, **ramp)
    finally:
        shown.close()
    if "auto_start_failure" in br.stats:
        warn(br.stats["auto_start_failure"])
    if switch is None:
        return br, None
    kind = SWITCH_KINDS[switch]
    located = [s for s in br.points(kind) if s.status.ok]
    if not located:
        warn(f"--switch {switch}: no located {kind.replace('_', ' ')} on the branch ({br.message}); "
             "nothing to switch at (exit code 3)")
        if saved.path is not None:
            saved.write(br)
        if json_:
            print_json(br)
        raise typer.Exit(code=_guard.EXIT_FAILED)
    switched_from = located[0]
    br = C.switch_branch(br, switched_from, checkpoint=saved)
    br.stats["switched_from"] = switched_from.to_dict()
    return br, switched_from


@handle_errors
@with_option_groups
def stability_map_cmd(
    param: str = typer.Option(..., "--param", help="Second parameter, e.g. Kx, conicity, C2."),
    range_: str = typer.Option(..., "--range", help="lo:hi or lo:hi/n of the parameter, SI units (Kx in N/m), e.g. 0.5e6:2e6/7."),
    n: int = typer.Option(7, "--n", help="Number of parameter values (unless --range gives /n)."),
    vmin: float = typer.Option(50.0, "--vmin", help="Lowest speed of each continuation (in --unit)."),
    vmax: float = typer.Option(300.0, "--vmax", help="Highest speed (in --unit)."),
    unit: str = UnitOpt,
    params_spec: ParamsSpec = ParamsSpec(),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Stability map figure (.png/.svg/.pdf)."),
    csv: Optional[Path] = typer.Option(None, "--csv", help="Curves as CSV."),
    force: bool = ForceOpt,
    max_points: Optional[int] = typer.Option(None, "--max-points", help=f"Raise the limit on parameter values (default {MAX_MAP_VALUES})."),
    json_: bool = JsonOpt,
):
    """Stability map: linear (Hopf) and nonlinear (fold-of-cycles) critical speeds over a parameter."""
    import numpy as np

    _guard.check_limit_option(max_points, "--max-points")
    lo, hi, n_range = _parse_range(range_, "--range")
    n = n_range if n_range is not None else n
    if n < 2:
        raise ParameterError(f"--n={n} must be at least 2")
    _guard.check_count(float(n), max_points or MAX_MAP_VALUES, "the number of parameter values")
    v_lo, v_hi = speed_arg(vmin, unit, "--vmin"), speed_arg(vmax, unit, "--vmax")
    if not v_hi > v_lo:
        raise ParameterError(f"--vmax={vmax:g} must be above --vmin={vmin:g}")
    _guard.check_distinct(csv=csv, plot=plot)
    _guard.check_output_file(csv, "--csv", force=force)
    _guard.check_figure(plot, force=force)
    params = params_spec.resolve()
    res = C.stability_map(params, param, np.linspace(lo, hi, n), vmin=v_lo, vmax=v_hi)
    if csv:
        res.to_csv(csv)
    if plot:
        res.plot(plot)
    failed = not res.status.ok
    if failed:
        warn(f"some continuations failed: {res.message} (exit code 3)")
    if json_:
        print_json(res)
        if failed:
            raise typer.Exit(code=_guard.EXIT_FAILED)
        return
    from ..plotting import eng_label, engineering

    t = Table(title=f"Stability map over {eng_label(param)} ({res.status.code})")
    for c in (eng_label(param), "linear critical [km/h]", "nonlinear critical [km/h]", "Hopf type", "status"):
        t.add_column(c, justify="right", overflow="fold")
    for r in res.rows():
        t.add_row(f"{r['value'] * engineering(param)[0]:.4g}", fmt(r["hopf_speed_kmh"], ".3f"), fmt(r["nonlinear_critical_speed_kmh"], ".3f"),
                  r["hopf_type"], r["status"])
    console.print(t)
    for what, path in (("CSV", csv), ("figure", plot)):
        if path:
            written(what, path)
    if failed:
        raise typer.Exit(code=_guard.EXIT_FAILED)


__all__ = [
    "MAX_OVERLAY_POINTS", "MAX_MAP_VALUES", "register", "continue_cmd", "stability_map_cmd",
]
