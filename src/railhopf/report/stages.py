"""The stages of ``railhopf reproduce`` and their grids (full and ``--quick``).

Each stage reads ``ctx.params`` / ``ctx.options`` / ``ctx.need(upstream)``, writes its CSV and
figures through ``ctx`` and returns a JSON-able dict. It calls only the public API of the
analysis modules; a module that is not there yet makes the stage *not available*.
"""

from __future__ import annotations

import math

import numpy as np

from .._aliases import with_new_keys
from ..units import kmh_to_ms, ms_to_kmh
from .engine import Stage, StageContext, StageUnavailable

#: the parameters of the survey's Figs 6-11, in figure order
STUDY_PARAMS = ("Kr", "delta", "Cy", "Ky", "Kx", "conicity")
FIGURE_OF = {"Kr": 6, "delta": 7, "Cy": 8, "Ky": 9, "Kx": 10, "conicity": 11}


#: the method of the fold study, as the claims name it
FOLD_METHOD = "fold of cycles (continuation)"
#: the accuracy claimed for a located fold [km/h]. On survey2012 (Cy x1 and x1.33, Kx x0.75,
#: conicity x1.33) the fold search agrees with the fold on the full continued branch to 4e-10
#: km/h and with a search at 100 times tighter integrator and Newton tolerances to 3e-9 km/h:
#: 1e-6 km/h bounds both with a margin of 300 (tests/test_reproduce_fold.py checks the values
#: against simulations on both sides of each fold)
FOLD_RESOLUTION_KMH = 1e-6

#: the small UQ of V_nl of the report: typical tolerances (the percentages apply to the preset)
UQ_STAGE = {"vmin_kmh": 60.0, "vmax_kmh": 300.0, "tolerance_pct": 10.0, "parameters": ["Kx", "Ky", "Cy", "C1"],
            "conicity": [0.18, 0.22], "method": "pce", "n_samples": 64, "seed": 0, "operating_speed_kmh": 150.0}


def _rng(start: float, stop: float, step: float) -> list:
    """start, start+step, ..., stop (included), rounded so the grid prints and hashes cleanly."""
    n = int(round((stop - start) / step)) + 1
    return [round(start + k * step, 9) for k in range(n)]


def grids(quick: bool) -> dict:
    """Options of every stage. Full grids keep the whole run under 5 min on 2 cores."""
    full = {
        "linear": {"speeds_kmh": _rng(20.0, 300.0, 2.0), "vmax_ms": 200.0},
        "linear_sensitivity": {
            "parameters": list(STUDY_PARAMS),
            "factors": list(np.round(np.geomspace(0.5, 2.0, 13), 6)),
            "log_step": 0.01,  # central difference in ln p for the elasticity
        },
        "linear_map": {"name1": "Kx", "factors1": list(np.round(np.geomspace(0.33, 3.0, 61), 6)),
                       "name2": "conicity", "values2": list(np.round(np.linspace(0.05, 0.40, 61), 6))},
        "averaging": {"speeds_kmh": _rng(100.0, 300.0, 2.0), "fig4_speed_factor": 1.10,
                      "duration_s": 20.0, "amplitude_speeds_kmh": [150.0, 180.0, 220.0]},
        "averaging_studies": {"parameters": list(STUDY_PARAMS), "factors": [0.75, 0.87, 1.0, 1.15, 1.33],
                              "reference_speed_kmh": 200.0},
        "bifurcation": {"speeds_kmh": _rng(100.0, 262.0, 2.0),
                        "amplitude_speeds_kmh": [150.0, 180.0, 220.0]},
        "studies": {"parameters": list(STUDY_PARAMS), "factors": [0.75, 0.87, 1.0, 1.15, 1.33],
                    "speeds_kmh": _rng(100.0, 260.0, 2.0), "reference_speed_kmh": 200.0},
        "continuation": {"vmin_kmh": 60.0, "vmax_kmh": 300.0, "amplitude_speeds_kmh": [150.0, 180.0, 220.0]},
        "comparison": {"speeds_kmh": _rng(100.0, 262.0, 2.0)},
        "stability_map": {"name": "Kx", "factors": list(np.round(np.geomspace(0.5, 2.0, 17), 6)),
                          "vmin_kmh": 60.0, "vmax_kmh": 400.0},
        "sensitivity_uq": dict(UQ_STAGE),
    }
    if not quick:
        return _with_fold_studies(full)
    q = {
        "linear": {"speeds_kmh": _rng(40.0, 300.0, 20.0), "vmax_ms": 200.0},
        "linear_sensitivity": {"parameters": list(STUDY_PARAMS), "factors": [0.5, 1.0, 2.0], "log_step": 0.01},
        "linear_map": {"name1": "Kx", "factors1": [0.5, 1.0, 2.0], "name2": "conicity", "values2": [0.1, 0.2, 0.3]},
        "averaging": {"speeds_kmh": _rng(100.0, 300.0, 20.0), "fig4_speed_factor": 1.10,
                      "duration_s": 8.0, "amplitude_speeds_kmh": [150.0, 180.0, 220.0]},
        "averaging_studies": {"parameters": list(STUDY_PARAMS), "factors": [0.75, 1.33],
                              "reference_speed_kmh": 200.0},
        "bifurcation": {"speeds_kmh": _rng(120.0, 240.0, 20.0),
                        "amplitude_speeds_kmh": [180.0, 220.0]},
        "studies": {"parameters": list(STUDY_PARAMS), "factors": [0.75, 1.33],
                    "speeds_kmh": [140.0, 200.0, 240.0], "reference_speed_kmh": 200.0},
        "continuation": {"vmin_kmh": 60.0, "vmax_kmh": 300.0, "amplitude_speeds_kmh": [150.0, 180.0, 220.0]},
        "comparison": {"speeds_kmh": _rng(100.0, 262.0, 20.0)},
        "stability_map": {"name": "Kx", "factors": [0.75, 1.33], "vmin_kmh": 60.0, "vmax_kmh": 400.0},
        "sensitivity_uq": dict(UQ_STAGE, method="lhs", n_samples=12),
    }
    return _with_fold_studies(q)


