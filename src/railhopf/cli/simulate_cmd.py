"""The ``simulate`` command: a nonlinear time simulation, its steady amplitude and frequency."""

from __future__ import annotations

import time
from pathlib import Path
from typing import List, Optional

import typer

from ..errors import ParameterError
from ..simulate import IntegratorOptions, simulate
from ..units import normalise_unit
from ._common import (
    ConfigOpt, JsonOpt, PresetOpt, SetOpt, UnitOpt, VariantOpt, console, err_console, fmt, handle_errors, kv_table,
    params_from_options, print_json, speed_arg,
)

#: wall time [s] after which a progress bar is shown, and the simulated seconds per wall second
#: below which a run is expected to take that long (measured ~500 s/s at 170 km/h; be generous)
_PROGRESS_AFTER_S = 1.0
_EXPECTED_RATE = 150.0


def register(app: typer.Typer) -> None:
    app.command("simulate")(simulate_cmd)


def _parse_x0(text: str) -> tuple[float, float, float, float]:
    try:
        vals = [float(v) for v in str(text).split(",")]
    except ValueError:
        vals = []
    if len(vals) != 4:
        raise ParameterError(f"--x0={text!r} must be four numbers y,yd,psi,psid (m, m/s, rad, rad/s), e.g. 0.005,0,0,0")
    return tuple(vals)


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
def simulate_cmd(
    speed: float = typer.Option(..., "--speed", "-v", help="Forward speed (in --unit)."),
    unit: str = UnitOpt,
    duration: float = typer.Option(20.0, "--duration", "-T", help="Simulated time [s]."),
    y0: Optional[float] = typer.Option(None, "--y0", help="Initial lateral displacement [m] (others zero). Default 0.005."),
    x0: Optional[str] = typer.Option(None, "--x0", help="Initial state y,yd,psi,psid [m, m/s, rad, rad/s]."),
    rtol: float = typer.Option(IntegratorOptions.rtol, "--rtol", help="Relative tolerance."),
    atol: float = typer.Option(IntegratorOptions.atol, "--atol", help="Absolute tolerance."),
    save_dt: float = typer.Option(1e-3, "--save-dt", help="Spacing of the stored samples [s]."),
    no_switching: bool = typer.Option(False, "--no-switching", help="Do not locate the switching surfaces."),
    preset: Optional[str] = PresetOpt,
    config: Optional[Path] = ConfigOpt,
    set_: Optional[List[str]] = SetOpt,
    variant: Optional[str] = VariantOpt,
    csv: Optional[Path] = typer.Option(None, "--csv", help="Write the time history as CSV."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write y(t), psi(t) and the phase portrait (.png/.svg/.pdf)."),
    json_: bool = JsonOpt,
):
    """Simulate the nonlinear wheelset: time histories, phase portrait, steady amplitude and frequency."""
    params = params_from_options(preset, config, set_, variant)
    if y0 is not None and x0 is not None:
        raise ParameterError("give either --y0 or --x0, not both")
    state = _parse_x0(x0) if x0 is not None else (0.005 if y0 is None else float(y0), 0.0, 0.0, 0.0)
    v = speed_arg(speed, unit, "--speed")
    opts = IntegratorOptions(rtol=rtol, atol=atol, save_dt=save_dt, switching=not no_switching)
    progress = _LazyProgress(duration) if duration / _EXPECTED_RATE > _PROGRESS_AFTER_S else None
    try:
        tr = simulate(params, v, state, duration, options=opts, progress=progress)
    finally:
        if progress is not None:
            progress.close()
    if csv:
        tr.to_csv(csv)
    if plot:
        tr.plot(plot)
    if json_:
        print_json(tr)
        return
    u = normalise_unit(unit)
    s = tr.summary(0.25)
    rows = [
        ("status", tr.message + ("" if tr.status.ok else f" at t = {tr.t_end_s:.4f} s")),
        ("speed", f"{speed:g} {'km/h' if u == 'kmh' else 'm/s'}"),
        ("initial state", ", ".join(f"{q:g}" for q in state) + "  (m, m/s, rad, rad/s)"),
        ("simulated", f"{tr.t_end_s - tr.t0_s:g} s of {duration:g} s"),
        ("max |y| (last quarter)", fmt(s["max_abs_y_m"] * 1e3, ".4f", "mm") + f"  (flange clearance {params.delta * 1e3:g} mm)"),
        ("max |ψ| (last quarter)", fmt(s["max_abs_psi_rad"] * 1e3, ".4f", "mrad")),
        ("rms y (last quarter)", fmt(s["rms_y_m"] * 1e3, ".4f", "mm")),
        ("frequency", fmt(s["frequency_hz"], ".4f", "Hz")),
        ("converged to a cycle", "yes" if s["converged_cycle"] else "no"),
        ("steps (rejected)", f"{tr.stats.n_accepted} ({tr.stats.n_rejected})"),
        ("RHS evaluations", str(tr.stats.n_rhs)),
        ("switching crossings", str(tr.stats.n_switch)),
    ]
    console.print(kv_table(f"Simulation — {params.source or 'custom parameters'} ({params.variant})", rows))
    for what, path in (("CSV", csv), ("figure", plot)):
        if path:
            console.print(f"{what} written to {path}")
