"""index.html of the stability dossier: one self-contained page (figures as base64 PNG, inline
CSS, no scripts, no network) built from summary.json and the stage outcomes, with the page
helpers of the reproduction report (:mod:`.html`)."""

from __future__ import annotations

import datetime as _dt
import math

from .._aliases import with_new_keys
from .engine import CACHED
from .html import CSS, _e, _figures, _num, _stages_table

EXTRA_CSS = ".v-stable{background:#d9f2d9;color:#135713}.v-unstable{background:#f8d7d7;color:#7a1010}" \
            ".v-undecided{background:#e6e6e6;color:#444}"


def _kmh(x, spec=".2f"):
    return _num(None if x is None else x * 3.6, spec)


def _table(tid: str, head: list[str], rows: list[list], num_cols=()) -> str:
    h = "".join(f"<th>{_e(c)}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td class='num'>{c}</td>" if i in num_cols else f"<td>{c}</td>"
                                    for i, c in enumerate(r)) + "</tr>" for r in rows)
    return f"<table id='{_e(tid)}'><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _verdicts(summary) -> str:
    items = []
    for v in summary.get("verdict") or []:
        cls = {True: "v-stable", False: "v-unstable"}.get(v.get("stable"), "v-undecided")
        word = {True: "stable", False: "not stable"}.get(v.get("stable"), "no verdict" if v.get("operating_speed_ms")
                                                                         is None else "undecided")
        items.append(f"<li><span class='verdict {cls}'>{_e(word)}</span> {_e(v['text'])}</li>")
    return f"<ul id='verdicts'>{''.join(items)}</ul>"


def _vehicle(params, summary) -> str:
    states = _table("states", ["state", "unit", "kind", "meaning"],
                    [[f"<code>{_e(s['name'])}</code>", _e(s["unit"]), _e(s["kind"]), _e(s["description"])]
                     for s in summary["states"]])
    prm = _table("params", ["name", "value", "unit", "meaning", "provenance"],
                 [[f"<code>{_e(r['name'])}</code>", _num(r["value"], ".6g"), _e(r["unit"]), _e(r["description"]),
                   _e(r["provenance"])] for r in summary["params"]], num_cols=(1,))
    tr = summary.get("track")
    if tr is None:
        track = "<p>Track: straight (the model has no curve).</p>"
    else:
        rows = [[_num(r["speed_kmh"], ".1f"), _num(r["cant_deficiency_m_s2"], ".3f")] for r in tr["at_operating_speed"]]
        if tr.get("cant_deficiency_at_vc_m_s2") is not None:
            rows.append([f"{_num(summary['critical_speed_kmh'], '.1f')} (Vc)", _num(tr["cant_deficiency_at_vc_m_s2"], ".3f")])
        where = "straight track" if tr["straight"] else f"curve radius {tr['curve_radius_m']:.6g} m"
        track = (f"<p>Track: {_e(where)}, cant {tr['cant_rad']:.4g} rad.</p>"
                 + _table("track", ["speed [km/h]", "cant deficiency [m/s²]"], rows, num_cols=(0, 1)))
    return (f"<p>Model <b>{_e(summary['model'])}</b>, preset <b>{_e(summary.get('preset') or 'custom')}</b>, "
            f"variant {_e(summary.get('variant'))}; {len(summary['states'])} states.</p>{track}"
            f"<details><summary>States ({len(summary['states'])})</summary>{states}</details>"
            f"<details open><summary>Parameters ({len(summary['params'])})</summary>{prm}</details>")


