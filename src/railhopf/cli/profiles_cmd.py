"""Commands on real wheel and rail profiles: conicity, contact-table."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from ..errors import ParameterError
from ..wheelrail.analysis import profile_conicity
from ..wheelrail.geometry import Track, Wheelset, contact_geometry, default_displacements
from ..wheelrail.profiles import profile_by_name
from ..wheelrail.tables import write_csv, write_json, write_rsgeo
from . import _guard
from ._common import ForceOpt, JsonOpt, console, fmt, handle_errors, kv_table, print_json, warn, written

WheelOpt = typer.Option("S1002", "--wheel", help="Wheel profile: S1002 (generated) or a file (.prw, .whl, or "
                        "two columns y z: tape circle at 0, flange at y < 0, z the radius increase).")
RailOpt = typer.Option("60E1", "--rail", help="Rail profile: 60E1 (generated upright) or a file (.prr, .ban, or "
                       "two columns y z: gauge side at y < 0, z up), as drawn; --inclination turns it.")
InclinationOpt = typer.Option("1/40", "--inclination", help="Rail inclination towards the track centre, "
                              "as 1/40 or 0.025 (0 for a rail file that is already inclined).")
GaugeOpt = typer.Option(1.435, "--gauge", help="Track gauge [m], measured 14 mm below the rail top.")
FlangeBackOpt = typer.Option(1.360, "--flange-back", help="Flange-back spacing of the wheelset [m].")
RadiusOpt = typer.Option(0.46, "--rolling-radius", help="Nominal rolling radius at the tape circle [m].")
UnitsOpt = typer.Option(None, "--units", help="Units of two-column profile files: mm or m (guessed, with a warning, "
                        "when omitted).")
RangeOpt = typer.Option(10.0, "--y-max", help="Largest lateral displacement of the wheelset [mm] (the table is "
                        "on -y-max ... +y-max).")
PointsOpt = typer.Option(401, "--points", help="Number of lateral displacements (2 ... 100001).")


def register(app: typer.Typer) -> None:
    app.command("conicity")(conicity_cmd)
    app.command("contact-table")(contact_table_cmd)


def _inclination(text: str) -> float:
    s = str(text).strip()
    try:
        if "/" in s or ":" in s:
            num, den = s.replace(":", "/").split("/")
            v = float(num) / float(den)
        else:
            v = float(s)
    except (ValueError, ZeroDivisionError):
        raise ParameterError(f"--inclination {text!r} is not a number; write 1/40, 1:40 or 0.025") from None
    if not (math.isfinite(v) and 0.0 <= v <= 0.1):
        raise ParameterError(f"--inclination {text!r} = {v:g} is not allowed; a rail inclination is 0 ... 0.1 "
                             "(1/40 = 0.025, 1/20 = 0.05)")
    return v


def _setup(wheel, rail, inclination, gauge, flange_back, rolling_radius, units):
    for name, opt in ((wheel, "--wheel"), (rail, "--rail")):
        if Path(name).suffix:
            _guard.check_input_file(name, opt)
    ws = Wheelset(profile_by_name(wheel, "wheel", units=units), rolling_radius=rolling_radius,
                  flange_back_spacing=flange_back)
    tr = Track(profile_by_name(rail, "rail", units=units), gauge=gauge, inclination=_inclination(inclination))
    return ws, tr


def _grid(y_max_mm: float, points: int):
    if not (math.isfinite(y_max_mm) and 0 < y_max_mm <= 50):
        raise ParameterError(f"--y-max {y_max_mm:g} mm is not allowed; it is in (0, 50] mm")
    if not 2 <= points <= 100_001:
        raise ParameterError(f"--points {points} is not allowed; it is 2 ... 100001")
    return default_displacements(y_max_mm * 1e-3, points)


def _warn_status(geom) -> None:
    bad = [(y, s, r) for y, s, r in zip(geom.y_m, geom.status, geom.reasons) if not s.ok]
    if bad:
        y, _, r = bad[0]
        warn(f"{len(bad)} of {geom.y_m.size} displacements have no regular contact (first at y = {y * 1e3:.3f} mm: {r})")


@handle_errors
def conicity_cmd(
    wheel: str = WheelOpt,
    rail: str = RailOpt,
    inclination: str = InclinationOpt,
    gauge: float = GaugeOpt,
    flange_back: float = FlangeBackOpt,
    rolling_radius: float = RadiusOpt,
    units: Optional[str] = UnitsOpt,
    json_: bool = JsonOpt,
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write the figure (.png/.svg/.pdf): contact points, "
                                        "Delta r, contact angles, tan(gamma_e)."),
    force: bool = ForceOpt,
):
    """Equivalent conicity (EN 15302) at 1 ... 7 mm of a wheelset on a track, and its contact jumps."""
    _guard.check_figure(plot, force=force)
    ws, tr = _setup(wheel, rail, inclination, gauge, flange_back, rolling_radius, units)
    res = profile_conicity(ws, tr)
    _warn_status(res.geometry)
    if plot:
        res.plot(plot)
    if json_:
        print_json(res)
        return
    d = res.to_dict()
    rows = [("set-up", f"{ws.wheel_right.name} on {tr.rail_right.name}, inclination {tr.inclination:g}, gauge "
                       f"{tr.gauge:g} m, flange backs {ws.flange_back_spacing:g} m")]
    for k, v in d["conicity"].items():
        rows.append((f"tan γe at {k} mm", fmt(v, ".4f") if v is not None else f"— ({d['conicity_reasons'].get(k, '')})"))
    for j in res.geometry.jumps:
        lo, hi = j.y_interval_m
        rows.append((f"contact jump, {j.side} wheel", f"y = {lo * 1e3:.4f} ... {hi * 1e3:.4f} mm: "
                     f"{j.from_y_wheel_m * 1e3:.2f} -> {j.to_y_wheel_m * 1e3:.2f} mm on the wheel"))
    console.print(kv_table("equivalent conicity", rows))
    if plot:
        written("figure", plot)


@handle_errors
def contact_table_cmd(
    out: Path = typer.Option(..., "--out", help="Output file: .dat (RSGEO table, as the vehicles read), .csv or .json."),
    wheel: str = WheelOpt,
    rail: str = RailOpt,
    inclination: str = InclinationOpt,
    gauge: float = GaugeOpt,
    flange_back: float = FlangeBackOpt,
    rolling_radius: float = RadiusOpt,
    units: Optional[str] = UnitsOpt,
    y_max: float = RangeOpt,
    points: int = PointsOpt,
    json_: bool = JsonOpt,
    force: bool = ForceOpt,
):
    """Contact-geometry table of a wheelset on a track (rigid contact, Hertz, Kalker) versus y."""
    _guard.check_output_file(out, "--out", force=force, suffixes=(".dat", ".csv", ".json"))
    ys = _grid(y_max, points)
    ws, tr = _setup(wheel, rail, inclination, gauge, flange_back, rolling_radius, units)
    geom = contact_geometry(ws, tr, ys)
    _warn_status(geom)
    writer = {".dat": write_rsgeo, ".csv": write_csv, ".json": write_json}[out.suffix.lower()]
    writer(geom, out)
    if json_:
        print_json({"out": str(out), "points": int(ys.size), "y_range_mm": [-y_max, y_max],
                    "contact_jumps": [j.to_dict() for j in geom.jumps], "setup": geom.to_dict()["setup"]})
        return
    written("contact table", out)


__all__ = ["register", "conicity_cmd", "contact_table_cmd"]
