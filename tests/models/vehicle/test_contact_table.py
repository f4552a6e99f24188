"""Contact-geometry table: loading, PCHIP and spline interpolation kernels, mirror, derailment, malformed files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline, PchipInterpolator

from railhopf.errors import ConfigError, ParameterError
from railhopf.models.vehicle import contact_table as ct
from railhopf.models.vehicle.contact_table import (
    COLUMNS,
    MIRROR_SIGN,
    ContactTable,
    builtin_contact_table,
    eval_table,
    eval_table_right,
    load_contact_table,
)

DATA = Path(ct.__file__).parent / "data" / "RSGEO_1o40.dat"
EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def table():
    return builtin_contact_table("RSGEO_1o40")


@pytest.fixture(scope="module")
def raw():
    """The file's numbers read by numpy, independently of our parser."""
    return np.loadtxt(DATA, skiprows=2)


def _eval_many(table, ys, kernel=eval_table):
    vals = np.empty((len(ys), 2, len(COLUMNS)))
    out = np.empty((2, len(COLUMNS)))
    for j, y in enumerate(ys):
        assert kernel(table.coef, table.grid, float(y), out)
        vals[j] = out
    return vals


def test_parser_matches_numpy_and_readme_values(table, raw):
    # the parser must give the file's numbers bit for bit (both use correctly rounded float())
    assert table.n == 3402 == raw.shape[0]
    assert np.array_equal(table.y, raw[:, 0])
    for k, name in enumerate(COLUMNS):
        assert np.array_equal(getattr(table, name), raw[:, k + 1]), name
    assert table.y_min == -0.017 and table.y_max == 0.01701
    # values at y = 0 quoted in the data README (to the digits quoted there)
    at0 = table.evaluate(0.0)
    assert at0["N0"][0] == pytest.approx(66661, abs=0.5)
    assert at0["contact_angle"][0] == pytest.approx(0.01422, abs=5e-6)
    assert at0["contact_y_wheel"][0] == pytest.approx(0.7563, abs=5e-5)
    assert at0["rolling_radius"][0] == pytest.approx(0.424883, abs=5e-7)
    assert at0["q0"][0] == pytest.approx(7.01e-5, abs=5e-8)


def test_nodes_reproduced_exactly(table, raw):
    # a cubic Hermite cell takes its data value at its nodes; what is left is rounding of
    # c0 + c1 t + ... with t ~ 1e-16 m (the file's y vs the ideal grid): 1e-12 relative
    vals = _eval_many(table, raw[:, 0])[:, 0, :]
    data = raw[:, 1:]
    nz = data != 0
    rel = np.abs(vals[nz] - data[nz]) / np.abs(data[nz])
    assert rel.max() < 1e-12
    assert np.all(vals[~nz] == 0.0)  # contact_y_rail is identically zero


def test_agrees_with_scipy_pchip(table, raw):
    # independent implementation of the same interpolant (scipy's PchipInterpolator, same
    # slope rule); differences are rounding in two different evaluation orders: 1e-11 of the
    # column's scale for values, 1e-11 of the largest slope for derivatives
    value_err, slope_err = _errors_against(table, raw, PchipInterpolator)
    assert value_err < 1e-11
    assert slope_err < 1e-11


def _errors_against(table, raw, scipy_interpolant, **kw):
    """Largest differences of the kernel from scipy's interpolant of the same nodes on 7919
    points across the table: values relative to each column's scale, derivatives relative to
    each column's largest slope."""
    x = table.y0 + table.dy * np.arange(table.n)
    ref = scipy_interpolant(x, raw[:, 1:], **kw)
    ys = np.linspace(table.y_min, table.y_max, 7919)
    vals = _eval_many(table, ys)
    scale = np.maximum(np.abs(raw[:, 1:]).max(axis=0), 1e-300)
    dscale = np.maximum(np.abs(ref(ys, 1)).max(axis=0), 1e-300)
    return ((np.abs(vals[:, 0, :] - ref(ys)) / scale).max(),
            (np.abs(vals[:, 1, :] - ref(ys, 1)) / dscale).max())


@pytest.fixture(scope="module")
def spline_table():
    return builtin_contact_table("RSGEO_1o40", interpolation="spline")


