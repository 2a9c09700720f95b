"""Axes shared by several figures: round ticks, x–z plots in millimetres, maps over (Fe, Fc)."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib import colors
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from reports.figures.style import COLOUR_MAPS


def round_ticks(ax: Any) -> None:
    """At most about six ticks per axis, at multiples of 1, 2, 2.5 or 5 times a power of ten.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes whose x and y ticks are set.
    """
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 2.5, 5, 10]))


def _tight_limits(ax: Any, x: np.ndarray, y: np.ndarray, pad: float = 0.04) -> None:
    """Axis limits hugging the finite data, with ``pad`` of the larger span on each side."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    if x.size == 0 or y.size == 0:
        return
    span = max(float(np.ptp(x)), float(np.ptp(y)), 1e-9)
    ax.set_xlim(x.min() - pad * span, x.max() + pad * span)
    ax.set_ylim(y.min() - pad * span, y.max() + pad * span)


def x_z_axes(ax: Any, x: np.ndarray, z: np.ndarray) -> None:
    """An x-z plot in millimetres: equal scales, limits hugging the data, round ticks, grid.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    x, z : numpy.ndarray
        Every x and z the plot shows [mm] (NaN ignored).
    """
    _tight_limits(ax, x, z)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    round_ticks(ax)
    ax.grid(True, lw=0.4, alpha=0.5)


def x_z_height(x: np.ndarray, z: np.ndarray, width: float, *, extra: float = 1.2) -> float:
    """Figure height for an equal-aspect x-z plot of axes width ``width``.

    Parameters
    ----------
    x, z : numpy.ndarray
        Every x and z the plot shows (any one length unit; NaN ignored).
    width : float
        Width of the axes [in].
    extra : float, optional
        Height added for titles, labels and legend [in].

    Returns
    -------
    float
        Height [in], between 2.6 and 8.
    """
    x, z = np.asarray(x, float), np.asarray(z, float)
    xs, zs = np.ptp(x[np.isfinite(x)]), np.ptp(z[np.isfinite(z)])
    ratio = float(zs / xs) if xs > 0 else 1.0
    return float(np.clip(width * ratio + extra, 2.6, 8.0))


def load_axes(ax: Any) -> None:
    """Axes of a map over (Fe, Fc): labels in newtons and round ticks.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes, Fe along x and Fc along y.
    """
    ax.set_xlabel("$F_e$ [N]")
    ax.set_ylabel("$F_c$ [N]")
    round_ticks(ax)


def signed_map(
    fig: Figure, ax: Any, fe: np.ndarray, fc: np.ndarray, values: np.ndarray, label: str
) -> None:
    """A signed quantity over (Fe, Fc): diverging map centred on zero (white at zero, so the
    sign reads at a glance), labelled contours, bold zero line.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (for the colour bar).
    ax : matplotlib.axes.Axes
        The axes drawn on.
    fe, fc : numpy.ndarray
        The grid's tip loads, shape (nFe,), and chamber forces, shape (nFc,) [N].
    values : numpy.ndarray
        The quantity, shape (nFe, nFc), in the units of ``label`` (NaN: not drawn).
    label : str
        Label of the colour bar.
    """
    shown = np.ma.masked_invalid(values)
    mesh = ax.pcolormesh(
        fe,
        fc,
        shown.T,
        shading="gouraud" if fe.size > 1 and fc.size > 1 else "nearest",
        cmap=COLOUR_MAPS["signed"],
        norm=colors.CenteredNorm(0.0),
        rasterized=True,  # a smooth map as one image in SVG/PDF, not thousands of triangles
    )
    fig.colorbar(mesh, ax=ax, label=label)
    finite = values[np.isfinite(values)]
    if finite.size and fe.size > 1 and fc.size > 1:
        levels = MaxNLocator(nbins=7, steps=[1, 2, 2.5, 5, 10]).tick_values(
            float(finite.min()), float(finite.max())
        )
        levels = levels[(levels > finite.min()) & (levels < finite.max())]
        filled = np.where(np.isfinite(values), values, np.nanmean(finite))
        if levels.size:
            widths = [1.6 if abs(level) < 1e-12 else 0.5 for level in levels]
            lines = ax.contour(fe, fc, filled.T, levels=levels, colors="k", linewidths=widths)
            ax.clabel(lines, fmt="%g", fontsize=7)
