"""``railhopf assess``: a running-stability dossier of any model (index.html, summary.json, CSV).

Progress is one line per finished stage on stderr; the terminal gets the key numbers and the
verdict per operating speed. Exit code 3 when a stage failed or a critical speed was not found
(the dossier is still written and says why).
"""

from __future__ import annotations

import re
import time
from pathlib import Path
from typing import List, Optional

import typer

from ..report.assess import OWNED, TOLERANCE_METHODS, AssessOptions, assess
from ..report.engine import Progress
from . import _guard
from ._common import (
    JsonOpt,
    ParamsSpec,
    UnitOpt,
    console,
    err_console,
    fmt,
    handle_errors,
    in_unit,
    kv_table,
    params_title,
    print_json,
    speed_arg,
    threshold_arg,
    warn,
    with_option_groups,
)


def register(app: typer.Typer) -> None:
    app.command("assess")(assess_cmd)


class StageLines(Progress):
    """One line per stage on stderr when it ends: status, reason, elapsed time."""

    def __init__(self):
        self.t0 = time.perf_counter()

    def start_stage(self, index, count, stage):
        self.index, self.count = index, count

    def end_stage(self, outcome):
        err_console.print(f"[{self.index + 1}/{self.count}] {outcome.name}: {outcome.status} ({outcome.reason}); "
                          f"{time.perf_counter() - self.t0:.1f} s elapsed", soft_wrap=True)


@handle_errors
@with_option_groups
def assess_cmd(
    params_spec: ParamsSpec = ParamsSpec(),
    out: Path = typer.Option(Path("assessment"), "--out", "-o", help="Output folder (index.html, summary.json, "
                                                                     "figures/, data/, .cache/)."),
    operating_speed: Optional[List[float]] = typer.Option(None, "--operating-speed", help="Speed to give a verdict "
                                                          "for (in --unit; repeatable)."),
    unit: str = UnitOpt,
    tolerances: Optional[Path] = typer.Option(None, "--tolerances", help="TOML file of uncertain parameters "
                                              "(docs/uncertainty.md): adds P(Vc < operating speed)."),
    tolerance_method: str = typer.Option("pce", "--tolerance-method", help="pce (default) or lhs."),
    samples: Optional[int] = typer.Option(None, "--samples", help="Model runs of the tolerance study "
                                          "(default 64; --quick 32; a power of two for pce)."),
    resolution: Optional[float] = typer.Option(None, "--resolution", help="Bracket width of the nonlinear critical "
                                               "speed [m/s] (default 0.1; --quick 0.5)."),
    top: Optional[float] = typer.Option(None, "--top", help="The speed at which the attractor search starts "
                                        "hunting (in --unit; default 1.05 times the linear critical speed). In a "
                                        "curve, give a speed where the vehicle hunts."),
    threshold: Optional[float] = typer.Option(None, "--threshold", help="The amplitude [m] about the equilibrium "
                                              "below which motion is not hunting (default 1e-4)."),
    quick: bool = typer.Option(False, "--quick", help="A preview: coarser speeds, fewer samples, resolution 0.5 m/s."),
    no_cache: bool = typer.Option(False, "--no-cache", help="Recompute every stage even if its inputs are unchanged."),
    force: bool = typer.Option(False, "--force", help="Write into an --out folder that holds other files."),
    json_: bool = JsonOpt,
):
    """Running-stability dossier: Vc, mode shape, damping, V_nl (attractors), elasticities, tolerances, verdict.

    Exit code 3 when a stage failed or a critical speed was not found (the report says why)."""
    ops = tuple(speed_arg(v, unit, "--operating-speed") for v in (operating_speed or ()))
    top_ms = speed_arg(top, unit, "--top") if top is not None else None
    threshold_arg(threshold)
    if tolerances is not None:
        _guard.check_input_file(tolerances, "--tolerances")
    if tolerance_method not in TOLERANCE_METHODS:
        from ..errors import ParameterError, closest

        raise ParameterError(f"--tolerance-method={tolerance_method!r} is unknown"
                             f"{closest(tolerance_method, TOLERANCE_METHODS)}; allowed: {', '.join(TOLERANCE_METHODS)}")
    _guard.check_output_dir(out, "--out", force=force, owned=OWNED)
    params = params_spec.resolve()
    opts = AssessOptions(operating_speeds_ms=ops, tolerances=tolerances, tolerance_method=tolerance_method,
                         samples=samples, quick=quick, resolution_ms=resolution, top_speed_ms=top_ms,
                         hunting_threshold_m=threshold, use_cache=not no_cache)
    with _guard.clean_on_failure(out):
        res = assess(params, out, options=opts, progress=StageLines())
    s = res.summary
    bad = [o for o in res.outcomes if not o.ok]
    for o in bad:
        warn(f"stage {o.name}: {o.status} — {o.reason}")
    failed = bool(bad) or s["status"] != "success"
    if json_:
        print_json(s)
    else:
        br = s.get("nonlinear_bracket_ms") or [None, None]
        rows = [
            ("model", params_title(params)),
            ("linear critical speed", fmt(s["critical_speed_kmh"], ".2f", "km/h")
             + f" ({fmt(s['critical_speed_ms'], '.3f', 'm/s')}), {fmt(s['frequency_hz'], '.3f', 'Hz')}"),
            ("nonlinear critical speed", fmt(s["nonlinear_critical_speed_kmh"], ".3f", "km/h")
             + f" ({fmt(s['nonlinear_critical_speed_ms'], '.4f', 'm/s')}; bracket "
               f"[{fmt(br[0], '.3f')}, {fmt(br[1], '.3f')}] m/s)"),
            ("method", s.get("method") or "—"),
        ]
        ranked = [r for r in (s.get("elasticities_ranked") or []) if r["elasticity"]][:3]
        if ranked:
            rows.append(("largest elasticities", ", ".join(f"{r['name']} {r['elasticity']:+.3f}" for r in ranked)))
        rows.append(("cost", ", ".join(f"{k} {v:.1f} s" for k, v in s["cost_s"].items())
                     + f" (this run {s['run_time_s']:.1f} s)"))
        console.print(kv_table("Stability dossier", rows))
        for v in s["verdict"]:
            # the verdict speaks km/h with m/s beside it; under --unit ms once is enough
            text = re.sub(r"([-+\d.eE]+ m/s) = \1", r"\1", in_unit(v["text"]))
            console.print(f"verdict: {text}", soft_wrap=True)
        console.print(f"report: {res.files['report']}\nsummary: {res.files['summary']}")
    if failed:
        raise typer.Exit(code=_guard.EXIT_FAILED)


__all__ = ["register", "assess_cmd", "StageLines"]
