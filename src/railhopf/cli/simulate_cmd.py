"""The ``simulate`` command: a nonlinear time simulation, its steady amplitude and frequency."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Optional

import typer

from ..errors import ParameterError
from ..results import Status
from ..simulation import IntegratorOptions, simulate
from ..units import normalise_unit
from . import _guard
from ._common import (
    ForceOpt,
    JsonOpt,
    ParamsSpec,
    UnitOpt,
    console,
    err_console,
    fmt,
    handle_errors,
    kv_table,
    params_title,
    print_json,
    sigterm_as_interrupt,
    speed_arg,
    warn,
    with_option_groups,
    written,
)

#: largest |entry| of an initial state accepted on the command line (m, m/s, rad, rad/s): far
#: beyond anything physical, small enough that the integrator's own divergence test ends the run
_MAX_STATE = 1e3
#: an initial lateral displacement above this [m] is most likely millimetres given as metres
_Y0_HINT_M = 0.1

#: wall time [s] after which a progress bar is shown, and the simulated seconds per wall second
#: below which a run is expected to take that long (measured ~500 s/s at 170 km/h; be generous)
_PROGRESS_AFTER_S = 1.0
_EXPECTED_RATE = 150.0


def register(app: typer.Typer) -> None:
    app.command("simulate")(simulate_cmd)


def _check_within_limits(state, model, option: str, hint: str = "") -> None:
    """A start at or beyond a state's divergence limit (a wheelset past the end of its contact
    table, say) would only 'diverge at t = 0': it is refused as bad input."""
    lim = model.limits()
    k = next((k for k, q in enumerate(state) if abs(q) >= lim[k]), None)
    if k is not None:
        st = model.states[k]
        raise ParameterError(f"{option}: {st.name} = {state[k]:g} {st.unit} is at or beyond its limit "
                             f"{lim[k]:g} {st.unit} (where the model ends, e.g. a contact table's last "
                             f"entry); give |{st.name}| < {lim[k]:g} {st.unit}" + (f"; {hint}" if hint else ""))


def _state_text(state, model) -> str:
    """The initial state for the summary: every entry for a small model, the non-zero ones by name
    for a vehicle (66 numbers say nothing at a glance)."""
    if model.dim <= 6:
        return ", ".join(f"{q:g}" for q in state) + f"  ({', '.join(st.unit for st in model.states)})"
    nz = [f"{st.name} = {q:g} {st.unit}" for st, q in zip(model.states, state) if q != 0.0]
    return (", ".join(nz) if nz else "all 0") + (f"; the other {model.dim - len(nz)} states 0" if nz else "")


def _parse_x0(text: str, model) -> tuple:
    """The full state (one number per state, comma separated) or ``name=value`` pairs (the other
    states 0), e.g. ``0.005,0,0,0`` or ``y=0.005,psid=0.1`` for the survey wheelset."""
    labels = ", ".join(s.label for s in model.states)
    parts = [q.strip() for q in str(text).split(",") if q.strip()]
    if parts and all("=" in q for q in parts):
        x = [0.0] * model.dim
        for q in parts:
            name, _, val = q.partition("=")
            try:
                x[model.state_index(name.strip())] = float(val)
            except ValueError as exc:
                raise ParameterError(f"--x0={text!r}: {exc}" if "state" in str(exc) else
                                     f"--x0={text!r}: {val.strip()!r} is not a number") from None
        return tuple(x)
    try:
        vals = [float(v) for v in parts]
    except ValueError:
        vals = []
    if len(vals) != model.dim:
        raise ParameterError(f"--x0={text!r} must be {model.dim} numbers ({labels}) or name=value pairs, e.g. "
                             f"{model.states[0].name}=0.005")
    return tuple(vals)


def _check_state(state, given: str) -> None:
    import math

    if not all(math.isfinite(q) for q in state):
        raise ParameterError(f"{given}: every entry must be a finite number")
    if max(abs(q) for q in state) > _MAX_STATE:
        raise ParameterError(f"{given}: entries above {_MAX_STATE:g} (SI units) are not a vehicle state")


class _LazyProgress:
    """A rich progress bar that only appears once the run has taken more than a second."""

    def __init__(self, total_s: float):
        self.total = total_s
        self.start = time.perf_counter()
        self.bar = None
        self.task = None

    def __call__(self, done_s: float, total_s: float) -> None:
        if self.bar is None and time.perf_counter() - self.start > _PROGRESS_AFTER_S:
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(TextColumn("simulating"), BarColumn(), TextColumn("{task.percentage:>5.1f} %"),
                                TimeRemainingColumn(), console=err_console, transient=True)
            self.bar.start()
            self.task = self.bar.add_task("sim", total=total_s)
        if self.bar is not None:
            self.bar.update(self.task, completed=done_s)

    def close(self):
        if self.bar is not None:
            self.bar.stop()


@handle_errors
@with_option_groups
def simulate_cmd(
    speed: float = typer.Option(..., "--speed", "-v", help="Forward speed (in --unit)."),
    unit: str = UnitOpt,
    duration: float = typer.Option(20.0, "--duration", "-T", help="Simulated time [s]."),
    max_duration: Optional[float] = typer.Option(None, "--max-duration", help=f"Raise the limit on --duration [s] (default {_guard.MAX_DURATION_S:g} s)."),
    max_samples: Optional[float] = typer.Option(None, "--max-samples", help=f"Raise the limit on stored samples (default {_guard.MAX_SAMPLES:g})."),
    y0: Optional[float] = typer.Option(None, "--y0", help="Initial lateral displacement of the (leading) wheelset [m], "
                                       "others zero. Default 0.005."),
    x0: Optional[str] = typer.Option(None, "--x0", help="Initial state: every state comma separated (survey wheelset: "
                                     "y,yd,psi,psid [m, m/s, rad, rad/s]) or name=value pairs, e.g. y=0.005."),
    rtol: float = typer.Option(IntegratorOptions.rtol, "--rtol", help="Relative tolerance [-]."),
    atol: float = typer.Option(IntegratorOptions.atol, "--atol", help="Absolute tolerance [state units: m, m/s, rad, rad/s]."),
    save_dt: float = typer.Option(1e-3, "--save-dt", help="Spacing of the stored samples [s]."),
    method: str = typer.Option(IntegratorOptions.method, "--method",
                               help="Integrator: DOP853 (default) or RK45 (fewer evaluations where a vehicle hunts on "
                                    "a tabulated contact, docs/integrator.md)."),
    no_switching: bool = typer.Option(False, "--no-switching", help="Do not locate the switching surfaces."),
    params_spec: ParamsSpec = ParamsSpec(),
    csv: Optional[Path] = typer.Option(None, "--csv", help="Write the time history as CSV."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write y(t), psi(t) and the phase portrait (.png/.svg/.pdf)."),
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
):
    """Simulate the nonlinear model (default the survey wheelset): time histories, phase portrait, steady
    amplitude and frequency.

    Exit code 3 when the run did not reach the end time (diverged, step cap, step too small)."""
    _guard.check_limit_option(max_duration, "--max-duration")
    _guard.check_limit_option(max_samples, "--max-samples")
    if y0 is not None and x0 is not None:
        raise ParameterError("give either --y0 or --x0, not both")
    v = speed_arg(speed, unit, "--speed")
    _guard.check_duration(duration, max_duration)
    _guard.check_samples(duration, save_dt, max_samples)
    _guard.check_distinct(csv=csv, plot=plot)
    _guard.check_output_file(csv, "--csv", force=force)
    _guard.check_figure(plot, force=force)
    params = params_spec.resolve()
    model = params.model
    # --y0 is the lateral channel (y of the leading wheelset), every other state 0
    state = _parse_x0(x0, model) if x0 is not None else tuple(model.lateral_state(0.005 if y0 is None else float(y0)))
    _check_state(state, f"--x0={x0}" if x0 is not None else f"--y0={y0}")
    y_start = state[model.lateral_index]
    hint = ""
    if abs(y_start) > _Y0_HINT_M:
        clearance = model.grazing_level(params)
        known = f" (the flange clearance is {clearance * 1e3:g} mm)" if clearance == clearance else ""
        hint = (f"y0 = {y_start:g} m is more than {_Y0_HINT_M:g} m{known}: "
                f"lengths are in metres — did you mean {y_start:g} mm = {y_start * 1e-3:g} m?")
    _check_within_limits(state, model, f"--x0={x0}" if x0 is not None else f"--y0={y0}", hint)
    if hint:
        warn(hint)
    opts = IntegratorOptions(rtol=rtol, atol=atol, save_dt=save_dt, switching=not no_switching, method=method)
    progress = _LazyProgress(duration) if duration / _EXPECTED_RATE > _PROGRESS_AFTER_S else None
    try:
        with sigterm_as_interrupt():  # a stopped job keeps its run, as after Ctrl-C
            tr = simulate(params, v, state, duration, options=opts, progress=progress)
    finally:
        if progress is not None:
            progress.close()
    if csv:
        tr.to_csv(csv)
    if plot:
        tr.plot(plot, unit=unit)
    failed = not tr.status.ok
    interrupted = tr.status is Status.INTERRUPTED
    if interrupted:
        warn(f"interrupted at t = {tr.t_end_s:.4g} s of {duration:g} s: the results below"
             f"{' and the files written' if csv or plot else ''} hold what was integrated (exit code 130)")
    elif failed:
        warn(f"the run stopped early: {tr.message} at t = {tr.t_end_s:.4g} s of {duration:g} s (exit code 3)")
    if json_:
        print_json(tr)
        _exit_if(failed, interrupted)
        return
    u = normalise_unit(unit)
    s = tr.summary(0.25)
    rows = [
        ("status", tr.message + ("" if tr.status.ok else f" at t = {tr.t_end_s:.4f} s")),
        ("speed", f"{speed:g} {'km/h' if u == 'kmh' else 'm/s'}"),
        ("initial state", _state_text(state, model)),
        ("simulated", f"{tr.t_end_s - tr.t0_s:g} s of {duration:g} s"),
        ("max |y| (last quarter)", fmt(s["max_abs_lateral_m"] * 1e3, ".4f", "mm")
         + (f"  (flange clearance {model.grazing_level(params) * 1e3:g} mm)"
            if model.grazing_level(params) == model.grazing_level(params) else "")),
        ("max |ψ| (last quarter)", fmt(s["max_abs_yaw_rad"] * 1e3, ".4f", "mrad")),
        ("rms y (last quarter)", fmt(s["rms_lateral_m"] * 1e3, ".4f", "mm")),
        ("frequency", fmt(s["frequency_hz"], ".4f", "Hz")),
        ("converged to a cycle", "yes" if s["converged_cycle"] else "no"),
        ("steps (rejected)", f"{tr.stats.n_accepted} ({tr.stats.n_rejected})"),
        ("RHS evaluations", str(tr.stats.n_rhs)),
        ("switching crossings", str(tr.stats.n_switch)),
    ]
    console.print(kv_table(f"Simulation — {params_title(params)}", rows))
    for what, path in (("CSV", csv), ("figure", plot)):
        if path:
            written(what, path)
    if not failed and not s["converged_cycle"] and s["max_abs_lateral_m"] > 1e-4:
        warn("the motion has not settled on a cycle in the last quarter of the run: the amplitude and frequency "
             "are of a transient; simulate longer (--duration)")
    _exit_if(failed, interrupted)


def _exit_if(failed: bool, interrupted: bool = False) -> None:
    if interrupted:
        raise typer.Exit(code=_guard.EXIT_INTERRUPTED)
    if failed:
        raise typer.Exit(code=_guard.EXIT_FAILED)


__all__ = [
    "register", "simulate_cmd",
]
