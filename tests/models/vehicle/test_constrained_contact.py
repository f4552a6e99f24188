"""The constrained (rigid) normal contact of a table contact (``normal_contact = "constrained"``).

Its wheelsets lose z and phi and each wheel's load is the constraint force of the wheelset's
vertical and roll balance. Checked against the elastic contact it replaces: the loads at any
state equal the elastic contact's once its wheelset's bounce and roll are settled (a stiff
spring at rest transmits what a rigid support does), the linear critical speed and the hunting
amplitude stay within 1 % of the elastic car's, and the Jacobian is the field's derivative."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq, fsolve

import railhopf as rh
from railhopf.errors import ConfigError
from railhopf.models.vehicle import kernels as VK
from railhopf.models.vehicle import loads
from railhopf.models.vehicle.builder import vehicle_from_text
from railhopf.models.vehicle.contact_table import builtin_contact_table
from railhopf.simulation import IntegratorOptions, simulate

REPO = Path(__file__).resolve().parents[3]
VEHICLES = REPO / "src" / "railhopf" / "models" / "vehicle" / "vehicles"
DATA = REPO / "src" / "railhopf" / "models" / "vehicle" / "data"
RIGID_TOML = 'base = "cooperrider-car"\nname = "cooperrider-car-rigid"\nnormal_contact = "constrained"\n'


@pytest.fixture(scope="module")
def cars(tmp_path_factory):
    path = tmp_path_factory.mktemp("rigid") / "rigid.toml"
    path.write_text(RIGID_TOML)
    elastic = rh.get_model("cooperrider-car")
    rigid = rh.get_model(str(path))
    return (elastic, rh.load_preset("dytsi", model=elastic)), (rigid, rh.load_preset("dytsi", model=rigid))


@pytest.fixture(scope="module")
def critical_speeds(cars):
    """The straight-track linear critical speeds of both cars (elastic, constrained)."""
    (_, pe), (_, pr) = cars
    return rh.critical_speed(pe), rh.critical_speed(pr)


def _field_loads(model, params, V, x):
    """(rhs, FM): the vector field and the kernels' per-body scratch (wheel loads in FM_LOAD:)."""
    p = np.array(model.pack(params))
    FM = np.zeros((int(p[VK.H_NB]), VK.NFM))
    out = np.empty(len(x))
    VK.vehicle_field(np.asarray(x, dtype=float), float(V), p, out, FM)
    return out, FM


def test_the_wheelsets_lose_height_and_roll(cars):
    (elastic, _), (rigid, _) = cars
    assert len(elastic.state_names) == 66 and len(rigid.state_names) == 50
    assert not [n for n in rigid.state_names if n.startswith("ws") and n.split(".")[1] in ("z", "zd", "phi", "phid")]
    assert set(rigid.state_names) < set(elastic.state_names)