def _with_fold_studies(g: dict) -> dict:
    """The fold study takes the values of the brute-force studies, so that the two methods can be
    compared value by value, and the speed range of the continuation stage."""
    g["fold_studies"] = {"parameters": list(g["studies"]["parameters"]), "factors": list(g["studies"]["factors"]),
                         "vmin_kmh": g["continuation"]["vmin_kmh"], "vmax_kmh": g["continuation"]["vmax_kmh"]}
    return g


def _figure(ctx: StageContext, name: str, make, caption: str, data: str | None = None) -> str | None:
    """Draw and save a figure; a plotting failure is recorded, it does not lose the numbers."""
    try:
        fig = make()
    except Exception as exc:  # noqa: BLE001 - a figure that cannot be drawn must not lose the stage's numbers
        ctx.files.append({"path": "", "kind": "missing-figure", "caption": f"{caption} — not drawn: "
                          f"{type(exc).__name__}: {exc}", "data": data})
        return None
    return ctx.figure(name, fig, caption, data)


# ---------------------------------------------------------------------------------------------
def stage_linear(ctx: StageContext) -> dict:
    """Linear critical speed with and without the gyroscopic term; root locus."""
    from .. import linear
    from .figures import spectral_abscissa_plot

    p = ctx.params
    vmax = float(ctx.options["vmax_ms"])
    res = {}
    crit = {}
    curves = {}
    speeds_kmh = np.asarray(ctx.options["speeds_kmh"], float)
    speeds = kmh_to_ms(speeds_kmh)
    eig = {}
    for k, variant in enumerate(("gyroscopic", "yang-ahmadian")):
        pv = p.with_variant(variant)
        r = linear.critical_speed(pv, vmax=vmax)
        res[variant] = {
            "status": r.status.code, "message": r.message, "critical_speed_kmh": r.critical_speed_kmh,
            "critical_speed_ms": r.critical_speed_ms, "frequency_hz": r.frequency_hz, "wavelength_m": r.wavelength_m,
            "kind": r.kind, "eigenvector_abs": np.abs(r.eigenvector),
        }
        crit[variant] = r.critical_speed_kmh
        eig[variant] = linear.eigen(pv, speeds)
        curves[variant] = eig[variant].max_real_part
        ctx.progress(k + 1, 3)
    rows = [{"speed_kmh": float(v), "max_real_gyroscopic_per_s": float(a), "max_real_yang_ahmadian_per_s": float(b)}
            for v, a, b in zip(speeds_kmh, curves["gyroscopic"], curves["yang-ahmadian"])]
    data = ctx.csv("linear_spectral_abscissa", rows, "largest real part of the eigenvalues vs speed, both variants")
    eig_rows = eig[p.variant].rows()
    data_rl = ctx.csv("linear_root_locus", eig_rows, f"eigenvalues of A(V) vs speed ({p.variant})")
    g, ya = res["gyroscopic"], res["yang-ahmadian"]
    _figure(ctx, "linear_stability", lambda: spectral_abscissa_plot(speeds_kmh, curves, crit),
            f"Largest real part of the eigenvalues vs speed: Vc = {g['critical_speed_kmh']:.1f} km/h with the "
            f"gyroscopic term, {ya['critical_speed_kmh']:.1f} km/h without it (Yang-Ahmadian).", data)
    _figure(ctx, "root_locus", lambda: eig[p.variant].plot(),
            f"Root locus of the linearised wheelset, {speeds_kmh[0]:.0f}-{speeds_kmh[-1]:.0f} km/h ({p.variant}).",
            data_rl)
    ctx.progress(3, 3)
    base = res[p.variant]
    return {
        "variant": p.variant,
        "variants": res,
        "linear_critical_speed_kmh": base["critical_speed_kmh"],
        "linear_critical_speed_ms": base["critical_speed_ms"],
        "hunting_frequency_hz": base["frequency_hz"],
        "hunting_wavelength_m": base["wavelength_m"],
        "linear_critical_speed_gyroscopic_kmh": g["critical_speed_kmh"],
        "linear_critical_speed_yang_ahmadian_kmh": ya["critical_speed_kmh"],
        "gyroscopic_shift_kmh": g["critical_speed_kmh"] - ya["critical_speed_kmh"],
        "status": base["status"],
        "message": base["message"],
    }


