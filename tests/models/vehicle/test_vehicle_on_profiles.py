"""Vehicles whose contact table is computed from wheel and rail profiles (docs/vehicles.md, docs/profiles.md).

Each test compares the pipeline profiles -> contact geometry -> RSGEO table -> vehicle -> linear
critical speed with something computed another way: DYTSI's eigenvalue analysis of its own table,
a table written in closed form, the equivalent conicity's scaling, the static balance of loads.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from railhopf.linear import critical_speed
from railhopf.models.params import load_preset
from railhopf.models.registry import get_model
from railhopf.models.vehicle.builder import vehicle_from_text, vehicle_from_toml
from railhopf.models.vehicle.contact_table import COLUMNS, builtin_contact_table
from railhopf.models.vehicle.loads import WheelLoadWarning
from railhopf.wheelrail.hertz import hertz_ellipse
from railhopf.wheelrail.kalker import kalker_coefficients
from railhopf.wheelrail.tables import write_rsgeo_columns

REPO = Path(__file__).resolve().parents[3]
SHARED = REPO.parent / "shared" / "data"
VEHICLES = REPO / "src" / "railhopf" / "models" / "vehicle" / "vehicles"
# the car's and bogie's linear search range [m/s]: their hunting onsets lie in 40-200 m/s on every
# table used here, and 60 grid speeds keep the first crossing bracketed
VMIN, VMAX = 20.0, 250.0
# the bogie carries half the car body through its secondary springs' preloads
BOGIE_WHEEL_LOAD = '"(m_car / 2 + m_f + 2 * m_w) * g / 4"'


def _vehicle(tmp_path, text: str, name: str = "vehicle.toml"):
    f = tmp_path / name
    f.write_text(text)
    return vehicle_from_toml(f)


def _cli_vc(toml_path: Path, *sets: str) -> float:
    """The linear critical speed [m/s] of the documented command (docs/profiles.md), --json."""
    import json

    from typer.testing import CliRunner

    from railhopf.cli import app

    args = ["critical-speed", "--model", str(toml_path), "--preset", "dytsi", "--vmin", str(VMIN), "--vmax",
            str(VMAX), "--unit", "ms", "--json"]
    for s in sets:
        args += ["--set", s]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 0, r.output
    return json.loads(r.stdout)["critical_speed_ms"]


def _vc(params) -> float:
    r = critical_speed(params, vmin=VMIN, vmax=VMAX)
    assert r.status.ok, r.status
    return r.critical_speed_ms


def test_shipped_table_read_back_gives_dytsi_critical_speed(tmp_path):
    """The shipped RSGEO_1o40 table, written out by the writer of the profile pipeline (11
    significant digits) and read back as a file through ``base`` + ``contact.table``, gives the
    car of DYTSI's eigenvalue analysis, 109.01 m/s (benchmarks/dytsi_reference.json; railhopf's
    built-in car 109.0064): the rows round-trip to 1e-10 relative, far below what moves Vc by
    0.01 m/s, and base/contact replace the table and nothing else (equal to the built-in car to
    1e-6 relative, the Brent tolerance's order on ~100 m/s)."""
    t = builtin_contact_table("RSGEO_1o40", "spline")
    cols = np.column_stack([getattr(t, c) for c in COLUMNS])
    write_rsgeo_columns(t.y, cols, tmp_path / "car_table.dat")
    m = _vehicle(tmp_path, 'base = "cooperrider-car"\nname = "car-read-back"\n'
                 'contact = { table = "car_table.dat", interpolation = "spline" }\n')
    vc = _vc(load_preset("dytsi", model=m))
    assert vc == pytest.approx(109.01, abs=0.01)
    assert vc == pytest.approx(_vc(load_preset("dytsi", model="cooperrider-car")), rel=1e-6)


# --- a conical wheel on a circular rail head: the table in closed form -------------------------
LAM, R_RAIL, R0, A_TAPE, GAUGE, DEPTH, LOAD = 0.05, 0.3, 0.425, 0.75, 1.435, 0.002, 5.0e4


def _cone_closed_form(y):
    """Roll, and the right wheel's contact angle, rolling radius and contact position, of a rigid
    cone wheelset (slope LAM) on circular rails (radius R_RAIL) at displacement y (the frame of
    railhopf.wheelrail: y > 0 to the right). Each generatrix is tangent to its rail circle: the
    two tangency conditions are linear in the wheelset's height, which leaves one equation in
    the roll."""
    k = 1.0 / math.sqrt(1 + LAM * LAM)
    yr = 0.5 * GAUGE + math.sqrt(R_RAIL**2 - (R_RAIL - DEPTH) ** 2)   # crown of the right rail

    def geometry(phi):
        c, s = math.cos(phi), math.sin(phi)
        n_r = k * np.array([-LAM * c - s, -LAM * s + c])
        n_l = k * np.array([LAM * c - s, LAM * s + c])
        q_r = np.array([y + A_TAPE * c + R0 * s, A_TAPE * s - R0 * c])
        q_l = np.array([y - A_TAPE * c + R0 * s, -A_TAPE * s - R0 * c])
        o_r, o_l = np.array([yr, -R_RAIL]), np.array([-yr, -R_RAIL])
        h = (R_RAIL - (q_r - o_r) @ n_r) / n_r[1]
        return h, (q_l + np.array([0, h]) - o_l) @ n_l - R_RAIL, n_r, o_r, c, s

    phi = brentq(lambda p: geometry(p)[1], -0.02, 0.02, xtol=1e-16)
    h, _, n, o, c, s = geometry(phi)
    xc = o + R_RAIL * n
    rel = xc - np.array([y, h])
    sw = c * rel[0] + s * rel[1] - A_TAPE          # on the wheel profile, from the tape circle
    return {"r": R0 - LAM * sw, "delta": math.atan2(-n[0], n[1]), "offset": A_TAPE + sw,
            "z": xc[1], "u": xc[0] - yr}


def _closed_form_table(ys):
    """The RSGEO columns of the cone on circles: the geometry in closed form, Hertz at
    A = cos(delta) / (2 r), B = 1 / (2 R_RAIL) (a cone is straight across), N0 = LOAD / cos(delta),
    Kalker's coefficients of that ellipse (the same Hertz and Kalker functions as the
    pre-processor: what is checked is the geometry and the pipeline, not Kalker's table)."""
    rows = []
    for y in ys:
        # RSGEO row y is the left wheel at -y, for a symmetric wheelset the right wheel at y
        g = _cone_closed_form(y)
        n0 = LOAD / math.cos(g["delta"])
        a, b, q0, _ = hertz_ellipse(np.array([0.5 * math.cos(g["delta"]) / g["r"]]), np.array([0.5 / R_RAIL]),
                                    np.array([n0]), 2.1e11, 0.28)
        c11, c22, c23, _ = kalker_coefficients(a, b, 0.28)
        rows.append([n0, g["delta"], a[0], b[0], g["offset"], g["r"], c11[0], c22[0], c23[0], g["z"], q0[0], g["u"]])
    return np.array(rows)


def _cone_profiles(tmp_path):
    s = np.linspace(-0.070, 0.060, 261)
    np.savetxt(tmp_path / "cone.txt", np.column_stack([s, -LAM * s]))
    u = np.linspace(-0.040, 0.040, 321)
    np.savetxt(tmp_path / "circle.txt", np.column_stack([u, np.sqrt(R_RAIL**2 - u**2) - R_RAIL]))


def test_cone_on_circular_rail_through_the_preprocessor_equals_closed_form_table(tmp_path):
    """The bogie on the pre-processor's table of a cone (lambda = 0.05) on circular rail heads has
    the linear critical speed of the same bogie on the table written in closed form, to 1e-4
    relative. The geometry agrees to ~1e-9 m and 1e-7 rad (tests/wheelrail, cone test); a slope
    error e in the rolling radius moves Vc by ~e/2 relative (Vc ~ lambda^-1/2), so 1e-4 leaves
    room for the sampled rail's curvature in B (Hertz) and the two tables' 11-digit rounding."""
    _cone_profiles(tmp_path)
    ys = np.linspace(-0.010, 0.010, 201)
    write_rsgeo_columns(ys, _closed_form_table(ys), tmp_path / "cone_closed_form.dat")
    common = 'base = "cooperrider-bogie"\n'
    closed = _vehicle(tmp_path, common + 'name = "bogie-cone-closed-form"\n'
                      'contact = { table = "cone_closed_form.dat" }\n', "closed.toml")
    pre = _vehicle(tmp_path, common + 'name = "bogie-cone-profiles"\n'
                   'contact = { wheel = "cone.txt", rail = "circle.txt", units = "m", inclination = 0, '
                   f'gauge = {GAUGE}, gauge_depth = {DEPTH}, flange_back = 1.360, radius = {R0}, '
                   f'wheel_load = {LOAD}, points = 201 }}\n', "pre.toml")
    with warnings.catch_warnings():
        # LOAD is not the bogie's wheel load: both tables assume the same one, which is the comparison
        warnings.simplefilter("ignore", WheelLoadWarning)
        vc_closed = _vc(load_preset("dytsi", model=closed))
        vc_pre = _vc(load_preset("dytsi", model=pre))
    assert vc_pre == pytest.approx(vc_closed, rel=1e-4)


# --- the car on S1002 / 60E1 1:40 ------------------------------------------------------------
CAR_ON_PROFILES = """base = "cooperrider-car"
name = "cooperrider-car-s1002-60e1"
contact = { wheel = "S1002", rail = "60E1", inclination = "1/40", gauge = 1.435, flange_back = 1.360, radius = 0.425 }
"""


@pytest.fixture(scope="module")
def car_on_profiles(tmp_path_factory):
    d = tmp_path_factory.mktemp("car")
    (d / "car-s1002.toml").write_text(CAR_ON_PROFILES)
    return d / "car-s1002.toml"


def _local_conicity(model, params) -> float:
    """lambda = (dr/dy at y = 0) of the table this parameter set runs on (the left wheel's r(y);
    Delta r = 2 lambda y): what the linear analysis linearises."""
    b = model.validate.__self__  # the builder behind the model
    key = next(iter(b.profile_specs))
    t = b.table_at(key, {n: getattr(params, n) for n in model.parameter_names})
    return t.evaluate(0.0)["rolling_radius"][1]


def test_car_on_s1002_60e1_critical_speed_moves_with_the_gauge_as_the_conicity(car_on_profiles):
    """The car on S1002/60E1 1:40 has a finite linear critical speed (~51 m/s in DYTSI's preset:
    the pair's local conicity at y = 0 is 0.11, four times the shipped table's 0.029). Widening
    the gauge 1435 -> 1440 mm moves the rails' crowns outwards under the wheels' flatter tread:
    the conicity falls (0.11 -> 0.02) and Vc rises. Size: a creep-dominated bogie's Vc scales as
    lambda^-1/2 (Wickens; Klingel's kinematic wavelength), so log(Vc ratio) / log(lambda ratio)
    is about -1/2; the gravitational stiffness and the contact-angle terms make the car's
    exponent differ by a few tenths (-0.6 measured), hence the band -0.3 ... -0.8."""
    m = get_model(str(car_on_profiles))
    p = load_preset("dytsi", model=m)
    with warnings.catch_warnings():
        warnings.simplefilter("error", WheelLoadWarning)   # the default wheel load is the car's
        wide = p.replace(gauge=1.440)
    # the command of docs/profiles.md at 1435 mm, the documented Python loop's body at 1440 mm
    vc, vc_wide = _cli_vc(car_on_profiles), _vc(wide)
    assert 30.0 < vc < 80.0
    lam, lam_wide = _local_conicity(m, p), _local_conicity(m, wide)
    assert lam_wide < lam
    assert vc_wide > vc
    exponent = math.log(vc_wide / vc) / math.log(lam_wide / lam)
    assert -0.8 < exponent < -0.3


# --- wheel loads --------------------------------------------------------------------------------
def _load_warnings(params_factory) -> list:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        params_factory()
    return [w for w in caught if issubclass(w.category, WheelLoadWarning)]


def test_wheel_load_warning_fires_without_preloads_and_not_for_builtins():
    """A bogie whose vertical springs carry no preload (the user's case: a bogie written from
    docs/vehicles.md without them) presses its wheels with its own weight only; the check
    compares the equilibrium's normal load with the table's N0 and warns. Closed form of the
    ratio: the frame's weight splits between the primary springs (4 k3, on the wheels) and the
    secondary ones to the fixed car body (2 k5), so a wheel carries (m_f 4k3/(4k3 + 2k5) + 2 m_w)
    g / 4, N = that / cos(delta), against the table's N0 -- 17.8 %. The Hertz contact's
    compliance (1.5 N0/q0 = 1.4e9 N/m, 400 times k3) shifts the split by ~1e-4 relative, hence
    1e-3. The built-in vehicles carry their table's load to 0.1 % (docs/vehicles.md), inside 5 %."""
    from railhopf.models.vehicle.loads import wheel_loads

    text = (VEHICLES / "cooperrider_bogie.toml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("preload")]
    free = vehicle_from_text("\n".join(lines).replace('name = "cooperrider-bogie"', 'name = "bogie-no-preload"'),
                             source="<no preload>")
    caught = _load_warnings(lambda: load_preset("dytsi", model=free))
    assert len(caught) == 1
    assert "ws1" in str(caught[0].message) and "preload" in str(caught[0].message)
    p = load_preset("dytsi", model=free)
    k3, k5 = 4 * p.k3, 2 * p.k5
    load = (p.m_f * k3 / (k3 + k5) + 2 * p.m_w) * p.g / 4
    row = builtin_contact_table("RSGEO_1o40", "spline").evaluate(0.0)
    expected = load / math.cos(row["contact_angle"][0]) / row["N0"][0]
    ratio = wheel_loads(free.validate.__self__, p)[0]["ratio"]
    assert ratio == pytest.approx(expected, rel=1e-3)
    for name in ("cooperrider-car", "cooperrider-bogie"):
        for preset in ("dytsi", "physical"):
            assert _load_warnings(lambda: load_preset(preset, model=name)) == []


def test_default_wheel_load_of_a_profile_table_is_the_weight_per_wheel(tmp_path):
    """Without ``wheel_load`` the table is computed for the vehicle's weight over its wheels: right
    for the car (no warning), wrong for the bogie under a fixed car body (half the car's weight
    comes in through preloads from the ground), which the check reports; with the bogie's own
    load it is silent."""
    prof = 'contact = { wheel = "S1002", rail = "60E1", inclination = "1/40", radius = 0.425, points = 201%s }\n'
    bad = _vehicle(tmp_path, f'base = "cooperrider-bogie"\nname = "bogie-default-load"\n{prof % ""}', "a.toml")
    assert len(_load_warnings(lambda: load_preset("dytsi", model=bad))) == 1
    good = _vehicle(tmp_path, 'base = "cooperrider-bogie"\nname = "bogie-own-load"\n'
                    + prof % f", wheel_load = {BOGIE_WHEEL_LOAD}", "b.toml")
    assert _load_warnings(lambda: load_preset("dytsi", model=good)) == []


def test_measured_rail_from_a_miniprof_file(tmp_path):
    """A measured rail (the Manchester benchmark's UIC60, MiniProf .ban, already inclined 1:40:
    inclination 0) under S1002 wheels, by the command of docs/profiles.md: the car runs on it
    with the critical speed of the generated 60E1 1:40 (50.93 m/s) to 5 %: the two rails agree to
    0.04 mm (docs/profiles.md), and the slope of Delta r at y = 0 that sets Vc moves with the
    crown's shape there; 0.6 % measured (51.23 m/s)."""
    import shutil

    ban = SHARED / "mbench" / "MBench_UIC60_v3.ban"
    if not ban.exists():
        pytest.skip(f"shared reference data not found: {ban}")
    shutil.copy(ban, tmp_path / ban.name)   # beside the TOML, as docs/profiles.md has it
    toml = tmp_path / "car-measured.toml"
    toml.write_text('base = "cooperrider-car"\nname = "car-measured-rail"\n'
                    'contact = { wheel = "S1002", rail = "MBench_UIC60_v3.ban", inclination = 0, radius = 0.425 }\n')
    assert _cli_vc(toml) == pytest.approx(50.93, rel=0.05)
