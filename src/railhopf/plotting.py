"""Every figure of railhopf. matplotlib is imported lazily here and nowhere else.

Each ``*_plot(result, path=None, ax=None)`` draws on ``ax`` (or a new figure), saves to ``path``
when given, and returns the matplotlib Figure. A figure with a speed axis takes ``unit`` ('kmh',
the default, or 'ms'): the results hold m/s, and the figure converts once, here.
"""

from __future__ import annotations

import numpy as np

#: engineering display units per SI unit of a parameter: (scale, unit shown)
_ENGINEERING = {"N/m": (1e-6, "MN/m"), "N s/m": (1e-3, "kN s/m"), "N": (1e-6, "MN"), "N m": (1e-3, "kN m")}


def engineering(name: str | None, unit: str | None = None) -> tuple[float, str]:
    """(scale, unit) to show the parameter ``name`` (SI unit ``unit``; by default the survey
    wheelset's unit of that name) in engineering units: stiffnesses in MN/m, dampings in kN s/m,
    the flange clearance δ in mm; other parameters in their SI unit."""
    if name is None:
        return 1.0, ""
    if unit is None:
        from .models.wheelset.params import UNITS

        unit = UNITS.get(name, "")
    if name == "delta":
        return 1e3, "mm"
    if unit in _ENGINEERING:
        return _ENGINEERING[unit]
    return 1.0, "" if unit == "-" else unit


def eng_label(name: str | None) -> str:
    """Axis label of a parameter with its engineering unit, e.g. 'Kx [MN/m]', 'δ [mm]'."""
    scale, unit = engineering(name)
    shown = "δ" if name == "delta" else "λ (conicity)" if name == "conicity" else str(name)
    return f"{shown} [{unit}]" if unit else f"{shown} [-]"


def eng_value(name: str | None, value: float, spec: str = ".4g") -> str:
    """'Kx = 0.9061 MN/m', 'δ = 9.1 mm'."""
    scale, unit = engineering(name)
    shown = "δ" if name == "delta" else str(name)
    return f"{shown} = {value * scale:{spec}}" + (f" {unit}" if unit else "")


def speed_unit(unit: str = "kmh") -> tuple[float, str]:
    """(factor from m/s, label) of speeds shown in ``unit``: 'kmh' -> (3.6, 'km/h'), 'ms' -> (1, 'm/s')."""
    from .units import KMH_PER_MS, normalise_unit

    return (KMH_PER_MS, "km/h") if normalise_unit(unit) == "kmh" else (1.0, "m/s")


def _mpl():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo") and not _interactive():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _interactive() -> bool:
    import sys

    return hasattr(sys, "ps1") or "ipykernel" in sys.modules


def new_axes(ax=None, figsize=(7, 4.5)):
    plt = _mpl()
    if ax is not None:
        return ax.figure, ax
    fig, ax = plt.subplots(figsize=figsize)
    return fig, ax


def finish(fig, path):
    if path is not None:
        from .io import save_figure

        save_figure(fig, path)
        # saved figures are released from pyplot (the Figure object stays usable): a long-lived
        # process that writes many figures does not accumulate them
        _mpl().close(fig)
    return fig


