"""Start-up: `import railhopf` and `railhopf --version` import none of the numerical layers
(numba, scipy: ~2 s), which are loaded on first use. Checked by what is imported, not by a time."""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("numba", "scipy", "matplotlib", "railhopf.linear", "railhopf.models")


def _imported_after(code: str) -> set:
    probe = f"{code}\nimport sys\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr[-500:]
    return set(r.stdout.split()[-len(HEAVY):]) & set(HEAVY), r.stdout


def test_import_railhopf_is_light_and_the_api_loads_on_first_use():
    heavy, _ = _imported_after("import railhopf")
    assert not heavy
    heavy, out = _imported_after("import railhopf as rh\nprint(round(rh.critical_speed(rh.load_preset()).critical_speed_kmh, 2))")
    assert out.startswith("160.0") and {"numba", "railhopf.linear"} <= heavy


def test_version_answers_before_the_numerical_layers_are_imported():
    heavy, out = _imported_after("import sys\nsys.argv = ['railhopf', '--version']\nfrom railhopf.cli import main\nmain()")
    assert out.startswith("railhopf 0.")
    assert not heavy


def test_subpackages_are_reachable_as_attributes():
    import railhopf as rh

    assert rh.simulate.__module__ == "railhopf.simulation.simulation"
    assert rh.continuation.continue_hunting is rh.continue_hunting


def test_root_help_is_the_full_applications_and_imports_nothing_numerical():
    """`railhopf --help` is rendered from the command table without the command modules; its text
    is what the full application prints (same terminal width), so the table cannot go stale."""
    import os

    env = {**os.environ, "COLUMNS": "80"}
    fast = "import sys\nsys.argv = ['railhopf', '--help']\nfrom railhopf.cli import main\nmain()"
    full = "import sys\nsys.argv = ['railhopf', '--help']\nfrom railhopf.cli import app\napp(prog_name='railhopf')"
    outs = []
    for code in (fast, full):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
        assert r.returncode == 0, r.stderr[-500:]
        outs.append(r.stdout)
    assert outs[0] == outs[1]
    assert "critical-speed" in outs[0] and "assess" in outs[0]
    heavy, _ = _imported_after(fast)
    assert not heavy
