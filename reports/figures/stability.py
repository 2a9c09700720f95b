"""The stability map: the margin of every equilibrium over (Fe, Fc), the unstable and failed
cases, and the critical loads marked by their kind; and its caption, which names only what the
map draws (:func:`stability_layers`)."""

from __future__ import annotations

import textwrap
from typing import Any, NamedTuple

import matplotlib
import numpy as np
import xarray as xr
from matplotlib import patches, patheffects
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from reports.data import RunData
from reports.figures.axes import load_axes
from reports.figures.style import COLOUR_MAPS, FAILED, FONT, HALO, new_figure
from reports.grids import StabilityGrids, stability_grids

CRITICAL_MARKERS = {"bifurcation": "D", "limit_point": "^"}
"""Marker of a critical load by its kind: the meaning of its ``critical_kind`` code in the
file's ``flag_meanings``. A kind not listed here, or not named by the file, gets a square."""


class StabilityLayers(NamedTuple):
    """What the stability map of a run draws over its margin: the one decision that both
    :func:`stability_map` and :func:`stability_caption` follow, so that the caption names only
    what is drawn."""

    zero_contour: bool
    """The dashed contour margin = 0 (the map has margins on both sides of zero, on a grid of
    at least 2 x 2 cases)."""
    unstable: bool
    """Open circles on the converged but unstable cases (there are some)."""
    failed: bool
    """Crosses on the cases that did not converge (there are some)."""
    critical: bool
    """The line of ``critical_Fe`` over Fc with its markers (it is finite at some Fc)."""
    no_margin: bool
    """Grey cells where the file has no margin (NaN somewhere)."""


def stability_layers(data: RunData) -> StabilityLayers | None:
    """What :func:`stability_map` draws for this run.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    StabilityLayers or None
        None when the workspace has no stability (:func:`reports.grids.stability_grids`).
    """
    grids = stability_grids(data)
    if grids is None:
        return None
    ws = data.workspace
    finite = grids.margin[np.isfinite(grids.margin)]
    crosses_zero = bool(finite.size and finite.min() < 0 < finite.max())
    critical = (
        "critical_Fe" in ws
        and ws["critical_Fe"].dims == ("Fc",)
        and bool(np.isfinite(ws["critical_Fe"].values.astype(float)).any())
    )
    return StabilityLayers(
        zero_contour=crosses_zero and ws.sizes["Fe"] > 1 and ws.sizes["Fc"] > 1,
        unstable=bool(grids.unstable.any()),
        failed=bool(grids.failed.any()),
        critical=critical,
        no_margin=bool(np.isnan(grids.margin).any()),
    )


def margin_label(ws: xr.Dataset, grids: StabilityGrids) -> str:
    """Colour-bar label of the margin: the quantity and unit as the file names them.

    The label is the variable's ``long_name`` up to its first parenthesis (the details, such
    as which mode of the unloaded cantilever sets the scale, stay in the caption), wrapped, with
    its ``units`` (dimensionless for CF's "1"); a file without a ``long_name`` gets the margin's
    page name and scale (:attr:`reports.grids.StabilityGrids.margin_source`).

    Parameters
    ----------
    ws : xarray.Dataset
        The workspace.
    grids : StabilityGrids
        Its stability variables.

    Returns
    -------
    str
    """
    source = grids.margin_source
    attrs = ws[source.variable].attrs
    if "long_name" in attrs:
        name = str(attrs["long_name"]).split(" (")[0].strip()
        units = str(attrs.get("units", "")).strip()
        unit = "dimensionless" if units in ("", "1") else units
    else:
        name, unit = source.name, source.scale
    return "\n".join(textwrap.wrap(f"{name} [{unit}]", 48)) + "\n(< 0 unstable)"


def stability_caption(data: RunData) -> str:
    """Caption of :func:`stability_map`: the margin it colours and, of the rest, only what it
    draws (:func:`stability_layers`).

    Parameters
    ----------
    data : RunData
        The loaded run; its workspace has stability variables.

    Returns
    -------
    str
    """
    grids = stability_grids(data)
    layers = stability_layers(data)
    assert grids is not None and layers is not None
    source = grids.margin_source
    meaning = str(data.workspace[source.variable].attrs.get("long_name", source.description))
    parts = [
        f"Colour: {source.name} of each case over (Fe, Fc) (workspace.nc {source.variable}: "
        f"{meaning}; below 0 unstable)."
    ]
    if layers.no_margin:
        parts.append(f"Grey: no {source.name} in the file.")
    if layers.zero_contour:
        parts.append("The dashed line is margin 0, the stability boundary.")
    if layers.unstable:
        parts.append("Open circles: converged but unstable (stable = 0).")
    else:
        parts.append("Every converged case is stable.")
    if layers.failed:
        parts.append("Crosses: not converged.")
    if layers.critical:
        parts.append(
            "The black line with markers is critical_Fe, the first tip load along the load "
            "path at that Fc where stability is lost, marked by its critical_kind."
        )
    elif "critical_Fe" in data.workspace:
        parts.append("No critical load was found (critical_Fe is NaN at every Fc).")
    return " ".join(parts)


