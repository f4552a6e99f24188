"""Shared pieces of every ``railhopf`` command: parameter options, speed parsing, output, errors.

Commands are thin: parse options, call the public API, print ``result.to_dict()`` with --json
or a rich table otherwise. Bad input (any RailhopfError / ValueError from the API) is shown as a
one-line error with exit code 2, never a traceback.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import functools
import inspect
import json
import math
import os
import re
import signal
import sys
import warnings
from pathlib import Path
from typing import List, Optional, get_type_hints

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
from rich.table import Table
from rich.text import Text

from ..errors import ParameterError, RailhopfError
from ..models.params import resolve_params
from ..results import to_jsonable
from ..units import from_ms, normalise_unit, to_ms

# markup and emoji codes are off everywhere: a value the user typed ('260:100:2', '[params]',
# '[s]') is printed exactly as written; styles are applied with Text objects, never markup
console = Console(highlight=False, markup=False, emoji=False)
err_console = Console(stderr=True, highlight=False, markup=False, emoji=False)

# --- option declarations reused by every command (same names everywhere) -------------------
ModelOpt = typer.Option(None, "--model", "-m", help="Model: a name from 'railhopf models' or package.module:ATTRIBUTE "
                        "(default survey-wheelset).")
PresetOpt = typer.Option(None, "--preset", "-p", help="Built-in parameter preset of the model (default: the model's "
                         "own default preset, or its parameters' defaults; 'railhopf models NAME' lists them).")
ConfigOpt = typer.Option(None, "--config", "-c", help="TOML parameter file (may name a base preset).")
SetOpt = typer.Option(None, "--set", "-s", help="Override a parameter in SI units, e.g. --set Kx=1.2e6 (N/m; repeatable).")
VariantOpt = typer.Option(None, "--variant", help="Model variant, for a model that has several (the survey "
                          "wheelset: gyroscopic, the default, or yang-ahmadian; 'railhopf models NAME' lists them).")
JsonOpt = typer.Option(False, "--json", help="Print the result as JSON (result.to_dict()).")
UnitOpt = typer.Option("kmh", "--unit", "-u", help="Unit of the speeds given: kmh (km/h) or ms (m/s).")
ForceOpt = typer.Option(False, "--force", help="Overwrite output files that already exist.")
MaxPointsOpt = typer.Option(None, "--max-points", help="Raise the limit on the number of grid points.")
NoProgressOpt = typer.Option(False, "--no-progress", help="Do not show the progress bar.")

RANGE_HELP = "start:stop:step, start:stop/n (n values) or a,b,c"


# --- options with one declaration and a help text of each command's own ----------------------
def vmin_option(help: str, default: float = 5.0):
    """--vmin: the lowest speed searched (in --unit; default 5, the whole range the searches cover)."""
    return typer.Option(default, "--vmin", help=help)


def vmax_option(help: str, default: float = 720.0):
    """--vmax: the highest speed searched (in --unit; default 720)."""
    return typer.Option(default, "--vmax", help=help)


def scheduler_option(help: str):
    """--scheduler: where the runs go (railhopf.execution.runners: serial, threads, processes or a
    Dask tcp://host:port)."""
    return typer.Option(None, "--scheduler", help=help)


def workers_option(help: str):
    """--workers: the size of the local pool of --scheduler."""
    return typer.Option(None, "--workers", help=help)


def resume_option(help: str):
    """--resume: continue the run stored in --out."""
    return typer.Option(False, "--resume", help=help)


def overwrite_option(help: str):
    """--overwrite: discard what --out holds."""
    return typer.Option(False, "--overwrite", help=help)


# --- option groups: several options declared once, handed to a command as one value ----------
def option(opt, default=None):
    """A field of an option group: its value when the option is not given, and the typer option."""
    return dataclasses.field(default=default, metadata={"option": opt})


def with_option_groups(func):
    """Let a command take an option group (a dataclass of :func:`option` fields, such as
    :class:`ParamsSpec`) as one parameter: typer sees the group's options in its place, in the
    order of the fields, and the command receives the dataclass."""
    sig = inspect.signature(func)
    hints = get_type_hints(func)
    params, groups = [], {}
    for p in sig.parameters.values():
        cls = hints.get(p.name)
        if isinstance(cls, type) and dataclasses.is_dataclass(cls):
            types = get_type_hints(cls)
            fields = dataclasses.fields(cls)
            params += [inspect.Parameter(f.name, p.kind, default=f.metadata["option"], annotation=types[f.name])
                       for f in fields]
            groups[p.name] = (cls, [f.name for f in fields])
        else:
            params.append(p.replace(annotation=hints.get(p.name, p.annotation)))

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        for name, (cls, names) in groups.items():
            given = {n: kwargs.pop(n) for n in names if n in kwargs}
            if name not in kwargs:  # a caller may hand the group itself
                kwargs[name] = cls(**given)
        return func(*args, **kwargs)

    wrapper.__signature__ = sig.replace(parameters=params)
    wrapper.__annotations__ = {p.name: p.annotation for p in params}
    return wrapper


@dataclasses.dataclass(frozen=True)
class ParamsSpec:
    """The parameter set a command runs on, as --preset, --config, --set and --variant give it
    (with the --model, --radius and --cant that every command takes)."""

    preset: Optional[str] = option(PresetOpt)
    config: Optional[Path] = option(ConfigOpt)
    set_: Optional[List[str]] = option(SetOpt)
    variant: Optional[str] = option(VariantOpt)

    def resolve(self):
        """The parameter set (``railhopf.models.params.resolve_params``)."""
        return params_from_options(self.preset, self.config, self.set_, self.variant)


@contextlib.contextmanager
def progress_bar(enabled: bool, what: str, items: str = "points"):
    """A rich progress bar on stderr (done / total ``items``, elapsed, ETA); yields the
    ``progress(done, total)`` callback, or None when not ``enabled``. SIGTERM stops the run as
    Ctrl-C does (:func:`sigterm_as_interrupt`): runners cancel their queued work and a stored
    run keeps what it finished."""
    with sigterm_as_interrupt():
        if not enabled:
            yield None
            return
        bar = Progress(TextColumn("{task.description}", markup=False), BarColumn(), MofNCompleteColumn(),
                       TextColumn(items), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                       console=err_console, transient=False)
        with bar:
            task = bar.add_task(what, total=None)
            yield lambda done, total: bar.update(task, completed=done, total=total)


#: the --model of the command being run (set by with_model_option, read by params_from_options)
CURRENT_MODEL: contextvars.ContextVar = contextvars.ContextVar("railhopf_cli_model", default=None)


RadiusOpt = typer.Option(None, "--radius", help="Curve radius [m] of the track (a vehicle model; 0 = straight "
                         "track, the default). The curve's centre is on the -y side.")
CantOpt = typer.Option(None, "--cant", help="Track cant [rad] (a vehicle model; e.g. 0.0734 = 110 mm on the "
                       "standard gauge).")
CURRENT_TRACK: contextvars.ContextVar = contextvars.ContextVar("railhopf_track", default=(None, None))
#: the --unit of the command being run ("kmh" or "ms"; set by with_model_option)
CURRENT_UNIT: contextvars.ContextVar = contextvars.ContextVar("railhopf_unit", default="kmh")

_NUM = r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
_KMH = re.compile(rf"(?<![\w.])({_NUM}) ?km/h(/s)?(?![\w/])")
#: a range written once with its unit, "3.6-720 km/h", "100 to 200 km/h"
_KMH_RANGE = re.compile(rf"(?<![\w.])({_NUM})( ?(?:-|–|to|\.\.) ?)({_NUM}) ?km/h(?![\w/])")


def in_unit(text: str) -> str:
    """A message of the API (which speaks km/h, the survey's unit) in the command's --unit: under
    ``--unit ms`` every "<number> km/h" becomes m/s and "<number> km/h/s" m/s^2, with the
    number's significant digits (at least 3: 3.6 is not a power of ten)."""
    if CURRENT_UNIT.get() != "ms" or "km/h" not in text:
        return text

    def ms(number: str) -> str:
        mantissa = number.lower().split("e")[0].lstrip("+-").replace(".", "").lstrip("0")
        return f"{float(number) / 3.6:.{max(3, len(mantissa))}g}"

    text = _KMH_RANGE.sub(lambda m: f"{ms(m.group(1))}{m.group(2)}{ms(m.group(3))} m/s", text)
    return _KMH.sub(lambda m: f"{ms(m.group(1))} {'m/s^2' if m.group(2) else 'm/s'}", text)


def with_model_option(func):
    """Give a command the ``--model`` option, and the track options ``--radius``/``--cant`` when it
    resolves parameters (applied to every command at registration, so that no command has to
    declare them); ``params_from_options`` then resolves parameters of that model on that track."""
    sig = inspect.signature(func)
    if "model" in sig.parameters:
        return func
    extra = [inspect.Parameter("model", inspect.Parameter.KEYWORD_ONLY, default=ModelOpt, annotation=Optional[str])]
    track = "preset" in sig.parameters
    if track:
        extra += [inspect.Parameter("radius", inspect.Parameter.KEYWORD_ONLY, default=RadiusOpt,
                                    annotation=Optional[float]),
                  inspect.Parameter("cant", inspect.Parameter.KEYWORD_ONLY, default=CantOpt,
                                    annotation=Optional[float])]

    @functools.wraps(func)
    def wrapper(*args, model: Optional[str] = None, radius: Optional[float] = None, cant: Optional[float] = None,
                **kwargs):
        token = CURRENT_MODEL.set(model)
        ttoken = CURRENT_TRACK.set((radius, cant))
        try:
            unit = normalise_unit(kwargs["unit"]) if isinstance(kwargs.get("unit"), str) else "kmh"
        except ParameterError:  # the command's own check says so, in km/h
            unit = "kmh"
        utoken = CURRENT_UNIT.set(unit)
        try:
            return func(*args, **kwargs)
        finally:
            CURRENT_MODEL.reset(token)
            CURRENT_TRACK.reset(ttoken)
            CURRENT_UNIT.reset(utoken)

    wrapper.__signature__ = sig.replace(parameters=[*sig.parameters.values(), *extra])
    return wrapper


def _track_overrides(params) -> dict:
    """curve_radius / cant from --radius / --cant, checked against the model."""
    radius, cant = CURRENT_TRACK.get()
    if radius is None and cant is None:
        return {}
    model = params.model
    if "curve_radius" not in model.parameter_names:
        raise ParameterError(f"--radius/--cant: model {model.name!r} has no track (the vehicles built from a "
                             "description have: see 'railhopf models')")
    out = {}
    if radius is not None:
        if not (math.isfinite(radius) and radius >= 0):
            raise ParameterError(f"--radius {radius!r} is not allowed: a curve radius is a finite number >= 0 m "
                                 "(0 = straight track)")
        if 0 < radius < 50:
            raise ParameterError(f"--radius {radius:g} m is not a railway curve: give a radius >= 50 m (or 0 for "
                                 "straight track)")
        out["curve_radius"] = float(radius)
    if cant is not None:
        if not (math.isfinite(cant) and abs(cant) < 0.2):
            raise ParameterError(f"--cant {cant!r} is not allowed: a track cant is an angle in rad with |cant| < 0.2 "
                                 "(0.0734 rad is 110 mm on the standard gauge)")
        # the radius of --radius, else of the parameter set (a --config may give a curve)
        if cant != 0 and not out.get("curve_radius", params.curve_radius):
            raise ParameterError(f"--cant {cant:g} rad needs a curve: on straight track (curve radius 0) a cant only "
                                 "tilts the track sideways; give --radius (e.g. --radius 1600)")
        out["cant"] = float(cant)
    return out


def params_from_options(preset: Optional[str], config: Optional[Path], sets: Optional[List[str]], variant: Optional[str]):
    if config is not None:
        from ._guard import check_input_file

        check_input_file(config, "--config")
    params = resolve_params(preset=preset, config=config, overrides=sets or (), variant=variant,
                            model=CURRENT_MODEL.get())
    track = _track_overrides(params)
    return params.replace(**track) if track else params


def parse_range(text: str, name: str, limit: float | None = None, what: str = "values",
                option: str = "--max-points") -> np.ndarray:
    """One range syntax everywhere: 'start:stop:step' (stop included when on the grid),
    'start:stop/n' (n values, both ends included) or 'a,b,c'. The count is checked against
    ``limit`` before anything is allocated."""
    from ._guard import check_count

    text = str(text).strip()
    bad = ParameterError(f"{name}={text!r} is not a list of {what}: use {RANGE_HELP} (e.g. 100:260:2 or 100:260/81)")
    try:
        if ":" in text:
            head, sep, count = text.partition("/")
            parts = [float(x) for x in head.split(":")]
            if sep:
                if len(parts) != 2:
                    raise bad
                n = float(count)
                if not (n >= 1 and n == int(n)):
                    raise ParameterError(f"{name}={text!r}: the count after '/' must be an integer >= 1")
            elif len(parts) != 3:
                raise bad
        else:
            vals = np.array([float(x) for x in text.split(",") if x.strip()])
            if vals.size == 0:
                raise ParameterError(f"{name}={text!r} gives no {what}")
            check_count(float(vals.size), limit, f"{name}: the number of {what}", option)
    except ValueError as exc:
        if isinstance(exc, ParameterError):
            raise
        raise bad from None
    if ":" in text:
        if not all(np.isfinite(parts)):
            raise ParameterError(f"{name}={text!r}: start, stop and step must be finite numbers")
        if sep:
            a, b = parts
            if not b >= a:
                raise ParameterError(f"{name}={text!r}: need start <= stop (start:stop/n)")
            check_count(n, limit, f"{name}={text}: the number of {what}", option)
            vals = np.linspace(a, b, int(n)) if n > 1 else np.array([a])
        else:
            a, b, h = parts
            if not h > 0 or not b >= a:
                raise ParameterError(f"{name}={text!r}: need start <= stop and step > 0 (start:stop:step)")
            q = (b - a) / h
            nf = math.floor(q + 1e-9) + 1.0 if math.isfinite(q) else q
            hint = (f"; for {parts[2]:g} values write {parts[0]:g}:{parts[1]:g}/{parts[2]:g}"
                    if h == int(h) and nf > 1e4 else "")
            try:
                check_count(nf, limit, f"{name}={text}: the number of {what}", option)
            except ParameterError as exc:
                raise ParameterError(str(exc) + hint) from None
            vals = a + h * np.arange(int(nf))
    if not np.all(np.isfinite(vals)):
        raise ParameterError(f"{name}={text!r} must give finite numbers")
    return vals


def parse_speeds(text: str, unit: str, name: str = "--speeds", limit: float | None = None) -> np.ndarray:
    """Speeds in ``unit`` (see :func:`parse_range`) -> m/s; each finite, > 0 and at most 3600 km/h."""
    from ._guard import MAX_SPEED_MS, MIN_SPEED_MS

    unit = normalise_unit(unit)
    vals = parse_range(text, name, limit, "speeds")
    if np.any(vals <= 0):
        raise ParameterError(f"{name}={str(text).strip()!r}: every speed must be finite and > 0")
    ms = to_ms(vals, unit)
    if np.any(ms < MIN_SPEED_MS):
        raise ParameterError(f"{name}={str(text).strip()!r}: speeds below {MIN_SPEED_MS * 3.6:g} km/h are not allowed "
                             "(the creep forces scale with 1/V)")
    if np.any(ms > MAX_SPEED_MS):
        raise ParameterError(f"{name}={str(text).strip()!r}: speeds above {MAX_SPEED_MS * 3.6:g} km/h "
                             f"({MAX_SPEED_MS:g} m/s) are not allowed")
    return ms


def threshold_arg(value, name: str = "--threshold") -> float | None:
    """A hunting amplitude [m] given on the command line (None: the default); the error names it."""
    if value is not None and not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{name}={value!r} m is not allowed: a hunting amplitude is a finite number > 0 m "
                             "(e.g. 1e-3 for 1 mm)")
    return value


