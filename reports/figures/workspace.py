"""The workspace figures: centrelines at one tip load (the study's Fig. 4A) and the tip
workspace read by lines of constant Fe and of constant Fc (the study's Fig. 4B)."""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
from matplotlib import cm, colors
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from reports.data import RunData
from reports.figures.axes import x_z_axes, x_z_height
from reports.figures.style import FAILED, FONT, HALO, MM, colour_map, new_figure
from reports.grids import centerlines_at, converged_grid, output_on_grid, tip_band, tip_xz
from reports.surrogates import on_lines


def pick_fe_index(data: RunData) -> int:
    """Index of the tip load shown in the centreline figure (the grid value nearest mid-range).

    Parameters
    ----------
    data : RunData
        The loaded run; the choice is made on its ``Fe`` coordinate.

    Returns
    -------
    int
        Index into the ``Fe`` coordinate.
    """
    fe = data.workspace["Fe"].values.astype(float)
    return int(np.argmin(np.abs(fe - 0.5 * (fe.min() + fe.max()))))


def centerlines(data: RunData, fe_index: int) -> Figure:
    """Deformed centrelines at one tip load for every chamber force (the study's Fig. 4A).

    Parameters
    ----------
    data : RunData
        The loaded run with a ``centerline`` variable.
    fe_index : int
        Index of the tip load into the ``Fe`` coordinate.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    fc, lines, ok = centerlines_at(data, fe_index)
    norm = colors.Normalize(fc.min(), fc.max())
    cmap = colour_map("fc")
    x_all, z_all = lines[:, :, 0] * MM, lines[:, :, 2] * MM
    with matplotlib.rc_context(FONT):
        fig = new_figure(4.6, min(x_z_height(x_all, z_all, 3.3, extra=0.9), 6.4))
        ax = fig.add_subplot()
        for j in range(len(fc)):
            x, z = x_all[j], z_all[j]
            if ok[j]:
                ax.plot(x, z, color=cmap(norm(fc[j])), lw=1.3)
                ax.plot(x[-1], z[-1], "o", mfc="none", mec="k", ms=4.5, mew=0.9)
            else:
                ax.plot(x, z, color="0.5", lw=1.0, ls="--")
                ax.plot(x[-1], z[-1], ls="none", **FAILED)
        ax.plot(0, 0, "k^", ms=6)
        x_z_axes(ax, np.append(x_all, 0.0), np.append(z_all, 0.0))
        fe = float(data.workspace["Fe"].values[fe_index])
        ax.set_title(f"Centrelines at $F_e$ = {fe:.3g} N for every $F_c$")
        fig.colorbar(cm.ScalarMappable(norm, cmap), ax=ax, label="$F_c$ [N]", shrink=0.85)
        handles = [
            Line2D([], [], marker="o", mfc="none", mec="k", ls="none", label="tip"),
            Line2D([], [], marker="^", color="k", ls="none", label="clamp"),
        ]
        if not ok.all():
            handles.append(Line2D([], [], ls="--", color="0.5", label="not converged", **FAILED))
        ax.legend(handles=handles, loc="lower left")
    return fig


def _label_line(ax: Any, x: float, y: float, text: str) -> None:
    """A small label at (x, y) with a white halo."""
    ax.annotate(
        text,
        (x, y),
        textcoords="offset points",
        xytext=(2, -9),
        fontsize=7,
        color="0.25",
        path_effects=HALO,
    )


def _fc_labels(fc: np.ndarray, count: int = 6) -> set[int]:
    """Indices of about ``count`` round chamber forces to label (always the first and last)."""
    locator = MaxNLocator(nbins=count - 1, steps=[1, 2, 2.5, 5, 10])
    ticks = locator.tick_values(float(fc.min()), float(fc.max()))
    picked = {int(np.argmin(np.abs(fc - t))) for t in ticks if fc.min() <= t <= fc.max()}
    return picked | {0, len(fc) - 1}


def workspace_lines(data: RunData) -> Figure:
    """Tip positions over the grid, read by Fe and by Fc (the study's Fig. 4B).

    Solid coloured lines join the tips at one tip load Fe (Fc increasing to the right, as in
    the study); thin grey lines join the tips at one chamber force Fc, labelled in N. With the
    study's polynomials in the run (``fit.json`` ``study``, evaluated in ``surrogates.nc``),
    the study's own lines of constant Fe are drawn dashed over ours. With workspace.nc's
    ``[uncertainty]`` band, each converged tip carries an error bar in x and one in z from the
    band's low to its high end (a :class:`~matplotlib.collections.LineCollection` with gid
    ``parameter_band``, one segment per bar).

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    x, z, positions = tip_xz(data)
    ok = converged_grid(data)
    shown_x, shown_z = np.where(ok, x, np.nan) * MM, np.where(ok, z, np.nan) * MM
    study = study_tips(data, positions)
    band = tip_band(data)
    limits_x = np.concatenate([x.ravel() * MM, study[0].ravel() if study else []])
    limits_z = np.concatenate([z.ravel() * MM, study[1].ravel() if study else []])
    if band is not None:
        limits_x = np.concatenate([limits_x, *(b[ok] * MM for b in band[:2])])
        limits_z = np.concatenate([limits_z, *(b[ok] * MM for b in band[2:])])
    norm = colors.Normalize(fe.min(), fe.max())
    cmap = colour_map("fe")
    with matplotlib.rc_context(FONT):
        fig = new_figure(6.6, x_z_height(limits_x, limits_z, 5.0, extra=1.5))
        ax = fig.add_subplot()
        labelled = _fc_labels(fc)
        for j in range(len(fc)):
            ax.plot(shown_x[:, j], shown_z[:, j], color="0.3", lw=0.5, zorder=3)
            finite = np.flatnonzero(np.isfinite(shown_x[:, j]) & np.isfinite(shown_z[:, j]))
            if j in labelled and finite.size:  # at the largest tip load it reached
                _label_line(ax, shown_x[finite[-1], j], shown_z[finite[-1], j], f"{fc[j]:g}")
        for i in range(len(fe)):
            colour = cmap(norm(fe[i]))
            ax.plot(shown_x[i], shown_z[i], "o-", color=colour, lw=1.1, ms=2.6, zorder=2)
        handles: list[Any] = [
            Line2D([], [], color=cmap(0.5), marker="o", ms=3, lw=1.1, label="constant $F_e$"),
            Line2D([], [], color="0.3", lw=0.5, label="constant $F_c$ (labels: $F_c$ in N)"),
        ]
        if study:
            sx, sz, study_fe = study
            for i in range(sx.shape[0]):
                ax.plot(sx[i], sz[i], color="k", lw=1.0, ls=(0, (4, 2)), zorder=4)
                ax.annotate(
                    f"$F_e$ = {study_fe[i]:g}",
                    (sx[i, -1], sz[i, -1]),
                    textcoords="offset points",
                    xytext=(3, -3),
                    fontsize=7,
                    path_effects=HALO,
                )
            handles.append(
                Line2D(
                    [],
                    [],
                    color="k",
                    lw=1.0,
                    ls=(0, (4, 2)),
                    label="study, Tables 1–2 (at the labelled $F_e$)",
                )
            )
        if band is not None:
            handles.append(_band_bars(ax, band, x, z, ok, cmap(norm(ws["Fe"].values))))
        if not ok.all():
            ax.plot(x[~ok] * MM, z[~ok] * MM, ls="none", zorder=4, **FAILED)
            handles.append(Line2D([], [], ls="none", label="not converged", **FAILED))
        x_z_axes(ax, limits_x, limits_z)
        if not positions:
            ax.set_xlabel("$u_x$ [mm] (tip displacement: the file has no tip position)")
            ax.set_ylabel("$u_z$ [mm]")
        ax.set_title("Tip workspace: lines of constant $F_e$ (colour) and of constant $F_c$")
        fig.colorbar(cm.ScalarMappable(norm, cmap), ax=ax, label="$F_e$ [N]", shrink=0.9)
        ax.legend(
            handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, frameon=False
        )
    return fig


