"""Off-screen PyVista renders of the deformed FEM module (the rods are drawn by the
centrelines figure, not rendered).

PyVista comes from :mod:`reports.offscreen` (no X server needed); the FEM meshes are read
and told apart (reference or deformed points, half model) by :mod:`reports.fem_meshes`.
Geometry is scaled to millimetres for display only.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from reports import offscreen
from reports.data import RunData, inside_run
from reports.fem_meshes import (
    displacement_field,
    is_half_model,
    mirrored,
    read_mesh,
    reference_and_deformed,
)
from reports.figures import COLOUR_MAPS, PALETTE, raster_formats

MM = 1e3
"""Metres to millimetres, for display."""

WINDOW = (900, 1100)
"""Size of a render [pixels]."""

FEM_AXIS_FONT = 22
"""Font size of a FEM render's axis labels and titles [VTK points]: legible when the render is
shown at its page width (about 60 % of :data:`WINDOW`) or printed."""

FEM_LABELS = (3, 0, 6)
"""Labels wanted along x, y and z of a FEM render: few, so that large ones do not run into
each other at the box's corners, and none along y, which runs towards the camera (its labels,
seen end on, would pile up on the others)."""

MODULE_OPACITY = 0.2
"""Opacity of the FEM module's surface: low enough for the rod centreline inside to show."""

ROD_COLOUR = PALETTE["green"]
"""Colour of the rod centreline in a FEM render: far from every colour of the displacement
map (plasma: purple to yellow) and from the grey wireframe."""


def new_plotter(pv: Any) -> Any:
    """A white off-screen plotter with anti-aliasing and the project's lighting.

    Parameters
    ----------
    pv : module
        PyVista (:func:`reports.offscreen.pyvista_offscreen`).

    Returns
    -------
    pyvista.Plotter
        Of :data:`WINDOW` pixels.
    """
    plotter = pv.Plotter(off_screen=True, window_size=WINDOW)
    plotter.set_background("white")
    plotter.enable_anti_aliasing("ssaa")
    return plotter


def finish(
    plotter: Any,
    path: Path,
    title: str,
    view: tuple[float, float, float] = (0.3, -1.0, 0.25),
    *,
    labels: tuple[int, int, int] = (4, 3, 6),
    font_size: int = 14,
) -> None:
    """Add axes in millimetres and a title, look at the x–z plane, and write the PNG.

    The camera looks from ``view`` (mostly −y: x to the right, z up, turned a little to show
    depth) with a parallel projection fitted to the scene.

    Parameters
    ----------
    plotter : pyvista.Plotter
        The scene, in millimetres.
    path : Path
        PNG to write.
    title : str
        Text at the top of the picture.
    view : tuple of float, optional
        Direction the camera looks from.
    labels : tuple of int, optional
        Labels wanted along x, y and z (:func:`round_bounds` picks round ones); 0 for an
        axis without labels or title.
    font_size : int, optional
        Size of the axes' labels and titles [VTK points].
    """
    xmin, xmax, ymin, ymax, zmin, zmax = plotter.bounds
    axes = [
        round_bounds(lo, hi, max(count, 2))
        for lo, hi, count in zip((xmin, ymin, zmin), (xmax, ymax, zmax), labels, strict=True)
    ]
    # VTK refuses an empty title: an axis without labels gets a blank one
    titles = [f"{axis} [mm]" if count else " " for axis, count in zip("xyz", labels, strict=True)]
    plotter.show_bounds(
        bounds=[b for lo, hi, _ in axes for b in (lo, hi)],
        grid="back",
        location="outer",
        fmt="%.0f",
        n_xlabels=axes[0][2],
        n_ylabels=axes[1][2],
        n_zlabels=axes[2][2],
        show_xlabels=labels[0] > 0,
        show_ylabels=labels[1] > 0,
        show_zlabels=labels[2] > 0,
        xtitle=titles[0],
        ytitle=titles[1],
        ztitle=titles[2],
        color="black",
        font_size=font_size,
    )
    plotter.add_text(title, font_size=12, color="black")
    xmin, xmax, ymin, ymax, zmin, zmax = plotter.bounds
    centre = np.array([(xmin + xmax) / 2, (ymin + ymax) / 2, (zmin + zmax) / 2])
    plotter.camera_position = [
        tuple(centre + np.array(view)),
        tuple(centre),
        (0.0, 0.0, 1.0),
    ]
    plotter.enable_parallel_projection()
    plotter.reset_camera()
    plotter.camera.zoom(0.95)
    plotter.screenshot(str(path))