def stage_linear_sensitivity(ctx: StageContext) -> dict:
    """Linear critical speed over a factor grid of each studied parameter, and its elasticity."""
    from .. import linear
    from .figures import elasticity_plot, linear_sensitivity_plot

    p = ctx.params
    names = ctx.options["parameters"]
    factors = [float(f) for f in ctx.options["factors"]]
    h = float(ctx.options["log_step"])
    vc0 = linear.critical_speed(p)
    if not vc0.status.ok:
        raise StageUnavailable(f"no linear critical speed for the base parameters ({vc0.message})")
    rows, elasticity, per = [], {}, {}
    for k, n in enumerate(names):
        p0 = float(getattr(p, n))
        vals = []
        for f in factors:
            r = linear.critical_speed(p.replace(**{n: p0 * f}))
            vals.append(r.critical_speed_kmh if r.status.ok else float("nan"))
            rows.append({"parameter": n, "factor": f, "value": p0 * f, "critical_speed_kmh": vals[-1],
                         "frequency_hz": r.frequency_hz, "status": r.status.code})
        if p0 > 0:
            up = linear.critical_speed(p.replace(**{n: p0 * math.exp(h)}))
            dn = linear.critical_speed(p.replace(**{n: p0 * math.exp(-h)}))
            e = (math.log(up.critical_speed_ms) - math.log(dn.critical_speed_ms)) / (2 * h) \
                if up.status.ok and dn.status.ok else float("nan")
        else:
            e = float("nan")
        elasticity[n] = e
        per[n] = {"base_value": p0, "factors": factors, "critical_speed_kmh": vals,
                  "range_kmh": [float(np.nanmin(vals)), float(np.nanmax(vals))] if np.isfinite(vals).any() else None}
        ctx.progress(k + 1, len(names) + 1)
    data = ctx.csv("linear_sensitivity", rows, "linear critical speed for each studied parameter value")
    _figure(ctx, "linear_sensitivity", lambda: linear_sensitivity_plot(rows, vc0.critical_speed_kmh),
            f"Linear critical speed vs each parameter scaled by {factors[0]:g}-{factors[-1]:g} (Kr and δ act only "
            "outside the dead zone, so their curves are flat).", data)
    erows = [{"parameter": n, "elasticity": e} for n, e in elasticity.items()]
    data_e = ctx.csv("linear_elasticity", erows, "elasticity d ln Vc / d ln p at the preset")
    _figure(ctx, "linear_elasticity", lambda: elasticity_plot(elasticity),
            "Elasticity d ln Vc / d ln p of the linear critical speed at the preset values.", data_e)
    ctx.progress(1, 1)
    return {"base_critical_speed_kmh": vc0.critical_speed_kmh, "elasticity": elasticity, "studies": per,
            "log_step": h}


def stage_linear_map(ctx: StageContext) -> dict:
    """Two-parameter map of the linear critical speed."""
    from .. import linear

    p = ctx.params
    o = ctx.options
    n1, n2 = o["name1"], o["name2"]
    v1 = np.asarray(o["factors1"], float) * float(getattr(p, n1))
    v2 = np.asarray(o["values2"], float)
    m = linear.critical_speed_map(p, n1, v1, n2, v2)
    data = ctx.csv("linear_map", m.rows(), f"linear critical speed over ({n1}, {n2})")
    _figure(ctx, "linear_map", lambda: m.plot(),
            f"Two-parameter stability map: linear critical speed over {n1} and {n2} (the centred run is stable "
            "below the surface).", data)
    vc = m.critical_speed_kmh
    return {"name1": n1, "name2": n2, "values1": v1, "values2": v2, "shape": list(vc.shape),
            "min_kmh": float(np.nanmin(vc)), "max_kmh": float(np.nanmax(vc)),
            "n_without_critical_speed": int(np.isnan(vc).sum()), "status": m.status.code}


def stage_averaging(ctx: StageContext) -> dict:
    """Bogoliubov-Mitropolsky amplitude curve and the survey's Fig 4 (averaging vs simulation)."""
    from .. import averaging as A

    lin = ctx.need("linear")
    p = ctx.params
    o = ctx.options
    speeds_kmh = np.asarray(o["speeds_kmh"], float)
    crit = A.hopf_criteria(p)
    curve = A.amplitude_curve(p, kmh_to_ms(speeds_kmh))
    ctx.progress(1, 3)
    rows = curve.rows()
    data = ctx.csv("averaging_amplitude", rows, "averaging limit cycles (one row per root) vs speed")
    _figure(ctx, "averaging_amplitude", lambda: curve.plot(),
            f"Amplitude of the limit cycles from averaging ({crit.hopf_type} Hopf bifurcation; stable and "
            "unstable branches).", data)
    v4 = float(o["fig4_speed_factor"]) * lin["linear_critical_speed_ms"]
    cmp_ = A.compare_with_simulation(p, v4, duration=float(o["duration_s"]))
    ctx.progress(2, 3)
    rows4 = []
    for t, x in zip(cmp_.t_s, cmp_.x_avg):
        rows4.append({"source": "averaging", "t_s": float(t), "y_m": float(x[0]), "yd_ms": float(x[1]),
                      "psi_rad": float(x[2]), "psid_rads": float(x[3])})
    for t, x in zip(cmp_.t_sim_s, cmp_.x_sim):
        rows4.append({"source": "simulation", "t_s": float(t), "y_m": float(x[0]), "yd_ms": float(x[1]),
                      "psi_rad": float(x[2]), "psid_rads": float(x[3])})
    data4 = ctx.csv("fig4_limit_cycle", rows4, "one period of the averaging and the simulated limit cycle")
    _figure(ctx, "fig4_limit_cycle", lambda: cmp_.plot(),
            f"The survey's Fig 4: averaging (symbols) vs numerical (line) limit cycle at {ms_to_kmh(v4):.1f} km/h "
            f"({cmp_.simulator}).", data4)
    amps = {}
    for vk in o["amplitude_speeds_kmh"]:
        r = A.limit_cycles(p, kmh_to_ms(vk))
        stable = [c.max_abs_y_m for c in r.amplitudes if c.stable]
        amps[f"{vk:g}"] = max(stable) if stable else 0.0
    ctx.progress(3, 3)
    cd = crit.to_dict()
    return {
        "hopf_type": crit.hopf_type,
        "criteria": cd,
        "nonlinear_critical_speed_kmh": cd.get("nonlinear_critical_speed_kmh"),
        "fig4": {"speed_kmh": ms_to_kmh(v4), "status": cmp_.status.code, "message": cmp_.message,
                 "max_abs_y_avg_m": cmp_.max_abs_y_avg_m, "max_abs_y_sim_m": cmp_.max_abs_y_sim_m,
                 "relative_amplitude_error": cmp_.relative_amplitude_error if cmp_.status.ok else None,
                 "frequency_avg_hz": cmp_.frequency_avg_hz, "frequency_sim_hz": cmp_.frequency_sim_hz,
                 "simulator": cmp_.simulator},
        "stable_amplitude_m_at_kmh": amps,
        "n_points": len(rows),
    }


