"""Property-based tests of the command line and the public API (hypothesis).

The invariant, for every option of every command and the public API functions: given random
strings, numbers (negative, zero, huge, NaN, inf), ranges and paths, a run either

* exits 0 with its result (and writes the files it was asked for), or
* exits 2 with one clean line on stderr (bad input; nothing written), or
* exits 3, the documented "computed, but the run/stage failed" code, with a warning line —

never a traceback, never a hang, never a partial output. Each example is time-boxed: the other
options are fixed at cheap values and the limit options (--max-points, --max-duration) are set
low, so that a large request is *refused before any computation* (that refusal is itself under
test); each run must finish within ``BOX_S``. The whole file runs in well under a minute.
"""

from __future__ import annotations

import contextlib
import faulthandler
import math
import os
import signal
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app

runner = CliRunner()
BOX_S = 20.0  # wall-time box of one example (a cheap valid run takes < 1 s after compilation)
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
                derandomize=True)


# --- strategies --------------------------------------------------------------------------------
special_numbers = st.sampled_from(["0", "-0", "-1", "nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "1e400",
                                   "", " ", "1,", "0x10", "1_000", "½", "[s]", ":100:", "[bold]x[/bold]"])
floats = st.floats(allow_nan=True, allow_infinity=True, width=64).map(repr)
numbers = st.one_of(special_numbers, floats, st.integers(-10**12, 10**12).map(str))
text = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=24)
markup = st.sampled_from(["260:100:2", "a:b:c", ":smile:", "[red]x", "[/]", "\\[", "[params]", "1:2:3:4",
                          "100:260/0", "100:260/-3", "100:260/2.5", "100:260/1e12", "1:1e9:1e-9", "100:inf:1",
                          "100:260:0", "5,5,5", ",,,", "100:260/3", "150", "150,170", "1e6:2e6/3"])
ranges = st.one_of(
    markup,
    st.builds(lambda a, b, c: f"{a}:{b}:{c}", numbers, numbers, numbers),
    st.builds(lambda a, b, n: f"{a}:{b}/{n}", numbers, numbers, st.integers(-5, 10**10)),
    st.lists(numbers, min_size=1, max_size=4).map(",".join),
    text,
)
anything = st.one_of(numbers, ranges, text)
# output names relative to the test folder (never outside it): files, folders, missing parents,
# names that already exist, odd extensions
paths = st.one_of(
    st.sampled_from(["out.csv", "fig.png", "fig.svg", "fig.pdf", "fig.jpg", "exists.csv", "exists.png", "adir",
                     "adir/x.png", "nope/x.png", "nope/deeper/x.csv", ".", "..", "exists.csv/x.csv", "a b.png",
                     "ü.png", "x.PNG", "-", "--", "x" * 200 + ".png"]),
    st.text(alphabet="abcxyz._-/ ", min_size=1, max_size=12).filter(lambda s: not s.startswith("/")),
)


def setup_folder(tmp: Path) -> None:
    (tmp / "exists.csv").write_text("old\n")
    (tmp / "exists.png").write_bytes(b"old")
    (tmp / "adir").mkdir(exist_ok=True)


def snapshot(tmp: Path) -> dict:
    return {p.relative_to(tmp).as_posix(): (p.is_dir(), p.stat().st_size if p.is_file() else 0,
                                            p.read_bytes() if p.is_file() and p.stat().st_size < 64 else None)
            for p in tmp.rglob("*")}


class Hung(BaseException):
    """Raised by the time box (a BaseException, so that no handler under test swallows it)."""


