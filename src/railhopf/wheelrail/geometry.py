"""Rigid wheel-rail contact geometry of a wheelset on a track, tabulated in its lateral displacement.

``contact_geometry(wheelset, track, ys)`` finds, for each lateral displacement y of the
wheelset (no yaw), the roll angle and the lift at which both wheels touch their rails, and at
each wheel the contact point on wheel and rail, the rolling radius, the contact angle, Hertz's
ellipse at a static wheel load and Kalker's coefficients. The search is a compiled kernel
(``_kernels.contact_search``); this module prepares the profiles, places them, and derives the
rest.

Frames and signs (track seen in the direction of travel): Y lateral, **positive towards the right
rail**; Z up; y > 0 moves the wheelset to the right (the right flange closes in); the roll angle
phi > 0 lifts the right wheel. Profiles are railhopf's (``profiles``): the right wheel and rail as
given, the left ones their mirror images (or their own profiles, given in the same right-hand
frame). Per wheel, the contact point is reported in the wheel's profile coordinate
(``contact_y_wheel_m``: 0 at the tape circle, < 0 towards the flange), in the rail's
(``contact_y_rail_m``: 0 at the rail's highest point, < 0 towards the gauge side) and in the track
frame; the contact angle is the rail surface's slope angle there, positive on a tread that
rises towards the field side and about +1.2 rad on the flange, for both wheels (magnitudes, as in
an RSGEO table). ``delta_r_m = r_right - r_left`` (EN 15302's Delta r, the input of ``conicity``),
``delta_tan_gamma = tan(delta_right) - tan(delta_left)``.

Placement: the tape circles are ``flange_back_spacing / 2 + (tape circle to flange back)`` from the
wheelset centre; each rail is put so that its gauge point -- its gauge-side point ``gauge_depth``
(14 mm) below its highest point -- lies at ``gauge / 2``, after the profile is turned by the
track's ``inclination`` towards the track centre and re-referenced to its new highest point.

Rigid contact and two-point contact. At each y the vertical gap between a wheel and its rail is
minimised over the wheel's profile points (uniform resampling, ``wheel_step_m``; the minimum
refined by a parabola through the three lowest samples); the contact is the global minimum. A
second local minimum at least ``two_point_separation_m`` away along the wheel whose gap exceeds
the contact's by at most ``two_point_gap_m`` makes it a **two-point contact**: it is reported as
the ``secondary_*`` fields of that wheel (position, gap, contact angle, rolling radius) and
``two_point`` is True. The secondary point is always reported where it exists (with its gap), so
a caller can choose another threshold. The default 0.1 mm is about the static Hertz approach of a
loaded wheel: within it, an elastic wheel would press on both points.

Contact-point jumps: where the contact point on a wheel moves by more than ``jump_threshold_m``
between neighbouring y and keeps doing so as the interval is halved (the rigid contact switches
from one local minimum of the gap to another), a ``ContactJump`` record gives the bracketing
interval of y (``jump_resolution_m`` wide, default 0.1 um) and the positions and contact angles
on either side. A jump is a discontinuity: it is bracketed, never "located".

Hertz and Kalker: relative curvatures A = cos(delta) / (2 r) along the rail (the rail is
straight) and B = (kappa_wheel + kappa_rail) / 2 across (each profile's curvature at the contact,
positive when convex towards the other body); ``hertz.hertz_ellipse`` at the normal force
N0 = wheel_load / cos(delta) (the normal force whose vertical component is the static wheel
load) gives a, b and the static penetration q0; ``kalker.kalker_coefficients`` interpolates
Kalker's table (not a fit). A point outside Hertz's theory (B <= 0: conformal) has NaN there.

Limitations: no yaw angle (the contact points of a yawed wheelset move forward/back and slightly
sideways: ~0.1 mm laterally at 10 mrad on the flange); rigid bodies (elastic contact spreads a
jump over ~0.1 mm of y and moves the patch centre from the rigid point); one contact per wheel in
the RSGEO output (the primary one: the tables jump where the contact jumps).

References: Shackleton & Iwnicki, Wheel-rail contact benchmark, VSD 46 (2008); Johnson, Contact
Mechanics (1985); Kalker (1967); EN 15302.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..results import Status, to_jsonable
from . import _kernels as K
from .hertz import hertz_ellipse
from .kalker import kalker_coefficients
from .profiles import Profile


def _version() -> str:
    from .._version import __version__

    return __version__


# --- inputs ----------------------------------------------------------------------------------


def _positive(name, value, lo, hi, unit):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}={value!r} is not a number [{unit}]") from None
    if not (math.isfinite(v) and lo <= v <= hi):
        raise ParameterError(f"{name}={value!r} {unit} is not allowed; {name} is in {lo:g} ... {hi:g} {unit}")
    return v


def _check_profile(name, p, kind):
    if not isinstance(p, Profile):
        raise ParameterError(f"{name} is a {type(p).__name__}; it must be a Profile (see railhopf.wheelrail.profiles)")
    if p.kind != kind:
        raise ParameterError(f"{name} is a {p.kind} profile ({p.name!r}); a {kind} profile is needed")


@dataclass(frozen=True, eq=False)
class Wheelset:
    """A wheelset's contact geometry.

    Attributes
    ----------
    wheel_right : Profile
        Right wheel profile (railhopf's frame: tape circle at 0, flange at negative y).
    wheel_left : Profile, optional
        Left wheel profile in the same right-hand frame (default: the right one, mirrored).
    rolling_radius : float
        Nominal rolling radius r0 of the right wheel at its tape circle [m], 0.2 ... 0.8
        (default 0.46).
    rolling_radius_left : float, optional
        The left wheel's (default: the right wheel's), for wheels of different diameters.
    flange_back_spacing : float
        Distance between the flange backs [m], 1.3 ... 1.7 (default 1.360).
    flange_back_y : float, optional
        Lateral coordinate of the flange back in the wheel profiles [m], < 0 (default: the
        profile's first point, -0.070 for S1002).
    """

    wheel_right: Profile
    wheel_left: Profile | None = None
    rolling_radius: float = 0.46
    rolling_radius_left: float | None = None
    flange_back_spacing: float = 1.360
    flange_back_y: float | None = None

    def __post_init__(self):
        _check_profile("wheel_right", self.wheel_right, "wheel")
        if self.wheel_left is not None:
            _check_profile("wheel_left", self.wheel_left, "wheel")
        _positive("rolling_radius", self.rolling_radius, 0.2, 0.8, "m")
        if self.rolling_radius_left is not None:
            _positive("rolling_radius_left", self.rolling_radius_left, 0.2, 0.8, "m")
        _positive("flange_back_spacing", self.flange_back_spacing, 1.3, 1.7, "m")
        if self.flange_back_y is not None:
            _positive("flange_back_y", self.flange_back_y, -0.2, -1e-3, "m")

    @property
    def left(self) -> Profile:
        return self.wheel_left if self.wheel_left is not None else self.wheel_right

    @property
    def r0_left(self) -> float:
        return float(self.rolling_radius_left if self.rolling_radius_left is not None else self.rolling_radius)

    def tape_circle_offset(self, side: str) -> float:
        """Lateral distance of the tape circle from the wheelset centre [m]."""
        p = self.wheel_right if side == "right" else self.left
        fb = float(p.y[0]) if self.flange_back_y is None else float(self.flange_back_y)
        return 0.5 * self.flange_back_spacing - fb


@dataclass(frozen=True, eq=False)
class Track:
    """A straight track's rails.

    Attributes
    ----------
    rail_right : Profile
        Right rail profile as drawn (railhopf's frame; upright for a standard profile).
    rail_left : Profile, optional
        Left rail in the same right-hand frame (default: the right one, mirrored).
    gauge : float
        Track gauge [m] measured ``gauge_depth`` below the rail top, 1.0 ... 1.7 (default 1.435).
    gauge_depth : float
        Depth of the gauge points below the rail top [m], 0 ... 0.03 (default 0.014).
    inclination : float
        Rail inclination tan(angle) towards the track centre applied to the profiles, 0 ... 0.1
        (default 0: the profiles are already inclined, like the Manchester benchmark's rail; 1/40
        for an upright 60E1 on a 1:40 track).
    """

    rail_right: Profile
    rail_left: Profile | None = None
    gauge: float = 1.435
    gauge_depth: float = 0.014
    inclination: float = 0.0

    def __post_init__(self):
        _check_profile("rail_right", self.rail_right, "rail")
        if self.rail_left is not None:
            _check_profile("rail_left", self.rail_left, "rail")
        _positive("gauge", self.gauge, 1.0, 1.7, "m")
        _positive("gauge_depth", self.gauge_depth, 0.0, 0.03, "m")
        _positive("inclination", self.inclination, 0.0, 0.1, "")

    @property
    def left(self) -> Profile:
        return self.rail_left if self.rail_left is not None else self.rail_right


@dataclass(frozen=True)
class GeometryOptions:
    """How the contact geometry is computed (every default documented; change with ``dataclasses.replace``).

    Attributes
    ----------
    wheel_step_m : float
        Resampling step of the wheel profiles [m] (default 5e-5; 1e-6 ... 5e-4). The contact's
        position is refined below it by a parabola; the cost is proportional to 1/step.
    rail_step_m : float
        Resampling step of the rail profiles [m] (default 1e-5; 1e-6 ... 5e-4); heights are
        interpolated linearly between samples, an error of h^2 / (8 R) = 1e-9 m on the R13 corner.
    two_point_gap_m : float
        Largest gap of a secondary contact point that makes a two-point contact [m] (default 1e-4).
    two_point_separation_m : float
        Least distance along the wheel between the primary and a secondary point [m] (default 2e-3).
    jump_threshold_m : float
        Contact-point displacement on a wheel between neighbouring y that is a jump candidate [m]
        (default 1e-3); a candidate is a jump if the move stays above it as the interval is
        halved down to ``jump_resolution_m``.
    jump_resolution_m : float
        Width of the interval of y that brackets a jump [m] (default 1e-7; 1e-10 ... 1e-3).
    wheel_load_n : float
        Static vertical load per wheel [N] for Hertz's ellipse (default 5e4, a 10 t axle).
    young_modulus_pa, poisson_ratio : float
        Elastic constants of wheel and rail (default 2.1e11 Pa, 0.28).
    roll_tol_rad : float
        Newton tolerance on the roll angle [rad] (default 1e-13).
    max_iter : int
        Newton iterations per y (default 40).
    """

    wheel_step_m: float = 5e-5
    rail_step_m: float = 1e-5
    two_point_gap_m: float = 1e-4
    two_point_separation_m: float = 2e-3
    jump_threshold_m: float = 1e-3
    jump_resolution_m: float = 1e-7
    wheel_load_n: float = 5e4
    young_modulus_pa: float = 2.1e11
    poisson_ratio: float = 0.28
    roll_tol_rad: float = 1e-13
    max_iter: int = 40

    def __post_init__(self):
        _positive("wheel_step_m", self.wheel_step_m, 1e-6, 5e-4, "m")
        _positive("rail_step_m", self.rail_step_m, 1e-6, 5e-4, "m")
        _positive("two_point_gap_m", self.two_point_gap_m, 0.0, 0.01, "m")
        _positive("two_point_separation_m", self.two_point_separation_m, 1e-4, 0.05, "m")
        _positive("jump_threshold_m", self.jump_threshold_m, 1e-5, 0.05, "m")
        _positive("jump_resolution_m", self.jump_resolution_m, 1e-10, 1e-3, "m")
        _positive("wheel_load_n", self.wheel_load_n, 1.0, 1e6, "N")
        _positive("young_modulus_pa", self.young_modulus_pa, 1e9, 1e13, "Pa")
        _positive("poisson_ratio", self.poisson_ratio, 0.0, 0.5, "")
        _positive("roll_tol_rad", self.roll_tol_rad, 1e-16, 1e-6, "rad")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, (int, np.integer)) or not 1 <= self.max_iter <= 1000:
            raise ParameterError(f"max_iter={self.max_iter!r} is not allowed; it is an integer in 1 ... 1000")


# --- results ---------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class WheelContact:
    """One wheel's contact at each y (arrays over the y grid; SI units, magnitudes per wheel).

    Attributes
    ----------
    contact_y_wheel_m, contact_y_rail_m : lateral position on the wheel and rail profiles.
    contact_y_track_m, contact_z_track_m : the contact point in the track frame (Y to the right).
    contact_offset_m : lateral distance of the contact point from the wheelset centre
        (tape-circle offset + contact_y_wheel_m; RSGEO column 6).
    rolling_radius_m, contact_angle_rad.
    semi_axis_a_m, semi_axis_b_m : Hertz semi-axes along / across the rail at ``normal_force_n``.
    penetration_m : Hertz approach at that force (RSGEO's q0).
    normal_force_n : wheel_load / cos(contact angle).
    c11, c22, c23 : Kalker's coefficients.
    kalker_outside : a/b outside Kalker's table (its end row used).
    curvature_wheel_per_m, curvature_rail_per_m : transverse curvatures, + convex.
    two_point : a second contact point within ``two_point_gap_m``.
    secondary_y_wheel_m, secondary_y_rail_m, secondary_gap_m, secondary_contact_angle_rad,
    secondary_rolling_radius_m : the second local minimum of the gap (NaN where none).
    """

    contact_y_wheel_m: np.ndarray
    contact_y_rail_m: np.ndarray
    contact_y_track_m: np.ndarray
    contact_z_track_m: np.ndarray
    contact_offset_m: np.ndarray
    rolling_radius_m: np.ndarray
    contact_angle_rad: np.ndarray
    semi_axis_a_m: np.ndarray
    semi_axis_b_m: np.ndarray
    penetration_m: np.ndarray
    normal_force_n: np.ndarray
    c11: np.ndarray
    c22: np.ndarray
    c23: np.ndarray
    kalker_outside: np.ndarray
    curvature_wheel_per_m: np.ndarray
    curvature_rail_per_m: np.ndarray
    two_point: np.ndarray
    secondary_y_wheel_m: np.ndarray
    secondary_y_rail_m: np.ndarray
    secondary_gap_m: np.ndarray
    secondary_contact_angle_rad: np.ndarray
    secondary_rolling_radius_m: np.ndarray

    def to_dict(self) -> dict:
        return {f.name: to_jsonable(getattr(self, f.name)) for f in dataclasses.fields(self)}


@dataclass(frozen=True)
class ContactJump:
    """A jump of the contact point on one wheel, bracketed between two neighbouring y.

    Attributes
    ----------
    side : "right" or "left"
    y_interval_m : (y_before, y_after) [m]
    from_y_wheel_m, to_y_wheel_m : contact position on the wheel before and after [m]
    from_contact_angle_rad, to_contact_angle_rad : contact angle before and after
    status : Status.BRACKETED (a jump is never located more precisely than the y grid)
    """

    side: str
    y_interval_m: tuple
    from_y_wheel_m: float
    to_y_wheel_m: float
    from_contact_angle_rad: float
    to_contact_angle_rad: float
    status: Status = Status.BRACKETED

    def to_dict(self) -> dict:
        return {"side": self.side, "y_interval_mm": [v * 1e3 for v in self.y_interval_m],
                "from_y_wheel_mm": self.from_y_wheel_m * 1e3, "to_y_wheel_mm": self.to_y_wheel_m * 1e3,
                "from_contact_angle_rad": self.from_contact_angle_rad, "to_contact_angle_rad": self.to_contact_angle_rad,
                "status": self.status.code}


_STATUS = {K.OK: Status.SUCCESS, K.NO_OVERLAP: Status.DIVERGED, K.NOT_CONVERGED: Status.NOT_CONVERGED,
           K.AT_EDGE: Status.NOT_FOUND}
_REASON = {K.OK: "", K.NO_OVERLAP: "a wheel is not above its rail (derailed)",
           K.NOT_CONVERGED: "the roll iteration did not converge",
           K.AT_EDGE: "the contact lies at the end of a profile's data: extend the wheel or rail profile"}


@dataclass(frozen=True, eq=False)
class ContactGeometry:
    """Contact geometry of a wheelset on a track over a grid of lateral displacements.

    Attributes
    ----------
    y_m : ndarray
        Lateral displacements [m] (> 0 to the right).
    roll_rad : ndarray
        Wheelset roll angle (> 0 lifts the right wheel).
    lift_m : ndarray
        Height of the wheelset centre relative to its height at y = 0 [m].
    delta_r_m : ndarray
        r_right - r_left [m].
    delta_tan_gamma : ndarray
        tan(contact angle right) - tan(contact angle left) [-].
    roll_angle_parameter : ndarray
        e0 phi / delta_r (e0 half the distance between the tape circles; NaN where delta_r = 0):
        the roll angle per rolling-radius difference, normalised so that it is 1/2 for a wheelset
        whose roll only follows its radii (phi = delta_r / (2 e0)). This normalisation is ours;
        EN 15302:2021's roll angle parameter was not available to check it against.
    right, left : WheelContact
    jumps : tuple of ContactJump
    status : tuple of Status per y (SUCCESS; DIVERGED = derailed; NOT_CONVERGED; NOT_FOUND = the
        contact lies on the first or last point of a profile, where its data end: the values are
        given but describe the data's end, not the real surface)
    reasons : tuple of str
    wheelset, track, options : the inputs
    rail_offset_m : (right, left) lateral position of each rail's origin from the track centre [m]
    tape_circle_offset_m : (right, left) tape circles' distances from the wheelset centre [m]
    """

    y_m: np.ndarray
    roll_rad: np.ndarray
    lift_m: np.ndarray
    delta_r_m: np.ndarray
    delta_tan_gamma: np.ndarray
    roll_angle_parameter: np.ndarray
    right: WheelContact
    left: WheelContact
    jumps: tuple
    status: tuple
    reasons: tuple
    wheelset: Wheelset = field(repr=False)
    track: Track = field(repr=False)
    options: GeometryOptions = field(default_factory=GeometryOptions)
    rail_offset_m: tuple = (0.0, 0.0)
    tape_circle_offset_m: tuple = (0.0, 0.0)

    @property
    def ok(self) -> bool:
        return all(s is Status.SUCCESS for s in self.status)

    def side(self, name: str) -> WheelContact:
        if name not in ("right", "left"):
            raise ParameterError(f"side={name!r} is not allowed; it is 'right' or 'left'")
        return self.right if name == "right" else self.left

    def conicity(self, amplitudes, *, options=None):
        """EN 15302 tan(gamma_e) at ``amplitudes`` [m] from this geometry's Delta r (``conicity``)."""
        from .conicity import ConicityOptions, equivalent_conicity

        # only displacements with a regular contact: one at a profile's data end has a finite but
        # meaningless Delta r (a wheel beside its rail gave tan(gamma_e) = 0 at every amplitude)
        good = np.isfinite(self.delta_r_m) & np.array([st is Status.SUCCESS for st in self.status], dtype=bool)
        if not good.any():
            k = 0
            raise ParameterError(
                f"no displacement of the wheelset has a regular contact (at y = {self.y_m[k] * 1e3:.3f} mm: "
                f"{self.reasons[k]}): check the gauge ({self.track.gauge:g} m), the flange-back spacing "
                f"({self.wheelset.flange_back_spacing:g} m) and the profiles")
        return equivalent_conicity(self.y_m[good], self.delta_r_m[good], amplitudes,
                                   options=options or ConicityOptions())

    def to_dict(self) -> dict:
        return {
            "y_m": to_jsonable(self.y_m), "roll_rad": to_jsonable(self.roll_rad), "lift_m": to_jsonable(self.lift_m),
            "delta_r_m": to_jsonable(self.delta_r_m), "delta_tan_gamma": to_jsonable(self.delta_tan_gamma),
            "roll_angle_parameter": to_jsonable(self.roll_angle_parameter),
            "right": self.right.to_dict(), "left": self.left.to_dict(),
            "contact_jumps": [j.to_dict() for j in self.jumps],
            "status": [s.code for s in self.status], "reasons": list(self.reasons),
            "setup": {
                "wheel_right": self.wheelset.wheel_right.name, "wheel_left": self.wheelset.left.name,
                "rail_right": self.track.rail_right.name, "rail_left": self.track.left.name,
                "rolling_radius_m": self.wheelset.rolling_radius, "rolling_radius_left_m": self.wheelset.r0_left,
                "flange_back_spacing_m": self.wheelset.flange_back_spacing, "gauge_m": self.track.gauge,
                "gauge_depth_m": self.track.gauge_depth, "inclination": self.track.inclination,
                "rail_offset_m": list(self.rail_offset_m), "tape_circle_offset_m": list(self.tape_circle_offset_m),
            },
            "railhopf_version": _version(),
            "options": dataclasses.asdict(self.options),
        }

    def plot(self, path=None):
        """Contact positions, Delta r and contact angle versus y (``plotting.plot_geometry``)."""
        from .plotting import plot_geometry

        return plot_geometry(self, path=path)


# --- preparation -----------------------------------------------------------------------------
def incline(p: Profile, inclination: float) -> Profile:
    """A rail profile turned by ``inclination`` (tan) towards the track centre (-y), re-referenced
    to its new highest point (y = z = 0 there). ``inclination = 0`` returns it unchanged."""
    if inclination == 0.0:
        return p
    a = math.atan(inclination)
    y = p.y * math.cos(a) - p.z * math.sin(a)
    z = p.y * math.sin(a) + p.z * math.cos(a)
    if np.any(np.diff(y) <= 0):
        raise ParameterError(f"rail {p.name!r}: turned by {inclination:g} its lateral coordinate is no longer "
                             "increasing (a head side steeper than the inclination): give it already inclined")
    from scipy.interpolate import CubicSpline

    spl = CubicSpline(y, z)
    k = int(np.argmax(z))
    lo, hi = y[max(k - 2, 0)], y[min(k + 2, y.size - 1)]
    yy = np.linspace(lo, hi, 2001)
    kk = int(np.argmax(spl(yy)))
    y_top, z_top = yy[kk], float(spl(yy[kk]))
    return Profile("rail", y - y_top, z - z_top, name=p.name, source=f"{p.source}, inclined {inclination:g}")


def _resample(p: Profile, step: float):
    """Uniform grid (origin, step) and value, first and second derivative from a cubic spline."""
    from scipy.interpolate import CubicSpline

    spl = CubicSpline(p.y, p.z)
    n = int(math.floor((p.y[-1] - p.y[0]) / step)) + 1
    x = p.y[0] + step * np.arange(n)
    return float(p.y[0]), float(step), spl(x), spl(x, 1), spl(x, 2)


def _gauge_point(u0, hu, z, ztop, depth, name):
    """Gauge-side lateral coordinate where the rail first falls ``depth`` below its top."""
    k = int(np.argmax(z))
    level = ztop - depth
    below = np.flatnonzero(z[: k + 1] <= level)
    if below.size == 0:
        raise ParameterError(f"rail {name!r} does not reach {depth * 1e3:g} mm below its top on the gauge side "
                             f"(its gauge side ends {(ztop - z[0]) * 1e3:.3g} mm below); extend the profile or "
                             "reduce gauge_depth")
    j = int(below[-1])
    # linear between the last sample below the level and the next one above it
    t = (level - z[j]) / (z[j + 1] - z[j])
    return u0 + hu * (j + t)


def _pack(wheelset: Wheelset, track: Track, options: GeometryOptions):
    wheels = [wheelset.wheel_right, wheelset.left]
    rails = [incline(track.rail_right, track.inclination), incline(track.left, track.inclination)]
    ws = [_resample(p, options.wheel_step_m) for p in wheels]
    rs = [_resample(p, options.rail_step_m) for p in rails]
    nw = max(w[2].size for w in ws)
    nr = max(r[2].size for r in rs)

    def stack(items, n, j):
        out = np.full((2, n), np.nan)
        for i, it in enumerate(items):
            v = it[j]
            out[i, : v.size] = v
            out[i, v.size:] = v[-1] if j == 2 else 0.0
        return out

    # a wheel padded beyond its last point must never be the contact: lift it far away
    F = stack(ws, nw, 2)
    for i, w in enumerate(ws):
        F[i, w[2].size:] = -1.0
    F1, F2 = stack(ws, nw, 3), stack(ws, nw, 4)
    Z = stack(rs, nr, 2)
    for i, r in enumerate(rs):
        Z[i, r[2].size:] = -1.0
    Z1, Z2 = stack(rs, nr, 3), stack(rs, nr, 4)
    s0 = np.array([w[0] for w in ws])
    hs = np.array([w[1] for w in ws])
    u0 = np.array([r[0] for r in rs])
    hu = np.array([r[1] for r in rs])
    ztop = np.array([float(np.max(r[2])) for r in rs])
    ug = np.array([_gauge_point(r[0], r[1], r[2], zt, track.gauge_depth, p.name) for r, zt, p in zip(rs, ztop, rails)])
    yr = 0.5 * track.gauge - ug
    a = np.array([wheelset.tape_circle_offset("right"), wheelset.tape_circle_offset("left")])
    r0 = np.array([float(wheelset.rolling_radius), wheelset.r0_left])
    wheel_par = np.column_stack([a, r0, [float(w[2].size) for w in ws]])
    rail_par = np.column_stack([yr, ztop, [float(r[2].size) for r in rs]])
    return dict(wheel_par=wheel_par, rail_par=rail_par, s0=s0, hs=hs, F=F, F1=F1, F2=F2, u0=u0, hu=hu, Z=Z, Z1=Z1,
                Z2=Z2)


def _search(packed, ys, options):
    n = ys.size
    phi = np.empty(n)
    zc = np.empty(n)
    out = np.empty((2, n, K.N_OUT))
    status = np.empty(n, dtype=np.int64)
    min_sep = max(int(round(options.two_point_separation_m / options.wheel_step_m)), 2)
    K.contact_search(ys, packed["wheel_par"], packed["rail_par"], packed["s0"], packed["hs"], packed["F"],
                     packed["F1"], packed["F2"], packed["u0"], packed["hu"], packed["Z"], packed["Z1"], packed["Z2"],
                     min_sep, options.roll_tol_rad, options.max_iter, phi, zc, out, status)
    return phi, zc, out, status


def _curvature(d1, d2):
    return -d2 / (1.0 + d1 * d1) ** 1.5


def _ro(a):
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


def _wheel_contact(out, sd, offset, options) -> WheelContact:
    o = out[sd]
    s, u = o[:, K.O_S], o[:, K.O_U]
    r = o[:, K.O_R]
    delta = np.arctan(o[:, K.O_SLOPE])
    kw = _curvature(o[:, K.O_FW1], o[:, K.O_FW2])
    kr = _curvature(o[:, K.O_SLOPE], o[:, K.O_ZR2])
    with np.errstate(invalid="ignore"):
        A = 0.5 * np.cos(delta) / r
        B = 0.5 * (kw + kr)
        n0 = options.wheel_load_n / np.cos(delta)
    a, b, q0, _ = hertz_ellipse(np.where(np.isfinite(A), A, -1.0), np.where(np.isfinite(B), B, -1.0),
                                np.where(np.isfinite(n0), n0, 1.0), options.young_modulus_pa, options.poisson_ratio)
    c11, c22, c23, outside = kalker_coefficients(a, b, options.poisson_ratio)
    gap2 = o[:, K.O_GAP2]
    with np.errstate(invalid="ignore"):
        two = np.isfinite(gap2) & (gap2 <= options.two_point_gap_m)
    return WheelContact(
        contact_y_wheel_m=_ro(s), contact_y_rail_m=_ro(u), contact_y_track_m=_ro(o[:, K.O_Y]),
        contact_z_track_m=_ro(o[:, K.O_Z]), contact_offset_m=_ro(offset + s), rolling_radius_m=_ro(r),
        contact_angle_rad=_ro(delta), semi_axis_a_m=_ro(a), semi_axis_b_m=_ro(b), penetration_m=_ro(q0),
        normal_force_n=_ro(n0), c11=_ro(c11), c22=_ro(c22), c23=_ro(c23), kalker_outside=_ro(outside),
        curvature_wheel_per_m=_ro(kw), curvature_rail_per_m=_ro(kr), two_point=_ro(two),
        secondary_y_wheel_m=_ro(o[:, K.O_S2]), secondary_y_rail_m=_ro(o[:, K.O_U2]), secondary_gap_m=_ro(gap2),
        secondary_contact_angle_rad=_ro(np.arctan(o[:, K.O_SLOPE2])), secondary_rolling_radius_m=_ro(o[:, K.O_R2]),
    )


def _point(packed, y, options, sd):
    """(contact position on the wheel, contact angle) of side sd at one y."""
    _, _, out, _ = _search(packed, np.array([y]), options)
    return float(out[sd, 0, K.O_S]), float(math.atan(out[sd, 0, K.O_SLOPE]))


def _jumps(packed, ys, wc: WheelContact, side: str, options: GeometryOptions) -> list:
    """Jumps of the contact point on one wheel, bracketed by bisection to ``jump_resolution_m``.

    A neighbouring pair of y whose contact points are more than ``jump_threshold_m`` apart is a
    candidate; halving the interval towards the half with the larger move either keeps a move
    above the threshold down to the resolution (a jump: the contact switched between two minima
    of the gap) or does not (a fast but continuous move, e.g. on a coarse y grid)."""
    sd = 0 if side == "right" else 1
    s = wc.contact_y_wheel_m
    out = []
    for i in np.flatnonzero(np.abs(np.diff(s)) > options.jump_threshold_m):
        lo, hi = float(ys[i]), float(ys[i + 1])
        s_lo, s_hi = float(s[i]), float(s[i + 1])
        d_lo, d_hi = float(wc.contact_angle_rad[i]), float(wc.contact_angle_rad[i + 1])
        if not (math.isfinite(s_lo) and math.isfinite(s_hi)):
            continue
        while hi - lo > options.jump_resolution_m and abs(s_hi - s_lo) > options.jump_threshold_m:
            mid = 0.5 * (lo + hi)
            s_mid, d_mid = _point(packed, mid, options, sd)
            if not math.isfinite(s_mid):
                break
            if abs(s_mid - s_lo) > abs(s_hi - s_mid):
                hi, s_hi, d_hi = mid, s_mid, d_mid
            else:
                lo, s_lo, d_lo = mid, s_mid, d_mid
        if abs(s_hi - s_lo) > options.jump_threshold_m:
            out.append(ContactJump(side, (lo, hi), s_lo, s_hi, d_lo, d_hi))
    return out


def default_displacements(half_range_m: float = 0.010, n: int = 401) -> np.ndarray:
    """The usual grid: n points on [-half_range, +half_range] (default 401 on +-10 mm)."""
    return np.linspace(-half_range_m, half_range_m, n)


def contact_geometry(wheelset: Wheelset, track: Track, ys=None, *,
                     options: GeometryOptions = GeometryOptions()) -> ContactGeometry:
    """Rigid contact geometry of ``wheelset`` on ``track`` at lateral displacements ``ys``.

    Parameters
    ----------
    wheelset : Wheelset
    track : Track
    ys : array, optional
        Lateral displacements [m], strictly increasing, |y| <= 0.05 (default 401 points on
        +-10 mm).
    options : GeometryOptions

    Returns
    -------
    ContactGeometry
        A y where a wheel is off its rail or the roll does not converge has NaN and a status
        (never an exception).

    Raises
    ------
    ParameterError
        Bad ys, a rail that does not reach the gauge depth, an inclination that folds a rail.

    Example
    -------
    >>> from railhopf.wheelrail.profiles import s1002, rail_60e1
    >>> g = contact_geometry(Wheelset(s1002()), Track(rail_60e1(0.0), inclination=1 / 40))  # doctest: +SKIP
    >>> g.conicity([0.003]).tan_gamma_e  # doctest: +SKIP
    """
    ys = default_displacements() if ys is None else np.asarray(ys, dtype=float)
    if ys.ndim != 1 or ys.size < 1 or not np.all(np.isfinite(ys)) or np.any(np.abs(ys) > 0.05):
        raise ParameterError(f"ys of shape {ys.shape}: need a 1-D array of finite lateral displacements with "
                             "|y| <= 0.05 m")
    if ys.size > 1 and np.any(np.diff(ys) <= 0):
        raise ParameterError("ys must be strictly increasing")
    if not isinstance(options, GeometryOptions):
        raise ParameterError(f"options is a {type(options).__name__}; it must be a GeometryOptions")
    packed = _pack(wheelset, track, options)
    grid = np.concatenate([[0.0], ys])  # the centred position first: the lift's reference
    phi, zc, out, status = _search(packed, grid, options)
    phi, z_ref, out, status, zc = phi[1:], zc[0], out[:, 1:, :], status[1:], zc[1:]
    offsets = (float(packed["wheel_par"][0, 0]), float(packed["wheel_par"][1, 0]))
    right = _wheel_contact(out, 0, offsets[0], options)
    left = _wheel_contact(out, 1, offsets[1], options)
    dr = right.rolling_radius_m - left.rolling_radius_m
    e0 = 0.5 * (offsets[0] + offsets[1])
    with np.errstate(invalid="ignore", divide="ignore"):
        rap = np.where(np.abs(dr) > 1e-12, e0 * phi / dr, np.nan)
    jumps = tuple(_jumps(packed, ys, right, "right", options) + _jumps(packed, ys, left, "left", options))
    return ContactGeometry(
        y_m=_ro(ys.copy()), roll_rad=_ro(phi), lift_m=_ro(zc - z_ref), delta_r_m=_ro(dr),
        delta_tan_gamma=_ro(np.tan(right.contact_angle_rad) - np.tan(left.contact_angle_rad)),
        roll_angle_parameter=_ro(rap), right=right, left=left, jumps=jumps,
        status=tuple(_STATUS[int(s)] for s in status), reasons=tuple(_REASON[int(s)] for s in status),
        wheelset=wheelset, track=track, options=options,
        rail_offset_m=(float(packed["rail_par"][0, 0]), float(packed["rail_par"][1, 0])), tape_circle_offset_m=offsets,
    )


__all__ = ["Wheelset", "Track", "GeometryOptions", "WheelContact", "ContactJump", "ContactGeometry", "incline",
           "default_displacements", "contact_geometry"]
