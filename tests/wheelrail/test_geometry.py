"""Contact geometry: a cone on a circular rail (closed form), the Manchester benchmark A-2.2
against CONTACT, the RSGEO round trip, Hertz and Kalker against independent values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from railhopf.errors import ParameterError
from railhopf.models.vehicle.contact_table import COLUMNS, load_contact_table
from railhopf.results import Status
from railhopf.wheelrail.geometry import GeometryOptions, Track, Wheelset, contact_geometry
from railhopf.wheelrail.hertz import hertz_ellipse
from railhopf.wheelrail.kalker import kalker_coefficients
from railhopf.wheelrail.profiles import Profile, read_profile, s1002
from railhopf.wheelrail.tables import rsgeo_columns, write_csv, write_json, write_rsgeo

from ._data import shared_file
from ._mbench import read_ref_out

LAM, R_RAIL, R0, A_TAPE, GAUGE, DEPTH = 0.05, 0.3, 0.46, 0.75, 1.435, 0.002


def _cone_on_circle():
    s = np.linspace(-0.060, 0.060, 241)
    wheel = Profile("wheel", s, -LAM * s, name="cone")
    u = np.linspace(-0.040, 0.040, 321)
    rail = Profile("rail", u, np.sqrt(R_RAIL**2 - u**2) - R_RAIL, name="circle")
    ws = Wheelset(wheel, rolling_radius=R0, flange_back_spacing=1.360, flange_back_y=-0.070)
    tr = Track(rail, gauge=GAUGE, gauge_depth=DEPTH)
    return ws, tr


def _closed_form(y):
    """Roll, contact angles and rolling radii of a rigid cone wheelset on circular rails.

    Each wheel's generatrix is a line; it touches its rail circle (centre O, radius R) when O lies
    R below it. Both conditions are linear in the wheelset's height h; eliminating h leaves one
    equation in the roll phi. The contact is the foot of the perpendicular from O."""
    k = 1.0 / math.sqrt(1 + LAM * LAM)
    yr = 0.5 * GAUGE + math.sqrt(R_RAIL**2 - (R_RAIL - DEPTH) ** 2)

    def geometry(phi):
        c, s = math.cos(phi), math.sin(phi)
        n_r = k * np.array([-LAM * c - s, -LAM * s + c])
        n_l = k * np.array([LAM * c - s, LAM * s + c])
        q_r = np.array([y + A_TAPE * c + R0 * s, A_TAPE * s - R0 * c])
        q_l = np.array([y - A_TAPE * c + R0 * s, -A_TAPE * s - R0 * c])
        o_r, o_l = np.array([yr, -R_RAIL]), np.array([-yr, -R_RAIL])
        # (q + (0, h) - o) . n = R  ->  h
        h = (R_RAIL - (q_r - o_r) @ n_r) / n_r[1]
        resid = (q_l + np.array([0, h]) - o_l) @ n_l - R_RAIL
        return h, resid, n_r, n_l, o_r, o_l, c, s

    phi = brentq(lambda p: geometry(p)[1], -0.02, 0.02, xtol=1e-16)
    h, _, n_r, n_l, o_r, o_l, c, s = geometry(phi)
    out = {"roll": phi, "lift": h}
    for side, n, o, sg in (("right", n_r, o_r, 1.0), ("left", n_l, o_l, -1.0)):
        xc = o + R_RAIL * n
        rel = xc - np.array([y, h])
        yw = c * rel[0] + s * rel[1]  # rotate back into the wheelset frame
        sw = sg * yw - A_TAPE
        out[side] = {"r": R0 - LAM * sw, "delta": math.atan2(-sg * n[0], n[1]), "s": sw}
    return out


def test_cone_on_circular_rail_against_closed_form():
    ws, tr = _cone_on_circle()
    ys = np.linspace(-0.008, 0.008, 17)
    g = contact_geometry(ws, tr, ys)
    assert all(s is Status.SUCCESS for s in g.status)
    ref = [_closed_form(y) for y in ys]
    dr = np.array([r["right"]["r"] - r["left"]["r"] for r in ref])
    # the wheel is a straight line (exact in its spline), the rail circle is interpolated
    # linearly between 0.01 mm samples (height error h^2 / 8R = 4e-11 m) and the minimum is
    # refined by a parabola: Delta r to 1e-9 m (Klingel's linear value 2 lambda y is 1e-4 off)
    np.testing.assert_allclose(g.delta_r_m, dr, atol=1e-9)
    # contact angle = lambda's angle +- roll, exactly: slope of the rail circle at the contact,
    # linear between samples of the derivative: 1e-7 rad
    np.testing.assert_allclose(g.right.contact_angle_rad, [r["right"]["delta"] for r in ref], atol=1e-7)
    np.testing.assert_allclose(g.left.contact_angle_rad, [r["left"]["delta"] for r in ref], atol=1e-7)
    np.testing.assert_allclose(g.right.contact_angle_rad - g.left.contact_angle_rad, 2 * g.roll_rad, atol=2e-7)
    # roll: the two gaps are equalised to the roll tolerance; the Delta r-level error above gives 1e-9 rad
    np.testing.assert_allclose(g.roll_rad, [r["roll"] for r in ref], atol=1e-9)
    h0 = _closed_form(0.0)["lift"]
    np.testing.assert_allclose(g.lift_m, [r["lift"] - h0 for r in ref], atol=1e-9)
    np.testing.assert_allclose(g.right.contact_y_wheel_m, [r["right"]["s"] for r in ref], atol=1e-7)
    assert not g.jumps and not np.any(g.right.two_point)


def _mbench_geometry(ys):
    wheel = read_profile(shared_file("mbench", "MBench_S1002_v3.prw"))
    rail = read_profile(shared_file("mbench", "MBench_UIC60_v3.prr"))
    # the benchmark's set-up: flange back 70 mm from the tape circle (the file's first point is
    # 69.6 mm), flange backs 1360 mm apart, gauge 1435 at 14 mm, the rail already canted 1:40
    ws = Wheelset(wheel, rolling_radius=0.46, flange_back_spacing=1.360, flange_back_y=-0.070)
    return contact_geometry(ws, Track(rail, gauge=1.435), ys)


@pytest.fixture(scope="module")
def mbench():
    ys = np.round(np.linspace(-0.010, 0.010, 401), 12)
    g = _mbench_geometry(ys)
    right = read_ref_out(shared_file("mbench", "mbench_a22_right.ref_out"))
    left = read_ref_out(shared_file("mbench", "mbench_a22_left.ref_out"))
    return g, right, left


def test_mbench_rail_placement(mbench):
    g, _, _ = mbench
    # CONTACT's README: the rail's gauge point is at y_r = -43.031 mm, i.e. its origin is
    # 1435 / 2 + 43.031 mm from the track centre (the prr's own points: to 1 um)
    assert g.rail_offset_m[0] * 1e3 == pytest.approx(717.5 + 43.031, abs=2e-3)
    assert g.tape_circle_offset_m == pytest.approx((0.75, 0.75))


def _rows(g, cases):
    for case in cases:
        i = int(np.argmin(np.abs(g.y_m - case["y_ws"] * 1e-3)))
        assert abs(g.y_m[i] - case["y_ws"] * 1e-3) < 1e-12
        yield case["y_ws"], i, case["patches"][0], case["roll_ws"]


def test_mbench_a22_positions_and_angles_against_contact(mbench):
    g, right, left = mbench
    for cases, w, sg in ((right, g.right, 1.0), (left, g.left, -1.0)):
        for y_mm, i, p, roll in _rows(g, cases):
            # CONTACT's left-pair coordinates are positive towards the track centre; ours are
            # negative there for both sides
            s_ref, u_ref, d_ref = sg * p["ycp_w"], sg * p["ycp_r"], abs(p["deltcp"])
            if 2.0 <= y_mm <= 4.0 or y_mm >= 7.0:
                # single-point contact away from jumps: rigid vs elastic (CONTACT's reference
                # point is the patch's weighted centre on a ~10 mm wide patch) and CONTACT's yaw
                # of 2.4 mrad/mm: 0.2 mm (measured: <= 0.18 mm, the left wheel at 2 mm)
                assert w.contact_y_wheel_m[i] * 1e3 == pytest.approx(s_ref, abs=0.2), (y_mm, sg)
                assert w.contact_y_rail_m[i] * 1e3 == pytest.approx(u_ref, abs=0.2), (y_mm, sg)
            # contact angle: 0.01 rad on the tread, 0.02 rad on the flange (measured 0.018 at
            # 6.5 mm, where the contact has just jumped onto the flank)
            if y_mm >= 1.0 and not 4.75 < y_mm < 5.25:
                tol = 0.02 if d_ref > 0.5 else 0.01
                assert w.contact_angle_rad[i] == pytest.approx(d_ref, abs=tol), (y_mm, sg)
            # roll: CONTACT iterated it for equal elastic approaches; rigid differs by a few %
            assert g.roll_rad[i] == pytest.approx(-roll, rel=0.05, abs=2e-5), y_mm


def test_mbench_a22_delta_r_on_the_tread(mbench):
    g, right, left = mbench
    for (y_mm, i, pr, _), (_, _, pl, _) in zip(_rows(g, right), _rows(g, left)):
        if 1.5 <= y_mm <= 4.5:
            # CONTACT's wheel radius at its reference point: r0 + ZCP(W) + approach (its README)
            dr_ref = (pr["zcp_w"] + pr["approach"]) - (pl["zcp_w"] + pl["approach"])
            # 0.01 mm on the tread (measured: 0.009 at 1.5 mm, <= 0.0035 from 2 mm)
            assert g.delta_r_m[i] * 1e3 == pytest.approx(dr_ref, abs=0.01), y_mm


def test_mbench_a22_jumps_where_contact_jumps(mbench):
    g, right, _ = mbench
    ref = [(c["y_ws"], c["patches"][0]["ycp_w"]) for c in right]
    ref_jumps = [(a[0], b[0]) for a, b in zip(ref, ref[1:]) if abs(b[1] - a[1]) > 5.0]
    # CONTACT (0.5 mm steps): the right wheel's contact jumps in (0, 0.5), (4.5, 5.0), (6.0, 6.5) mm
    assert ref_jumps == [(0.0, 0.5), (4.5, 5.0), (6.0, 6.5)]
    # ours, bisected to 0.1 um: 0.2094 mm (2.2 -> -8.0 mm on the wheel), 4.8485 mm (-17.9 -> -28.3)
    # and 6.2518 mm (-35.2 -> -38.4, onto the flange flank)
    ours = [j for j in g.jumps if j.side == "right" and j.y_interval_m[0] >= 0 and abs(j.to_y_wheel_m - j.from_y_wheel_m) > 2e-3]
    assert len(ours) == len(ref_jumps)
    for j, (lo, hi) in zip(sorted(ours, key=lambda j: j.y_interval_m), ref_jumps):
        assert lo * 1e-3 <= j.y_interval_m[0] and j.y_interval_m[1] <= hi * 1e-3 + 1e-12
        assert j.y_interval_m[1] - j.y_interval_m[0] <= g.options.jump_resolution_m
        assert j.status is Status.BRACKETED
    # by symmetry the left wheel jumps at the mirrored y
    left = sorted((round(-j.y_interval_m[1], 9), round(-j.y_interval_m[0], 9)) for j in g.jumps if j.side == "left")
    rightj = sorted((round(j.y_interval_m[0], 9), round(j.y_interval_m[1], 9)) for j in g.jumps if j.side == "right")
    assert left == rightj
    # at the centred position the tread has two near-equal minima (8 um apart): two-point contact
    i0 = int(np.argmin(np.abs(g.y_m)))
    assert g.right.two_point[i0] and g.right.secondary_gap_m[i0] < 2e-5


def test_rsgeo_round_trip_through_the_vehicle_reader(tmp_path):
    ys = np.linspace(-0.008, 0.008, 161)
    g = contact_geometry(Wheelset(s1002()), Track(_rail_60e1_upright(), inclination=1 / 40), ys)
    path = write_rsgeo(g, tmp_path / "table.dat")
    t = load_contact_table(path)
    yt, cols = rsgeo_columns(g)
    np.testing.assert_allclose(t.y, yt, rtol=0, atol=1e-15)
    for k, name in enumerate(COLUMNS):
        # 11 significant digits in the file
        np.testing.assert_allclose(getattr(t, name), cols[:, k], rtol=1e-10, atol=1e-20, err_msg=name)
    # the table is the left wheel's with y > 0 towards it; for a symmetric wheelset it equals our
    # right wheel at the same y
    np.testing.assert_allclose(t.rolling_radius, g.right.rolling_radius_m, rtol=1e-10)
    write_csv(g, tmp_path / "g.csv")
    head = (tmp_path / "g.csv").read_text().splitlines()[0]
    assert head.startswith("y_m,roll_rad,lift_m,delta_r_m")
    write_json(g, tmp_path / "g.json")


def _rail_60e1_upright():
    from railhopf.wheelrail.profiles import rail_60e1

    return rail_60e1(0.0)


def test_hertz_against_closed_forms():
    # circle: a^3 = 3 N R / (4 E*), approach a^2 / R (Hertz), with A = B = 1 / (2 R)
    E, nu, N, R = 2.1e11, 0.3, 1e5, 0.2
    estar = E / (2 * (1 - nu**2))
    a, b, q, p0 = hertz_ellipse(1 / (2 * R), 1 / (2 * R), N, E, nu)
    a_ref = (3 * N * R / (4 * estar)) ** (1 / 3)
    assert a[0] == pytest.approx(a_ref, rel=1e-12) and b[0] == pytest.approx(a_ref, rel=1e-12)
    assert q[0] == pytest.approx(a_ref**2 / R, rel=1e-12)
    # ellipse: Hertz's scaling with the load, exact for any eccentricity: a, b ~ N^(1/3),
    # approach ~ N^(2/3) (the eccentricity depends on the curvatures only); bisection to 1e-18 in
    # e^2 leaves rounding
    a1, b1, q1, _ = hertz_ellipse(1.1, 4.0, 1e5, E, nu)
    a2, b2, q2, _ = hertz_ellipse(1.1, 4.0, 2e5, E, nu)
    assert q2[0] / q1[0] == pytest.approx(2 ** (2 / 3), rel=1e-10)
    assert a2[0] / a1[0] == pytest.approx(2 ** (1 / 3), rel=1e-10)
    assert a1[0] > b1[0]  # the major axis lies along the smaller curvature
    # the semi-axes swap with the curvatures
    a3, b3, q3, _ = hertz_ellipse(4.0, 1.1, 1e5, E, nu)
    assert (a3[0], b3[0], q3[0]) == pytest.approx((b1[0], a1[0], q1[0]), rel=1e-12)
    assert np.isnan(hertz_ellipse(-1.0, 1.0, 1e5)[0][0])


@pytest.mark.parametrize("theta_deg, m, n", [(30, 2.731, 0.493), (40, 2.136, 0.567), (50, 1.754, 0.641),
                                             (60, 1.486, 0.717), (80, 1.128, 0.893)])
def test_hertz_against_timoshenkos_table(theta_deg, m, n):
    # Timoshenko & Goodier's coefficients: a = m c, b = n c, c = (3 N / (4 E* (A + B)))^(1/3), with
    # cos(theta) = (B - A) / (A + B); the table's 3 decimals: 1e-3
    E, nu, N = 2.1e11, 0.3, 1e5
    estar = E / (2 * (1 - nu**2))
    c = math.cos(math.radians(theta_deg))
    A, B = 1.0, (1 + c) / (1 - c)
    a, b, _, _ = hertz_ellipse(A, B, N, E, nu)
    scale = (3 * N / (4 * estar * (A + B))) ** (1 / 3)
    assert a[0] / scale == pytest.approx(m, abs=1e-3)
    assert b[0] / scale == pytest.approx(n, abs=1e-3)


def test_kalker_against_dytsi_table():
    # DYTSI's RSGEO table lists a, b and c11, c22, c23 computed by another program from Kalker's
    # theory; within Kalker's table range (0.1 <= a/b <= 10) and nu = 0.28 our interpolation
    # agrees to a median 0.1 % (the table's 3 digits) and at most 3.3 % (c23 at a/b = 4.07, between
    # the table's rows b/a = 0.3 and 0.2, across which c23 rises by half; c11, c22 <= 0.9 %)
    d = np.loadtxt(shared_file("cooperrider", "RSGEO_1o40.dat"), skiprows=2)
    c11, c22, c23, outside = kalker_coefficients(d[:, 3], d[:, 4], 0.28)
    inside = ~outside
    for c, k in ((c11, 7), (c22, 8), (c23, 9)):
        rel = np.abs(c[inside] / d[inside, k] - 1)
        assert np.median(rel) < 2e-3
        assert rel.max() < (0.04 if k == 9 else 0.01)
    # circle, nu = 0.25: Kalker's table entry itself
    c = kalker_coefficients(1.0, 1.0, 0.25)
    assert (c[0][0], c[1][0], c[2][0]) == pytest.approx((4.12, 3.67, 1.47), abs=1e-12)


def test_bad_input_raises():
    ws, tr = _cone_on_circle()
    with pytest.raises(ParameterError, match="wheel profile"):
        Wheelset(tr.rail_right)
    with pytest.raises(ParameterError, match="gauge=2"):
        Track(tr.rail_right, gauge=2.0)
    with pytest.raises(ParameterError, match="strictly increasing"):
        contact_geometry(ws, tr, [0.001, 0.0])
    with pytest.raises(ParameterError, match="does not reach 14 mm"):
        contact_geometry(ws, Track(tr.rail_right), [0.0])
    with pytest.raises(ParameterError, match="wheel_step_m"):
        GeometryOptions(wheel_step_m=0.1)


def test_two_point_contact_of_a_wheel_with_two_equal_bumps():
    # a wheel with two equal bumps 10 mm either side of its tape circle on a circular rail head
    # centred under the tape circle: at y = 0 both bumps touch (a two-point contact with a zero
    # secondary gap), off centre the bump nearer the crown carries the contact, and the contact
    # jumps from one bump to the other at y = 0. The gap difference of the bumps grows like
    # 2 * 10 mm * y / R (R = 0.3 m): y / 15, so it exceeds the 0.1 mm threshold beyond |y| = 1.5 mm
    s = np.linspace(-0.030, 0.030, 1201)
    bumps = 0.5e-3 * (np.exp(-(((s - 0.01) / 0.003) ** 2)) + np.exp(-(((s + 0.01) / 0.003) ** 2)))
    wheel = Profile("wheel", s, bumps, name="two bumps")
    u = np.linspace(-0.040, 0.040, 321)
    rail = Profile("rail", u, np.sqrt(R_RAIL**2 - u**2) - R_RAIL, name="circle")
    ug = math.sqrt(R_RAIL**2 - (R_RAIL - DEPTH) ** 2)
    track = Track(rail, gauge=2 * (A_TAPE - ug), gauge_depth=DEPTH)  # the crown under the tape circle
    ws = Wheelset(wheel, rolling_radius=R0, flange_back_spacing=1.360, flange_back_y=-0.070)
    ys = np.linspace(-0.004, 0.004, 81)
    g = contact_geometry(ws, track, ys)
    i0 = 40
    assert g.y_m[i0] == 0.0

    def slope_balance(v):
        dF = 0.5e-3 * sum(-2 * (v - c) / 0.003**2 * math.exp(-(((v - c) / 0.003) ** 2)) for c in (0.01, -0.01))
        return dF - v / math.sqrt(R_RAIL**2 - v * v)

    tip = brentq(slope_balance, 0.009, 0.0105, xtol=1e-14)
    for w in (g.right, g.left):
        assert w.two_point[i0]
        # both tips touch: the gap of the second is rounding (the parabolic refinement: 1e-12 m)
        assert w.secondary_gap_m[i0] < 1e-10
        # each tip's contact is where the wheel's slope meets the crown's: F'(s) = s / sqrt(R^2 - s^2)
        # (the crown is under the tape circle and the roll is zero), 0.29 mm inside the bump's top;
        # sampling and refinement: 1e-6 m
        pair = sorted([w.contact_y_wheel_m[i0], w.secondary_y_wheel_m[i0]])
        assert pair == pytest.approx([-tip, tip], abs=1e-6)
        assert not np.any(w.two_point[np.abs(g.y_m) >= 0.002])
        assert np.all(w.two_point[np.abs(g.y_m) <= 0.001])
    jumps = [j for j in g.jumps if j.side == "right"]
    assert len(jumps) == 1
    lo, hi = jumps[0].y_interval_m
    assert lo <= 0.0 <= hi and hi - lo <= g.options.jump_resolution_m
    # from one tip to the other (the jump's bracket is 0.1 um wide: its points are the tips at y = 0)
    assert abs(jumps[0].to_y_wheel_m - jumps[0].from_y_wheel_m) == pytest.approx(2 * tip, abs=1e-5)