@contextlib.contextmanager
def time_box(what, limit=BOX_S):
    """Interrupt a run after ``limit`` s (SIGALRM reaches Python code between bytecodes); a hang
    inside compiled code that never returns to Python is ended by faulthandler after twice that,
    with the stack of every thread, so that CI fails instead of hanging."""
    def on_alarm(signum, frame):
        raise Hung(f"{what}: still running after {limit:g} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, limit)
    faulthandler.dump_traceback_later(2 * limit, exit=True)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        faulthandler.cancel_dump_traceback_later()


_WARM = set()
#: box of a command's first, untimed run: numba compiles its kernels (or loads them from the cache)
#: there; measured 34.5 s for amplitude-map on a fresh clone with a third process on the 2 cores
WARM_BOX_S = 10 * BOX_S


def warm(cmd: str):
    """Run a command's cheap valid form once, outside the timed box, so that ``BOX_S`` measures
    the run and not numba's first compilation (a fresh clone has no cache)."""
    if cmd in _WARM or cmd not in CHEAP:
        return
    _WARM.add(cmd)
    here = os.getcwd()
    with tempfile.TemporaryDirectory() as d:
        os.chdir(d)
        try:
            with time_box(f"warm-up of {cmd}", WARM_BOX_S):
                runner.invoke(app, CHEAP[cmd][0])
        finally:
            os.chdir(here)


def check(args, tmp: Path, outputs=()):
    """Run ``railhopf *args`` in ``tmp`` and assert the invariant."""
    warm(str(args[0]))
    os.chdir(tmp)
    setup_folder(tmp)
    before = snapshot(tmp)
    t0 = time.perf_counter()
    with time_box(args):
        r = runner.invoke(app, [str(a) for a in args])
    took = time.perf_counter() - t0
    out = r.output
    assert took < BOX_S, f"{args}: took {took:.1f} s"
    assert "Traceback" not in out, (args, out)
    if r.exception is not None and not isinstance(r.exception, SystemExit):
        raise AssertionError(f"{args}: {type(r.exception).__name__}: {r.exception}")
    assert r.exit_code in (0, 2, 3), (args, r.exit_code, out)
    assert "internal error" not in out, (args, out)
    if r.exit_code == 2:
        # one clean line (click's own usage errors may take a few lines: 'Usage: ...', 'Error: ...')
        lines = [ln for ln in out.splitlines() if ln.strip()]
        if not any(ln.startswith("Usage:") for ln in lines):
            assert len(lines) == 1, (args, out)
        assert snapshot(tmp) == before, f"{args}: refused, but the folder changed"
    elif r.exit_code == 3:
        assert "warning:" in out, (args, out)
    else:
        for o in outputs:
            if o is not None:
                assert (tmp / o).exists(), (args, o, out)
    return r


@pytest.fixture(autouse=True)
def keep_cwd():
    cwd = os.getcwd()
    yield
    os.chdir(cwd)


# --- the commands, one option at a time ----------------------------------------------------------
@settings(max_examples=60, **SETTINGS)
@given(speeds=ranges, unit=st.sampled_from(["kmh", "ms", "KMH", "km/h", "mph", ""]), max_points=st.sampled_from(["50", "0", "-1", "nan"]))
def test_eigen_speeds(tmp_path, speeds, unit, max_points):
    check(["eigen", "--speeds", speeds, "--unit", unit, "--max-points", max_points, "--json"], tmp_path)


@settings(max_examples=40, **SETTINGS)
@given(csv=paths, plot=paths, force=st.booleans())
def test_eigen_output_paths(tmp_path, csv, plot, force):
    args = ["eigen", "--speeds", "100,200", "--csv", csv, "--plot", plot] + (["--force"] if force else [])
    check(args, tmp_path, outputs=(csv, plot))


@settings(max_examples=50, **SETTINGS)
@given(opt=st.sampled_from(["--speed", "--duration", "--y0", "--x0", "--rtol", "--atol", "--save-dt"]), value=anything)
def test_simulate_options(tmp_path, opt, value):
    base = {"--speed": "170", "--duration": "0.5", "--save-dt": "0.01"}
    base[opt] = value
    args = ["simulate", "--max-duration", "2", "--json"]
    for k, v in base.items():
        args += [k, v]
    check(args, tmp_path)


@settings(max_examples=25, **SETTINGS)
@given(csv=paths, plot=paths)
def test_simulate_output_paths(tmp_path, csv, plot):
    check(["simulate", "--speed", "170", "--duration", "0.2", "--csv", csv, "--plot", plot], tmp_path,
          outputs=(csv, plot))


@settings(max_examples=40, **SETTINGS)
@given(cmd=st.sampled_from(["critical-speed", "params", "calibrate"]),
       opt=st.sampled_from(["--preset", "--set", "--variant", "--vmin", "--vmax", "--target", "--min", "--max", "--model",
                            "--config"]),
       value=anything)
def test_parameter_options(tmp_path, cmd, opt, value):
    if opt in ("--vmin", "--vmax") and cmd != "critical-speed":
        opt = "--set"
    if opt in ("--target", "--min", "--max") and cmd != "calibrate":
        opt = "--variant"
    args = [cmd] + (["Kx", "--target", "160"] if cmd == "calibrate" and opt != "--target" else
                    ["Kx"] if cmd == "calibrate" else [])
    check(args + [opt, value, "--json"], tmp_path)


@settings(max_examples=40, **SETTINGS)
@given(opt=st.sampled_from(["--speeds", "--direction", "--disturbance", "--max-time", "--window", "--rtol",
                            "--threshold", "--workers", "--scheduler", "--out", "--csv", "--plot"]),
       value=st.one_of(anything, paths))
def test_bifurcation_options(tmp_path, opt, value):
    base = {"--speeds": "100", "--direction": "up", "--max-time": "3", "--scheduler": "serial"}
    base[opt] = value
    args = ["bifurcation", "--max-points", "2", "--no-progress", "--json"]
    for k, v in base.items():
        args += [k, v]
    outs = [base.get("--csv"), base.get("--plot")]
    check(args, tmp_path, outputs=outs)


@settings(max_examples=30, **SETTINGS)
@given(name=st.one_of(st.sampled_from(["Kx", "Kr", "delta", "conicity", "axle_load", "kx", ""]), text),
       values=ranges, out=paths, plot=st.one_of(st.none(), paths))
def test_study_options(tmp_path, name, values, out, plot):
    args = ["study", name, "--values", values, "--speeds", "100", "--direction", "up", "--max-time", "3",
            "--scheduler", "serial", "--out", out, "--max-points", "2", "--no-progress", "--json"]
    if plot is not None:
        args += ["--plot", plot]
    check(args, tmp_path)


@settings(max_examples=30, **SETTINGS)
@given(opt=st.sampled_from(["--from", "--to", "--rate", "--threshold", "--unit"]), value=anything)
def test_ramp_options(tmp_path, opt, value):
    base = {"--from": "180", "--to": "150", "--rate": "10", "--threshold": "1e-3"}
    base[opt] = value
    args = ["ramp", "--max-duration", "5", "--json"]
    for k, v in base.items():
        args += [k, v]
    check(args, tmp_path)


@settings(max_examples=25, **SETTINGS)
@given(v1=ranges, v2=ranges, names=st.sampled_from([("Kx", "Ky"), ("Kx", "Kx"), ("Kx", "nope"), ("", "Ky")]))
def test_critical_speed_map(tmp_path, v1, v2, names):
    check(["critical-speed-map", *names, "--values1", v1, "--values2", v2, "--max-points", "30", "--json"], tmp_path)


@settings(max_examples=25, **SETTINGS)
@given(opt=st.sampled_from(["--vmin", "--vmax", "--param", "--speed", "--from", "--from-simulation",
                            "--brute-force"]), value=anything)
def test_continue_options(tmp_path, opt, value):
    # invalid values are refused before any continuation; a valid one runs a short branch
    base = {"--vmin": "150", "--vmax": "152"}
    base[opt] = value
    args = ["continue", "--json"]
    for k, v in base.items():
        args += [k, v]
    if opt == "--brute-force":
        args += ["--plot", "b.png"]
    check(args, tmp_path)


@settings(max_examples=20, **SETTINGS)
@given(opt=st.sampled_from(["--ramp-from", "--ramp-rate", "--from-simulation"]), value=anything)
def test_continue_ramp_options(tmp_path, opt, value):
    base = {"--vmin": "150", "--vmax": "152", "--from-simulation": "151", "--ramp-from": "160", "--ramp-rate": "10"}
    base[opt] = value
    args = ["continue", "--json"]
    for k, v in base.items():
        args += [k, v]
    check(args, tmp_path)


def test_continue_ramp_start_reports_the_ramp(tmp_path):
    import json

    r = check(["continue", "--json", "--vmin", "158", "--vmax", "170", "--from-simulation", "160", "--ramp-from", "200",
               "--ramp-rate", "10"], tmp_path)
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)  # the warning that no fold lies in the range goes to stderr
    assert d["message"].startswith("started from the motion carried from 200 km/h (55.5556 m/s) to 160 km/h (44.4444 m/s) by a ramp at 2.77778 m/s^2")
    opts = d["provenance"]["options"]
    assert opts["ramp_from"] == pytest.approx(200 / 3.6) and opts["ramp_rate"] == pytest.approx(10 / 3.6)


