"""The CLI's one-line messages: one prefix for bad input, whatever the kind of mistake."""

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