def stage_averaging_studies(ctx: StageContext) -> dict:
    """Figs 6-11 by averaging: stable cycle amplitude at the reference speed and the averaging
    nonlinear critical speed for each value of each studied parameter (a fast, first-order
    counterpart of the brute-force studies)."""
    from .. import averaging as A

    p = ctx.params
    o = ctx.options
    names = list(o["parameters"])
    factors = [float(f) for f in o["factors"]]
    vref = kmh_to_ms(float(o["reference_speed_kmh"]))
    out, rows = {}, []
    for k, n in enumerate(names):
        p0 = float(getattr(p, n))
        vals, amps, vnl, lin = [], [], [], []
        for f in factors:
            q = p.replace(**{n: p0 * f})
            crit = A.hopf_criteria(q).to_dict()
            r = A.limit_cycles(q, vref)
            stable = [c.max_abs_y_m for c in r.amplitudes if c.stable]
            a = max(stable) if stable else 0.0
            vals.append(p0 * f)
            amps.append(a)
            vnl.append(crit.get("nonlinear_critical_speed_kmh"))
            lin.append(crit.get("critical_speed_kmh"))
            rows.append({"parameter": n, "factor": f, "value": p0 * f, "reference_speed_kmh": ms_to_kmh(vref),
                         "stable_amplitude_m": a, "n_cycles": len(r.amplitudes),
                         "nonlinear_critical_speed_kmh": vnl[-1], "linear_critical_speed_kmh": lin[-1],
                         "hopf_type": crit.get("hopf_type")})
        out[n] = {"values": vals, "factors": factors, "amplitude_m": amps, "nonlinear_critical_speed_kmh": vnl,
                  "linear_critical_speed_kmh": lin, "resolution_kmh": 0.0}
        ctx.progress(k + 1, len(names))
    data = ctx.csv("averaging_studies", rows,
                   "averaging: stable amplitude at the reference speed and nonlinear Vc per value")
    from .figures import study_summary_plot

    _figure(ctx, "averaging_studies", lambda: study_summary_plot(out, ms_to_kmh(vref), "averaging"),
            f"The survey's Figs 6-11 by averaging: amplitude of the stable hunting cycle at {ms_to_kmh(vref):.0f} km/h "
            "and the averaging nonlinear critical speed, for each parameter scaled by "
            + ", ".join(f"{f:g}" for f in factors) + ".", data)
    return {"reference_speed_kmh": ms_to_kmh(vref), "studies": out, "method": "averaging (first order)"}


# ---------------------------------------------------------------------------------------------
def _nan_none(x):
    return None if x is None or not np.isfinite(x) else float(x)


def stage_bifurcation(ctx: StageContext) -> dict:
    """The survey's Fig 5: brute-force bifurcation diagram, up-sweep and down-sweep."""
    from ..sweep import bifurcation_diagram

    p = ctx.params
    o = ctx.options
    speeds_kmh = np.asarray(o["speeds_kmh"], float)
    d = bifurcation_diagram(p, kmh_to_ms(speeds_kmh), "both", progress=ctx.progress, scheduler=ctx.runner())
    rows = d.rows()
    data = ctx.csv("fig5_bifurcation", rows, "brute-force diagram: one row per speed and sweep direction")
    s = d.summary()
    _figure(ctx, "fig5_bifurcation", lambda: d.plot(),
            f"The survey's Fig 5: brute-force bifurcation diagram (up-sweep from a 1 mm disturbance, down-sweep from "
            f"flange contact): hunting starts at {_fmt(s['hunting_onset_kmh'])} km/h and survives down to "
            f"{_fmt(s['nonlinear_critical_speed_kmh'])} km/h.", data)
    amps = {}
    for v in o["amplitude_speeds_kmh"]:
        q = d.point(kmh_to_ms(v), "down")
        # 0 = no hunting (the motion decays to the centred run; its residual max|y| is not an amplitude)
        amps[f"{q.speed_kmh:g}"] = (q.max_abs_lateral_m if q.hunting else 0.0) if q.converged and q.status.ok else None
    return {
        "status": d.status.code, "message": d.message, "summary": s,
        "onset_speed_kmh": s["hunting_onset_kmh"], "nonlinear_critical_speed_kmh": s["nonlinear_critical_speed_kmh"],
        "linear_critical_speed_kmh": s["linear_critical_speed_kmh"], "subcritical": s["subcritical"],
        "speed_step_kmh": float(np.min(np.diff(speeds_kmh))) if speeds_kmh.size > 1 else None,
        "amplitude_m_at_kmh": amps,
        "points": [{k: r[k] for k in ("speed_kmh", "direction", "max_abs_lateral_m", "hunting", "converged")} for r in rows],
        "stats": d.stats,
    }


