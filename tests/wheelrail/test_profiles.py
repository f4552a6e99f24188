"""Profiles: readers against each other and the generators against the benchmark files."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from railhopf.errors import ConfigError, ParameterError
from railhopf.wheelrail.profiles import Profile, rail_60e1, read_profile, s1002, s1002_height

from ._data import shared_file


def _polyline_distance(points, line):
    """Distance of each point to a polyline (both (n, 2) arrays)."""
    a, b = line[:-1], line[1:]
    ab = b - a
    out = np.empty(len(points))
    for i, q in enumerate(points):
        t = np.clip(((q - a) * ab).sum(1) / (ab * ab).sum(1), 0.0, 1.0)
        out[i] = np.sqrt((((a + t[:, None] * ab) - q) ** 2).sum(1)).min()
    return out


def test_s1002_against_manchester_prw():
    w = read_profile(shared_file("mbench", "MBench_S1002_v3.prw"))
    assert w.kind == "wheel" and w.n == 399
    # the file's first point (y = +70 in SIMPACK's mirrored frame) is commented out: ours starts at -69.6
    assert w.y[0] == pytest.approx(-0.069612628, abs=1e-12) and w.y[-1] == pytest.approx(0.060, abs=1e-12)
    # the file prints 8 significant digits (5e-7 mm at 10 mm height); the README's two sources agree
    # to 1.6e-6 mm; 1e-3 mm is the brief's bound, far above both
    err_mm = np.abs(s1002_height(w.y * 1e3) - w.z * 1e3)
    assert err_mm.max() < 1e-3
    assert err_mm.max() < 5e-6  # the precision actually reached: a regression guard with 3x margin


def test_s1002_checks_of_the_standard():
    s = np.array([0.0, -55.0, -70.0])
    f = s1002_height(s)
    # F(0) = 0 (tape circle), flange height 28 mm at S = -55, flange back F = AH = 9.519259302
    assert f == pytest.approx([0.0, 28.0, 9.519259302], abs=1e-9)
    # flank angle of section E: atan(2.747477419) = 70.0 deg
    h = 1e-4
    slope = (s1002_height(-39.0 - h) - s1002_height(-39.0 + h)) / (2 * h)
    assert math.degrees(math.atan(slope)) == pytest.approx(70.0, abs=1e-3)
    p = s1002()
    assert p.kind == "wheel" and p.y[0] == pytest.approx(-0.070) and p.y[-1] == pytest.approx(0.060)


def test_60e1_inclined_against_manchester_prr():
    r = read_profile(shared_file("mbench", "MBench_UIC60_v3.prr"))
    g = rail_60e1(1 / 40)
    d_mm = _polyline_distance(np.column_stack([r.y, r.z]) * 1e3, np.column_stack([g.y, g.z]) * 1e3)
    # the README's two sources agree to 0.07 mm (measured here: 0.040 mm, on the R80 shoulder);
    # the brief's bound is 0.1 mm
    assert d_mm.max() < 0.1


def test_60e1_gauge_point_and_symmetry():
    g = rail_60e1(1 / 40)
    # the top lies between two samples 0.05 mm apart on the R300 crown: at most
    # (0.025 mm)^2 / (2 * 300 mm) = 1e-9 m below it
    assert g.z.max() == pytest.approx(0.0, abs=1.1e-9)
    # the README's derived fact: the point 14 mm below the top lies 43.0316 mm to the gauge side
    # of the highest point (quoted to 0.1 um; our arcs are joined by their own tangency, which
    # reproduces the README's tangent points to 0.5 um)
    gauge = g.y < -0.03
    y14 = np.interp(-0.014, g.z[gauge], g.y[gauge])
    assert y14 * 1e3 == pytest.approx(-43.0316, abs=1e-3)
    up = rail_60e1(0.0)
    # an upright head is symmetric, 72.0 mm wide at the end of the gauge-corner arc
    assert np.interp(0.0, up.y, up.z) == pytest.approx(0.0, abs=1e-12)
    z_left = np.interp(-0.030, up.y, up.z)
    z_right = np.interp(0.030, up.y, up.z)
    assert z_left == pytest.approx(z_right, abs=1e-9)


def test_miniprof_ban_equals_simpack_prr():
    a = read_profile(shared_file("mbench", "MBench_UIC60_v3.prr"))
    b = read_profile(shared_file("mbench", "MBench_UIC60_v3.ban"))
    # the same numbers in two formats (mirrored, z down, stray quotes): identical after conversion
    assert b.kind == "rail" and b.n == a.n
    np.testing.assert_array_equal(a.y, b.y)
    np.testing.assert_array_equal(a.z, b.z)


def test_plain_file_units_guessed_with_warning(tmp_path):
    p = tmp_path / "w.csv"
    s = np.linspace(-70, 60, 27)
    p.write_text("y_mm, z_mm\n" + "".join(f"{a:.6f}, {b:.6f}\n" for a, b in zip(s, s1002_height(s))))
    with pytest.warns(UserWarning, match="guessed 'mm'"):
        w = read_profile(p, "wheel")
    assert w.y[0] == pytest.approx(-0.070)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        w2 = read_profile(p, "wheel", units="mm")
    np.testing.assert_array_equal(w.z, w2.z)


@pytest.mark.parametrize(
    "body, match",
    [
        ("0 0\n1 1\n2 nan\n3 3\n4 4\n5 5\n", r"w\.txt, line 3: .*not finite"),
        ("0 0\n1 1\n2 2\n1.5 3\n4 4\n5 5\n", r"w\.txt, line 4: .*does not"),
        ("0 0\n1 1\n2 2\n", r"3 points; a profile needs at least 5"),
        ("0 0\n1 1\n2 x\n3 3\n4 4\n", r"line 3: .*not two numbers"),
    ],
)
def test_plain_file_defects_name_file_and_line(tmp_path, body, match):
    p = tmp_path / "w.txt"
    p.write_text(body)
    with pytest.raises(ConfigError, match=match) as exc:
        read_profile(p, "wheel", units="mm")
    assert "\n" not in str(exc.value)


def test_simpack_defect_names_the_line(tmp_path):
    src = shared_file("mbench", "MBench_UIC60_v3.prr").read_text().splitlines()
    # line 50 of the file is a point (points run from line 43 to 537): make it NaN
    assert not src[49].lstrip().startswith("!")
    src[49] = "nan\t3.8E+01"
    p = tmp_path / "bad.prr"
    p.write_text("\n".join(src) + "\n")
    with pytest.raises(ConfigError, match=r"bad\.prr, line 50: .*not finite"):
        read_profile(p)


def test_reader_rejects_missing_kind_and_bad_options(tmp_path):
    p = tmp_path / "w.txt"
    p.write_text("0 0\n1 1\n2 2\n3 3\n4 4\n")
    with pytest.raises(ConfigError, match="needs kind='wheel' or kind='rail'"):
        read_profile(p)
    with pytest.raises(ConfigError, match="did you mean 'wheel'"):
        read_profile(p, "whee")
    with pytest.raises(ConfigError, match="units='cm' is not allowed"):
        read_profile(p, "wheel", units="cm")
    with pytest.raises(ConfigError, match="no such file"):
        read_profile(tmp_path / "none.prw")


def test_profile_validation():
    y = np.linspace(0, 1, 6)
    with pytest.raises(ParameterError, match="does not increase"):
        Profile("rail", y[::-1], y)
    with pytest.raises(ParameterError, match="did you mean 'rail'"):
        Profile("rial", y, y)
    p = Profile("rail", y, y)
    assert not p.y.flags.writeable


def test_smoothing_removes_noise_and_is_explicit():
    rng = np.random.default_rng(1)
    s = np.linspace(-30, 30, 601)
    exact = s1002_height(s) * 1e-3
    sigma = 5e-6
    noisy = exact + rng.normal(0.0, sigma, s.size)
    path_free = Profile("wheel", s * 1e-3, noisy)
    assert np.array_equal(path_free.z, noisy)  # never smoothed unless asked
    from railhopf.wheelrail.profiles import smooth_heights

    sm = smooth_heights(s * 1e-3, noisy, sigma)
    # the residual to the exact tread must drop well below the noise: a spline with n sigma^2
    # residual keeps roughly sqrt(dof/n) of it; 0.5 sigma is a loose bound for 601 points
    assert np.sqrt(np.mean((sm - exact) ** 2)) < 0.5 * sigma
    with pytest.raises(ParameterError, match="smoothing=-1"):
        smooth_heights(s, noisy, -1)
