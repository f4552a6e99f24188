"""A vehicle described in TOML: bodies, suspension links, wheel-rail contacts, track.

This module only reads and validates; :mod:`.builder` turns a :class:`VehicleDescription`
into a :class:`~railhopf.models.Model`. Every error names the entry (``links[3].body_b``) and
says what is allowed. Numeric fields take a number or an expression over the vehicle's
parameters (``"a + l1"``, ``"-(h2 - s2)"``): expressions are evaluated when a parameter set is
packed, so a study over a geometric parameter needs no recompilation.

Format (docs/vehicles.md has the full reference)::

    name = "my-bogie"
    description = "one line"
    lateral = "ws1.y"              # the hunting channel (default: first wheelset's y)

    [parameters]
    k1 = { value = 1.8e6, unit = "N/m", rule = "positive", description = "primary lateral stiffness" }

    [[bodies]]
    name = "ws1"
    kind = "wheelset"              # "rigid" or "wheelset"
    dofs = ["y", "z", "phi", "beta", "psi"]
    mass = "m_w"
    inertia = ["Ix_w", "Iy_w", "Iz_w"]

    [[links]]
    kind = "spring"                # spring, damper, spring_line, damper_line, deadband_spring, damper_poly
    axis = "y"
    body_a = "frame"               # or "ground"
    point_a = ["u2", "a + l1", "-h1"]
    body_b = "ws1"
    point_b = [0, "a", 0]
    value = "k1"
    mirror = true                  # and the same element at -y (both points mirrored)

    [[contacts]]
    wheelset = "ws1"
    kind = "table"                 # "table" (RSGEO, semi-elastic Hertz) or "conical" (linear theory)
    table = "RSGEO_1o40"           # or profiles = { wheel = "S1002", rail = "60E1", inclination = "1/40" }
    interpolation = "pchip"        # of the table: "pchip" (C1, shape preserving) or "spline" (C2)
    creep = "she"                  # linear, she, vermeulen-johnson, polach

A vehicle may also start from another (``base = "cooperrider-car"`` or a TOML path) and replace
the table of every table contact by profiles (a top-level ``contact = { wheel = ..., ... }``).
``normal_contact = "constrained"`` replaces the semi-elastic normal contact of every table
contact by the rigid one: those wheelsets lose z and phi (their height and roll follow the
profiles) and each wheel's load comes from the wheelset's vertical and roll balance.
"""

from __future__ import annotations

import ast
import math
import operator
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ...errors import ConfigError, closest
from .contact_table import INTERPOLATIONS
from .profile_table import check_grid, resolve_profile

#: degrees of freedom of a body, in the names used for states (velocity: name + "d")
DOFS = ("y", "z", "phi", "chi", "psi", "beta")
DOF_MEANING = {"y": ("m", "lateral displacement"), "z": ("m", "vertical displacement"),
               "phi": ("rad", "roll angle"), "chi": ("rad", "pitch angle"), "psi": ("rad", "yaw angle"),
               "beta": ("rad/s", "spin-speed perturbation")}
BODY_KINDS = ("rigid", "wheelset")
LINK_KINDS = ("spring", "damper", "spring_line", "damper_line", "deadband_spring", "damper_poly")
AXES = ("x", "y", "z")
CONTACT_KINDS = ("table", "conical")
#: normal contact of the table contacts: 'elastic' (DYTSI's semi-elastic Hertz contact, the
#: wheelsets with z and phi) or 'constrained' (height and roll follow the profiles, each wheel's
#: load from the wheelset's vertical and roll balance; docs/vehicles.md)
NORMAL_CONTACTS = ("elastic", "constrained")
#: interpolations of a contact table
TABLE_INTERPOLATIONS = tuple(INTERPOLATIONS)
CREEP_LAWS = ("linear", "she", "vermeulen-johnson", "polach")
#: the long names of railhopf.models.vehicle.creep.CreepLaw, accepted too
CREEP_ALIASES = {"linear-kalker": "linear", "shen-hedrick-elkins": "she"}
GROUND = "ground"
#: parameters every vehicle has: the track and gravity (curve_radius 0 means straight track)
TRACK_PARAMETERS = (
    ("curve_radius", 0.0, "m", "nonnegative", "curve radius; 0 = straight track (curve centre on the -y side)"),
    ("cant", 0.0, "rad", "real", "track cant angle (outer rail raised)"),
    ("g", 9.81, "m/s^2", "positive", "gravitational acceleration"),
)


