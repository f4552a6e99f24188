"""The ``railhopf`` command line (typer + rich). Each command lives in its own module and only
calls the public API; see ``_common`` for the shared options and error rendering."""

from __future__ import annotations

import sys

# one module per group of commands; each defines register(app)
COMMAND_MODULES = (
    "linear_cmds",        # critical-speed, eigen, calibrate, params
    "simulate_cmd",       # simulate
    "sweep_cmds",         # bifurcation, ramp, study, amplitude-map
    "continuation_cmds",  # continue, stability-map
    "averaging_cmd",      # averaging
    "reproduce_cmd",      # reproduce
    "models_cmd",         # models
    "sensitivity_cmd",    # sensitivity
    "uq_cmd",             # uq
    "assess_cmd",         # assess
    "profiles_cmd",       # conicity, contact-table
)

HELP = "Hunting of railway vehicles: critical speeds, limit cycles and bifurcations."


def _version(value: bool):
    if value:
        import typer

        from .. import __version__

        typer.echo(f"railhopf {__version__}")
        raise typer.Exit()


def _build_app():
    """The typer application with every command registered. Built on first use: the command
    modules import the numerical layers (numpy, scipy, numba: ~2 s), which `railhopf --version`
    does not need."""
    import importlib

    import typer

    from ._common import with_model_option
    from ._guard import EXIT_CODES_HELP

    app = typer.Typer(
        name="railhopf",
        help=HELP + "\n\n" + EXIT_CODES_HELP,
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        # help texts are printed as written: units in brackets ('[s]', '[m]') are not rich markup
        rich_markup_mode=None,
    )

    @app.callback()
    def _root(version: bool = typer.Option(False, "--version", help="Print the version and exit.",
                                           callback=_version, is_eager=True)):
        """Hunting of railway vehicles: critical speeds, limit cycles and bifurcations."""

    from ..compiled import engines
    from ._common import err_console

    # a first compilation takes about a minute with nothing else on the screen: a person at a
    # terminal is told so, once (piped or captured output stays as it is)
    engines.compile_notice = lambda text: err_console.print(f"railhopf: {text} ...") if sys.stderr.isatty() else None
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(app)
    # every command takes --model (one place, instead of a declaration in each command)
    for cmd in app.registered_commands:
        cmd.callback = with_model_option(cmd.callback)
    return app


def __getattr__(name):
    if name == "app":
        app = _build_app()
        globals()["app"] = app
        return app
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main():  # console-script entry point
    if sys.argv[1:] == ["--version"]:  # answered before the numerical layers are imported
        from .. import __version__

        print(f"railhopf {__version__}")
        return
    __getattr__("app")()


__all__ = ["app", "main", "COMMAND_MODULES"]
