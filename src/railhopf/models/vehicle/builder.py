"""A vehicle description turned into a :class:`~railhopf.models.Model` that every engine runs.

The model's kernels are the shared vehicle kernels (:mod:`.kernels`), compiled once for all
vehicles; what makes a vehicle is its packed parameter vector, built here by ``pack``: the
description's expressions evaluated for a parameter set, and the contact tables' coefficients.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...errors import ConfigError, ParameterError
from ..interface import OTHER, POSITION, VELOCITY, Kernels, Model, Parameter, State, Surface
from . import creep as CR
from . import kernels as VK
from . import loads
from .contact_table import ContactTable, builtin_contact_table, load_contact_table
from .description import (
    DOF_MEANING,
    DOFS,
    TRACK_PARAMETERS,
    ProfileSpec,
    VehicleDescription,
    check_signs,
    load_vehicle,
    parse_vehicle_text,
    table_key,
)
from .profile_table import TableGeometry, profile_table

_LINK_CODE = {"spring": VK.LINK_SPRING, "damper": VK.LINK_DAMPER, "spring_line": VK.LINK_SPRING_LINE,
              "damper_line": VK.LINK_DAMPER_LINE, "deadband_spring": VK.LINK_DEADBAND,
              "damper_poly": VK.LINK_DAMPER_POLY}
# the creep-law codes of railhopf.models.vehicle.creep, which the kernels evaluate
_LAW_CODE = {"linear": CR.LAW_LINEAR_KALKER, "she": CR.LAW_SHE, "vermeulen-johnson": CR.LAW_VERMEULEN_JOHNSON,
             "polach": CR.LAW_POLACH}

# divergence limits and typical cycle sizes by degree of freedom: (limit, scale) of the position,
# (limit, scale) of the velocity
_LIMITS = {"y": (0.1, 5e-3, 20.0, 0.15), "z": (0.1, 1e-4, 20.0, 3e-3), "phi": (0.5, 1e-3, 200.0, 3e-2),
           "chi": (0.5, 1e-4, 200.0, 3e-3), "psi": (0.5, 5e-3, 200.0, 0.15), "beta": (1e3, 0.1, 0.0, 0.0)}
# the divergence limit of a car body's or frame's lateral and vertical displacement [m]
_BODY_LIMIT_M = 1.0
# A wheelset's bounce, roll and spin ride on the stiff, almost undamped Hertz contact (modes near
# 250-270 Hz): high harmonics of a hunting cycle excite them resonantly, in spikes every few
# milliseconds of period. Measured in the usual scales those spikes dominate the arclength and
# stall the continuation at each one; these scales keep the arclength on the lateral motion.
_WHEELSET_SCALES = {"z": (1e-2, 0.3), "phi": (0.1, 3.0), "beta": (10.0, 0.0)}


def _table_for(name: str, source: str, interpolation: str) -> ContactTable:
    from .contact_table import BUILTIN_TABLES

    if name in BUILTIN_TABLES:
        return builtin_contact_table(name, interpolation)
    path = Path(name)
    if not path.is_absolute() and source and Path(source).exists():
        path = Path(source).parent / path
    return load_contact_table(path, interpolation)


def _geometry(spec: ProfileSpec, values) -> TableGeometry:
    return TableGeometry(*(e(values) for e in spec.values))


def _flange_offset(table: ContactTable) -> float:
    """Lateral displacement [m] of the left wheel's flange contact: the largest jump of the
    contact angle between two rows at y > 0 (its midpoint)."""
    y = np.asarray(table.y)
    delta = np.asarray(table.contact_angle)
    pos = np.nonzero(y[:-1] > 0)[0]
    if pos.size == 0:
        return math.nan
    jumps = np.diff(delta)[pos]
    k = pos[int(np.argmax(jumps))]
    return 0.5 * (y[k] + y[k + 1])


class VehicleModelBuilder:
    """Holds a description and the tables it reads; builds the states, surfaces and ``pack``."""

    def __init__(self, desc: VehicleDescription):
        self.desc = desc
        self.tables = {}          # the tables at the default parameter values (layout, limits)
        self.profile_specs = {}   # key -> (ProfileSpec, interpolation) of the tables from profiles
        defaults = {s.name: s.value for s in desc.parameters}
        defaults.update({n: v for n, v, *_ in TRACK_PARAMETERS})
        for c in desc.contacts:
            if c.kind != "table" or table_key(c) in self.tables:
                continue
            if c.profiles is not None:
                self.profile_specs[table_key(c)] = (c.profiles, c.interpolation)
                self.tables[table_key(c)] = self.table_at(table_key(c), defaults, ConfigError)
                continue
            try:
                self.tables[table_key(c)] = _table_for(c.table, desc.source, c.interpolation)
            except ConfigError as exc:
                raise ConfigError(f"{c.where}.table: {exc}") from None
        self._state_layout()

    def table_at(self, key, values, error=ParameterError) -> ContactTable:
        """The table of ``key`` for the parameter values ``values`` (computed from profiles, cached)."""
        if key not in self.profile_specs:
            return self.tables[key]
        spec, interpolation = self.profile_specs[key]
        try:
            geometry = _geometry(spec, values)
            return profile_table(spec.wheel, spec.rail, spec.units, geometry, spec.y_max, spec.points,
                                 interpolation)
        except (ParameterError, ConfigError) as exc:
            shown = ", ".join(f"{k}={getattr(geometry, k):g}" for k in TableGeometry.__dataclass_fields__) \
                if "geometry" in locals() else ""
            raise error(f"{spec.where}: the contact table from {spec.wheel} on {spec.rail} ({shown}): {exc}") from None

    # --- states ----------------------------------------------------------------------------
    def _state_layout(self):
        states, slots = [], []
        for bi, b in enumerate(self.desc.bodies):
            pos = [-1] * 5
            vel = [-1] * 5
            beta = -1
            table = next((self.tables[table_key(c)] for c in self.desc.contacts
                          if c.wheelset == bi and c.kind == "table"), None)
            for d in b.dofs:
                unit, meaning = DOF_MEANING[d]
                lim, sc, vlim, vsc = _LIMITS[d]
                if b.kind == "wheelset" and table is not None and d in _WHEELSET_SCALES:
                    sc, vsc = _WHEELSET_SCALES[d]
                if d == "beta":
                    beta = len(states)
                    states.append(State(f"{b.name}.beta", unit, OTHER, f"{b.name}: {meaning}", lim, sc))
                    continue
                if d == "y" and table is not None:
                    # beyond the table is derailment: the run ends there instead of extrapolating
                    lim = float(min(-table.y_min, table.y_max))
                if b.kind != "wheelset" and d in ("y", "z"):
                    # a blow-up guard, not a clearance: on its soft secondary suspension the
                    # Cooperrider car body leans 0.24 m outwards in the 1600 m curve at 60 m/s
                    # (quasi-static, DYTSI alike), past the wheelsets' 0.1 m
                    lim = _BODY_LIMIT_M
                j = DOFS.index(d)
                pos[j] = len(states)
                desc = f"{b.name}: {meaning}"
                if d == "y" and table is not None:
                    desc += f" (beyond +-{lim * 1e3:.2f} mm, the end of the contact table: derailment)"
                states.append(State(f"{b.name}.{d}", unit, POSITION, desc, lim, sc,
                                    domain=(d == "y" and table is not None)))
                vel[j] = len(states)
                vunit = "m/s" if unit == "m" else "rad/s"
                states.append(State(f"{b.name}.{d}d", vunit, VELOCITY, f"{b.name}: rate of {meaning}", vlim, vsc))
            slots.append((pos, vel, beta))
        self.states = tuple(states)
        self.slots = slots
        self.state_names = [s.name for s in states]

    def parameters(self) -> tuple:
        ps = [Parameter(s.name, s.unit, s.rule, s.description, default=s.value) for s in self.desc.parameters]
        ps += [Parameter(n, u, r, d, default=v) for n, v, u, r, d in TRACK_PARAMETERS]
        return tuple(ps)

    # --- surfaces ----------------------------------------------------------------------------
    def _linear_map(self, body: int, point, axis: int, velocity: bool, values) -> dict:
        """Coefficients {state: c} of a body point's displacement (or velocity) along axis."""
        pos, vel, _ = self.slots[body]
        idx = vel if velocity else pos
        rx, ry, rz = (e(values) for e in point)
        # displacement along x: chi rz - psi ry; y: y + psi rx - phi rz; z: z + phi ry - chi rx
        terms = {0: ((3, rz), (4, -ry)), 1: ((0, 1.0), (4, rx), (2, -rz)), 2: ((1, 1.0), (2, ry), (3, -rx))}[axis]
        out = {}
        for j, c in terms:
            if idx[j] >= 0 and c != 0.0:
                out[idx[j]] = out.get(idx[j], 0.0) + c
        return out

    def surfaces(self):
        values = {p.name: p.value for p in self.desc.parameters}
        values.update({n: v for n, v, *_ in TRACK_PARAMETERS})
        surf, exprs = [], []
        seen = set()
        for ln in self.desc.links:
            if ln.kind not in ("deadband_spring", "damper_poly") or (ln.body_a >= 0) == (ln.body_b >= 0):
                continue
            body, point = (ln.body_b, ln.point_b) if ln.body_b >= 0 else (ln.body_a, ln.point_a)
            coef = self._linear_map(body, point, ln.axis, ln.kind == "damper_poly", values)
            if len(coef) != 1:
                continue  # the kink is not a plane x[c] = const: the integrator steps over it
            (comp, c), = coef.items()
            if ln.kind == "damper_poly":
                if (comp, 0) in seen:
                    continue
                seen.add((comp, 0))
                surf.append(Surface(f"{self.state_names[comp]}_zero", comp,
                                    f"{self.state_names[comp]} = 0 ({ln.name}: damper velocity changes sign)", False))
                exprs.append(lambda v: 0.0)
            else:
                for sign, side in ((1.0, "+"), (-1.0, "-")):
                    key = (comp, sign * (1 if c > 0 else -1))
                    if key in seen:
                        continue
                    seen.add(key)
                    gap = ln.extra[0]
                    surf.append(Surface(f"{ln.name}{side}", comp, f"{self.state_names[comp]} = {side}clearance / "
                                        f"{abs(c):g} ({ln.name}: contact begins)", True))
                    exprs.append(lambda v, gap=gap, s=sign, c=c: s * gap(v) / abs(c))
        for ci, ct in enumerate(self.desc.contacts):
            if ct.kind != "table":
                continue
            pos = self.slots[ct.wheelset][0]
            yf = _flange_offset(self.tables[table_key(ct)])
            if not math.isfinite(yf):
                continue
            name = self.desc.bodies[ct.wheelset].name
            for sign, wheel in ((1.0, "left"), (-1.0, "right")):
                surf.append(Surface(f"{name}.flange_{wheel}", pos[0],
                                    f"{name}.y = {sign * yf * 1e3:+.3f} mm ({wheel} wheel flange contact begins)",
                                    True))
                if table_key(ct) in self.profile_specs:
                    # the flange moves with the gauge: from this parameter set's table
                    exprs.append(lambda v, s=sign, k=table_key(ct): s * _flange_offset(self.table_at(k, v)))
                else:
                    exprs.append(lambda v, s=sign, yf=yf: s * yf)
        self.surface_exprs = exprs
        return tuple(surf)

    # --- packing -------------------------------------------------------------------------------
    def layout(self):
        d = self.desc
        nb, nl, nc = len(d.bodies), len(d.links), len(d.contacts)
        ns = len(self.surface_exprs)
        ob = VK.H_LEN
        ol = ob + VK.BW * nb
        oc = ol + VK.LW * nl
        os_ = oc + VK.CW * nc
        ot = os_ + VK.SW * max(ns, 1)
        toffs = {}
        for name, t in self.tables.items():
            toffs[name] = ot
            ot += t.coef.size
        return nb, nl, nc, ns, ob, ol, oc, os_, ot, toffs

    def make_pack(self):
        d = self.desc
        nb, nl, nc, ns, ob, ol, oc, os_, total, toffs = self.layout()
        # the parts of p that do not depend on the parameter values, computed once
        template = np.zeros(total)
        template[VK.H_NB], template[VK.H_NL], template[VK.H_NC], template[VK.H_NS] = nb, nl, nc, ns
        template[VK.H_OB], template[VK.H_OL], template[VK.H_OC], template[VK.H_OS] = ob, ol, oc, os_
        template[VK.H_DIM] = len(self.states)
        for name, t in self.tables.items():
            template[toffs[name]: toffs[name] + t.coef.size] = np.ascontiguousarray(t.coef).reshape(-1)
        for i, b in enumerate(d.bodies):
            o = ob + VK.BW * i
            pos, vel, beta = self.slots[i]
            template[o + VK.B_KIND] = VK.BODY_WHEELSET if b.kind == "wheelset" else VK.BODY_RIGID
            template[o + VK.B_POS: o + VK.B_POS + 5] = pos
            template[o + VK.B_VEL: o + VK.B_VEL + 5] = vel
            template[o + VK.B_BETA] = beta
        for k, ln in enumerate(d.links):
            o = ol + VK.LW * k
            template[o + VK.L_KIND] = _LINK_CODE[ln.kind]
            template[o + VK.L_AXIS] = ln.axis
            template[o + VK.L_A] = ln.body_a
            template[o + VK.L_B] = ln.body_b
        for k, ct in enumerate(d.contacts):
            o = oc + VK.CW * k
            template[o + VK.C_BODY] = ct.wheelset
            if ct.kind == "table":
                t = self.tables[table_key(ct)]
                template[o + VK.C_KIND] = VK.CONTACT_TABLE
                template[o + VK.C_LAW] = _LAW_CODE[ct.creep]
                template[o + VK.C_TOFF] = toffs[table_key(ct)]
                template[o + VK.C_NCELL] = t.coef.shape[0]
                template[o + VK.C_GRID: o + VK.C_GRID + 4] = t.grid
                template[o + VK.C_NORMAL] = VK.NORMAL_CONSTRAINED if ct.normal == "constrained" else VK.NORMAL_ELASTIC
            else:
                template[o + VK.C_KIND] = VK.CONTACT_CONICAL
        for k, s in enumerate(self._surfaces):
            template[os_ + VK.SW * k] = s.component
        template.setflags(write=False)
        states = self.states
        profile_keys = tuple(self.profile_specs)
        spin_from_table = [None] * nb
        for ct in d.contacts:
            if ct.kind == "table" and table_key(ct) in self.profile_specs and d.bodies[ct.wheelset].rolling_radius is not None:
                spin_from_table[ct.wheelset] = table_key(ct)

        def pack(params) -> np.ndarray:
            v = {name: getattr(params, name) for name in params.model.parameter_names}
            p = template.copy()
            r_centred = {}
            for key in profile_keys:
                t = self.table_at(key, v)
                # the grid is the contact's, the same for every geometry (profile_table)
                p[toffs[key]: toffs[key] + t.coef.size] = t.coef.reshape(-1)
                r_centred[key] = float(t.rolling_radius[t.n // 2])   # y = 0 is the middle node
            R = v["curve_radius"]
            p[VK.H_KAPPA] = 0.0 if R == 0 else 1.0 / R
            p[VK.H_CANT] = v["cant"]
            p[VK.H_G] = v["g"]
            for i, b in enumerate(d.bodies):
                o = ob + VK.BW * i
                ix, iy, iz = (e(v) for e in b.inertia)
                p[o + VK.B_M] = b.mass(v)
                p[o + VK.B_IX], p[o + VK.B_IY], p[o + VK.B_IZ] = ix, iy, iz
                p[o + VK.B_IP] = b.pitch_inertia(v)
                if b.kind == "wheelset":
                    p[o + VK.B_GR] = b.gyro_roll(v) if b.gyro_roll is not None else iy
                    p[o + VK.B_GY] = b.gyro_yaw(v) if b.gyro_yaw is not None else -iy
                    p[o + VK.B_GC] = b.gyro_curve(v) if b.gyro_curve is not None else 0.0
                    p[o + VK.B_R0] = b.rolling_radius(v) if b.rolling_radius is not None else 0.0
                    if spin_from_table[i] is not None:
                        # Omega0 = V / r(0) of this parameter set's table, as the built-in
                        # vehicles' r0_w is their table's r(0): a centred wheelset rolls without
                        # longitudinal creep whatever the gauge or wheel radius
                        p[o + VK.B_R0] = r_centred[spin_from_table[i]]
                c0 = [e(v) for e in b.position]
                p[o + VK.B_CX: o + VK.B_CX + 3] = c0
            for k, ln in enumerate(d.links):
                o = ol + VK.LW * k
                ra = [e(v) for e in ln.point_a]
                rb = [e(v) for e in ln.point_b]
                p[o + VK.L_RA: o + VK.L_RA + 3] = ra
                p[o + VK.L_RB: o + VK.L_RB + 3] = rb
                p[o + VK.L_VAL] = ln.value(v)
                p[o + VK.L_PRE] = ln.preload(v) if ln.preload is not None else 0.0
                for j, e in enumerate(ln.extra):
                    p[o + VK.L_X1 + j] = e(v)
                ca = [0.0, 0.0, 0.0] if ln.body_a < 0 else [e(v) for e in d.bodies[ln.body_a].position]
                cb = [0.0, 0.0, 0.0] if ln.body_b < 0 else [e(v) for e in d.bodies[ln.body_b].position]
                l0 = [cb[i] + rb[i] - ca[i] - ra[i] for i in range(3)]
                p[o + VK.L_L0: o + VK.L_L0 + 3] = l0
                p[o + VK.L_LEN0] = math.sqrt(sum(c * c for c in l0))
            for k, ct in enumerate(d.contacts):
                o = oc + VK.CW * k
                f = {n: e(v) for n, e in ct.values.items()}
                if ct.kind == "table":
                    for slot, n in ((VK.C_MU, "mu"), (VK.C_G, "G"), (VK.C_KA, "kA"), (VK.C_KS, "kS"),
                                    (VK.C_PA, "A"), (VK.C_PB, "B"), (VK.C_XT, "x_track"), (VK.C_SPIN, "spin_creep"),
                                    (VK.C_HALF, "a"), (VK.C_ROLL, "roll_lever")):
                        p[o + slot] = f[n]
                else:
                    for slot, n in ((VK.C_LAM, "conicity"), (VK.C_A, "a"), (VK.C_CR0, "r0"), (VK.C_F11, "f11"),
                                    (VK.C_F12, "f12"), (VK.C_F22, "f22"), (VK.C_F33, "f33"), (VK.C_W, "axle_load"),
                                    (VK.C_GYRO, "gyroscopic")):
                        p[o + slot] = f[n]
            for k, e in enumerate(self.surface_exprs):
                p[os_ + VK.SW * k + 1] = e(v)
            if not np.all(np.isfinite(p)):
                bad = [n for n, x in v.items() if not math.isfinite(x)]
                raise ConfigError(f"vehicle {d.name!r}: the description evaluates to non-finite numbers for this "
                                  f"parameter set{' (' + ', '.join(bad) + ')' if bad else ''}; check divisions by zero")
            return p

        pack.states = states
        return pack

    def validate(self, params) -> None:
        """A parameter set's checks beyond each parameter's rule: the bodies' masses, inertias and
        rolling radii and the contacts' geometry as the description evaluates them (the file's
        values were checked when it was read; --set or --config can still make a mass negative
        through a parameter whose rule is 'real'), then the wheel loads a contact table carries."""
        d = self.desc
        v = {name: getattr(params, name) for name in params.model.parameter_names}
        problem = check_signs(d.bodies, d.contacts, v)
        if problem:
            raise ParameterError(f"{d.source}: {problem} (with these parameter values)")
        if self.tables:
            loads.check_wheel_loads(self, params)

    def build(self, origin: str | None = None) -> Model:
        d = self.desc
        self._surfaces = self.surfaces()
        pack = self.make_pack()
        lateral = d.lateral
        body = lateral.rsplit(".", 1)[0]
        yaw = d.yaw or (f"{body}.psi" if f"{body}.psi" in self.state_names else None)
        phase = lateral + "d" if lateral + "d" in self.state_names else ""
        sym = []
        for s in self.states:
            dof = s.name.rsplit(".", 1)[1].rstrip("d") if not s.name.endswith(".beta") else "beta"
            sym.append(-1.0 if dof in ("y", "phi", "psi") else 1.0)
        presets = {}
        for pname, pv in d.presets.items():
            lines = [f'name = "{pname}"', f'description = "{pv.get("description", "")}"', "", "[params]"]
            vals = {s.name: s.value for s in d.parameters}
            vals.update({n: v for n, v, *_ in TRACK_PARAMETERS})
            vals.update(pv.get("params", {}))
            lines += [f"{k} = {float(x)!r}" for k, x in vals.items()]
            presets[pname] = "\n".join(lines) + "\n"
        return Model(
            name=d.name, description=d.description or f"vehicle from {d.source}", states=self.states,
            parameters=self.parameters(),
            kernels=Kernels(VK.vehicle_rhs, VK.vehicle_jac, VK.vehicle_dfdV, VK.vehicle_switch_values),
            pack=pack, surfaces=self._surfaces, lateral=lateral, phase=phase, yaw=yaw,
            presets=presets, default_preset=d.default_preset or (next(iter(presets)) if presets else None),
            zero_equilibrium=False, symmetry=tuple(sym), symmetry_breakers=("curve_radius", "cant"), origin=origin,
            continuation_defaults=CONTINUATION_DEFAULTS, simulation_start=SIMULATION_START,
            derived=lambda params, _d=d: _derived(_d, params),
            validate=self.validate,
        )


#: a vehicle's shooting flows: its stiff, lightly damped wheel-rail modes (~270 Hz) make every
#: tolerance decade cost ~40 % more steps; 1e-8 / 1e-10 locates cycles to ~1e-7 of their speed, and
#: the Newton tolerance sits above the flows' noise (1e-9 with rtol 1e-8 cannot be met)
#: ``railhopf continue`` on a vehicle starts from the cycle simulated at this fraction of the
#: linear critical speed: the branch from the car's Hopf point first winds for many minutes
#: around 111-113 m/s, where the front and rear bogies' hunting modes nearly coincide (at
#: 110 m/s both are unstable, real parts 0.109 and 0.002 1/s), before its cycles grow; the large
#: cycle a down-sweep follows to the
#: nonlinear critical speed exists at 0.92 Vc (100 m/s for the car, 5.33 mm)
SIMULATION_START = 0.92

CONTINUATION_DEFAULTS = {"rtol": 1e-8, "atol": 1e-10, "newton_tol": 1e-7, "ds": 0.2, "ds_max": 2.0,
                         "target_iterations": 8, "quasi_newton_restarts": 3,
                         # each location iterate costs a vehicle 2-4 variational flows (~10 s
                         # for the car): locate to the cycles' own accuracy, in a bounded count
                         # (the bogie's torus at 136.28 m/s took 22 iterations; 10 left it
                         # bracketed)
                         "locate_tol": 1e-6, "locate_max_iter": 30,
                         # the monodromy, integrated without error control of its own, limits
                         # the trivial multiplier to ~1e-4 (docs/findings/vehicle-continuation.md,
                         # "Floquet accuracy on the tabulated contact"): more Newton
                         # iterations cannot improve it, and the Floquet check would spend a
                         # variational flow on every cycle
                         "trivial_tol": math.inf}


def _derived(desc: VehicleDescription, params) -> dict:
    R = params.curve_radius
    out = {"curve_radius_m": R if R else math.inf, "cant_rad": params.cant}
    return out


def cant_deficiency(speed: float, radius: float, cant: float, g: float = 9.81) -> float:
    """Cant deficiency as the uncompensated lateral acceleration in the track plane [m/s^2]:
    V^2/R cos(cant) - g sin(cant) (0 on straight track)."""
    if not radius:
        return 0.0
    return speed * speed / radius * math.cos(cant) - g * math.sin(cant)


def build_vehicle(desc: VehicleDescription, origin: str | None = None) -> Model:
    """The model of a validated description."""
    return VehicleModelBuilder(desc).build(origin)


def vehicle_from_toml(path, origin: str | None = None) -> Model:
    """Read, validate and build a vehicle TOML file (origin: the path, for worker processes)."""
    return build_vehicle(load_vehicle(path), origin or str(Path(path).resolve()))


def vehicle_from_text(text: str, source: str = "<vehicle>", origin: str | None = None) -> Model:
    return build_vehicle(parse_vehicle_text(text, source), origin)


__all__ = ["VehicleModelBuilder", "build_vehicle", "vehicle_from_toml", "vehicle_from_text", "cant_deficiency"]