def _linear(summary) -> str:
    if summary.get("critical_speed_ms") is None:
        return f"<p class='note'>No linear critical speed: {_e(summary.get('linear_message') or 'stage not run')}.</p>"
    bodies = _table("mode-bodies", ["body", "translation [m/m]", "its state", "rotation [rad/m]", "its state",
                                    "lateral phase [°]"],
                    [[_e(b["body"]), _num(b["translation_m_per_m"], ".3g"), f"<code>{_e(b['translation_state'])}</code>",
                      _num(b["rotation_rad_per_m"], ".3g"), f"<code>{_e(b['rotation_state'])}</code>",
                      _num(b["lateral_phase_deg"], ".1f")] for b in summary.get("mode_bodies") or []],
                    num_cols=(1, 3, 5))
    states = _table("mode-shape", ["state", "amplitude", "unit", "phase [°]"],
                    [[f"<code>{_e(r['state'])}</code>", _num(r["amplitude"], ".4g"), _e(r["unit"]),
                      _num(r["phase_deg"], ".1f")] for r in summary.get("mode_shape") or []], num_cols=(1, 3))
    return (f"<p>Linear critical speed <b>Vc = {_num(summary['critical_speed_kmh'], '.2f')} km/h</b> "
            f"({_num(summary['critical_speed_ms'], '.3f')} m/s), hunting frequency "
            f"<b>{_num(summary['frequency_hz'], '.3f')} Hz</b>, kinematic wavelength "
            f"{_num(summary.get('wavelength_m'), '.2f')} m: {_e(summary.get('linear_message'))}. Below Vc the "
            "straight run is stable against small disturbances.</p>"
            "<h3>The unstable mode at Vc</h3><p>Amplitude and phase of each displacement state in the critical "
            "eigenvector, per metre of lateral motion of the reference state (phase 0); velocity states are "
            "omitted (each is iω times its displacement).</p>" + bodies +
            f"<details><summary>Every state</summary>{states}</details>")


def _nonlinear(summary) -> str:
    if summary.get("nonlinear_critical_speed_ms") is None or summary.get("method") is None:
        return f"<p class='note'>No nonlinear critical speed: {_e(summary.get('nonlinear_message') or 'stage not run')}.</p>"
    lo, hi = summary["nonlinear_bracket_ms"]
    fold = summary.get("fold_check") or {}
    fold_txt = ""
    if fold:
        fold_txt = (f" Fold of cycles by continuation: {_kmh(fold.get('speed_ms'), '.3f')} km/h "
                    f"({'agrees with' if fold.get('agrees') else 'outside'} the bracket).")
    rows = []
    for r in summary.get("attractors") or []:
        r = with_new_keys(r)
        rows.append([_num(r["speed_kmh"], ".2f"), _e(r["chain"]), _e(r["stage"]), _e(r["verdict"]), _e(r["motion"]),
                     _num(None if r["amplitude_m"] is None else r["amplitude_m"] * 1e3, ".3f"),
                     _num(r["frequency_hz"], ".3f"),
                     _num(None if r.get("grazing_clearance_m") is None else r["grazing_clearance_m"] * 1e3, ".3f")])
    table = _table("attractors", ["speed [km/h]", "chain", "stage", "verdict", "motion", "amplitude [mm]",
                                  "frequency [Hz]", "flange clearance [mm]"], rows, num_cols=(0, 5, 6, 7))
    return (f"<p>Nonlinear critical speed <b>V_nl = {_num(summary['nonlinear_critical_speed_kmh'], '.3f')} km/h</b> "
            f"({_num(summary['nonlinear_critical_speed_ms'], '.4f')} m/s) by <b>{_e(summary['method'])}</b>; "
            f"bracket [{_kmh(lo)}, {_kmh(hi)}] km/h (hunting dies at the low end and persists at the high end), "
            f"resolution {_num(summary['resolution_ms'], 'g')} m/s.{_e(fold_txt)} This is the lowest speed at which "
            "hunting, once started by a large disturbance, persists: the speed that matters for operation.</p>"
            f"<details><summary>Attractor table ({len(rows)} tests)</summary>{table}</details>")


