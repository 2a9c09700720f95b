"""The validation figures: the rod-vs-FEM tip error over (Fe, Fc) (points, or a map per rod),
each rod's error at every validation point, and the rod and FEM tips in the x–z plane."""

from __future__ import annotations

import matplotlib
import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from reports.data import RunData
from reports.figures.axes import load_axes, x_z_axes, x_z_height
from reports.figures.style import COLOUR_MAPS, FONT, HALO, MM, PALETTE, new_figure
from reports.grids import tip_xz

#: Largest map whose cells are labelled with their value.
MAP_LABELS = 80

#: The rods compared with the FEM: validation.nc variable of each rod's tip error [% of L].
ROD_ERRORS = {"geometry-derived rod": "tip_error_percent_length",
              "FEM-identified rod": "identified_tip_error_percent_length",
              "identified rod, FEM gain law": "gain_law_tip_error_percent_length"}


def validation_map(data: RunData) -> Figure:
    """Rod-vs-FEM tip error at the validation points over (Fe, Fc).

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.validation`` (its FEM points) must not be None.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    val = data.validation
    assert val is not None
    if grid_shape(val) is not None:
        return _validation_grid_map(data)
    fe = val["Fe"].values.astype(float)
    fc = val["Fc"].values.astype(float)
    err = val["tip_error"].values.astype(float) * MM
    ok = val["converged"].values.astype(int) == 1
    ws = data.workspace
    with matplotlib.rc_context(FONT):
        fig = new_figure(4.8, 3.7)
        ax = fig.add_subplot()
        grid_fe, grid_fc = np.meshgrid(ws["Fe"].values, ws["Fc"].values, indexing="ij")
        ax.plot(grid_fe.ravel(), grid_fc.ravel(), ".", color="0.8", ms=2.5, label="rod grid")
        finite = np.isfinite(err)
        vmax = float(np.max(err[finite])) if finite.any() else 1.0
        sc = ax.scatter(
            fe[ok],
            fc[ok],
            c=err[ok],
            cmap=COLOUR_MAPS["error"],
            vmin=0,
            vmax=vmax,
            s=110,
            edgecolors="k",
            label="FEM point",
        )
        if not ok.all():
            ax.scatter(
                fe[~ok],
                fc[~ok],
                c=np.where(finite[~ok], err[~ok], 0.0),
                cmap=COLOUR_MAPS["error"],
                vmin=0,
                vmax=vmax,
                s=110,
                edgecolors=PALETTE["vermillion"],
                linewidths=2.5,
                marker="s",
                label="FEM point NOT converged",
            )
        for a, b, e in zip(fe, fc, err, strict=True):
            ax.annotate(
                f"{e:.2g}" if np.isfinite(e) else "n/a",
                (a, b),
                textcoords="offset points",
                xytext=(8, 5),
                fontsize=7.5,
                path_effects=HALO,
            )
        fig.colorbar(sc, ax=ax, label="tip error |$u_{FEM} - u_{rod}$| [mm]")
        load_axes(ax)
        ax.set_title("Rod vs FEM: tip error at the validation points")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
    return fig


def grid_shape(val: xr.Dataset) -> tuple[int, int] | None:
    """The shape of the validation points when they are a map over the grid.

    Parameters
    ----------
    val : xarray.Dataset
        ``validation.nc``; a ``[fem] points = "grid"`` or stride run states the map in its
        ``grid_shape`` attribute (Fe outer).

    Returns
    -------
    tuple of int or None
        (nFe, nFc), None when the points are no map.
    """
    shape = val.attrs.get("grid_shape")
    if shape is None:
        return None
    shape = tuple(int(v) for v in np.atleast_1d(shape))
    return shape if len(shape) == 2 and shape[0] * shape[1] == val.sizes["point"] else None


def _validation_grid_map(data: RunData) -> Figure:
    """The rod-vs-FEM tip error [% of L] as a map over the (Fe, Fc) grid, one panel per rod."""
    val = data.validation
    assert val is not None
    shape = grid_shape(val)
    assert shape is not None
    fe = val["Fe"].values.astype(float).reshape(shape)
    fc = val["Fc"].values.astype(float).reshape(shape)
    ok = (val["converged"].values.astype(int) == 1).reshape(shape)
    panels = {label: np.where(ok, val[name].values.astype(float).reshape(shape), np.nan)
              for label, name in ROD_ERRORS.items() if name in val}
    finite = np.concatenate([v[np.isfinite(v)] for v in panels.values()])
    vmax = float(finite.max()) if finite.size else 1.0
    with matplotlib.rc_context(FONT):
        fig = new_figure(4.2 * len(panels) + 0.8, 3.6)
        axes = fig.subplots(1, len(panels), squeeze=False)[0]
        for ax, (label, values) in zip(axes, panels.items(), strict=True):
            mesh = ax.pcolormesh(fe, fc, values, shading="nearest",
                                 cmap=COLOUR_MAPS["error"], vmin=0.0, vmax=vmax)
            if values.size <= MAP_LABELS:
                for a, b, e in zip(fe.ravel(), fc.ravel(), values.ravel(), strict=True):
                    ax.annotate(f"{e:.2g}" if np.isfinite(e) else "n/a", (a, b),
                                ha="center", va="center", fontsize=7, path_effects=HALO)
            if not ok.all():
                ax.plot(fe[~ok], fc[~ok], "x", color=PALETTE["vermillion"], ms=7, mew=2,
                        label="FEM NOT converged")
                ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.18), frameon=False)
            load_axes(ax)
            worst = np.nanmax(values) if np.isfinite(values).any() else np.nan
            ax.set_title(f"{label}: max {worst:.2g} % of L")
        fig.colorbar(mesh, ax=list(axes), label="tip error |$u_{FEM} - u_{rod}$| [% of L]")
    return fig


def validation_rods(data: RunData) -> Figure:
    """Tip error [% of L] of each rod against the FEM at every validation point, with the
    spread over the uncertain inputs (``_low``/``_high`` variables) as error bars.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.validation`` must not be None and hold at least one of the
        tip errors of :data:`ROD_ERRORS`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    val = data.validation
    assert val is not None
    n = val.sizes["point"]
    ok = val["converged"].values.astype(int) == 1
    labels = [f"{float(a):g}, {float(b):g}" for a, b in zip(val["Fe"].values, val["Fc"].values,
                                                           strict=True)]
    rods = {label: name for label, name in ROD_ERRORS.items() if name in val}
    width = 0.8 / len(rods)
    colours = (PALETTE["blue"], PALETTE["orange"], PALETTE["green"])
    with matplotlib.rc_context(FONT):
        fig = new_figure(max(4.8, 0.45 * n * len(rods) + 1.5), 3.6)
        ax = fig.add_subplot()
        for j, ((label, name), colour) in enumerate(zip(rods.items(), colours, strict=False)):
            x = np.arange(n) + (j - (len(rods) - 1) / 2) * width
            values = np.where(ok, val[name].values.astype(float), np.nan)
            bars = None
            if f"{name}_low" in val and f"{name}_high" in val:
                low = val[f"{name}_low"].values.astype(float)
                high = val[f"{name}_high"].values.astype(float)
                bars = np.vstack([np.clip(values - low, 0, None), np.clip(high - values, 0, None)])
            ax.bar(x, values, width, color=colour, label=label, yerr=bars, capsize=3,
                   error_kw={"elinewidth": 1.0})
            if name == "gain_law_tip_error_percent_length" and "gain_law_node" in val:
                for k in np.flatnonzero(val["gain_law_node"].values == 1):
                    ax.annotate("node", (x[k], 0.0), xytext=(0, 3), textcoords="offset points",
                                ha="center", va="bottom", fontsize=7, color=colour,
                                rotation=90)
        ax.axhline(1.0, color="0.4", lw=0.8, ls="--", label="1 % of L")
        ax.set_xticks(np.arange(n), labels, rotation=45 if n > 6 else 0, ha="right"
                      if n > 6 else "center")
        ax.set_xlabel("($F_e$, $F_c$) [N]")
        ax.set_ylabel("tip error [% of L]")
        ax.set_title("Rod vs FEM at each validation point")
        ax.legend(loc="upper left", frameon=False)
    return fig