def speed_arg(value, unit: str, name: str = "--speed") -> float:
    """A speed given on the command line in ``unit`` -> m/s; the error names it as the user typed it."""
    from ._guard import MAX_SPEED_MS, MIN_SPEED_MS

    unit = normalise_unit(unit)
    label = "km/h" if unit == "kmh" else "m/s"
    if value is None or not np.isfinite(value) or value <= 0:
        raise ParameterError(f"{name}={value} {label} is not allowed: a speed must be finite and > 0")
    v = float(to_ms(value, unit))
    if v < MIN_SPEED_MS:
        raise ParameterError(f"{name}={value:g} {label} is not allowed: at least {from_ms(MIN_SPEED_MS, unit):g} {label} "
                             "(the creep forces scale with 1/V)")
    if v > MAX_SPEED_MS:
        raise ParameterError(f"{name}={value:g} {label} is not allowed: at most {from_ms(MAX_SPEED_MS, unit):g} {label}")
    return v


def parse_values(text: str, name: str = "--values", limit: float | None = None) -> np.ndarray:
    """Parameter values (SI): 'a,b,c', 'start:stop:step' or 'start:stop/n' -> float array."""
    return parse_range(text, name, limit, "values")


def warn(message: str) -> None:
    """A caveat of a result, on stderr, one line (not only in the JSON)."""
    err_console.print(Text.assemble(("warning: ", "bold yellow"), in_unit(str(message))), soft_wrap=True)