def test_spline_agrees_with_scipy_natural_cubic_spline(spline_table, raw):
    # the C2 option is GSL's cspline (DYTSI's): the natural cubic spline, here against scipy's
    # independent implementation (different solve and evaluation order): measured 7e-14 of the
    # column's scale for values, 4e-13 of the largest slope for derivatives
    assert spline_table.interpolation == "spline"
    value_err, slope_err = _errors_against(spline_table, raw, CubicSpline, bc_type="natural")
    assert value_err < 1e-11
    assert slope_err < 1e-11


def test_spline_is_c2_and_pchip_is_not(table, spline_table):
    # second derivative from the left and the right of every interior node, relative to the
    # column's largest: continuous for the spline (measured 2e-16), jumping by the order of the
    # largest for PCHIP (0.9-1.0) -- the property that makes the variational equations of a
    # vehicle smooth across the table's nodes
    def jumps(t):
        c, h = t.coef, t.dy
        left = 2.0 * c[:-1, 2] + 6.0 * c[:-1, 3] * h
        right = 2.0 * c[1:, 2]
        scale = np.abs(2.0 * c[:, 2]).max(axis=0) + 1e-300
        return (np.abs(left - right) / scale).max(axis=0)

    k = [COLUMNS.index(n) for n in ("N0", "rolling_radius", "contact_angle", "c11")]
    assert jumps(spline_table)[k].max() < 1e-13
    assert jumps(table)[k].min() > 0.5
    # and the natural end condition: M = 0 at both ends
    c, h = spline_table.coef, spline_table.dy
    assert np.abs(c[0, 2]).max() == 0.0
    assert np.abs(2 * c[-1, 2] + 6 * c[-1, 3] * h).max() < 1e-9 * np.abs(2 * c[:, 2]).max()


def test_spline_reproduces_straight_lines():
    # a straight line has M = 0 everywhere, so the natural spline is the line itself: exact
    y = np.linspace(-2e-3, 2e-3, 41)
    cols = np.tile(1.0 + 0.5 * y[:, None], (1, len(COLUMNS)))
    t = ContactTable.from_columns(y, cols, interpolation="spline")
    ys = np.linspace(-2e-3, 2e-3, 333)
    vals = _eval_many(t, ys)
    assert np.abs(vals[:, 0, :] - (1.0 + 0.5 * ys[:, None])).max() < 1e-15
    assert np.abs(vals[:, 1, :] - 0.5).max() < 1e-10


@pytest.mark.parametrize("bad", ["cubic", "PCHIP", 3, None])
def test_unknown_interpolation_is_refused(tmp_path, bad):
    y = np.linspace(-1e-3, 1e-3, 5)
    cols = np.ones((5, len(COLUMNS)))
    with pytest.raises(ParameterError, match="interpolation=.*'pchip', 'spline'"):
        ContactTable.from_columns(y, cols, interpolation=bad)
    with pytest.raises(ConfigError, match="interpolation=.*'pchip', 'spline'"):
        builtin_contact_table("RSGEO_1o40", interpolation=bad)
    with pytest.raises(ConfigError, match="interpolation=.*'pchip', 'spline'"):
        load_contact_table(DATA, interpolation=bad)


def test_derivative_against_central_differences(table):
    rng = np.random.default_rng(1)
    cells = rng.integers(0, table.n - 1, size=300)
    ys = table.y0 + (cells + rng.uniform(0.2, 0.8, size=cells.size)) * table.dy
    h = 1e-3 * table.dy  # stays inside the cell: one cubic, no C2 kink in the stencil
    out = np.empty((2, len(COLUMNS)))
    for i, y in zip(cells, ys):
        assert eval_table(table.coef, table.grid, y, out)
        d = out[1].copy()
        assert eval_table(table.coef, table.grid, y + h, out)
        fp = out[0].copy()
        assert eval_table(table.coef, table.grid, y - h, out)
        fm = out[0].copy()
        fd = (fp - fm) / (2 * h)
        # central difference of a cubic: truncation exactly h^2 |c3|; rounding of f(y +- h):
        # a few eps |f| / h
        tol = h * h * np.abs(table.coef[i, 3]) * 1.01 + 8 * EPS * np.maximum(np.abs(fp), np.abs(fm)) / h
        assert np.all(np.abs(fd - d) <= tol + 1e-300), (y, np.abs(fd - d) / (tol + 1e-300))


