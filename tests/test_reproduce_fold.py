"""The nonlinear trends of the reproduction (the survey's Figs 6-11) from the located fold of cycles:
the fold study's values against simulations on both sides of each fold and against the full
continued branch, and the claims built on them (method, resolution, fallback, the cross-check
with the brute-force down-sweeps)."""

from __future__ import annotations

import pytest

from railhopf.continuation import continue_hunting
from railhopf.report import ReproduceOptions, reproduce
from railhopf.report.claims import FOLD_METHOD, check_claims, check_consistency
from railhopf.report.engine import StageOutcome
from railhopf.report.stages import FOLD_RESOLUTION_KMH, grids
from railhopf.sweep import bifurcation_diagram

from helpers import survey

#: claim id and parameter of each nonlinear trend of the survey
TREND_CLAIMS = {"kr": "Kr", "delta_results": "delta", "cy_raises_vc": "Cy", "ky_raises_vc": "Ky",
                "kx_raises_vc": "Kx", "conicity": "conicity"}


@pytest.fixture(scope="module")
def fold_run(tmp_path_factory):
    """The quick grid's fold study (two values per parameter) and the linear study the claims need."""
    out = tmp_path_factory.mktemp("reproduce_fold")
    return reproduce(survey(), out, options=ReproduceOptions(quick=True, only=("linear_sensitivity", "fold_studies")))


def _fold(res):
    oc = res.outcome("fold_studies")
    assert oc.status == "computed", oc.reason
    return oc.result


def test_fold_study_is_confirmed_by_simulation(fold_run):
    """At every value the down-sweep from flange contact hunts 0.2 km/h above the located fold and
    dies 0.2 km/h below it (0.13 % of the speed: wide enough for the slow passage past the vanished
    cycle to end within the sweep's 60 s cap, which it does in 30-56 s at 0.1 km/h). For Cy the two
    brackets, [155.74, 156.14] and [157.12, 157.52] km/h, do not overlap, so the rise of the
    nonlinear critical speed with Cy follows from the simulations alone."""
    r = _fold(fold_run)
    assert r["method"] == FOLD_METHOD and r["n_located"] == r["n_values"] == 12
    p = survey()
    brackets = {}
    for n, st in r["studies"].items():
        for f, v, kind, status in zip(st["factors"], st["nonlinear_critical_speed_kmh"], st["kind"], st["status"]):
            assert status == "success" and kind == "fold", (n, f)
            d = bifurcation_diagram(p.replace(**{n: getattr(p, n) * f}), [(v + 0.2) / 3.6, (v - 0.2) / 3.6], "down",
                                    scheduler="serial")
            above, below = sorted(d.branch("down"), key=lambda q: -q.speed_ms)
            assert above.converged and above.hunting, (n, f, v)
            assert below.converged and not below.hunting, (n, f, v)
            brackets[(n, f)] = (v - 0.2, v + 0.2)
    assert brackets[("Cy", 0.75)][1] < brackets[("Cy", 1.33)][0]


@pytest.mark.parametrize("name,factor", [("Cy", 0.75), ("Cy", 1.33), ("Kx", 0.75)])
def test_fold_study_matches_the_full_branch(fold_run, name, factor):
    """The fold search (large steps, stops at the first fold) against the lowest point of the whole
    continued branch (default steps): the claimed resolution FOLD_RESOLUTION_KMH must hold."""
    st = _fold(fold_run)["studies"][name]
    v = st["nonlinear_critical_speed_kmh"][st["factors"].index(factor)]
    p = survey()
    br = continue_hunting(p.replace(**{name: getattr(p, name) * factor}), vmin=60 / 3.6, vmax=300 / 3.6)
    assert br.status.ok
    assert v == pytest.approx(br.nonlinear_critical_speed_kmh, abs=FOLD_RESOLUTION_KMH)


def test_trend_claims_come_from_the_fold(fold_run):
    """Each nonlinear trend names the fold as its method and resolution, shows the stage's values and
    decides with it; the Cy trend, which the 2 km/h brute-force step did not resolve, is resolved."""
    claims = {c.id: c for c in fold_run.claims}
    studies = _fold(fold_run)["studies"]
    for cid, n in TREND_CLAIMS.items():
        c = claims[cid]
        ev = c.evidence
        assert f"nonlinear Vc ({FOLD_METHOD}, located to {FOLD_RESOLUTION_KMH:g} km/h)" in ev
        v = studies[n]["nonlinear_critical_speed_kmh"]
        assert f"×0.75 → {v[0]:.3f}, ×1.33 → {v[1]:.3f} km/h" in ev
        assert "change not resolved" not in ev
        assert c.parts["vc"] is True, (cid, ev)
        assert "V_nl (fold)" in c.headlines["vc"]
    # the fold rises with Cy by 1.38 km/h (0.88 %), well above the 0.2 % direction threshold
    assert "(rises; spread 0.88 %)" in claims["cy_raises_vc"].evidence


def _outcome(name, result):
    return StageOutcome(name, name, "computed", "", result, (), "k", 0.0)


def _brute_force(fold_result, values_kmh, step=2.0):
    """A brute-force studies result at the fold study's factors with the given V_nl per parameter."""
    return {"reference_speed_kmh": 200.0, "studies": {
        n: {"values": st["values"], "factors": st["factors"], "amplitude_m": [0.013] * len(st["factors"]),
            "nonlinear_critical_speed_kmh": values_kmh[n],
            "nonlinear_critical_resolution_kmh": [step] * len(st["factors"]), "resolution_kmh": step} for n, st in fold_result["studies"].items()}}


