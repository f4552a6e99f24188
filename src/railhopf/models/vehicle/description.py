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
    table = "RSGEO_1o40"
    interpolation = "pchip"        # of the table: "pchip" (C1, shape preserving) or "spline" (C2)
    creep = "she"                  # linear, she, vermeulen-johnson, polach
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

#: degrees of freedom of a body, in the names used for states (velocity: name + "d")
DOFS = ("y", "z", "phi", "chi", "psi", "beta")
DOF_MEANING = {"y": ("m", "lateral displacement"), "z": ("m", "vertical displacement"),
               "phi": ("rad", "roll angle"), "chi": ("rad", "pitch angle"), "psi": ("rad", "yaw angle"),
               "beta": ("rad/s", "spin-speed perturbation")}
BODY_KINDS = ("rigid", "wheelset")
LINK_KINDS = ("spring", "damper", "spring_line", "damper_line", "deadband_spring", "damper_poly")
AXES = ("x", "y", "z")
CONTACT_KINDS = ("table", "conical")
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
class Contact:
    wheelset: int
    kind: str
    where: str
    table: str | None = None
    creep: str = "she"
    values: dict = field(default_factory=dict)   # name -> Expr (see CONTACT_FIELDS)
    interpolation: str = "pchip"                 # of the table (TABLE_INTERPOLATIONS)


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


def _parameters(table, where: str) -> tuple:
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
        specs.append(ParameterSpec(name, float(v), str(entry.get("unit", "-")), rule, str(entry.get("description", ""))))
    return tuple(specs)


def parse_vehicle(doc: dict, source: str = "<vehicle>") -> VehicleDescription:
    """Validate a vehicle description (the parsed TOML) and resolve names to indices."""
    top = ("name", "description", "lateral", "yaw", "parameters", "bodies", "links", "contacts", "presets",
           "default_preset")
    _check_keys(doc, top, source)
    name = str(_need(doc, "name", source))
    params = _parameters(doc.get("parameters", {}), "parameters")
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
    for i, c in enumerate(doc.get("contacts", [])):
        w = f"contacts[{i}]"
        if not isinstance(c, dict):
            raise ConfigError(f"{w}: expected a table")
        kind = c.get("kind", "table")
        if kind not in CONTACT_KINDS:
            raise ConfigError(f"{w}.kind = {kind!r}; allowed: {', '.join(CONTACT_KINDS)}")
        fields = CONTACT_FIELDS[kind]
        _check_keys(c, ("wheelset", "kind", "table", "creep", "interpolation", *fields), w)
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
        interpolation = c.get("interpolation", "pchip")
        creep = c.get("creep", "she" if kind == "table" else "linear")
        creep = CREEP_ALIASES.get(creep, creep)
        if kind == "table":
            table = str(c.get("table", "RSGEO_1o40"))
            if interpolation not in TABLE_INTERPOLATIONS:
                raise ConfigError(f"{w}.interpolation = {interpolation!r}{closest(str(interpolation), TABLE_INTERPOLATIONS)}; "
                                  f"allowed: {', '.join(TABLE_INTERPOLATIONS)}")
            if creep not in CREEP_LAWS:
                raise ConfigError(f"{w}.creep = {creep!r}{closest(str(creep), CREEP_LAWS)}; allowed: {', '.join(CREEP_LAWS)} "
                                  f"(or {', '.join(CREEP_ALIASES)})")
            need = {"y", "z", "phi", "psi", "beta"}
            if not need <= set(bodies[wi].dofs):
                raise ConfigError(f"{w}: a table contact needs the wheelset DOFs y, z, phi, psi, beta; "
                                  f"{bodies[wi].name} has {', '.join(bodies[wi].dofs)}")
        else:
            if "interpolation" in c:
                raise ConfigError(f"{w}.interpolation: only a table contact has an interpolation (this one is conical)")
            if creep != "linear":
                raise ConfigError(f"{w}.creep = {creep!r}: the conical contact is the linear theory (creep = 'linear')")
            if not {"y", "psi"} <= set(bodies[wi].dofs) or set(bodies[wi].dofs) - {"y", "psi"}:
                raise ConfigError(f"{w}: a conical contact acts on a wheelset with the DOFs y and psi only; "
                                  f"{bodies[wi].name} has {', '.join(bodies[wi].dofs)}")
        contacts.append(Contact(wi, kind, w, table, creep, vals, interpolation))

    state_names = [f"{b.name}.{d}{s}" for b in bodies for d in b.dofs for s in (("",) if d == "beta" else ("", "d"))]
    wheelsets = [b for b in bodies if b.kind == "wheelset" and "y" in b.dofs]
    lateral = doc.get("lateral", f"{wheelsets[0].name}.y" if wheelsets else state_names[0])
    if lateral not in state_names:
        raise ConfigError(f"lateral = {lateral!r} is not a state{closest(str(lateral), state_names)}")
    yaw = doc.get("yaw")
    if yaw is not None and yaw not in state_names:
        raise ConfigError(f"yaw = {yaw!r} is not a state{closest(str(yaw), state_names)}")
    presets = doc.get("presets", {})
    if not isinstance(presets, dict):
        raise ConfigError("presets: expected a table of preset name = { description = ..., params = {...} }")
    for pn, pv in presets.items():
        if not isinstance(pv, dict):
            raise ConfigError(f"presets.{pn}: expected a table with 'description' and 'params'")
        _check_keys(pv, ("description", "params"), f"presets.{pn}")
        for k in pv.get("params", {}):
            if k not in known:
                raise ConfigError(f"presets.{pn}.params.{k}: unknown parameter{closest(k, known)}")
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


__all__ = ["Expr", "ParameterSpec", "Body", "Link", "Contact", "VehicleDescription", "parse_vehicle",
           "parse_vehicle_text", "load_vehicle", "DOFS", "LINK_KINDS", "CONTACT_KINDS", "CREEP_LAWS",
           "TRACK_PARAMETERS"]
