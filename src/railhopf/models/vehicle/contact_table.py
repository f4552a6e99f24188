"""Wheel-rail contact-geometry tables (RSGEO format) and their compiled interpolation.

A table gives, as functions of the wheelset's lateral displacement y [m], the quantities of the
*left* wheel's contact: static normal force, contact angle, Hertz semi-axes, contact position,
rolling radius, Kalker coefficients, static penetration. The right wheel uses the same table at
-y (``eval_table_right``).

Two layers, as elsewhere in railhopf:

* kernels (``eval_table``, ``eval_table_right``): numba ``njit(cache=True)`` pure functions on
  float64 arrays and scalars; they never raise and never extrapolate -- outside the table they
  return False (derailment) and leave ``out`` untouched;
* API: ``load_contact_table`` / ``builtin_contact_table`` build a frozen ``ContactTable`` that
  holds the columns and the packed interpolation coefficients, and whose ``evaluate`` raises
  ``ParameterError`` for a derailed wheelset.

Interpolation: two piecewise cubics on the same packed coefficients, chosen per table
(``interpolation``; the built-in vehicles use ``"spline"``):

* ``"spline"``: the natural cubic spline (second derivative zero at the ends), GSL's ``cspline``,
  the interpolation DYTSI uses. It is C2, so a vehicle's Jacobian is C1 in y and the variational
  equations are as smooth as the state's; measured on the Cooperrider car (docs/validation.md,
  Vehicles; the Floquet accuracy in docs/findings/vehicle-continuation.md): its trivial Floquet
  multiplier is 7-20 times closer to 1 than on the PCHIP table at the same tolerance, its linear
  critical speed equals DYTSI's eigenvalue analysis (109.006 against 109.01 m/s; PCHIP: 108.793) and
  its up-sweep DYTSI's to 1e-5 relative (PCHIP: 0.13 % on grown cycles, 22 % on decaying ones). Its
  cost: it overshoots at the table's steps and rings over ~2e-4 m (20 cells) -- the flange contact
  between y = 8.80 and 8.85 mm, where the contact angle goes 0.72 -> 1.10 rad, the semi-axis b drops
  by 36 % and c23 rises by 60 % in single 1e-5 m steps.
* ``"pchip"`` (the default of a table read by itself or named in a user's vehicle): C1
  piecewise-cubic Hermite, shape preserving (Fritsch-Carlson monotone slopes with the
  Fritsch-Butland harmonic mean, the variant of ``scipy.interpolate.PchipInterpolator``). It
  never leaves the data range of a cell, so it does not ring at a step; it is local, so a step
  in one place does not perturb the table 10 cells away. Its artefacts: a node's slope is the harmonic mean of the
  two adjacent secants (zero at a local extremum of the data), which on the slightly rough
  tread data differs from the smooth slope -- the rolling radius's slope at y = 0 (the
  equivalent conicity) is 0.029492 against the spline's 0.029390, +0.34 %, and the car's
  linear critical speed moves by the 0.2 % that follows -- and its second derivative jumps at
  every node, so a vehicle's J(x) kinks there (one node per 1e-5 m, ~2e4 node crossings per
  period of the car's hunting), which the state's error control does not see.

Measured on ``RSGEO_1o40`` (``tests/models/vehicle/test_contact_table.py`` asserts the PCHIP
and spline-overshoot numbers):

* overshoot beyond the range of the two data points of a cell, y in [8.6, 9.1] mm, relative to
  the largest step of the column there: spline (not-a-knot) a 8.9e-2, b 5.0e-2, c11 4.5e-3,
  contact angle 2.9e-5; Akima a 9.0e-2, b 1.1e-3; modified Akima a 2.6e-2, b 5.2e-4;
  PCHIP exactly 0 for every column;
* the spline differs from PCHIP in the contact angle by up to 2.5e-3 rad within 2e-5 m of the
  jump, 8e-5 rad 1e-4 m away and 8e-6 rad 2e-4 m away;
* smooth parts, leave-every-other-point-out (interpolate on the even nodes, compare at the odd
  ones), max error relative to the column's largest magnitude, y in [-5, 0] mm: PCHIP contact
  angle 1.6e-6, N0 2.5e-8, rolling radius 1.4e-8, c11 1.6e-5; spline 6.1e-7, 1.1e-8, 1.6e-8,
  1.3e-5. All four methods agree to within a factor ~3 on smooth parts: the error there is
  set by the table's own rounding and by kinks in the data, not by the method.

Both are exact at the nodes and return the derivative with the values (analytic Jacobians).

Column conventions (left wheel; ``COLUMNS`` gives the order in the kernels' ``out``):

===  ====================  =====  =========================================================
col  name                  unit   quantity
===  ====================  =====  =========================================================
0    N0                    N      static normal force
1    contact_angle         rad    contact angle delta (> 0 on the tread, ~1.2 on the flange)
2    a                     m      Hertz semi-axis along the rail (static load)
3    b                     m      Hertz semi-axis across the rail (static load)
4    contact_y_wheel       m      lateral position of the contact point on the wheel,
                                  measured from the wheelset centre (0.7563 at y = 0)
5    rolling_radius        m      rolling radius r
6-8  c11, c22, c23         -      Kalker's linear creep coefficients
9    contact_z             m      vertical position of the contact point (unused by DYTSI)
10   q0                    m      static penetration
11   contact_y_rail        m      lateral contact position on the rail (all zero in RSGEO_1o40)
===  ====================  =====  =========================================================

Sign of y: y > 0 moves the wheelset towards the left wheel, whose flange then closes in
(contact angle grows, contact point moves inwards: contact_y_wheel 0.7563 -> 0.7087 m).

Mirror (right wheel). By symmetry the right wheel at wheelset displacement y is the left wheel
at -y seen in a mirror. ``eval_table_right`` returns the table's *magnitudes* at -y -- the
convention of DYTSI and of the creepage/normal-force formulas in the data README, which put the
signs in the formulas (N_y right = +N sin(delta - phi), a_w -> -a_w) -- and the derivatives with
respect to the wheelset's y (hence d/dy = -table'(-y)). In the track frame, three columns are
odd under the mirror: contact_angle (the normal leans the other way), contact_y_wheel (the right
contact point is at -0.7563 m) and contact_y_rail; all others (forces, lengths, radii,
coefficients, contact_z, q0) are even. ``MIRROR_SIGN`` holds these signs: multiply ``out`` of
``eval_table_right`` row-wise by it to get track-frame signed values.

References: DYTSI source, ``src/GeneralModel/RSGEOTable.cpp`` and ``WheelSetComponent.cpp``
(D. Bigoni, DTU); F. N. Fritsch, R. E. Carlson, "Monotone piecewise cubic interpolation",
SIAM J. Numer. Anal. 17 (1980) 238-246; F. N. Fritsch, J. Butland, SIAM J. Sci. Stat.
Comput. 5 (1984) 300-304.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
from numba import njit

from ...errors import ConfigError, ParameterError, closest

# --- column indices in the kernels' out[0, :] / out[1, :] -----------------------------------
C_N0, C_DELTA, C_A, C_B, C_YW, C_R, C_C11, C_C22, C_C23, C_Z, C_Q0, C_YR = range(12)
N_COLUMNS = 12

#: field names of ``ContactTable`` in kernel column order (file columns 2..13)
COLUMNS = (
    "N0",
    "contact_angle",
    "a",
    "b",
    "contact_y_wheel",
    "rolling_radius",
    "c11",
    "c22",
    "c23",
    "contact_z",
    "q0",
    "contact_y_rail",
)

#: +1 for columns even under the left/right mirror, -1 for the odd ones (see module docstring)
MIRROR_SIGN = np.array([1.0, -1.0, 1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -1.0])
MIRROR_SIGN.setflags(write=False)

#: columns that must be > 0 on every row (the normal-contact and creep kernels divide by them)
_POSITIVE = ("N0", "a", "b", "rolling_radius", "q0")

#: relative tolerance on the spacing of the y grid: the file prints y with 11 significant digits,
#: so a uniform grid deviates by <= 1e-10 of the step (RSGEO_1o40: 5e-11); 1e-6 leaves margin
#: while still catching any real gap or duplicate
_SPACING_RTOL = 1e-6

_N_FILE_COLUMNS = 13

BUILTIN_TABLES = ("RSGEO_1o40",)


# --- kernels ---------------------------------------------------------------------------------
# _nrt=False: nothing here allocates, and without reference counting a call from an integrator's
# step loop pays no atomic incref/decref per array argument (docs/integrator.md); it also makes
# numba refuse to compile any future allocation in these kernels. error_model="numpy": a zero
# divisor gives inf/nan instead of raising (kernels never raise; the API validates first).
@njit(cache=True, error_model="numpy", _nrt=False)
def eval_table(coef, grid, y, out):
    """Interpolated table columns and their derivatives at lateral displacement y (left wheel).

    O(1): the cell is found by division on the uniform grid.

    Parameters
    ----------
    coef : float64 array (n - 1, 4, 12)
        Cubic coefficients per cell: value = c[0] + c[1] t + c[2] t^2 + c[3] t^3, t = y - y_i
        [m] (``ContactTable.coef``).
    grid : float64 array (4,)
        (y0, dy, y_min, y_max) [m]: grid origin and step, admissible range
        (``ContactTable.grid``).
    y : float
        Lateral displacement of the wheelset [m].
    out : float64 array (2, 12)
        Written on success: out[0, k] the value of column k (``COLUMNS``), out[1, k] its
        derivative d/dy [unit of column / m].

    Returns
    -------
    bool
        True if y_min <= y <= y_max; False (derailment, or y not finite) with ``out``
        untouched. Never extrapolates, never raises.
    """
    # written as a negated conjunction so that a NaN y is rejected too
    if not (y >= grid[2] and y <= grid[3]):
        return False
    y0 = grid[0]
    dy = grid[1]
    ncell = coef.shape[0]
    i = int(math.floor((y - y0) / dy))
    # y_max is the file's last y, which can lie an ulp beyond y0 + ncell dy
    if i > ncell - 1:
        i = ncell - 1
    elif i < 0:
        i = 0
    t = y - (y0 + i * dy)
    for k in range(coef.shape[2]):
        c0 = coef[i, 0, k]
        c1 = coef[i, 1, k]
        c2 = coef[i, 2, k]
        c3 = coef[i, 3, k]
        out[0, k] = c0 + t * (c1 + t * (c2 + t * c3))
        out[1, k] = c1 + t * (2.0 * c2 + t * 3.0 * c3)
    return True


@njit(cache=True, error_model="numpy", _nrt=False)
def eval_table_right(coef, grid, y, out):
    """Right-wheel contact quantities at wheelset displacement y: the table at -y.

    out[0, k] is the table value at -y (magnitudes, DYTSI's convention; multiply by
    ``MIRROR_SIGN`` for track-frame signs), out[1, k] its derivative with respect to the
    wheelset's y, i.e. -table'(-y). Returns False (derailment) if -y is outside the table.
    """
    if not eval_table(coef, grid, -y, out):
        return False
    for k in range(out.shape[1]):
        out[1, k] = -out[1, k]
    return True


# --- coefficients ----------------------------------------------------------------------------
def _pchip_slopes(h: float, v: np.ndarray) -> np.ndarray:
    """Node slopes of the shape-preserving cubic on a uniform grid of step h (per column).

    Interior: harmonic mean of the two adjacent secant slopes when they have the same strict
    sign, else 0 (a local extremum of the data stays an extremum of the interpolant). Ends:
    the one-sided three-point formula, clipped so that the end cell stays monotone (scipy's
    ``PchipInterpolator`` rule, specialised to equal steps).
    """
    delta = np.diff(v, axis=0) / h
    d = np.zeros_like(v)
    dl, dr = delta[:-1], delta[1:]
    same = (np.sign(dl) * np.sign(dr)) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        hm = 2.0 / (1.0 / dl + 1.0 / dr)
    d[1:-1] = np.where(same, hm, 0.0)
    for end, (d0, d1) in ((0, (delta[0], delta[1])), (-1, (delta[-1], delta[-2]))):
        s = (3.0 * d0 - d1) / 2.0
        s = np.where(np.sign(s) != np.sign(d0), 0.0, s)
        s = np.where((np.sign(d0) != np.sign(d1)) & (np.abs(s) > 3.0 * np.abs(d0)), 3.0 * d0, s)
        d[end] = s
    return d


def _cubic_coefficients(h: float, v: np.ndarray) -> np.ndarray:
    """Per-cell monomial coefficients (ncell, 4, ncol) of the PCHIP interpolant in t = y - y_i."""
    d = _pchip_slopes(h, v)
    delta = np.diff(v, axis=0) / h
    coef = np.empty((v.shape[0] - 1, 4, v.shape[1]))
    coef[:, 0, :] = v[:-1]
    coef[:, 1, :] = d[:-1]
    coef[:, 2, :] = (3.0 * delta - 2.0 * d[:-1] - d[1:]) / h
    coef[:, 3, :] = (d[:-1] + d[1:] - 2.0 * delta) / (h * h)
    return np.ascontiguousarray(coef)


def _spline_coefficients(h: float, v: np.ndarray) -> np.ndarray:
    """Per-cell monomial coefficients (ncell, 4, ncol) of the natural cubic spline in t = y - y_i
    (second derivative zero at both ends: GSL's ``cspline``, the interpolation DYTSI uses).

    On a uniform grid the node second derivatives M solve M[i-1] + 4 M[i] + M[i+1] =
    6 (v[i+1] - 2 v[i] + v[i-1]) / h^2 (diagonally dominant, so the banded solve is stable)."""
    from scipy.linalg import solve_banded

    n = v.shape[0]
    m = np.zeros_like(v)
    if n > 2:
        ab = np.empty((3, n - 2))
        ab[0], ab[1], ab[2] = 1.0, 4.0, 1.0
        m[1:-1] = solve_banded((1, 1), ab, 6.0 * (v[2:] - 2.0 * v[1:-1] + v[:-2]) / (h * h))
    delta = np.diff(v, axis=0) / h
    coef = np.empty((n - 1, 4, v.shape[1]))
    coef[:, 0, :] = v[:-1]
    coef[:, 1, :] = delta - h * (2.0 * m[:-1] + m[1:]) / 6.0
    coef[:, 2, :] = 0.5 * m[:-1]
    coef[:, 3, :] = (m[1:] - m[:-1]) / (6.0 * h)
    return np.ascontiguousarray(coef)


#: the interpolations of a table: name -> coefficient builder (see the module docstring)
INTERPOLATIONS = {"pchip": _cubic_coefficients, "spline": _spline_coefficients}


# --- API -------------------------------------------------------------------------------------
def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ContactTable:
    """A wheel-rail contact-geometry table and its compiled interpolant (left wheel).

    Build with ``load_contact_table(path)`` or ``builtin_contact_table(name)``. The arrays are
    read-only. Units: SI (see the module docstring for the column conventions).

    Attributes
    ----------
    y : ndarray
        Lateral displacement grid [m], uniform (the file's values).
    N0, contact_angle, a, b, contact_y_wheel, rolling_radius, c11, c22, c23, contact_z, q0,
    contact_y_rail : ndarray
        Tabulated columns at ``y`` [N, rad, m, m, m, m, -, -, -, m, m, m].
    coef : ndarray (n - 1, 4, 12)
        Packed cubic coefficients for ``eval_table`` / ``eval_table_right``.
    grid : ndarray (4,)
        (y0, dy, y_min, y_max) for the kernels.
    y0, dy : float
        Grid origin and step [m].
    y_min, y_max : float
        Range of y the left wheel can be evaluated in [m] (the file's first and last y);
        outside is derailment.
    source : str
        Where the table came from (path or built-in name).
    interpolation : str
        ``"pchip"`` (C1, shape preserving; the default) or ``"spline"`` (C2, natural cubic
        spline, DYTSI's); see the module docstring.
    """

    y: np.ndarray
    N0: np.ndarray
    contact_angle: np.ndarray
    a: np.ndarray
    b: np.ndarray
    contact_y_wheel: np.ndarray
    rolling_radius: np.ndarray
    c11: np.ndarray
    c22: np.ndarray
    c23: np.ndarray
    contact_z: np.ndarray
    q0: np.ndarray
    contact_y_rail: np.ndarray
    coef: np.ndarray = field(repr=False)
    grid: np.ndarray = field(repr=False)
    y0: float
    dy: float
    y_min: float
    y_max: float
    source: str = ""
    interpolation: str = "pchip"

    @classmethod
    def from_columns(cls, y, columns: np.ndarray, source: str = "", interpolation: str = "pchip") -> "ContactTable":
        """Build from a uniform y grid [m] and an (n, 12) array of columns in ``COLUMNS`` order,
        interpolated by ``interpolation`` (``INTERPOLATIONS``).

        Raises
        ------
        ParameterError
            Wrong shapes, fewer than 3 points, non-finite values, a y grid that is not
            strictly increasing and uniform, or an unknown interpolation. (Positivity of N0,
            a, b, ... is checked by ``load_contact_table`` only.)
        """
        _check_interpolation(interpolation, ParameterError)
        y = np.asarray(y, dtype=np.float64)
        columns = np.asarray(columns, dtype=np.float64)
        if y.ndim != 1 or y.shape[0] < 3 or columns.shape != (y.shape[0], N_COLUMNS):
            raise ParameterError(
                f"y of shape {y.shape} and columns of shape {columns.shape}: need y of shape (n,), n >= 3, "
                f"and columns of shape (n, {N_COLUMNS}) in the order {', '.join(COLUMNS)}"
            )
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(columns))):
            raise ParameterError("y and columns must be finite numbers")
        bad = _grid_problem(y)
        if bad is not None:
            raise ParameterError(f"row {bad[0]}: {bad[1]}")
        n = y.shape[0]
        y0 = float(y[0])
        dy = float((y[-1] - y[0]) / (n - 1))
        # the coefficients are built on the ideal grid y0 + i dy, the same points the kernel
        # uses to locate a cell, so a node reproduces its tabulated value to rounding
        coef = INTERPOLATIONS[interpolation](dy, columns)
        fields = {name: _readonly(columns[:, k]) for k, name in enumerate(COLUMNS)}
        return cls(
            y=_readonly(y),
            **fields,
            coef=_readonly(coef),
            grid=_readonly(np.array([y0, dy, y0, float(y[-1])])),
            y0=y0,
            dy=dy,
            y_min=y0,
            y_max=float(y[-1]),
            source=source,
            interpolation=interpolation,
        )

    @property
    def n(self) -> int:
        """Number of grid points."""
        return int(self.y.shape[0])

    def _range_error(self, y: float, side: str) -> ParameterError:
        if side == "right":
            lo, hi = -self.y_max, -self.y_min
            what = f"the right wheel uses the table at -y, so y must be in [{lo:.5g}, {hi:.5g}] m"
        else:
            what = f"y must be in [{self.y_min:.5g}, {self.y_max:.5g}] m"
        return ParameterError(
            f"derailment: |y| = {abs(y):.6g} m (y = {y:.6g} m) is beyond the contact table's range "
            f"[{self.y_min:.5g}, {self.y_max:.5g}] m ({self.source or 'table'}); {what}"
        )

    def evaluate(self, y: float, side: str = "left") -> dict[str, tuple[float, float]]:
        """Interpolated contact quantities at wheelset displacement y [m].

        Parameters
        ----------
        y : float
            Lateral displacement of the wheelset [m].
        side : {"left", "right"}
            "right" evaluates the table at -y (magnitudes; see ``MIRROR_SIGN``) with
            derivatives with respect to y.

        Returns
        -------
        dict
            ``{name: (value, d value / dy)}`` for every name in ``COLUMNS``.

        Raises
        ------
        ParameterError
            y not a finite number, unknown side, or y outside the table (derailment).

        Example
        -------
        >>> t = builtin_contact_table("RSGEO_1o40")
        >>> r, drdy = t.evaluate(0.0)["rolling_radius"]
        >>> round(r, 7), round(drdy, 4)  # m, m/m (the effective conicity near y = 0)
        (0.4248829, 0.0295)
        """
        if side not in ("left", "right"):
            raise ParameterError(f"side={side!r} is not allowed; side is 'left' or 'right'{closest(str(side), ('left', 'right'))}")
        try:
            yf = float(y)
        except (TypeError, ValueError):
            raise ParameterError(f"y={y!r} is not a number; y is the lateral displacement in m") from None
        if not math.isfinite(yf):
            raise ParameterError(f"y={yf} is not finite; y is the lateral displacement in m")
        out = np.empty((2, N_COLUMNS))
        kernel = eval_table if side == "left" else eval_table_right
        if not kernel(self.coef, self.grid, yf, out):
            raise self._range_error(yf, side)
        return {name: (float(out[0, k]), float(out[1, k])) for k, name in enumerate(COLUMNS)}


def _check_interpolation(interpolation, error) -> None:
    if not isinstance(interpolation, str) or interpolation not in INTERPOLATIONS:
        raise error(
            f"interpolation={interpolation!r} is not allowed; the contact table's interpolation is one of "
            f"{', '.join(repr(k) for k in INTERPOLATIONS)}{closest(str(interpolation), tuple(INTERPOLATIONS))}"
        )


def _fail(path, line_no: int | None, msg: str) -> ConfigError:
    where = f"{path}" if line_no is None else f"{path}, line {line_no}"
    return ConfigError(f"contact table {where}: {msg}")


def _grid_problem(y: np.ndarray) -> tuple[int, str] | None:
    """(row index, message) of the first defect of the y grid, or None if it is uniform.

    Checks: strictly increasing; every step equal to the median step, and every y on the ideal
    grid y0 + i dy, within ``_SPACING_RTOL`` of the step.
    """
    dys = np.diff(y)
    bad = np.flatnonzero(dys <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        return i, f"y = {y[i]:.10g} m does not increase (previous row: {y[i - 1]:.10g} m); y (column 1) must be strictly increasing"
    n = y.shape[0]
    step = (y[-1] - y[0]) / (n - 1)
    # step by step against the median step first, so that the message points at the gap itself
    typical = float(np.median(dys))
    gap = np.flatnonzero(np.abs(dys - typical) > _SPACING_RTOL * typical)
    if gap.size:
        i = int(gap[0]) + 1
        return i, (
            f"the step from y = {y[i - 1]:.10g} to {y[i]:.10g} m is {dys[i - 1]:.6g} m, not the table's step "
            f"{typical:.6g} m; the interpolation needs equally spaced y (relative tolerance {_SPACING_RTOL:g})"
        )
    dev = np.abs(y - (y[0] + step * np.arange(n)))
    off = np.flatnonzero(dev > _SPACING_RTOL * step)
    if off.size:
        i = int(off[0])
        return i, (
            f"y = {y[i]:.10g} m is off the uniform grid (step {step:.6g} m, expected {y[0] + step * i:.10g} m); "
            f"the interpolation needs equally spaced y (relative tolerance {_SPACING_RTOL:g} of the step)"
        )
    return None


def _parse(text: str, path) -> tuple[np.ndarray, np.ndarray]:
    lines = text.splitlines()
    if not lines or not lines[0].lstrip().startswith("#"):
        first = lines[0][:40] if lines else ""
        raise _fail(path, 1, f"expected a comment line starting with '#' (RSGEO format), found {first!r}")
    if len(lines) < 2:
        raise _fail(path, None, "the file ends after line 1; expected a header line of 13 quoted column names")
    header = lines[1].split()
    if len(header) != _N_FILE_COLUMNS:
        raise _fail(path, 2, f"the header has {len(header)} column names; the RSGEO format has {_N_FILE_COLUMNS}")
    rows: list[list[float]] = []
    row_lines: list[int] = []
    blank_at = None
    for idx in range(2, len(lines)):
        line_no = idx + 1
        tokens = lines[idx].split()
        if not tokens:
            if blank_at is None:
                blank_at = line_no
            continue
        if blank_at is not None:
            raise _fail(path, line_no, f"data after the empty line {blank_at}; empty lines are only allowed at the end")
        if len(tokens) != _N_FILE_COLUMNS:
            raise _fail(path, line_no, f"{len(tokens)} values; every row has {_N_FILE_COLUMNS} numbers")
        row = []
        for col, tok in enumerate(tokens, start=1):
            try:
                x = float(tok)
            except ValueError:
                raise _fail(path, line_no, f"column {col}: {tok!r} is not a number") from None
            if not math.isfinite(x):
                raise _fail(path, line_no, f"column {col}: {tok!r} is not finite")
            row.append(x)
        rows.append(row)
        row_lines.append(line_no)
    if len(rows) < 3:
        raise _fail(path, None, f"{len(rows)} data rows; at least 3 are needed to interpolate")
    data = np.array(rows)
    y = data[:, 0]
    bad = _grid_problem(y)
    if bad is not None:
        raise _fail(path, row_lines[bad[0]], bad[1])
    cols = data[:, 1:]
    for name in _POSITIVE:
        k = COLUMNS.index(name)
        nonpos = np.flatnonzero(cols[:, k] <= 0.0)
        if nonpos.size:
            i = int(nonpos[0])
            raise _fail(path, row_lines[i], f"column {k + 2} ({name}) = {cols[i, k]:.6g}; it must be > 0")
    return y, cols


def load_contact_table(path, interpolation: str = "pchip") -> ContactTable:
    """Read an RSGEO contact-geometry table, interpolated by ``interpolation`` (``"pchip"`` or
    ``"spline"``).

    Format: line 1 a comment starting with ``#``; line 2 a header of 13 column names; then rows
    of 13 numbers (y and the columns of ``COLUMNS``, SI units), y strictly increasing on a
    uniform grid; empty lines only at the end.

    Raises
    ------
    ConfigError
        Missing or unreadable file, binary or non-UTF-8 content, wrong number of columns,
        non-numeric or non-finite values, y not increasing or not uniform, a non-positive
        N0, a, b, rolling_radius or q0 -- naming the file and the line; an unknown
        interpolation.
    """
    _check_interpolation(interpolation, ConfigError)
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"contact table {p}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"contact table {p}: is a directory, not a table file") from None
    except OSError as exc:
        raise ConfigError(f"contact table {p}: cannot be read ({exc.strerror or exc})") from None
    if b"\x00" in raw:
        raise ConfigError(f"contact table {p}: binary file (contains NUL bytes); expected a text table in the RSGEO format")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line_no = raw[: exc.start].count(b"\n") + 1
        msg = f"not UTF-8 text (byte {raw[exc.start]:#04x} at offset {exc.start}); expected a text table in the RSGEO format"
        raise _fail(p, line_no, msg) from None
    y, cols = _parse(text, p)
    return ContactTable.from_columns(y, cols, source=str(p), interpolation=interpolation)


def builtin_contact_table(name: str = "RSGEO_1o40", interpolation: str = "pchip") -> ContactTable:
    """A contact table shipped with railhopf (``BUILTIN_TABLES``), e.g. DYTSI's ``RSGEO_1o40``,
    interpolated by ``interpolation`` (``"pchip"`` or ``"spline"``).

    Raises
    ------
    ConfigError
        Unknown name (the message lists the available ones) or interpolation.
    """
    if name not in BUILTIN_TABLES:
        raise ConfigError(
            f"unknown built-in contact table {name!r}; available: {', '.join(BUILTIN_TABLES)}"
            f"{closest(str(name), BUILTIN_TABLES)}"
        )
    _check_interpolation(interpolation, ConfigError)
    return _load_builtin(name, interpolation)


@functools.lru_cache(maxsize=None)
def _load_builtin(name: str, interpolation: str) -> ContactTable:
    ref = resources.files("railhopf.models.vehicle") / "data" / f"{name}.dat"
    with resources.as_file(ref) as p:
        table = load_contact_table(p, interpolation)
    # the arrays are shared with the loaded table; they are read-only
    return dataclasses.replace(table, source=name)


__all__ = [
    "C_N0", "C_DELTA", "C_A", "C_B", "C_YW", "C_R", "C_C11", "C_C22", "C_C23", "C_Z", "C_Q0", "C_YR",
    "N_COLUMNS", "COLUMNS", "MIRROR_SIGN", "BUILTIN_TABLES", "INTERPOLATIONS", "eval_table", "eval_table_right", "ContactTable",
    "load_contact_table", "builtin_contact_table",
]
