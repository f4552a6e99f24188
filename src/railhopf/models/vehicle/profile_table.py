"""A vehicle's contact table computed from wheel and rail profiles, once per set of geometry inputs.

A table contact may name profiles instead of a table file (docs/vehicles.md, ``profiles``):
``railhopf.wheelrail.contact_geometry`` computes the rigid contact geometry, Hertz's ellipse and
Kalker's coefficients on a fixed grid of lateral displacements, and ``rsgeo_columns`` turns it
into the RSGEO columns the vehicle kernels interpolate -- the same numbers ``railhopf
contact-table`` writes. The grid is fixed for a contact (``y_max``, ``points``), so a table for
another gauge, inclination, wheel radius, flange-back spacing or wheel load has the same size and
is written into the same place of the packed parameter vector: a study over any of them repacks,
it never recompiles.

Tables are cached by their inputs (profile sources and the geometry numbers, exactly): a study
computes each distinct geometry once per process (a 1001-point S1002/60E1 table takes ~0.3 s).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import ConfigError, ParameterError
from .contact_table import COLUMNS, ContactTable

#: a cached table per distinct geometry; a study over one geometric parameter with more samples
#: than this recomputes the oldest ones (each ~0.3 s) but never holds more than ~50 MB
_CACHE_SIZE = 128
#: columns that the normal-contact and creep kernels divide by (as ``load_contact_table`` checks)
_POSITIVE = ("N0", "a", "b", "rolling_radius", "q0")


@dataclass(frozen=True)
class TableGeometry:
    """The numbers a profile table is computed for (SI units; see ``profile_table``)."""

    gauge: float
    inclination: float
    radius: float
    flange_back: float
    wheel_load: float
    gauge_depth: float


@functools.lru_cache(maxsize=32)
def _profile(name: str, kind: str, units: str | None):
    from ...wheelrail.profiles import profile_by_name

    return profile_by_name(name, kind, units=units)


@functools.lru_cache(maxsize=_CACHE_SIZE)
def profile_table(wheel: str, rail: str, units: str | None, geometry: TableGeometry, y_max: float, points: int,
                  interpolation: str) -> ContactTable:
    """The RSGEO contact table of ``wheel`` on ``rail`` for ``geometry`` (cached by its arguments).

    Parameters
    ----------
    wheel, rail : str
        A built-in profile name (``S1002``; ``60E1`` upright, the track inclines it) or a profile
        file path (SIMPACK, MiniProf or plain text; see ``railhopf.wheelrail.read_profile``).
    units : {"mm", "m"} or None
        Units of plain-text profile files.
    geometry : TableGeometry
        Gauge [m], rail inclination tan(angle) [-], nominal rolling radius [m], flange-back
        spacing [m], static wheel load [N] (Hertz's ellipse, N0), gauge-point depth [m].
    y_max : float
        Half range of the lateral displacements [m]; the table covers [-y_max, y_max].
    points : int
        Number of equally spaced displacements (odd: y = 0 is a node).
    interpolation : {"pchip", "spline"}

    Returns
    -------
    ContactTable
        The left wheel's table, as ``load_contact_table`` reads the file ``railhopf
        contact-table`` writes.

    Raises
    ------
    ParameterError
        A geometry value out of its range, or a displacement without a complete contact (the
        message names it: narrow ``y_max``, or change ``points`` if it sits on a contact jump).
    ConfigError
        A profile that is neither built in nor a readable file.
    """
    from ...wheelrail.geometry import GeometryOptions, Track, Wheelset, contact_geometry
    from ...wheelrail.tables import rsgeo_columns

    g = geometry
    ws = Wheelset(_profile(wheel, "wheel", units), rolling_radius=g.radius, flange_back_spacing=g.flange_back)
    tr = Track(_profile(rail, "rail", units), gauge=g.gauge, gauge_depth=g.gauge_depth, inclination=g.inclination)
    geom = contact_geometry(ws, tr, np.linspace(-y_max, y_max, points),
                            options=GeometryOptions(wheel_load_n=g.wheel_load))
    yt, cols = rsgeo_columns(geom)
    for name in _POSITIVE:
        k = COLUMNS.index(name)
        bad = np.flatnonzero(cols[:, k] <= 0.0)
        if bad.size:
            raise ParameterError(f"{name} = {cols[bad[0], k]:.6g} at y = {yt[bad[0]] * 1e3:.4g} mm; it must be > 0")
    # rsgeo_columns reverses the grid (the table's y is ours mirrored): put it back on the ideal
    # points so that every geometry of a contact has exactly the same grid
    yt = np.linspace(-y_max, y_max, points)
    source = (f"{wheel} on {rail}, gauge {g.gauge:g} m, inclination {g.inclination:g}, radius {g.radius:g} m, "
              f"flange backs {g.flange_back:g} m, wheel load {g.wheel_load:g} N")
    return ContactTable.from_columns(yt, cols, source=source, interpolation=interpolation)


def resolve_profile(name: str, kind: str, where: str, source: str) -> str:
    """A profile reference as the cache key: built-in names as given, files as absolute paths
    (a relative path is relative to the vehicle file)."""
    from ...wheelrail.profiles import BUILTIN_PROFILES

    if BUILTIN_PROFILES.get(name) == kind:
        return name
    p = Path(name)
    if not p.is_absolute() and source and Path(source).exists():
        p = Path(source).parent / p
    if not p.is_file():
        names = ", ".join(k for k, v in BUILTIN_PROFILES.items() if v == kind)
        raise ConfigError(f"{where} = {name!r}: neither a built-in {kind} profile ({names}) nor an existing file"
                          f"{' (relative paths are relative to ' + source + ')' if source else ''}")
    return str(p.resolve())


def check_grid(y_max: float, points: int, where: str) -> None:
    if not (math.isfinite(y_max) and 1e-3 <= y_max <= 0.05):
        raise ConfigError(f"{where}.y_max = {y_max!r}: the table's half range is 0.001 ... 0.05 m")
    if not (11 <= points <= 20001 and points % 2 == 1):
        raise ConfigError(f"{where}.points = {points!r}: an odd number of displacements (y = 0 a node), "
                          "11 ... 20001")


__all__ = ["TableGeometry", "profile_table", "resolve_profile", "check_grid"]
