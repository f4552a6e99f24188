"""The CLI's one-line messages: one prefix for bad input, whatever the kind of mistake."""

import re

import numpy as np
from typer.testing import CliRunner

from railhopf.cli import app

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_a_config_mistake_and_a_parameter_mistake_share_the_error_prefix():
    # an unknown preset is a ConfigError, a negative speed a ParameterError: both are bad input
    config = run("eigen", "--preset", "nosuch")
    param = run("eigen", "--speeds", "-5")
    for r in (config, param):
        assert r.exit_code == 2, r.output
        assert r.output.startswith("error: "), r.output
        assert "config error" not in r.output


def test_uq_tolerance_file_mistake_uses_the_error_prefix(tmp_path):
    tol = tmp_path / "tol.toml"
    tol.write_text('[parameters.Kx]\nstd = "5 %"\n[[bogus]]\n')
    r = run("uq", "-c", tol)
    assert r.exit_code == 2, r.output
    assert r.output.startswith("error: ") and "bogus" in r.output, r.output


def test_calibrate_prints_the_value_with_the_parameters_unit():
    r = run("calibrate", "Kx", "--target", "170")
    assert r.exit_code == 0, r.output
    row = next(ln for ln in r.output.splitlines() if "value" in ln)
    assert re.search(r"\d N/m", row), row
    assert "] N/m" in next(ln for ln in r.output.splitlines() if "bounds searched" in ln)


def test_cant_on_straight_track_is_refused_in_one_line():
    r = run("critical-speed", "--model", "cooperrider-bogie", "--cant", "0.1")
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--cant 0.1 rad needs a curve" in lines[0] and "--radius" in lines[0], r.output


class _Result:
    """What _status_text reads of a CriticalSpeedResult: a Hopf point at 26.6 m/s found by a
    search from 1 m/s that started unstable (stable from 6.25 m/s), as the car's in a canted curve."""

    message = "Hopf (hunting) at 95.813940 km/h (stable from 22.4954 km/h; unstable or neutral below)"
    stats = {"stable_from_ms": 6.2487}
    search_range_ms = (1.0, 200.0)
    critical_speed_ms = 26.615


def _spectrum(monkeypatch, below, above):
    from railhopf.cli import linear_cmds

    class Eig:
        def __init__(self, lam):
            self.eigenvalues = np.array([[lam, lam.conjugate(), complex(-5.0, 0.0)]])

    monkeypatch.setattr(linear_cmds.linear, "eigen", lambda params, v: Eig(below if v[0] < 6.2487 else above))
    return linear_cmds._status_text(None, _Result())


def test_stable_from_a_speed_because_an_almost_undamped_mode_changes_sign_is_said_so(monkeypatch):
    w = 2 * np.pi * 7.927
    # the frames' pitch in the car's canted curve: Re +6.8e-5 1/s below, zeta 3e-6 above (measured)
    text = _spectrum(monkeypatch, complex(6.8e-5, w), complex(-3e-6 * w, w))
    assert "unstable or neutral below" not in text
    assert text.startswith("Hopf (hunting) at 95.813940 km/h; stable from 22.4953 km/h up to it only because an "
                           "almost undamped 7.927 Hz mode")
    assert "growth time 1.47e+04 s" in text and "not hunting" in text


def test_a_clearly_unstable_mode_below_the_stable_speed_is_called_unstable(monkeypatch):
    w = 2 * np.pi * 2.0
    text = _spectrum(monkeypatch, complex(0.5, w), complex(-0.2, w))
    assert "below 22.4953 km/h the equilibrium is unstable: a 2 Hz mode has the real part +0.5 1/s" in text


def test_an_interrupt_wrapped_by_several_compiled_frames_is_an_interrupt():
    """A KeyboardInterrupt raised while compiled code runs comes back as a SystemError whose cause
    is another SystemError, once per compiled frame (a vehicle's flow: three); any depth is an
    interrupt (exit 130), a SystemError without one is not."""
    from railhopf.cli._common import is_interrupt

    def wrapped(depth, inner):
        exc = inner
        for _ in range(depth):
            outer = SystemError("CPUDispatcher(<function flow>) returned a result with an exception set")
            outer.__cause__ = exc
            exc = outer
        return exc

    assert all(is_interrupt(wrapped(d, KeyboardInterrupt())) for d in range(4))
    assert not is_interrupt(wrapped(3, ValueError("x")))
    assert not is_interrupt(SystemError("no cause"))
