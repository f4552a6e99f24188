"""The ``uq`` command: uncertainty of a critical speed under parameter tolerances.

``--method mc|lhs|sobol|pce`` estimate mean, std, quantiles and P(V < V_op); ``--method
saltelli`` adds first-order and total Sobol' indices (one command for both: the same
tolerance file, quantity, runners and store, and the A/B matrices of the Saltelli design are
themselves a quasi-random sample of the inputs, so the summary keys are the same).
Long runs show a progress bar on stderr; ``--json`` prints only ``result.to_dict()``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional

import typer
from rich.table import Table

from ..errors import ConfigError, ParameterError, closest
from ..execution.store import MANIFEST_FILE
from ..uncertainty.quantities import CS_UQ_METHODS, QUANTITIES, critical_speed_uq
from . import _guard
from ._common import (
    JsonOpt,
    NoProgressOpt,
    PresetOpt,
    SetOpt,
    UnitOpt,
    VariantOpt,
    console,
    err_console,
    fmt,
    handle_errors,
    kv_table,
    overwrite_option,
    params_from_options,
    params_title,
    print_json,
    progress_bar,
    resume_option,
    scheduler_option,
    speed_arg,
    vmax_option,
    vmin_option,
    warn,
    workers_option,
)


def register(app: typer.Typer) -> None:
    app.command("uq")(uq_cmd)


def _plain_errors(func):
    """Bad input as one plain line and exit 2, printed here as text (not rich markup): a TOML
    table name such as [parameters.Kx] in the message would otherwise be taken for a markup tag
    and vanish from the line."""
    import functools

    from rich.text import Text

    from ..errors import RailhopfError

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except (RailhopfError, ValueError) as exc:
            err_console.print(Text.assemble(("error:", "bold red"), " ", " ".join(str(exc).split())),
                              soft_wrap=True)
            raise typer.Exit(code=2) from None

    return wrapper


@handle_errors
@_plain_errors
def uq_cmd(
    config: Path = typer.Option(..., "--config", "-c", help="Tolerances TOML ([parameters.NAME] tables; nominal "
                                "values of '±x %' from the parameter set)."),
    quantity: str = typer.Option("vc", "--quantity", "-q", help="vc (linear) or vnl (nonlinear critical speed)."),
    method: str = typer.Option("mc", "--method", help="mc, lhs, sobol, pce or saltelli (Sobol' indices)."),
    samples: int = typer.Option(256, "--samples", "-n", help="Model runs (saltelli: base count N, N (d+2) runs)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the design, bootstrap and surrogate sample."),
    operating_speed: Optional[float] = typer.Option(None, "--operating-speed", help="Operating speed (in --unit): "
                                                    "report P(V < V_op), the probability of hunting."),
    unit: str = UnitOpt,
    vmin: float = vmin_option("Lowest speed of each sample's search (in --unit)."),
    vmax: float = vmax_option("Highest speed of each sample's search (in --unit)."),
    preset: Optional[str] = PresetOpt,
    params_config: Optional[Path] = typer.Option(None, "--params-config", help="TOML parameter file of the nominal "
                                                 "vehicle (as --config of the other commands)."),
    set_: Optional[List[str]] = SetOpt,
    variant: Optional[str] = VariantOpt,
    scheduler: Optional[str] = scheduler_option("serial (default), threads, processes, or a Dask scheduler "
                                                "tcp://host:port."),
    workers: Optional[int] = workers_option("Local workers (threads / processes)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder of the resumable sample store."),
    resume: bool = resume_option("Continue the run stored in --out."),
    overwrite: bool = overwrite_option("Discard the samples stored in --out."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Histogram and ECDF figure (.png/.svg/.pdf)."),
    no_progress: bool = NoProgressOpt,
    json_: bool = JsonOpt,
):
    """Uncertainty of the critical speed: mean, std, quantiles, P(hunting) and Sobol' indices."""
    if quantity not in QUANTITIES:
        raise ParameterError(f"--quantity={quantity!r} is unknown{closest(quantity, QUANTITIES)}; allowed: "
                             f"{', '.join(QUANTITIES)}")
    if method not in CS_UQ_METHODS:
        raise ParameterError(f"--method={method!r} is unknown{closest(method, CS_UQ_METHODS)}; allowed: "
                             f"{', '.join(CS_UQ_METHODS)}")
    if not config.is_file():
        raise ConfigError(f"--config {str(config)!r}: no such file")
    if resume and out is None:
        raise ParameterError("--resume needs --out DIR (the folder of the stored samples)")
    # outputs checked before any sample is computed: a stored study folder is ours (resumable)
    _guard.check_output_dir(out, "--out", force=overwrite, owned=(MANIFEST_FILE,), resumable=True)
    _guard.check_figure(plot, force=True)
    params = params_from_options(preset, params_config, set_, variant)
    lo, hi = speed_arg(vmin, unit, "--vmin"), speed_arg(vmax, unit, "--vmax")
    if not hi > lo:
        raise ParameterError(f"--vmax={vmax} must be larger than --vmin={vmin}")
    v_op = None if operating_speed is None else speed_arg(operating_speed, unit, "--operating-speed")
    show = not no_progress and not json_ and sys.stderr.isatty()
    with progress_bar(show, f"uq {quantity} ({method})", "samples") as cb:
        res = critical_speed_uq(params, config, quantity=quantity, method=method, n_samples=samples, seed=seed,
                                operating_speed=v_op, vmin=lo, vmax=hi, runner=scheduler, workers=workers,
                                store=out, resume=resume, overwrite=overwrite, progress=cb)
    if plot:
        res.plot(plot)
    if json_:
        print_json(res)
        _fail_unless_ok(res)
        return
    label = "Vc" if quantity == "vc" else "V_nl"
    d = res.to_dict()
    rows = [("status", res.message), ("samples", f"{res.n_samples} ({res.n_failed} failed, excluded)"),
            (f"mean {label}", f"{fmt(d['mean_kmh'], '.3f', 'km/h')}"), (f"std {label}", fmt(d["std_kmh"], ".3f", "km/h")),
            *[(f"{k} % quantile", fmt(v, ".3f", "km/h")) for k, v in d["quantiles"].items()]]
    if d["p_hunting"] is not None:
        ci = d["p_hunting_ci"]
        rows.append((f"P({label} < {fmt(d['operating_speed_kmh'], '.1f', 'km/h')})",
                     f"{d['p_hunting']:.4f}  [{ci['low']:.4f}, {ci['high']:.4f}]"))
    rows.append(("time", f"{res.stats['elapsed_s']:.2f} s ({1e3 * res.stats['time_per_sample_s']:.1f} ms per sample)"))
    for k, w in res.stats.get("warnings", {}).items():
        rows.append(("warnings", f"{w['count']} x {k}, e.g. {w['first']}"))
    console.print(kv_table(f"Uncertainty of {label} — {params_title(params)}", rows))
    if res.sobol is not None:
        t = Table(title=f"Sobol' indices ({res.sobol.method})", title_justify="left")
        for col in ("parameter", "first order", "total"):
            t.add_column(col, justify="left" if col == "parameter" else "right")
        for n in res.sobol.names:
            t.add_row(n, f"{res.sobol.first_order[n]:.4f}", f"{res.sobol.total[n]:.4f}")
        console.print(t)
    if plot:
        console.print(f"figure written to {plot}")
    _fail_unless_ok(res)


def _fail_unless_ok(res):
    """A study with failed samples is computed but not what was asked: a warning and exit 3, with
    --json too (the status is then also in the JSON)."""
    if not res.status.ok:
        warn(f"the uncertainty study ended with {res.message} (exit code {_guard.EXIT_FAILED})")
        raise typer.Exit(code=_guard.EXIT_FAILED)


__all__ = ["register", "uq_cmd"]