def test_brute_force_is_shown_beside_the_fold_and_cross_checked(fold_run):
    """With a brute-force study whose 2 km/h step hides the Cy change, the fold still decides, the
    brute force is shown for comparison (without 'change not resolved'), and the cross-check
    classifies each value against the down-sweep's bracket."""
    fold = _fold(fold_run)
    lin = fold_run.outcome("linear_sensitivity")
    bf_vals = {n: [2.0 * int(v // 2.0) + 2.0 for v in st["nonlinear_critical_speed_kmh"]]  # the grid speed above
               for n, st in fold["studies"].items()}
    bf_vals["Cy"] = [158.0, 158.0]  # the first grid speed above 155.94 would be 156: one value in the wrong bracket
    outcomes = {"linear_sensitivity": lin, "fold_studies": _outcome("fold_studies", fold),
                "studies": _outcome("studies", _brute_force(fold, bf_vals))}
    cy = {c.id: c for c in check_claims(survey(), outcomes)}["cy_raises_vc"]
    assert cy.parts["vc"] is True and "change not resolved" not in cy.evidence
    assert "nonlinear Vc (brute force, step 2 km/h, for comparison) ×0.75 → 158.0, ×1.33 → 158.0 km/h " \
           "(the change is below its 2 km/h step)" in cy.evidence
    x, = check_consistency(survey(), outcomes)
    # Cy x0.75: fold 155.94 against V_bf 158 and a 2 km/h step: outside (156, 158], more than a step away
    assert x.parts["studies"] is False and "they disagree at 1: Cy ×0.75" in x.evidence
    assert x.parts["fig5"] is None  # no continuation or bifurcation stage in this run
    bf_vals["Cy"] = [156.0, 158.0]
    outcomes["studies"] = _outcome("studies", _brute_force(fold, bf_vals))
    x, = check_consistency(survey(), outcomes)
    assert x.parts["studies"] is True and "lies in (V_bf - step, V_bf] at 12" in x.evidence
    # a down-sweep that still hunts 0.01 km/h below the fold (Kx x0.75 at 140 km/h in the full run)
    kx = fold["studies"]["Kx"]["nonlinear_critical_speed_kmh"][0]
    bf_vals["Kx"] = [kx - 0.01, bf_vals["Kx"][1]]
    outcomes["studies"] = _outcome("studies", _brute_force(fold, bf_vals))
    x, = check_consistency(survey(), outcomes)
    assert x.parts["studies"] is True and "above V_bf by less than the step at 1" in x.evidence
    # without the fold study the brute force decides again and says what its step cannot resolve
    del outcomes["fold_studies"]
    bf_vals["Cy"] = [158.0, 158.0]
    outcomes["studies"] = _outcome("studies", _brute_force(fold, bf_vals))
    cy = {c.id: c for c in check_claims(survey(), outcomes)}["cy_raises_vc"]
    assert "change not resolved" in cy.evidence and FOLD_METHOD not in cy.evidence


def test_a_value_without_a_located_fold_falls_back_with_its_status(fold_run):
    """A value whose fold was not located keeps no number; the claim names its status and uses the
    brute-force value there, with that study's step as the resolution of the trend. A supercritical
    value (V_nl = the Hopf speed) is said to be one."""
    import copy

    fold = copy.deepcopy(_fold(fold_run))
    st = fold["studies"]["Ky"]
    st["nonlinear_critical_speed_kmh"][0] = None
    st["status"][0] = "not_found"
    st["reason"][0] = "no fold of cycles before the search ended"
    kx = fold["studies"]["Kx"]
    kx["kind"][1], kx["hopf_type"][1] = "hopf", "supercritical"
    bf_vals = {n: [150.0, 170.0] for n in fold["studies"]}
    outcomes = {"linear_sensitivity": fold_run.outcome("linear_sensitivity"),
                "fold_studies": _outcome("fold_studies", fold),
                "studies": _outcome("studies", _brute_force(fold, bf_vals))}
    claims = {c.id: c for c in check_claims(survey(), outcomes)}
    ev = claims["ky_raises_vc"].evidence
    assert "×0.75: fold not located (not_found: no fold of cycles before the search ended); the brute-force " \
           "150.0 km/h (step 2 km/h) is used instead" in ev
    assert f"nonlinear Vc ({FOLD_METHOD}, located to {FOLD_RESOLUTION_KMH:g} km/h; resolution 2 km/h with the " \
           "brute-force values) ×0.75 → 150.000, ×1.33 → " in ev
    assert claims["ky_raises_vc"].parts["vc"] is True  # 150 -> 162.48 km/h still rises beyond the 2 km/h step
    kx_ev = claims["kx_raises_vc"].evidence
    assert "×1.33: no fold below the supercritical Hopf point, V_nl is the Hopf speed" in kx_ev
    x, = check_consistency(survey(), outcomes)
    assert "not compared (no located fold or no brute-force value): Ky ×0.75" in x.evidence


def test_fold_study_takes_the_brute_force_values():
    for quick in (False, True):
        g = grids(quick)
        assert g["fold_studies"]["factors"] == g["studies"]["factors"]
        assert g["fold_studies"]["parameters"] == g["studies"]["parameters"]