class Expr:
    """A number or an arithmetic expression over parameter names (+ - * / ** and parentheses)."""

    __slots__ = ("text", "_tree", "names")

    _OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
            ast.Pow: operator.pow}

    def __init__(self, value, where: str, known: set[str]):
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise ConfigError(f"{where} = {value!r}: expected a number or an expression over parameter names "
                              "(e.g. \"a + l1\")")
        self.text = str(value)
        if isinstance(value, (int, float)):
            if not math.isfinite(value):
                raise ConfigError(f"{where} = {value!r} is not finite")
            self._tree = ast.Constant(float(value))
            self.names = ()
            return
        try:
            tree = ast.parse(value.strip(), mode="eval").body
        except SyntaxError:
            raise ConfigError(f"{where} = {value!r} is not an expression: use numbers, parameter names, "
                              "+ - * / ** and parentheses") from None
        names = []
        for node in ast.walk(tree):
            if isinstance(node, ast.Name):
                if node.id not in known:
                    raise ConfigError(f"{where} = {value!r}: unknown parameter {node.id!r}{closest(node.id, known)}")
                names.append(node.id)
            elif isinstance(node, ast.BinOp):
                if type(node.op) not in self._OPS:
                    raise ConfigError(f"{where} = {value!r}: operator not allowed; use + - * / **")
            elif isinstance(node, ast.UnaryOp):
                if not isinstance(node.op, (ast.USub, ast.UAdd)):
                    raise ConfigError(f"{where} = {value!r}: operator not allowed; use + - * / **")
            elif isinstance(node, ast.Constant):
                if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                    raise ConfigError(f"{where} = {value!r}: only numbers and parameter names are allowed")
            elif not isinstance(node, (ast.Load, ast.operator, ast.unaryop)):
                raise ConfigError(f"{where} = {value!r}: only numbers, parameter names, + - * / ** and "
                                  "parentheses are allowed")
        self._tree = tree
        self.names = tuple(dict.fromkeys(names))

    def __call__(self, values) -> float:
        return float(self._eval(self._tree, values))

    def _eval(self, node, values):
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            return values[node.id]
        if isinstance(node, ast.UnaryOp):
            v = self._eval(node.operand, values)
            return -v if isinstance(node.op, ast.USub) else v
        a, b = self._eval(node.left, values), self._eval(node.right, values)
        return self._OPS[type(node.op)](a, b)

    def mirrored(self) -> "Expr":
        e = object.__new__(Expr)
        e.text = f"-({self.text})"
        e._tree = ast.UnaryOp(ast.USub(), self._tree)
        e.names = self.names
        return e

    def __repr__(self):
        return f"Expr({self.text!r})"


@dataclass(frozen=True)
class ParameterSpec:
    name: str
    value: float
    unit: str
    rule: str
    description: str


@dataclass(frozen=True)
class Body:
    name: str
    kind: str
    dofs: tuple
    mass: Expr
    inertia: tuple            # (Ix, Iy, Iz) [kg m^2]; Iy of a wheelset is its spin-axis inertia
    pitch_inertia: Expr       # the inertia that divides the pitch equation (Iy unless given)
    gyro_roll: Expr | None    # wheelset: coefficient of Omega psid in the roll equation (default Iy)
    gyro_yaw: Expr | None     # wheelset: coefficient of Omega phid in the yaw equation (default -Iy)
    gyro_curve: Expr | None   # wheelset: coefficient of Omega V cos(cant) / R in the roll equation (default 0)
    rolling_radius: Expr | None  # wheelset: nominal rolling radius, Omega0 = V / r0
    position: tuple           # nominal centre in the vehicle frame [m] (3 Expr)
    where: str


@dataclass(frozen=True)
class Link:
    name: str
    kind: str
    axis: int                 # 0, 1, 2 for x, y, z (-1 for line elements)
    body_a: int               # -1 ground
    point_a: tuple            # 3 Expr in body a's frame (ground: the vehicle frame)
    body_b: int
    point_b: tuple
    value: Expr               # stiffness [N/m] or damping [N s/m] (damper_poly: C1)
    preload: Expr | None      # force on body_b along +axis (line: from a to b) at the nominal position [N]
    extra: tuple              # deadband_spring: (clearance,), damper_poly: (C2, C3, C4)
    where: str


@dataclass(frozen=True)
class ProfileSpec:
    """A contact table to compute from profiles (``profile_table``): what, and for which geometry."""

    wheel: str                # built-in name or absolute path (the cache key)
    rail: str
    units: str | None         # of plain-text profile files
    values: tuple             # Expr of each name in PROFILE_VALUES, in that order
    y_max: float              # [m]
    points: int
    where: str

    @property
    def key(self) -> tuple:
        """Contacts with the same key share one table (and one block of the packed vector)."""
        return (self.wheel, self.rail, self.units, tuple(e.text for e in self.values), self.y_max, self.points)


@dataclass(frozen=True)
class Contact:
    wheelset: int
    kind: str
    where: str
    table: str | None = None
    creep: str = "she"
    values: dict = field(default_factory=dict)   # name -> Expr (see CONTACT_FIELDS)
    interpolation: str = "pchip"                 # of the table (TABLE_INTERPOLATIONS)
    profiles: ProfileSpec | None = None          # the table computed from profiles instead of read
    normal: str = "elastic"                      # of a table contact (NORMAL_CONTACTS)


