"""Option groups (cli/_common.py): options declared once, in a dataclass, and handed to a command
as one value; typer shows them in the command's help where the group stands."""

from __future__ import annotations

import typer
from typer.testing import CliRunner

from railhopf.cli._common import ParamsSpec, with_option_groups

runner = CliRunner()


def _app(got: dict) -> typer.Typer:
    app = typer.Typer(add_completion=False)

    @app.command()
    @with_option_groups
    def cmd(first: int = typer.Option(1, "--first"), spec: ParamsSpec = ParamsSpec(),
            last: bool = typer.Option(False, "--last")):
        got.update(first=first, spec=spec, last=last)

    return app


def test_the_group_reaches_the_command_as_one_value():
    got = {}
    r = runner.invoke(_app(got), ["--first", "2", "--preset", "survey2012", "--set", "Kx=1", "--set", "Ky=2",
                                  "--last"])
    assert r.exit_code == 0, r.output
    spec = got["spec"]
    assert (spec.preset, spec.config, list(spec.set_), spec.variant) == ("survey2012", None, ["Kx=1", "Ky=2"], None)
    assert got["first"] == 2 and got["last"] is True
    runner.invoke(_app(got), [])
    assert got["spec"] == ParamsSpec(set_=None) and got["first"] == 1


def test_the_group_options_stand_in_its_place_in_the_help():
    text = runner.invoke(_app({}), ["--help"]).output
    at = [text.index(flag) for flag in ("--first", "--preset", "--config", "--set", "--variant", "--last")]
    assert at == sorted(at)