def _fmt(x, spec=".1f"):
    return "—" if x is None or not np.isfinite(x) else format(x, spec)


def stage_studies(ctx: StageContext) -> dict:
    """The survey's Figs 6-11: one brute-force diagram per value of Kr, delta, Cy, Ky, Kx, conicity."""
    from ..studies import parameter_study
    from .figures import study_overlay_plot

    p = ctx.params
    o = ctx.options
    names = list(o["parameters"])
    factors = [float(f) for f in o["factors"]]
    speeds = kmh_to_ms(np.asarray(o["speeds_kmh"], float))
    vref = kmh_to_ms(float(o["reference_speed_kmh"]))
    out = {}
    for k, n in enumerate(names):
        p0 = float(getattr(p, n))
        vals = [p0 * f for f in factors]

        def prog(done, total, k=k):
            ctx.progress(k + (done / total if total else 0.0), len(names))

        st = parameter_study(p, n, vals, speeds, reference_speed=vref, progress=prog, scheduler=ctx.runner())
        table = st.table()
        data = ctx.csv(f"fig{FIGURE_OF.get(n, 0)}_study_{n}", st.rows(),
                       f"brute-force diagrams for {n} = " + ", ".join(f"{v:.4g}" for v in vals))
        ctx.csv(f"fig{FIGURE_OF.get(n, 0)}_study_{n}_table", table, f"summary per value of {n}")
        curves = []
        for v, dg in zip(vals, st.diagrams):
            down = dg.branch("down")
            curves.append({"label": f"{n} = {v:.4g}", "speeds_kmh": [q.speed_kmh for q in down],
                           "amplitude_m": [q.max_abs_lateral_m if q.converged else float("nan") for q in down]})
        amp = [(r["amplitude_at_reference_m"] if r["hunting_at_reference"] else 0.0)
               if r["amplitude_at_reference_m"] is not None else None for r in table]
        _figure(ctx, f"fig{FIGURE_OF.get(n, 0)}_study_{n}", lambda curves=curves, n=n: study_overlay_plot(n, curves),
                (f"The survey's Fig {FIGURE_OF[n]}: effect" if n in FIGURE_OF else "Effect") + f" of {n} (× "
                + ", ".join(f"{f:g}" for f in factors) + ") on the hunting amplitude (down-sweeps); at "
                + f"{ms_to_kmh(vref):.0f} km/h max|y| = "
                + ", ".join(_fmt(a * 1e3 if a is not None else None, ".2f") for a in amp) + " mm.", data)
        out[n] = {
            "values": vals, "factors": factors, "amplitude_m": amp,
            "nonlinear_critical_speed_kmh": [r["nonlinear_critical_speed_kmh"] for r in table],
            # the step down to the first speed without hunting; None: hunting down to the lowest speed
            "nonlinear_critical_resolution_kmh": [r["nonlinear_critical_resolution_kmh"] for r in table],
            "onset_speed_kmh": [r["hunting_onset_kmh"] for r in table],
            "linear_critical_speed_kmh": [r["linear_critical_speed_kmh"] for r in table],
            "resolution_kmh": float(np.max(np.diff(np.sort(ms_to_kmh(speeds))))) if len(speeds) > 1 else None,
            "status": st.status.code, "message": st.message,
        }
    from .figures import study_summary_plot

    _figure(ctx, "studies_summary", lambda: study_summary_plot(out, ms_to_kmh(vref), "brute force"),
            f"Summary of the survey's Figs 6-11 (brute force): hunting amplitude at {ms_to_kmh(vref):.0f} km/h on the "
            "down-sweep and the lowest speed down to which hunting survives, for each parameter scaled by "
            + ", ".join(f"{f:g}" for f in factors) + ".", None)
    ctx.progress(1, 1)
    return {"reference_speed_kmh": ms_to_kmh(vref), "studies": out, "method": "brute force (down-sweep)"}


