"""The wheel loads a vehicle's equilibrium puts on its contact tables, against the loads the tables assume.

A contact table is computed for one static wheel load N0 (Hertz's ellipse a, b, penetration q0,
and through a, b Kalker's creep coefficients). The vehicle presses its wheels with whatever its
suspension carries: if the weight of the bodies does not reach the wheels -- a bogie written
without the vertical preloads of its springs, a table computed for another axle load -- the
equilibrium sits at another penetration and every creep force is that of another vehicle,
silently. ``check_wheel_loads`` (the model's ``validate`` hook, so it runs for every parameter
set) finds the straight-track equilibrium and warns when a wheelset's normal load differs from its
table's by more than ``LOAD_RTOL``. A constrained (rigid) normal contact has no penetration to
solve for: its loads are the wheelset's vertical and roll balance as the vector field computes it.

Threshold. The built-in vehicles match their table to 0.1 %. The creep coefficients scale with
the contact area, a b ~ N^{2/3}, the gravitational stiffness with N: a 5 % load error moves the
creep forces by 3.3 %, the size of the contact model's own error (Kalker's coefficients are
interpolated to 0.9 % in c11, c22 and 3.3 % in c23, docs/profiles.md) and of a few per cent of
payload; beyond it, the load is what is wrong.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import kernels as VK
from .description import table_key

#: relative difference of a wheelset's equilibrium normal load from its table's static load that
#: is warned about (module docstring)
LOAD_RTOL = 0.05
#: speed of the check [m/s]: the vertical equilibrium on straight track does not depend on it
#: (the creep forces vanish there); any V > 0 the kernels accept
_CHECK_SPEED = 20.0
_CACHE_SIZE = 256


class WheelLoadWarning(UserWarning):
    """A vehicle's equilibrium does not carry the wheel loads its contact tables were computed for."""


def _wheel(table, y, z, phi, side):
    """Normal force N and table load N0 of one wheel (the kernels' formula, ``_table_contact``),
    and the static and actual penetrations."""
    sg = 1.0 if side == "left" else -1.0
    ys, phis = sg * y, sg * phi
    t = {k: v for k, (v, _) in table.evaluate(ys).items()}
    N0, delta, aw, r, q0 = t["N0"], t["contact_angle"], t["contact_y_wheel"], t["rolling_radius"], t["q0"]
    at = (r - math.tan(phis) * aw) * math.sin(phis) + aw / math.cos(phis) + ys
    if side == "left":
        dq = -(at - y - aw - phi * r) * math.sin(delta + phi) + (-z - phi * aw) * math.cos(delta + phi)
    else:
        dq = (-at - y + aw - phi * r) * math.sin(delta - phi) + (-z + phi * aw) * math.cos(delta - phi)
    s = 1.0 + dq / q0
    N = N0 * s * math.sqrt(s) if s > 0.0 else 0.0
    return N, N0, q0, q0 + dq


def wheel_loads(builder, params) -> list[dict] | None:
    """Per table contact, the straight-track equilibrium's normal loads against the table's.

    Returns a list of ``{"wheelset", "normal_load_n", "table_load_n", "ratio", "penetration_m",
    "table_penetration_m", "table"}`` (left and right wheel summed; penetrations averaged), or None
    when no equilibrium is found (the analyses report that themselves).
    """
    model = params.model
    p = np.array(model.pack(params))
    p[VK.H_KAPPA] = 0.0   # the loads the tables assume are the straight track's
    p[VK.H_CANT] = 0.0
    try:
        ok, x = model.equilibrium_packed(_CHECK_SPEED, p)
    except Exception:  # noqa: BLE001 - a failed equilibrium is reported by the analysis that needs it
        return None
    if not ok:
        return None
    v = {name: getattr(params, name) for name in model.parameter_names}
    FM = np.zeros((int(p[VK.H_NB]), VK.NFM))
    if any(ct.kind == "table" and ct.normal == "constrained" for ct in builder.desc.contacts):
        # a constrained contact's loads are the wheelset's balance, which only the field computes
        VK.vehicle_field(np.asarray(x, dtype=float), _CHECK_SPEED, p, np.empty(len(x)), FM)
    out = []
    for ct in builder.desc.contacts:
        if ct.kind != "table":
            continue
        table = builder.table_at(table_key(ct), v)
        pos = builder.slots[ct.wheelset][0]
        y, z, phi = (float(x[pos[j]]) if pos[j] >= 0 else 0.0 for j in range(3))
        try:
            left = _wheel(table, y, z, phi, "left")
            right = _wheel(table, y, z, phi, "right")
        except ValueError:   # the equilibrium is off the table: derailed, reported elsewhere
            return None
        n, n0 = left[0] + right[0], left[1] + right[1]
        q0, q = 0.5 * (left[2] + right[2]), 0.5 * (left[3] + right[3])
        if ct.normal == "constrained":
            # rigid: the load is the wheelset's balance, the penetration the table's whatever the load
            n, q = float(FM[ct.wheelset, VK.FM_LOAD] + FM[ct.wheelset, VK.FM_LOAD + 1]), q0
        out.append({"wheelset": builder.desc.bodies[ct.wheelset].name, "normal_load_n": n, "table_load_n": n0,
                    "ratio": n / n0, "penetration_m": q, "table_penetration_m": q0, "table": table.source})
    return out


def check_wheel_loads(builder, params) -> None:
    """Warn (``WheelLoadWarning``) when a wheelset's equilibrium normal load differs from its
    table's static load by more than ``LOAD_RTOL`` (module docstring); once per parameter set."""
    cache = builder.__dict__.setdefault("_load_checks", {})
    key = tuple(getattr(params, n) for n in params.model.parameter_names)
    if key in cache:
        return
    if len(cache) >= _CACHE_SIZE:
        cache.clear()
    rows = wheel_loads(builder, params)
    cache[key] = rows
    for r in rows or ():
        if abs(r["ratio"] - 1.0) > LOAD_RTOL:
            warnings.warn(
                f"vehicle {builder.desc.name!r}: at the equilibrium on straight track the wheels of {r['wheelset']} "
                f"carry {r['normal_load_n'] / 1e3:.4g} kN, {r['ratio'] * 100:.1f} % of the {r['table_load_n'] / 1e3:.4g} kN "
                f"the contact table assumes ({r['table']}; penetration {r['penetration_m'] * 1e6:.1f} um of its "
                f"{r['table_penetration_m'] * 1e6:.1f} um); allowed: within {LOAD_RTOL:.0%}. The creep forces are "
                "those of another load: carry the bodies' weight down to the wheels with the vertical springs' "
                "preloads, or compute the table for this load (profiles: wheel_load) -- docs/vehicles.md, "
                "'Wheel loads'", WheelLoadWarning, stacklevel=2)
            break


__all__ = ["LOAD_RTOL", "WheelLoadWarning", "wheel_loads", "check_wheel_loads"]
