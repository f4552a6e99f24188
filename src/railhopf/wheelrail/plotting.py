"""Figures of the contact geometry and the equivalent conicity (matplotlib imported here only).

Every function leaves matplotlib's global state (rcParams, the current figure) as it found it
and returns the figure; given ``path`` it saves the figure there and closes it.
"""

from __future__ import annotations

import numpy as np


def _figure(nrows, ncols, size):
    from matplotlib.figure import Figure

    # a Figure without pyplot: nothing global is touched (no current figure, no backend switch)
    return Figure(figsize=size, layout="constrained"), nrows, ncols


def _save(fig, path):
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


def plot_geometry(geom, path=None, *, conicity=None):
    """Contact positions on wheel and rail, Delta r, contact angles (and tan(gamma_e)) versus y.

    Parameters
    ----------
    geom : ContactGeometry
    path : str or Path, optional
        Where to save the figure (.png, .svg, .pdf).
    conicity : ConicityResult, optional
        Adds a fourth panel, tan(gamma_e) versus amplitude.
    """
    fig, _, _ = _figure(2, 2, (10, 7))
    axs = fig.subplots(2, 2)
    y = geom.y_m * 1e3
    ax = axs[0, 0]
    for side, ls in (("right", "-"), ("left", "--")):
        w = geom.side(side)
        ax.plot(y, w.contact_y_wheel_m * 1e3, ls, color="C0", label=f"{side} wheel")
        ax.plot(y, w.contact_y_rail_m * 1e3, ls, color="C1", label=f"{side} rail")
        two = np.asarray(w.two_point)
        if two.any():
            ax.plot(y[two], w.secondary_y_wheel_m[two] * 1e3, ".", color="C3", ms=3,
                    label=f"{side}: second point (two-point contact)")
    for j in geom.jumps:
        ax.axvline(j.y_interval_m[0] * 1e3, color="0.8", lw=0.8, zorder=0)
    ax.set(xlabel="wheelset lateral displacement y [mm]", ylabel="contact position [mm] (< 0: flange / gauge side)",
           title="contact points")
    ax.legend(fontsize=7)
    ax = axs[0, 1]
    ax.plot(y, geom.delta_r_m * 1e3)
    ax.set(xlabel="y [mm]", ylabel="Δr = r_right − r_left [mm]", title="rolling-radius difference")
    ax = axs[1, 0]
    ax.plot(y, geom.right.contact_angle_rad, label="right")
    ax.plot(y, geom.left.contact_angle_rad, "--", label="left")
    ax.set(xlabel="y [mm]", ylabel="contact angle [rad]", title="contact angle")
    ax.legend(fontsize=7)
    ax = axs[1, 1]
    if conicity is not None:
        _conicity_axes(ax, conicity)
    else:
        ax.plot(y, geom.roll_rad * 1e3)
        ax.set(xlabel="y [mm]", ylabel="roll angle [mrad]", title="wheelset roll")
    return _save(fig, path)


def _conicity_axes(ax, res):
    ok = np.isfinite(res.tan_gamma_e)
    ax.plot(res.amplitude_m[ok] * 1e3, res.tan_gamma_e[ok], "o-", ms=3)
    ax.set(xlabel="amplitude ŷ [mm]", ylabel="tan γe", title="equivalent conicity (EN 15302)")


def plot_conicity(res, ax=None, path=None):
    """tan(gamma_e) versus amplitude; on ``ax`` if given (returned), else a new figure."""
    if ax is not None:
        _conicity_axes(ax, res)
        return ax
    fig, _, _ = _figure(1, 1, (5, 4))
    _conicity_axes(fig.subplots(), res)
    return _save(fig, path)


__all__ = ["plot_geometry", "plot_conicity"]