ROUND_STEPS = (1.0, 2.0, 2.5, 5.0, 10.0)
"""Tick spacings allowed, times a power of ten."""


def round_bounds(low: float, high: float, count: int) -> tuple[float, float, int]:
    """Axis bounds at round ticks covering [low, high] with about ``count`` labels.

    Parameters
    ----------
    low, high : float
        Data range (any units).
    count : int
        Wanted number of labels (at least 2).

    Returns
    -------
    low, high : float
        Multiples of the chosen spacing, ``low <= data <= high``.
    labels : int
        Number of labels from ``low`` to ``high`` at that spacing.

    Examples
    --------
    >>> round_bounds(-123.4, 0.0, 6)
    (-125.0, 0.0, 6)
    >>> round_bounds(-19.8, 57.6, 4)
    (-20.0, 60.0, 5)
    """
    span = max(high - low, 1e-12)
    power = 10.0 ** np.floor(np.log10(span / max(count - 1, 1)))
    best: tuple[float, float, float, int] | None = None
    for step in (k * power * scale for scale in (0.1, 1.0, 10.0) for k in ROUND_STEPS):
        lo = float(np.floor(low / step + 1e-9) * step)
        hi = float(np.ceil(high / step - 1e-9) * step)
        labels = int(round((hi - lo) / step)) + 1
        # as many labels as asked, and bounds as close to the data as they can be
        score = abs(labels - count) + 2.0 * ((hi - lo) / span - 1.0)
        if best is None or score < best[0]:
            best = (score, lo + 0.0, hi + 0.0, labels)
    assert best is not None
    return best[1], best[2], best[3]


class ColourScale(NamedTuple):
    """The displacement colour bar shared by every FEM render of a report."""

    high: float
    """Top of the bar [mm]: the largest |u| of the meshes rendered, rounded up to a tick (the
    bottom is 0)."""
    labels: int
    """Number of tick labels from 0 to :attr:`high`, at a round spacing."""

    @property
    def fmt(self) -> str:
        """printf format of the tick labels: as few decimals as the round spacing needs."""
        step = self.high / max(self.labels - 1, 1)
        decimals = next(
            (d for d in range(4) if abs(round(step, d) - step) <= 1e-9 * max(step, 1e-12)), 4
        )
        return f"%.{decimals}f"


COLOUR_LABELS = 6
"""Tick labels wanted on the displacement colour bar (:func:`round_bounds` picks round ones)."""


def displacement_scale(data: RunData, vtus: list[Path]) -> ColourScale:
    """The colour bar shared by the renders of ``vtus``: 0 to their largest |u|, rounded up.

    The displacements are read here once for all the renders; a mesh that cannot be read or
    has no displacement field adds nothing (its render reports the failure, or shows the mesh
    uncoloured).

    Parameters
    ----------
    data : RunData
        The loaded run; a mesh outside its folder is not opened.
    vtus : list of Path
        The FEM meshes to be rendered.

    Returns
    -------
    ColourScale
        From 0 to the largest |u| [mm] over the meshes, at round ticks
        (:func:`round_bounds`); 0 to 1 mm when no mesh has a displacement.
    """
    peak = 0.0
    for vtu in vtus:
        if inside_run(data.run_dir, Path(vtu).resolve()) is None:
            continue
        try:
            mesh = read_mesh(vtu)
        except (RuntimeError, OSError, ValueError):
            continue
        name = displacement_field(mesh)
        if name is not None:
            u = np.linalg.norm(np.asarray(mesh.point_data[name], dtype=float), axis=1)
            peak = max(peak, float(np.nanmax(u, initial=0.0)) * MM)
    _, high, labels = round_bounds(0.0, peak if peak > 0 else 1.0, COLOUR_LABELS)
    return ColourScale(high, labels)