def test_linear_data_reproduced_between_nodes(tmp_path):
    # PCHIP reproduces straight lines exactly (all slopes equal the secant): an exact solution
    y = np.linspace(-0.01, 0.01, 11)
    cols = np.column_stack([1e4 + 2e5 * y + k for k in range(12)])
    path = tmp_path / "lin.dat"
    _write(path, np.column_stack([y, cols]))
    t = load_contact_table(path)
    for yy in np.linspace(-0.01, 0.01, 57):
        r = t.evaluate(yy)
        for k, name in enumerate(COLUMNS):
            assert r[name][0] == pytest.approx(1e4 + 2e5 * yy + k, rel=1e-13)
            assert r[name][1] == pytest.approx(2e5, rel=1e-9)  # slope from differences of 1e4-size values


def test_leave_every_other_point_out_on_a_smooth_part(table, raw):
    # interpolate on the even nodes only (step 2e-5 m), compare at the odd nodes in y in
    # [-5, 0] mm where the data are smooth. Measured maxima relative to the column's largest
    # magnitude: contact angle 1.6e-6, N0 2.5e-8, rolling radius 1.4e-8, c11 1.6e-5, a 9.8e-5
    # (a global spline: 6.1e-7, 1.1e-8, 1.6e-8, 1.3e-5, 6.8e-5 -- the table's own roughness, not
    # the method, sets this). Bounds: twice the measured values.
    even = slice(0, None, 2)
    half = ContactTable.from_columns(raw[even, 0], raw[even, 1:], source="even nodes")
    odd = np.arange(1, table.n - 1, 2)
    sel = odd[(raw[odd, 0] >= -0.005) & (raw[odd, 0] <= 0.0)]
    vals = _eval_many(half, raw[sel, 0])[:, 0, :]
    bounds = {"contact_angle": 3.2e-6, "N0": 5e-8, "rolling_radius": 3e-8, "c11": 3.2e-5, "a": 2e-4}
    for name, bound in bounds.items():
        k = COLUMNS.index(name)
        err = np.abs(vals[:, k] - raw[sel, k + 1]).max() / np.abs(raw[:, k + 1]).max()
        assert err < bound, (name, err)


def _overshoot(f, ys, data, i0, i1):
    worst = 0.0
    for i in range(i0, i1):
        t = np.linspace(ys[i], ys[i + 1], 41)
        v = f(t)
        lo, hi = min(data[i], data[i + 1]), max(data[i], data[i + 1])
        worst = max(worst, v.max() - hi, lo - v.min())
    return worst


def test_no_overshoot_across_the_flange_jump(table, raw):
    ys = table.y0 + table.dy * np.arange(table.n)
    i0, i1 = np.searchsorted(ys, 0.0086), np.searchsorted(ys, 0.0091)
    out = np.empty((2, len(COLUMNS)))

    for name in ("contact_angle", "N0", "a", "b", "c11", "c22", "c23", "contact_z", "rolling_radius"):
        k = COLUMNS.index(name)

        def ours(t, k=k):
            return np.array([eval_table(table.coef, table.grid, float(s), out) and out[0, k] for s in t])

        step = np.abs(np.diff(raw[i0 : i1 + 1, k + 1])).max()
        # PCHIP never leaves the range of a cell's two data values; allow rounding only
        assert _overshoot(ours, ys, raw[:, k + 1], i0, i1) <= 1e-12 * np.abs(raw[:, k + 1]).max(), name
    # the reason for not using DYTSI's global spline: it does overshoot here, measured 8.9e-2
    # of the largest step for the semi-axis a (and 5.0e-2 for b)
    k = COLUMNS.index("a")
    spline = CubicSpline(ys, raw[:, k + 1])
    step = np.abs(np.diff(raw[i0 : i1 + 1, k + 1])).max()
    assert _overshoot(spline, ys, raw[:, k + 1], i0, i1) / step > 5e-2