def test_loads_equal_the_elastic_contacts_once_its_bounce_and_roll_settle(cars):
    """At a random state, the elastic car's wheelsets' z and phi solved for zero vertical and roll
    acceleration (their rates zero): its Hertz loads are a spring's at rest, so they must be the
    rigid contact's balance loads. The residual is the elastic contact's geometry at the settled
    penetration (a few um out of the table's ~100 um, moving contact angles by ~1e-4)."""
    (elastic, pe), (rigid, pr) = cars
    V = 100.0
    rng = np.random.default_rng(7)
    names = rigid.state_names
    x_r = np.zeros(len(names))
    for i, n in enumerate(names):
        dof = n.split(".")[1]
        scale = {"y": 3e-3, "psi": 2e-3, "yd": 0.05, "psid": 0.05}.get(dof, 1e-4 if not dof.endswith("d") else 1e-3)
        x_r[i] = rng.uniform(-1, 1) * (0.0 if dof == "beta" else scale)
    x_e0 = np.zeros(len(elastic.state_names))
    for i, n in enumerate(names):
        x_e0[elastic.state_names.index(n)] = x_r[i]
    free = [elastic.state_names.index(n) for n in elastic.state_names
            if n.startswith("ws") and n.split(".")[1] in ("z", "phi")]
    acc = [elastic.state_names.index(n + "d") for n in (elastic.state_names[i] for i in free)]

    def residual(q):
        x = x_e0.copy()
        x[free] = q
        return _field_loads(elastic, pe, V, x)[0][acc] * 1e-2

    q, info, ok, msg = fsolve(residual, np.zeros(len(free)), full_output=True, xtol=1e-13)
    assert ok == 1, msg
    x_e = x_e0.copy()
    x_e[free] = q
    _, FMe = _field_loads(elastic, pe, V, x_e)
    _, FMr = _field_loads(rigid, pr, V, x_r)
    rows = [b for b in range(FMe.shape[0]) if FMe[b, VK.FM_LOAD] > 0]
    assert len(rows) == 4
    Ne = FMe[rows, VK.FM_LOAD:]
    Nr = FMr[rows, VK.FM_LOAD:]
    assert Ne.min() > 4e4 and np.ptp(Ne) > 1e3   # loaded, and unequally: the state is not trivial
    np.testing.assert_allclose(Nr, Ne, rtol=2e-3)