def _tube(pv: Any, points_mm: np.ndarray, radius: float) -> Any:
    """A tube along a polyline given in millimetres."""
    return pv.lines_from_points(points_mm).tube(radius=radius, n_sides=16, capping=True)


def fem_module(
    data: RunData,
    vtu: Path,
    path: Path,
    point: int | None,
    *,
    scale: ColourScale | None = None,
    formats: tuple[str, ...] = ("svg", "pdf"),
) -> str:
    """Render a deformed FEM module coloured by |u|, with the rod centreline overlaid.

    A half model (cut along the symmetry plane y = 0) is mirrored to the full module for the
    picture; the module is drawn mostly transparent and the rod centreline as a thick tube in
    a strong colour, so that the centreline inside shows.

    Parameters
    ----------
    data : RunData
        The loaded run.
    vtu : Path
        FEM result mesh with a displacement point field (its points may be the reference or
        the deformed configuration, see :func:`reports.fem_meshes.reference_and_deformed`),
        or a mesh already in the deformed configuration when it has no displacement field.
    path : Path
        PNG to write (SVG and PDF companions beside it, see
        :func:`reports.figures.raster_formats`).
    point : int or None
        Index of the validation point the mesh belongs to (for the rod overlay), or None.
    scale : ColourScale, optional
        Colour bar of |u| [mm] shared by the renders of one report
        (:func:`displacement_scale` of all their meshes); by default this mesh's own.
    formats : tuple of str, optional
        Companion formats of the PNG (:func:`reports.figures.raster_formats`).

    Returns
    -------
    str
        A caption saying what is shown.

    Raises
    ------
    ValueError
        ``vtu`` lies outside ``data.run_dir`` (it is not opened).
    """
    mesh = read_mesh(vtu, run_dir=data.run_dir)
    pv = offscreen.pyvista_offscreen()
    if scale is None:
        scale = displacement_scale(data, [vtu])
    name = displacement_field(mesh)
    surface = mesh.extract_surface(algorithm=None)
    half = is_half_model(data, np.asarray(mesh.points, dtype=float))
    plotter = new_plotter(pv)
    try:
        surface, caption = _module(pv, plotter, surface, name, half, scale)
        label, overlay = _rod_overlay(pv, plotter, data, point, surface)
        finish(plotter, path, f"FEM: {vtu.name}  {label}", labels=FEM_LABELS,
               font_size=FEM_AXIS_FONT)
    finally:
        plotter.close()
    raster_formats(path, formats)
    return caption + overlay


