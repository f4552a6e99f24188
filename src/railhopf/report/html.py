"""report.html: one self-contained page (figures as base64 PNG data URIs, inline CSS, no scripts,
no network) with the key numbers, the claims table, every figure, the parameters with their
provenance, the per-stage status and the software versions."""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
from pathlib import Path

from .claims import claim_counts, clearance_verdict
from .engine import CACHED

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;margin:2em auto;max-width:1100px;
color:#1b1b1b;line-height:1.45;padding:0 1em}
h1{font-size:1.6em;margin-bottom:.2em}h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.5em 0 1em 0;font-size:.92em}
th,td{border:1px solid #ccc;padding:.3em .6em;vertical-align:top;text-align:left}
th{background:#f3f3f3}td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.verdict{font-weight:600;white-space:nowrap;border-radius:3px;padding:.1em .4em}
.v-supported{background:#d9f2d9;color:#135713}.v-contradicted{background:#f8d7d7;color:#7a1010}
.v-not-checked{background:#e6e6e6;color:#444}
ul.parts{margin:.3em 0 0 0;padding-left:1.1em}ul.parts li{margin:.1em 0}
.s-computed,.s-cached{color:#135713}.s-not-available{color:#6b4e00}.s-failed{color:#7a1010}
figure{margin:1.5em 0;page-break-inside:avoid}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.92em;color:#333}figcaption code,td code{font-size:.9em}
.note{background:#f7f7f7;border-left:4px solid #999;padding:.5em 1em}
.muted{color:#666;font-size:.9em}
"""


def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _num(x, spec=".4g") -> str:
    if x is None:
        return "—"
    if isinstance(x, float) and not math.isfinite(x):
        return "—"
    if isinstance(x, (int, float)):
        return format(x, spec)
    return _e(x)


KEY_LABELS = [
    ("linear_critical_speed_kmh", "Linear critical speed (Hopf point of the centred run)", "km/h", ".2f"),
    ("hunting_frequency_hz", "Hunting frequency at the linear critical speed", "Hz", ".3f"),
    ("hunting_wavelength_m", "Kinematic wavelength at the linear critical speed", "m", ".2f"),
    ("linear_critical_speed_yang_ahmadian_kmh", "Linear critical speed without the gyroscopic term (Yang-Ahmadian)",
     "km/h", ".2f"),
    ("gyroscopic_shift_kmh", "Change of Vc due to the gyroscopic term", "km/h", "+.2f"),
    ("hopf_type", "Type of the Hopf bifurcation", "", ""),
    ("nonlinear_critical_speed_kmh", "Nonlinear critical speed (fold of cycles, continuation)", "km/h", ".2f"),
    ("nonlinear_critical_speed_bruteforce_kmh", "Nonlinear critical speed (brute-force down-sweep)", "km/h", ".2f"),
    ("nonlinear_critical_speed_averaging_kmh", "Nonlinear critical speed (averaging)", "km/h", ".2f"),
    ("grazing_speed_kmh", "Grazing (first flange contact) on the cycle branch", "km/h", ".2f"),
    ("onset_speed_bruteforce_kmh", "Onset of hunting on the brute-force up-sweep", "km/h", ".2f"),
    ("fig4_relative_amplitude_error", "Fig 4: relative amplitude error averaging vs simulation", "", "+.3%"),
]


def _key_rows(summary: dict) -> str:
    rows = []
    for k, label, unit, spec in KEY_LABELS:
        v = summary.get(k)
        val = _e(v) if isinstance(v, str) else _num(v, spec or ".4g")
        rows.append(f"<tr><td>{_e(label)}</td><td class='num'>{val}</td><td>{_e(unit)}</td><td><code>{_e(k)}</code></td></tr>")
    for key, label in (("amplitude_m_at_kmh", "Hunting amplitude max|y| (brute force, down-sweep)"),
                       ("continuation_amplitude_m_at_kmh", "Hunting amplitude max|y| (continuation, stable cycle)"),
                       ("averaging_amplitude_m_at_kmh", "Hunting amplitude max|y| (averaging, stable cycle)")):
        for v, a in (summary.get(key) or {}).items():
            rows.append(f"<tr><td>{_e(label)} at {_e(v)} km/h</td><td class='num'>{_num(a * 1e3 if a is not None else None, '.3f')}"
                        f"</td><td>mm</td><td><code>{_e(key)}[{_e(v)}]</code></td></tr>")
    return "\n".join(rows)


def _claims_table(claims, table_id="claims", row_prefix="claim", first="Survey statement") -> str:
    rows = []
    for c in claims:
        cls = "v-" + c.verdict.replace(" ", "-")
        parts = ""
        if len(c.part_verdicts) > 1:
            # one verdict per statement of the claim
            items = "".join(f"<li><span class='verdict v-{_e(v.replace(' ', '-'))}'>{_e(v)}</span> "
                            f"{_e(c.statements.get(k, k))}</li>" for k, v in c.part_verdicts.items())
            parts = f"<ul class='parts'>{items}</ul>"
        rows.append(f"<tr id='{row_prefix}-{_e(c.id)}'><td>{_e(c.claim)}<div class='muted'>{_e(c.source)}</div>{parts}</td>"
                    f"<td><span class='verdict {cls}'>{_e(c.verdict)}</span></td><td>{_e(c.evidence)}</td></tr>")
    return (f"<table id='{table_id}'><thead><tr><th>{first}</th><th>Verdict</th><th>Evidence (this run)</th>"
            "</tr></thead><tbody>\n" + "\n".join(rows) + "\n</tbody></table>")


def numbered_figures(outcomes):
    """[(number, outcome, file record)] of every figure of the run, numbered 1, 2, ... in stage
    order: the numbers of report.html and of summary.json's ``figures``."""
    figs = [(o, f) for o in outcomes for f in o.files if f["kind"] == "figure"]
    return [(k, o, f) for k, (o, f) in enumerate(figs, start=1)]


def _checks(checks) -> str:
    if not checks:
        return ""
    return ("<h3 id=\"cross-checks\">Cross-checks of this report</h3>\n<p>Not statements of the survey: two methods of "
            "this report that must agree.</p>\n" + _claims_table(checks, "checks", "check", "Check"))


def _figures(outcomes, out: Path) -> str:
    parts = []
    number = {id(f): k for k, _, f in numbered_figures(outcomes)}
    for o in outcomes:
        for f in o.files:
            if f["kind"] == "missing-figure":
                parts.append(f"<p class='note'>{_e(f['caption'])}</p>")
                continue
            if f["kind"] != "figure":
                continue
            n = number[id(f)]
            path = out / f["path"]
            if not path.is_file():
                parts.append(f"<p class='note'>Figure {n} ({_e(f['path'])}) is missing on disk.</p>")
                continue
            b64 = base64.b64encode(path.read_bytes()).decode("ascii")
            data = f" Data: <code>{_e(f['data'])}</code>." if f.get("data") else ""
            parts.append(f"<figure id='fig-{_e(Path(f['path']).stem)}'><img alt='{_e(f['caption'])}' "
                         f"src='data:image/png;base64,{b64}'><figcaption><b>Figure {n}.</b> {_e(f['caption'])}"
                         f"{data} <span class='muted'>(stage {_e(o.name)}, file <code>{_e(f['path'])}</code>)</span>"
                         "</figcaption></figure>")
    missing = [o for o in outcomes if not o.ok]
    for o in missing:
        parts.append(f"<p class='note'>Not available: {_e(o.title)} — {_e(o.reason)}.</p>")
    return "\n".join(parts) if parts else "<p>No figures.</p>"


def _params_table(params) -> str:
    rows = []
    for r in params.table():
        v = f"m_w g = {params.W:.6g}" if r["value"] is None else f"{r['value']:.6g}"
        rows.append(f"<tr><td><code>{_e(r['name'])}</code></td><td class='num'>{_e(v)}</td><td>{_e(r['unit'])}</td>"
                    f"<td>{_e(r['description'])}</td><td>{_e(r['provenance'])}</td></tr>")
    return ("<table id='params'><thead><tr><th>name</th><th>value</th><th>unit</th><th>meaning</th><th>provenance</th>"
            "</tr></thead><tbody>" + "".join(rows) + "</tbody></table>"
            f"<p>Variant: <b>{_e(params.variant)}</b> (G = {params.G:.6g} kg m²); source: {_e(params.source or 'custom')}.</p>")


def _stages_table(outcomes) -> str:
    rows = []
    for o in outcomes:
        d = o.to_dict()
        rows.append(f"<tr><td>{_e(o.name)}</td><td>{_e(o.title)}</td><td class='s-{_e(o.status.replace(' ', '-'))}'>"
                    f"{_e(o.status)}</td><td>{_e(d['cache'])}</td><td class='num'>{o.seconds:.2f}</td>"
                    f"<td>{_e(o.reason)}</td><td><code>{_e(o.key)}</code></td></tr>")
    return ("<table id='stages'><thead><tr><th>stage</th><th>what</th><th>status</th><th>cache</th><th>time [s]</th>"
            "<th>detail</th><th>key</th></tr></thead><tbody>" + "".join(rows) + "</tbody></table>")


def _cache_note(outcomes, summary) -> str:
    n = sum(1 for o in outcomes if o.status == CACHED)
    if not n:
        return ""
    return (f" ({n} of {len(outcomes)} stages loaded from the cache; computing every stage took "
            f"{summary.get('compute_time_s', 0):.1f} s)")


def render_report(params, outcomes, claims, summary: dict, out, checks=()) -> str:
    """The HTML text of report.html (figures read from ``out`` and embedded)."""
    out = Path(out)
    vers = summary.get("versions", {})
    vrows = "".join(f"<tr><td>{_e(k)}</td><td>{_e(v)}</td></tr>" for k, v in vers.items())
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    cc = summary.get("claim_counts") or claim_counts(claims)
    tally = (f"{cc['n_claims']} claims: " + ", ".join(f"{n} {v}" for v, n in cc["claims"].items())
             + f"; {cc['n_statements']} statements: " + ", ".join(f"{n} {v}" for v, n in cc["statements"].items()))
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>railhopf reproduction report — {_e(params.source or 'custom')}</title>
<style>{CSS}</style></head>
<body>
<h1>Hunting of a railway wheelset — reproduction of the 2012 survey</h1>
<p class="muted">Parameters: {_e(params.source or 'custom')} ({_e(params.variant)}) · generated {_e(now)} ·
run time {summary.get('run_time_s', 0):.1f} s{_cache_note(outcomes, summary)}{' · quick (coarse) grids' if summary.get('quick') else ''} ·
railhopf {_e(vers.get('railhopf', '?'))}</p>
<p>This report recomputes the survey <i>A survey of Hopf bifurcation analysis in nonlinear railway wheelset
dynamics</i> (2012) with railhopf and checks each of its statements against the computed numbers.
The survey prints no parameter table: the preset's values and where each comes from are listed below.</p>

<h2 id="key-numbers">Key numbers</h2>
<table id="key"><thead><tr><th>quantity</th><th>value</th><th>unit</th><th>summary.json key</th></tr></thead>
<tbody>{_key_rows(summary)}</tbody></table>

<h2 id="claims-section">Claims of the survey</h2>
<p>Verdicts: {_e(tally)} (a claim of two statements has one verdict per statement; the claim is supported
only when both are). “Not checked” means the computation behind the claim is not available in this run
(see <a href="#stages">stages</a>); no number is invented for it. “Fig n” in a claim or caption is the survey's
figure n; the report's own figures are numbered “Figure n”.</p>
{_claims_table(claims)}
<h3>The flange-clearance contradiction</h3>
<p class="note" id="clearance">{_e(clearance_verdict(list(claims), {o.name: o for o in outcomes}))}</p>
{_checks(checks)}

<h2 id="figures">Figures</h2>
{_figures(outcomes, out)}

<h2 id="parameters">Parameters and provenance</h2>
{_params_table(params)}

<h2 id="stages">Stages</h2>
{_stages_table(outcomes)}

<h2 id="software">Software</h2>
<table id="versions"><tbody>{vrows}<tr><td>run time</td><td>{summary.get('run_time_s', 0):.2f} s</td></tr>
<tr><td>compute time of all stages</td><td>{summary.get('compute_time_s', 0):.2f} s</td></tr></tbody></table>
</body></html>
"""


__all__ = [
    "CSS", "KEY_LABELS", "numbered_figures", "render_report",
]
