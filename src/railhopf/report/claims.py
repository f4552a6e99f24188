"""The claims table: each statement of the survey checked against the computed evidence.

A claim is split into *parts*, one per statement it makes (e.g. "Vc does not change" and "the
amplitude falls"); each part is True/False when its evidence was computed and None when the stage
behind it is not available. Every part gets its own verdict (``part_verdicts``), with its
statement (``statements``) and its one headline number (``headlines``):

* ``supported`` — checked and true;
* ``contradicted`` — checked and false: the model says otherwise;
* ``not checked`` — its stage is missing.

The claim's overall ``verdict`` is that of the conjunction of its parts: ``contradicted`` if any
part is contradicted, ``supported`` if every part is supported, else ``not checked``. A claim
with one part true and one false is therefore reported as contradicted *and* shows which part
holds — never as "partly supported".

The evidence text carries the numbers. Thresholds (written once, here): a critical speed that
moves by less than ``VC_NEGLIGIBLE`` (2 %) over the studied range has "no significant effect";
a direction ("raises", "lowers") needs a change above the resolution: ``VC_RESOLUTION`` (0.2 %)
for the linear Vc (exact to 1e-9) and for the nonlinear Vc from the located fold of cycles
(exact to 1e-6 km/h), the speed step for a brute-force nonlinear Vc, and ``AMP_RESOLUTION``
(0.5 %) for an amplitude (five times the brute-force convergence rtol 1e-3).

The nonlinear Vc of a parameter trend is the fold of cycles of each value (stage
``fold_studies``) when it ran; a value whose fold was not located takes the brute-force value
at the same value, and the evidence says which and why. The brute-force and averaging values are
shown beside it for comparison, and the cross-check ``vnl_fold_vs_bruteforce``
(``check_consistency``, not a claim of the survey) checks that the fold and the brute-force
down-sweeps agree within the sweeps' speed step. Without the fold study the
first of brute force and averaging that resolves the change decides. The amplitude evidence is the
brute-force study (what the survey did) when it ran, else the averaging study, labelled as such.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .stages import FOLD_METHOD

SUPPORTED, CONTRADICTED, NOT_CHECKED = "supported", "contradicted", "not checked"
VERDICTS = (SUPPORTED, CONTRADICTED, NOT_CHECKED)

VC_NEGLIGIBLE = 0.02
VC_RESOLUTION = 0.002
AMP_RESOLUTION = 0.005
VC_TARGET_KMH = 160.0
VC_TOL_KMH = 1.0  # "Vc = 160 km/h": the survey reads it off a diagram; 1 km/h is finer than its axis


@dataclass(frozen=True)
class Claim:
    """One statement of the survey with its verdict and the evidence (numbers) behind it."""

    id: str
    claim: str
    source: str
    verdict: str
    evidence: str
    parts: dict = field(default_factory=dict)
    part_verdicts: dict = field(default_factory=dict)
    statements: dict = field(default_factory=dict)
    headlines: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"id": self.id, "claim": self.claim, "source": self.source, "verdict": self.verdict,
                "evidence": self.evidence, "parts": self.parts, "part_verdicts": self.part_verdicts,
                "statements": self.statements, "headlines": self.headlines}


def part_verdict(value) -> str:
    return NOT_CHECKED if value is None else (SUPPORTED if value else CONTRADICTED)


def verdict_of(parts: dict) -> str:
    """Verdict of the conjunction of the parts (see the module docstring)."""
    vals = list(parts.values())
    if any(v is False for v in vals):
        return CONTRADICTED
    if vals and all(v is True for v in vals):
        return SUPPORTED
    return NOT_CHECKED


# ---------------------------------------------------------------------------------------------
def _res(outcomes, name):
    o = outcomes.get(name)
    return o.result if o is not None and o.ok else None


def _why(outcomes, name) -> str:
    o = outcomes.get(name)
    if o is None:
        return f"stage '{name}' was not run"
    return f"stage '{name}' {o.status}: {o.reason}"


def _f(x, spec=".1f"):
    return "—" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def trend(xs, ys, rel_tol):
    """'up', 'down', 'flat' or 'mixed' for ys over increasing xs; flat if the spread < rel_tol."""
    pairs = sorted((float(x), float(y)) for x, y in zip(xs, ys) if y is not None and math.isfinite(float(y)))
    if len(pairs) < 2:
        return None
    y = [p[1] for p in pairs]
    scale = max(abs(v) for v in y)
    if scale == 0 or (max(y) - min(y)) <= rel_tol * scale:
        return "flat"
    d = [b - a for a, b in zip(y, y[1:])]
    tol = 0.25 * rel_tol * scale  # steps below this are noise, not a reversal
    if all(s >= -tol for s in d):
        return "up"
    if all(s <= tol for s in d):
        return "down"
    return "mixed"


def _rel_spread(ys):
    y = [float(v) for v in ys if v is not None and math.isfinite(float(v))]
    if len(y) < 2 or max(abs(v) for v in y) == 0:
        return None
    return (max(y) - min(y)) / max(abs(v) for v in y)


def _lin_study(outcomes, name):
    r = _res(outcomes, "linear_sensitivity")
    if r is None or name not in r.get("studies", {}):
        return None
    s = r["studies"][name]
    return s["factors"], s["critical_speed_kmh"], r["elasticity"].get(name)


#: the nonlinear studies, preferred first: brute force (as the survey did), then averaging
NL_SOURCES = (("studies", "brute force"), ("averaging_studies", "averaging"))


def _nl_sources(outcomes, name):
    """[(label, study of ``name``, reference speed)] for every nonlinear study that ran."""
    out = []
    for stage, label in NL_SOURCES:
        r = _res(outcomes, stage)
        if r is not None and name in r.get("studies", {}):
            out.append((label, r["studies"][name], r.get("reference_speed_kmh")))
    return out


def _nl_study(outcomes, name):
    src = _nl_sources(outcomes, name)
    return (src[0][1], src[0][2], src[0][0]) if src else None


def _x(factor) -> str:
    return f"×{factor:g}"


def _factor_range(factors) -> str:
    return f"×{min(factors):g}–{max(factors):g}"


def _series(pairs, fmt_y) -> str:
    """'×factor → y' for each (factor, y); first, middle and last only when there are more than three."""
    pairs = list(pairs)
    if len(pairs) > 3:
        k = len(pairs) // 2
        pairs = [pairs[0], None, pairs[k], None, pairs[-1]]
    return ", ".join("…" if p is None else f"{_x(p[0])} → {fmt_y(p[1])}" for p in pairs)


def _amp_text(st, vref, unit_scale=1e3):
    pairs = zip(st["factors"], st["amplitude_m"])
    return _series(pairs, lambda a: _f(a * unit_scale if a is not None else None, '.2f')) + \
        f" mm at {_f(vref, '.0f')} km/h"


SHORT_LABEL = {FOLD_METHOD: "fold", "brute force": "brute force", "averaging": "averaging"}


def _bf_at(study, factor):
    """(V_nl, step below it) of a brute-force study at ``factor``; the step is None where hunting
    survives down to the lowest speed of the grid (V_nl is then only an upper bound)."""
    if not study:
        return None
    for i, f in enumerate(study.get("factors", [])):
        if abs(f - factor) <= 1e-9 * max(1.0, abs(factor)):
            v = (study.get("nonlinear_critical_speed_kmh") or [None] * (i + 1))[i]
            steps = study.get("nonlinear_critical_resolution_kmh")
            step = steps[i] if steps is not None else study.get("resolution_kmh")
            return None if v is None else (v, step)
    return None


def _fold_series(outcomes, name):
    """(label, [(factor, V_nl)], resolution, notes, how) from the fold study of ``name``, or None when it
    did not run. A value without a located fold takes the brute-force value at the same factor
    (the resolution becomes that study's step) and the note says why; a supercritical Hopf point
    whose cycles do not fold back below it has V_nl = the Hopf speed, and the note says so."""
    r = _res(outcomes, "fold_studies")
    if r is None or name not in r.get("studies", {}):
        return None
    st = r["studies"][name]
    bf = (_res(outcomes, "studies") or {}).get("studies", {}).get(name)
    res = fold_res = float(st.get("resolution_kmh") or 0.0)
    pairs, notes = [], []
    for i, f in enumerate(st["factors"]):
        v = st["nonlinear_critical_speed_kmh"][i]
        if v is not None:
            pairs.append((f, v))
            if st["kind"][i] == "hopf":
                notes.append(f"{_x(f)}: no fold below the {st['hopf_type'][i]} Hopf point, V_nl is the Hopf speed")
            continue
        why = f"{_x(f)}: fold not located ({st['status'][i]}: {st['reason'][i]})"
        b = _bf_at(bf, f)
        if b is None:
            notes.append(why + "; no brute-force value to use instead")
        elif b[1] is None:
            notes.append(why + f"; the brute-force {b[0]:.1f} km/h is only an upper bound (hunting down to the lowest "
                               "speed of its grid), not used")
        else:
            pairs.append((f, b[0]))
            res = max(res, float(b[1]))
            notes.append(why + f"; the brute-force {b[0]:.1f} km/h (step {b[1]:g} km/h) is used instead")
    how = f", located to {fold_res:g} km/h"
    if res > fold_res:
        how += f"; resolution {res:g} km/h with the brute-force values"
    return FOLD_METHOD, pairs, res, notes, how


def _nl_vc_sources(outcomes, name):
    """[(label, [(factor, V_nl)], resolution km/h, notes, how)] of every nonlinear critical speed of
    ``name`` that was computed: the fold study first, then brute force, then averaging."""
    out = []
    fold = _fold_series(outcomes, name)
    if fold is not None:
        out.append(fold)
    for label, st, _ in _nl_sources(outcomes, name):
        nvc = st.get("nonlinear_critical_speed_kmh") or []
        res = float(st.get("resolution_kmh") or 0.0)
        out.append((label, [(f, x) for f, x in zip(st["factors"], nvc) if x is not None], res, [],
                    f", step {res:g} km/h" if res else ""))
    return out


def _vc_part(outcomes, name, expect):
    """Part 'Vc <expect>' ('flat', 'up', 'down'): the linear Vc, and the nonlinear Vc. The first
    nonlinear source that resolves the change decides with the linear Vc (the fold of cycles,
    located exactly, when it ran; a brute-force trend below the speed step is 'not resolved');
    the others are shown for comparison."""
    lin = _lin_study(outcomes, name)
    if lin is None:
        return None, f"Vc: not checked ({_why(outcomes, 'linear_sensitivity')})"
    factors, vcs, e = lin
    t = trend(factors, vcs, VC_NEGLIGIBLE if expect == "flat" else VC_RESOLUTION)
    spread = _rel_spread(vcs)
    txt = (f"linear Vc {_f(min(vcs))}–{_f(max(vcs))} km/h for {name} {_factor_range(factors)} "
           f"({WORD.get(t, t)}; spread {_f(100 * spread if spread is not None else None, '.2f')} %, elasticity "
           f"{_f(e, '+.3f')})")
    if name in ("Kr", "delta"):
        txt += " — the flange acts only for |y| > δ, outside the linearisation"
    txt += _kr_note(outcomes, name)
    ok = t == expect
    short = f"linear Vc {_f(vcs[0])} → {_f(vcs[-1])} km/h for {name} {_factor_range(factors)}"
    base_tol = VC_NEGLIGIBLE if expect == "flat" else VC_RESOLUTION
    decided = None  # (label, trend) of the source that decided
    for label, pairs, res, notes, how in _nl_vc_sources(outcomes, name):
        if len(pairs) < 2:
            if notes:
                txt += f"; nonlinear Vc ({label}): fewer than two values (" + "; ".join(notes) + ")"
            continue
        xs = [x for _, x in pairs]
        scale = max(abs(x) for x in xs)
        tol = max(base_tol, res / scale if scale else 0.0)
        tn = trend([f for f, _ in pairs], xs, tol)
        fmt = (lambda y: _f(y, ".3f")) if label == FOLD_METHOD else _f
        role = "" if decided is None else ", for comparison"
        txt += f"; nonlinear Vc ({label}{how}{role}) " + _series(pairs, fmt) + " km/h"
        # the grid, not the model, hides a change below the step
        unresolved = tn == "flat" and expect != "flat" and res / scale > base_tol
        sp = _rel_spread(xs)
        if decided is None:
            if unresolved:
                txt += " — change not resolved"
            else:
                txt += f" ({WORD.get(tn, tn)}; spread {_f(100 * sp if sp is not None else None, '.2f')} %)"
                ok = ok and tn == expect
                decided = (label, tn)
                short += f"; V_nl ({SHORT_LABEL.get(label, label)}) {fmt(pairs[0][1])} → {fmt(pairs[-1][1])} km/h " \
                         f"({_factor_range([f for f, _ in pairs])})"
        elif unresolved:
            txt += f" (the change is below its {res:g} km/h step)"
        else:
            txt += f" ({WORD.get(tn, tn)}" + ("" if tn == decided[1] else f"; unlike the {decided[0]}") + ")"
        if notes:
            txt += " [" + "; ".join(notes) + "]"
    return ok, txt, short


def _kr_note(outcomes, name) -> str:
    """Why Kr cannot move the nonlinear critical speed: the fold sits at the grazing point."""
    if name != "Kr":
        return ""
    fs = _res(outcomes, "fold_studies")
    st = (fs or {}).get("studies", {}).get("Kr")
    if st:
        gaps = [abs(g - v) for v, g in zip(st["nonlinear_critical_speed_kmh"], st["grazing_speed_kmh"])
                if v is not None and g is not None]
        if gaps and len(gaps) == len(st["factors"]) and max(gaps) < 0.05:
            return (f"; at every Kr the fold of cycles sits at the grazing point (within {max(gaps):.1g} km/h of it), "
                    "where the flange force is still zero, so Kr hardly moves the nonlinear critical speed either")
        return ""
    cont = _res(outcomes, "continuation")
    if cont and cont.get("folds") and cont.get("grazing_speed_kmh") is not None:
        fold = min(f["speed_kmh"] for f in cont["folds"])
        if abs(fold - cont["grazing_speed_kmh"]) < 0.05:
            return (f"; the fold of cycles sits at the grazing point (fold {fold:.3f} km/h, grazing "
                    f"{cont['grazing_speed_kmh']:.3f} km/h), where the flange force is still zero, so Kr cannot "
                    "move the nonlinear critical speed either")
    return ""


def _amp_part(outcomes, name, expect):
    src = _nl_sources(outcomes, name)
    if not src:
        return None, f"amplitude: not checked ({_why(outcomes, 'studies')}; {_why(outcomes, 'averaging_studies')})"
    texts = []
    verdict = None
    for i, (label, st, vref) in enumerate(src):
        t = trend(st["values"], st["amplitude_m"], AMP_RESOLUTION)
        rng = _rel_spread(st["amplitude_m"])
        texts.append(f"amplitude ({label}{'' if i == 0 else ', for comparison'}) {_amp_text(st, vref)} "
                     f"({WORD.get(t, 'no data') if t else 'no data'}"
                     + (f", {100 * rng:.1f} % over the range" if rng is not None else "") + ")")
        if i == 0:
            verdict = (t == expect) if t is not None else None
            amps = [a for a in st["amplitude_m"]]
            short = (f"max|y| {_f(amps[0] * 1e3 if amps and amps[0] is not None else None, '.2f')} → "
                     f"{_f(amps[-1] * 1e3 if amps and amps[-1] is not None else None, '.2f')} mm at "
                     f"{_f(vref, '.0f')} km/h ({label})")
    if src[0][0] != "brute force":
        texts.append(f"brute force not available ({_why(outcomes, 'studies')})")
    return verdict, "; ".join(texts), short


def _claim(cid, text, source, parts_txt, statements=None):
    """``parts_txt``: part -> (True/False/None, evidence[, headline]); ``statements``: part -> the
    statement that part checks (default: the claim itself, for a one-part claim)."""
    parts = {k: v[0] for k, v in parts_txt.items()}
    evidence = "; ".join(v[1] for v in parts_txt.values())
    heads = {k: (v[2] if len(v) > 2 else _headline(v[1])) for k, v in parts_txt.items()}
    stm = {k: (statements or {}).get(k, text) for k in parts_txt}
    return Claim(cid, text, source, verdict_of(parts), evidence, parts,
                 {k: part_verdict(v) for k, v in parts.items()}, stm, heads)


def _headline(evidence: str) -> str:
    """The first clause of an evidence text (where its number is)."""
    head = evidence.split(";")[0].split(" — ")[0]
    return head if len(head) <= 90 else head[:87] + "..."


def _two(vc_text: str, amp_text: str) -> dict:
    return {"vc": vc_text, "amplitude": amp_text}


WORD = {"up": "rises", "down": "falls", "flat": "does not change significantly", "mixed": "is not monotonic"}


# ---------------------------------------------------------------------------------------------
def check_claims(params, outcomes: dict) -> list[Claim]:
    """Every claim of the survey's results and conclusions, checked against ``outcomes``."""
    out = []
    lin = _res(outcomes, "linear")
    bif = _res(outcomes, "bifurcation")

    # C1 ------------------------------------------------------------------------------------
    parts = {}
    if lin is None:
        parts["linear"] = (None, f"not checked ({_why(outcomes, 'linear')})")
    else:
        vc = lin["linear_critical_speed_kmh"]
        ok = vc is not None and abs(vc - VC_TARGET_KMH) <= VC_TOL_KMH
        prov = params.provenance.get("Kx", "")
        note = (" — Kx was calibrated to give this value, so the agreement checks the calibration, not an "
                "independent prediction") if ok and "calibrated" in prov else ""
        parts["linear"] = (ok, f"linear critical speed {_f(vc, '.2f')} km/h{note}")
    if bif is None:
        parts["numerical"] = (None, f"numerical diagram: not checked ({_why(outcomes, 'bifurcation')})")
    else:
        on = bif.get("onset_speed_kmh")
        nl = bif.get("nonlinear_critical_speed_kmh")
        step = bif.get("speed_step_kmh") or 2.0
        lo = (bif.get("summary") or {}).get("hunting_onset_interval_kmh", [None, None])[0]
        lo = on - step if lo is None and on is not None else lo
        # the up-sweep brackets the onset in (previous grid speed, first hunting speed]
        ok = on is not None and lo - VC_TOL_KMH <= VC_TARGET_KMH <= on + VC_TOL_KMH
        parts["numerical"] = (ok, f"brute-force diagram (Fig 5): hunting starts in ({_f(lo)}, {_f(on)}] km/h on the "
                                  f"up-sweep (speed step {_f(step, 'g')} km/h) and persists down to {_f(nl)} km/h on "
                                  "the down-sweep",
                              f"hunting starts in ({_f(lo)}, {_f(on)}] km/h on the up-sweep")
    out.append(_claim("vc_160", "The critical speed of the main parameter set is Vc = 160 km/h (Fig 5).",
                      "Results, Fig 5", parts,
                      {"linear": "the linear critical speed is 160 km/h",
                       "numerical": "the brute-force diagram starts hunting at 160 km/h"}))

    # C2 ------------------------------------------------------------------------------------
    if lin is None:
        parts = {"shift": (None, f"not checked ({_why(outcomes, 'linear')})")}
    else:
        g = lin["linear_critical_speed_gyroscopic_kmh"]
        ya = lin["linear_critical_speed_yang_ahmadian_kmh"]
        d = lin["gyroscopic_shift_kmh"]
        ok = d is not None and abs(d) >= VC_TOL_KMH
        parts = {"shift": (ok, f"linear Vc {_f(g, '.2f')} km/h with the gyroscopic term (I_wy - I_wx)(λ/a)(V/R0)ẏ, "
                               f"{_f(ya, '.2f')} km/h without it (Yang-Ahmadian): the term changes Vc by "
                               f"{_f(d, '+.2f')} km/h ({_f(100 * d / ya if ya else None, '+.1f')} %)",
                           f"Vc {_f(g, '.2f')} km/h with it, {_f(ya, '.2f')} km/h without ({_f(d, '+.2f')} km/h)")}
    out.append(_claim("gyroscopic", "The gyroscopic term omitted by Yang and Ahmadian changes the critical speed.",
                      "Sect. 2 (after eq 9)", parts))

    # C3 Kr ----------------------------------------------------------------------------------
    out.append(_claim("kr", "The rail lateral stiffness Kr has no remarkable effect on the hunting speed but "
                            "reduces the hunting amplitude (Fig 6).", "Results, Fig 6; Conclusion 3",
                      {"vc": _vc_part(outcomes, "Kr", "flat"), "amplitude": _amp_part(outcomes, "Kr", "down")},
                      _two("Kr has no remarkable effect on the hunting speed", "a stiffer rail (Kr) reduces the amplitude")))

    # C4 clearance ---------------------------------------------------------------------------
    out.append(_claim("delta_results", "Smaller flange clearance reduces the limit-cycle amplitude with no "
                                       "significant effect on the critical speed (Fig 7).", "Results, Fig 7",
                      {"vc": _vc_part(outcomes, "delta", "flat"), "amplitude": _amp_part(outcomes, "delta", "up")},
                      _two("the clearance has no significant effect on the critical speed",
                           "a smaller clearance reduces the amplitude")))
    out.append(_claim("delta_conclusion", "Increasing gauge clearance reduces the hunting amplitude and does not "
                                          "significantly affect the critical speed.", "Conclusion 1",
                      {"vc": _vc_part(outcomes, "delta", "flat"), "amplitude": _amp_part(outcomes, "delta", "down")},
                      _two("the clearance does not significantly affect the critical speed",
                           "a larger clearance reduces the amplitude")))

    # C5 Cy, Ky, Kx -------------------------------------------------------------------------
    for n, fig, label in (("Cy", 8, "lateral damping Cy"), ("Ky", 9, "lateral stiffness Ky"),
                          ("Kx", 10, "yaw (longitudinal) stiffness Kx")):
        out.append(_claim(f"{n.lower()}_raises_vc", f"Increasing the {label} raises the critical speed and lowers "
                                                   f"the hunting amplitude (Fig {fig}).", f"Results, Fig {fig}",
                          {"vc": _vc_part(outcomes, n, "up"), "amplitude": _amp_part(outcomes, n, "down")},
                          _two(f"a larger {n} raises the critical speed", f"a larger {n} lowers the amplitude")))

    # C6 Kx vs Cy ---------------------------------------------------------------------------
    ls = _res(outcomes, "linear_sensitivity")
    if ls is None:
        parts = {"elasticity": (None, f"not checked ({_why(outcomes, 'linear_sensitivity')})")}
    else:
        e = ls["elasticity"]
        ex, ec = e.get("Kx"), e.get("Cy")
        sx = ls["studies"]["Kx"]["range_kmh"]
        sc = ls["studies"]["Cy"]["range_kmh"]
        ok = ex is not None and ec is not None and abs(ex) > abs(ec)
        parts = {"elasticity": (ok, f"elasticity d ln Vc/d ln p: Kx {_f(ex, '+.3f')}, Cy {_f(ec, '+.3f')} "
                                    f"(ratio {_f(abs(ex / ec) if ec else None, '.1f')}); over the same factor range "
                                    f"Vc spans {_f(sx[0])}-{_f(sx[1])} km/h for Kx and {_f(sc[0])}-{_f(sc[1])} km/h "
                                    "for Cy",
                                    f"elasticity of Vc: Kx {_f(ex, '+.3f')}, Cy {_f(ec, '+.3f')}")}
    out.append(_claim("kx_vs_cy", "The critical speed is more sensitive to the yaw stiffness Kx than to the lateral "
                                  "damping Cy.", "Results (Figs 8, 10); Conclusion 2", parts))

    # C7 conicity ----------------------------------------------------------------------------
    out.append(_claim("conicity", "Increasing the wheel conicity lowers the critical speed and raises the hunting "
                                  "amplitude (Fig 11).", "Results, Fig 11",
                      {"vc": _vc_part(outcomes, "conicity", "down"), "amplitude": _amp_part(outcomes, "conicity", "up")},
                      _two("a larger conicity lowers the critical speed", "a larger conicity raises the amplitude")))
    if ls is None:
        parts = {"vc": (None, f"not checked ({_why(outcomes, 'linear_sensitivity')})")}
    else:
        e = {k: v for k, v in ls["elasticity"].items() if v is not None and math.isfinite(v)}
        top = max(e, key=lambda k: abs(e[k])) if e else None
        order = ", ".join(f"{k} {e[k]:+.3f}" for k in sorted(e, key=lambda k: -abs(e[k])))
        ok = top == "conicity"
        txt = f"elasticity of the linear Vc, largest first: {order}"
        head = f"largest Vc elasticity: {top} {e[top]:+.3f}" if top else "no elasticity"
        fe = _fold_elasticities(outcomes)
        if fe:
            el, rng = fe
            ftop = max(el, key=lambda k: abs(el[k]))
            txt += (f"; elasticity d ln V_nl/d ln p of the nonlinear Vc ({FOLD_METHOD}) over {rng}, largest first: "
                    + ", ".join(f"{k} {el[k]:+.3f}" for k in sorted(el, key=lambda k: -abs(el[k]))))
            head += f"; of V_nl (fold): {ftop} {el[ftop]:+.3f}"
            ok = ok and ftop == "conicity"
        parts = {"vc": (ok, txt, head)}
    amp_el = _amp_elasticities(outcomes)
    if amp_el is None:
        parts["amplitude"] = (None, f"amplitude sensitivity: not checked ({_why(outcomes, 'studies')})")
    # C7b names the hunting speed too: the linear elasticities above
    else:
        el, vref, label = amp_el
        top = max(el, key=lambda k: abs(el[k])) if el else None
        order = ", ".join(f"{k} {el[k]:+.3f}" for k in sorted(el, key=lambda k: -abs(el[k])))
        susp = {k: v for k, v in el.items() if k in ("Cy", "Ky", "Kx", "conicity")}
        top_s = max(susp, key=lambda k: abs(susp[k])) if susp else None
        note = ""
        if top != "conicity" and top_s == "conicity":
            note = (f" — conicity leads among the suspension/profile parameters (Cy, Ky, Kx, λ), but {top} moves the "
                    "amplitude more")
        parts["amplitude"] = (top == "conicity" if top else None,
                              f"elasticity d ln A/d ln p of the amplitude ({label}) at {_f(vref, '.0f')} km/h over "
                              f"the studied range, largest first: {order}{note}",
                              f"largest amplitude elasticity: {top} {el[top]:+.3f}" if top else "no elasticity")
    out.append(_claim("conicity_most_sensitive", "The hunting speed and amplitude are most sensitive to the wheel "
                                                 "conicity.", "Results, Fig 11", parts,
                      _two("the hunting speed is most sensitive to the conicity",
                           "the hunting amplitude is most sensitive to the conicity")))

    # C8 Fig 4 -------------------------------------------------------------------------------
    av = _res(outcomes, "averaging")
    if av is None:
        parts = {"fig4": (None, f"not checked ({_why(outcomes, 'averaging')})")}
    else:
        f4 = av["fig4"]
        err = f4.get("relative_amplitude_error")
        if err is None:
            parts = {"fig4": (None, f"not checked: {f4.get('message')}")}
        else:
            ok = abs(err) <= 0.05
            fa, fs = f4.get("frequency_avg_hz"), f4.get("frequency_sim_hz")
            parts = {"fig4": (ok, f"at {_f(f4['speed_kmh'])} km/h max|y| = {_f(1e3 * f4['max_abs_y_avg_m'], '.3f')} mm "
                                  f"(averaging) vs {_f(1e3 * f4['max_abs_y_sim_m'], '.3f')} mm ({f4['simulator']}), "
                                  f"error {_f(100 * err, '+.1f')} % (threshold 5 %); frequency {_f(fa, '.3f')} vs "
                                  f"{_f(fs, '.3f')} Hz",
                              f"max|y| {_f(1e3 * f4['max_abs_y_avg_m'], '.2f')} vs {_f(1e3 * f4['max_abs_y_sim_m'], '.2f')} mm "
                              f"at {_f(f4['speed_kmh'])} km/h (error {_f(100 * err, '+.1f')} %, threshold 5 %)")}
    out.append(_claim("fig4_averaging", "The averaging (Bogoliubov-Mitropolsky) limit cycle agrees with the "
                                        "numerical one (Fig 4).", "Sect. 3, Fig 4", parts))
    return out


def check_consistency(params, outcomes: dict) -> list[Claim]:
    """The report's own cross-checks (not statements of the survey), in the form of claims: the
    nonlinear critical speed of the located fold of cycles against the brute-force down-sweeps."""
    return [_claim("vnl_fold_vs_bruteforce", "The nonlinear critical speed from the located fold of cycles agrees "
                                             "with the brute-force down-sweeps within their speed step.",
                   "cross-check of this report: Fig 5, Figs 6-11",
                   {"fig5": _agree_fig5(outcomes), "studies": _agree_studies(outcomes)},
                   {"fig5": "the fold and the brute-force diagram (Fig 5) agree within its speed step",
                    "studies": "the fold and the brute-force studies (Figs 6-11) agree within their speed step "
                               "at every value"})]


def _fold_elasticities(outcomes):
    """({name: d ln V_nl / d ln p between the smallest and largest studied value}, factor range)
    from the fold study, or None when it did not run."""
    r = _res(outcomes, "fold_studies")
    if r is None:
        return None
    el, fs = {}, []
    for n in r.get("studies", {}):
        src = _fold_series(outcomes, n)
        pts = [(f, v) for f, v in src[1] if f > 0 and v is not None and v > 0] if src else []
        if len(pts) >= 2:
            (f0, v0), (f1, v1) = min(pts), max(pts)
            if f1 != f0:
                el[n] = math.log(v1 / v0) / math.log(f1 / f0)
                fs += [f0, f1]
    return (el, _factor_range(fs)) if el else None


def _compare(v_fold, v_bf, step, grid_step):
    """Where the fold lies against the brute-force down-sweep's lowest hunting speed v_bf and the
    step below it (None: hunting down to the lowest speed, v_bf only an upper bound):
    'bracket' (v_bf - step < v_fold <= v_bf, as expected), 'near' (above v_bf but by less than the
    step: the down-sweep still counted hunting just below the fold, where the vanished cycle's
    ghost decays slowly), 'bound' (below v_bf, which is only an upper bound), or 'disagree'."""
    if step is None:
        if v_fold <= v_bf:
            return "bound"
        return "near" if grid_step and v_fold < v_bf + grid_step else "disagree"
    if v_bf - step < v_fold <= v_bf:
        return "bracket"
    return "near" if v_bf < v_fold < v_bf + step else "disagree"


def _agree_fig5(outcomes):
    cont, bif = _res(outcomes, "continuation"), _res(outcomes, "bifurcation")
    if cont is None or bif is None:
        missing = "continuation" if cont is None else "bifurcation"
        return None, f"Fig 5: not checked ({_why(outcomes, missing)})"
    vf, vb = cont.get("nonlinear_critical_speed_kmh"), bif.get("nonlinear_critical_speed_kmh")
    if vf is None or vb is None:
        return None, (f"Fig 5: not checked (fold {_f(vf, '.3f')} km/h, brute force {_f(vb)} km/h)")
    lo = ((bif.get("summary") or {}).get("nonlinear_critical_interval_kmh") or [None])[0]
    step = vb - lo if lo is not None else None
    where = _compare(vf, vb, step, bif.get("speed_step_kmh"))
    txt = (f"Fig 5: the located fold of cycles at {vf:.3f} km/h; the brute-force down-sweep hunts down to "
           f"{vb:.1f} km/h " + (f"and not at {lo:.1f} km/h (step {step:g} km/h)" if step is not None
                                 else "(the lowest speed of its grid)"))
    txt += {"bracket": ": the fold lies in between", "near": f": the fold lies {vf - vb:+.3f} km/h above the "
            "down-sweep's last hunting speed, within the step (the slow decay next to a vanished cycle)",
            "bound": ": the fold lies below it", "disagree": ": they disagree"}[where]
    head = f"fold {vf:.3f} km/h, brute force {vb:.1f} km/h" + (f" (step {step:g} km/h)" if step is not None else "")
    return where != "disagree", txt, head


def _agree_studies(outcomes):
    fs, bs = _res(outcomes, "fold_studies"), _res(outcomes, "studies")
    if fs is None or bs is None:
        missing = "fold_studies" if fs is None else "studies"
        return None, f"Figs 6-11: not checked ({_why(outcomes, missing)})"
    count = {"bracket": 0, "near": 0, "bound": 0, "disagree": 0}
    near, bad, skipped, diffs, steps = [], [], [], [], set()
    for n, st in fs.get("studies", {}).items():
        for f, vf in zip(st["factors"], st["nonlinear_critical_speed_kmh"]):
            b = _bf_at(bs.get("studies", {}).get(n), f)
            if vf is None or b is None:
                skipped.append(f"{n} {_x(f)}")
                continue
            vb, step = b
            where = _compare(vf, vb, step, bs["studies"][n].get("resolution_kmh"))
            count[where] += 1
            diffs.append((abs(vf - vb), n, f))
            if step is not None:
                steps.add(round(step, 6))  # the grid's steps differ by rounding only
            if where == "near":
                near.append(f"{n} {_x(f)} (fold {vf:.3f}, brute force {vb:.1f} km/h: {vf - vb:+.3f} km/h)")
            elif where == "disagree":
                bad.append(f"{n} {_x(f)} (fold {vf:.3f}, brute force {vb:.1f} km/h, step "
                           f"{'—' if step is None else format(step, 'g')} km/h)")
    n = sum(count.values())
    if n == 0:
        return None, "Figs 6-11: not checked (no value with both a located fold and a brute-force value)"
    step_txt = "/".join(f"{x:g}" for x in sorted(steps)) or "—"
    big = max(diffs)
    txt = (f"Figs 6-11, {n} values: the located fold of cycles lies in (V_bf - step, V_bf] at {count['bracket']}, "
           "V_bf being the brute-force down-sweep's lowest hunting speed and step the step to the next lower speed of "
           f"its grid ({step_txt} km/h)")
    if near:
        txt += (f"; above V_bf by less than the step at {len(near)}, where the down-sweep still counted hunting just "
                "below the fold (the cycle that has vanished there decays slowly): " + ", ".join(near))
    if count["bound"]:
        txt += f"; below V_bf at {count['bound']}, where hunting survived down to the lowest speed of the grid"
    if bad:
        txt += f"; they disagree at {len(bad)}: " + ", ".join(bad)
    txt += f"; largest |V_fold - V_bf| {big[0]:.3f} km/h ({big[1]} {_x(big[2])})"
    if skipped:
        txt += "; not compared (no located fold or no brute-force value): " + ", ".join(skipped)
    head = (f"{n - len(bad)} of {n} values within the step ({step_txt} km/h); largest |V_fold - V_bf| "
            f"{big[0]:.2f} km/h")
    return not bad, txt, head


def claim_counts(claims) -> dict:
    """How many claims, and how many of their statements (parts), have each verdict (in the order
    of VERDICTS, verdicts that occur only): the one tally of summary.json, report.html and the
    command line."""
    def tally(verdicts: list):
        return {v: n for v in VERDICTS if (n := verdicts.count(v))}

    statements = [v for c in claims for v in (c.part_verdicts.values() if c.part_verdicts else [c.verdict])]
    return {"n_claims": len(claims), "claims": tally([c.verdict for c in claims]),
            "n_statements": len(statements), "statements": tally(statements)}


def _amp_elasticities(outcomes):
    r, label = None, None
    for stage, lab in NL_SOURCES:
        r, label = _res(outcomes, stage), lab
        if r is not None:
            break
    if r is None:
        return None
    el = {}
    for n, st in r.get("studies", {}).items():
        vals, amps = st["values"], st["amplitude_m"]
        pts = [(v, a) for v, a in zip(vals, amps) if a is not None and a > 0 and v > 0]
        if len(pts) >= 2:
            (v0, a0), (v1, a1) = min(pts), max(pts)
            if v1 != v0:
                el[n] = math.log(a1 / a0) / math.log(v1 / v0)
    return el, r.get("reference_speed_kmh"), label


def clearance_verdict(claims: list[Claim], outcomes: dict) -> str:
    """The paragraph on the survey's self-contradiction about the flange clearance."""
    res = {c.id: c for c in claims}
    nl = _nl_study(outcomes, "delta")
    if nl is None:
        return ("The survey contradicts itself on the flange clearance: its results (Fig 7) say a smaller clearance "
                "reduces the amplitude, its conclusion 1 that a larger gauge clearance does. This run could not "
                f"decide: {_why(outcomes, 'studies')}; {_why(outcomes, 'averaging_studies')}.")
    st, vref, label = nl
    rows = []
    for v, a in zip(st["values"], st["amplitude_m"]):
        if a is None:
            continue
        rows.append(f"δ = {v * 1e3:.2f} mm: max|y| = {a * 1e3:.2f} mm (flange penetration max|y| - δ = "
                    f"{(a - v) * 1e3:.2f} mm)" if a > 0 else f"δ = {v * 1e3:.2f} mm: no hunting")
    r, c = res.get("delta_results"), res.get("delta_conclusion")
    t = trend(st["values"], st["amplitude_m"], AMP_RESOLUTION)
    if t == "up":
        which = ("The model supports the results section (smaller clearance, smaller amplitude) and contradicts "
                 "conclusion 1")
    elif t == "down":
        which = ("The model supports conclusion 1 (larger clearance, smaller amplitude) and contradicts the results "
                 "section")
    else:
        which = f"The model supports neither statement (the amplitude {WORD.get(t, 'is undetermined')})"
    hunt = [(v, a) for v, a in zip(st["values"], st["amplitude_m"]) if a is not None and a > 0]
    why = ""
    if len(hunt) >= 2:
        ratios = [a / v for v, a in hunt]
        pen = [a - v for v, a in hunt]
        same = (pen[-1] - pen[0]) * (hunt[-1][0] - hunt[0][0]) > 0
        why = (" Why: the cycle crosses the dead zone and runs into the flange, so max|y| = δ + penetration. "
               "In the first-harmonic balance the dead zone enters only through δ/max|y| (its describing function "
               "is Kr·N(δ/A)), so at a fixed speed the ratio max|y|/δ is nearly fixed: here "
               + ", ".join(f"{r:.3f}" for r in ratios)
               + f". The penetration {'grows' if same else 'shrinks'} with δ as well ("
               + ", ".join(f"{q * 1e3:.2f}" for q in pen) + " mm), so the amplitude scales with the clearance; only "
               "the damper's nonlinear terms (C2-C4), which do not scale with δ, break the proportionality.")
    return (f"{which}: at {vref:.0f} km/h ({label}), " + "; ".join(rows) + "." + why
            + f" (Verdicts: results/Fig 7 — {r.verdict if r else 'n/a'}; conclusion 1 — {c.verdict if c else 'n/a'}.)")


# ---------------------------------------------------------------------------------------------
def key_numbers(params, outcomes: dict) -> dict:
    """The headline numbers with unit suffixes; None where the stage behind them is missing."""
    k = {
        "linear_critical_speed_kmh": None, "linear_critical_speed_ms": None, "hunting_frequency_hz": None,
        "hunting_wavelength_m": None, "linear_critical_speed_yang_ahmadian_kmh": None, "gyroscopic_shift_kmh": None,
        "hopf_type": None, "nonlinear_critical_speed_kmh": None, "nonlinear_critical_speed_bruteforce_kmh": None,
        "nonlinear_critical_speed_averaging_kmh": None, "grazing_speed_kmh": None, "onset_speed_bruteforce_kmh": None,
        "amplitude_m_at_kmh": {}, "continuation_amplitude_m_at_kmh": {}, "averaging_amplitude_m_at_kmh": {},
        "fig4_relative_amplitude_error": None,
    }
    lin = _res(outcomes, "linear")
    if lin:
        for name in ("linear_critical_speed_kmh", "linear_critical_speed_ms", "hunting_frequency_hz",
                     "hunting_wavelength_m", "linear_critical_speed_yang_ahmadian_kmh", "gyroscopic_shift_kmh"):
            k[name] = lin.get(name)
    av = _res(outcomes, "averaging")
    if av:
        k["hopf_type"] = av.get("hopf_type")
        k["nonlinear_critical_speed_averaging_kmh"] = av.get("nonlinear_critical_speed_kmh")
        k["averaging_amplitude_m_at_kmh"] = av.get("stable_amplitude_m_at_kmh", {})
        k["fig4_relative_amplitude_error"] = av["fig4"].get("relative_amplitude_error")
    bif = _res(outcomes, "bifurcation")
    if bif:
        k["nonlinear_critical_speed_bruteforce_kmh"] = bif.get("nonlinear_critical_speed_kmh")
        k["onset_speed_bruteforce_kmh"] = bif.get("onset_speed_kmh")
        k["amplitude_m_at_kmh"] = bif.get("amplitude_m_at_kmh", {})
    cont = _res(outcomes, "continuation")
    if cont:
        k["nonlinear_critical_speed_kmh"] = cont.get("nonlinear_critical_speed_kmh")
        k["grazing_speed_kmh"] = cont.get("grazing_speed_kmh")
        k["continuation_amplitude_m_at_kmh"] = cont.get("amplitude_m_at_kmh", {})
        if cont.get("hopf_type"):
            k["hopf_type"] = cont["hopf_type"]
    return k


__all__ = [
    "SUPPORTED", "CONTRADICTED", "NOT_CHECKED", "VERDICTS", "VC_NEGLIGIBLE", "VC_RESOLUTION", "AMP_RESOLUTION",
    "VC_TARGET_KMH", "VC_TOL_KMH", "Claim", "part_verdict", "verdict_of", "trend", "NL_SOURCES", "WORD",
    "check_claims", "check_consistency", "clearance_verdict", "key_numbers", "claim_counts", "FOLD_METHOD",
]