def _module(
    pv: Any, plotter: Any, surface: Any, name: str | None, half: bool, scale: ColourScale
) -> tuple[Any, str]:
    """Add the FEM module's surface to the scene: deformed and coloured by |u| on the colour
    bar ``scale`` over its undeformed wireframe (displacement field ``name``), or as stored
    without one; mirrored to the full module when it is the ``half`` model. Returns the
    surface drawn [mm] and the caption."""
    points = np.asarray(surface.points, dtype=float)
    if name is not None:
        u = np.asarray(surface.point_data[name], dtype=float)
        ref_points, def_points, _ = reference_and_deformed(points, u)
        reference = surface.copy()
        reference.points = ref_points * MM
        surface.points = def_points * MM
        surface.point_data["|u| [mm]"] = np.linalg.norm(u, axis=1) * MM
        if half:
            reference = mirrored(pv, reference, ())
            surface = mirrored(pv, surface, (name,))
        plotter.add_mesh(reference, style="wireframe", color="#999999", opacity=0.12)
        plotter.add_mesh(
            surface,
            scalars="|u| [mm]",
            cmap=COLOUR_MAPS["displacement"],
            smooth_shading=False,
            opacity=MODULE_OPACITY,
            clim=(0.0, scale.high),
            scalar_bar_args={
                "title": "displacement [mm]",
                "color": "black",
                "vertical": True,
                "position_x": 0.78,
                "position_y": 0.2,
                "width": 0.07,
                "height": 0.6,
                "n_labels": scale.labels,
                "fmt": scale.fmt,
                "title_font_size": 22,
                "label_font_size": 22,
            },
        )
        caption = (
            f"deformed FEM mesh coloured by |u| (field '{name}'; colour scale shared by all FEM "
            f"renders: 0–{scale.high:g} mm), undeformed wireframe"
        )
    else:
        surface.points = points * MM
        if half:
            surface = mirrored(pv, surface, ())
        plotter.add_mesh(surface, color="lightsteelblue", opacity=MODULE_OPACITY)
        caption = "FEM mesh as stored (it has no displacement field)"
    if half:
        caption += (
            "; the FEM solved the half model y ≤ 0 (symmetry plane y = 0), mirrored here "
            "to the full module"
        )
    return surface, caption


def _rod_overlay(
    pv: Any, plotter: Any, data: RunData, point: int | None, surface: Any
) -> tuple[str, str]:
    """Add the rod centreline at the loads of validation point ``point`` inside the module
    ``surface`` [mm]; returns the loads' label and the caption's addition ("" without a
    point)."""
    if point is None or data.validation is None:
        return "", ""
    val = data.validation
    fe = float(val["Fe"].values[point])
    fc = float(val["Fc"].values[point])
    rod, interpolated = rod_at(data, fe, fc)
    label = f"Fe = {fe:.3g} N, Fc = {fc:.3g} N"
    if rod is None:
        return label, "; no rod centreline drawn (loads outside the sweep or not finite)"
    radius = max(float(np.ptp(surface.points[:, 2])) / 50.0, 1e-6)
    plotter.add_mesh(_tube(pv, rod * MM, radius), color=ROD_COLOUR, smooth_shading=True)
    caption = "; green tube: rod centreline at the same loads"
    if interpolated:
        caption += " (interpolated linearly between the sweep's grid cases)"
    return label, caption


def rod_at(data: RunData, fe: float, fc: float) -> tuple[np.ndarray | None, bool]:
    """The rod centreline at the loads (fe, fc): a grid case's, or interpolated between them.

    Parameters
    ----------
    data : RunData
        The loaded run.
    fe, fc : float
        Tip load and chamber force [N].

    Returns
    -------
    centreline : numpy.ndarray or None
        Node positions [m], shape (node, 3); None without a ``centerline`` in workspace.nc,
        for loads outside the sweep or a centreline that is not finite.
    interpolated : bool
        True when interpolated linearly between the sweep's grid cases.
    """
    if "centerline" not in data.workspace:
        return None, False
    line = data.workspace["centerline"]
    fes, fcs = line["Fe"].values, line["Fc"].values
    if not (fes.min() <= fe <= fes.max() and fcs.min() <= fc <= fcs.max()):
        return None, False
    on_grid = bool(np.isclose(fes, fe).any() and np.isclose(fcs, fc).any())
    if on_grid:
        chosen = line.isel(Fe=int(np.argmin(abs(fes - fe))), Fc=int(np.argmin(abs(fcs - fc))))
    else:
        chosen = line.interp(Fe=fe, Fc=fc)
    values = chosen.transpose("node", "xyz").values.astype(float)
    return (values if np.isfinite(values).all() else None), not on_grid