#: the numbers of a profile table: key -> (parameter made from a number, unit, rule, default,
#: description); a number given for gauge, inclination, radius or flange_back becomes a parameter
#: of the vehicle (so that studies vary it), an expression is used as written
PROFILE_VALUES = {
    "gauge": ("gauge", "m", "positive", 1.435, "track gauge, measured gauge_depth below the rail top"),
    "inclination": ("rail_inclination", "-", "nonnegative", None, "rail inclination tan(angle) (1/40 = 0.025)"),
    "radius": ("wheel_radius", "m", "positive", 0.46, "nominal rolling radius of the wheels (tape circle)"),
    "flange_back": ("flange_back_spacing", "m", "positive", 1.360, "distance between the flange backs"),
    "wheel_load": (None, "N", "positive", None, "static wheel load the table's Hertz ellipses are computed for"),
    "gauge_depth": (None, "m", "nonnegative", 0.014, "depth of the gauge points below the rail top"),
}
#: every key of a profiles block
PROFILE_KEYS = ("wheel", "rail", *PROFILE_VALUES, "y_max", "points", "units")
#: default grid of a profile table: +-10 mm in 1001 points (2e-5 m steps; DYTSI's table has 1e-5)
PROFILE_Y_MAX, PROFILE_POINTS = 0.010, 1001


#: fields of a contact, by kind: name -> (default, required)
CONTACT_FIELDS = {
    "table": {"a": (None, True), "mu": ("0.15", False), "G": (None, True), "kA": ("1", False), "kS": ("1", False),
              "A": ("1", False), "B": ("0", False), "x_track": ("0", False), "spin_creep": ("1", False),
              "roll_lever": ("1", False)},
    "conical": {"conicity": (None, True), "a": (None, True), "r0": (None, True), "f11": (None, True),
                "f12": (None, True), "f22": (None, True), "f33": (None, True), "axle_load": (None, True),
                "gyroscopic": ("0", False)},
}


@dataclass(frozen=True)
class VehicleDescription:
    name: str
    description: str
    parameters: tuple
    bodies: tuple
    links: tuple
    contacts: tuple
    lateral: str
    yaw: str | None
    presets: dict
    default_preset: str | None
    source: str

    def body_index(self, name: str) -> int:
        return [b.name for b in self.bodies].index(name)


def _need(d: dict, key: str, where: str):
    if key not in d:
        raise ConfigError(f"{where}: '{key}' is missing")
    return d[key]


def _check_keys(d: dict, allowed, where: str):
    for k in d:
        if k not in allowed:
            raise ConfigError(f"{where}: unknown key {k!r}{closest(k, allowed)}; allowed: {', '.join(allowed)}")


def _point(value, where: str, known) -> tuple:
    if not isinstance(value, list) or len(value) != 3:
        raise ConfigError(f"{where} = {value!r}: expected [x, y, z] (numbers or expressions, metres)")
    return tuple(Expr(v, f"{where}[{i}]", known) for i, v in enumerate(value))


#: what each rule of a parameter allows, as the error says it
_RULE_TEXT = {"positive": "must be > 0", "nonnegative": "must be >= 0"}


def _breaks(x: float, rule: str) -> bool:
    return (rule == "positive" and not x > 0) or (rule == "nonnegative" and not x >= 0)


def _parameters(table, where: str, source: str = "<vehicle>") -> tuple:
    if not isinstance(table, dict):
        raise ConfigError(f"{where}: expected a table of name = {{ value = ..., unit = ... }}")
    specs = []
    for name, entry in table.items():
        w = f"{where}.{name}"
        if not name.isidentifier():
            raise ConfigError(f"{w}: a parameter name must be an identifier (letters, digits, _)")
        if isinstance(entry, (int, float)) and not isinstance(entry, bool):
            entry = {"value": entry}
        if not isinstance(entry, dict):
            raise ConfigError(f"{w} = {entry!r}: expected a number or {{ value = ..., unit = ..., rule = ... }}")
        _check_keys(entry, ("value", "unit", "rule", "description"), w)
        v = _need(entry, "value", w)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{w}.value = {v!r}: expected a finite number")
        rule = entry.get("rule", "real")
        if rule not in ("positive", "nonnegative", "real"):
            raise ConfigError(f"{w}.rule = {rule!r}; allowed: positive, nonnegative, real")
        unit = str(entry.get("unit", "-"))
        if _breaks(float(v), rule):
            raise ConfigError(f"{source}: {w} = {v:g} {unit}: {_RULE_TEXT[rule]} (its rule {rule!r})")
        specs.append(ParameterSpec(name, float(v), unit, rule, str(entry.get("description", ""))))
    return tuple(specs)


#: the inertia [Ix, Iy, Iz] that divides the equation of each rotational DOF (pitch has its own)
_DIVIDING_INERTIA = {"phi": 0, "beta": 1, "psi": 2}
#: contact values whose sign is physics, not convention: kind -> (field, unit, rule)
_CONTACT_SIGNS = {
    "table": (("a", "m", "positive"), ("G", "Pa", "positive"), ("mu", "-", "nonnegative")),
    "conical": (("a", "m", "positive"), ("r0", "m", "positive"), ("axle_load", "N", "nonnegative")),
}


