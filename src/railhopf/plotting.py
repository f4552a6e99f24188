"""Every figure of railhopf. matplotlib is imported lazily here and nowhere else.

Each ``*_plot(result, path=None, ax=None)`` draws on ``ax`` (or a new figure), saves to ``path``
when given, and returns the matplotlib Figure.
"""

from __future__ import annotations

import numpy as np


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
    return fig


def root_locus_plot(result, path=None, ax=None):
    """Root locus of A(V): eigenvalues in the complex plane coloured by speed [km/h]."""
    fig, ax = new_axes(ax)
    ev = result.eigenvalues
    v = np.repeat(result.speeds_kmh[:, None], ev.shape[1], axis=1)
    sc = ax.scatter(ev.real.ravel(), ev.imag.ravel() / (2 * np.pi), c=v.ravel(), s=8, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="speed [km/h]")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlabel("real part [1/s]")
    ax.set_ylabel("imaginary part / 2π [Hz]")
    ax.set_title(f"Root locus ({result.provenance.variant})")
    ax.grid(alpha=0.3)
    return finish(fig, path)


def critical_speed_map_plot(result, path=None, ax=None):
    """Contour plot of the linear critical speed over two parameters."""
    fig, ax = new_axes(ax)
    X, Y = np.meshgrid(result.values1, result.values2, indexing="ij")
    cs = ax.contourf(X, Y, result.critical_speed_kmh, levels=20, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="linear critical speed [km/h]")
    c = ax.contour(X, Y, result.critical_speed_kmh, levels=10, colors="k", linewidths=0.5)
    ax.clabel(c, fmt="%.0f", fontsize=7)
    ax.set_xlabel(result.name1)
    ax.set_ylabel(result.name2)
    ax.set_title("Linear critical speed")
    return finish(fig, path)
