"""Regression tests of issue 11: every listed case gives a clean one-line message (exit 2), a
correct result (exit 0), or the documented failure code 3 — never a traceback, a hang, a lost
file or a partial output folder. Each test names the case it pins."""

import os
import subprocess
import sys
import textwrap

import pytest
from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import _guard, app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def refused(r, *words):
    """Exit 2, one line on stderr naming what is wrong, no traceback."""
    out = r.output
    assert r.exit_code == 2, out
    assert "Traceback" not in out and r.exception is None or isinstance(r.exception, SystemExit), out
    lines = [ln for ln in out.splitlines() if ln.strip()]
    assert len(lines) == 1, out
    for w in words:
        assert w in out, (w, out)
    return out


def files_in(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


# --- output paths, checked before any work --------------------------------------------------
def test_existing_output_file_is_refused_unless_force(tmp_path):
    f = tmp_path / "eig.csv"
    f.write_text("keep me")
    refused(run("eigen", "--speeds", "100,200", "--csv", f), "already exists", "--force")
    assert f.read_text() == "keep me"
    r = run("eigen", "--speeds", "100,200", "--csv", f, "--force")
    assert r.exit_code == 0, r.output
    assert f.read_text().startswith("speed")


@pytest.mark.parametrize("cmd", [
    ["eigen", "--speeds", "100,200"],
    ["simulate", "--speed", "170", "--duration", "0.1"],
    ["critical-speed-map", "Kx", "Ky", "--values1", "8e5,1e6", "--values2", "8e5,1e6"],
])
def test_csv_into_a_missing_folder_or_onto_a_folder(tmp_path, cmd):
    refused(run(*cmd, "--csv", tmp_path / "nope" / "x.csv"), "does not exist", "nope")
    assert not (tmp_path / "nope").exists()
    refused(run(*cmd, "--csv", tmp_path), "is a folder")


def test_plot_into_a_missing_folder_simulate_and_eigen(tmp_path):
    for cmd in (["eigen", "--speeds", "100,200"], ["simulate", "--speed", "170", "--duration", "0.1"]):
        refused(run(*cmd, "--plot", tmp_path / "nope" / "x.png"), "does not exist")


@pytest.mark.skipif(os.geteuid() == 0 if hasattr(os, "geteuid") else True, reason="root can write anywhere")
def test_read_only_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        refused(run("eigen", "--speeds", "100,200", "--plot", ro / "x.png"), "permission denied")
    finally:
        ro.chmod(0o755)


def test_bifurcation_out_is_a_file(tmp_path):
    f = tmp_path / "f"
    f.write_text("")
    refused(run("bifurcation", "--speeds", "150,200", "--out", f), "is a file")


def test_study_plot_in_missing_folder_is_refused_before_the_study(tmp_path):
    out = tmp_path / "s"
    refused(run("study", "Kx", "--values", "1e6", "--speeds", "150,200", "--out", out, "--plot",
                tmp_path / "nope" / "x.png"), "does not exist")
    assert not out.exists()  # nothing computed, nothing written


def test_study_out_folder_with_foreign_files_is_refused(tmp_path):
    out = tmp_path / "s"
    out.mkdir()
    (out / "thesis.tex").write_text("x")
    refused(run("study", "Kx", "--values", "1e6", "--speeds", "150", "--out", out), "not empty", "--force")
    assert files_in(out) == ["thesis.tex"]


def test_reproduce_out_under_a_file(tmp_path):
    f = tmp_path / "f"
    f.write_text("")
    refused(run("reproduce", "--quick", "--only", "linear", "--out", f / "sub"), "is a file")
    refused(run("reproduce", "--quick", "--only", "linear", "--out", f), "is a file")


def test_reproduce_out_with_foreign_files_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    refused(run("reproduce", "--quick", "--only", "linear", "--out", tmp_path), "not empty")


def test_averaging_overlay_missing_csv(tmp_path):
    refused(run("averaging", "--speeds", "150:170:10", "--plot", tmp_path / "a.png", "--overlay",
                tmp_path / "nope.csv"), "nope.csv", "does not exist")
    assert not (tmp_path / "a.png").exists()


def test_averaging_overlay_binary_file(tmp_path):
    b = tmp_path / "b.csv"
    b.write_bytes(bytes(range(256)) * 4)
    r = run("averaging", "--speeds", "150:170:10", "--plot", tmp_path / "a.png", "--overlay", b)
    assert r.exit_code == 2 and "Traceback" not in r.output, r.output


# --- no partial output -----------------------------------------------------------------------
def test_refusal_after_the_store_was_opened_leaves_no_lone_manifest(tmp_path, monkeypatch):
    """The Dask runner is made after the store has written manifest.json; without dask installed
    the run is refused — and the folder it created is removed again. The hint keeps '[dask]'."""
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    out = tmp_path / "s"
    msg = refused(run("study", "Kx", "--values", "1e6", "--speeds", "150", "--out", out, "--scheduler",
                      "tcp://127.0.0.1:1", "--no-progress"), "pip install 'railhopf[dask]'")
    assert "railhopf[dask]" in msg
    assert not out.exists()


def test_clean_on_failure_keeps_finished_points(tmp_path):
    out = tmp_path / "s"
    with pytest.raises(KeyboardInterrupt):
        with _guard.clean_on_failure(out):
            out.mkdir()
            (out / "manifest.json").write_text("{}")
            (out / "points.jsonl").write_text('{"key": "a"}\n')
            raise KeyboardInterrupt
    assert files_in(out) == ["manifest.json", "points.jsonl"]  # resumable
    out2 = tmp_path / "t"
    with pytest.raises(ValueError):
        with _guard.clean_on_failure(out2):
            out2.mkdir()
            (out2 / "manifest.json").write_text("{}")
            raise ValueError("refused")
    assert not out2.exists()


# --- sizes bounded up front ------------------------------------------------------------------
@pytest.mark.parametrize("speeds, words", [
    ("1:1e9:1e-9", ["far too many"]),
    ("100:inf:1", ["finite"]),
    ("1:1e6:0.01", ["limit is 100,000", "--max-points"]),
    ("100:260/1000001", ["limit is 100,000", "--max-points"]),
    ("nan:200:1", ["finite"]),
])
def test_huge_or_infinite_speed_grids_are_refused(speeds, words):
    refused(run("eigen", "--speeds", speeds), *words)


def test_max_points_raises_the_limit():
    r = run("eigen", "--speeds", "100:200/11", "--max-points", "5", "--json")
    assert r.exit_code == 2 and "--max-points" in r.output
    r = run("eigen", "--speeds", "100:200/11", "--max-points", "20", "--json")
    assert r.exit_code == 0, r.output


def test_huge_map_is_refused():
    refused(run("critical-speed-map", "Kx", "Ky", "--values1", "8e5:1e6/1000", "--values2", "8e5:1e6/1000000"),
            "--max-points")


def test_sweep_point_count_is_bounded():
    refused(run("bifurcation", "--speeds", "100:260:0.01"), "--max-points")
    refused(run("study", "Kx", "--values", "1e5:2e6/100", "--speeds", "100:260:1", "--out", "x"), "--max-points")


@pytest.mark.parametrize("args, words", [
    (["--duration", "1e12"], ["limit is 3600 s", "--max-duration"]),
    (["--duration", "20", "--save-dt", "1e-9"], ["--max-samples"]),
    (["--duration", "inf"], ["finite"]),
    (["--save-dt", "0"], ["--save-dt"]),
])
def test_simulate_duration_and_sampling_are_bounded(args, words):
    refused(run("simulate", "--speed", "170", *args), *words)


def test_ramp_with_a_tiny_rate_is_refused_up_front():
    refused(run("ramp", "--from", "200", "--to", "100", "--rate", "1e-9"), "--max-duration")


def test_ramp_duration_bounded_in_the_api():
    with pytest.raises(rh.ParameterError, match="rate"):
        rh.ramp(rh.load_preset("survey2012"), 200 / 3.6, 100 / 3.6, 1e-9)


def test_absurd_initial_state_is_refused_by_the_cli():
    refused(run("simulate", "--speed", "170", "--x0", "0,0,0,1e200"), "1e200")


def test_api_simulate_with_huge_state_ends():
    """The integrator hang on a state of 1e200 (a NaN step size) is fixed in the integrator; this
    time-boxed test keeps it fixed (the CLI also refuses such a state up front). The same run
    from a normal state first compiles the integrator into numba's cache, so that the child's
    time is the run's, not a cold compilation's (which took > 20 s on a loaded 2-core CI);
    a hang is endless, so the generous limit still catches it."""
    from railhopf.simulation import simulate

    assert simulate(rh.load_preset("survey2012"), 47.2, [0, 0, 0, 1e-3], 0.1).status.ok
    code = textwrap.dedent("""
        import railhopf as rh
        from railhopf.simulation import simulate
        tr = simulate(rh.load_preset('survey2012'), 47.2, [0, 0, 0, 1e200], 5.0)
        assert not tr.status.ok
    """)
    try:
        r = subprocess.run([sys.executable, "-c", code], timeout=120, capture_output=True)
    except subprocess.TimeoutExpired:
        pytest.fail("simulate(..., x0=[0, 0, 0, 1e200]) did not end within 120 s")
    assert r.returncode == 0, r.stderr.decode()[-500:]


# --- exit codes ---------------------------------------------------------------------------------
def test_reproduce_bad_scheduler_or_workers_is_refused_before_the_folder(tmp_path):
    out = tmp_path / "r"
    refused(run("reproduce", "--out", out, "--only", "bifurcation", "--scheduler", "bogus", "--quick"), "bogus")
    refused(run("reproduce", "--out", out, "--quick", "--workers", "0", "--only", "linear"), "--workers")
    assert not out.exists()
    with pytest.raises(rh.ParameterError, match="workers"):
        rh.reproduce(rh.load_preset("survey2012"), out, options=rh.ReproduceOptions(quick=True, workers=0))
    assert not out.exists()


def test_reproduce_exits_3_when_a_stage_fails(tmp_path, monkeypatch):
    from railhopf.report import stages as stages_mod
    from railhopf.report.engine import Stage

    def boom(ctx):
        raise RuntimeError("this stage always fails")

    monkeypatch.setattr(stages_mod, "STAGES", (Stage("linear", "A failing stage", boom, uses_params=True),))
    r = run("reproduce", "--out", tmp_path / "r", "--quick", "--only", "linear")
    assert r.exit_code == 3, r.output
    assert "failed" in r.output and "Traceback" not in r.output
    assert (tmp_path / "r" / "report.html").exists()  # the report says why


def test_simulate_y0_in_millimetres_hint_and_exit_2():
    """20 m is beyond the survey wheelset's 0.1 m limit: refused before any run, with the hint."""
    r = run("simulate", "--speed", "170", "--y0", "20", "--duration", "1")
    assert r.exit_code == 2, r.output
    assert "did you mean 20 mm" in r.output and "beyond its limit 0.1 m" in r.output


def test_help_documents_the_exit_codes_and_version():
    r = run("--help")
    assert r.exit_code == 0 and "3 = computed, but" in " ".join(r.output.split())
    r = run("--version")
    assert r.exit_code == 0 and r.output.strip() == f"railhopf {rh.__version__}"


# --- messages as written -------------------------------------------------------------------------
@pytest.mark.parametrize("speeds", ["260:100:2", "a:b:c", "1:2:3:4"])
def test_user_values_are_echoed_exactly(speeds):
    out = refused(run("eigen", "--speeds", speeds))
    assert f"'{speeds}'" in out


def test_non_finite_x0_keeps_its_value():
    assert "nan,0,0,0" in refused(run("simulate", "--speed", "170", "--x0", "nan,0,0,0"))


def test_messages_keep_brackets(tmp_path):
    """'[params]' vanished from a config message: user values and messages are not rich markup."""
    assert "[s]" in refused(run("params", "--set", "[s]=1"))
    c = tmp_path / "c.toml"
    c.write_text("[bold]\nx = 1\n")
    assert "bold" in refused(run("params", "--config", c))


def test_help_keeps_units_in_brackets():
    r = run("simulate", "--help")
    assert "Simulated time [s]" in r.output and "[m]" in r.output


def test_range_count_form():
    import json

    r = run("eigen", "--speeds", "100:200/3", "--json")
    assert r.exit_code == 0, r.output
    speeds = sorted({round(pt["speed_kmh"], 6) for pt in json.loads(r.stdout)["points"]})
    assert speeds == [100.0, 150.0, 200.0]


# --- the public API -------------------------------------------------------------------------------
def test_api_entry_validation(tmp_path):
    p = rh.load_preset("survey2012")
    with pytest.raises(rh.ConfigError, match="text"):
        rh.load_config(sys.executable)
    with pytest.raises(rh.ParameterError, match="load_preset"):
        rh.critical_speed("survey2012")
    from railhopf.simulation import simulate

    with pytest.raises(rh.ParameterError, match="x0"):
        simulate(p, 40.0, "abcd", 5.0)
    with pytest.raises(rh.ConfigError, match="empty"):
        rh.resolve_params(preset="")
    refused(run("critical-speed", "--preset", ""), "empty")
    with pytest.raises(rh.ParameterError):
        rh.continue_hunting(p, vmin=-1e6, vmax=200 / 3.6)
    refused(run("continue", "--vmin", "-1e6", "--vmax", "200"), "--vmin")


def test_speed_of_1e_320_is_refused_not_a_hang():
    """Found by the property suite: a subnormal speed made the integrator's step non-finite."""
    refused(run("simulate", "--speed", "1e-320", "--duration", "0.5"), "at least 0.1 km/h")
    refused(run("eigen", "--speeds", "1e-320,100"), "below 0.1 km/h")


def test_range_whose_count_overflows():
    """Found by the property suite: (stop - start) / step = inf overflowed int()."""
    refused(run("eigen", "--speeds", "-6e111:0:3e-197"), "far too many")


def test_infinite_disturbance_names_the_option():
    refused(run("bifurcation", "--speeds", "150", "--disturbance", "inf"), "--disturbance")


def test_continue_parameter_range_outside_the_allowed_values():
    """`continue --param Kx --vmin -1e6` was accepted (a negative stiffness)."""
    refused(run("continue", "--param", "Kx", "--speed", "200", "--vmin", "-1e6", "--vmax", "2e6"), "vmin", ">= 0")
    with pytest.raises(rh.ParameterError, match="vmin"):
        rh.continue_hunting(rh.load_preset("survey2012"), vmin=-1e6, vmax=2e6, param="Kx", speed=200 / 3.6)


def test_reproduce_prints_progress_lines_one_line_per_claim_and_a_summary(tmp_path):
    r = run("reproduce", "--quick", "--only", "linear", "--out", tmp_path / "r")
    assert r.exit_code == 0, r.output
    out = r.output
    assert "[1/1] linear: computed" in out  # not a terminal: plain progress lines, no bar
    assert "gyroscopic: The gyroscopic term" in out and "summary: 12 claims" in out
    # a claim of two statements gets one verdict per statement
    assert "kr.vc: Kr has no remarkable effect" in out and "kr.amplitude:" in out
    assert "partly supported" not in out


def test_unexpected_exception_is_one_line_exit_1(monkeypatch):
    from railhopf import linear

    def broken(*a, **k):
        raise RuntimeError("a bug")

    monkeypatch.setattr(linear, "critical_speed", broken)
    monkeypatch.delenv("RAILHOPF_DEBUG", raising=False)
    r = run("critical-speed")
    assert r.exit_code == 1
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "internal error: RuntimeError: a bug" in lines[0] and "Traceback" not in r.output


def test_models_listing_prints_units_without_escapes():
    r = run("models", "survey-wheelset")
    assert r.exit_code == 0, r.output
    assert "y [m]" in r.output and "\\[" not in r.output


def test_two_outputs_with_the_same_path_are_refused_before_the_run(tmp_path):
    """Found by the property suite: --csv X --out X computed the diagram into the folder X, then
    failed writing the CSV onto it."""
    x = tmp_path / "x"
    refused(run("bifurcation", "--speeds", "100", "--direction", "up", "--csv", x, "--out", x), "same path")
    assert not x.exists()
    refused(run("eigen", "--speeds", "100,200", "--csv", tmp_path / "a.png", "--plot", tmp_path / "a.png"),
            "same path")


def test_ctrl_c_inside_compiled_code_is_an_interruption_not_an_internal_error(capsys):
    """Ctrl-C while a numba function runs reaches Python as SystemError("... returned a result with
    an exception set") caused by the KeyboardInterrupt: 'interrupted' and exit 130, like a plain
    Ctrl-C; any other SystemError stays an internal error (exit 1)."""
    import typer

    from railhopf.cli._common import handle_errors

    @handle_errors
    def compiled_run_interrupted():
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ki:
            raise SystemError("CPUDispatcher(<function integrate>) returned a result with an exception set") from ki

    @handle_errors
    def other_system_error():
        raise SystemError("something else")

    with pytest.raises(typer.Exit) as e:
        compiled_run_interrupted()
    assert e.value.exit_code == 130 and "interrupted" in capsys.readouterr().err
    with pytest.raises(typer.Exit) as e:
        other_system_error()
    assert e.value.exit_code == 1 and "internal error: SystemError" in capsys.readouterr().err


def test_a_warning_of_the_api_is_the_cli_warning_line(capsys):
    """A UserWarning raised while a command runs (e.g. a wheel load the contact table does not
    carry) is printed as the CLI's one-line 'warning:', not in Python's file:line form."""
    import warnings

    from railhopf.cli._common import handle_errors

    @handle_errors
    def command():
        warnings.warn("the wheel load differs from the table's by 7.0 %", UserWarning, stacklevel=2)
        return 0

    assert command() == 0
    err = capsys.readouterr().err
    assert "warning: the wheel load differs from the table's by 7.0 %" in err and "UserWarning" not in err
