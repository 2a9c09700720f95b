"""Matplotlib figures of a run (Agg, no pyplot state): the study's Figs. 4A, 4B and 5 and more.

Every function takes a loaded :class:`reports.data.RunData`, writes one PNG and returns nothing.
Data stay in SI units; lengths are converted to millimetres only for the axes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib import cm, colors, patches, patheffects  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import PathPatch, Rectangle  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402

from reports.data import (  # noqa: E402
    RunData,
    centerlines_at,
    converged_grid,
    output_on_grid,
    stability_grids,
    surrogate_on_grid,
    tip_xz,
)

MM = 1e3
"""Metres to millimetres, for axis labels only."""

DPI = 110
LABELS = {"ux": "$u_x$", "uy": "$u_y$", "uz": "$u_z$"}
"""Axis symbols of the fitted outputs."""


def _save(fig: Figure, path: Path) -> None:
    """Write ``fig`` as a PNG."""
    fig.savefig(path, dpi=DPI)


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


def _x_z_axes(ax: Any) -> None:
    """Common styling of an x–z plot: equal aspect, z up, millimetre labels, grid."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.grid(True, lw=0.4, alpha=0.5)


def centerlines(data: RunData, path: Path, fe_index: int) -> None:
    """Deformed centrelines at one tip load for every chamber force (the study's Fig. 4A).

    Parameters
    ----------
    data : RunData
        The loaded run with a ``centerline`` variable.
    path : Path
        PNG to write.
    fe_index : int
        Index of the tip load into the ``Fe`` coordinate.
    """
    fc, lines, ok = centerlines_at(data, fe_index)
    norm = colors.Normalize(fc.min(), fc.max())
    cmap = matplotlib.colormaps["viridis"]
    fig = Figure(figsize=(6.4, 6.0), layout="constrained")
    ax = fig.add_subplot()
    for j in range(len(fc)):
        x, z = lines[j, :, 0] * MM, lines[j, :, 2] * MM
        if ok[j]:
            ax.plot(x, z, color=cmap(norm(fc[j])), lw=1.4)
            ax.plot(x[-1], z[-1], "o", mfc="none", mec="red", ms=6)
        else:
            ax.plot(x, z, color="0.5", lw=1.2, ls="--")
            ax.plot(x[-1], z[-1], "x", color="red", ms=8, mew=2)
    ax.plot([-8, 8], [0, 0], color="k", lw=3)
    ax.plot(0, 0, "k^", ms=7)
    _x_z_axes(ax)
    fe = float(data.workspace["Fe"].values[fe_index])
    ax.set_title(f"Centrelines at $F_e$ = {fe:.3g} N for every $F_c$")
    fig.colorbar(cm.ScalarMappable(norm, cmap), ax=ax, label="$F_c$ [N]", shrink=0.8)
    handles = [
        Line2D([], [], marker="o", mfc="none", mec="red", ls="none", label="tip (converged)"),
        Line2D([], [], marker="^", color="k", ls="none", label="clamp"),
    ]
    if not ok.all():
        handles.append(
            Line2D([], [], color="0.5", ls="--", marker="x", mec="red", label="not converged")
        )
    ax.legend(handles=handles, loc="lower left", fontsize=8)
    _save(fig, path)


def workspace_lines(data: RunData, path: Path) -> None:
    """Tip positions, one line per tip load, points at every chamber force (the study's Fig. 4B).

    Parameters
    ----------
    data : RunData
        The loaded run.
    path : Path
        PNG to write.
    """
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    x, z, positions = tip_xz(data)
    x, z = x * MM, z * MM
    ok = converged_grid(data)
    norm = colors.Normalize(fe.min(), fe.max())
    cmap = colors.ListedColormap(matplotlib.colormaps["plasma"](np.linspace(0.0, 0.88, 256)))
    fig = Figure(figsize=(7.4, 5.2), layout="constrained")
    ax = fig.add_subplot()
    for i in range(len(fe)):
        colour = cmap(norm(fe[i]))
        ax.plot(x[i], z[i], color=colour, lw=1.0)
        ax.plot(x[i][ok[i]], z[i][ok[i]], "o", color=colour, ms=3.5)
    if not ok.all():
        ax.plot(x[~ok], z[~ok], "x", color="red", ms=8, mew=2, ls="none", label="not converged")
        ax.legend(loc="best", fontsize=8)
    _x_z_axes(ax)
    if not positions:
        ax.set_xlabel("$u_x$ [mm] (tip displacement: the file has no tip position)")
        ax.set_ylabel("$u_z$ [mm]")
    ax.set_title("Tip workspace: lines of constant $F_e$, $F_c$ increasing to the right")
    fig.colorbar(cm.ScalarMappable(norm, cmap), ax=ax, label="$F_e$ [N]", shrink=0.8)
    _save(fig, path)