@settings(max_examples=20, **SETTINGS)
@given(rng=ranges, param=st.sampled_from(["Kx", "nope", "", "conicity"]), n=st.sampled_from(["2", "1", "0", "-3", "1e9", "x"]))
def test_stability_map_refusals(tmp_path, rng, param, n):
    # --max-points 1 with at least two values is always refused: the parsing and bounds are under test
    check(["stability-map", "--param", param, "--range", rng, "--n", n, "--max-points", "1", "--json"], tmp_path)


@settings(max_examples=25, **SETTINGS)
@given(opt=st.sampled_from(["--speed", "--speeds", "--expansion", "--method", "--y-max", "--duration"]),
       value=anything)
def test_averaging_options(tmp_path, opt, value):
    base = {"--speed": "170"}
    if opt == "--speeds":
        base = {}
    base[opt] = value
    args = ["averaging", "--json"]
    for k, v in base.items():
        args += [k, v]
    check(args, tmp_path)


@settings(max_examples=15, **SETTINGS)
@given(opt=st.sampled_from(["--only", "--workers", "--scheduler", "--out", "--preset"]), value=st.one_of(anything, paths))
def test_reproduce_refusals(tmp_path, opt, value):
    base = {"--only": "nope", "--out": "r"}  # '--only nope' is refused unless the option under test replaces it
    if opt == "--only":
        base["--workers"] = "0"
    base[opt] = value
    args = ["reproduce", "--quick", "--json"]
    for k, v in base.items():
        args += [k, v]
    r = check(args, tmp_path)
    assert r.exit_code == 2