def test_monotone_data_stay_monotone(table, raw):
    # the contact angle increases monotonically from 8.70 to 8.97 mm (through the jump); the
    # interpolant's derivative must be >= 0 everywhere there (PCHIP's defining property)
    k = COLUMNS.index("contact_angle")
    sel = (raw[:, 0] >= 0.00870) & (raw[:, 0] <= 0.00897)
    assert np.all(np.diff(raw[sel, k + 1]) > 0)
    ys = np.linspace(0.00870, 0.00897, 2701)
    vals = _eval_many(table, ys)
    # 8.97 mm is a data maximum, where PCHIP's slope is 0; at that node the derivative is 0 up
    # to rounding of c1 + 2 c2 t + 3 c3 t^2 (terms ~1e3 rad/m): allow 1e-12 of the largest slope
    assert vals[:, 1, k].min() >= -1e-12 * vals[:, 1, k].max()
    assert np.all(np.diff(vals[:, 0, k]) >= -4 * EPS)


def test_right_wheel_is_the_mirror(table):
    out_l = np.empty((2, len(COLUMNS)))
    out_r = np.empty((2, len(COLUMNS)))
    for y in np.linspace(-0.017, 0.017, 101):
        assert eval_table_right(table.coef, table.grid, y, out_r)
        assert eval_table(table.coef, table.grid, -y, out_l)
        assert np.array_equal(out_r[0], out_l[0])  # same table point: bit-identical
        assert np.array_equal(out_r[1], -out_l[1])  # d/dy of f(-y)
    # centred wheelset: both wheels see the same magnitudes; signed, the right contact point
    # is at -0.7563 m and its normal leans the other way
    left, right = table.evaluate(0.0), table.evaluate(0.0, side="right")
    assert left == {k: (v, -d) for k, (v, d) in right.items()}
    signed = np.array([right[k][0] for k in COLUMNS]) * MIRROR_SIGN
    assert signed[COLUMNS.index("contact_y_wheel")] == pytest.approx(-0.7563, abs=5e-5)
    assert signed[COLUMNS.index("contact_angle")] < 0
    assert signed[COLUMNS.index("N0")] > 0
    assert [COLUMNS[k] for k in np.flatnonzero(MIRROR_SIGN < 0)] == ["contact_angle", "contact_y_wheel", "contact_y_rail"]
    # the left flange closes in for y > 0, the right one for y < 0
    assert table.evaluate(0.0088)["contact_angle"][0] > 0.6
    assert table.evaluate(-0.0088, side="right")["contact_angle"][0] > 0.6


def test_derailment(table):
    out = np.full((2, len(COLUMNS)), 7.0)
    for y in (-0.0170001, 0.0170101, 0.1, -1.0, math.nan, math.inf):
        assert not eval_table(table.coef, table.grid, y, out)
        assert np.all(out == 7.0)  # untouched: no extrapolation
    # the ends themselves are inside
    assert eval_table(table.coef, table.grid, table.y_min, out)
    assert eval_table(table.coef, table.grid, table.y_max, out)
    with pytest.raises(ParameterError, match=r"derailment: \|y\| = 0.0171 m .*\[-0.017, 0.01701\] m"):
        table.evaluate(0.0171)
    with pytest.raises(ParameterError, match=r"derailment.*right wheel uses the table at -y.*\[-0.01701, 0.017\]"):
        table.evaluate(0.01705, side="right")
    with pytest.raises(ParameterError, match="not finite"):
        table.evaluate(math.nan)
    with pytest.raises(ParameterError, match="side='rigth'.*did you mean 'right'"):
        table.evaluate(0.0, side="rigth")


# --- malformed files -------------------------------------------------------------------------
HEADER = "\t".join(f'"c{k}"' for k in range(13))


def _write(path, rows, header=HEADER, first="#", tail="\n"):
    lines = [first, header] + [" ".join(f"{v:.10e}" for v in r) for r in rows]
    path.write_text("\n".join(lines) + tail)
    return path


def _good_rows(n=6):
    y = -0.001 + 1e-4 * np.arange(n)
    return np.column_stack([y] + [np.full(n, 1.0 + k) for k in range(12)])


def test_small_valid_file_with_trailing_empty_lines(tmp_path):
    t = load_contact_table(_write(tmp_path / "ok.dat", _good_rows(), tail="\n\n\n"))
    assert t.n == 6 and t.evaluate(-0.0005)["q0"][0] == pytest.approx(11.0, rel=1e-14)