def root_locus_plot(result, path=None, ax=None, unit="kmh", lead=None, lead_name=None):
    """Root locus of A(V): eigenvalues in the complex plane coloured by speed (in ``unit``).

    The view is zoomed on ``lead`` (one eigenvalue per speed, named ``lead_name`` on the figure,
    e.g. the hunting mode), by default on the least-damped eigenvalue of each speed."""
    k, label = speed_unit(unit)
    fig, ax = new_axes(ax)
    ev = result.eigenvalues
    v = np.repeat(np.asarray(result.speeds_ms)[:, None] * k, ev.shape[1], axis=1)
    re, f = ev.real.ravel(), ev.imag.ravel() / (2 * np.pi)
    sc = ax.scatter(re, f, c=v.ravel(), s=8, cmap="viridis")
    fig.colorbar(sc, ax=ax, label=f"speed [{label}]")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlabel("real part [1/s]")
    ax.set_ylabel("imaginary part / 2π [Hz]")
    ax.set_title(f"Root locus ({result.provenance.variant})")
    # zoom on one eigenvalue per speed near the imaginary axis; the fast, heavily damped modes
    # lie far to the left and are clipped (said on the figure)
    if lead is None:
        lead = ev[:, 0] if ev.ndim == 2 and ev.shape[1] else ev.ravel()
        lead_name = "least-damped eigenvalue of each speed"
    lead = np.asarray(lead, complex)
    lr, lf = lead.real, np.abs(lead.imag) / (2 * np.pi)
    ok = np.isfinite(lr) & np.isfinite(lf)
    if ok.any():
        span = max(float(np.max(np.abs(lr[ok]))), 0.5)
        x0, x1 = -1.5 * span, max(1.5 * float(np.max(lr[ok])), 0.3 * span)
        y1 = max(1.3 * float(np.max(lf[ok])), 1.0)
        n_out = int(np.sum(np.isfinite(re) & ((re < x0) | (re > x1) | (np.abs(f) > y1))))
        ax.set_xlim(x0, x1)
        ax.set_ylim(-0.05 * y1 if not (f < 0).any() else -y1, y1)
        if n_out:
            ax.text(0.01, 0.01, f"zoomed on the {lead_name};\n{n_out} eigenvalues outside the view\n"
                    f"(Re < {x0:.3g} 1/s, or |f| > {y1:.3g} Hz) are clipped", transform=ax.transAxes, fontsize=7,
                    va="bottom", ha="left", color="0.3")
    ax.grid(alpha=0.3)
    return finish(fig, path)


def critical_speed_map_plot(result, path=None, ax=None):
    """Contour plot of the linear critical speed over two parameters."""
    fig, ax = new_axes(ax)
    X, Y = np.meshgrid(result.values1 * engineering(result.name1)[0], result.values2 * engineering(result.name2)[0],
                       indexing="ij")
    cs = ax.contourf(X, Y, result.critical_speed_kmh, levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="linear critical speed [km/h]")
    c = ax.contour(X, Y, result.critical_speed_kmh, levels=10, colors="k", linewidths=0.5)
    ax.clabel(c, fmt="%.0f", fontsize=7)
    ax.set_xlabel(eng_label(result.name1))
    ax.set_ylabel(eng_label(result.name2))
    ax.set_title("Linear critical speed")
    return finish(fig, path)


# =============================================================================================
# Bifurcation diagrams, ramp, studies and amplitude maps (railhopf.sweep, railhopf.studies)
# =============================================================================================
_UP_STYLE = dict(marker="o", mfc="none", color="tab:blue", lw=0.8, ms=4, label="up-sweep")
_DOWN_STYLE = dict(marker="x", color="tab:red", lw=0.8, ms=4, label="down-sweep")


def _branch_arrays(diagram, direction, k=3.6):
    pts = diagram.branch(direction)
    v = np.array([p.speed_ms * k for p in pts])
    a = np.array([p.max_abs_lateral_m for p in pts]) * 1e3
    conv = np.array([p.converged and p.status.ok for p in pts], bool)
    return pts, v, a, conv


def _broken(pts, v, a):
    """Speed/amplitude arrays with a nan between a hunting and a centred point, so that the
    jump of a subcritical onset is not drawn as if the amplitude passed through the values between."""
    vs, As = [], []
    for k, p in enumerate(pts):
        if k and p.hunting != pts[k - 1].hunting:
            vs.append(np.nan)
            As.append(np.nan)
        vs.append(v[k])
        As.append(a[k])
    return np.array(vs), np.array(As)


