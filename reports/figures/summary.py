"""The summary figure under the verdict: the run at a glance, in three panels.

(a) the tip workspace at equal x–z scale with the study's polynomial curves over it; (b) the
signed difference study − rod of the tip x over (Fe, Fc), diverging map centred on zero; (c)
rod vs FEM tips when the run has a validation, else the surrogates' prediction intervals. A
panel whose data the run lacks is left out.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from reports.data import RunData
from reports.figures.axes import load_axes, signed_map, x_z_axes
from reports.figures.style import FONT, MM, PALETTE, colour_map, new_figure
from reports.figures.workspace import study_tips
from reports.grids import converged_grid, study_difference, tip_xz

WIDTHS = {"_workspace": 4.0, "_study_difference": 3.2, "_fem": 3.2, "_intervals": 2.6}
"""Width of each panel [in]: the workspace is wide and flat at equal scale, so it gets most."""
HEIGHT = 2.8
"""Height of the figure [in]: with the verdict above it, inside a laptop's first screen."""


def _workspace(data: RunData, ax: Any, fig: Figure) -> None:
    """Panel (a): rod tips on lines of constant Fe, the study's lines dashed, equal scale."""
    x, z, positions = tip_xz(data)
    ok = converged_grid(data)
    fe = data.workspace["Fe"].values.astype(float)
    cmap = colour_map("fe")
    shown_x, shown_z = np.where(ok, x, np.nan) * MM, np.where(ok, z, np.nan) * MM
    for i in range(len(fe)):
        colour = cmap((fe[i] - fe.min()) / (np.ptp(fe) or 1.0))
        ax.plot(shown_x[i], shown_z[i], "-", color=colour, lw=1.0)
    limits_x, limits_z = x.ravel() * MM, z.ravel() * MM
    study = study_tips(data, positions)
    if study:
        for k in range(study[0].shape[0]):
            ax.plot(study[0][k], study[1][k], color="k", lw=0.9, ls=(0, (4, 2)),
                    label="study, Tables 1–2" if k == 0 else None)
        limits_x = np.concatenate([limits_x, study[0].ravel()])
        limits_z = np.concatenate([limits_z, study[1].ravel()])
        ax.legend(loc="upper left", frameon=False)
    x_z_axes(ax, limits_x, limits_z)
    ax.set_title(f"(a) Tip workspace, $F_e$ {fe.min():g}–{fe.max():g} N (colour)")


def _study_difference(data: RunData, ax: Any, fig: Figure) -> None:
    """Panel (b): Table 1's x minus our rod's over (Fe, Fc), in mm."""
    ws = data.workspace
    diff = study_difference(data, "x") * MM
    signed_map(fig, ax, ws["Fe"].values.astype(float), ws["Fc"].values.astype(float), diff,
               "study − rod, tip $x$ [mm]")
    load_axes(ax)
    ax.set_title("(b) Study (Table 1) − rod, tip $x$")


def _fem(data: RunData, ax: Any, fig: Figure) -> None:
    """Panel (c): rod and FEM tips at the validation points, over the rod's tips."""
    val = data.validation
    assert val is not None
    ok = val["converged"].values.astype(int) == 1
    rod = np.stack([val["rod_x"].values, val["rod_z"].values], axis=1).astype(float) * MM
    fem = np.stack([val["fem_x"].values, val["fem_z"].values], axis=1).astype(float) * MM
    x, z, positions = tip_xz(data)
    if positions:
        ax.plot(x.ravel() * MM, z.ravel() * MM, ".", color="0.85", ms=2)
    ax.plot(rod[:, 0], rod[:, 1], "o", color=PALETTE["blue"], ms=4.5, label="rod")
    ax.plot(fem[ok, 0], fem[ok, 1], "^", color=PALETTE["orange"], mec="k", mew=0.4, ms=5,
            label="FEM")
    if not ok.all():
        ax.plot(fem[~ok, 0], fem[~ok, 1], "^", mfc="none", mec=PALETTE["vermillion"], mew=1.6,
                ms=6, label="FEM, not converged")
    xs = np.concatenate([rod[:, 0], fem[:, 0], x.ravel() * MM if positions else []])
    zs = np.concatenate([rod[:, 1], fem[:, 1], z.ravel() * MM if positions else []])
    x_z_axes(ax, xs, zs)
    ax.legend(loc="upper left", frameon=False, handletextpad=0.2, borderaxespad=0.2)
    ax.set_title("(c) Rod vs 3D FEM tips")


def _intervals(rows: list[dict[str, Any]], data: RunData, ax: Any, fig: Figure) -> None:
    """Panel (c) without FEM: the surrogates' prediction-interval half widths, in mm."""
    names = [r["name"] for r in rows]
    at = np.arange(len(rows))
    ax.bar(at - 0.2, [r["mean"] * MM for r in rows], 0.4, color=PALETTE["sky"], label="mean")
    ax.bar(at + 0.2, [r["max"] * MM for r in rows], 0.4, color=PALETTE["blue"], label="max")
    ax.set_xticks(at, names)
    ax.set_ylabel("interval half width [mm]")
    ax.legend(frameon=False)
    ax.set_title(f"(c) Surrogates' {100 * rows[0]['level']:g} %\nprediction intervals")


def panels(
    data: RunData, intervals: list[dict[str, Any]]
) -> list[Callable[[RunData, Any, Figure], None]]:
    """The panels this run can show, in order.

    Parameters
    ----------
    data : RunData
        The loaded run.
    intervals : list of dict
        The surrogates' prediction intervals (:func:`reports.page.uncertainty.surrogate_rows`:
        ``name``, ``level``, ``mean``, ``max``), drawn when the run has no FEM.

    Returns
    -------
    list of callable
        Each draws one panel on ``(data, ax, fig)``.
    """
    out: list[Callable[[RunData, Any, Figure], None]] = [_workspace]
    if data.study_evaluated:
        out.append(_study_difference)
    if data.validation is not None and int(data.validation["converged"].sum()) > 0:
        out.append(_fem)
    elif intervals:
        out.append(partial(_intervals, intervals))
    return out


def summary(data: RunData, intervals: list[dict[str, Any]]) -> Figure:
    """The run at a glance (:func:`panels`), side by side.

    Parameters
    ----------
    data : RunData
        The loaded run.
    intervals : list of dict
        The surrogates' prediction intervals, as for :func:`panels`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    drawn = panels(data, intervals)
    widths = [WIDTHS[getattr(draw, "func", draw).__name__] for draw in drawn]
    with matplotlib.rc_context(FONT):
        fig = new_figure(sum(widths), HEIGHT)
        grid = fig.add_gridspec(1, len(drawn), width_ratios=widths)
        for k, draw in enumerate(drawn):
            draw(data, fig.add_subplot(grid[0, k]), fig)
    return fig
