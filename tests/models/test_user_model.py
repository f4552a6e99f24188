"""A user model from outside the package (tests/bogie_model.py: a 14-state bogie with car body)
through every engine: linear analysis, simulation, bifurcation diagram, continuation and a
parameter study on threads and on worker processes, each checked against a second method."""

from __future__ import annotations

import numpy as np
import pytest

import railhopf as rh
from railhopf.continuation import continue_hunting
from railhopf.simulation import simulate, steady_state
from railhopf.studies import parameter_study
from railhopf.sweep import SweepOptions, bifurcation_diagram

import bogie_model

KMH = rh.kmh_to_ms


@pytest.fixture(scope="module")
def params():
    return rh.load_preset(model="test-bogie-14")


@pytest.fixture(scope="module")
def vc(params):
    r = rh.critical_speed(params)
    assert r.status.ok and r.kind == "hopf"
    return r


@pytest.fixture(scope="module")
def branch(params):
    return continue_hunting(params, vmin=KMH(60), vmax=KMH(160))


def test_registered_model_is_found_by_name_and_by_reference(params):
    assert rh.get_model("test-bogie-14") is bogie_model.MODEL
    assert rh.get_model("bogie_model:MODEL") is bogie_model.MODEL
    assert params.model.dim == 14 and params.model.origin == "bogie_model:MODEL"
    assert "test-bogie-14" in rh.available_models()


def test_jacobian_matches_central_differences_on_and_off_the_flanges(params):
    model = params.model
    rng = np.random.default_rng(7)
    for scale in (1e-3, 1.5e-2):  # inside the dead zone, and with both wheelsets in flange contact
        x = rng.normal(size=14) * scale
        J = model.jacobian(params, 30.0, x)
        h = 1e-7  # piecewise polynomial field: central differences are exact but for rounding ~1e-9
        Jfd = np.column_stack([(model.rhs(params, 30.0, x + h * e) - model.rhs(params, 30.0, x - h * e)) / (2 * h)
                               for e in np.eye(14)])
        assert np.abs(J - Jfd).max() <= 1e-8 * np.abs(J).max()


def test_dfdV_matches_central_differences(params):
    model = params.model
    x = np.random.default_rng(3).normal(size=14) * 1e-3
    h = 1e-4  # the V dependence is a / V + b V: O(h^2) error ~1e-9 relative
    fd = (model.rhs(params, 30.0 + h, x) - model.rhs(params, 30.0 - h, x)) / (2 * h)
    np.testing.assert_allclose(model.dfdV(params, 30.0, x), fd, rtol=1e-6, atol=1e-8 * np.abs(fd).max())


def test_linear_critical_speed_brackets_the_onset_of_growth_in_simulation(params, vc):
    """Two independent methods: eigenvalues of the 14 x 14 Jacobian, and the sign of the growth
    of a small disturbance in time simulation, 0.5 % below and above Vc."""
    x0 = params.model.lateral_state(1e-5)
    growth = []
    for f in (0.995, 1.005):
        tr = simulate(params, f * vc.critical_speed_ms, x0, 30.0, options=rh.IntegratorOptions(save_dt=None))
        peaks = tr.poincare_states[:, 0]
        assert tr.status.ok and peaks.size > 40
        growth.append(peaks[-1] / peaks[len(peaks) // 4])
    assert growth[0] < 1.0 < growth[1], growth


def test_continuation_from_the_hopf_point_agrees_with_simulation(params, vc, branch):
    assert branch.status.ok, branch.message
    # the Hopf point of continuation (eigenvalues along the equilibrium branch) and the linear
    # critical speed (its own grid and Brent refinement) are the same root: both to 1e-9 m/s
    assert branch.hopf.value == pytest.approx(vc.critical_speed_ms, abs=1e-7)
    assert branch.hopf_type == "supercritical"
    assert branch.trivial_error.max() < 1e-6
    # grazing: the first flange contact of either wheelset (here the trailing one, whose cycle is
    # larger); checked on a simulated period of the located cycle, sampled every 10 us
    gz = branch.grazing
    assert len(gz) == 1 and gz[0].status.ok
    tr = simulate(params, gz[0].value, gz[0].x0, gz[0].period_s, options=rh.IntegratorOptions(save_dt=1e-5))
    touch = max(np.abs(tr.state("y1")).max(), np.abs(tr.state("y2")).max())
    assert touch == pytest.approx(0.0091, abs=1e-7)  # sampling misses the peak by <= ydd dt^2/8 ~ 1e-9
    for kmh in (110.0, 150.0):
        k = int(np.argmin(np.abs(branch.speed_kmh - kmh)))
        assert branch.stable[k]
        ss = steady_state(params, branch.values[k], branch.x0[k] * 1.01, 20.0)
        # a stable cycle attracts the 1 % perturbation: the simulated amplitude is the branch's
        # to the integrators' tolerances (rtol 1e-9 / 1e-10)
        assert ss.max_abs_lateral_m == pytest.approx(branch.max_abs_lateral_m[k], rel=1e-6)
        assert ss.frequency_hz == pytest.approx(branch.frequency_hz[k], rel=1e-5)


def test_bifurcation_diagram_onset_and_amplitude(params, vc, branch):
    # no grid speed within 5 km/h of Vc = 97.1 km/h: next to a Hopf point the motion grows or
    # decays too slowly to converge within the time cap
    speeds = KMH(np.array([85.0, 90.0, 105.0, 115.0, 130.0]))
    d = bifurcation_diagram(params, speeds, "up", options=SweepOptions(max_time_s=60.0))
    assert d.status.ok, d.message
    # supercritical: hunting starts at the first grid speed above the linear critical speed
    assert d.hunting_onset_ms == pytest.approx(speeds[speeds > vc.critical_speed_ms][0])
    # brute force against continuation at 130 km/h (a stable cycle): the sweep's amplitude test
    # converges to rtol 1e-4 of the window maximum
    b = np.interp(KMH(130.0), branch.values, branch.max_abs_lateral_m)
    assert d.amplitude_at(KMH(130.0), "up") == pytest.approx(b, rel=2e-4)


def test_study_on_threads_and_processes_gives_identical_results(params, tmp_path):
    """Worker processes re-import the model from its module (bogie_model:MODEL)."""
    speeds = KMH(np.arange(85.0, 121.0, 5.0))
    values = [7.0e5, 1.1e6]
    kw = dict(direction="up", options=SweepOptions(max_time_s=30.0), workers=2)
    st = parameter_study(params, "Kx", values, speeds, scheduler="threads", **kw)
    sp = parameter_study(params, "Kx", values, speeds, scheduler="processes", **kw)
    for a, b, v in zip(st.diagrams, sp.diagrams, values):
        assert [p.max_abs_lateral_m for p in a.branch("up")] == [p.max_abs_lateral_m for p in b.branch("up")]
        vc_v = rh.critical_speed(params.replace(Kx=v)).critical_speed_ms
        above = speeds[speeds > vc_v][0]
        # the linear Vc of each value decides the onset: no hunting below it (supercritical), and
        # at most one grid step later (next to a Hopf point the growth is too slow for the cap)
        assert above - 1e-9 <= a.hunting_onset_ms <= above + KMH(5.0) + 1e-9