def test_wheel_load_check_reads_the_balance_loads_in_closed_form():
    """A bogie without the vertical springs' preloads under a fixed car body: on rigid wheels the
    frame's weight splits between the primary springs (4 k3, on the wheels) and the secondary ones
    (2 k5) exactly, a wheel carries (m_f 4k3/(4k3 + 2k5) + 2 m_w) g / 4, N = that / cos(delta)
    against the table's N0 (17.8 %). The elastic contact's compliance moves this by ~1e-4; the
    rigid one has none, so the ratio holds to the equilibrium's tolerance once the spin creep,
    whose lateral force has a vertical part (3e-4 of the load), is off. The check warns."""
    text = (VEHICLES / "cooperrider_bogie.toml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("preload")]
    text = "\n".join(lines).replace('creep = "she"', 'creep = "she"\nspin_creep = "0"').replace('name = "cooperrider-bogie"',
                                   'name = "bogie-no-preload-rigid"\nnormal_contact = "constrained"')
    free = vehicle_from_text(text, source="<no preload, rigid>")
    assert not [n for n in free.state_names if n.startswith("ws") and n.endswith((".z", ".phi"))]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        p = rh.load_preset("dytsi", model=free)
    assert [w for w in caught if issubclass(w.category, loads.WheelLoadWarning)]
    k3, k5 = 4 * p.k3, 2 * p.k5
    load = (p.m_f * k3 / (k3 + k5) + 2 * p.m_w) * p.g / 4
    row = builtin_contact_table("RSGEO_1o40", "spline").evaluate(0.0)
    expected = load / np.cos(row["contact_angle"][0]) / row["N0"][0]
    ratio = loads.wheel_loads(free.validate.__self__, p)[0]["ratio"]
    assert ratio == pytest.approx(expected, rel=1e-7)


def test_linear_critical_speed_within_one_percent_of_the_elastic_contacts(critical_speeds):
    """The rigid contact drops the elastic contact's compliance (its roll and bounce rates in the
    creepages): Vc 109.57 m/s against 109.01 (+0.5 %). No false loss of stability below it: the
    frame's pitch on rigid wheelsets is undamped, an eigenvalue on the imaginary axis that is
    neither stable nor unstable."""
    re, rr = critical_speeds
    assert re.status == rr.status == rh.Status.SUCCESS
    ve, vr = re.critical_speed_ms, rr.critical_speed_ms
    assert vr == pytest.approx(ve, rel=1e-2)
    assert vr > ve   # stiffer: a compliant contact lowers Vc


def _car_on_stiffer_contact(tmp_path, factor):
    """The elastic car on DYTSI's table with every static penetration q0 times ``factor``: the
    same loads N0, a Hertz contact stiffer by 1 / factor."""
    rows = []
    for line in (DATA / "RSGEO_1o40.dat").read_text().splitlines():
        cols = line.split()
        if len(cols) == 13 and not line.startswith(('"', "#")):
            v = [float(c) for c in cols]
            v[11] *= factor     # the file's penetration column
            line = " ".join(f"{c:.12e}" for c in v)
        rows.append(line)
    table = tmp_path / f"q0x{factor:g}.dat"
    table.write_text("\n".join(rows) + "\n")
    text = (VEHICLES / "cooperrider_car.toml").read_text()
    assert text.count('table = "RSGEO_1o40"') == 4
    text = text.replace('table = "RSGEO_1o40"', f'table = "{table.as_posix()}"')
    text = text.replace('name = "cooperrider-car"', f'name = "car-q0x{factor:g}"', 1)
    return vehicle_from_text(text, source=str(tmp_path / "car.toml"))


def test_critical_speed_is_the_elastic_contacts_in_the_rigid_limit(critical_speeds, tmp_path):
    """The rigid contact is the elastic one with an infinitely stiff Hertz spring. With q0 scaled
    by 1e-2 and 1e-3 the elastic car's Vc converges at first order in q0 (measured: 109.006,
    109.517, 109.568, 109.573 m/s for 1, 0.1, 0.01, 0.001), so the Richardson extrapolation of the
    last two, V(0.001) + (V(0.001) - V(0.01)) / 9, is the limit to O(q0^2) ~ 1e-8 relative;
    the constrained car must sit on it (measured: to 1e-9)."""
    v = {}
    for factor in (1e-2, 1e-3):
        model = _car_on_stiffer_contact(tmp_path, factor)
        r = rh.critical_speed(rh.load_preset("dytsi", model=model))
        assert r.status == rh.Status.SUCCESS
        v[factor] = r.critical_speed_ms
    limit = v[1e-3] + (v[1e-3] - v[1e-2]) / 9.0
    vr = critical_speeds[1].critical_speed_ms
    assert 1e-3 * abs(v[1e-3] - v[1e-2]) < abs(vr - v[1e-3]) < 0.5 * abs(vr - v[1e-2])   # converging
    assert vr == pytest.approx(limit, rel=1e-7)


def test_jacobian_is_the_fields_derivative(cars):
    """Central differences of the field (steps 1e-8 and up: truncation and rounding ~1e-6 of a row)."""
    (_, _), (rigid, pr) = cars
    V = 110.0
    x = rigid.equilibrium_state(pr, V) + rigid.lateral_state(2e-3)
    J = rigid.jacobian(pr, V, x)
    f = lambda z: _field_loads(rigid, pr, V, z)[0]  # noqa: E731
    Jfd = np.empty_like(J)
    for j in range(len(x)):
        h = 1e-6 * max(1e-2, abs(x[j]))
        e = np.zeros(len(x))
        e[j] = h
        Jfd[:, j] = (f(x + e) - f(x - e)) / (2 * h)
    scale = np.abs(J).max(axis=1, keepdims=True) + 1e-30
    np.testing.assert_array_less(np.abs(J - Jfd) / scale, 1e-5)


@pytest.mark.parametrize("curve", [{}, {"curve_radius": 1600.0, "cant": 0.0734}])
def test_jacobian_equals_a_complex_step_on_every_state(cars, curve):
    """The Jacobian's short way (the contacts' own coordinates and the links' vertical force and
    roll moment stepped, chained with the links' analytic rows: 11 complex contact evaluations)
    against complex steps of the whole field on each of the 50 states: rounding (measured 6e-16
    of a row)."""
    (_, _), (rigid, pr) = cars
    pr = pr.replace(**curve)
    p = np.array(rigid.pack(pr))
    rng = np.random.default_rng(3)
    d = rigid.dim
    for _ in range(3):
        x = rigid.equilibrium_state(pr, 60.0) + rigid.lateral_state(3e-3) + rng.normal(size=d) * 1e-4
        J = np.empty((d, d))
        Jc = np.empty((d, d))
        VK.vehicle_jac(x, 60.0, p, J)
        VK.vehicle_jac_complex_step(x, 60.0, p, Jc)
        scale = np.abs(Jc).max(axis=1, keepdims=True)
        np.testing.assert_array_less(np.abs(J - Jc) / scale, 1e-13)


@pytest.mark.parametrize("bad", ["rigid", "", 3])
def test_bad_normal_contact_is_refused_by_name(bad):
    text = f'base = "cooperrider-car"\nname = "x"\nnormal_contact = {bad!r}\n'.replace("'", '"')
    with pytest.raises(ConfigError, match=r"normal_contact.*allowed: elastic, constrained"):
        vehicle_from_text(text, source="<bad>")


def test_constrained_without_a_table_contact_is_refused():
    """On a vehicle without table contacts the option would change nothing: refused, not ignored."""
    text = 'name = "x"\nnormal_contact = "constrained"\n[[bodies]]\nname = "b"\nkind = "rigid"\nmass = "1"\n' \
           'inertia = [1, 1, 1]\ndofs = ["y"]\n'
    with pytest.raises(ConfigError, match="acts on table contacts, and this vehicle has none"):
        vehicle_from_text(text, source="<no table>")


def test_hunting_amplitude_within_one_percent_of_the_elastic_contacts(cars):
    """The settled cycle at 120 m/s (the car hunts from 109 m/s): the lateral half-range of the
    leading wheelset over the last 4 s of 24 s from the same start. Measured: -0.3 %."""
    (elastic, pe), (rigid, pr) = cars
    V = 120.0
    amp = []
    for model, p, method in ((elastic, pe, "DOP853"), (rigid, pr, "RK45")):
        x0 = model.equilibrium_state(p, V) + model.lateral_state(5e-3)
        tr = simulate(p, V, x0, 24.0, options=IntegratorOptions(rtol=1e-6, atol=1e-8, save_dt=0.005, method=method))
        assert tr.status == rh.Status.SUCCESS
        y = tr.states[tr.t_s >= 20.0, model.lateral_index]
        amp.append(0.5 * np.ptp(y))
    assert amp[0] > 3e-3   # hunting
    assert amp[1] == pytest.approx(amp[0], rel=1e-2)


def test_in_a_curve_the_constrained_car_curves_and_loses_stability_as_the_elastic_one(cars):
    """The 1600 m curve with 110 mm cant (DYTSI's): the quasi-static curving position (weight and
    centrifugal force in the load balance) equals the elastic car's (the wheelsets' 3.3 mm to
    1e-4, the bodies to 1e-3), and the curve's critical speed agrees to 1 % (measured 26.624 against 26.615 m/s).
    At 8.98 m/s Newton's first step from x = 0 leaves the contact table: kept inside the model's
    domain, Newton finds the equilibrium (outside, it ended on a singular Jacobian)."""
    (elastic, pe), (rigid, pr) = cars
    curve = {"curve_radius": 1600.0, "cant": 0.073399221302151}
    pe, pr = pe.replace(**curve), pr.replace(**curve)
    xe = elastic.equilibrium_state(pe, 30.0)
    xr = rigid.equilibrium_state(pr, 30.0)
    # measured: wheelsets 1e-5, bodies 1.2e-4 (the elastic wheelsets roll and sink by the curve's
    # load transfer over their contact compliance, ~0.2 um)
    for names, rel in ((("ws1.y", "ws2.y", "ws3.y", "ws4.y", "ws1.psi", "ws4.psi"), 1e-4),
                       (("frame1.y", "frame2.psi", "car.y", "car.phi"), 1e-3)):
        for name in names:
            a, b = xe[elastic.state_names.index(name)], xr[rigid.state_names.index(name)]
            assert b == pytest.approx(a, rel=rel), name
    assert abs(xe[elastic.state_names.index("ws1.y")]) > 3e-3
    ok, _ = rigid.equilibrium_packed(32.3278 / 3.6, np.array(rigid.pack(pr)))
    assert ok
    ve = rh.critical_speed(pe)
    vr = rh.critical_speed(pr)
    assert ve.status == vr.status == rh.Status.SUCCESS
    assert vr.critical_speed_ms == pytest.approx(ve.critical_speed_ms, rel=1e-2)


def test_the_gap_to_the_elastic_contact_is_the_rate_of_its_deflections(cars, critical_speeds):
    """Where the constrained contact's +0.5 % in Vc comes from: the elastic car's linearization
    with its wheelsets' z, phi eliminated quasi-statically (their ~266 Hz modes are 50 times the
    hunting frequency: zero acceleration, deflections q = G s of the slow states s). Without the
    deflections' rates in the forces the reduced Vc is the constrained car's to 0.1 % (measured
    109.4998 against 109.5739: the deflections' geometry); with the rates, dq/dt = G ds/dt,
    which involves the slow accelerations, it is the elastic car's to 1e-5 (measured 4e-7). So
    the gap is the deflection rates, which no explicit rigid model has."""
    (elastic, pe), _ = cars
    names = elastic.state_names
    q = [i for i, n in enumerate(names) if n.startswith("ws") and n.split(".")[1] in ("z", "phi")]
    u = [names.index(names[i] + "d") for i in q]
    s = [i for i in range(len(names)) if i not in q and i not in u]

    def abscissa(V, rates):
        J = elastic.jacobian(pe, V, elastic.equilibrium_state(pe, V))
        G = -np.linalg.solve(J[np.ix_(u, q)], J[np.ix_(u, s)])
        A = J[np.ix_(s, s)] + J[np.ix_(s, q)] @ G
        if rates:
            A = np.linalg.solve(np.eye(len(s)) - J[np.ix_(s, u)] @ G, A)
        w = np.linalg.eigvals(A)
        return (w.real - 1e-9 * np.abs(w)).max()   # the frame's pitch is undamped: not a loss

    v_rates = brentq(abscissa, 100.0, 118.0, args=(True,), xtol=1e-9)
    v_static = brentq(abscissa, 100.0, 118.0, args=(False,), xtol=1e-9)
    ve, vr = (r.critical_speed_ms for r in critical_speeds)
    assert v_rates == pytest.approx(ve, rel=1e-5)
    assert v_static == pytest.approx(vr, rel=1e-3)
    assert abs(v_static - ve) > 4e-3 * ve


def test_a_wheel_the_rail_would_have_to_pull_is_a_failure_not_a_result(cars):
    """The leading frame rolled by 0.03 rad leaves its wheelsets' left wheels 11 kN of their
    66.6 kN (the primary springs' moment): finite, every load positive. At 0.05 rad the balance would
    need a negative left load: the wheel would lift off the profiles, which the constrained
    wheelset cannot, so the field is NaN and a simulation that gets there does not succeed."""
    (_, _), (rigid, pr) = cars
    roll = rigid.state_names.index("frame1.phi")
    x = np.zeros(rigid.dim)
    x[roll] = 0.03
    f, FM = _field_loads(rigid, pr, 100.0, x)
    loads = FM[:, VK.FM_LOAD:][FM[:, VK.FM_LOAD] > 0]
    assert np.isfinite(f).all() and len(loads) == 4 and 5e3 < loads.min() < 2e4
    x[roll] = 0.05
    f, _ = _field_loads(rigid, pr, 100.0, x)
    assert np.isnan(f).any()
    x[roll] = 0.03
    x[rigid.state_names.index("frame1.phid")] = 1.0     # rolling on into the lift
    tr = simulate(pr, 100.0, x, 1.0, options=IntegratorOptions(method="RK45"))
    assert tr.status != rh.Status.SUCCESS and tr.t_s[-1] < 0.1
