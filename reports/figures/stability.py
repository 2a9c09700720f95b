"""The stability map: the margin of every equilibrium over (Fc, Fe), the unstable and failed
cases, and the critical loads marked by their kind."""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
import xarray as xr
from matplotlib import patches, patheffects
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from reports.data import RunData
from reports.figures.axes import round_ticks
from reports.figures.style import COLOUR_MAPS, FAILED, FONT, HALO, new_figure
from reports.grids import StabilityGrids, stability_grids

CRITICAL_MARKERS = {"bifurcation": "D", "limit_point": "^"}
"""Marker of a critical load by its kind: the meaning of its ``critical_kind`` code in the
file's ``flag_meanings``. A kind not listed here, or not named by the file, gets a square."""


def stability_map(data: RunData) -> Figure:
    """Stability margin over (Fc, Fe) with unstable and failed cases and the critical loads.

    The margin is the one :func:`reports.grids.stability_grids` picks (``conjugate_margin``
    [det T] or ``stability_margin`` [EI/L²]), named in the title and the colour bar. It is
    drawn on a sequential map with its zero contour (the stability boundary) as a dashed line,
    so the map keeps its meaning in grey.

    Parameters
    ----------
    data : RunData
        The loaded run; its workspace must hold ``stable`` and a margin of
        :data:`reports.grids.MARGINS` (:func:`reports.grids.stability_grids` is not None).

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    grids = stability_grids(data)
    assert grids is not None
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    with matplotlib.rc_context(FONT):
        fig = new_figure(5.4, 3.9)
        ax = fig.add_subplot()
        handles = _margin(fig, ax, grids, fe, fc)
        handles += _cases(ax, grids, fe, fc)
        handles += _critical_loads(ax, ws, grids, fc)
        ax.set_xlabel("$F_c$ [N]")
        ax.set_ylabel("$F_e$ [N]")
        round_ticks(ax)
        source = grids.margin_source
        ax.set_title(f"Stability of the equilibria reached (workspace.nc {source.variable})")
        if np.isnan(grids.margin).any():
            handles.append(patches.Patch(fc="0.88", ec="0.6", label=f"no {source.name}"))
        if handles:
            ax.legend(
                handles=handles,
                loc="upper center",
                bbox_to_anchor=(0.5, -0.16),
                ncol=min(len(handles), 3),
                frameon=False,
            )
    return fig


def _margin(
    fig: Figure, ax: Any, grids: StabilityGrids, fe: np.ndarray, fc: np.ndarray
) -> list[Any]:
    """The margin map with its colour bar (from zero, or the least margin below it, to the
    largest) and, when the map crosses it, the zero contour; returns the legend handles."""
    ax.set_facecolor("0.88")
    shown = np.ma.masked_invalid(grids.margin)
    finite = grids.margin[np.isfinite(grids.margin)]
    # the colours run from zero (critical) or below it to the largest margin: a map of margins
    # that differ by round-off alone is one colour, not a gradient over the last digits
    low = min(0.0, float(finite.min())) if finite.size else 0.0
    high = max(float(finite.max()), low + 1.0) if finite.size else 1.0
    mesh = ax.pcolormesh(fc, fe, shown, shading="nearest", cmap=COLOUR_MAPS["margin"],
                         vmin=low, vmax=high)
    source = grids.margin_source
    fig.colorbar(mesh, ax=ax, label=f"{source.name}\n({source.scale}; < 0 unstable)")
    handles: list[Any] = []
    if finite.size and finite.min() < 0 < finite.max() and fe.size > 1 and fc.size > 1:
        filled = np.where(np.isfinite(grids.margin), grids.margin, finite.max())
        ax.contour(fc, fe, filled, levels=[0.0], colors="k", linewidths=1.4, linestyles="--")
        handles.append(Line2D([], [], color="k", ls="--", lw=1.4, label="margin = 0"))
    return handles


def _cases(ax: Any, grids: StabilityGrids, fe: np.ndarray, fc: np.ndarray) -> list[Any]:
    """Open circles on the unstable cases, crosses on the failed ones; returns the legend
    handles."""
    handles: list[Any] = []
    grid_fe, grid_fc = np.meshgrid(fe, fc, indexing="ij")
    if grids.unstable.any():
        ax.plot(
            grid_fc[grids.unstable],
            grid_fe[grids.unstable],
            "o",
            mfc="none",
            mec="w",
            mew=1.6,
            ms=7,
            ls="none",
            path_effects=[patheffects.withStroke(linewidth=3.0, foreground="k")],
        )
        handles.append(
            Line2D([], [], marker="o", mfc="none", mec="k", mew=1.6, ls="none", label="unstable")
        )
    if grids.failed.any():
        ax.plot(
            grid_fc[grids.failed], grid_fe[grids.failed], ls="none", path_effects=HALO, **FAILED
        )
        handles.append(Line2D([], [], ls="none", label="not converged", **FAILED))
    return handles


def _critical_loads(
    ax: Any, ws: xr.Dataset, grids: StabilityGrids, fc: np.ndarray
) -> list[Any]:
    """The line of ``critical_Fe`` over Fc with a marker per kind (:data:`CRITICAL_MARKERS`),
    in the order of the file's codes; returns the legend handles."""
    handles: list[Any] = []
    if "critical_Fe" not in ws or ws["critical_Fe"].dims != ("Fc",):
        return handles
    crit = ws["critical_Fe"].values.astype(float)
    if not np.isfinite(crit).any():
        return handles
    ax.plot(fc, crit, color="k", lw=1.6, path_effects=HALO)
    codes = sorted({c["code"] for c in grids.critical}, key=lambda k: (k is None, k))
    for code in codes:
        rows = [c for c in grids.critical if c["code"] == code]
        marker = CRITICAL_MARKERS.get(rows[0]["kind"], "s")
        label = rows[0]["kind_name"] if code is not None else "kind not recorded"
        ax.plot(
            [c["Fc"] for c in rows],
            [c["Fe"] for c in rows],
            marker,
            color="k",
            mec="w",
            mew=1.2,
            ms=7,
            ls="none",
        )
        handles.append(
            Line2D(
                [],
                [],
                marker=marker,
                color="k",
                mfc="k",
                mec="w",
                lw=1.6,
                path_effects=HALO,
                label=f"critical $F_e$: {label}",
            )
        )
    return handles