def _sensitivity(summary) -> str:
    ranked = summary.get("elasticities_ranked") or []
    if not ranked:
        return "<p class='note'>No elasticities (the linear critical speed was not found).</p>"
    rows = [[f"<code>{_e(r['name'])}</code>", _num(r["value"], ".6g"), _e(r["unit"]), _num(r["elasticity"], "+.4f")]
            for r in ranked[:15]]
    return ("<p>Elasticities d ln Vc / d ln p of the linear critical speed, exact from the Hopf condition: "
            "+0.5 means that 10 % more of the parameter gives 5 % more Vc. The 15 largest:</p>"
            + _table("elasticities", ["parameter", "value", "unit", "elasticity"], rows, num_cols=(1, 3))
            + f"<p class='muted'>All {len(ranked)} in <code>data/elasticities.csv</code>; parameters at 0 "
            "(elasticity 0 by definition): " + (_e(", ".join(summary.get("zero_parameters") or [])) or "none") + ".</p>")


def _tolerances(summary) -> str:
    t = summary.get("tolerances")
    if t is None:
        return "<p>Not assessed: give <code>--tolerances FILE.toml</code> (docs/uncertainty.md).</p>"
    rows = []
    for r in t.get("per_operating_speed") or []:
        ci = r.get("p_hunting_ci") or {}
        rows.append([_num(r.get("operating_speed_kmh"), ".1f"), _num(r.get("p_hunting"), ".4g"),
                     f"[{_num(ci.get('low'), '.3g')}, {_num(ci.get('high'), '.3g')}]"])
    mci = t.get("mean_ci_kmh") or {}
    return (f"<p>{_e(t['method'])}, {t['n_samples']} model runs ({t['n_failed']} failed): Vc mean "
            f"{_num(t['mean_kmh'], '.2f')} km/h (CI {_num(mci.get('low'), '.2f')}–{_num(mci.get('high'), '.2f')}), std "
            f"{_num(t['std_kmh'], '.2f')} km/h.</p>"
            + _table("tolerances", ["operating speed [km/h]", "P(Vc < V_op)", "confidence interval"], rows,
                     num_cols=(0, 1)))


def render(params, outcomes, summary: dict, out) -> str:
    """The HTML text of index.html (figures read from ``out`` and embedded)."""
    by = {o.name: o for o in outcomes}

    def figs(name):
        return _figures([by[name]], out) if name in by else ""

    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    vers = summary["provenance"]["versions"]
    vrows = "".join(f"<tr><td>{_e(k)}</td><td>{_e(v)}</td></tr>" for k, v in vers.items())
    cached = sum(o.status == CACHED for o in outcomes)
    title = f"{summary['model']} ({summary.get('preset') or 'custom'})"
    res = summary.get("resolution_ms")
    res_txt = "" if res is None or not math.isfinite(res) else f" · V_nl resolution {res:g} m/s"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>railhopf stability dossier — {_e(title)}</title>
<style>{CSS}{EXTRA_CSS}</style></head>
<body>
<h1>Running stability of {_e(title)}</h1>
<p class="muted">generated {_e(now)} · status {_e(summary['status'])} · run time {summary['run_time_s']:.1f} s
({cached} of {len(outcomes)} stages from the cache; computing them took {summary['compute_time_s']:.1f} s){res_txt}
{' · quick (preview) settings' if summary.get('quick') else ''} · railhopf {_e(vers.get('railhopf', '?'))}</p>

<h2 id="verdict">Verdict</h2>
{_verdicts(summary)}

<h2 id="vehicle">The vehicle</h2>
{_vehicle(params, summary)}

<h2 id="linear">Linear stability</h2>
{_linear(summary)}
{figs('linear')}

<h2 id="nonlinear">Nonlinear critical speed</h2>
{_nonlinear(summary)}
{figs('nonlinear')}

<h2 id="sensitivity">What moves it</h2>
{_sensitivity(summary)}
{figs('sensitivity')}

<h2 id="tolerances-section">Tolerances</h2>
{_tolerances(summary)}
{figs('tolerances')}

<h2 id="stages">Stages</h2>
{_stages_table(outcomes)}

<h2 id="software">Software</h2>
<table id="versions"><tbody>{vrows}</tbody></table>
</body></html>
"""


__all__ = ["render"]