# every command's output options get random paths (inside the test folder): a valid path gives
# its file, anything else one clean line and an untouched folder
CHEAP = {
    "eigen": (["eigen", "--speeds", "100,200"], ["--csv", "--plot"]),
    "simulate": (["simulate", "--speed", "170", "--duration", "0.2"], ["--csv", "--plot"]),
    "bifurcation": (["bifurcation", "--speeds", "100", "--direction", "up", "--max-time", "3", "--scheduler", "serial",
                     "--no-progress"], ["--csv", "--plot", "--out"]),
    "ramp": (["ramp", "--from", "180", "--to", "150", "--rate", "10"], ["--plot"]),
    "study": (["study", "Kx", "--values", "1e6", "--speeds", "100", "--direction", "up", "--max-time", "3",
               "--scheduler", "serial", "--no-progress"], ["--out", "--plot"]),
    "amplitude-map": (["amplitude-map", "Kx", "--values", "1e6", "--speeds", "100", "--direction", "up", "--max-time",
                       "3", "--scheduler", "serial", "--no-progress"], ["--out", "--plot"]),
    "critical-speed-map": (["critical-speed-map", "Kx", "Ky", "--values1", "8e5,1e6", "--values2", "8e5,1e6"],
                           ["--csv", "--plot"]),
    "continue": (["continue", "--vmin", "150", "--vmax", "152"], ["--csv", "--plot", "--floquet-plot"]),
    "averaging": (["averaging", "--speeds", "150:170:10"], ["--csv", "--plot", "--overlay"]),
    "reproduce": (["reproduce", "--quick", "--only", "linear"], ["--out"]),
}


