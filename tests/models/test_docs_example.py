"""The complete user-model example of docs/models.md runs as written, and its numbers agree with
the built-in survey wheelset where the two models must agree."""

from __future__ import annotations

import importlib
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import railhopf as rh
from railhopf.simulation import steady_state

DOC = Path(__file__).resolve().parents[2] / "docs" / "models.md"


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    """The example as the user is told to use it: saved as a module of their own and imported."""
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
    assert len(blocks) == 1, "docs/models.md should hold exactly one Python example"
    where = tmp_path_factory.mktemp("user_package")
    (where / "smooth_flange_example.py").write_text(blocks[0], encoding="utf-8")
    sys.path.insert(0, str(where))
    try:
        yield importlib.import_module("smooth_flange_example")
    finally:
        sys.path.remove(str(where))
        sys.modules.pop("smooth_flange_example", None)


def test_example_linear_critical_speed_equals_the_builtin_model(example):
    """Same linearisation as survey2012's Yang-Ahmadian variant with a linear damper: the generic
    engine on the user's kernels and the specialised engine on the built-in ones find the same
    root (both refined to 1e-9 m/s)."""
    ref = rh.load_preset("survey2012", variant="yang-ahmadian").replace(C2=0.0, C3=0.0, C4=0.0)
    a = rh.critical_speed(example.params)
    b = rh.critical_speed(ref)
    assert a.critical_speed_ms == pytest.approx(b.critical_speed_ms, abs=1e-7)
    assert a.frequency_hz == pytest.approx(b.frequency_hz, rel=1e-9)
    assert a.critical_speed_kmh == pytest.approx(203.88, abs=0.01)  # the value docs/models.md quotes


def test_example_jacobian_and_dfdV_match_central_differences(example):
    p, model = example.params, example.MODEL
    x = np.array([0.004, 0.03, 0.002, -0.1])
    J = model.jacobian(p, 45.0, x)
    h = 1e-7
    Jfd = np.column_stack([(model.rhs(p, 45.0, x + h * e) - model.rhs(p, 45.0, x - h * e)) / (2 * h) for e in np.eye(4)])
    assert np.abs(J - Jfd).max() <= 1e-7 * np.abs(J).max()
    fd = (model.rhs(p, 45.0 + 1e-4, x) - model.rhs(p, 45.0 - 1e-4, x)) / 2e-4
    np.testing.assert_allclose(model.dfdV(p, 45.0, x), fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())


def test_example_branch_agrees_with_simulation(example):
    br = example.branch
    assert br.status.ok, br.message
    k = int(np.argmin(np.abs(br.speed_kmh - 230.0)))
    if not br.stable[k]:
        pytest.fail(f"the cycle at {br.speed_kmh[k]:.1f} km/h is unstable: the example should show a stable branch")
    ss = steady_state(example.params, br.values[k], br.x0[k] * 1.01, 20.0)
    assert ss.max_abs_lateral_m == pytest.approx(br.max_abs_lateral_m[k], rel=1e-6)