def bifurcation_diagram_plot(result, path=None, ax=None, unit="kmh"):
    """Fig 5 analogue: steady max|y| [mm] vs speed (in ``unit``), up and down sweeps distinguished,
    linear critical speed and flange clearance drawn, Poincaré points where not period-1,
    points that did not converge marked."""
    k, label = speed_unit(unit)
    fig, ax = new_axes(ax)
    for direction, style in (("up", _UP_STYLE), ("down", _DOWN_STYLE)):
        pts, v, a, conv = _branch_arrays(result, direction, k)
        if not pts:
            continue
        ax.plot(*_broken(pts, v, a), **style)
        if (~conv).any():
            ax.plot(v[~conv], a[~conv], ls="none", marker="s", mfc="none", color="0.4", ms=7,
                    label=f"not converged ({direction})")
        # Poincaré points (maxima of y) of motions that are not period-1
        for p in pts:
            if p.motion.startswith("period-") or p.motion == "non-periodic":
                py = np.asarray(p.poincare_y_m) * 1e3
                ax.plot(np.full(py.size, p.speed_ms * k), py, ls="none", marker=".", ms=2, color=style["color"])
    vc, vnl = result.linear_critical_speed_ms * k, result.nonlinear_critical_speed_ms * k
    if np.isfinite(vc):
        ax.axvline(vc, color="k", ls="--", lw=0.8, label=f"linear critical speed {vc:.1f} {label}")
    if np.isfinite(vnl):
        ax.axvline(vnl, color="tab:red", ls=":", lw=0.8, label=f"nonlinear critical speed {vnl:.1f} {label}")
    if np.isfinite(result.grazing_level_m) and result.grazing_level_m > 0:
        ax.axhline(result.grazing_level_m * 1e3, color="tab:green", ls="-.", lw=0.8,
                   label=f"flange clearance δ = {result.grazing_level_m * 1e3:.1f} mm")
    # a narrow hysteresis loop (a few km/h on survey2012) gets a zoomed inset, 6 km/h either side
    if result.hysteresis and np.isfinite(vnl) and np.isfinite(vc):
        onset = result.hunting_onset_ms * k
        margin = 6.0 / 3.6 * k
        lo = min(vnl, onset) - margin
        hi = max(vc, onset) + margin
        span = np.ptp(ax.get_xlim())
        if hi - lo < 0.2 * span:
            ins = ax.inset_axes([0.08, 0.22, 0.26, 0.3])
            top = 0.0
            for direction, style in (("up", _UP_STYLE), ("down", _DOWN_STYLE)):
                pts, v, a, _ = _branch_arrays(result, direction, k)
                if pts:
                    ins.plot(*_broken(pts, v, a), **{k: val for k, val in style.items() if k != "label"})
                    sel = (v >= lo) & (v <= hi) & np.isfinite(a)
                    top = max(top, float(a[sel].max()) if sel.any() else 0.0)
            ins.axvline(vc, color="k", ls="--", lw=0.8)
            ins.set_xlim(lo, hi)
            if top > 0:
                ins.set_ylim(-0.05 * top, 1.15 * top)
            ins.tick_params(labelsize=7)
            ins.set_title("hysteresis", fontsize=7)
            ins.grid(alpha=0.3)
    ax.set_xlabel(f"speed V [{label}]")
    ax.set_ylabel("max |y| [mm]")
    title = "Bifurcation diagram (brute force)"
    if result.parameter is not None:
        title += f", {result.parameter} = {result.value:.4g}"
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return finish(fig, path)