def surfaces(data: RunData, path: Path) -> None:
    """Fitted polynomial surfaces with the rod data as points (the study's Fig. 5).

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` must not be None.
    path : Path
        PNG to write.
    """
    assert data.fit is not None
    names = list(data.fit["outputs"])
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    fine_fe, fine_fc = np.meshgrid(
        np.linspace(fe.min(), fe.max(), 40), np.linspace(fc.min(), fc.max(), 40), indexing="ij"
    )
    grid_fe, grid_fc = np.meshgrid(fe, fc, indexing="ij")
    ok = converged_grid(data)
    fig = Figure(figsize=(5.2 * len(names), 5.0), layout="constrained")
    for n, name in enumerate(names):
        ax = fig.add_subplot(1, len(names), n + 1, projection="3d")
        out = data.fit["outputs"][name]
        surf = data.surrogates[name](fine_fe, fine_fc) * MM
        ax.plot_surface(fine_fe, fine_fc, surf, cmap="viridis", alpha=0.6, lw=0)
        values = output_on_grid(data, name) * MM
        ax.scatter(grid_fe[ok], grid_fc[ok], values[ok], color="tab:blue", s=6, label="rod data")
        if not ok.all():
            ax.scatter(
                grid_fe[~ok],
                grid_fc[~ok],
                values[~ok],
                color="red",
                marker="x",
                s=30,
                label="not converged",
            )
        ax.set_xlabel("$F_e$ [N]")
        ax.set_ylabel("$F_c$ [N]")
        ax.set_zlabel(f"{_label(name)} [mm]", labelpad=8)
        ax.set_box_aspect(None, zoom=0.88)
        ax.set_title(f"{_label(name)}: order-{out['order']} polynomial (surface) and data")
        ax.view_init(elev=22, azim=-58)
        ax.legend(loc="upper left", fontsize=8)
    _save(fig, path)


