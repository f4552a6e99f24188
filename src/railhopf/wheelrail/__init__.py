"""Real wheel and rail profiles: profiles, equivalent conicity (EN 15302), contact geometry.

Modules, each one concept: ``profiles`` (the Profile type, readers, S1002 / 60E1), ``conicity``
(tan(gamma_e) from Delta r), ``geometry`` (rigid contact of a wheelset on a track, compiled in
``_kernels``), ``hertz``, ``kalker``, ``tables`` (RSGEO / CSV / JSON writers), ``analysis``
(profiles to conicity in one call), ``plotting``. See docs/profiles.md.
"""

from .analysis import ProfileConicity, profile_conicity
from .conicity import ConicityOptions, ConicityResult, equivalent_conicity
from .geometry import ContactGeometry, ContactJump, GeometryOptions, Track, Wheelset, contact_geometry
from .profiles import Profile, rail_60e1, read_profile, s1002
from .tables import write_csv, write_json, write_rsgeo

__all__ = [
    "Profile", "read_profile", "s1002", "rail_60e1",
    "ConicityOptions", "ConicityResult", "equivalent_conicity",
    "Wheelset", "Track", "GeometryOptions", "ContactGeometry", "ContactJump", "contact_geometry",
    "ProfileConicity", "profile_conicity",
    "write_rsgeo", "write_csv", "write_json",
]