def _signed_entries(bodies, contacts):
    """(entry, Expr, unit, rule) of every body and contact value that only makes sense with one
    sign: a mass, an inertia that divides an equation, a rolling radius, a contact's geometry."""
    for b in bodies:
        w = f"bodies.{b.name}"
        yield f"{w}.mass", b.mass, "kg", "positive"
        for k, e in enumerate(b.inertia):
            divides = any(d in b.dofs and j == k for d, j in _DIVIDING_INERTIA.items())
            yield f"{w}.inertia[{k}]", e, "kg m^2", "positive" if divides else "nonnegative"
        if "chi" in b.dofs:
            entry = f"{w}.inertia[1]" if b.pitch_inertia is b.inertia[1] else f"{w}.pitch_inertia"
            yield entry, b.pitch_inertia, "kg m^2", "positive"
        if b.rolling_radius is not None:
            yield f"{w}.rolling_radius", b.rolling_radius, "m", "positive"
    for c in contacts:
        for name, unit, rule in _CONTACT_SIGNS[c.kind]:
            yield f"{c.where}.{name}", c.values[name], unit, rule


def check_signs(bodies, contacts, values) -> str | None:
    """The first body or contact value that is out of its sign for the parameter values
    ``values`` (an expression is checked after it is evaluated, e.g. a mass ``"m_w"`` with
    ``m_w = -1``), as the message names it; None when all are allowed."""
    for entry, e, unit, rule in _signed_entries(bodies, contacts):
        try:
            x = e(values)
        except ArithmeticError as exc:
            return f"{entry} = {e.text!r} cannot be evaluated ({exc})"
        if not math.isfinite(x) or _breaks(x, rule):
            shown = f"{x:g} {unit}" if not e.names else f"{e.text!r} = {x:g} {unit}"
            return f"{entry} = {shown}: {_RULE_TEXT[rule]}"
    return None


def _builtin_vehicle_docs() -> dict:
    """The built-in vehicle descriptions by name: name -> (parsed TOML, source)."""
    from importlib import resources

    out = {}
    for f in sorted(resources.files("railhopf.models.vehicle").joinpath("vehicles").iterdir(), key=lambda f: f.name):
        if f.name.endswith(".toml"):
            d = tomllib.loads(f.read_text(encoding="utf-8"))
            out[str(d.get("name"))] = (d, f"railhopf/models/vehicle/vehicles/{f.name}")
    return out


def _constrain_wheelsets(doc: dict) -> dict:
    """``doc`` with z and phi removed from the DOFs of every wheelset on a table contact: with the
    constrained normal contact its height and roll follow the profiles."""
    on_table = {c.get("wheelset") for c in doc.get("contacts", []) or []
                if isinstance(c, dict) and c.get("kind", "table") == "table"}
    bodies = doc.get("bodies")
    if not isinstance(bodies, list):
        return doc
    out = []
    for b in bodies:
        if isinstance(b, dict) and b.get("name") in on_table and isinstance(b.get("dofs"), list):
            b = {**b, "dofs": [d for d in b["dofs"] if d not in ("z", "phi")]}
        out.append(b)
    return {**doc, "bodies": out}


def _with_base(doc: dict, source: str) -> dict:
    """``doc`` on top of the vehicle it names in ``base``: parameters and presets are merged by name
    (this file's win), every other key of this file replaces the base's (bodies, links and contacts
    as a whole)."""
    base = doc["base"]
    if not isinstance(base, str) or not base.strip():
        raise ConfigError(f"{source}: base = {base!r}: name a built-in vehicle or a vehicle TOML file")
    builtins = _builtin_vehicle_docs()
    if base in builtins:
        bdoc, bsource = builtins[base]
    else:
        path = Path(base)
        if not path.is_absolute() and Path(source).exists():
            path = Path(source).parent / path
        if not path.is_file():
            raise ConfigError(f"{source}: base = {base!r} is neither a built-in vehicle ({', '.join(builtins)})"
                              f"{closest(base, tuple(builtins))} nor a vehicle TOML file")
        bsource = str(path)
        try:
            bdoc = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ConfigError(f"{source}: base = {base!r}: cannot read {bsource}: {exc}") from None
    if "base" in bdoc:
        raise ConfigError(f"{source}: base = {base!r} has a base itself; one level of base is allowed")
    out = {k: v for k, v in bdoc.items()}
    for k, v in doc.items():
        if k == "base":
            continue
        if k in ("parameters", "presets") and isinstance(v, dict) and isinstance(out.get(k), dict):
            merged = dict(out[k])
            for name, entry in v.items():
                if k == "parameters" and name in merged and isinstance(merged[name], dict) and \
                        isinstance(entry, (int, float)) and not isinstance(entry, bool):
                    entry = {**merged[name], "value": entry}   # a number changes only the value
                merged[name] = entry
            out[k] = merged
        else:
            out[k] = v
    if out.get("name") == bdoc.get("name"):
        raise ConfigError(f"{source}: name = {out.get('name')!r} is the name of its base; give the vehicle a "
                          "name of its own")
    return out


