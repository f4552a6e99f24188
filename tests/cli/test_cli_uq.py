"""The sensitivity and uq commands: JSON keys, agreement with the API, bad input as exit 2."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

import railhopf as rh
from railhopf.cli import app
from railhopf.sensitivity import critical_speed_sensitivity

runner = CliRunner()

TOL = """
[parameters.Kx]
tolerance = "±10 %"
[parameters.Cy]
tolerance = "±10 %"
[parameters.conicity]
dist = "uniform"
low = 0.18
high = 0.22
"""


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture
def tol(tmp_path):
    p = tmp_path / "tolerances.toml"
    p.write_text(TOL)
    return p


def test_sensitivity_vc_json():
    r = run("sensitivity", "--quantity", "vc", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["quantity"] == "vc" and d["value_kmh"] == pytest.approx(160.0, abs=1e-3)
    names = set(rh.load_preset("survey2012").model.valued_parameters)
    assert set(d["elasticities"]) == names == set(d["derivatives"])
    # the CLI prints the API's result and nothing else
    api = critical_speed_sensitivity(rh.load_preset("survey2012"), ["Kx"], vmin=5 / 3.6, vmax=720 / 3.6)
    assert d["elasticities"]["Kx"] == pytest.approx(api.elasticities["Kx"], rel=1e-9)


def test_sensitivity_vnl_json_subset_and_plot(tmp_path):
    png = tmp_path / "tornado.png"
    r = run("sensitivity", "--quantity", "vnl", "--params", "Kx,Cy,delta", "--plot", png, "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["quantity"] == "vnl" and set(d["elasticities"]) == {"Kx", "Cy", "delta"}
    assert d["value_kmh"] == pytest.approx(156.531, abs=1e-3)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sensitivity_both_json_on_the_bogie_model():
    import bogie_model  # noqa: F401  (the module the reference names)

    r = run("sensitivity", "--model", "bogie_model:MODEL", "--quantity", "vc", "--params", "Kx,Cs", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert set(d["elasticities"]) == {"Kx", "Cs"} and d["status"] == "success"


@pytest.mark.parametrize("method", ["mc", "lhs", "sobol", "pce", "saltelli"])
def test_uq_vc_json_keys(tol, method):
    r = run("uq", "--config", tol, "--quantity", "vc", "--method", method, "--samples", 32,
            "--operating-speed", 155, "--unit", "kmh", "--json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    for k in ("quantity", "method", "n_samples", "n_failed", "mean_kmh", "std_kmh", "quantiles", "p_hunting"):
        assert k in d
    assert d["quantity"] == "vc" and d["method"] == method and d["n_failed"] == 0
    assert set(d["quantiles"]) >= {"5", "50", "95"}
    assert d["quantiles"]["5"] < d["quantiles"]["50"] < d["quantiles"]["95"]
    assert 150 < d["mean_kmh"] < 170 and 0.0 <= d["p_hunting"] <= 1.0
    if method == "saltelli":
        assert d["n_samples"] == 32 * (3 + 2) and set(d["sobol"]["total"]) == {"Kx", "Cy", "conicity"}


@pytest.mark.parametrize("method", ["mc", "saltelli"])
@pytest.mark.parametrize("json_", [False, True])
def test_uq_with_too_few_successful_samples_warns_and_exits_3(tol, method, json_):
    """No sample has a Hopf point below 100 km/h (Vc ~ 160 km/h): the study has no statistics.
    Text and JSON alike end with the warning and exit 3 (the JSON says status 'failed')."""
    r = run("uq", "--config", tol, "--quantity", "vc", "--method", method, "--samples", 8, "--vmin", 50,
            "--vmax", 100, "--unit", "kmh", *(["--json"] if json_ else []))
    assert r.exit_code == 3, r.output
    assert "internal error" not in r.output and "warning: the uncertainty study ended with failed" in r.output
    if json_:
        d = json.loads(r.stdout)
        assert d["status"] == "failed" and d["n_failed"] == d["n_samples"]


def test_uq_vnl_store_resume_and_plot(tol, tmp_path):
    out, png = tmp_path / "run", tmp_path / "uq.png"
    args = ("uq", "--config", tol, "--quantity", "vnl", "--method", "lhs", "--samples", 6, "--vmin", 100,
            "--vmax", 250, "--out", out, "--json")
    d1 = json.loads(run(*args, "--plot", png).stdout)
    assert d1["quantity"] == "vnl" and d1["n_samples"] == 6 and d1["stats"]["n_resumed"] == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = run(*args, "--resume")
    assert r.exit_code == 0, r.output
    d2 = json.loads(r.stdout)
    assert d2["stats"]["n_resumed"] == 6 and d2["mean_kmh"] == d1["mean_kmh"]
    # another nominal vehicle (a parameter not sampled): the stored speeds are not reused
    r = run(*args, "--resume", "--set", "delta=0.0095")
    assert r.exit_code == 2 and "holds a different study" in r.output, r.output


@pytest.mark.parametrize(
    "toml, args, text",
    [
        ('[parameters.Kxx]\ntolerance = "±10 %"\n', (), "did you mean 'Kx'"),
        ('[parameters.Kx]\ntolerance = "±10 %"\nfoo = 1\n', (), "[parameters.Kx]"),
        ('[parameters.Kx\n', (), "not valid TOML"),
        (TOL, ("--method", "pcee"), "did you mean 'pce'"),
        (TOL, ("--quantity", "vcc"), "allowed: vc, vnl"),
        (TOL, ("--method", "saltelli", "--samples", 30), "power of two"),
        (TOL, ("--resume",), "--resume needs --out"),
    ],
)
def test_uq_bad_input_is_one_line_exit_2(tmp_path, toml, args, text):
    p = tmp_path / "t.toml"
    p.write_text(toml)
    r = run("uq", "--config", p, *args)
    assert r.exit_code == 2, r.output
    assert text in r.output and "Traceback" not in r.output
    assert len(r.output.strip().splitlines()) == 1


def test_sensitivity_bad_input_is_exit_2():
    for args, text in ((("--params", "Kxx"), "did you mean 'Kx'"), (("--quantity", "vcc"), "allowed: vc, vnl, both")):
        r = run("sensitivity", *args)
        assert r.exit_code == 2 and text in r.output and len(r.output.strip().splitlines()) == 1


def test_outputs_are_checked_before_any_sample(tol, tmp_path):
    """An --out that is a file, or a figure in a folder that does not exist, is refused up front
    (exit 2, nothing computed); a folder of someone else's files needs --overwrite."""
    f = tmp_path / "a_file"
    f.write_text("x")
    r = run("uq", "--config", str(tol), "--quantity", "vc", "--samples", "8", "--out", str(f))
    assert r.exit_code == 2 and "is a file" in r.output
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    r = run("uq", "--config", str(tol), "--quantity", "vc", "--samples", "8", "--out", str(other))
    assert r.exit_code == 2 and "not empty" in r.output
    r = run("sensitivity", "--quantity", "vc", "--plot", str(tmp_path / "missing" / "t.png"))
    assert r.exit_code == 2 and "missing" in r.output
