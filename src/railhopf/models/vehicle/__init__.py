"""Building blocks of railway vehicle models: wheel-rail contact tables, normal contact, creep-force laws.

* :mod:`.contact_table` — RSGEO contact-geometry tables (shape-preserving cubic interpolation,
  mirrored right wheel, derailment beyond the table instead of extrapolation);
* :mod:`.normal_contact` — semi-elastic Hertz normal contact N = N0 (1 + dq/q0)^{3/2};
* :mod:`.creep` — linear Kalker, Shen-Hedrick-Elkins, Vermeulen-Johnson and Polach creep forces;
* :mod:`.description`, :mod:`.builder`, :mod:`.kernels` — a vehicle described in TOML (bodies,
  links, contacts, track) built into a model on one shared compiled vector field;
* :mod:`.profile_table` — a contact table computed from wheel and rail profiles per parameter
  set (cached); :mod:`.loads` — the equilibrium's wheel loads against the tables' (a warning);
* :mod:`.builtin` — ``cooperrider-car``, ``cooperrider-bogie``, ``survey-wheelset-blocks``
  (imported on demand by the registry).
"""

from .builder import build_vehicle, cant_deficiency, vehicle_from_text, vehicle_from_toml
from .contact_table import ContactTable, builtin_contact_table, load_contact_table
from .creep import CreepLaw
from .description import load_vehicle, parse_vehicle
from .normal_contact import evaluate_ellipse_scale, evaluate_normal_force

__all__ = ["ContactTable", "builtin_contact_table", "load_contact_table", "CreepLaw", "evaluate_normal_force",
           "evaluate_ellipse_scale", "build_vehicle", "cant_deficiency", "vehicle_from_text", "vehicle_from_toml",
           "load_vehicle", "parse_vehicle"]