@settings(max_examples=40, **SETTINGS)
@given(cmd=st.sampled_from(sorted(CHEAP)), data=st.data(), force=st.booleans())
def test_output_paths_of_every_command(tmp_path, cmd, data, force):
    base, options = CHEAP[cmd]
    chosen = data.draw(st.lists(st.sampled_from(options), min_size=1, max_size=len(options), unique=True))
    args = list(base)
    outs = []
    for opt in chosen:
        p = data.draw(paths)
        args += [opt, p]
        if opt != "--overlay":
            outs.append(p)
    if cmd in ("study", "amplitude-map") and "--out" not in chosen:
        args += ["--out", "res"]
    if force:
        args.append("--force")
    check(args, tmp_path, outputs=outs)


# --- the public API --------------------------------------------------------------------------------
PARAMS = rh.load_preset("survey2012")
api_numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
                        st.sampled_from([None, "170", "abc", [1.0], (), True]))


def api_ok_or_value_error(fn, *args, **kw):
    """The API returns a result or raises a ValueError subclass naming the problem — nothing else."""
    try:
        with time_box(f"{getattr(fn, '__name__', fn)}{args}{kw}"):
            return fn(*args, **kw)
    except ValueError as exc:
        assert str(exc), "empty error message"
        return None


@settings(max_examples=40, **SETTINGS)
@given(vmin=api_numbers, vmax=api_numbers)
def test_api_critical_speed(vmin, vmax):
    api_ok_or_value_error(rh.critical_speed, PARAMS, vmin=vmin, vmax=vmax)


@settings(max_examples=30, **SETTINGS)
@given(params=st.one_of(st.just(PARAMS), st.sampled_from(["survey2012", None, 3, {}])),
       speed=api_numbers)
def test_api_linear_entry(params, speed):
    api_ok_or_value_error(rh.spectral_abscissa, params, speed)


@settings(max_examples=40, **SETTINGS)
@given(speed=api_numbers, x0=st.one_of(st.lists(st.floats(-1.0, 1.0), min_size=0, max_size=5), text,
                                        st.sampled_from([None, 3, [float("nan")] * 4, "0,0,0,0"])),
       duration=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.1, 0, -1, 1e30])))
def test_api_simulate(speed, x0, duration):
    from railhopf.simulation import IntegratorOptions, simulate

    if isinstance(duration, float) and math.isfinite(duration) and 0.5 < duration < 1e20:
        duration = 0.5  # keep valid runs short; huge ones are refused before allocation
    api_ok_or_value_error(simulate, PARAMS, speed, x0, duration, options=IntegratorOptions(save_dt=0.01))


@settings(max_examples=30, **SETTINGS)
@given(overrides=st.lists(st.one_of(text, st.builds(lambda k, v: f"{k}={v}", st.sampled_from(
    ["Kx", "Ky", "delta", "m_w", "conicity", "kx", "", "=", "Kx "]), numbers)), max_size=3),
       preset=st.one_of(st.none(), text, st.sampled_from(["survey2012", "", " "])),
       variant=st.one_of(st.none(), text, st.sampled_from(["gyroscopic", "yang-ahmadian", ""])))
def test_api_resolve_params(overrides, preset, variant):
    api_ok_or_value_error(rh.resolve_params, preset=preset, overrides=overrides, variant=variant)


@settings(max_examples=20, **SETTINGS)
@given(content=st.one_of(text, st.binary(max_size=64), st.sampled_from([
    "params = 1\n", "[params]\nKx = 'a'\n", "preset = 3\n", "preset = 'survey2012'\n[params]\nKx = 1e6\n",
    "[params]\nKx = {provenance = 'x'}\n", "[[params]]\n"])))
def test_api_load_config(tmp_path, content):
    f = tmp_path / "c.toml"
    (f.write_bytes if isinstance(content, bytes) else f.write_text)(content)
    api_ok_or_value_error(rh.load_config, f)


@settings(max_examples=30, **SETTINGS)
@given(speeds=st.one_of(st.lists(api_numbers, max_size=4), api_numbers, text))
def test_api_eigen(speeds):
    api_ok_or_value_error(rh.eigen, PARAMS, speeds)


@settings(max_examples=30, **SETTINGS)
@given(name=st.one_of(st.sampled_from(["Kx", "Ky", "Cy", "conicity", "delta", "kx", "", "W"]), text),
       target=api_numbers)
def test_api_calibrate(name, target):
    api_ok_or_value_error(rh.calibrate, PARAMS, name, target)
