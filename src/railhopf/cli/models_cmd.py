"""``railhopf models``: the models every command can run, with their states and parameters."""

from __future__ import annotations

from typing import Optional

import typer
from rich.table import Table
from rich.text import Text

from ..errors import ParameterError
from ..models import available_models, get_model
from . import _guard
from ._common import (
    JsonOpt,
    UnitOpt,
    console,
    handle_errors,
    kv_table,
    print_json,
    speed_arg,
    warn,
)

__all__ = ["register", "models_cmd"]


def _check(m, preset, v, json_):
    """railhopf models NAME --check: the derivative check's table (or JSON) and its exit code."""
    from ..models import load_preset

    params = load_preset(preset, model=m)
    r = m.check_derivatives(params, v)
    if json_:
        print_json(r)
    else:
        row, col, a, n = r.worst_jacobian
        s, av, nv = r.worst_dfdV
        console.print(kv_table(f"Derivatives of {m.name} at {v:g} m/s", [
            ("status", f"{r.status.code}: {r.message}"),
            ("test states", f"{r.n_states} near the equilibrium, away from the switching surfaces"),
            ("jac, worst entry", f"[{row}, {col}]: {a:.6g} against {n:.6g} (error {r.jacobian_error:.1e} of its row)"),
            ("dfdV, worst entry", f"[{s}]: {av:.6g} against {nv:.6g} (error {r.dfdV_error:.1e} of its row)"),
            ("tolerance", f"{r.tolerance:g} of the row's largest scaled entry"),
        ]))
    if not r.ok:
        warn(f"the derivatives of {m.name} disagree with its right-hand side: {r.message} "
             f"(exit code {_guard.EXIT_FAILED})")
        raise typer.Exit(code=_guard.EXIT_FAILED)


def register(app: typer.Typer) -> None:
    app.command("models")(models_cmd)


@handle_errors
def models_cmd(
    name: Optional[str] = typer.Argument(None, help="Show one model in full (its states, surfaces, parameters)."),
    json_: bool = JsonOpt,
    model: Optional[str] = typer.Option(None, "--model", "-m", help="Same as NAME."),
    check: bool = typer.Option(False, "--check", help="Check the model's jac and dfdV against central differences "
                               "of its rhs at test states near the equilibrium (exit 3 when an entry is wrong)."),
    speed: float = typer.Option(100.0, "--speed", help="With --check: the speed to check at (in --unit)."),
    unit: str = UnitOpt,
    preset: Optional[str] = typer.Option(None, "--preset", "-p", help="With --check: the parameter preset "
                                         "(default: the model's own)."),
):
    """The available models (built-in, registered, installed through the railhopf.models entry
    points), or one model in full; with --check, whether its derivatives are right."""
    name = name or model
    if check:
        if name is None:
            raise ParameterError("--check needs a model: railhopf models NAME --check")
        return _check(get_model(name), preset, speed_arg(speed, unit), json_)
    if name is None:
        models = [get_model(n) for n in available_models()]
        if json_:
            print_json({"models": [m.to_dict() for m in models]})
            return
        t = Table(title="Models (--model NAME)", title_justify="left")
        t.add_column("name", no_wrap=True)
        t.add_column("states", justify="right")
        t.add_column("description")
        for m in models:
            t.add_row(str(m.name), str(m.dim), str(m.description))
        console.print(t)
        return
    m = get_model(name)
    if json_:
        print_json(m.to_dict())
        return
    console.print(Text.assemble((m.name, "bold"), f" — {m.description}"))
    t = Table(title="States", title_justify="left")
    for c in ("#", "name [unit]", "kind", "description"):
        t.add_column(c)
    for k, s in enumerate(m.states):
        t.add_row(str(k), str(s.label), s.kind, str(s.description))
    console.print(t)
    if m.surfaces:
        t = Table(title="Switching surfaces", title_justify="left")
        for c in ("name", "state", "grazing", "meaning"):
            t.add_column(c)
        for s in m.surfaces:
            t.add_row(str(s.name), str(m.states[s.component].name), "yes" if s.grazing else "no",
                      str(s.description))
        console.print(t)
    t = Table(title="Parameters", title_justify="left")
    for c in ("name [unit]", "rule", "default", "description"):
        t.add_column(c)
    for p in m.parameters:
        t.add_row(str(f"{p.name} [{p.unit}]"), p.rule, "—" if p.default is None else f"{p.default:.6g}",
                  str(p.description))
    console.print(t)
    console.print(f"presets: {str(', '.join(sorted(m.presets)) or 'none')}; variants: "
                  f"{str(', '.join(m.variants))}; engine: {m.engine}")
