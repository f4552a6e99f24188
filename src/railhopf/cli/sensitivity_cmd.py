"""The ``sensitivity`` command: exact local sensitivities (elasticities) of Vc and V_nl."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from .. import sensitivity as S
from ..errors import ParameterError, closest
from . import _guard
from ._common import (
    JsonOpt,
    ParamsSpec,
    UnitOpt,
    console,
    fmt,
    handle_errors,
    params_title,
    print_json,
    speed_arg,
    vmax_option,
    vmin_option,
    warn,
    with_option_groups,
)

QUANTITY_CHOICES = ("vc", "vnl", "both")


def register(app: typer.Typer) -> None:
    app.command("sensitivity")(sensitivity_cmd)


def _plot_paths(path: Path, quantities) -> dict:
    if len(quantities) == 1:
        return {quantities[0]: path}
    return {q: path.with_name(f"{path.stem}_{q}{path.suffix}") for q in quantities}


@handle_errors
@with_option_groups
def sensitivity_cmd(
    params_spec: ParamsSpec = ParamsSpec(),
    quantity: str = typer.Option("vc", "--quantity", "-q", help="vc (linear), vnl (nonlinear) or both."),
    params_: str = typer.Option("all", "--params", help="'all' or a comma list of parameter names, e.g. Kx,Cy."),
    vmin: float = vmin_option("Lowest speed of the search / branch (in --unit)."),
    vmax: float = vmax_option("Highest speed of the search / branch (in --unit)."),
    unit: str = UnitOpt,
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the tornado chart (.png/.svg/.pdf); with "
                                        "--quantity both, NAME_vc.EXT and NAME_vnl.EXT."),
    top: int = typer.Option(12, "--top", help="Rows of the table and bars of the chart (largest |elasticity|)."),
    json_: bool = JsonOpt,
):
    """Elasticities d ln V / d ln p of the critical speeds, exact (Hopf condition; fold of cycles)."""
    if quantity not in QUANTITY_CHOICES:
        raise ParameterError(f"--quantity={quantity!r} is unknown{closest(quantity, QUANTITY_CHOICES)}; allowed: "
                             f"{', '.join(QUANTITY_CHOICES)}")
    params = params_spec.resolve()
    names = S.check_names(params, params_)
    lo, hi = speed_arg(vmin, unit, "--vmin"), speed_arg(vmax, unit, "--vmax")
    if not hi > lo:
        raise ParameterError(f"--vmax={vmax} must be larger than --vmin={vmin}")
    quantities = ("vc", "vnl") if quantity == "both" else (quantity,)
    for path in (_plot_paths(plot, quantities).values() if plot else ()):
        _guard.check_figure(path, force=True)  # a path that cannot be written is refused before the work
    results = {q: S.sensitivity(params, q, names, vmin=lo, vmax=hi) for q in quantities}
    if plot:
        for q, path in _plot_paths(plot, quantities).items():
            if results[q].status.ok:
                results[q].plot(path, top=top)
    if json_:
        if len(quantities) == 1:
            print_json(results[quantities[0]])
        else:
            print_json({"quantity": "both", **{q: r.to_dict() for q, r in results.items()}})
        return
    for q, r in results.items():
        label = "Vc (linear)" if q == "vc" else "V_nl (nonlinear)"
        if not r.status.ok:
            console.print(f"{label}: {r.message}")
            continue
        t = Table(title=f"{label} = {fmt(r.value_kmh, '.4f', 'km/h')} — {params_title(params)}",
                  title_justify="left")
        for col in ("parameter", "value", "unit", "dV/dp [(km/h)/unit]", "elasticity"):
            t.add_column(col, justify="left" if col in ("parameter", "unit") else "right")
        for row in r.ranked()[:top]:
            t.add_row(row["name"], f"{row['value']:.6g}", row["unit"], f"{row['derivative_kmh']:.4g}",
                      f"{row['elasticity']:+.4f}")
        console.print(t)
    if plot:
        for path in _plot_paths(plot, quantities).values():
            console.print(f"figure written to {path}")
    failed = [q for q, r in results.items() if not r.status.ok]
    if failed:
        warn(f"no sensitivity for {', '.join(failed)}: {results[failed[0]].message} (exit code {_guard.EXIT_FAILED})")
        raise typer.Exit(code=_guard.EXIT_FAILED)


__all__ = ["register", "sensitivity_cmd", "QUANTITY_CHOICES"]