def cv_curves(data: RunData, path: Path) -> None:
    """Cross-validation RMSE against polynomial order for every fitted output.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` must not be None (outputs without ``cv`` are left out).
    path : Path
        PNG to write.
    """
    assert data.fit is not None
    fig = Figure(figsize=(6.4, 4.4), layout="constrained")
    ax = fig.add_subplot()
    for name, out in data.fit["outputs"].items():
        cv = out.get("cv") or {}
        orders = np.asarray(cv.get("orders", []), dtype=float)
        rmse = np.array([np.nan if r is None else r for r in cv.get("rmse", [])], float) * MM
        if orders.size == 0:
            continue
        (line,) = ax.plot(orders, rmse, "o-", label=f"{_label(name)} ({cv.get('method', 'cv')})")
        chosen = orders == out.get("order")
        ax.plot(orders[chosen], rmse[chosen], "*", ms=16, color=line.get_color(), mec="k")
    ax.plot([], [], "*", ms=12, color="w", mec="k", label="order used")
    ax.set_yscale("log")
    ax.set_xlabel("polynomial total order")
    ax.set_ylabel("cross-validation RMSE [mm]")
    ax.set_title("Cross-validation error against order")
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.grid(True, which="both", lw=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    _save(fig, path)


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


def error_maps(data: RunData, path: Path) -> None:
    """Maps of |surrogate − rod| over (Fe, Fc) with the held-out and extrapolation regions.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.fit`` must not be None, and its error checks give the regions
        drawn.
    path : Path
        PNG to write.
    """
    assert data.fit is not None
    names = list(data.fit["outputs"])
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    ok = converged_grid(data)
    fig = Figure(figsize=(5.6 * len(names), 5.0), layout="constrained")
    for n, name in enumerate(names):
        ax = fig.add_subplot(1, len(names), n + 1)
        out = data.fit["outputs"][name]
        err = np.abs(surrogate_on_grid(data, name) - output_on_grid(data, name)) * MM
        shown = np.ma.masked_array(err, mask=~ok | ~np.isfinite(err))
        mesh = ax.pcolormesh(fe, fc, shown.T, shading="nearest", cmap="magma")
        fig.colorbar(mesh, ax=ax, label=f"|surrogate − rod| of {_label(name)} [mm]")
        handles = []
        if not ok.all():
            grid_fe, grid_fc = np.meshgrid(fe, fc, indexing="ij")
            ax.plot(grid_fe[~ok], grid_fc[~ok], "x", color="cyan", ms=8, mew=2, ls="none")
            handles.append(
                Line2D([], [], marker="x", color="cyan", mew=2, ls="none", label="not converged")
            )
        box = (out.get("extrapolation") or {}).get("inner_box") or {}
        if box.get("Fe") and box.get("Fc"):
            a0, a1 = _cell_edges(fe, *box["Fe"])
            b0, b1 = _cell_edges(fc, *box["Fc"])
            ax.add_patch(_outside_patch((a0, a1, b0, b1), fe, fc))
            ax.add_patch(
                Rectangle((a0, b0), a1 - a0, b1 - b0, fill=False, ec="white", lw=1.8, ls="--")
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
            ax.plot(held[:, 0], held[:, 1], "o", mfc="none", mec="cyan", ms=9, mew=1.8, ls="none")
            handles.append(
                Line2D(
                    [],
                    [],
                    marker="o",
                    mfc="none",
                    mec="cyan",
                    mew=1.8,
                    ls="none",
                    label="held-out (interpolation test)",
                )
            )
        ax.set_xlabel("$F_e$ [N]")
        ax.set_ylabel("$F_c$ [N]")
        ax.set_title(f"{_label(name)}: order-{out['order']} fit on the full grid")
        if handles:
            ax.legend(
                handles=handles,
                loc="upper center",
                bbox_to_anchor=(0.5, -0.12),
                fontsize=8,
                ncol=2,
                frameon=False,
            )
    _save(fig, path)


def validation_map(data: RunData, path: Path) -> None:
    """Rod-vs-FEM tip error at the validation points over (Fe, Fc).

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.validation`` (its FEM points) must not be None.
    path : Path
        PNG to write.
    """
    val = data.validation
    assert val is not None
    fe = val["Fe"].values.astype(float)
    fc = val["Fc"].values.astype(float)
    err = val["tip_error"].values.astype(float) * MM
    ok = val["converged"].values.astype(int) == 1
    ws = data.workspace
    fig = Figure(figsize=(6.6, 5.0), layout="constrained")
    ax = fig.add_subplot()
    grid_fe, grid_fc = np.meshgrid(ws["Fe"].values, ws["Fc"].values, indexing="ij")
    ax.plot(grid_fe.ravel(), grid_fc.ravel(), ".", color="0.8", ms=3, label="rod sweep grid")
    finite = np.isfinite(err)
    vmax = float(np.max(err[finite])) if finite.any() else 1.0
    sc = ax.scatter(
        fe[ok],
        fc[ok],
        c=err[ok],
        cmap="viridis",
        vmin=0,
        vmax=vmax,
        s=120,
        edgecolors="k",
        label="FEM point (converged)",
    )
    if not ok.all():
        ax.scatter(
            fe[~ok],
            fc[~ok],
            c=np.where(finite[~ok], err[~ok], 0.0),
            cmap="viridis",
            vmin=0,
            vmax=vmax,
            s=120,
            edgecolors="red",
            linewidths=2.5,
            marker="s",
            label="FEM point NOT converged",
        )
    for a, b, e in zip(fe, fc, err, strict=True):
        ax.annotate(
            f"{e:.2g}" if np.isfinite(e) else "n/a",
            (a, b),
            textcoords="offset points",
            xytext=(9, 6),
            fontsize=8,
        )
    fig.colorbar(sc, ax=ax, label="tip error |$u_{FEM} - u_{rod}$| [mm]")
    ax.set_xlabel("$F_e$ [N]")
    ax.set_ylabel("$F_c$ [N]")
    ax.set_title("Rod vs FEM: tip error at the validation points")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=8, ncol=3, frameon=False)
    _save(fig, path)


def validation_tips(data: RunData, path: Path) -> None:
    """Rod and FEM tip positions in the x–z plane, over the rod workspace.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.validation`` must not be None; the workspace tips form the
        background.
    path : Path
        PNG to write.
    """
    val = data.validation
    assert val is not None
    ok = val["converged"].values.astype(int) == 1
    rod = np.stack([val["rod_x"].values, val["rod_z"].values], axis=1).astype(float) * MM
    fem = np.stack([val["fem_x"].values, val["fem_z"].values], axis=1).astype(float) * MM
    fig = Figure(figsize=(6.4, 5.4), layout="constrained")
    ax = fig.add_subplot()
    x, z, positions = tip_xz(data)
    if positions:
        ax.plot(
            x.ravel() * MM,
            z.ravel() * MM,
            ".",
            color="0.82",
            ms=3,
            label="rod workspace (all tips)",
        )
    for r, f in zip(rod, fem, strict=True):
        ax.plot([r[0], f[0]], [r[1], f[1]], color="0.3", lw=0.8)
    ax.plot(rod[:, 0], rod[:, 1], "o", color="tab:blue", ms=6, label="rod tip")
    ax.plot(fem[ok, 0], fem[ok, 1], "^", color="tab:orange", ms=7, label="FEM tip (converged)")
    if not ok.all():
        ax.plot(
            fem[~ok, 0],
            fem[~ok, 1],
            "^",
            mfc="none",
            mec="red",
            mew=2,
            ms=9,
            label="FEM tip NOT converged",
        )
    _x_z_axes(ax)
    ax.set_title("Tip positions: rod model vs 3D FEM")
    ax.legend(fontsize=8, loc="best")
    _save(fig, path)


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


def robot_sketch(geometry: dict[str, Any], path: Path) -> None:
    """Cross-section and side view of the module drawn to scale from its result file.

    The chambers are drawn where ``workspace.nc`` ``chamber_positions`` puts them (section
    frame d1 along x, d2 along y); chamber 1 is labelled in red.

    Parameters
    ----------
    geometry : dict
        Output of :func:`robot_geometry`.
    path : Path
        PNG to write.
    """
    centres = np.asarray(geometry["positions"], dtype=float) * MM
    n = len(centres)
    ri, ro = geometry["inner_radius"] * MM, geometry["outer_radius"] * MM
    a = float(np.max(np.hypot(centres[:, 0], centres[:, 1])))
    length = geometry["length"] * MM
    fig = Figure(figsize=(7.6, 4.6), layout="constrained")
    sec, side = fig.subplots(1, 2, width_ratios=[1.1, 1.0])
    for k, (cx, cy) in enumerate(centres):
        sec.add_patch(patches.Circle((cx, cy), ro, fc="#9ecae1", ec="k", lw=0.8))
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
            color="#b00020" if k == 0 else "k",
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
        f"Cross-section: {n} chambers, bore {2 * ri:.3g} mm, tube {2 * ro:.3g} mm", fontsize=9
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
        arrowprops={"arrowstyle": "-|>", "lw": 1.5, "color": "#b00020"},
    )
    side.text(0.08 * half, -length - 0.15 * length, "$F_e$", color="#b00020")
    side.text(
        first[0],
        -0.5 * length,
        "1",
        ha="center",
        color="#b00020",
        weight="bold",
        bbox={"fc": "white", "ec": "none", "pad": 1},
    )
    side.set_title(f"Side view (x–z): L = {length:.4g} mm", fontsize=9)
    side.set_aspect("equal")
    side.set_xlim(-1.8 * half, 1.8 * half)
    side.set_ylim(-1.3 * length, 0.08 * length)
    side.set_xlabel("x [mm]")
    side.set_ylabel("z [mm]")
    _save(fig, path)