def _profile_block(block, where: str, known: set, params: list, made: dict, source: str,
                   wheel_load_default: str, extra: tuple = ()) -> ProfileSpec:
    """Validate a profiles block; a number for gauge, inclination, radius or flange_back becomes a
    parameter of the vehicle (``PROFILE_VALUES``), recorded in ``params``/``known``/``made``."""
    if not isinstance(block, dict):
        raise ConfigError(f"{where} = {block!r}: expected a table {{ wheel = \"S1002\", rail = \"60E1\", "
                          "inclination = \"1/40\", gauge = 1.435, ... }}")
    _check_keys(block, PROFILE_KEYS + extra, where)
    units = block.get("units")
    if units not in (None, "mm", "m"):
        raise ConfigError(f"{where}.units = {units!r}; allowed: mm, m (of plain-text profile files)")
    names = {}
    for kind in ("wheel", "rail"):
        v = _need(block, kind, where)
        if not isinstance(v, str) or not v.strip():
            raise ConfigError(f"{where}.{kind} = {v!r}: a built-in {kind} profile name or a profile file path")
        names[kind] = resolve_profile(v, kind, f"{where}.{kind}", source)
    values = []
    for key, (pname, unit, rule, default, desc) in PROFILE_VALUES.items():
        w = f"{where}.{key}"
        raw = block.get(key, default)
        if raw is None and key == "wheel_load":
            raw = wheel_load_default
        if raw is None:
            raise ConfigError(f"{w} is missing: give the {desc} (e.g. inclination = \"1/40\", or 0 for a rail "
                              "profile that is already inclined)")
        e = Expr(raw, w, known)
        if not e.names and _breaks(e({}), rule):
            raise ConfigError(f"{source}: {w} = {e({}):g} {unit}: {_RULE_TEXT[rule]}")
        if pname is not None and not e.names:
            x = e({})
            if pname in made:
                if made[pname][0] != x:
                    raise ConfigError(f"{w} = {raw!r}, but {made[pname][1]} = {made[pname][0]!r}: both are the "
                                      f"parameter {pname!r}; declare parameters of your own and write {key} = "
                                      "\"their name\"")
            elif pname in known:
                raise ConfigError(f"{w} = {raw!r}: the number would become the parameter {pname!r}, which the "
                                  f"vehicle already has; write {key} = \"{pname}\" (or a number in "
                                  f"parameters.{pname})")
            else:
                params.append(ParameterSpec(pname, x, unit, rule, f"{desc} (contact profiles)"))
                known.add(pname)
                made[pname] = (x, w)
            e = Expr(pname, w, known)
        values.append(e)
    y_max = block.get("y_max", PROFILE_Y_MAX)
    points = block.get("points", PROFILE_POINTS)
    if isinstance(y_max, bool) or not isinstance(y_max, (int, float)):
        raise ConfigError(f"{where}.y_max = {y_max!r}: a number of metres (the table's half range)")
    if isinstance(points, bool) or not isinstance(points, int):
        raise ConfigError(f"{where}.points = {points!r}: an odd integer (the number of displacements)")
    check_grid(float(y_max), points, where)
    return ProfileSpec(names["wheel"], names["rail"], units, tuple(values), float(y_max), points, where)