def _band_bars(ax: Any, band: tuple[np.ndarray, ...], x: np.ndarray, z: np.ndarray,
               ok: np.ndarray, fe_colours: np.ndarray) -> Line2D:
    """Error bars of the tip band at each converged tip with a finite band, in x and in z,
    coloured by the tip load; returns the legend's handle."""
    x_lo, x_hi, z_lo, z_hi = (b * MM for b in band)
    xs, zs = x * MM, z * MM
    segments, colours = [], []
    for i, j in zip(*np.nonzero(ok), strict=True):
        if np.isfinite([x_lo[i, j], x_hi[i, j]]).all():
            segments.append([(x_lo[i, j], zs[i, j]), (x_hi[i, j], zs[i, j])])
            colours.append(fe_colours[i])
        if np.isfinite([z_lo[i, j], z_hi[i, j]]).all():
            segments.append([(xs[i, j], z_lo[i, j]), (xs[i, j], z_hi[i, j])])
            colours.append(fe_colours[i])
    bars = LineCollection(segments, colors=colours, linewidths=0.9, alpha=0.55, zorder=1)
    bars.set_gid("parameter_band")
    ax.add_collection(bars)
    return Line2D([], [], color="0.35", lw=0.9, alpha=0.7, marker="+", ms=7,
                  label="error bars: band over the uncertain inputs")


def study_tips(data: RunData, positions: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The study's polynomial tips [mm] on about four lines of constant Fe within its interval
    (``surrogates.nc``'s lines, fine in Fc), with those tip loads [N]; None without the
    study's polynomials evaluated.

    Table 1 gives the tip x, Table 2 the vertical displacement; it is drawn at the rest
    height of our tip (``z - uz``) when the plot shows positions.
    """
    if not data.study_evaluated:
        return None
    assert data.surrogates is not None and data.study_block is not None
    fe = data.workspace["Fe"].values.astype(float)
    fe_lo, fe_hi = data.study_block["interval"]["Fe"]
    inside = np.flatnonzero((fe >= fe_lo - 1e-9) & (fe <= fe_hi + 1e-9))
    if inside.size == 0:
        return None
    lines = inside[sorted(_fc_labels(fe[inside], count=4))]
    fe_in = fe[lines]
    sx = on_lines(data.surrogates, "x", lines)
    sz = on_lines(data.surrogates, "z", lines)
    if positions:
        rest = float(np.nanmedian(output_on_grid(data, "z") - output_on_grid(data, "uz")))
        sz = sz + rest
    return sx * MM, sz * MM, fe_in
