"""Figures of the stability dossier (``railhopf assess``): damping versus speed, the unstable
mode's shape per body, and the attractors' amplitude versus speed. The tornado chart and the
tolerance histogram are the analyses' own (``sensitivity.tornado_plot``, ``uq_plot``)."""

from __future__ import annotations

import math

import numpy as np

from ..plotting import finish, new_axes


def damping_plot(rows: list[dict], vc_kmh: float | None = None, path=None, ax=None):
    """Damping ratio of the least-damped oscillatory modes versus speed, coloured by frequency.

    Points, not lines: modes are ranked by damping at each speed, and joining rank k across
    speeds would draw crossings of two modes as kinks of one."""
    fig, ax = new_axes(ax)
    v = np.array([r["speed_kmh"] for r in rows], float)
    z = np.array([r["damping_ratio"] for r in rows], float)
    f = np.array([r["frequency_hz"] for r in rows], float)
    if v.size:
        sc = ax.scatter(v, z, c=f, s=10, cmap="viridis")
        fig.colorbar(sc, ax=ax, label="frequency [Hz]")
        first = np.array([r["rank"] == 1 for r in rows])
        ax.plot(v[first], z[first], color="k", lw=0.8, label="least damped")
    ax.axhline(0.0, color="k", lw=0.8)
    if vc_kmh is not None and math.isfinite(vc_kmh):
        ax.axvline(vc_kmh, color="tab:red", ls="--", lw=0.9, label=f"Vc = {vc_kmh:.1f} km/h")
    if z.size:
        ax.set_ylim(min(z.min(), 0.0) - 0.01, min(max(z.max(), 0.05), 0.5) + 0.01)
    ax.set_xlabel("speed V [km/h]")
    ax.set_ylabel("damping ratio ζ = −Re λ / |λ| [-]")
    ax.set_title("Least-damped modes of the straight run")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    return finish(fig, path)


def mode_shape_plot(bodies: list[dict], lateral: str, path=None):
    """Per body: its largest translation [m per m of lateral motion of ``lateral``] and rotation
    [rad per m] in the critical eigenvector, side by side (different units: two panels)."""
    from ..plotting import _mpl

    plt = _mpl()
    n = max(len(bodies), 1)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 0.4 * n + 1.6), sharey=True)
    names = [b["body"] for b in bodies][::-1]
    a1.barh(names, [b["translation_m_per_m"] for b in bodies][::-1], color="tab:blue")
    a2.barh(names, [b["rotation_rad_per_m"] for b in bodies][::-1], color="tab:orange")
    a1.set_xlabel(f"translation [m per m of {lateral}]")
    a2.set_xlabel(f"rotation [rad per m of {lateral}]")
    a1.set_title("Unstable mode at Vc: which bodies move")
    for ax in (a1, a2):
        ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    return finish(fig, path)


def attractor_plot(rows: list[dict], result: dict, path=None, ax=None):
    """Amplitude of every tested attractor versus speed (filled: persists; open: dies), with the
    bracket of the nonlinear critical speed and the linear critical speed."""
    fig, ax = new_axes(ax)
    chains = list(dict.fromkeys(r["chain"] for r in rows))
    for c in chains:
        rr = sorted((r for r in rows if r["chain"] == c and r.get("amplitude_m") is not None),
                    key=lambda r: r["speed_kmh"])
        per = [r for r in rr if r["verdict"] == "persists"]
        dies = [r for r in rr if r["verdict"] != "persists"]
        line, = ax.plot([r["speed_kmh"] for r in per], [r["amplitude_m"] * 1e3 for r in per], marker="o", ms=4,
                        lw=0.8, label=f"chain {c}")
        ax.plot([r["speed_kmh"] for r in dies], [r["amplitude_m"] * 1e3 for r in dies], ls="none", marker="o", ms=4,
                mfc="none", color=line.get_color())
    lo, hi = (result.get("nonlinear_bracket_ms") or [None, None])[:2]
    if lo is not None and hi is not None and math.isfinite(lo) and math.isfinite(hi):
        ax.axvspan(lo * 3.6, hi * 3.6, color="tab:green", alpha=0.25,
                   label=f"V_nl bracket [{lo * 3.6:.2f}, {hi * 3.6:.2f}] km/h")
    vnl = result.get("nonlinear_critical_speed_kmh")
    if vnl is not None and math.isfinite(vnl):
        ax.axvline(vnl, color="tab:green", lw=1.0, label=f"V_nl = {vnl:.2f} km/h")
    vc = result.get("linear_critical_speed_kmh")
    if vc is not None and math.isfinite(vc):
        ax.axvline(vc, color="tab:red", ls="--", lw=0.9, label=f"Vc = {vc:.2f} km/h")
    ax.set_xlabel("speed V [km/h]")
    ax.set_ylabel("amplitude max|y − y_eq| [mm]")
    ax.set_title("Hunting attractors followed down in speed")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return finish(fig, path)


__all__ = ["damping_plot", "mode_shape_plot", "attractor_plot"]
