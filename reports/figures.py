"""Matplotlib figures of a run (Agg, no pyplot state): the study's Figs. 4A, 4B and 5 and more.

Every figure function takes a loaded :class:`reports.data.RunData` and returns a matplotlib
figure; :func:`save` writes it in each of :data:`FORMATS`: PNG at :data:`DPI` for the page, SVG
and PDF (TrueType fonts, no Type 3) for papers. Data stay in SI units; lengths are converted to
millimetres only for the axes.

Colour: every colour map is sequential with lightness rising monotonically
(:data:`COLOUR_MAPS`), so a map printed in grey keeps its order and reads the same for the
common colour-vision deficiencies; signed quantities get a labelled zero contour instead of a
diverging map. Lines and markers use the Okabe-Ito palette (:data:`PALETTE`) and differ in
shape as well as colour.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib import cm, colors, patches, patheffects  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.image import imread  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import PathPatch, Rectangle  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from reports.data import RunData  # noqa: E402
from reports.grids import (  # noqa: E402
    centerlines_at,
    converged_grid,
    output_on_grid,
    stability_grids,
    study_difference,
    surrogate_on_grid,
    tip_xz,
)

MM = 1e3
"""Metres to millimetres, for axis labels only."""

DPI = 200
"""Resolution of the PNG files [dots per inch]."""

FORMATS = ("png", "svg", "pdf")
"""Every figure is written in these formats, with the same stem."""

VECTOR_FORMATS = FORMATS[1:]
"""The formats offered for papers beside the page's PNG."""

LABELS = {"ux": "$u_x$", "uy": "$u_y$", "uz": "$u_z$", "x": "$x$", "z": "$u_z$"}
"""Axis symbols of the fitted outputs and of the study's polynomials."""

PALETTE = {
    "blue": "#0072B2",
    "orange": "#E69F00",
    "vermillion": "#D55E00",
    "green": "#009E73",
    "sky": "#56B4E9",
    "purple": "#CC79A7",
    "black": "#000000",
}
"""Okabe & Ito's colour-blind-safe palette (Color Universal Design, 2008)."""

COLOUR_MAPS = {
    "fc": "viridis",
    "fe": "plasma",
    "error": "magma",
    "signed": "cividis",
    "margin": "cividis",
    "displacement": "plasma",
}
"""Colour map of each kind of quantity; all are monotonic in lightness."""

TRUNCATE = {"viridis": 0.9, "plasma": 0.88}
"""Upper end used of maps whose lightest colours vanish on white when drawn as lines."""

FAILED = {"marker": "x", "color": PALETTE["vermillion"], "ms": 8, "mew": 2.2}
"""Marker of a case that did not converge."""

HALO = [patheffects.withStroke(linewidth=3.0, foreground="w")]
"""White halo that keeps a line or marker readable on any colour."""

FONT = {"font.size": 9, "axes.titlesize": 9.5, "axes.labelsize": 9, "legend.fontsize": 8}
"""Sizes for a figure printed about 8-16 cm wide."""


def colour_map(kind: str) -> colors.Colormap:
    """The colour map of a kind of quantity (:data:`COLOUR_MAPS`), truncated for lines.

    Parameters
    ----------
    kind : str
        A key of :data:`COLOUR_MAPS`.

    Returns
    -------
    matplotlib.colors.Colormap
    """
    name = COLOUR_MAPS[kind]
    base = matplotlib.colormaps[name]
    top = TRUNCATE.get(name)
    if top is None:
        return base
    return colors.ListedColormap(base(np.linspace(0.0, top, 256)), name=f"{name}_lines")


def _figure(width: float, height: float) -> Figure:
    """A constrained-layout figure of ``width`` x ``height`` inches."""
    return Figure(figsize=(width, height), layout="constrained")


