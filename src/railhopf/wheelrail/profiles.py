"""Wheel and rail profiles: the ``Profile`` type, file readers and the standard S1002 / 60E1 shapes.

Sign conventions (one frame for both kinds, SI units, metres):

* ``y`` is the lateral coordinate of the profile, strictly increasing. For both kinds **negative y
  points towards the track centre**: the flange of a wheel and the gauge corner of a rail lie at
  y < 0. A profile describes the *right-hand* wheel or rail seen in the direction of travel; the
  left one is its mirror image (``geometry`` mirrors it).
* wheel: y = 0 at the tape circle (the nominal rolling radius r0), the flange back at
  y = -0.070 for S1002; ``z`` is the radius increase over r0 (positive = larger radius, so the
  flange has z > 0, up to 0.028 for S1002). This is S and F(S) of EN 13715.
* rail: y = 0 and z = 0 at the profile's origin (for the generated 60E1: the highest point of the
  inclined head); ``z`` is the height, positive **up** (the head lies at z <= 0).

Readers (``read_profile``): SIMPACK ``.prw`` (wheel) / ``.prr`` (rail), MiniProf ``.ban`` (rail)
and ``.whl`` (wheel), and plain two-column text (``y z`` separated by blanks, tabs, commas or
semicolons; ``#``/``!``/``%`` comment lines; one optional non-numeric header line). Files in
these formats use other conventions; each reader converts them (see its docstring). Every defect
(a NaN, a lateral coordinate that does not increase, too few points) is a one-line
``ConfigError`` naming the file and the line.

Units: SIMPACK files state theirs (``units.len.f``); MiniProf files are mm. A plain file's unit is
``units="mm"`` or ``"m"``; when it is not given, it is guessed from the lateral extent (a profile
is 0.05-0.2 m wide: an extent above 1 means mm) and the guess is reported with
``warnings.warn``, never silently.

Smoothing (measured profiles only, never by default): ``smoothing=sigma`` fits a cubic smoothing
spline with Reinsch's criterion, sum (z_i - s(y_i))^2 <= n sigma^2, where sigma [m] is the
measuring noise (a MiniProf's is ~ 1-5 micrometre). A spline rather than a moving average
because (a) the contact geometry needs the profile's slope and curvature, which a spline gives
continuously, (b) a moving average flattens the flange tip and the gauge corner (curvature radii
of 12-13 mm, a few window widths) and shifts the contact, while the spline only removes what is
within the noise, and (c) the criterion has one physical parameter, the noise level.

References: EN 13715 (S1002); EN 13674-1 (60E1); SIMPACK profile file format (``.prw``/``.prr``
headers as written by SIMPACK 8/9); Reinsch, "Smoothing by spline functions", Numer. Math. 10
(1967) 177-183.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ParameterError, closest

KINDS = ("wheel", "rail")
UNITS = {"m": 1.0, "mm": 1e-3}
#: fewest points of a profile (a spline with its curvature needs a few; real files have hundreds)
MIN_POINTS = 5


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=np.float64)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Profile:
    """A wheel or rail profile in railhopf's frame (see the module docstring for the signs).

    Attributes
    ----------
    kind : {"wheel", "rail"}
    y : ndarray
        Lateral coordinate [m], strictly increasing, negative towards the track centre.
    z : ndarray
        Wheel: radius increase over the nominal rolling radius [m]; rail: height [m], up.
    name : str
        Short name (``"S1002"``, the file's stem).
    source : str
        Where it came from (a path, or the generator and its arguments).

    Raises
    ------
    ParameterError
        Unknown kind, arrays of different shapes or with fewer than ``MIN_POINTS`` points,
        non-finite values, y not strictly increasing.
    """

    kind: str
    y: np.ndarray
    z: np.ndarray
    name: str = ""
    source: str = ""

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ParameterError(f"kind={self.kind!r} is not allowed; a profile's kind is 'wheel' or 'rail'"
                                 f"{closest(str(self.kind), KINDS)}")
        y = _readonly(self.y)
        z = _readonly(self.z)
        if y.ndim != 1 or y.shape != z.shape or y.size < MIN_POINTS:
            raise ParameterError(f"profile {self.name!r}: y of shape {y.shape} and z of shape {z.shape}; need two "
                                 f"1-D arrays of the same length >= {MIN_POINTS}")
        bad = np.flatnonzero(~(np.isfinite(y) & np.isfinite(z)))
        if bad.size:
            i = int(bad[0])
            raise ParameterError(f"profile {self.name!r}: point {i} (y={y[i]!r}, z={z[i]!r}) is not finite")
        dec = np.flatnonzero(np.diff(y) <= 0.0)
        if dec.size:
            i = int(dec[0]) + 1
            raise ParameterError(f"profile {self.name!r}: y[{i}] = {y[i]:.9g} m does not increase (y[{i - 1}] = "
                                 f"{y[i - 1]:.9g} m); y must be strictly increasing")
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "z", z)

    @property
    def n(self) -> int:
        """Number of points."""
        return int(self.y.size)

    def to_dict(self) -> dict:
        """Plain data, unit suffixes on the arrays (for JSON)."""
        return {"kind": self.kind, "name": self.name, "source": self.source,
                "y_m": self.y.tolist(), "z_m": self.z.tolist()}


# --- readers ---------------------------------------------------------------------------------
def _fail(path, line_no, msg) -> ConfigError:
    where = f"{path}" if line_no is None else f"{path}, line {line_no}"
    return ConfigError(f"profile {where}: {msg}")


_NUM = re.compile(r"[\s,;]+")


def _numbers(text: str):
    return [t for t in _NUM.split(text.strip()) if t]


def _point(path, line_no, line):
    tokens = _numbers(line)
    if len(tokens) < 2:
        raise _fail(path, line_no, f"{line.strip()!r} has {len(tokens)} value(s); a profile point is two numbers 'y z'")
    try:
        y, z = float(tokens[0]), float(tokens[1])
    except ValueError:
        raise _fail(path, line_no, f"{line.strip()!r} is not two numbers 'y z'") from None
    if not (math.isfinite(y) and math.isfinite(z)):
        raise _fail(path, line_no, f"{line.strip()!r} is not finite (NaN or inf); every point needs finite y and z")
    return y, z


def _finish(path, kind, ys, zs, lines, name, scale) -> tuple[np.ndarray, np.ndarray]:
    """Check the points (count, monotone y) naming the file line; return them in m, y increasing."""
    if len(ys) < MIN_POINTS:
        raise _fail(path, None, f"{len(ys)} points; a profile needs at least {MIN_POINTS}")
    y = np.asarray(ys) * scale
    z = np.asarray(zs) * scale
    ln = np.asarray(lines)
    if y[-1] < y[0]:
        y, z, ln = y[::-1], z[::-1], ln[::-1]
    dec = np.flatnonzero(np.diff(y) <= 0.0)
    if dec.size:
        i = int(dec[0]) + 1
        raise _fail(path, int(ln[i]), f"the lateral coordinate {y[i] / scale:.9g} does not "
                    f"{'increase' if y[-1] > y[0] else 'change monotonically'} (previous point, line {int(ln[i - 1])}: "
                    f"{y[i - 1] / scale:.9g}); a {kind} profile needs a strictly monotone lateral coordinate")
    return y, z


def _read_text(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"profile {path}: no such file") from None
    except IsADirectoryError:
        raise ConfigError(f"profile {path}: is a directory, not a profile file") from None
    except OSError as exc:
        raise ConfigError(f"profile {path}: cannot be read ({exc.strerror or exc})") from None
    if b"\x00" in raw:
        raise ConfigError(f"profile {path}: binary file (contains NUL bytes); expected a text profile")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")  # MiniProf writes Windows code pages; the numbers are ASCII


def _read_simpack(path: Path, text: str):
    """SIMPACK ``.prw``/``.prr``: ``key = value ! comment`` header lines, points between
    ``point.begin`` and ``point.end`` (``!`` lines are comments). The stored points are turned
    into the profile by the header's ``mirror.y`` (y -> -y), ``mirror.z`` (z -> -z), ``shift.y``/``shift.z`` and ``units.len.f`` (file units per metre). SIMPACK's
    z points down: for a wheel that is the radius increase, for a rail we negate it (z up)."""
    header: dict[str, str] = {}
    ys, zs, lines = [], [], []
    inside = False
    block = ""
    for no, line in enumerate(text.splitlines(), start=1):
        s = line.split("!", 1)[0].strip()
        if not s:
            continue
        if s.endswith(".begin") and s != "point.begin":
            block = s[: -len(".begin")]
            continue
        if s == "point.begin":
            inside = True
            continue
        if s == "point.end":
            inside = False
            continue
        if inside:
            y, z = _point(path, no, s)
            ys.append(y)
            zs.append(z)
            lines.append(no)
        elif "=" in s:
            k, v = s.split("=", 1)
            # 'type' exists in the header (wheel/rail) and in the spline block (data file type)
            key = f"{block}.{k.strip()}" if block == "header" else k.strip()
            header[key] = v.strip().strip("'")

    def num(key, default):
        try:
            return float(header.get(key, default))
        except ValueError:
            raise _fail(path, None, f"header {key} = {header[key]!r} is not a number") from None

    ftype = int(num("header.type", -1)) if "header.type" in header else None
    kind = "wheel" if path.suffix.lower() == ".prw" else "rail"
    if ftype is not None and ftype in (0, 1) and ("wheel" if ftype == 1 else "rail") != kind:
        raise _fail(path, None, f"header type = {ftype} ({'wheel' if ftype == 1 else 'rail'}) contradicts the "
                    f"suffix {path.suffix} ({kind})")
    if num("rotate", 0.0) != 0.0:
        raise _fail(path, None, f"header rotate = {header['rotate']} is not supported; rotate the points before "
                    "reading, or give the inclination to the track instead")
    factor = num("units.len.f", 1.0)
    if not factor > 0:
        raise _fail(path, None, f"header units.len.f = {factor:g} must be > 0 (file length units per metre)")
    y = np.asarray(ys) + num("shift.y", 0.0)
    z = np.asarray(zs) + num("shift.z", 0.0)
    if int(num("mirror.y", 0)):
        y = -y
    if int(num("mirror.z", 0)):
        z = -z
    # 'inversion' only says in which order SIMPACK lists the points; ours is increasing y, which
    # _finish establishes for either order
    if kind == "rail":
        z = -z
    y, z = _finish(path, kind, list(y), list(z), lines, path.stem, 1.0 / factor)
    return kind, y, z


def _read_miniprof(path: Path, text: str):
    """MiniProf ``.ban`` (rail) / ``.whl`` (wheel): ``Key=value`` header lines up to ``ColumnDef``,
    then ``X Y`` points in mm (a stray leading ``"`` on a line is ignored: MiniProf writes one).
    X is mirrored against our y (X > 0 towards the track centre) and Y points down; so y = -X,
    and z = -Y for a rail, z = Y (the radius increase) for a wheel."""
    kind = "rail" if path.suffix.lower() == ".ban" else "wheel"
    ys, zs, lines = [], [], []
    in_data = False
    for no, line in enumerate(text.splitlines(), start=1):
        s = line.strip().lstrip('"').strip()
        if not s:
            continue
        if not in_data:
            if s.lower().startswith("columndef"):
                in_data = True
            continue
        y, z = _point(path, no, s)
        ys.append(-y)
        zs.append(-z if kind == "rail" else z)
        lines.append(no)
    if not in_data:
        raise _fail(path, None, "no 'ColumnDef=' line; a MiniProf file lists its points after it")
    y, z = _finish(path, kind, ys, zs, lines, path.stem, 1e-3)
    return kind, y, z


def _read_plain(path: Path, text: str, kind, units):
    ys, zs, lines = [], [], []
    for no, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s[0] in "#!%":
            continue
        if not ys and not _looks_numeric(s):
            continue  # one header line before the first point
        y, z = _point(path, no, s)
        ys.append(y)
        zs.append(z)
        lines.append(no)
    if units is None:
        extent = (max(ys) - min(ys)) if ys else 0.0
        units = "mm" if extent > 1.0 else "m"
        warnings.warn(f"profile {path}: no units given; guessed {units!r} from the lateral extent {extent:g} "
                      f"(a profile is 0.05-0.2 m wide); pass units='mm' or units='m' to silence this",
                      stacklevel=3)
    y, z = _finish(path, kind, ys, zs, lines, path.stem, UNITS[units])
    return kind, y, z


def _looks_numeric(s: str) -> bool:
    tokens = _numbers(s)
    try:
        [float(t) for t in tokens[:2]]
    except ValueError:
        return False
    return len(tokens) >= 2


def read_profile(path, kind: str | None = None, *, units: str | None = None, smoothing: float | None = None,
                 flip_z: bool = False, name: str | None = None) -> Profile:
    """Read a wheel or rail profile file.

    Parameters
    ----------
    path : str or Path
        ``.prw``/``.prr`` (SIMPACK), ``.ban``/``.whl`` (MiniProf), anything else plain text.
    kind : {"wheel", "rail"}, optional
        Required for plain text; for the other formats it must agree with the suffix.
    units : {"mm", "m"}, optional
        Plain text only (the other formats state theirs). Guessed with a warning when omitted.
    smoothing : float, optional
        Measuring noise sigma [m] of a measured profile, > 0: fit a cubic smoothing spline
        (module docstring) and return it on the file's points. Default: no smoothing.
    flip_z : bool
        Negate z after reading: for a plain file whose z axis points the other way (e.g. a wheel
        drawn with z up, the flange at negative z, as the EN 15302 reference files are).
    name : str, optional
        Default: the file's stem.

    Returns
    -------
    Profile

    Raises
    ------
    ConfigError
        Missing/unreadable file, a non-numeric or non-finite point, a lateral coordinate that
        is not strictly monotone, fewer than ``MIN_POINTS`` points (naming the file and line),
        an unknown or contradicting kind, unknown units, unsupported header values.
    ParameterError
        A smoothing sigma that is not a finite number > 0.

    Example
    -------
    >>> p = read_profile("MBench_S1002_v3.prw")  # doctest: +SKIP
    >>> p.kind, p.y[0]  # doctest: +SKIP
    ('wheel', -0.0696...)
    """
    p = Path(path)
    if kind is not None and kind not in KINDS:
        raise ConfigError(f"kind={kind!r} is not allowed; a profile's kind is 'wheel' or 'rail'{closest(str(kind), KINDS)}")
    if units is not None and units not in UNITS:
        raise ConfigError(f"units={units!r} is not allowed; a profile file's units are 'mm' or 'm'"
                          f"{closest(str(units), tuple(UNITS))}")
    text = _read_text(p)
    suffix = p.suffix.lower()
    if suffix in (".prw", ".prr"):
        got, y, z = _read_simpack(p, text)
    elif suffix in (".ban", ".whl"):
        got, y, z = _read_miniprof(p, text)
    else:
        if kind is None:
            raise ConfigError(f"profile {p}: a plain-text profile needs kind='wheel' or kind='rail' (only .prw, .prr, "
                              ".ban and .whl files say which they are)")
        got, y, z = _read_plain(p, text, kind, units)
    if kind is not None and kind != got:
        raise ConfigError(f"profile {p}: kind={kind!r} but a {suffix} file is a {got} profile")
    if units is not None and suffix in (".prw", ".prr", ".ban", ".whl"):
        raise ConfigError(f"profile {p}: units={units!r} is only for plain-text files; a {suffix} file states its own")
    source = str(p)
    if flip_z:
        z = -z
        source += " (z negated)"
    if smoothing is not None:
        z = smooth_heights(y, z, smoothing)
        source += f" (smoothing spline, sigma={smoothing:g} m)"
    return Profile(got, y, z, name=name or p.stem, source=source)


def smooth_heights(y, z, sigma: float) -> np.ndarray:
    """Cubic smoothing spline of z(y) with sum of squared residuals n sigma^2 (Reinsch), on y.

    Raises
    ------
    ParameterError
        sigma not a finite number > 0.
    """
    from scipy.interpolate import UnivariateSpline

    try:
        s = float(sigma)
    except (TypeError, ValueError):
        raise ParameterError(f"smoothing={sigma!r} is not a number; it is the measuring noise sigma in m") from None
    if not (math.isfinite(s) and s > 0):
        raise ParameterError(f"smoothing={sigma!r} is not allowed; the measuring noise sigma is a finite number > 0 m "
                             "(e.g. 2e-6)")
    y = np.asarray(y, dtype=float)
    z = np.asarray(z, dtype=float)
    spl = UnivariateSpline(y, z, k=3, s=y.size * s * s)
    return spl(y)


# --- S1002 (EN 13715) ------------------------------------------------------------------------
# section boundaries [mm] from the field side (S = +60) to the flange back (S = -70)
_S1002_A = (1.364323640, 0.066666667)
_S1002_B = (0.0, 3.358537058e-2, 1.565681624e-3, 2.810427944e-5, 5.844240864e-8, 1.562379023e-8,
            5.309217349e-15, 5.957839843e-12, 2.646656573e-13)
_S1002_C = (4.320221063e3, 1.038384026e3, 1.065501873e2, 6.051367875, 2.054332446e-1, 4.169739389e-3,
            4.687195829e-5, 2.252755540e-7)
_S1002_BOUNDS = (32.15796, -26.0, -35.0, -38.426669071, -39.764473993, -49.662510381, -62.764705882)


def s1002_height(s_mm) -> np.ndarray:
    """S1002 radius increase F(S) [mm] at lateral S [mm] (EN 13715; S = 0 tape circle, S < 0 flange).

    Valid for -70 <= S <= 60; the published coefficients leave steps of 1.2e-4 mm at S = -35 and
    3.7e-5 mm at S = -26 (inherent, see the data README)."""
    s = np.asarray(s_mm, dtype=float)
    b1, b2, b3, b4, b5, b6, b7 = _S1002_BOUNDS
    # the alternating signs of EN 13715's polynomials, folded into the coefficients
    pb = np.array(_S1002_B) * np.array([1, -1, 1, -1, 1, -1, 1, -1, 1])
    pc = -np.array(_S1002_C)
    fa = _S1002_A[0] - _S1002_A[1] * s
    fb = np.polynomial.polynomial.polyval(s, pb)
    fc = np.polynomial.polynomial.polyval(s, pc)
    with np.errstate(invalid="ignore"):
        fd = 16.446 - np.sqrt(13.0**2 - (s + 26.210665) ** 2)
        fe = -93.576667419 - 2.747477419 * s
        ff = 8.834924130 + np.sqrt(20.0**2 - (s + 58.558326413) ** 2)
        fg = 16.0 + np.sqrt(12.0**2 - (s + 55.0) ** 2)
        fh = 9.519259302 + np.sqrt(np.maximum(20.5**2 - (s + 49.5) ** 2, 0.0))
    return np.select([s >= b1, s >= b2, s >= b3, s >= b4, s >= b5, s >= b6, s >= b7], [fa, fb, fc, fd, fe, ff, fg],
                     default=fh)


def s1002(step: float = 5e-5) -> Profile:
    """The S1002 wheel profile, generated from EN 13715's sections, on S = -70 ... +60 mm.

    Parameters
    ----------
    step : float
        Lateral spacing of the points [m], 1e-6 ... 1e-3 (default 0.05 mm: the contact geometry
        resamples it with a spline; the flange-root arc R13 is then 260 points per radian).
    """
    step = _check_step(step)
    s = np.linspace(-70.0, 60.0, int(round(0.130 / step)) + 1)
    return Profile("wheel", s * 1e-3, s1002_height(s) * 1e-3, name="S1002", source=f"railhopf.wheelrail.s1002(step={step:g})")


def _check_step(step) -> float:
    try:
        h = float(step)
    except (TypeError, ValueError):
        raise ParameterError(f"step={step!r} is not a number; it is the point spacing in m") from None
    if not (1e-6 <= h <= 1e-3):
        raise ParameterError(f"step={step!r} m is not allowed; the point spacing is 1e-6 ... 1e-3 m")
    return h


# --- 60E1 (EN 13674-1) -----------------------------------------------------------------------
_R_CROWN, _R_SHOULDER, _R_CORNER = 300.0, 80.0, 13.0
_X_CROWN, _X_SHOULDER = 10.228, 26.0265
#: lowest point generated on the head side [mm below the top, upright]: below the flange tip's
#: deepest reach (28 mm flange + a few mm of lift), above the fishing surface
_SIDE_DEPTH = 38.5


def _head_60e1_upright(step_mm: float) -> tuple[np.ndarray, np.ndarray]:
    """One half (x >= 0) of the upright 60E1 head as a polyline (x, z) [mm], z up, top at 0.

    The tangent points are recomputed from the radii and the two x limits of the data README,
    so the arcs join with continuous slope to rounding."""
    # crown R300 centre (0, -300); R80 tangent inside it: centre on the line from (0,-300)
    # through the crown's end point, 80 from that point
    zc = -_R_CROWN + math.sqrt(_R_CROWN**2 - _X_CROWN**2)
    ux, uz = _X_CROWN / _R_CROWN, (zc + _R_CROWN) / _R_CROWN  # unit normal at the crown end
    c80 = (_X_CROWN - _R_SHOULDER * ux, zc - _R_SHOULDER * uz)
    # R80 ends at x = 26.0265; R13 tangent there
    z80 = c80[1] + math.sqrt(_R_SHOULDER**2 - (_X_SHOULDER - c80[0]) ** 2)
    vx, vz = (_X_SHOULDER - c80[0]) / _R_SHOULDER, (z80 - c80[1]) / _R_SHOULDER
    c13 = (_X_SHOULDER - _R_CORNER * vx, z80 - _R_CORNER * vz)
    # the head side leans 1:20 outwards going down: its outward normal is (cos b, sin b) with
    # tan b = 1/20 pointing slightly up; the R13 ends where its normal is that
    b = math.atan(1.0 / 20.0)
    xe, ze = c13[0] + _R_CORNER * math.cos(b), c13[1] + _R_CORNER * math.sin(b)
    pieces = []

    def arc(cx, cz, r, t0, t1):
        n = max(int(abs(t1 - t0) * r / step_mm), 8)
        t = np.linspace(t0, t1, n + 1)[:-1]
        pieces.append(np.column_stack([cx + r * np.cos(t), cz + r * np.sin(t)]))

    arc(0.0, -_R_CROWN, _R_CROWN, math.pi / 2, math.atan2(uz, ux))
    arc(c80[0], c80[1], _R_SHOULDER, math.atan2(uz, ux), math.atan2(vz, vx))
    arc(c13[0], c13[1], _R_CORNER, math.atan2(vz, vx), b)
    depth = ze + _SIDE_DEPTH
    n = max(int(depth / step_mm), 8)
    t = np.linspace(0.0, depth, n + 1)
    pieces.append(np.column_stack([xe + t / 20.0, ze - t]))
    xz = np.vstack(pieces)
    return xz[:, 0], xz[:, 1]


def rail_60e1(inclination: float = 1.0 / 40.0, step: float = 5e-5) -> Profile:
    """The 60E1 rail head (EN 13674-1), inclined towards the track centre, in railhopf's rail frame.

    Generated from the radii R300 / R80 / R13 and the 1:20 head side; the head side is drawn down
    to 38.5 mm below the top (below that the rail is not reached by a wheel). The inclined profile
    is put with its origin at its highest point (the convention of the Manchester benchmark), y < 0
    towards the gauge side, z up.

    Parameters
    ----------
    inclination : float
        Rail inclination tan(angle) towards the track centre, 0 ... 0.1 (1/40 = 0.025, 1/20 = 0.05;
        0 = upright).
    step : float
        Point spacing along the arcs [m], 1e-6 ... 1e-3 (default 0.05 mm).

    Raises
    ------
    ParameterError
        Inclination or step out of range.
    """
    step = _check_step(step)
    incl = _check_inclination(inclination)
    x, z = _head_60e1_upright(step * 1e3)
    # both halves; x > 0 is the field side in the upright drawing, and our y < 0 is the gauge side
    x = np.concatenate([-x[::-1], x[1:]])
    z = np.concatenate([z[::-1], z[1:]])
    a = math.atan(incl)
    # turning the head towards the track centre (-y) tilts its normal to (-sin a, cos a)
    yr = x * math.cos(a) - z * math.sin(a)
    zr = x * math.sin(a) + z * math.cos(a)
    # the highest point of the turned crown is where the crown's normal is vertical
    top_y, top_z = _R_CROWN * math.sin(a), _R_CROWN * (1.0 - math.cos(a))
    y_mm, z_mm = yr - top_y, zr - top_z
    return Profile("rail", y_mm * 1e-3, z_mm * 1e-3, name="60E1",
                   source=f"railhopf.wheelrail.rail_60e1(inclination={incl:g}, step={step:g})")


def _check_inclination(inclination) -> float:
    try:
        v = float(inclination)
    except (TypeError, ValueError):
        raise ParameterError(f"inclination={inclination!r} is not a number; it is tan(angle), e.g. 0.025 for 1:40") from None
    if not (0.0 <= v <= 0.1):
        raise ParameterError(f"inclination={inclination!r} is not allowed; a rail inclination is 0 ... 0.1 "
                             "(1/40 = 0.025, 1/20 = 0.05)")
    return v


#: generated profiles by name (``profile_by_name``)
BUILTIN_PROFILES = {"S1002": "wheel", "60E1": "rail"}


def profile_by_name(name: str, kind: str, *, units: str | None = None) -> Profile:
    """A generated profile by name (``BUILTIN_PROFILES``; 60E1 upright: a track inclines it) or,
    for any other string, the file it names (``read_profile`` with ``kind``).

    Raises
    ------
    ConfigError
        Neither a built-in name of that kind nor a readable profile file.
    """
    if BUILTIN_PROFILES.get(name) == kind:
        return s1002() if name == "S1002" else rail_60e1(0.0)
    p = Path(name)
    if not p.exists():
        names = tuple(k for k, v in BUILTIN_PROFILES.items() if v == kind)
        raise ConfigError(f"{kind} profile {name!r} is neither a built-in {kind} profile ({', '.join(names)}) nor an "
                          f"existing file{closest(str(name), names)}")
    plain = p.suffix.lower() not in (".prw", ".prr", ".ban", ".whl")
    return read_profile(p, kind, units=units if plain else None)


__all__ = ["KINDS", "UNITS", "MIN_POINTS", "Profile", "read_profile", "smooth_heights", "s1002_height", "s1002",
           "rail_60e1", "BUILTIN_PROFILES", "profile_by_name"]