def stability_map(data: RunData) -> Figure:
    """Stability margin over (Fe, Fc) with unstable and failed cases and the critical loads.

    The margin is the one :func:`reports.grids.stability_grids` picks (``conjugate_margin``
    [det T] or ``stability_margin`` [EI/L²]), named in the title and, as the file names it,
    in the colour bar (:func:`margin_label`). It is drawn on a sequential map with its zero
    contour (the stability boundary) as a dashed line when the map crosses zero, so the map
    keeps its meaning in grey. Fe is along x and Fc along y, as in every (Fe, Fc) map of the
    report; what is drawn is :func:`stability_layers`.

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
    layers = stability_layers(data)
    assert grids is not None and layers is not None
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    with matplotlib.rc_context(FONT):
        fig = new_figure(5.4, 3.9)
        ax = fig.add_subplot()
        handles = _margin(fig, ax, grids, layers, ws, fe, fc)
        handles += _cases(ax, grids, layers, fe, fc)
        if layers.critical:
            handles += _critical_loads(ax, ws, grids, fc)
        load_axes(ax)
        source = grids.margin_source
        ax.set_title(f"Stability of the equilibria reached (workspace.nc {source.variable})")
        if layers.no_margin:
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
    fig: Figure, ax: Any, grids: StabilityGrids, layers: StabilityLayers, ws: xr.Dataset,
    fe: np.ndarray, fc: np.ndarray,
) -> list[Any]:
    """The margin map with its colour bar (from zero, or the least margin below it, to the
    largest) and, when ``layers`` has it, the zero contour; returns the legend handles."""
    ax.set_facecolor("0.88")
    shown = np.ma.masked_invalid(grids.margin)
    finite = grids.margin[np.isfinite(grids.margin)]
    # the colours run from zero (critical) or below it to the largest margin: a map of margins
    # that differ by round-off alone is one colour, not a gradient over the last digits
    low = min(0.0, float(finite.min())) if finite.size else 0.0
    high = max(float(finite.max()), low + 1.0) if finite.size else 1.0
    mesh = ax.pcolormesh(fe, fc, shown.T, shading="nearest", cmap=COLOUR_MAPS["margin"],
                         vmin=low, vmax=high)
    fig.colorbar(mesh, ax=ax, label=margin_label(ws, grids))
    handles: list[Any] = []
    if layers.zero_contour:
        filled = np.where(np.isfinite(grids.margin), grids.margin, finite.max())
        ax.contour(fe, fc, filled.T, levels=[0.0], colors="k", linewidths=1.4,
                   linestyles="--")
        handles.append(Line2D([], [], color="k", ls="--", lw=1.4, label="margin = 0"))
    return handles


def _cases(
    ax: Any, grids: StabilityGrids, layers: StabilityLayers, fe: np.ndarray, fc: np.ndarray
) -> list[Any]:
    """Open circles on the unstable cases, crosses on the failed ones, as ``layers`` has them;
    returns the legend handles."""
    handles: list[Any] = []
    grid_fe, grid_fc = np.meshgrid(fe, fc, indexing="ij")
    if layers.unstable:
        ax.plot(
            grid_fe[grids.unstable],
            grid_fc[grids.unstable],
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
    if layers.failed:
        ax.plot(
            grid_fe[grids.failed], grid_fc[grids.failed], ls="none", path_effects=HALO, **FAILED
        )
        handles.append(Line2D([], [], ls="none", label="not converged", **FAILED))
    return handles


def _critical_loads(
    ax: Any, ws: xr.Dataset, grids: StabilityGrids, fc: np.ndarray
) -> list[Any]:
    """The line of ``critical_Fe`` over Fc with a marker per kind (:data:`CRITICAL_MARKERS`),
    in the order of the file's codes (the caller has checked that it is finite somewhere,
    :attr:`StabilityLayers.critical`); returns the legend handles."""
    handles: list[Any] = []
    ax.plot(ws["critical_Fe"].values.astype(float), fc, color="k", lw=1.6, path_effects=HALO)
    codes = sorted({c["code"] for c in grids.critical}, key=lambda k: (k is None, k))
    for code in codes:
        rows = [c for c in grids.critical if c["code"] == code]
        marker = CRITICAL_MARKERS.get(rows[0]["kind"], "s")
        label = rows[0]["kind_name"] if code is not None else "kind not recorded"
        ax.plot(
            [c["Fe"] for c in rows],
            [c["Fc"] for c in rows],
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
