"""Profiles to equivalent conicity in one call: the contact geometry and its EN 15302 tan(gamma_e).

``profile_conicity(wheelset, track)`` is what ``railhopf conicity`` prints: the geometry
(``geometry.contact_geometry``) on +-10 mm, tan(gamma_e) at the amplitudes (default 1 ... 7 mm)
from its Delta r (``conicity.equivalent_conicity``), and the contact-point jumps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..results import to_jsonable
from .conicity import ConicityOptions, ConicityResult
from .geometry import ContactGeometry, GeometryOptions, Track, Wheelset, contact_geometry

#: the amplitudes of ``railhopf conicity`` [m]: 1 ... 7 mm
DEFAULT_AMPLITUDES_M = tuple(k * 1e-3 for k in range(1, 8))


@dataclass(frozen=True, eq=False)
class ProfileConicity:
    """The contact geometry of a wheelset on a track and its equivalent conicity.

    Attributes
    ----------
    geometry : ContactGeometry
    conicity : ConicityResult
    """

    geometry: ContactGeometry
    conicity: ConicityResult

    def to_dict(self) -> dict:
        """``conicity`` keyed by the amplitude in mm (null where no cycle of that amplitude fits
        in the y range), the contact jumps, the two-point contacts and the set-up."""
        c = self.conicity
        keys = [f"{a * 1e3:g}" for a in c.amplitude_m]
        g = self.geometry
        two = {side: (g.y_m[np.asarray(g.side(side).two_point)] * 1e3).tolist() for side in ("right", "left")}
        return {
            "conicity": {k: (float(v) if math.isfinite(v) else None) for k, v in zip(keys, c.tan_gamma_e)},
            "conicity_status": {k: s.code for k, s in zip(keys, c.status)},
            "conicity_reasons": {k: r for k, r in zip(keys, c.reasons) if r},
            "equilibrium_mm": to_jsonable(c.equilibrium_m * 1e3),
            "contact_jumps": [j.to_dict() for j in g.jumps],
            "two_point_contact_y_mm": two,
            "y_range_mm": [float(g.y_m[0] * 1e3), float(g.y_m[-1] * 1e3)],
            "geometry_status": sorted({s.code for s in g.status}),
            "setup": g.to_dict()["setup"],
        }

    def plot(self, path=None):
        """Contact points, Delta r, contact angles and tan(gamma_e) (``plotting.plot_geometry``)."""
        from .plotting import plot_geometry

        return plot_geometry(self.geometry, path=path, conicity=self.conicity)


def profile_conicity(wheelset: Wheelset, track: Track, amplitudes=DEFAULT_AMPLITUDES_M, *, ys=None,
                     options: GeometryOptions = GeometryOptions(),
                     conicity_options: ConicityOptions = ConicityOptions()) -> ProfileConicity:
    """Contact geometry (``ys``, default 401 points on +-10 mm) and tan(gamma_e) at ``amplitudes`` [m].

    Raises
    ------
    ParameterError
        From ``contact_geometry`` / ``equivalent_conicity``: bad inputs.
    """
    geom = contact_geometry(wheelset, track, ys, options=options)
    return ProfileConicity(geometry=geom, conicity=geom.conicity(amplitudes, options=conicity_options))


__all__ = ["DEFAULT_AMPLITUDES_M", "ProfileConicity", "profile_conicity"]
