"""Equivalent conicity tan(gamma_e) versus amplitude from a rolling-radius difference Delta r(y) (EN 15302).

Method (EN 15302:2008+A1:2010, section 5 and Annex B: integration of the nonlinear kinematic
equation, *not* harmonic linearisation). The wheelset rolls without slip on Delta r(y) =
r_right(y) - r_left(y), y > 0 towards the right wheel:

    y'' + Delta r(y) / (2 e0 r0) = 0          (' = d/dx, x the distance run)

Its solutions are closed orbits; the one with turning points y1 < y2, y2 - y1 = 2 amplitude, has
a wavelength L, and the equivalent conicity is the cone of a conical wheelset with the same
wavelength (Klingel): tan(gamma_e) = e0 r0 (2 pi / L)^2. We integrate the equation exactly by its
first integral instead of time-stepping it: with P(y) = integral of Delta r,

    (y')^2 = (P(y1) - P(y)) / (e0 r0),    L = 2 sqrt(e0 r0) * integral_{y1}^{y2} dy / sqrt(P(y1) - P(y)),

so tan(gamma_e) = pi^2 / I^2 with I the last integral: e0 and r0 cancel (EN 15302's result does
not depend on them either). The turning points satisfy P(y1) = P(y2), i.e. the mean of Delta r
over [y1, y2] is zero; for an asymmetric wheelset (Delta r(0) != 0) the cycle is about the
shifted equilibrium and the amplitude is half the distance between the turning points (the
standard's definition). The integral's square-root singularities at the turning points are
removed by y = y1 + amplitude (1 - cos theta) and the integral is the midpoint rule in theta
(``ConicityOptions.n_quadrature`` points), exact to ~1e-7 on the reference cases.

Delta r between its samples is interpolated linearly (P piecewise quadratic, evaluated exactly).
Why linear: Delta r of real profiles has jumps where the contact point jumps; a higher-order
interpolant rings at them and moves them; linear places each jump within its sample cell.
The reference case E5 (A/A wheels, the left one 1 mm smaller in radius; see ``docs/profiles.md``)
shows what the sampling of Delta r does: its tabulated Delta r is E1's plus 1 mm with a staircase
of up to +-0.17 mm on top (steps of 0.12-0.17 mm within single 0.1 mm cells, as a contact search
on coarsely sampled profiles produces), and on it our tan(gamma_e) differs from the standard's by
up to 0.0062 (1.5 mm amplitude; > 1e-3 at 1.0-2.4, 3.1-4.5 and 5.2-5.4 mm) and oscillates with the
amplitude (0.2764, 0.2795, 0.2756 at 1.0, 1.1, 1.2 mm) where the standard's decreases smoothly
(0.280, 0.279, 0.278). On E1's Delta r + 1 mm, the smooth Delta r of the same wheels, we reproduce
the E5 reference within 6e-4 at every amplitude: the reference is consistent, the tabulated E5
Delta r is not. Spline or PCHIP interpolation of the staircase does not help (same size of error).

Statuses per amplitude (``Status``): SUCCESS; NOT_FOUND when no closed orbit of that amplitude
lies within the tabulated Delta r (the cycle would leave the table, or the orbit through y1 turns
back before y2 because Delta r has another equilibrium inside). A flat Delta r = 0 over the
cycle's centre (a wheelset free to drift, reference case E4 below 2 mm) has an infinite
wavelength: tan(gamma_e) = 0, SUCCESS.

References: EN 15302:2008+A1:2010, Railway applications - Method for determining the equivalent
conicity, section 5 and Annex B; UIC 519 (2004); Klingel (1883).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..results import Status, to_jsonable


@dataclass(frozen=True)
class ConicityOptions:
    """How tan(gamma_e) is computed.

    Attributes
    ----------
    n_quadrature : int
        Midpoint-rule points over the half cycle in theta (default 4000; 200 ... 1e6). The error
        on piecewise-linear Delta r is second order in 1/n: 4000 gives ~1e-7 on E1-E9.
    xtol_m : float
        Tolerance on the turning point y1 [m] (default 1e-12; > 0).
    """

    n_quadrature: int = 4000
    xtol_m: float = 1e-12

    def __post_init__(self):
        n = self.n_quadrature
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 200 <= n <= 1_000_000:
            raise ParameterError(f"n_quadrature={n!r} is not allowed; it is an integer in 200 ... 1000000")
        if not (isinstance(self.xtol_m, (int, float)) and math.isfinite(self.xtol_m) and self.xtol_m > 0):
            raise ParameterError(f"xtol_m={self.xtol_m!r} is not allowed; it is a finite number > 0 [m]")


@dataclass(frozen=True, eq=False)
class ConicityResult:
    """tan(gamma_e) at each amplitude, with the cycle's turning points and a status per amplitude.

    Attributes
    ----------
    amplitude_m : ndarray
        Amplitudes [m] (half the distance between the turning points).
    tan_gamma_e : ndarray
        Equivalent conicity [-]; NaN where the status is not SUCCESS.
    y_turn_m : ndarray (n, 2)
        Turning points (y1, y2) of each cycle [m]; NaN where none.
    wavelength_factor : ndarray
        L / sqrt(e0 r0) [-]: the kinematic wavelength for a given e0 r0 (L = factor sqrt(e0 r0)).
    status : tuple of Status
    reasons : tuple of str
        Why an amplitude has no value ("" for SUCCESS).
    equilibrium_m : float
        The zero of Delta r nearest to y = 0 [m] (NaN if Delta r does not change sign).
    options : ConicityOptions
    """

    amplitude_m: np.ndarray
    tan_gamma_e: np.ndarray
    y_turn_m: np.ndarray
    wavelength_factor: np.ndarray
    status: tuple
    reasons: tuple
    equilibrium_m: float
    options: ConicityOptions = field(default_factory=ConicityOptions)

    def at(self, amplitude_m: float) -> float:
        """tan(gamma_e) at one of the computed amplitudes [m] (nearest within 1e-9 m)."""
        i = int(np.argmin(np.abs(self.amplitude_m - amplitude_m)))
        if abs(self.amplitude_m[i] - amplitude_m) > 1e-9:
            raise ParameterError(f"amplitude {amplitude_m!r} m was not computed; computed: "
                                 f"{self.amplitude_m[0]:g} ... {self.amplitude_m[-1]:g} m")
        return float(self.tan_gamma_e[i])

    def to_dict(self) -> dict:
        return {
            "amplitude_mm": (self.amplitude_m * 1e3).tolist(),
            "tan_gamma_e": to_jsonable(self.tan_gamma_e),
            "y_turn_mm": to_jsonable(self.y_turn_m * 1e3),
            "status": [s.code for s in self.status],
            "reasons": list(self.reasons),
            "equilibrium_mm": to_jsonable(self.equilibrium_m * 1e3),
            "options": dataclasses.asdict(self.options),
        }

    def plot(self, ax=None):
        """tan(gamma_e) versus amplitude (``railhopf.wheelrail.plotting.plot_conicity``)."""
        from .plotting import plot_conicity

        return plot_conicity(self, ax=ax)


def _check_delta_r(y, delta_r) -> tuple[np.ndarray, np.ndarray]:
    y = np.asarray(y, dtype=float)
    d = np.asarray(delta_r, dtype=float)
    if y.ndim != 1 or y.shape != d.shape or y.size < 3:
        raise ParameterError(f"y of shape {y.shape} and delta_r of shape {d.shape}: need two 1-D arrays of the same "
                             "length >= 3")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(d))):
        raise ParameterError("y and delta_r must be finite numbers (a derailed wheelset has no Delta r: cut the range)")
    bad = np.flatnonzero(np.diff(y) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ParameterError(f"y[{i}] = {y[i]:.9g} m does not increase (y[{i - 1}] = {y[i - 1]:.9g} m); y must be "
                             "strictly increasing")
    return y, d


def _primitive(y, d):
    """P at the nodes (trapezoid on a piecewise-linear Delta r is exact)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (d[1:] + d[:-1]) * np.diff(y))])