def written(what: str, path) -> None:
    console.print(f"{what} written to {path}")


def print_json(obj) -> None:
    data = obj.to_dict() if hasattr(obj, "to_dict") else to_jsonable(obj)
    sys.stdout.write(json.dumps(data, indent=2, allow_nan=False) + "\n")


def kv_table(title: str, rows: list[tuple[str, str]]) -> Table:
    t = Table(title=in_unit(title), show_header=False, title_justify="left")
    t.add_column("quantity", style="bold")
    t.add_column("value")
    for k, v in rows:
        t.add_row(k, in_unit(v) if isinstance(v, str) else v)
    return t


def fmt(x, spec=".4f", unit="") -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "—"
    return f"{x:{spec}}{(' ' + unit) if unit else ''}"


def params_title(params) -> str:
    """What a table title says of the parameters: the model, the preset (or 'custom parameters')
    and, for a model with variants, the variant."""
    model = params.model
    variant = f" ({params.variant})" if len(model.variants) > 1 else ""
    return f"{model.name}, {params.source or 'custom parameters'}{variant}"


def is_interrupt(exc: BaseException) -> bool:
    """Ctrl-C (or SIGTERM under :func:`sigterm_as_interrupt`): a KeyboardInterrupt, or the
    SystemError CPython reports for one that compiled code returned with -- wrapped once per
    compiled frame it crossed (a vehicle's flow: three), so the whole chain is searched."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        if not isinstance(exc, SystemError):
            return False
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


@contextlib.contextmanager
def sigterm_as_interrupt():
    """SIGTERM (a job scheduler's stop, ``kill``) raises KeyboardInterrupt as Ctrl-C does, so that
    a long run ends the way Ctrl-C ends it: runners cancel their queued work, and what was
    computed is kept."""
    def on_term(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, on_term)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def handle_errors(func):
    """Turn bad input into a one-line message and exit code 2 (no traceback); a file-system error
    names the path; Ctrl-C exits 130. An unexpected exception is one line too (exit 1), with the
    traceback only when RAILHOPF_DEBUG=1."""
    from ._guard import EXIT_BAD_INPUT, EXIT_INTERRUPTED

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _show_warning
                return func(*args, **kwargs)
        except (typer.Exit, typer.Abort, SystemExit):
            raise
        except (RailhopfError, ValueError) as exc:
            _error_line("error", str(exc))
            raise typer.Exit(code=EXIT_BAD_INPUT)
        except OSError as exc:
            where = exc.filename if exc.filename is not None else ""
            what = exc.strerror or type(exc).__name__
            _error_line("error", f"{where}: {what}" if where else f"{what}: {exc}")
            raise typer.Exit(code=EXIT_BAD_INPUT)
        except MemoryError:
            _error_line("error", "out of memory: the request is too large; use a coarser grid or a shorter run")
            raise typer.Exit(code=EXIT_BAD_INPUT)
        except KeyboardInterrupt:
            err_console.print("interrupted")
            raise typer.Exit(code=EXIT_INTERRUPTED)
        except SystemError as exc:
            # Ctrl-C while compiled code runs: CPython reports the KeyboardInterrupt that numba's
            # function returned with as "returned a result with an exception set", its cause
            if is_interrupt(exc):
                err_console.print("interrupted")
                raise typer.Exit(code=EXIT_INTERRUPTED)
            return _internal_error(exc)
        except Exception as exc:  # noqa: BLE001 - never a traceback for the user
            return _internal_error(exc)

    return wrapper


_python_showwarning = warnings.showwarning


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """A UserWarning of the API (a wheel load the contact does not carry, a damper law outside its
    data, a guessed profile unit) is a caveat of the result: the CLI's 'warning:' line. Others
    (deprecations, a library's own) keep Python's form."""
    if issubclass(category, UserWarning):
        warn(str(message))
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


def _internal_error(exc: BaseException):
    """A bug: one line and exit 1; the traceback only with RAILHOPF_DEBUG=1."""
    if os.environ.get("RAILHOPF_DEBUG"):
        raise exc
    _error_line("internal error", f"{type(exc).__name__}: {exc} (please report it; RAILHOPF_DEBUG=1 "
                "shows the traceback)")
    raise typer.Exit(code=1)


def _error_line(kind: str, message: str) -> None:
    message = in_unit(" ".join(str(message).split()))  # one line
    err_console.print(Text.assemble((f"{kind}:", "bold red"), " ", message), soft_wrap=True)


__all__ = [
    "RANGE_HELP", "CURRENT_MODEL", "with_model_option", "params_from_options", "parse_range", "parse_speeds",
    "speed_arg", "parse_values", "warn", "written", "print_json", "kv_table", "fmt", "handle_errors", "params_title",
    "is_interrupt", "sigterm_as_interrupt", "progress_bar", "option", "with_option_groups", "ParamsSpec",
    "vmin_option", "vmax_option", "scheduler_option", "workers_option", "resume_option", "overwrite_option",
]