def study_plot(result, path=None, ax=None):
    """Figs 6–11 analogue: the bifurcation diagram of each parameter value in one figure
    (colour per value; down-sweep solid, up-sweep dashed; linear critical speed as a tick)."""
    plt = _mpl()
    fig, ax = new_axes(ax, figsize=(7.5, 4.8))
    cmap = plt.get_cmap("viridis")
    n = len(result.values)
    deltas = set()
    for k, (v, d) in enumerate(zip(result.values, result.diagrams)):
        c = cmap(k / max(1, n - 1) * 0.9)
        for direction, ls, mk in (("down", "-", "x"), ("up", "--", "o")):
            pts, s, a, conv = _branch_arrays(d, direction)
            if pts:
                ax.plot(*_broken(pts, s, a), ls=ls, marker=mk, mfc="none", ms=3, lw=0.9, color=c,
                        label=eng_value(result.parameter, v) if direction == ("down" if result.direction != "up" else "up") else None)
        if np.isfinite(d.linear_critical_speed_ms):
            ax.axvline(d.linear_critical_speed_kmh, ymax=0.06, color=c, lw=2)
        deltas.add(round(d.grazing_level_m, 12))
    if len(deltas) == 1:
        dl = deltas.pop()
        if np.isfinite(dl) and dl > 0:
            ax.axhline(dl * 1e3, color="tab:green", ls="-.", lw=0.8, label=f"δ = {dl * 1e3:.1f} mm")
    ax.set_xlabel("speed V [km/h]")
    ax.set_ylabel("max |y| [mm]")
    ax.set_title(f"Effect of {eng_label(result.parameter)} (solid: down-sweep, dashed: up-sweep; ticks: linear Vc)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    return finish(fig, path)


def amplitude_map_plot(result, path=None, ax=None):
    """Two-dimensional bifurcation diagram: hunting amplitude max|y| [mm] over (V, parameter)
    as a colour map, with the linear critical-speed curve and the nonlinear critical speed."""
    fig, ax = new_axes(ax)
    amp = np.ma.masked_invalid(result.amplitude_m * 1e3)
    values = result.values * engineering(result.parameter)[0]
    mesh = ax.pcolormesh(result.speeds_kmh, values, amp, shading="nearest", cmap="magma")
    fig.colorbar(mesh, ax=ax, label=f"max |y| [mm] ({result.direction}-sweep)")
    lin = result.linear_critical_speed_ms * 3.6
    ax.plot(lin, values, color="cyan", lw=1.5, marker="o", ms=3, label="linear critical speed")
    nl = result.nonlinear_critical_speed_ms * 3.6
    if np.isfinite(nl).any():
        ax.plot(nl, values, color="w", lw=1.2, ls="--", marker="x", ms=4, label="nonlinear critical speed")
    if (~result.converged).any():
        ii, jj = np.nonzero(~result.converged)
        ax.plot(result.speeds_kmh[jj], values[ii], ls="none", marker="s", mfc="none", color="0.6", ms=4,
                label="not converged")
    if result.speeds_kmh.size and result.speeds_kmh.min() < result.speeds_kmh.max():
        ax.set_xlim(result.speeds_kmh.min(), result.speeds_kmh.max())
    ax.set_xlabel("speed V [km/h]")
    ax.set_ylabel(eng_label(result.parameter))
    ax.set_title("Hunting amplitude (brute force)")
    ax.legend(fontsize=7, loc="upper left")
    return finish(fig, path)


def ramp_plot(result, path=None, ax=None, unit="kmh"):
    """Ramp method: peaks of y [mm] against the speed (in ``unit``) at which they occurred, the
    extinction threshold and the extinction speed."""
    k, label = speed_unit(unit)
    fig, ax = new_axes(ax)
    ax.plot(result.peak_speeds_ms * k, result.peak_y_m * 1e3, ".", ms=2, color="tab:red", label="peaks of y")
    ax.axhline(result.threshold_m * 1e3, color="0.4", ls=":", lw=0.8, label="extinction threshold")
    if np.isfinite(result.extinction_speed_ms):
        ax.axvline(result.extinction_speed_ms * k, color="k", ls="--", lw=0.8,
                   label=f"extinction {result.extinction_speed_ms * k:.2f} {label}")
    ax.invert_xaxis()
    ax.set_xlabel(f"speed V [{label}] (decreasing in time)")
    ax.set_ylabel("max y per cycle [mm]")
    ax.set_title(f"Ramp at {result.rate_ms2 * k:.3g} {label} per s")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return finish(fig, path)


# =============================================================================================
# Averaging (Bogoliubov–Mitropolsky) plots (railhopf.averaging)
# =============================================================================================
def _overlay_xy(obj):
    """(speeds_kmh, amplitude [m], stable-or-None) from an overlay: a (speeds_ms, y_m[, stable]) tuple,
    a dict with speed_ms/speed_kmh and max_abs_lateral_m (or the older max_abs_y_m) keys, or a result
    with such attributes."""
    if isinstance(obj, (tuple, list)):
        s = np.asarray(obj[0], float) * 3.6
        return s, np.asarray(obj[1], float), (np.asarray(obj[2], bool) if len(obj) > 2 else None)
    pts = getattr(obj, "points", None)
    amp_key = next((k for k in ("max_abs_lateral_m", "max_abs_y_m") if pts and hasattr(pts[0], k)), None) \
        if isinstance(pts, (tuple, list)) and not isinstance(obj, dict) else None
    if amp_key is not None:
        # a brute-force diagram: its converged points are attractors, hence stable cycles
        amp = [getattr(p, amp_key) for p in pts]
        ok = [k for k, p in enumerate(pts) if getattr(p, "converged", True) and np.isfinite(amp[k])]
        return (np.array([pts[k].speed_ms for k in ok]) * 3.6, np.array([amp[k] for k in ok]), None)
    get = (lambda k: obj.get(k)) if isinstance(obj, dict) else (lambda k: getattr(obj, k, None))
    s = get("speeds_kmh")
    if s is None:
        s = get("speed_kmh")
    if s is None:
        ms = get("speeds_ms") if get("speeds_ms") is not None else get("speed_ms")
        s = None if ms is None else np.asarray(ms, float) * 3.6
    y = None
    for k in ("max_abs_lateral_m", "max_abs_y_m", "amplitude_m", "lateral_max_m", "y_max_m", "max_y_m"):
        if get(k) is not None:
            y = get(k)
            break
    if s is None or y is None:
        raise ValueError("overlay needs speeds (speed_ms/speed_kmh) and amplitudes (max_abs_lateral_m)")
    st = get("stable")
    return np.asarray(s, float).ravel(), np.asarray(y, float).ravel(), (None if st is None else np.asarray(st, bool).ravel())


def amplitude_speed_plot(result, path=None, ax=None, overlays=None):
    """Amplitude–speed curve from averaging: max|y| [mm] vs V [km/h].

    The tangent branch V(a) is drawn solid where stable and dashed where unstable; the roots at
    the requested speeds are dots (filled stable, open unstable). ``overlays`` maps a label to
    brute-force / continuation data (see ``_overlay_xy``) drawn on the same axes.
    """
    fig, ax = new_axes(ax)
    vb = result.branch_speeds_ms * 3.6
    yb = result.branch_max_abs_y_m * 1e3
    st = np.asarray(result.branch_stable, bool)
    for flag, ls, lab in ((True, "-", "averaging, stable"), (False, "--", "averaging, unstable")):
        yy = np.where(st == flag, yb, np.nan)
        ax.plot(vb, yy, ls, color="tab:blue", lw=1.4, label=lab)
    if result.points:
        v = np.array([p[0] for p in result.points]) * 3.6
        y = np.array([p[1].max_abs_y_m for p in result.points]) * 1e3
        s = np.array([p[1].stable for p in result.points])
        ax.plot(v[s], y[s], "o", color="tab:blue", ms=3.5)
        ax.plot(v[~s], y[~s], "o", mfc="none", color="tab:blue", ms=3.5)
    markers = iter(("s", "^", "D", "v", "x"))
    colors = iter(("tab:red", "tab:green", "tab:purple", "tab:orange", "k"))
    for label, obj in (overlays or {}).items():
        sx, sy, sst = _overlay_xy(obj)
        m, c = next(markers, "+"), next(colors, "0.3")
        if sst is None:
            ax.plot(sx, sy * 1e3, m, color=c, ms=4, mfc="none", label=label)
        else:
            ax.plot(sx[sst], sy[sst] * 1e3, m, color=c, ms=4, label=f"{label}, stable")
            ax.plot(sx[~sst], sy[~sst] * 1e3, m, color=c, ms=4, mfc="none", label=f"{label}, unstable")
    cr = result.criteria
    ax.axvline(cr.critical_speed_ms * 3.6, color="k", lw=0.8, ls=":", label=f"Vc = {cr.critical_speed_ms * 3.6:.2f} km/h")
    if np.isfinite(cr.nonlinear_critical_speed_ms) and cr.nonlinear_critical_speed_ms < cr.critical_speed_ms:
        ax.axvline(cr.nonlinear_critical_speed_ms * 3.6, color="tab:blue", lw=0.8, ls=":",
                   label=f"averaging fold {cr.nonlinear_critical_speed_ms * 3.6:.2f} km/h")
    ax.axhline(cr.contact_max_abs_y_m * 1e3, color="0.5", lw=0.8, ls="-.", label="flange contact |y| = δ")
    lo, hi = result.speeds_ms.min() * 3.6, result.speeds_ms.max() * 3.6
    pad = 0.05 * max(hi - lo, 1.0)
    ax.set_xlim(lo - pad, hi + pad)
    inwin = (vb >= lo - pad) & (vb <= hi + pad)
    if inwin.any():
        ax.set_ylim(0, 1.1 * np.nanmax(yb[inwin]))
    ax.set_xlabel("speed V [km/h]")
    ax.set_ylabel("limit-cycle amplitude max|y| [mm]")
    ax.set_title(f"Averaging amplitude–speed curve ({cr.hopf_type} Hopf)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return finish(fig, path)


def averaging_cycle_plot(result, path=None, ax=None):
    """The averaging cycles at one speed (eq 17): y(t) over a period [mm]; phase portrait alongside
    when no ``ax`` is given."""
    plt = _mpl()
    if ax is None:
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    else:
        fig, ax2 = ax.figure, None
    for k, c in enumerate(result.amplitudes):
        t, X = result.cycle(k)
        lab = f"a = {c.a:.4g}, {'stable' if c.stable else 'unstable'}, {c.frequency_hz:.3f} Hz"
        ax.plot(t, X[:, 0] * 1e3, "-" if c.stable else "--", label=lab)
        if ax2 is not None:
            ax2.plot(X[:, 0] * 1e3, X[:, 1] * 1e3, "-" if c.stable else "--", label=lab)
    d = result.criteria.contact_max_abs_y_m * 1e3
    for a_ in (ax,) + ((ax2,) if ax2 is not None else ()):
        a_.grid(alpha=0.3)
    ax.axhline(d, color="0.5", lw=0.8, ls="-.")
    ax.axhline(-d, color="0.5", lw=0.8, ls="-.")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("y [mm]")
    ax.set_title(f"Averaging cycles at {result.speed_kmh:.2f} km/h")
    if result.amplitudes:
        ax.legend(fontsize=7)
    if ax2 is not None:
        ax2.set_xlabel("y [mm]")
        ax2.set_ylabel("dy/dt [mm/s]")
        ax2.set_title("phase portrait")
        fig.tight_layout()
    return finish(fig, path)


def fig4_comparison_plot(result, path=None, ax=None):
    """The survey's Fig 4: averaging cycle (symbols) against the simulated one (line) at one speed:
    y(t) over one period and the phase portrait (y, dy/dt). ``ax`` may be a pair of axes."""
    plt = _mpl()
    if ax is None:
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    elif isinstance(ax, (tuple, list, np.ndarray)):
        ax1, ax2 = ax[0], ax[1]
        fig = ax1.figure
    else:
        fig, ax1, ax2 = ax.figure, ax, None
    step = max(1, len(result.t_s) // 40)
    if len(result.t_sim_s):
        ax1.plot(result.t_sim_s, result.x_sim[:, 0] * 1e3, "-", color="k", lw=1.2,
                 label=f"simulation ({result.simulator})")
    if len(result.t_s):
        ax1.plot(result.t_s[::step], result.x_avg[::step, 0] * 1e3, "o", mfc="none", color="tab:red", ms=4,
                 label="averaging (eq 17)")
    d = result.averaging.criteria.contact_max_abs_y_m * 1e3
    ax1.axhline(d, color="0.5", lw=0.8, ls="-.")
    ax1.axhline(-d, color="0.5", lw=0.8, ls="-.")
    ax1.set_xlabel("t [s] (from the maximum of y)")
    ax1.set_ylabel("y [mm]")
    ax1.set_title(f"Fig 4 at {result.speed_ms * 3.6:.2f} km/h: "
                  f"max|y| {result.max_abs_y_avg_m * 1e3:.3g} vs {result.max_abs_y_sim_m * 1e3:.3g} mm")
    ax1.grid(alpha=0.3)
    ax1.legend(fontsize=7)
    if ax2 is not None:
        if len(result.t_sim_s):
            ax2.plot(result.x_sim[:, 0] * 1e3, result.x_sim[:, 1] * 1e3, "-", color="k", lw=1.2, label="simulation")
        if len(result.t_s):
            ax2.plot(result.x_avg[::step, 0] * 1e3, result.x_avg[::step, 1] * 1e3, "o", mfc="none", color="tab:red",
                     ms=4, label="averaging")
        ax2.set_xlabel("y [mm]")
        ax2.set_ylabel("dy/dt [mm/s]")
        ax2.set_title("phase portrait")
        ax2.grid(alpha=0.3)
        ax2.legend(fontsize=7)
    fig.tight_layout()
    return finish(fig, path)


# =============================================================================================
# Continuation: branch of cycles, Floquet multipliers, stability map
# =============================================================================================
_SPECIAL_STYLE = {
    "fold": ("o", "tab:red", "fold of cycles"),
    "grazing": ("D", "tab:purple", "grazing (max|y| = δ)"),
    "period_doubling": ("s", "tab:orange", "period doubling"),
    "neimark_sacker": ("^", "tab:green", "Neimark–Sacker"),
}


def _branch_x(result):
    if result.is_speed:
        return result.speed_kmh, "speed [km/h]", (lambda v: v * 3.6)
    scale = engineering(result.param)[0]
    return result.values * scale, eng_label(result.param), (lambda v: v * scale)


def branch_plot(result, path=None, ax=None, brute_force=None):
    """Amplitude max|y| [mm] of the cycles vs the parameter: stable solid, unstable dashed, the
    equilibrium (stable solid / unstable dashed at 0), the Hopf point and special points marked.

    ``brute_force``: optional (speeds_kmh, max_abs_lateral_m) of simulated cycles to overlay.
    """
    fig, ax = new_axes(ax)
    x, xlabel, conv = _branch_x(result)
    amp = result.max_abs_lateral_m * 1e3
    st = np.asarray(result.stable, bool)
    # draw runs of equal stability; each run includes its neighbour so the line is unbroken
    k = 0
    labelled = set()
    while k < x.size - 1:
        j = k
        while j + 1 < x.size - 1 and st[j + 1] == st[k]:
            j += 1
        lab = "stable cycles" if st[k] else "unstable cycles"
        ax.plot(x[k:j + 2], amp[k:j + 2], "-" if st[k] else "--", color="tab:blue",
                label=None if lab in labelled else lab)
        labelled.add(lab)
        k = j + 1
    if result.hopf is not None and result.hopf.status.ok:
        h = conv(result.hopf.value)
        lo, hi = (conv(v) for v in result.value_range)
        xmin = np.nanmin([lo, h] + ([x.min()] if x.size else []))
        xmax = np.nanmax([hi, h] + ([x.max()] if x.size else []))
        ax.plot([xmin, h], [0, 0], "-", color="k", lw=1.5, label="equilibrium (stable)")
        ax.plot([h, xmax], [0, 0], "--", color="k", lw=1.5, label="equilibrium (unstable)")
        ax.plot([h], [0], "*", color="tab:red", ms=12, label=f"Hopf ({result.hopf_type})")
    for kind, (m, c, lab) in _SPECIAL_STYLE.items():
        pts = result.points(kind)
        if pts:
            ax.plot([conv(p.value) for p in pts], [p.max_abs_lateral_m * 1e3 for p in pts], m, color=c, ms=8,
                    mfc="none" if kind == "grazing" else c, label=lab, zorder=5)
    if np.isfinite(result.grazing_level_m):
        ax.axhline(result.grazing_level_m * 1e3, color="grey", lw=0.8, ls=":", label="flange clearance δ")
    if brute_force is not None:
        bv, ba = brute_force
        ax.plot(np.asarray(bv), np.asarray(ba) * 1e3, "x", color="tab:gray", label="simulation (brute force)")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("max |y| [mm]")
    ax.set_title("Branch of hunting cycles")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return finish(fig, path)


def floquet_plot(result, path=None, ax=None):
    """Moduli of the nontrivial Floquet multipliers along the branch (log scale); |mu| = 1 marked."""
    fig, ax = new_axes(ax)
    x, xlabel, conv = _branch_x(result)
    mu = np.abs(result.floquet_multipliers[:, 1:])
    for j in range(mu.shape[1]):
        ax.semilogy(np.arange(x.size), np.maximum(mu[:, j], 1e-300), ".-", ms=3, label=f"|μ{j + 2}|")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("cycle index along the branch (arclength order)")
    ax.set_ylabel("|Floquet multiplier|")
    sec = ax.twiny()
    ticks = np.linspace(0, x.size - 1, min(6, x.size)).astype(int) if x.size else []
    sec.set_xlim(ax.get_xlim())
    sec.set_xticks(ticks)
    sec.set_xticklabels([f"{x[t]:.4g}" for t in ticks])
    sec.set_xlabel(xlabel)
    ax.set_title("Floquet multipliers along the branch (trivial μ = 1 omitted)", pad=28)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return finish(fig, path)


def stability_map_plot(result, path=None, ax=None):
    """Design chart: stable / bistable / hunting regions over (parameter, speed)."""
    fig, ax = new_axes(ax)
    v = result.values * engineering(result.name)[0]
    vc = result.hopf_speed_kmh
    vnl = result.nonlinear_critical_speed_kmh
    top = np.nanmax(vc) * 1.25 if np.any(np.isfinite(vc)) else 300.0
    ax.fill_between(v, 0, vnl, color="tab:green", alpha=0.25, label="stable")
    ax.fill_between(v, vnl, vc, color="tab:orange", alpha=0.35, label="bistable (depends on the disturbance)")
    ax.fill_between(v, vc, top, color="tab:red", alpha=0.25, label="hunting")
    ax.plot(v, vc, "-o", color="tab:red", ms=4, label="linear critical speed (Hopf)")
    ax.plot(v, vnl, "-s", color="tab:green", ms=4, label="nonlinear critical speed (fold of cycles)")
    ax.set_ylim(0.8 * np.nanmin(vnl) if np.any(np.isfinite(vnl)) else 0, top)
    ax.set_xlabel(eng_label(result.name))
    ax.set_ylabel("speed [km/h]")
    ax.set_title("Stability map")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return finish(fig, path)


# =============================================================================================
# Simulation: time histories and phase portrait of a Trajectory
# =============================================================================================
def trajectory_plot(result, path=None, ax=None, unit="kmh"):
    """Time histories of y [mm] and psi [mrad] and the phase portrait (y, yd) of a Trajectory.

    ``ax``: None (new 3-panel figure), a sequence of three axes (y(t), psi(t), phase portrait) or
    one axes (phase portrait only). Flange clearance +-delta is marked; the tail window of the
    steady measures (last quarter) is shaded. The speed in the title is in ``unit``.
    """
    k, label = speed_unit(unit)
    plt = _mpl()
    if ax is None:
        fig = plt.figure(figsize=(11, 6.5))
        gs = fig.add_gridspec(2, 2, width_ratios=(1.6, 1.0))
        axes = [fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0]), fig.add_subplot(gs[:, 1])]
    elif np.ndim(ax) == 0:
        axes = [None, None, ax]
        fig = ax.figure
    else:
        axes = list(ax)
        fig = axes[0].figure
    delta = result.provenance.params.get("delta") if result.provenance is not None else None
    t = result.t_s
    a, b = result.t_end_s - 0.25 * (result.t_end_s - result.t0_s), result.t_end_s
    title = f"{result.speed_ms * k:.1f} {label}" + (f", ramp {result.speed_rate * k:+.3g} {label}/s"
                                                         if result.speed_rate else "")
    if axes[0] is not None:
        ax0 = axes[0]
        ax0.plot(t, result.y_m * 1e3, lw=0.8, color="tab:blue")
        if delta:
            for s in (-1, 1):
                ax0.axhline(s * delta * 1e3, color="grey", lw=0.8, ls=":")
        ax0.axvspan(a, b, color="tab:orange", alpha=0.12, lw=0)
        ax0.set_ylabel("y [mm]")
        ax0.set_title(f"Simulation at {title} — {result.status.code}")
        ax0.grid(alpha=0.3)
    if axes[1] is not None:
        ax1 = axes[1]
        ax1.plot(t, result.psi_rad * 1e3, lw=0.8, color="tab:green")
        ax1.axvspan(a, b, color="tab:orange", alpha=0.12, lw=0)
        ax1.set_xlabel("t [s]")
        ax1.set_ylabel("ψ [mrad]")
        ax1.grid(alpha=0.3)
    ax2 = axes[2]
    ax2.plot(result.y_m * 1e3, result.yd_ms, lw=0.6, color="tab:blue", alpha=0.8)
    if result.poincare_t_s.size:
        m = result.model
        ax2.plot(result.poincare_states[:, m.lateral_index] * 1e3, result.poincare_states[:, m.phase_index], ".",
                 color="tab:red", ms=4,
                 label="Poincaré points (ẏ = 0, y > 0)")
        ax2.legend(fontsize=8, loc="lower left")
    if delta:
        for s in (-1, 1):
            ax2.axvline(s * delta * 1e3, color="grey", lw=0.8, ls=":")
    ax2.set_xlabel("y [mm]")
    ax2.set_ylabel("ẏ [m/s]")
    ax2.set_title("Phase portrait")
    ax2.grid(alpha=0.3)
    if ax is None:
        fig.tight_layout()
    return finish(fig, path)


__all__ = [
    "engineering", "eng_label", "eng_value", "speed_unit", "new_axes", "finish", "root_locus_plot",
    "critical_speed_map_plot", "bifurcation_diagram_plot", "study_plot", "amplitude_map_plot", "ramp_plot",
    "amplitude_speed_plot", "averaging_cycle_plot", "fig4_comparison_plot", "branch_plot", "floquet_plot",
    "stability_map_plot", "trajectory_plot",
]