@pytest.mark.parametrize(
    "mutate, match",
    [
        (lambda r: r[:, :12], r"line 3: 12 values; every row has 13 numbers"),
        (lambda r: np.vstack([r[:2], r[1:2], r[3:]]), r"line 5: y = .* does not increase"),
        (lambda r: np.vstack([r[:3], r[4:]]), r"line 6: the step from y = -0.0008 to -0.0006 m is 0.0002 m, not the table's step 0.0001 m"),
        (lambda r: np.column_stack([r[:, :11], -r[:, 11:12], r[:, 12:]]), r"line 3: column 12 \(q0\) = -11; it must be > 0"),
    ],
)
def test_malformed_rows(tmp_path, mutate, match):
    path = _write(tmp_path / "bad.dat", mutate(_good_rows()))
    with pytest.raises(ConfigError, match=match) as info:
        load_contact_table(path)
    assert "bad.dat" in str(info.value)


def test_malformed_text(tmp_path):
    good = (tmp_path / "g.dat", _good_rows())
    path = _write(*good)
    text = path.read_text().splitlines()

    def check(lines, match, name):
        p = tmp_path / name
        p.write_text("\n".join(lines) + "\n")
        with pytest.raises(ConfigError, match=match) as info:
            load_contact_table(p)
        assert name in str(info.value)

    check([text[0], text[1], text[2].replace("1.0000000000e+00", "1.0x", 1)] + text[3:], r"line 3: column 2: '1.0x' is not a number", "nonnum.dat")
    check([text[0], text[1], text[2].replace("1.0000000000e+00", "nan", 1)] + text[3:], r"line 3: column 2: 'nan' is not finite", "nan.dat")
    check(["x"] + text[1:], r"line 1: expected a comment line starting with '#'", "nohash.dat")
    check([text[0], '"y" "N0"'] + text[2:], r"line 2: the header has 2 column names", "header.dat")
    check(text[:4] + [""] + text[4:], r"line 6: data after the empty line 5", "gap.dat")
    check(text[:4], r"2 data rows; at least 3", "short.dat")


def test_unreadable_files(tmp_path):
    with pytest.raises(ConfigError, match=r"nothere.dat: no such file"):
        load_contact_table(tmp_path / "nothere.dat")
    (tmp_path / "bin.dat").write_bytes(b"#\n\x00\x01\x02binary")
    with pytest.raises(ConfigError, match=r"bin.dat: binary file"):
        load_contact_table(tmp_path / "bin.dat")
    (tmp_path / "latin.dat").write_bytes(b"#\n" + HEADER.encode() + b"\n1 2 \xe9\n")
    with pytest.raises(ConfigError, match=r"latin.dat, line 3: not UTF-8 text"):
        load_contact_table(tmp_path / "latin.dat")
    with pytest.raises(ConfigError, match=r"is a directory"):
        load_contact_table(tmp_path)


def test_builtin_names():
    assert builtin_contact_table("RSGEO_1o40") is builtin_contact_table()  # cached, immutable
    with pytest.raises(ConfigError, match=r"unknown built-in contact table 'RSGEO_1o4'.*did you mean 'RSGEO_1o40'"):
        builtin_contact_table("RSGEO_1o4")


def test_table_is_read_only(table):
    with pytest.raises(ValueError):
        table.N0[0] = 1.0
    with pytest.raises(ValueError):
        table.coef[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        table.y_max = 1.0


def test_from_columns_validates():
    y = np.linspace(0.0, 1e-3, 5)
    with pytest.raises(ParameterError, match=r"columns of shape \(5, 11\)"):
        ContactTable.from_columns(y, np.ones((5, 11)))
    with pytest.raises(ParameterError, match=r"row 2: the step from y = 0.00025 to 0.0006 m"):
        ContactTable.from_columns(np.array([0.0, 2.5e-4, 6e-4, 7.5e-4, 1e-3]), np.ones((5, 12)))
    with pytest.raises(ParameterError, match=r"must be finite"):
        ContactTable.from_columns(y, np.full((5, 12), np.nan))


def test_docstring_examples():
    import doctest

    assert doctest.testmod(ct).failed == 0