def save(fig: Figure, path: Path, formats: tuple[str, ...] = FORMATS) -> None:
    """Write ``fig`` in ``formats`` with the stem of ``path``: PNG at :data:`DPI`, SVG, PDF.

    The SVG and PDF carry no creation date, so the same data give the same bytes, and the
    PDF embeds TrueType fonts (journals refuse Type 3); parts drawn as rasters inside them
    (smooth colour maps) are at :data:`DPI` too.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : Path
        Its PNG file; the other formats go beside it with the same stem.
    formats : tuple of str, optional
        Some of :data:`FORMATS`.
    """
    stem = Path(path).with_suffix("")
    metadata = {"svg": {"Date": None}, "pdf": {"CreationDate": None}, "png": {}}
    with matplotlib.rc_context({"pdf.fonttype": 42, "svg.hashsalt": "softreach"}):
        for fmt in formats:
            fig.savefig(stem.with_suffix(f".{fmt}"), dpi=DPI, metadata=metadata[fmt])


def raster_formats(png: Path, formats: tuple[str, ...] = VECTOR_FORMATS) -> None:
    """Write SVG and PDF companions of a raster picture (a 3D render) beside it.

    A render has no vector form; the companions hold the PNG itself at its native size, so a
    paper can take every figure of the report in the same formats.

    Parameters
    ----------
    png : Path
        The rendered PNG; ``png.with_suffix(".svg")`` and ``".pdf"`` are written.
    formats : tuple of str, optional
        Some of :data:`VECTOR_FORMATS`; empty for none.
    """
    if not formats:
        return
    image = imread(png)
    height, width = image.shape[:2]
    fig = Figure(figsize=(width / DPI, height / DPI))
    fig.figimage(image, resize=False)
    save(fig, png, tuple(f for f in formats if f != "png"))


def _label(name: str) -> str:
    """Axis symbol of an output name."""
    return LABELS.get(name, name)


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


def _round_ticks(ax: Any) -> None:
    """At most about six ticks per axis, at multiples of 1, 2, 2.5 or 5 times a power of ten."""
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


def _x_z_axes(ax: Any, x: np.ndarray, z: np.ndarray) -> None:
    """An x-z plot in millimetres: equal scales, limits hugging the data, round ticks, grid."""
    _tight_limits(ax, x, z)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    _round_ticks(ax)
    ax.grid(True, lw=0.4, alpha=0.5)


def _x_z_height(x: np.ndarray, z: np.ndarray, width: float, *, extra: float = 1.2) -> float:
    """Figure height [in] for an equal-aspect x-z plot of axes width ``width`` [in]."""
    x, z = np.asarray(x, float), np.asarray(z, float)
    xs, zs = np.ptp(x[np.isfinite(x)]), np.ptp(z[np.isfinite(z)])
    ratio = float(zs / xs) if xs > 0 else 1.0
    return float(np.clip(width * ratio + extra, 2.6, 8.0))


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
        The figure; :func:`save` writes it.
    """
    fc, lines, ok = centerlines_at(data, fe_index)
    norm = colors.Normalize(fc.min(), fc.max())
    cmap = colour_map("fc")
    x_all, z_all = lines[:, :, 0] * MM, lines[:, :, 2] * MM
    with matplotlib.rc_context(FONT):
        fig = _figure(4.6, min(_x_z_height(x_all, z_all, 3.3, extra=0.9), 6.4))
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
        _x_z_axes(ax, np.append(x_all, 0.0), np.append(z_all, 0.0))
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
    study's polynomials in the run (``fit.json`` ``study``), the study's own lines of constant
    Fe are drawn dashed over ours.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
    """
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    x, z, positions = tip_xz(data)
    ok = converged_grid(data)
    shown_x, shown_z = np.where(ok, x, np.nan) * MM, np.where(ok, z, np.nan) * MM
    study = _study_tips(data, positions)
    limits_x = np.concatenate([x.ravel() * MM, study[0].ravel() if study else []])
    limits_z = np.concatenate([z.ravel() * MM, study[1].ravel() if study else []])
    norm = colors.Normalize(fe.min(), fe.max())
    cmap = colour_map("fe")
    with matplotlib.rc_context(FONT):
        fig = _figure(6.6, _x_z_height(limits_x, limits_z, 5.0, extra=1.5))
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
        if not ok.all():
            ax.plot(x[~ok] * MM, z[~ok] * MM, ls="none", zorder=4, **FAILED)
            handles.append(Line2D([], [], ls="none", label="not converged", **FAILED))
        _x_z_axes(ax, limits_x, limits_z)
        if not positions:
            ax.set_xlabel("$u_x$ [mm] (tip displacement: the file has no tip position)")
            ax.set_ylabel("$u_z$ [mm]")
        ax.set_title("Tip workspace: lines of constant $F_e$ (colour) and of constant $F_c$")
        fig.colorbar(cm.ScalarMappable(norm, cmap), ax=ax, label="$F_e$ [N]", shrink=0.9)
        ax.legend(
            handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=2, frameon=False
        )
    return fig