def validation_tips(data: RunData) -> Figure:
    """Rod and FEM tip positions in the x–z plane, over the rod workspace.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.validation`` must not be None; the workspace tips form the
        background.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    val = data.validation
    assert val is not None
    ok = val["converged"].values.astype(int) == 1
    rod = np.stack([val["rod_x"].values, val["rod_z"].values], axis=1).astype(float) * MM
    fem = np.stack([val["fem_x"].values, val["fem_z"].values], axis=1).astype(float) * MM
    x, z, positions = tip_xz(data)
    xs = np.concatenate([rod[:, 0], fem[:, 0], x.ravel() * MM if positions else []])
    zs = np.concatenate([rod[:, 1], fem[:, 1], z.ravel() * MM if positions else []])
    with matplotlib.rc_context(FONT):
        fig = new_figure(5.6, x_z_height(xs, zs, 4.2, extra=2.0))
        ax = fig.add_subplot()
        if positions:
            ax.plot(
                x.ravel() * MM,
                z.ravel() * MM,
                ".",
                color="0.82",
                ms=2.5,
                label="rod workspace (all tips)",
            )
        for r, f in zip(rod, fem, strict=True):
            ax.plot([r[0], f[0]], [r[1], f[1]], color="0.3", lw=0.8)
        ax.plot(rod[:, 0], rod[:, 1], "o", color=PALETTE["blue"], ms=5, label="rod tip")
        ax.plot(
            fem[ok, 0],
            fem[ok, 1],
            "^",
            color=PALETTE["orange"],
            mec="k",
            mew=0.5,
            ms=6,
            label="FEM tip",
        )
        if not ok.all():
            ax.plot(
                fem[~ok, 0],
                fem[~ok, 1],
                "^",
                mfc="none",
                mec=PALETTE["vermillion"],
                mew=2,
                ms=8,
                label="FEM tip NOT converged",
            )
        x_z_axes(ax, xs, zs)
        ax.set_title("Tip positions: rod model vs 3D FEM")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    return fig