WHITE_EDGE = patheffects.withStroke(linewidth=3.2, foreground="w")
"""Halo that keeps a black line readable on a dark colour map."""

CRITICAL_MARKERS = {1: "D", 2: "^"}
"""Marker of a critical load by ``critical_kind`` code (1 bifurcation, 2 limit point)."""


def _margin_colours(margin: np.ndarray) -> tuple[colors.Normalize, colors.Colormap]:
    """Linear colour scale of the stability margin: red below 0, white at 0, blue above.

    The scale always includes 0 and at least a tenth of the larger side on each side of it,
    so the same colour means the same distance from instability in every report, and a margin
    of round-off size (a neutral equilibrium) is drawn near white.
    """
    finite = margin[np.isfinite(margin)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    span = max(abs(lo), abs(hi), 1e-12)
    vmin, vmax = min(lo, -0.1 * span), max(hi, 0.1 * span)
    zero = -vmin / (vmax - vmin)
    base = matplotlib.colormaps["RdBu"]
    cmap = colors.LinearSegmentedColormap.from_list(
        "margin",
        [
            (0.0, base(0.0)),
            (0.5 * zero, base(0.25)),
            (zero, base(0.5)),
            (zero + 0.5 * (1.0 - zero), base(0.75)),
            (1.0, base(1.0)),
        ],
    )
    return colors.Normalize(vmin, vmax), cmap


def stability_map(data: RunData, path: Path) -> None:
    """Stability margin over (Fc, Fe) with unstable and failed cases and the critical loads.

    Parameters
    ----------
    data : RunData
        The loaded run; its workspace must hold ``stability_margin`` and ``stable``
        (:func:`reports.data.stability_grids` is not None).
    path : Path
        PNG to write.
    """
    grids = stability_grids(data)
    assert grids is not None
    ws = data.workspace
    fe = ws["Fe"].values.astype(float)
    fc = ws["Fc"].values.astype(float)
    fig = Figure(figsize=(7.6, 5.4), layout="constrained")
    ax = fig.add_subplot()
    ax.set_facecolor("0.88")
    shown = np.ma.masked_invalid(grids.margin)
    norm, cmap = _margin_colours(grids.margin)
    mesh = ax.pcolormesh(fc, fe, shown, shading="nearest", cmap=cmap, norm=norm)
    fig.colorbar(mesh, ax=ax, label="stability margin, EI/L² (< 0 unstable)")
    grid_fe, grid_fc = np.meshgrid(fe, fc, indexing="ij")
    handles: list[Any] = []
    if grids.unstable.any():
        ax.plot(
            grid_fc[grids.unstable],
            grid_fe[grids.unstable],
            "o",
            mfc="none",
            mec="k",
            mew=1.6,
            ms=7,
            ls="none",
        )
        handles.append(
            Line2D([], [], marker="o", mfc="none", mec="k", mew=1.6, ls="none", label="unstable")
        )
    if grids.failed.any():
        ax.plot(grid_fc[grids.failed], grid_fe[grids.failed], "x", color="red", ms=8, mew=2)
        handles.append(
            Line2D([], [], marker="x", color="red", mew=2, ls="none", label="not converged")
        )
    if "critical_Fe" in ws and ws["critical_Fe"].dims == ("Fc",):
        crit = ws["critical_Fe"].values.astype(float)
        if np.isfinite(crit).any():
            ax.plot(fc, crit, color="k", lw=1.6, path_effects=[WHITE_EDGE])
            kinds = sorted({c["kind"] for c in grids.critical}, key=lambda k: (k is None, k))
            for kind in kinds:
                rows = [c for c in grids.critical if c["kind"] == kind]
                marker = CRITICAL_MARKERS.get(kind, "s") if kind is not None else "s"
                label = rows[0]["kind_name"] if kind is not None else "kind not recorded"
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
                        path_effects=[WHITE_EDGE],
                        label=f"critical $F_e$: {label}",
                    )
                )
    ax.set_xlabel("$F_c$ [N]")
    ax.set_ylabel("$F_e$ [N]")
    ax.set_title("Stability of the equilibria reached (workspace.nc stability_margin)")
    if np.isnan(grids.margin).any():
        handles.append(patches.Patch(fc="0.88", ec="0.6", label="no margin in the file"))
    if handles:
        ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.12),
            fontsize=8,
            ncol=min(len(handles), 3),
            frameon=False,
        )
    _save(fig, path)