def stage_fold_studies(ctx: StageContext) -> dict:
    """Figs 6-11 by continuation: for each value of each studied parameter, the nonlinear critical
    speed as the located fold of the branch of cycles from the Hopf point
    (``railhopf.continuation.nonlinear_critical_speed``), not a stepped speed. A value without a
    located fold keeps its status and reason and no number: the claims then say so and use the
    brute-force value instead. A supercritical Hopf point whose cycles do not fold back below it
    has V_nl = the Hopf speed (kind 'hopf'), which is what is recorded."""
    from ..continuation import nonlinear_critical_speed
    from .figures import fold_study_plot

    p = ctx.params
    o = ctx.options
    names = list(o["parameters"])
    factors = [float(f) for f in o["factors"]]
    vmin, vmax = kmh_to_ms(float(o["vmin_kmh"])), kmh_to_ms(float(o["vmax_kmh"]))
    out, rows = {}, []
    for k, n in enumerate(names):
        p0 = float(getattr(p, n))
        st = {"values": [], "factors": factors, "nonlinear_critical_speed_kmh": [], "kind": [], "status": [],
              "reason": [], "hopf_speed_kmh": [], "hopf_type": [], "grazing_speed_kmh": [], "fold_max_abs_lateral_m": [],
              "time_s": []}
        for f in factors:
            r = nonlinear_critical_speed(p.replace(**{n: p0 * f}), vmin=vmin, vmax=vmax)
            row = {"parameter": n, "factor": f, "value": p0 * f,
                   "nonlinear_critical_speed_kmh": r.speed_kmh if r.status.ok else None,
                   "kind": r.kind, "status": r.status.code, "reason": r.reason,
                   "hopf_speed_kmh": _nan_none(r.hopf_speed_kmh), "hopf_type": r.hopf_type,
                   "grazing_speed_kmh": _nan_none(ms_to_kmh(r.grazing_speed_ms)),
                   "fold_max_abs_lateral_m": _nan_none(r.max_abs_lateral_m), "time_s": r.stats.get("time_s")}
            rows.append(row)
            st["values"].append(p0 * f)
            for key in ("nonlinear_critical_speed_kmh", "kind", "status", "reason", "hopf_speed_kmh", "hopf_type",
                        "grazing_speed_kmh", "fold_max_abs_lateral_m", "time_s"):
                st[key].append(row[key])
        st["resolution_kmh"] = FOLD_RESOLUTION_KMH
        st["n_located"] = sum(v is not None for v in st["nonlinear_critical_speed_kmh"])
        out[n] = st
        ctx.progress(k + 1, len(names) + 1)
    data = ctx.csv("studies_fold", rows, "nonlinear critical speed (located fold of cycles) per value of each "
                   "studied parameter, with the Hopf point and the grazing speed")
    bf = ctx.upstream.get("studies")
    brute = bf.result.get("studies") if bf is not None and bf.ok else None
    n_val = sum(len(st["values"]) for st in out.values())
    n_loc = sum(st["n_located"] for st in out.values())
    _figure(ctx, "studies_fold", lambda: fold_study_plot(out, brute),
            f"The survey's Figs 6-11, nonlinear critical speed: the located fold of cycles (lines; found at {n_loc} of "
            f"{n_val} values, to {FOLD_RESOLUTION_KMH:g} km/h) for each parameter scaled by "
            + ", ".join(f"{f:g}" for f in factors)
            + ("; the brute-force down-sweeps' lowest hunting speed (markers, the bar down to the next lower speed of "
               "the grid, where hunting had died)" if brute else "; brute-force studies not available") + ".", data)
    ctx.progress(1, 1)
    return {"method": FOLD_METHOD, "resolution_kmh": FOLD_RESOLUTION_KMH, "vmin_kmh": float(o["vmin_kmh"]),
            "vmax_kmh": float(o["vmax_kmh"]), "studies": out, "n_values": n_val, "n_located": n_loc,
            "time_s": float(sum(t for st in out.values() for t in st["time_s"] if t is not None))}


def stage_continuation(ctx: StageContext) -> dict:
    """The branch of hunting cycles from the Hopf point: folds, grazing, nonlinear critical speed."""
    from ..continuation import continue_hunting

    p = ctx.params
    o = ctx.options
    br = continue_hunting(p, vmin=kmh_to_ms(o["vmin_kmh"]), vmax=kmh_to_ms(o["vmax_kmh"]), start="hopf")
    ctx.progress(0.9, 1)
    data = ctx.csv("continuation_branch", br.rows(), "cycles on the continued branch (speed, amplitude, stability)")
    d = br.to_dict()
    bif = ctx.upstream.get("bifurcation")
    overlay = None
    if bif is not None and bif.ok:
        pts = [with_new_keys(q) for q in bif.result.get("points", []) if q["converged"]]
        overlay = ([q["speed_kmh"] for q in pts], [q["max_abs_lateral_m"] for q in pts])

    def make():
        return br.plot(brute_force=overlay)

    folds = d.get("folds", [])
    graz = d.get("grazing", [])
    amps = {}
    for vk in o.get("amplitude_speeds_kmh", []):
        a = br.interpolate_amplitude(kmh_to_ms(vk), stable_only=True)
        amps[f"{vk:g}"] = float(np.max(a)) if a.size else 0.0
    _figure(ctx, "continuation_branch", make,
            f"Continued branch of hunting cycles ({br.hopf_type} Hopf at {_fmt(d.get('hopf_speed_kmh'))} km/h): "
            f"folds at {', '.join(_fmt(f['speed_kmh']) for f in folds) or '—'} km/h, grazing at "
            f"{', '.join(_fmt(g['speed_kmh']) for g in graz) or '—'} km/h; nonlinear critical speed "
            f"{_fmt(br.nonlinear_critical_speed_kmh)} km/h.", data)
    ctx.progress(1, 1)
    return {
        "status": br.status.code, "message": br.message, "hopf_type": br.hopf_type,
        "hopf_speed_kmh": d.get("hopf_speed_kmh"), "hopf_frequency_hz": d.get("hopf_frequency_hz"),
        "nonlinear_critical_speed_kmh": _nan_none(br.nonlinear_critical_speed_kmh),
        "folds": folds, "grazing": graz,
        "grazing_speed_kmh": graz[0]["speed_kmh"] if graz else None,
        "period_doubling": d.get("period_doubling", []), "neimark_sacker": d.get("neimark_sacker", []),
        "n_cycles": len(d.get("branch", [])), "stats": d.get("stats", {}),
        "branch": {"speed_kmh": [b["speed_kmh"] for b in d.get("branch", [])],
                   "max_abs_lateral_m": [b["max_abs_lateral_m"] for b in d.get("branch", [])],
                   "stable": [bool(b["stable"]) for b in d.get("branch", [])]},
        "max_trivial_multiplier_error": d.get("max_trivial_multiplier_error"),
        "amplitude_m_at_kmh": amps,
    }


