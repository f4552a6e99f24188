"""Writers of a contact geometry: the RSGEO table the vehicles read, CSV and JSON.

RSGEO (``railhopf.models.vehicle.contact_table``): line 1 ``#``, line 2 thirteen quoted column
names, then rows of 13 numbers in SI units -- y, N0, contact angle, a, b, contact position on
the wheel from the wheelset centre, rolling radius, c11, c22, c23, vertical position of the
contact point, static penetration, contact position on the rail. The table is the **left**
wheel's, with y > 0 towards the left wheel (the vehicles use it at -y for the right wheel). Our
y > 0 is towards the right, so row y_t holds our left wheel at y = -y_t. For a symmetric wheelset
this is the same as our right wheel at y_t. One contact per wheel: the primary one (the table
jumps where the contact point jumps, as DYTSI's does).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..results import to_jsonable
from .geometry import ContactGeometry

RSGEO_HEADER = ('"y" "N0" "contact_angle" "a" "b" "contact_y_wheel" "rolling_radius" "c11" "c22" "c23" '
                '"contact_z" "q0" "contact_y_rail"')


def rsgeo_columns(geom: ContactGeometry) -> tuple[np.ndarray, np.ndarray]:
    """(y_t, columns (n, 12)) of the RSGEO table of ``geom`` (left wheel, y_t = -y).

    Raises
    ------
    ParameterError
        A y without contact (derailed, not converged, no Hertz ellipse): the table must be
        complete; narrow the y range.
    """
    w = geom.left
    cols = np.column_stack([w.normal_force_n, w.contact_angle_rad, w.semi_axis_a_m, w.semi_axis_b_m,
                            w.contact_offset_m, w.rolling_radius_m, w.c11, w.c22, w.c23, w.contact_z_track_m,
                            w.penetration_m, w.contact_y_rail_m])[::-1]
    yt = -geom.y_m[::-1]
    bad = np.flatnonzero(~np.all(np.isfinite(cols), axis=1))
    if bad.size:
        i = int(bad[0])
        raise ParameterError(f"no complete contact at y = {-yt[i] * 1e3:.4g} mm (left wheel: {geom.reasons[::-1][i] or 'no Hertz ellipse: conformal contact'}); "
                             "an RSGEO table needs every row: narrow the y range")
    if yt.size < 3:
        raise ParameterError(f"{yt.size} displacements; an RSGEO table needs at least 3")
    steps = np.diff(yt)
    if np.any(np.abs(steps - steps.mean()) > 1e-9 * abs(steps.mean())):
        raise ParameterError("the y grid is not uniform; an RSGEO table needs equally spaced y (use "
                             "numpy.linspace)")
    return yt, cols


def write_rsgeo(geom: ContactGeometry, path) -> Path:
    """Write ``geom`` as an RSGEO table (module docstring) that ``load_contact_table`` reads."""
    return write_rsgeo_columns(*rsgeo_columns(geom), path)


def write_rsgeo_columns(y, columns, path) -> Path:
    """Write an RSGEO table from its y grid [m] and (n, 12) columns (``rsgeo_columns``' order), 11
    significant digits: a table computed otherwise (in closed form, or read and edited) in the
    format the vehicles read."""
    y = np.asarray(y, dtype=float)
    columns = np.asarray(columns, dtype=float)
    if y.ndim != 1 or columns.shape != (y.size, 12):
        raise ParameterError(f"y of shape {y.shape} and columns of shape {columns.shape}: need (n,) and (n, 12)")
    p = Path(path)
    with p.open("w") as f:
        f.write("#\n" + RSGEO_HEADER + "\n")
        for yi, row in zip(y, columns):
            f.write(" ".join(f"{v:.10e}" for v in (yi, *row)) + "\n")
        f.write("\n")
    return p


#: CSV columns: (header with unit suffix, accessor)
def _csv_columns(geom: ContactGeometry):
    cols = [("y_m", geom.y_m), ("roll_rad", geom.roll_rad), ("lift_m", geom.lift_m), ("delta_r_m", geom.delta_r_m),
            ("delta_tan_gamma", geom.delta_tan_gamma)]
    for side in ("right", "left"):
        w = geom.side(side)
        for name in ("contact_y_wheel_m", "contact_y_rail_m", "contact_y_track_m", "contact_z_track_m",
                     "rolling_radius_m", "contact_angle_rad", "semi_axis_a_m", "semi_axis_b_m", "penetration_m",
                     "normal_force_n", "c11", "c22", "c23", "two_point", "secondary_y_wheel_m", "secondary_gap_m",
                     "secondary_contact_angle_rad"):
            cols.append((f"{side}_{name}", np.asarray(getattr(w, name), dtype=float)))
    return cols


def write_csv(geom: ContactGeometry, path) -> Path:
    """All per-y quantities, one row per y, headers with unit suffixes (``two_point`` as 0/1)."""
    cols = _csv_columns(geom)
    p = Path(path)
    data = np.column_stack([c for _, c in cols])
    np.savetxt(p, data, delimiter=",", header=",".join(h for h, _ in cols), comments="", fmt="%.10g")
    return p


def write_json(geom: ContactGeometry, path) -> Path:
    """``geom.to_dict()`` as JSON (NaN as null)."""
    p = Path(path)
    p.write_text(json.dumps(to_jsonable(geom.to_dict()), indent=1, allow_nan=False) + "\n")
    return p


__all__ = ["RSGEO_HEADER", "rsgeo_columns", "write_rsgeo", "write_rsgeo_columns", "write_csv", "write_json"]