def parse_vehicle(doc: dict, source: str = "<vehicle>") -> VehicleDescription:
    """Validate a vehicle description (the parsed TOML) and resolve names to indices."""
    if isinstance(doc, dict) and "base" in doc:
        doc = _with_base(doc, source)
    top = ("name", "description", "lateral", "yaw", "parameters", "bodies", "links", "contacts", "presets",
           "default_preset", "base", "contact", "normal_contact")
    _check_keys(doc, top, source)
    normal = doc.get("normal_contact", "elastic")
    if normal not in NORMAL_CONTACTS:
        raise ConfigError(f"{source}: normal_contact = {normal!r}{closest(str(normal), NORMAL_CONTACTS)}; allowed: "
                          f"{', '.join(NORMAL_CONTACTS)} (the table contacts' normal model)")
    if normal == "constrained":
        doc = _constrain_wheelsets(doc)
    name = str(_need(doc, "name", source))
    params = _parameters(doc.get("parameters", {}), "parameters", source)
    known = {p.name for p in params}
    for tname, default, *_ in TRACK_PARAMETERS:
        if tname in known:
            raise ConfigError(f"parameters.{tname}: reserved name (every vehicle has the track parameters "
                              f"{', '.join(t[0] for t in TRACK_PARAMETERS)})")
    known |= {t[0] for t in TRACK_PARAMETERS}

    raw_bodies = doc.get("bodies")
    if not isinstance(raw_bodies, list) or not raw_bodies:
        raise ConfigError(f"{source}: 'bodies' must be a non-empty array of tables ([[bodies]])")
    bodies = []
    for i, b in enumerate(raw_bodies):
        w = f"bodies[{i}]"
        if not isinstance(b, dict):
            raise ConfigError(f"{w}: expected a table")
        _check_keys(b, ("name", "kind", "dofs", "mass", "inertia", "pitch_inertia", "gyroscopic",
                        "rolling_radius", "position"), w)
        bname = str(_need(b, "name", w))
        w = f"bodies[{i}] ({bname})"
        if bname == GROUND or not bname.replace("_", "").isalnum():
            raise ConfigError(f"{w}: name {bname!r} is not allowed (letters, digits, _; not 'ground')")
        if bname in [x.name for x in bodies]:
            raise ConfigError(f"{w}: body name {bname!r} is used twice")
        kind = b.get("kind", "rigid")
        if kind not in BODY_KINDS:
            raise ConfigError(f"{w}.kind = {kind!r}; allowed: {', '.join(BODY_KINDS)}")
        dofs = _need(b, "dofs", w)
        if not isinstance(dofs, list) or not dofs:
            raise ConfigError(f"{w}.dofs = {dofs!r}: expected a non-empty list of {', '.join(DOFS)}")
        for d in dofs:
            if d not in DOFS:
                raise ConfigError(f"{w}.dofs: {d!r} is not a degree of freedom{closest(str(d), DOFS)}; allowed: "
                                  f"{', '.join(DOFS)}")
        if len(set(dofs)) != len(dofs):
            raise ConfigError(f"{w}.dofs = {dofs!r} repeats a degree of freedom")
        if "beta" in dofs and kind != "wheelset":
            raise ConfigError(f"{w}.dofs: 'beta' (spin-speed perturbation) is a wheelset's degree of freedom; "
                              f"this body is {kind!r}")
        inertia = b.get("inertia", [0.0, 0.0, 0.0])
        if not isinstance(inertia, list) or len(inertia) != 3:
            raise ConfigError(f"{w}.inertia = {inertia!r}: expected [Ix, Iy, Iz] in kg m^2")
        inertia = tuple(Expr(v, f"{w}.inertia[{k}]", known) for k, v in enumerate(inertia))
        gyro = b.get("gyroscopic")
        if gyro is not None and (kind != "wheelset" or not isinstance(gyro, list) or len(gyro) not in (2, 3)):
            raise ConfigError(f"{w}.gyroscopic = {gyro!r}: a wheelset's [roll, yaw] or [roll, yaw, curve] "
                              "coefficients of Omega psid, Omega phid and Omega V cos(cant)/R (default [Iy, -Iy, 0])")
        rr = b.get("rolling_radius")
        if kind == "wheelset" and rr is None and "beta" in dofs:
            raise ConfigError(f"{w}: a wheelset with the spin DOF 'beta' needs 'rolling_radius' (Omega0 = V/r0)")
        bodies.append(Body(
            bname, kind, tuple(dofs), Expr(_need(b, "mass", w), f"{w}.mass", known), inertia,
            Expr(b["pitch_inertia"], f"{w}.pitch_inertia", known) if "pitch_inertia" in b else inertia[1],
            Expr(gyro[0], f"{w}.gyroscopic[0]", known) if gyro else None,
            Expr(gyro[1], f"{w}.gyroscopic[1]", known) if gyro else None,
            Expr(gyro[2], f"{w}.gyroscopic[2]", known) if gyro and len(gyro) == 3 else None,
            Expr(rr, f"{w}.rolling_radius", known) if rr is not None else None,
            _point(b.get("position", [0, 0, 0]), f"{w}.position", known), w))
    names = [b.name for b in bodies]

    def body_ref(value, where):
        if value == GROUND:
            return -1
        if value not in names:
            raise ConfigError(f"{where} = {value!r}: unknown body{closest(str(value), names)}; bodies: "
                              f"{', '.join(names)} (or 'ground')")
        return names.index(value)

    links = []
    for i, ln in enumerate(doc.get("links", [])):
        w = f"links[{i}]"
        if not isinstance(ln, dict):
            raise ConfigError(f"{w}: expected a table")
        _check_keys(ln, ("name", "kind", "axis", "body_a", "point_a", "body_b", "point_b", "value", "preload",
                         "clearance", "C2", "C3", "C4", "mirror"), w)
        lname = str(ln.get("name", f"link {i}"))
        w = f"links[{i}] ({lname})"
        kind = _need(ln, "kind", w)
        if kind not in LINK_KINDS:
            raise ConfigError(f"{w}.kind = {kind!r}{closest(str(kind), LINK_KINDS)}; allowed: {', '.join(LINK_KINDS)}")
        if kind.endswith("_line"):
            if "axis" in ln:
                raise ConfigError(f"{w}.axis: a {kind} acts along the line between its points; remove 'axis'")
            axis = -1
        else:
            ax = _need(ln, "axis", w)
            if ax not in AXES:
                raise ConfigError(f"{w}.axis = {ax!r}; allowed: x, y, z")
            axis = AXES.index(ax)
        ba = body_ref(_need(ln, "body_a", w), f"{w}.body_a")
        bb = body_ref(_need(ln, "body_b", w), f"{w}.body_b")
        if ba == bb:
            raise ConfigError(f"{w}: body_a and body_b are the same ({ln['body_a']!r})")
        pa = _point(ln.get("point_a", [0, 0, 0]), f"{w}.point_a", known)
        pb = _point(ln.get("point_b", [0, 0, 0]), f"{w}.point_b", known)
        value = Expr(_need(ln, "value", w), f"{w}.value", known)
        preload = Expr(ln["preload"], f"{w}.preload", known) if "preload" in ln else None
        if preload is not None and kind not in ("spring", "spring_line"):
            raise ConfigError(f"{w}.preload: only springs carry a preload")
        if kind == "deadband_spring":
            extra = (Expr(_need(ln, "clearance", w), f"{w}.clearance", known),)
        elif kind == "damper_poly":
            extra = tuple(Expr(ln.get(c, 0.0), f"{w}.{c}", known) for c in ("C2", "C3", "C4"))
        else:
            for c in ("clearance", "C2", "C3", "C4"):
                if c in ln:
                    raise ConfigError(f"{w}.{c}: only for a "
                                      f"{'deadband_spring' if c == 'clearance' else 'damper_poly'}")
            extra = ()
        mirror = ln.get("mirror", False)
        if not isinstance(mirror, bool):
            raise ConfigError(f"{w}.mirror = {mirror!r}: expected true or false")
        links.append(Link(lname, kind, axis, ba, pa, bb, pb, value, preload, extra, w))
        if mirror:
            m = lambda p: (p[0], p[1].mirrored(), p[2])  # noqa: E731
            links.append(Link(lname + " (mirrored)", kind, axis, ba, m(pa), bb, m(pb), value, preload, extra, w))

    contacts = []
    raw_contacts = doc.get("contacts", [])
    extra_params: list = []
    made: dict = {}
    n_table = sum(1 for c in raw_contacts if isinstance(c, dict) and c.get("kind", "table") == "table")
    # by default the table's wheel load is the vehicle's weight shared equally by its wheels on
    # tables: right for a vehicle whose bodies all rest on them (docs/vehicles.md, load rule)
    masses = " + ".join(f"({b.mass.text})" for b in bodies)
    load_default = f"({masses}) * g / {2 * max(n_table, 1)}"
    shared = shared_table = None
    if isinstance(doc.get("contact"), dict) and "table" in doc["contact"]:
        # a table file for every table contact (e.g. a base vehicle's on another table)
        _check_keys(doc["contact"], ("table", "interpolation"), "contact")
        shared_table = str(doc["contact"]["table"])
        shared_interp = doc["contact"].get("interpolation", "pchip")
    elif "contact" in doc:
        shared = _profile_block(doc["contact"], "contact", known, extra_params, made, source, load_default,
                                ("interpolation",))
        shared_interp = doc["contact"].get("interpolation", "pchip")
        if shared_interp not in TABLE_INTERPOLATIONS:
            raise ConfigError(f"contact.interpolation = {shared_interp!r}{closest(str(shared_interp), TABLE_INTERPOLATIONS)}; "
                              f"allowed: {', '.join(TABLE_INTERPOLATIONS)}")
    for i, c in enumerate(raw_contacts):
        w = f"contacts[{i}]"
        if not isinstance(c, dict):
            raise ConfigError(f"{w}: expected a table")
        kind = c.get("kind", "table")
        if kind not in CONTACT_KINDS:
            raise ConfigError(f"{w}.kind = {kind!r}; allowed: {', '.join(CONTACT_KINDS)}")
        fields = CONTACT_FIELDS[kind]
        _check_keys(c, ("wheelset", "kind", "table", "profiles", "creep", "interpolation", *fields), w)
        wi = body_ref(_need(c, "wheelset", w), f"{w}.wheelset")
        if wi < 0 or bodies[wi].kind != "wheelset":
            raise ConfigError(f"{w}.wheelset = {c['wheelset']!r} is not a body of kind 'wheelset'")
        if any(x.wheelset == wi for x in contacts):
            raise ConfigError(f"{w}.wheelset = {c['wheelset']!r} already has a contact")
        vals = {}
        for f_name, (default, required) in fields.items():
            if f_name not in c and required:
                raise ConfigError(f"{w}: '{f_name}' is missing (a {kind} contact needs {', '.join(k for k, v in fields.items() if v[1])})")
            vals[f_name] = Expr(c.get(f_name, default), f"{w}.{f_name}", known)
        table = None
        profiles = None
        interpolation = c.get("interpolation", "pchip")
        creep = c.get("creep", "she" if kind == "table" else "linear")
        creep = CREEP_ALIASES.get(creep, creep)
        if kind == "table":
            if "profiles" in c:
                if "table" in c:
                    raise ConfigError(f"{w}: give either 'table' (a file) or 'profiles' (computed), not both")
                profiles = _profile_block(c["profiles"], f"{w}.profiles", known, extra_params, made, source,
                                          load_default)
            elif shared is not None:
                # the vehicle-wide profiles replace the table this contact names (e.g. its base's)
                profiles, interpolation = shared, shared_interp
            elif shared_table is not None:
                table, interpolation = shared_table, shared_interp
            else:
                table = str(c.get("table", "RSGEO_1o40"))
            if interpolation not in TABLE_INTERPOLATIONS:
                raise ConfigError(f"{w}.interpolation = {interpolation!r}{closest(str(interpolation), TABLE_INTERPOLATIONS)}; "
                                  f"allowed: {', '.join(TABLE_INTERPOLATIONS)}")
            if creep not in CREEP_LAWS:
                raise ConfigError(f"{w}.creep = {creep!r}{closest(str(creep), CREEP_LAWS)}; allowed: {', '.join(CREEP_LAWS)} "
                                  f"(or {', '.join(CREEP_ALIASES)})")
            need = {"y", "z", "phi", "psi", "beta"} if normal == "elastic" else {"y", "psi", "beta"}
            if not need <= set(bodies[wi].dofs):
                raise ConfigError(f"{w}: a table contact needs the wheelset DOFs {', '.join(sorted(need))}; "
                                  f"{bodies[wi].name} has {', '.join(bodies[wi].dofs)}"
                                  + (" (or normal_contact = 'constrained': height and roll follow the profiles)"
                                     if normal == "elastic" else ""))
        else:
            if "profiles" in c:
                raise ConfigError(f"{w}.profiles: only a table contact is computed from profiles (this one is conical)")
            if "interpolation" in c:
                raise ConfigError(f"{w}.interpolation: only a table contact has an interpolation (this one is conical)")
            if creep != "linear":
                raise ConfigError(f"{w}.creep = {creep!r}: the conical contact is the linear theory (creep = 'linear')")
            if not {"y", "psi"} <= set(bodies[wi].dofs) or set(bodies[wi].dofs) - {"y", "psi"}:
                raise ConfigError(f"{w}: a conical contact acts on a wheelset with the DOFs y and psi only; "
                                  f"{bodies[wi].name} has {', '.join(bodies[wi].dofs)}")
        contacts.append(Contact(wi, kind, w, table, creep, vals, interpolation, profiles,
                                normal if kind == "table" else "elastic"))
    if normal == "constrained" and not any(ct.kind == "table" for ct in contacts):
        raise ConfigError(f"{source}: normal_contact = 'constrained' acts on table contacts, and this vehicle has "
                          "none (a conical contact has no normal model to choose): remove the line")
    params = params + tuple(extra_params)

    state_names = [f"{b.name}.{d}{s}" for b in bodies for d in b.dofs for s in (("",) if d == "beta" else ("", "d"))]
    wheelsets = [b for b in bodies if b.kind == "wheelset" and "y" in b.dofs]
    lateral = doc.get("lateral", f"{wheelsets[0].name}.y" if wheelsets else state_names[0])
    if lateral not in state_names:
        raise ConfigError(f"lateral = {lateral!r} is not a state{closest(str(lateral), state_names)}")
    yaw = doc.get("yaw")
    if yaw is not None and yaw not in state_names:
        raise ConfigError(f"yaw = {yaw!r} is not a state{closest(str(yaw), state_names)}")
    rules = {p.name: (p.unit, p.rule) for p in params} | {t[0]: (t[2], t[3]) for t in TRACK_PARAMETERS}
    presets = doc.get("presets", {})
    if not isinstance(presets, dict):
        raise ConfigError("presets: expected a table of preset name = { description = ..., params = {...} }")
    for pn, pv in presets.items():
        if not isinstance(pv, dict):
            raise ConfigError(f"presets.{pn}: expected a table with 'description' and 'params'")
        _check_keys(pv, ("description", "params"), f"presets.{pn}")
        for k, x in pv.get("params", {}).items():
            if k not in known:
                raise ConfigError(f"presets.{pn}.params.{k}: unknown parameter{closest(k, known)}")
            spec = rules[k]
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise ConfigError(f"{source}: presets.{pn}.params.{k} = {x!r}: expected a finite number in {spec[0]}")
            if _breaks(float(x), spec[1]):
                raise ConfigError(f"{source}: presets.{pn}.params.{k} = {x:g} {spec[0]}: {_RULE_TEXT[spec[1]]} "
                                  f"(the rule {spec[1]!r} of parameters.{k})")
    # the bodies and contacts with the file's values and with each preset's: a parameter that
    # may be negative (rule 'real') can still make a mass negative
    values = {p.name: p.value for p in params} | {t[0]: t[1] for t in TRACK_PARAMETERS}
    for label, changes in [("", {}), *((f"presets.{pn}: ", pv.get("params", {})) for pn, pv in presets.items())]:
        problem = check_signs(bodies, contacts, {**values, **{k: float(x) for k, x in changes.items()}})
        if problem:
            raise ConfigError(f"{source}: {label}{problem}")
    default_preset = doc.get("default_preset")
    if default_preset is not None and default_preset not in presets:
        raise ConfigError(f"default_preset = {default_preset!r} is not among presets: {', '.join(presets) or 'none'}")
    return VehicleDescription(name, str(doc.get("description", "")), params, tuple(bodies), tuple(links),
                              tuple(contacts), lateral, yaw, presets, default_preset, source)


def load_vehicle(path) -> VehicleDescription:
    """Read and validate a vehicle TOML file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read vehicle file {str(path)!r}: {exc.strerror}") from None
    return parse_vehicle_text(text, str(path))


def parse_vehicle_text(text: str, source: str = "<vehicle>") -> VehicleDescription:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML: {exc}") from None
    return parse_vehicle(doc, source)


def table_key(contact) -> tuple:
    """A table contact's table: the same file with another interpolation is another table; a
    table from profiles is keyed by its profiles and geometry expressions."""
    if contact.profiles is not None:
        return ("profiles", contact.profiles.key, contact.interpolation)
    return contact.table, contact.interpolation


__all__ = ["Expr", "ParameterSpec", "Body", "Link", "Contact", "ProfileSpec", "PROFILE_VALUES", "VehicleDescription", "parse_vehicle",
           "parse_vehicle_text", "load_vehicle", "DOFS", "LINK_KINDS", "CONTACT_KINDS", "CREEP_LAWS",
           "TRACK_PARAMETERS", "check_signs", "table_key"]
