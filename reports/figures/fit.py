"""The fit figures: the fitted surfaces over the rod data (the study's Fig. 5), the
cross-validation curves, the surrogate's error maps and the study's polynomials minus our rod."""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
from matplotlib import colors
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import PathPatch, Rectangle
from matplotlib.path import Path as MplPath

from reports.data import RunData
from reports.figures.axes import load_axes, signed_map
from reports.figures.style import COLOUR_MAPS, FAILED, FONT, HALO, MM, PALETTE, new_figure
from reports.grids import converged_grid, output_on_grid, study_difference, surrogate_on_grid
from reports.surrogates import on_fine_grid

LABELS = {"ux": "$u_x$", "uy": "$u_y$", "uz": "$u_z$", "x": "$x$", "z": "$u_z$"}
"""Axis symbols of the fitted outputs and of the study's polynomials."""


def _label(name: str) -> str:
    """Axis symbol of an output name."""
    return LABELS.get(name, name)


def surfaces(data: RunData) -> Figure:
    """Fitted polynomial surfaces with the rod data as points (the study's Fig. 5).

    With the study's polynomials in the run, each panel also shows the study's Table 1 (over
    ``x``) or Table 2 (over ``uz``) polynomial as a black wireframe. With fit.json's
    ``conformal`` block, each panel's title gives the polynomial's prediction interval against
    the rod (its largest half width). The surfaces are those of
    ``surrogates.nc`` on its fine grid.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` and ``data.surrogates`` must not be None.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    assert data.fit is not None and data.surrogates is not None
    names = list(data.fit["outputs"])
    study_of = {"ux": "x", "uz": "z"} if data.study_evaluated else {}
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    grid_fe, grid_fc = np.meshgrid(fe, fc, indexing="ij")
    ok = converged_grid(data)
    with matplotlib.rc_context(FONT):
        fig = new_figure(3.7 * len(names), 3.9)
        for n, name in enumerate(names):
            ax = fig.add_subplot(1, len(names), n + 1, projection="3d")
            out = data.fit["outputs"][name]
            fine_fe, fine_fc, surf = on_fine_grid(data.surrogates, name)
            surf = surf * MM
            ax.plot_surface(fine_fe, fine_fc, surf, cmap=COLOUR_MAPS["fc"], alpha=0.55, lw=0)
            values = output_on_grid(data, name) * MM
            ax.scatter(
                grid_fe[ok],
                grid_fc[ok],
                values[ok],
                color=PALETTE["blue"],
                s=4,
                depthshade=False,
                label="rod data",
            )
            study = study_of.get(name)
            if study is not None:
                offset = 0.0
                if name == "ux" and "x" in ws:  # Table 1 is of x; ux = x - x_rest
                    offset = float(
                        np.nanmedian(output_on_grid(data, "ux") - output_on_grid(data, "x"))
                    )
                wire = (on_fine_grid(data.surrogates, f"study_{study}")[2] + offset) * MM
                ax.plot_wireframe(
                    fine_fe,
                    fine_fc,
                    wire,
                    rstride=3,
                    cstride=3,
                    color="k",
                    lw=0.45,
                    label=f"study, Table {1 if study == 'x' else 2}",
                )
            if not ok.all():
                ax.scatter(
                    grid_fe[~ok],
                    grid_fc[~ok],
                    values[~ok],
                    color=PALETTE["vermillion"],
                    marker="x",
                    s=30,
                    label="not converged",
                )
            ax.set_xlabel("$F_e$ [N]")
            ax.set_ylabel("$F_c$ [N]")
            ax.set_zlabel(f"{_label(name)} [mm]", labelpad=4)
            ax.set_box_aspect(None, zoom=0.8)
            ax.set_title(f"{_label(name)}: order-{out['order']} polynomial and rod data"
                         + _interval_title(out))
            ax.view_init(elev=22, azim=-58)
            ax.legend(loc="upper left", fontsize=7)
    return fig


def _interval_title(out: dict[str, Any]) -> str:
    """A second title line with the output's prediction interval against the rod (fit.json
    ``conformal``), "" without one."""
    block = out.get("conformal")
    if not isinstance(block, dict):
        return ""
    try:
        half, level = float(block["half_width_max"]), float(block.get("level", 0.95))
    except (KeyError, TypeError, ValueError):
        return ""
    if not np.isfinite(half):
        return ""
    method = {"split": "split conformal"}.get(str(block.get("method")), str(block.get("method")))
    return f"\n{100 * level:g} % interval vs rod: ± {half * MM:.2g} mm at most ({method})"


def cv_curves(data: RunData) -> Figure:
    """Cross-validation RMSE against polynomial order for every fitted output.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` must not be None (outputs without ``cv`` are left out).

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    assert data.fit is not None
    styles = [(PALETTE["blue"], "o"), (PALETTE["orange"], "s"), (PALETTE["green"], "D")]
    with matplotlib.rc_context(FONT):
        fig = new_figure(4.6, 3.2)
        ax = fig.add_subplot()
        for k, (name, out) in enumerate(data.fit["outputs"].items()):
            cv = out.get("cv") or {}
            orders = np.asarray(cv.get("orders", []), dtype=float)
            rmse = np.array([np.nan if r is None else r for r in cv.get("rmse", [])], float) * MM
            if orders.size == 0:
                continue
            colour, marker = styles[k % len(styles)]
            ax.plot(
                orders,
                rmse,
                marker=marker,
                color=colour,
                ms=4,
                label=f"{_label(name)} ({cv.get('method', 'cv')})",
            )
            chosen = orders == out.get("order")
            ax.plot(orders[chosen], rmse[chosen], "*", ms=13, color=colour, mec="k")
        ax.plot([], [], "*", ms=11, color="w", mec="k", label="order used")
        ax.set_yscale("log")
        ax.set_xlabel("polynomial total order")
        ax.set_ylabel("cross-validation RMSE [mm]")
        ax.set_title("Cross-validation error against order")
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.grid(True, which="both", lw=0.4, alpha=0.5)
        ax.legend()
    return fig


def _cell_edges(values: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """Edges of the block of grid cells (centred on ``values``) whose centres lie in [lo, hi]."""
    edges = (
        np.concatenate(
            [
                [1.5 * values[0] - 0.5 * values[1]],
                0.5 * (values[1:] + values[:-1]),
                [1.5 * values[-1] - 0.5 * values[-2]],
            ]
        )
        if values.size > 1
        else np.array([values[0] - 0.5, values[0] + 0.5])
    )
    inside = np.flatnonzero((values >= lo - 1e-12) & (values <= hi + 1e-12))
    if inside.size == 0:
        return lo, hi
    return float(edges[inside[0]]), float(edges[inside[-1] + 1])


def _outside_patch(
    box: tuple[float, float, float, float], fe: np.ndarray, fc: np.ndarray
) -> PathPatch:
    """Hatched patch covering the grid outside the inner (fitting) box."""
    x0, x1 = _cell_edges(fe, -np.inf, np.inf)
    y0, y1 = _cell_edges(fc, -np.inf, np.inf)
    a0, a1, b0, b1 = box
    outer = [(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)]
    inner = [(a0, b0), (a0, b1), (a1, b1), (a1, b0), (a0, b0)]
    codes = [MplPath.MOVETO] + [MplPath.LINETO] * 3 + [MplPath.CLOSEPOLY]
    return PathPatch(
        MplPath(outer + inner, codes + codes),
        facecolor="none",
        edgecolor="0.3",  # grey, not white: it must show on the white zero of the signed map
        hatch="//",
        lw=0,
        alpha=0.6,
    )


def error_maps(data: RunData) -> Figure:
    """Maps of the signed error surrogate − rod over (Fe, Fc), on a diverging map centred on
    zero (where the polynomial over- or undershoots reads from the hue), with the held-out and
    extrapolation regions.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` and ``data.surrogates`` must not be None, and the fit's
        error checks give the regions drawn.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    assert data.fit is not None
    names = list(data.fit["outputs"])
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    ok = converged_grid(data)
    with matplotlib.rc_context(FONT):
        fig = new_figure(3.9 * len(names), 3.6)
        for n, name in enumerate(names):
            ax = fig.add_subplot(1, len(names), n + 1)
            out = data.fit["outputs"][name]
            err = (surrogate_on_grid(data, name) - output_on_grid(data, name)) * MM
            shown = np.ma.masked_array(err, mask=~ok | ~np.isfinite(err))
            mesh = ax.pcolormesh(fe, fc, shown.T, shading="nearest", cmap=COLOUR_MAPS["signed"],
                                 norm=colors.CenteredNorm(0.0))
            fig.colorbar(mesh, ax=ax, label=f"surrogate − rod, {_label(name)} [mm]")
            handles: list[Any] = []
            if not ok.all():
                grid_fe, grid_fc = np.meshgrid(fe, fc, indexing="ij")
                ax.plot(grid_fe[~ok], grid_fc[~ok], ls="none", path_effects=HALO, **FAILED)
                handles.append(Line2D([], [], ls="none", label="not converged", **FAILED))
            box = (out.get("extrapolation") or {}).get("inner_box") or {}
            if box.get("Fe") and box.get("Fc"):
                a0, a1 = _cell_edges(fe, *box["Fe"])
                b0, b1 = _cell_edges(fc, *box["Fc"])
                ax.add_patch(_outside_patch((a0, a1, b0, b1), fe, fc))
                ax.add_patch(
                    Rectangle((a0, b0), a1 - a0, b1 - b0, fill=False, ec="k", lw=1.4, ls="--")
                )
                handles.append(
                    PathPatch(
                        MplPath([(0, 0), (1, 0)]),
                        fc="white",
                        ec="0.3",
                        hatch="//",
                        label="extrapolation test (outside inner box)",
                    )
                )
            points = (out.get("interpolation") or {}).get("points")
            if points:
                held = np.asarray(points, dtype=float).reshape(-1, 2)
                ax.plot(held[:, 0], held[:, 1], "o", mfc="none", mec="k", ms=7, mew=1.4, ls="none")
                handles.append(
                    Line2D(
                        [],
                        [],
                        marker="o",
                        mfc="none",
                        mec="k",
                        mew=1.4,
                        ls="none",
                        label="held out (interpolation test)",
                    )
                )
            load_axes(ax)
            ax.set_title(f"{_label(name)}: order-{out['order']} fit on the full grid")
        if handles:  # the same marks on every panel: one legend below them
            fig.legend(
                handles=handles, loc="outside lower center", ncol=len(handles), frameon=False
            )
    return fig


def study_differences(data: RunData) -> Figure:
    """The study's Tables 1-2 polynomials minus our rod over (Fe, Fc), x and z side by side.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.study_evaluated`` must be True.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    with matplotlib.rc_context(FONT):
        fig = new_figure(7.8, 3.5)
        for n, (name, table) in enumerate((("x", 1), ("z", 2))):
            ax = fig.add_subplot(1, 2, n + 1)
            diff = study_difference(data, name) * MM
            symbol = "x" if name == "x" else "u_z"
            signed_map(fig, ax, fe, fc, diff, f"study − rod, ${symbol}$ [mm]")
            finite = diff[np.isfinite(diff)]
            rms = float(np.sqrt(np.mean(finite**2))) if finite.size else float("nan")
            peak = float(np.max(np.abs(finite))) if finite.size else float("nan")
            load_axes(ax)
            ax.set_title(f"Table {table} − rod: RMS {rms:.2f} mm, max {peak:.2f} mm")
    return fig