def stage_stability_map(ctx: StageContext) -> dict:
    """Two-parameter stability map (speed x parameter) from continuation: linear and nonlinear Vc."""
    from ..continuation import stability_map

    p = ctx.params
    o = ctx.options
    n = o["name"]
    vals = np.asarray(o["factors"], float) * float(getattr(p, n))
    m = stability_map(p, n, vals, vmin=kmh_to_ms(o["vmin_kmh"]), vmax=kmh_to_ms(o["vmax_kmh"]))
    rows = m.rows()
    data = ctx.csv("stability_map", rows, f"linear and nonlinear critical speed vs {n}")
    _figure(ctx, "stability_map", lambda: m.plot(),
            f"Stability map over speed and {n}: stable below the nonlinear critical speed, bistable between it and "
            "the linear critical speed, hunting above.", data)
    ctx.progress(1, 1)
    d = m.to_dict()
    return {"name": n, "values": vals, "status": getattr(getattr(m, "status", None), "code", None),
            "rows": rows, "summary": {k: v for k, v in d.items() if k not in ("provenance", "points", "rows")}}


def stage_comparison(ctx: StageContext) -> dict:
    """One figure with the three methods: averaging curve, brute-force points, continued branch."""
    from .. import averaging as A

    p = ctx.params
    speeds_kmh = np.asarray(ctx.options["speeds_kmh"], float)
    curve = A.amplitude_curve(p, kmh_to_ms(speeds_kmh))
    overlays, used = {}, ["averaging"]
    bif = ctx.upstream.get("bifurcation")
    if bif is not None and bif.ok:
        pts = [with_new_keys(q) for q in bif.result.get("points", []) if q["converged"]]
        overlays["brute force"] = {"speed_kmh": [q["speed_kmh"] for q in pts],
                                   "max_abs_lateral_m": [q["max_abs_lateral_m"] for q in pts]}
        used.append("brute force")
    cont = ctx.upstream.get("continuation")
    if cont is not None and cont.ok and cont.result.get("branch", {}).get("speed_kmh"):
        overlays["continuation"] = with_new_keys(cont.result["branch"])
        used.append("continuation")
    missing = [n for n in ("bifurcation", "continuation") if not (ctx.upstream.get(n) and ctx.upstream[n].ok)]
    def make():
        fig = curve.plot(overlays=overlays)
        # the averaging plot scales y to its own curve; show the other methods' cycles in full
        ax = fig.axes[0]
        x0, x1 = ax.get_xlim()
        top = 0.0
        for o in overlays.values():
            v = np.asarray(o["speed_kmh"], float)
            a = np.asarray(o["max_abs_lateral_m"], float)[(v >= x0) & (v <= x1)]
            if a.size and np.isfinite(a).any():
                top = max(top, float(np.nanmax(a)) * 1e3)
        if top * 1.05 > ax.get_ylim()[1]:
            ax.set_ylim(0.0, 1.05 * top)
        ax.set_title("Hunting amplitude: " + ", ".join(used))
        return fig

    _figure(ctx, "comparison_methods", make,
            "Hunting amplitude vs speed by " + ", ".join(used) + (f" (not available: {', '.join(missing)})"
                                                                  if missing else "") + ".", None)
    ctx.progress(1, 1)
    return {"methods": used, "missing": missing}


def stage_sensitivity_uq(ctx: StageContext) -> dict:
    """Exact elasticities of Vc and V_nl, and a small UQ of V_nl under typical tolerances."""
    from ..sensitivity import critical_speed_sensitivity, nonlinear_critical_speed_sensitivity
    from ..uncertainty.quantities import critical_speed_uq

    p = ctx.params
    o = ctx.options
    vmin, vmax = kmh_to_ms(o["vmin_kmh"]), kmh_to_ms(o["vmax_kmh"])
    s_vc = critical_speed_sensitivity(p, vmin=vmin, vmax=vmax)
    s_vnl = nonlinear_critical_speed_sensitivity(p, vmin=vmin, vmax=vmax)
    if not (s_vc.status.ok and s_vnl.status.ok):
        raise StageUnavailable(f"no sensitivities for the base parameters: {s_vc.message}; {s_vnl.message}")
    ctx.progress(0.1, 1)
    rows = [{"parameter": r["name"], "unit": r["unit"], "value": r["value"], "elasticity_vc": r["elasticity"],
             "elasticity_vnl": s_vnl.elasticities[r["name"]], "dvc_dp_kmh": r["derivative_kmh"],
             "dvnl_dp_kmh": ms_to_kmh(s_vnl.derivatives[r["name"]])} for r in s_vc.ranked()]
    data = ctx.csv("elasticities", rows, "exact elasticities d ln V / d ln p of Vc and V_nl at the preset")
    _figure(ctx, "elasticity_vc", lambda: s_vc.plot(), "Tornado chart of the elasticities of the linear critical "
            f"speed (Vc = {s_vc.value_kmh:.2f} km/h), exact from the Hopf condition.", data)
    _figure(ctx, "elasticity_vnl", lambda: s_vnl.plot(), "Tornado chart of the elasticities of the nonlinear "
            f"critical speed (V_nl = {s_vnl.value_kmh:.2f} km/h), exact from the fold condition.", data)
    pct = float(o["tolerance_pct"])
    spec = {"parameters": {n: {"tolerance": f"±{pct:g} %"} for n in o["parameters"]}}
    spec["parameters"]["conicity"] = {"dist": "uniform", "low": float(o["conicity"][0]), "high": float(o["conicity"][1])}
    v_op = kmh_to_ms(o["operating_speed_kmh"])
    uq = critical_speed_uq(p, spec, quantity="vnl", method=o["method"], n_samples=int(o["n_samples"]),
                           seed=int(o["seed"]), operating_speed=v_op, vmin=vmin, vmax=vmax,
                           progress=lambda done, total: ctx.progress(0.1 + 0.85 * done / max(total, 1), 1))
    d = uq.to_dict()
    srows = [{**dict(zip(uq.names, map(float, x))), "vnl_kmh": ms_to_kmh(float(v)), "status": st}
             for x, v, st in zip(uq.samples, uq.values_ms, uq.sample_status)]
    data_uq = ctx.csv("uq_vnl_samples", srows, "the UQ samples of V_nl (every sample, failed ones with their status)")
    tol = ", ".join(f"{n} ±{pct:g} %" for n in o["parameters"]) + f", conicity {o['conicity'][0]:g}-{o['conicity'][1]:g}"
    _figure(ctx, "uq_vnl", lambda: uq.plot(),
            f"Nonlinear critical speed under {tol} ({uq.method}, {uq.n_samples} runs, {uq.n_failed} failed): "
            f"mean {d['mean_kmh']:.2f} km/h, std {d['std_kmh']:.2f} km/h, P(V_nl < {o['operating_speed_kmh']:g} km/h) "
            f"= {d['p_hunting']:.3f}.", data_uq)
    ctx.progress(1, 1)
    return {
        "vc_kmh": s_vc.value_kmh, "vnl_kmh": s_vnl.value_kmh,
        "elasticity_vc": s_vc.elasticities, "elasticity_vnl": s_vnl.elasticities,
        "uq": {k: d[k] for k in ("quantity", "method", "status", "n_samples", "n_failed", "mean_kmh", "std_kmh",
                                 "quantiles", "operating_speed_kmh", "p_hunting", "p_hunting_ci", "sobol")},
        "tolerances": tol, "time_per_sample_s": uq.stats["time_per_sample_s"],
    }


