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

#: every command in the order ``railhopf --help`` lists it, with the first paragraph of its help:
#: the root help is rendered from this table (in ~0.1 s) without importing the command modules
#: and the numerical layers under them (~2 s). A test keeps it equal to the registered commands.
COMMANDS = (
    ('critical-speed', 'Linear critical speed (Hopf point of the centred run), hunting frequency and wavelength;\nwith --nonlinear also the nonlinear critical speed (the lowest speed at which hunting persists).'),
    ('eigen', 'Eigenvalues of the linearised model vs speed (root locus); the table follows the mode that\ncrosses at the linear critical speed (the hunting mode) when that speed is in range.'),
    ('calibrate', 'Value of one parameter that gives a target linear critical speed.'),
    ('params', 'The resolved parameter set with units and provenance (of the --model, default survey-wheelset).'),
    ('simulate', 'Simulate the nonlinear model (default the survey wheelset): time histories, phase portrait, steady\namplitude and frequency.'),
    ('bifurcation', 'Bifurcation diagram by simulation (attractor following up and/or down in speed).'),
    ('ramp', 'Ramp method: one run with the speed decreasing linearly; where does hunting die out?'),
    ('study', 'Parameter study: one bifurcation diagram per value, in one figure, plus a table.'),
    ('amplitude-map', 'Hunting amplitude over (speed, parameter) from brute force, with the linear Vc curve.'),
    ('critical-speed-map', 'Linear critical speed over a grid of two parameters (eigenvalues only; contour plot).'),
    ('continue', 'Branch of hunting limit cycles (pseudo-arclength continuation): folds, grazing, Hopf type.'),
    ('stability-map', 'Stability map: linear (Hopf) and nonlinear (fold-of-cycles) critical speeds over a parameter.'),
    ('averaging', 'Limit cycles near the critical speed by Bogoliubov–Mitropolsky averaging (survey eqs 10–17).'),
    ('reproduce', 'Reproduce the survey: critical speeds, diagrams, studies, continuation, claims table and report.html.'),
    ('models', 'The available models (built-in, registered, installed through the railhopf.models entry\npoints), or one model in full; with --check, whether its derivatives are right.'),
    ('sensitivity', 'Elasticities d ln V / d ln p of the critical speeds, exact (Hopf condition; fold of cycles).'),
    ('uq', "Uncertainty of the critical speed: mean, std, quantiles, P(hunting) and Sobol' indices."),
    ('assess', 'Running-stability dossier: Vc, mode shape, damping, V_nl (attractors), elasticities, tolerances, verdict.'),
    ('conicity', 'Equivalent conicity (EN 15302) at 1 ... 7 mm of a wheelset on a track, and its contact jumps.'),
    ('contact-table', 'Contact-geometry table of a wheelset on a track (rigid contact, Hertz, Kalker) versus y.'),
)


def root_help() -> str:
    """``railhopf --help`` as the full application prints it, from ``COMMANDS`` and stand-in
    commands (typer's own formatting, so the text cannot differ)."""
    import typer
    import typer.main

    from ._guard import EXIT_CODES_HELP

    app = typer.Typer(name="railhopf", help=HELP + "\n\n" + EXIT_CODES_HELP, add_completion=False,
                      rich_markup_mode=None)

    @app.callback()
    def _root(version: bool = typer.Option(False, "--version", help="Print the version and exit.")):
        pass

    for name, text in COMMANDS:
        app.command(name, help=text)(lambda: None)
    group = typer.main.get_command(app)
    return group.get_help(group.make_context("railhopf", ["--help"], resilient_parsing=True))


def _version(value: bool):
    if value:
        import typer

        from .._version import __version__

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
        from .._version import __version__

        print(f"railhopf {__version__}")
        return
    if sys.argv[1:] == ["--help"]:  # so is the list of commands
        print(root_help())
        return
    if not sys.argv[1:]:  # as the application does: the help on stderr, exit code 2
        print(root_help(), file=sys.stderr)
        raise SystemExit(2)
    __getattr__("app")()


__all__ = ["app", "main", "COMMAND_MODULES", "COMMANDS", "root_help"]