def _p_at(yq, y, d, p):
    i = np.clip(np.searchsorted(y, yq, side="right") - 1, 0, y.size - 2)
    t = yq - y[i]
    slope = (d[i + 1] - d[i]) / (y[i + 1] - y[i])
    return p[i] + t * (d[i] + 0.5 * slope * t)


def _equilibrium(y, d) -> float:
    s = np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) <= 0)
    if s.size == 0:
        return math.nan
    zs = []
    for i in s:
        if d[i] == d[i + 1]:
            zs.append(0.5 * (y[i] + y[i + 1]))
        else:
            zs.append(y[i] - d[i] * (y[i + 1] - y[i]) / (d[i + 1] - d[i]))
    zs = np.array(zs)
    return float(zs[np.argmin(np.abs(zs))])


def equivalent_conicity(y, delta_r, amplitudes, *, options: ConicityOptions = ConicityOptions()) -> ConicityResult:
    """Equivalent conicity tan(gamma_e) of a wheelset with rolling-radius difference Delta r(y).

    Parameters
    ----------
    y : array (n,)
        Wheelset lateral displacement [m], strictly increasing (need not be uniform), y > 0
        towards the right wheel.
    delta_r : array (n,)
        r_right - r_left at y [m] (increasing with y for a restoring wheelset).
    amplitudes : float or array
        Amplitudes [m], > 0: half the distance between the cycle's turning points.
    options : ConicityOptions

    Returns
    -------
    ConicityResult
        NaN and status NOT_FOUND for amplitudes whose cycle is not within the tabulated range.

    Raises
    ------
    ParameterError
        Arrays of wrong shape, non-finite, y not increasing, an amplitude not > 0.

    Example
    -------
    >>> y = np.linspace(-0.01, 0.01, 201)
    >>> res = equivalent_conicity(y, 2 * 0.15 * y, [0.003])  # a cone of conicity 0.15
    >>> round(float(res.tan_gamma_e[0]), 6)
    0.15
    """
    y, d = _check_delta_r(y, delta_r)
    amps = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    if amps.ndim != 1 or not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise ParameterError(f"amplitudes={amplitudes!r} is not allowed; amplitudes are finite numbers > 0 [m]")
    from scipy.optimize import brentq

    p = _primitive(y, d)
    scale = float(np.max(np.abs(d))) * (y[-1] - y[0]) or 1.0
    n = options.n_quadrature
    theta = (np.arange(n) + 0.5) * (math.pi / n)
    one_minus_cos = 1.0 - np.cos(theta)
    sin_t = np.sin(theta)
    tg = np.full(amps.size, np.nan)
    turn = np.full((amps.size, 2), np.nan)
    lam = np.full(amps.size, np.nan)
    status, reasons = [], []
    for k, a in enumerate(amps):
        lo, hi = y[0], y[-1] - 2.0 * a

        def mean_dr(y1, a=a):
            return float(_p_at(y1 + 2.0 * a, y, d, p) - _p_at(y1, y, d, p))

        if hi < lo:
            status.append(Status.NOT_FOUND)
            reasons.append(f"a cycle of amplitude {a * 1e3:g} mm is wider than the Delta r range "
                           f"[{y[0] * 1e3:g}, {y[-1] * 1e3:g}] mm")
            continue
        glo, ghi = mean_dr(lo), mean_dr(hi)
        if glo > 0 or ghi < 0:
            status.append(Status.NOT_FOUND)
            reasons.append(f"no cycle of amplitude {a * 1e3:g} mm within the Delta r range "
                           f"[{y[0] * 1e3:g}, {y[-1] * 1e3:g}] mm (its turning points would lie outside)")
            continue
        y1 = lo if glo == 0 else (hi if ghi == 0 else brentq(mean_dr, lo, hi, xtol=options.xtol_m))
        yy = y1 + a * one_minus_cos
        gap = _p_at(y1, y, d, p) - _p_at(yy, y, d, p)
        # the orbit leaves y1 only if P falls below P(y1) everywhere inside; rounding of P is
        # ~1e-16 of its scale, a real second equilibrium far more
        if np.any(gap < -1e-12 * scale):
            status.append(Status.NOT_FOUND)
            reasons.append(f"the orbit from y1 = {y1 * 1e3:g} mm turns back before y2 = {(y1 + 2 * a) * 1e3:g} mm "
                           "(Delta r has another equilibrium inside)")
            continue
        with np.errstate(divide="ignore"):
            f = a * sin_t / np.sqrt(np.maximum(gap, 0.0))
        integral = float(np.sum(f)) * (math.pi / n)
        # an infinite integral (Delta r = 0 over part of the cycle) is an infinite wavelength
        tg[k] = (math.pi / integral) ** 2 if math.isfinite(integral) else 0.0
        lam[k] = 2.0 * integral
        turn[k] = (y1, y1 + 2.0 * a)
        status.append(Status.SUCCESS)
        reasons.append("")
    for arr in (tg, turn, lam, amps):
        arr.setflags(write=False)
    return ConicityResult(amplitude_m=amps, tan_gamma_e=tg, y_turn_m=turn, wavelength_factor=lam,
                          status=tuple(status), reasons=tuple(reasons), equilibrium_m=_equilibrium(y, d),
                          options=options)


__all__ = ["ConicityOptions", "ConicityResult", "equivalent_conicity"]