def _study_tips(data: RunData, positions: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The study's polynomial tips [mm] on about four lines of constant Fe (fine in Fc), with
    those tip loads [N]; None without the study's polynomials.

    Table 1 gives the tip x, Table 2 the vertical displacement; it is drawn at the rest
    height of our tip (``z - uz``) when the plot shows positions.
    """
    if not data.study:
        return None
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    interval = (data.study_block or {}).get("interval") or {}
    fe_lo, fe_hi = interval.get("Fe", (fe.min(), fe.max()))
    fc_lo, fc_hi = interval.get("Fc", (fc.min(), fc.max()))
    fe_in = fe[(fe >= fe_lo - 1e-9) & (fe <= fe_hi + 1e-9)]
    if fe_in.size == 0:
        return None
    fe_in = fe_in[sorted(_fc_labels(fe_in, count=4))]
    fine = np.linspace(max(fc_lo, fc.min()), min(fc_hi, fc.max()), 60)
    grid_fe, grid_fc = np.meshgrid(fe_in, fine, indexing="ij")
    sx = data.study["x"](grid_fe, grid_fc)
    sz = data.study["z"](grid_fe, grid_fc)
    if positions:
        rest = float(np.nanmedian(output_on_grid(data, "z") - output_on_grid(data, "uz")))
        sz = sz + rest
    return sx * MM, sz * MM, fe_in


def surfaces(data: RunData) -> Figure:
    """Fitted polynomial surfaces with the rod data as points (the study's Fig. 5).

    With the study's polynomials in the run, each panel also shows the study's Table 1 (over
    ``x``) or Table 2 (over ``uz``) polynomial as a black wireframe.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` must not be None.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
    """
    assert data.fit is not None
    names = list(data.fit["outputs"])
    study_of = {"ux": "x", "uz": "z"}
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    fine_fe, fine_fc = np.meshgrid(
        np.linspace(fe.min(), fe.max(), 30), np.linspace(fc.min(), fc.max(), 30), indexing="ij"
    )
    grid_fe, grid_fc = np.meshgrid(fe, fc, indexing="ij")
    ok = converged_grid(data)
    with matplotlib.rc_context(FONT):
        fig = _figure(3.7 * len(names), 3.9)
        for n, name in enumerate(names):
            ax = fig.add_subplot(1, len(names), n + 1, projection="3d")
            out = data.fit["outputs"][name]
            surf = data.surrogates[name](fine_fe, fine_fc) * MM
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
            if study in data.study:
                offset = 0.0
                if name == "ux" and "x" in ws:  # Table 1 is of x; ux = x - x_rest
                    offset = float(
                        np.nanmedian(output_on_grid(data, "ux") - output_on_grid(data, "x"))
                    )
                wire = (data.study[study](fine_fe, fine_fc) + offset) * MM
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
            ax.set_title(f"{_label(name)}: order-{out['order']} polynomial and rod data")
            ax.view_init(elev=22, azim=-58)
            ax.legend(loc="upper left", fontsize=7)
    return fig


def cv_curves(data: RunData) -> Figure:
    """Cross-validation RMSE against polynomial order for every fitted output.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` must not be None (outputs without ``cv`` are left out).

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
    """
    assert data.fit is not None
    styles = [(PALETTE["blue"], "o"), (PALETTE["orange"], "s"), (PALETTE["green"], "D")]
    with matplotlib.rc_context(FONT):
        fig = _figure(4.6, 3.2)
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
        edgecolor="white",
        hatch="//",
        lw=0,
        alpha=0.7,
    )


def _load_axes(ax: Any) -> None:
    """Axes of a map over (Fe, Fc): labels and round ticks."""
    ax.set_xlabel("$F_e$ [N]")
    ax.set_ylabel("$F_c$ [N]")
    _round_ticks(ax)


def error_maps(data: RunData) -> Figure:
    """Maps of |surrogate − rod| over (Fe, Fc) with the held-out and extrapolation regions.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` must not be None, and its error checks give the regions
        drawn.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
    """
    assert data.fit is not None
    names = list(data.fit["outputs"])
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    ok = converged_grid(data)
    with matplotlib.rc_context(FONT):
        fig = _figure(3.9 * len(names), 3.6)
        for n, name in enumerate(names):
            ax = fig.add_subplot(1, len(names), n + 1)
            out = data.fit["outputs"][name]
            err = np.abs(surrogate_on_grid(data, name) - output_on_grid(data, name)) * MM
            shown = np.ma.masked_array(err, mask=~ok | ~np.isfinite(err))
            mesh = ax.pcolormesh(fe, fc, shown.T, shading="nearest", cmap=COLOUR_MAPS["error"])
            fig.colorbar(mesh, ax=ax, label=f"|surrogate − rod| of {_label(name)} [mm]")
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
                    Rectangle((a0, b0), a1 - a0, b1 - b0, fill=False, ec="white", lw=1.6, ls="--")
                )
                handles.append(
                    PathPatch(
                        MplPath([(0, 0), (1, 0)]),
                        fc="0.5",
                        ec="white",
                        hatch="//",
                        label="extrapolation test (outside inner box)",
                    )
                )
            points = (out.get("interpolation") or {}).get("points")
            if points:
                held = np.asarray(points, dtype=float).reshape(-1, 2)
                ax.plot(held[:, 0], held[:, 1], "o", mfc="none", mec="w", ms=7, mew=1.4, ls="none")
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
            _load_axes(ax)
            ax.set_title(f"{_label(name)}: order-{out['order']} fit on the full grid")
        if handles:  # the same marks on every panel: one legend below them
            fig.legend(
                handles=handles, loc="outside lower center", ncol=len(handles), frameon=False
            )
    return fig


def _signed_map(
    fig: Figure, ax: Any, fe: np.ndarray, fc: np.ndarray, values: np.ndarray, label: str
) -> None:
    """A signed quantity over (Fe, Fc): sequential map, labelled contours, bold zero line."""
    shown = np.ma.masked_invalid(values)
    mesh = ax.pcolormesh(
        fe,
        fc,
        shown.T,
        shading="gouraud" if fe.size > 1 and fc.size > 1 else "nearest",
        cmap=COLOUR_MAPS["signed"],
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


def study_differences(data: RunData) -> Figure:
    """The study's Tables 1-2 polynomials minus our rod over (Fe, Fc), x and z side by side.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.study`` must hold ``"x"`` and ``"z"``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
    """
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    with matplotlib.rc_context(FONT):
        fig = _figure(7.8, 3.5)
        for n, (name, table) in enumerate((("x", 1), ("z", 2))):
            ax = fig.add_subplot(1, 2, n + 1)
            diff = study_difference(data, name) * MM
            symbol = "x" if name == "x" else "u_z"
            _signed_map(fig, ax, fe, fc, diff, f"study − rod, ${symbol}$ [mm]")
            finite = diff[np.isfinite(diff)]
            rms = float(np.sqrt(np.mean(finite**2))) if finite.size else float("nan")
            peak = float(np.max(np.abs(finite))) if finite.size else float("nan")
            _load_axes(ax)
            ax.set_title(f"Table {table} − rod: RMS {rms:.2f} mm, max {peak:.2f} mm")
    return fig


def validation_map(data: RunData) -> Figure:
    """Rod-vs-FEM tip error at the validation points over (Fe, Fc).

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.validation`` (its FEM points) must not be None.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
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
        fig = _figure(4.8, 3.7)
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
        _load_axes(ax)
        ax.set_title("Rod vs FEM: tip error at the validation points")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
    return fig


def grid_shape(val) -> tuple[int, int] | None:
    """(nFe, nFc) when the validation points are a map over the grid (``grid_shape``
    attribute of a ``[fem] points = "grid"`` or stride run, Fe outer), else None."""
    shape = val.attrs.get("grid_shape")
    if shape is None:
        return None
    shape = tuple(int(v) for v in np.atleast_1d(shape))
    return shape if len(shape) == 2 and shape[0] * shape[1] == val.sizes["point"] else None


#: Largest map whose cells are labelled with their value.
MAP_LABELS = 80

#: The rods compared with the FEM: validation.nc variable of each rod's tip error [% of L].
ROD_ERRORS = {"geometry-derived rod": "tip_error_percent_length",
              "FEM-identified rod": "identified_tip_error_percent_length",
              "identified rod, FEM gain law": "gain_law_tip_error_percent_length"}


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
        fig = _figure(4.2 * len(panels) + 0.8, 3.6)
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
            _load_axes(ax)
            worst = np.nanmax(values) if np.isfinite(values).any() else np.nan
            ax.set_title(f"{label}: max {worst:.2g} % of L")
        fig.colorbar(mesh, ax=list(axes), label="tip error |$u_{FEM} - u_{rod}$| [% of L]")
    return fig


def validation_rods(data: RunData) -> Figure:
    """Tip error [% of L] of each rod against the FEM at every validation point, with the
    spread over the uncertain inputs (``_low``/``_high`` variables) as error bars."""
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
        fig = _figure(max(4.8, 0.45 * n * len(rods) + 1.5), 3.6)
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
        The figure; :func:`save` writes it.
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
        fig = _figure(5.6, _x_z_height(xs, zs, 4.2, extra=2.0))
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
        _x_z_axes(ax, xs, zs)
        ax.set_title("Tip positions: rod model vs 3D FEM")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    return fig


def robot_geometry(data: RunData) -> dict[str, Any] | None:
    """Chamber layout and sizes of the robot, as stated by the result file and its config.

    The chamber positions are read from the ``chamber_positions`` attribute of
    ``workspace.nc`` (flattened ``[d1_1, d2_1, d1_2, d2_2, ...]`` [m] in the section frame,
    chamber 1 first); the report does not derive them. Bore and tube radii and the length are
    read from the resolved config (``robot.chambers``, ``robot.length``).

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict or None
        ``positions`` (list of (d1, d2) [m]), ``inner_radius``, ``outer_radius`` and
        ``length`` [m]; None when the attribute is absent or malformed, or a size is missing
        or not a positive number.
    """
    raw = data.workspace.attrs.get("chamber_positions")
    if raw is None:
        return None
    try:
        flat = np.asarray(raw, dtype=float).ravel()
    except (TypeError, ValueError):
        return None
    if flat.size < 2 or flat.size % 2 or not np.all(np.isfinite(flat)):
        return None
    robot = data.config.get("robot")
    if not isinstance(robot, dict) or not isinstance(robot.get("chambers"), dict):
        return None
    chambers = robot["chambers"]
    values = {
        "inner_radius": chambers.get("inner_radius"),
        "outer_radius": chambers.get("outer_radius"),
        "length": robot.get("length", data.workspace.attrs.get("length")),
    }
    try:
        geometry: dict[str, Any] = {k: float(v) for k, v in values.items()}
    except (TypeError, ValueError):
        return None
    if not all(np.isfinite(v) and v > 0 for v in geometry.values()):
        return None
    geometry["positions"] = [(float(d1), float(d2)) for d1, d2 in flat.reshape(-1, 2)]
    return geometry


def robot_sketch(geometry: dict[str, Any]) -> Figure:
    """Cross-section and side view of the module drawn to scale from its result file.

    The chambers are drawn where ``workspace.nc`` ``chamber_positions`` puts them (section
    frame d1 along x, d2 along y); chamber 1 is labelled in vermillion.

    Parameters
    ----------
    geometry : dict
        Output of :func:`robot_geometry`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
    """
    centres = np.asarray(geometry["positions"], dtype=float) * MM
    n = len(centres)
    ri, ro = geometry["inner_radius"] * MM, geometry["outer_radius"] * MM
    a = float(np.max(np.hypot(centres[:, 0], centres[:, 1])))
    length = geometry["length"] * MM
    accent = PALETTE["vermillion"]
    with matplotlib.rc_context(FONT):
        fig = _figure(6.0, 3.7)
        sec, side = fig.subplots(1, 2, width_ratios=[1.1, 1.0])
        for k, (cx, cy) in enumerate(centres):
            sec.add_patch(patches.Circle((cx, cy), ro, fc="#c6dbef", ec="k", lw=0.8))
            sec.add_patch(patches.Circle((cx, cy), ri, fc="white", ec="k", lw=0.8))
            radius = float(np.hypot(cx, cy))
            direction = (cx / radius, cy / radius) if radius > 0 else (0.0, 1.0)
            label_r = 1.12 * (radius + ro)
            sec.annotate(
                str(k + 1),
                (label_r * direction[0], label_r * direction[1]),
                ha="center",
                va="center",
                fontsize=10,
                color=accent if k == 0 else "k",
                weight="bold",
            )
        sec.plot(0, 0, "k+", ms=10)
        first = (float(centres[0, 0]), float(centres[0, 1]))
        sec.annotate("", first, (0, 0), arrowprops={"arrowstyle": "<->", "lw": 0.9})
        sec.text(
            first[0] / 2,
            -0.9 * ri,
            f"{np.hypot(*first):.3g} mm",
            ha="center",
            va="top",
            fontsize=8,
            bbox={"fc": "white", "ec": "none", "pad": 1},
        )
        sec.set_title(
            f"Cross-section: {n} chambers, bore {2 * ri:.3g} mm, tube {2 * ro:.3g} mm", fontsize=8.5
        )
        sec.set_aspect("equal")
        lim = (a + ro) * 1.3
        sec.set_xlim(-lim, lim)
        sec.set_ylim(-lim, lim)
        sec.set_xlabel("x [mm]")
        sec.set_ylabel("y [mm]")
        half = a + ro
        side.add_patch(Rectangle((-half, -length), 2 * half, length, fc="#deebf7", ec="k", lw=0.8))
        for x0 in sorted({round(float(x), 9) for x in centres[:, 0]}):
            side.plot([x0, x0], [0, -length], color="0.4", lw=0.8, ls=":")
        side.plot([-1.6 * half, 1.6 * half], [0, 0], color="k", lw=3)
        side.annotate(
            "",
            (0, -length - 0.22 * length),
            (0, -length),
            arrowprops={"arrowstyle": "-|>", "lw": 1.5, "color": accent},
        )
        side.text(0.08 * half, -length - 0.15 * length, "$F_e$", color=accent)
        side.text(
            first[0],
            -0.5 * length,
            "1",
            ha="center",
            color=accent,
            weight="bold",
            bbox={"fc": "white", "ec": "none", "pad": 1},
        )
        side.set_title(f"Side view (x–z): L = {length:.4g} mm", fontsize=8.5)
        side.set_aspect("equal")
        side.set_xlim(-1.8 * half, 1.8 * half)
        side.set_ylim(-1.3 * length, 0.08 * length)
        side.set_xlabel("x [mm]")
        side.set_ylabel("z [mm]")
    return fig


CRITICAL_MARKERS = {"bifurcation": "D", "limit_point": "^"}
"""Marker of a critical load by its kind: the meaning of its ``critical_kind`` code in the
file's ``flag_meanings``. A kind not listed here, or not named by the file, gets a square."""


def stability_map(data: RunData) -> Figure:
    """Stability margin over (Fc, Fe) with unstable and failed cases and the critical loads.

    The margin is drawn on a sequential map with its zero contour (the stability boundary) as
    a dashed line, so the map keeps its meaning in grey.

    Parameters
    ----------
    data : RunData
        The loaded run; its workspace must hold ``stability_margin`` and ``stable``
        (:func:`reports.grids.stability_grids` is not None).

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
    """
    grids = stability_grids(data)
    assert grids is not None
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    with matplotlib.rc_context(FONT):
        fig = _figure(5.4, 3.9)
        ax = fig.add_subplot()
        ax.set_facecolor("0.88")
        shown = np.ma.masked_invalid(grids.margin)
        mesh = ax.pcolormesh(fc, fe, shown, shading="nearest", cmap=COLOUR_MAPS["margin"])
        fig.colorbar(mesh, ax=ax, label="stability margin, EI/L² (< 0 unstable)")
        handles: list[Any] = []
        finite = grids.margin[np.isfinite(grids.margin)]
        if finite.size and finite.min() < 0 < finite.max() and fe.size > 1 and fc.size > 1:
            filled = np.where(np.isfinite(grids.margin), grids.margin, finite.max())
            ax.contour(fc, fe, filled, levels=[0.0], colors="k", linewidths=1.4, linestyles="--")
            handles.append(Line2D([], [], color="k", ls="--", lw=1.4, label="margin = 0"))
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
                Line2D(
                    [], [], marker="o", mfc="none", mec="k", mew=1.6, ls="none", label="unstable"
                )
            )
        if grids.failed.any():
            ax.plot(
                grid_fc[grids.failed], grid_fe[grids.failed], ls="none", path_effects=HALO, **FAILED
            )
            handles.append(Line2D([], [], ls="none", label="not converged", **FAILED))
        if "critical_Fe" in ws and ws["critical_Fe"].dims == ("Fc",):
            crit = ws["critical_Fe"].values.astype(float)
            if np.isfinite(crit).any():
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
        ax.set_xlabel("$F_c$ [N]")
        ax.set_ylabel("$F_e$ [N]")
        _round_ticks(ax)
        ax.set_title("Stability of the equilibria reached (workspace.nc stability_margin)")
        if np.isnan(grids.margin).any():
            handles.append(patches.Patch(fc="0.88", ec="0.6", label="no margin in the file"))
        if handles:
            ax.legend(
                handles=handles,
                loc="upper center",
                bbox_to_anchor=(0.5, -0.16),
                ncol=min(len(handles), 3),
                frameon=False,
            )
    return fig


TRAJECTORY_TIP = ("x", "z")
"""Tip coordinates of ``trajectory.nc`` drawn against time (those present)."""

TRAJECTORY_ENERGIES = ("kinetic_energy", "potential_energy", "dissipated_energy")
"""Energies of ``trajectory.nc`` drawn against time (those present)."""


def trajectory_tip(data: RunData) -> Figure:
    """Tip against time from ``trajectory.nc`` (the study's Fig. 3), and the energies
    (:func:`reports.trajectory.tip_history_figure`, also drawn by ``softreach simulate``).

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.trajectory`` must not be None and hold at least one of
        :data:`TRAJECTORY_TIP` over ``time``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`save` writes it.
    """
    from reports.trajectory import tip_history_figure

    assert data.trajectory is not None
    return tip_history_figure(data.trajectory)
