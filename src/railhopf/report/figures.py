"""Figures specific to the reproduction report (sensitivities, elasticities, study overlays).

They use the shared helpers of :mod:`railhopf.plotting` (lazy matplotlib, ``new_axes``,
``finish``); figures of one analysis (root locus, bifurcation diagram, ...) come from that
analysis' own ``result.plot()`` and are not repeated here.
"""

from __future__ import annotations

import numpy as np

from ..plotting import finish, new_axes

STUDY_LABELS = {
    "Kr": "rail lateral stiffness Kr",
    "delta": "flange clearance δ",
    "Cy": "lateral damping Cy",
    "Ky": "lateral stiffness Ky",
    "Kx": "longitudinal (yaw) stiffness Kx",
    "conicity": "conicity λ",
}


def _factor_axis(ax, factors):
    """Log x axis labelled with the plain factors (0.5, 0.75, 1, ...) instead of powers of ten."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    ax.set_xscale("log")
    ticks = sorted(set([0.5, 0.75, 1.0, 1.33, 2.0]) | set(float(f) for f in factors if len(factors) <= 5))
    lo, hi = min(factors), max(factors)
    ticks = [t for t in ticks if lo * 0.999 <= t <= hi * 1.001]
    ax.xaxis.set_major_locator(FixedLocator(ticks))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:g}"))


def spectral_abscissa_plot(speeds_kmh, curves: dict, critical: dict, path=None, ax=None):
    """max Re(eig A(V)) vs speed for each variant, with the critical speeds marked."""
    fig, ax = new_axes(ax)
    for label, y in curves.items():
        line, = ax.plot(speeds_kmh, y, label=label)
        vc = critical.get(label)
        if vc is not None and np.isfinite(vc):
            ax.axvline(vc, color=line.get_color(), ls="--", lw=0.8)
            ax.annotate(f"{vc:.1f} km/h", (vc, 0), textcoords="offset points", xytext=(4, 8), fontsize=8,
                        color=line.get_color())
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("speed V [km/h]")
    ax.set_ylabel("max Re λ(A(V)) [1/s]")
    ax.set_title("Linear stability of the centred run")
    ax.legend()
    ax.grid(alpha=0.3)
    return finish(fig, path)


def linear_sensitivity_plot(rows: list[dict], base_kmh: float, path=None, ax=None):
    """Linear critical speed vs the relative value p/p0 of each studied parameter (log axis)."""
    fig, ax = new_axes(ax)
    names = list(dict.fromkeys(r["parameter"] for r in rows))
    for n in names:
        rr = [r for r in rows if r["parameter"] == n]
        ax.plot([r["factor"] for r in rr], [r["critical_speed_kmh"] for r in rr], marker="o", ms=3,
                label=STUDY_LABELS.get(n, n))
    ax.axhline(base_kmh, color="k", lw=0.6, ls=":")
    _factor_axis(ax, [r["factor"] for r in rows])
    ax.set_xlabel("parameter / preset value")
    ax.set_ylabel("linear critical speed [km/h]")
    ax.set_title("Sensitivity of the linear critical speed")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    return finish(fig, path)


def elasticity_plot(elasticities: dict, path=None, ax=None):
    """Bar chart of the elasticities d ln Vc / d ln p at the preset."""
    fig, ax = new_axes(ax, figsize=(7, 3.5))
    names = list(elasticities)
    vals = [elasticities[n] for n in names]
    colors = ["tab:red" if v < 0 else "tab:blue" for v in vals]
    ax.barh([STUDY_LABELS.get(n, n) for n in names], vals, color=colors)
    for k, v in enumerate(vals):
        ax.annotate(f"{v:+.3f}", (v, k), textcoords="offset points", xytext=(4 if v >= 0 else -4, -3),
                    ha="left" if v >= 0 else "right", fontsize=8)
    ax.axvline(0.0, color="k", lw=0.8)
    lo, hi = min(vals + [0.0]), max(vals + [0.0])
    pad = 0.25 * max(hi - lo, 1e-3)  # room for the value labels beyond the bar ends
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_xlabel("elasticity d ln Vc / d ln p  (linear critical speed)")
    ax.set_title("Which parameter moves the critical speed most")
    ax.grid(alpha=0.3, axis="x")
    return finish(fig, path)


def study_overlay_plot(name: str, curves: list[dict], path=None, ax=None):
    """Bifurcation diagrams (max|y| vs speed) for several values of one parameter, overlaid.

    ``curves``: [{"label", "speeds_kmh", "amplitude_m", "stable" (optional)}, ...].
    """
    fig, ax = new_axes(ax)
    for c in curves:
        v = np.asarray(c["speeds_kmh"], float)
        a = np.asarray(c["amplitude_m"], float) * 1e3
        ax.plot(v, a, marker="o", ms=2.5, lw=1.0, label=c["label"])
    ax.set_xlabel("speed V [km/h]")
    ax.set_ylabel("hunting amplitude max|y| [mm]")
    ax.set_title(f"Effect of {STUDY_LABELS.get(name, name)}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return finish(fig, path)


def study_summary_plot(studies: dict, reference_speed_kmh: float, method: str, path=None):
    """Two panels over p/p0 for each studied parameter: the hunting amplitude at the reference
    speed and the nonlinear critical speed (lowest speed with hunting)."""
    from ..plotting import _mpl

    plt = _mpl()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for n, st in studies.items():
        f = np.asarray(st["factors"], float)
        amp = np.array([np.nan if a is None else a for a in st["amplitude_m"]], float) * 1e3
        vnl = np.array([np.nan if v is None else v for v in st.get("nonlinear_critical_speed_kmh") or []], float)
        a1.plot(f, amp, marker="o", ms=4, label=STUDY_LABELS.get(n, n))
        if vnl.size == f.size:
            a2.plot(f, vnl, marker="o", ms=4, label=STUDY_LABELS.get(n, n))
    allf = [float(x) for st in studies.values() for x in st["factors"]]
    for ax in (a1, a2):
        if allf:
            _factor_axis(ax, allf)
        ax.set_xlabel("parameter / preset value")
        ax.grid(alpha=0.3, which="both")
    a1.set_ylabel(f"max|y| at {reference_speed_kmh:.0f} km/h [mm]")
    a1.set_title(f"Hunting amplitude ({method})")
    a2.set_ylabel("nonlinear critical speed [km/h]")
    a2.set_title(f"Lowest speed with hunting ({method})")
    a1.legend(fontsize=7)
    fig.tight_layout()
    return finish(fig, path)


def fold_study_plot(studies: dict, brute_force: dict | None = None, path=None, ax=None):
    """Nonlinear critical speed over p/p0 for each studied parameter: the located fold of cycles
    (lines, ``studies`` of the fold stage) and, when given, the brute-force down-sweeps' lowest
    hunting speed (markers) with a bar down to the next lower grid speed (where hunting had died:
    the fold lies in between, up to the slow passage past a vanished cycle)."""
    fig, ax = new_axes(ax)
    allf = []
    for n, st in studies.items():
        f = np.asarray(st["factors"], float)
        v = np.array([np.nan if x is None else x for x in st["nonlinear_critical_speed_kmh"]], float)
        line, = ax.plot(f, v, marker="o", ms=3, lw=1.2, label=STUDY_LABELS.get(n, n))
        allf += list(f)
        bf = (brute_force or {}).get(n)
        if bf and bf.get("nonlinear_critical_speed_kmh"):
            fb = np.asarray(bf["factors"], float)
            vb = np.array([np.nan if x is None else x for x in bf["nonlinear_critical_speed_kmh"]], float)
            res = bf.get("nonlinear_critical_resolution_kmh") or [bf.get("resolution_kmh")] * len(vb)
            lo = np.array([0.0 if r is None else r for r in res], float)
            ax.errorbar(fb, vb, yerr=[lo, np.zeros_like(lo)], fmt="s", ms=4, mfc="none", color=line.get_color(),
                        capsize=2, lw=0.8)
    if allf:
        _factor_axis(ax, allf)
    ax.set_xlabel("parameter / preset value")
    ax.set_ylabel("nonlinear critical speed [km/h]")
    ax.set_title("Nonlinear critical speed: fold of cycles (lines)"
                 + (", brute force (squares)" if brute_force else ""))
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, which="both")
    return finish(fig, path)


__all__ = [
    "STUDY_LABELS", "spectral_abscissa_plot", "linear_sensitivity_plot", "elasticity_plot",
    "study_overlay_plot", "study_summary_plot", "fold_study_plot",
]