# ---------------------------------------------------------------------------------------------
LINEAR_CODE = ("railhopf.linear", "railhopf.compiled.linear", "railhopf.compiled.engines", "railhopf.models")

STAGES: tuple[Stage, ...] = (
    Stage("linear", "Linear critical speed, with and without the gyroscopic term", stage_linear,
          code=LINEAR_CODE + ("railhopf.plotting",), weight=0.5),
    Stage("linear_sensitivity", "Sensitivity of the linear critical speed (Kr, δ, Cy, Ky, Kx, conicity)",
          stage_linear_sensitivity, code=LINEAR_CODE, weight=1.0),
    Stage("linear_map", "Two-parameter map of the linear critical speed", stage_linear_map,
          code=LINEAR_CODE + ("railhopf.plotting",), weight=0.5),
    Stage("averaging", "Averaging limit cycles and Fig 4 (averaging vs simulation)", stage_averaging,
          code=LINEAR_CODE + ("railhopf.averaging", "railhopf.simulation", "railhopf.plotting"),
          depends=("linear",), weight=3.0),
    Stage("averaging_studies", "Figs 6-11 by averaging (amplitude and nonlinear Vc per value)",
          stage_averaging_studies, code=LINEAR_CODE + ("railhopf.averaging",), weight=3.0),
    Stage("bifurcation", "Fig 5: brute-force bifurcation diagram", stage_bifurcation,
          code=LINEAR_CODE + ("railhopf.sweep", "railhopf.simulation", "railhopf.studies", "railhopf.execution", "railhopf.plotting"),
          weight=15.0),
    Stage("studies", "Figs 6-11: parameter studies (Kr, δ, Cy, Ky, Kx, conicity)", stage_studies,
          code=LINEAR_CODE + ("railhopf.sweep", "railhopf.simulation", "railhopf.studies", "railhopf.execution", "railhopf.plotting"),
          weight=120.0),
    Stage("fold_studies", "Figs 6-11 by continuation: the fold of cycles (nonlinear Vc) per value",
          stage_fold_studies, code=LINEAR_CODE + ("railhopf.continuation", "railhopf.simulation", "railhopf.plotting"),
          optional=("studies",), weight=2.0),
    Stage("continuation", "Continued limit-cycle branch: folds, grazing, nonlinear critical speed",
          stage_continuation, code=LINEAR_CODE + ("railhopf.continuation", "railhopf.simulation", "railhopf.plotting"),
          optional=("bifurcation",), weight=30.0),
    Stage("comparison", "Averaging vs brute force vs continuation (one figure)", stage_comparison,
          code=LINEAR_CODE + ("railhopf.averaging", "railhopf.plotting"),
          optional=("bifurcation", "continuation"), weight=0.5),
    Stage("stability_map", "Two-parameter stability map (continuation)", stage_stability_map,
          code=LINEAR_CODE + ("railhopf.continuation", "railhopf.simulation", "railhopf.plotting"), weight=60.0),
    Stage("sensitivity_uq", "Exact elasticities of Vc and V_nl; uncertainty of V_nl under typical tolerances",
          stage_sensitivity_uq,
          code=LINEAR_CODE + ("railhopf.sensitivity", "railhopf.uncertainty", "railhopf.continuation",
                              "railhopf.simulation", "railhopf.plotting"), weight=10.0),
)


__all__ = [
    "STUDY_PARAMS", "FIGURE_OF", "grids", "stage_linear", "stage_linear_sensitivity", "stage_linear_map",
    "stage_averaging", "stage_averaging_studies", "stage_bifurcation", "stage_studies", "stage_fold_studies",
    "stage_continuation", "stage_stability_map", "stage_comparison", "stage_sensitivity_uq", "UQ_STAGE",
    "LINEAR_CODE", "STAGES", "FOLD_METHOD", "FOLD_RESOLUTION_KMH",
]
