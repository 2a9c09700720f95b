"""The page's figures: which matplotlib figures a run can show, with their headings and
captions, each written as PNG (for the page) and in the vector formats beside it."""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import NamedTuple

from matplotlib.figure import Figure

from reports import calibration, figures
from reports.data import RunData
from reports.grids import stability_grids, tip_band, tip_xz
from reports.html import mm
from reports.page import uncertainty

CSS_PX_PER_INCH = 120
"""CSS pixels per inch of a figure on the page: 1.25 times its printed size, so that its 9 pt
text reads like the page's own (PNG at 200 dpi stays sharp on high-density screens)."""


@dataclass
class FigureEntry:
    """One picture of the page.

    Attributes
    ----------
    file : str
        PNG file name, relative to the report folder.
    title : str
        Heading shown above the picture.
    caption : str
        What the picture shows.
    formats : tuple of str
        Other formats written beside the PNG with the same stem (``svg``, ``pdf``).
    width : int or None
        Width to show it at [CSS px] (its size as designed), None for the PNG's own.
    """

    file: str
    title: str
    caption: str
    formats: tuple[str, ...] = figures.VECTOR_FORMATS
    width: int | None = None

    @property
    def others(self) -> list[tuple[str, str]]:
        """``(format, file name)`` of the other formats, e.g. ``("svg", "cv.svg")``."""
        stem = Path(self.file).stem
        return [(fmt, f"{stem}.{fmt}") for fmt in self.formats]



class Plot(NamedTuple):
    """One matplotlib figure the run can show, before it is drawn."""

    name: str
    """Name of the figure, also the stem of its files."""
    title: str
    """Heading shown above the picture."""
    caption: str
    """What the picture shows."""
    draw: Callable[[], Figure]
    """Returns the figure."""


def png_size(path: Path) -> tuple[int, int]:
    """Width and height [pixels] of a PNG, from its IHDR chunk (PNG spec, 11.2.2).

    Parameters
    ----------
    path : Path
        A PNG file.

    Returns
    -------
    tuple of int
    """
    with open(path, "rb") as handle:
        head = handle.read(24)
    width, height = struct.unpack(">II", head[16:24])
    return int(width), int(height)



def add_figure(out: Path, plot: Plot, formats: tuple[str, ...]) -> FigureEntry:
    """Draw one figure, write it in ``formats`` and describe it.

    Parameters
    ----------
    out : Path
        Report folder; the figure is written to ``out / f"{plot.name}.png"`` (and ``.svg``,
        ``.pdf`` beside it).
    plot : Plot
        The figure to draw.
    formats : tuple of str
        Formats written (:data:`reports.figures.FORMATS`; PNG always, for the page).

    Returns
    -------
    FigureEntry
        The picture as the page shows it, at its designed size.
    """
    file = f"{plot.name}.png"
    figures.save(plot.draw(), out / file, ("png", *(f for f in formats if f != "png")))
    width = round(png_size(out / file)[0] * CSS_PX_PER_INCH / figures.DPI)
    return FigureEntry(
        file, plot.title, plot.caption, tuple(f for f in formats if f != "png"), width
    )


def write_figures(
    data: RunData, out: Path, fe_index: int, formats: tuple[str, ...],
    progress: Callable[[str], None] | None = None,
) -> dict[str, FigureEntry]:
    """Write the matplotlib figures of the run in ``formats`` and describe them.

    Parameters
    ----------
    data : RunData
        The loaded run.
    out : Path
        Report folder.
    fe_index : int
        Index of the tip load of the centreline figure into the ``Fe`` coordinate.
    formats : tuple of str
        Formats written (PNG always).
    progress : callable, optional
        Told each figure's name before it is drawn.

    Returns
    -------
    dict of str to FigureEntry
        The pictures by name, in the order drawn.
    """
    drawn = {}
    for plot in plots(data, fe_index):
        if progress is not None:
            progress(plot.name)
        drawn[plot.name] = add_figure(out, plot, formats)
    return drawn


def plots(data: RunData, fe_index: int) -> list[Plot]:
    """The matplotlib figures this run can show, in the order they are drawn.

    Parameters
    ----------
    data : RunData
        The loaded run; a figure is left out when the files lack what it shows.
    fe_index : int
        Index of the tip load of the centreline figure into the ``Fe`` coordinate.

    Returns
    -------
    list of Plot
    """
    return [
        *_summary(data),
        *_robot(data),
        *_workspace(data, fe_index),
        *_stability(data),
        *_fit(data),
        *_validation(data),
        *_dynamics(data),
        *_calibration(data),
    ]


def _summary(data: RunData) -> list[Plot]:
    """The run at a glance, under the verdict: its panels are those the run has data for."""
    intervals = uncertainty.surrogate_rows(data)
    drawn = figures.summary_panels(data, intervals)
    names = [getattr(draw, "func", draw).__name__ for draw in drawn]
    study = "; (b) the study's Table 1 minus our rod's tip x (diverging map, white at zero)"
    third = (
        "; (c) rod (circles) and FEM (triangles) tips at the validation points (validation.nc)"
        if "_fem" in names
        else "; (c) the surrogates' prediction-interval half widths (fit.json conformal)"
        if "_intervals" in names
        else ""
    )
    return [
        Plot(
            "summary",
            "The run at a glance",
            "(a) Tip positions of workspace.nc on lines of constant Fe (colour), equal scale in "
            "x and z, with the study's Tables 1–2 dashed where fit.json has them"
            + (study if "_study_difference" in names else "") + third + ".",
            partial(figures.summary, data, intervals),
        )
    ]


def _robot(data: RunData) -> list[Plot]:
    """The module drawn to scale, when the workspace and the config give its geometry."""
    geometry = figures.robot_geometry(data)
    if geometry is None:
        return []
    return [
        Plot(
            "robot",
            "The module",
            "Drawn to scale: chamber positions from workspace.nc chamber_positions (section "
            "frame), bore and tube radii and length from the config; chamber 1 (labelled in "
            "vermillion) carries Fc.",
            partial(figures.robot_sketch, geometry),
        )
    ]


def _workspace(data: RunData, fe_index: int) -> list[Plot]:
    """The study's Figs. 4A and 4B, and its polynomials minus our rod."""
    fe = float(data.workspace["Fe"].values[fe_index])
    what = (
        "positions (workspace.nc x, z)"
        if tip_xz(data)[2]
        else "displacements (workspace.nc ux, uz: the file has no x, z)"
    )
    study = " Dashed black: the study's polynomials (Tables 1–2) on lines of constant Fe."
    band = (
        f" Error bars: {uncertainty.band_sentence(data)} (workspace.nc ux_low … uz_high), "
        "from its low to its high end in x and in z at each converged tip."
        if tip_band(data) is not None
        else ""
    )
    plots = []
    if "centerline" in data.workspace:
        plots.append(
            Plot(
                "centerlines",
                "Centrelines at one tip load (study Fig. 4A)",
                f"Deformed centrelines (workspace.nc centerline) at Fe = {fe:.3g} N for every "
                "Fc, in the x–z plane; circles mark the tips; dashed grey lines did not "
                "converge.",
                partial(figures.centerlines, data, fe_index=fe_index),
            )
        )
    plots.append(
        Plot(
            "workspace",
            "Tip workspace (study Fig. 4B)",
            f"Tip {what}. Coloured lines: constant tip load Fe, Fc increasing to the right "
            "(as in the study); grey lines: constant chamber force Fc, labelled in N at the "
            "largest Fe." + (study if data.study_evaluated else "") + band
            + " Crosses: not converged.",
            partial(figures.workspace_lines, data),
        )
    )
    if data.study_evaluated:
        plots.append(
            Plot(
                "study_difference",
                "The study's polynomials minus our rod",
                "Tables 1 (x) and 2 (z) of the study evaluated on our grid minus our rod "
                "(workspace.nc x and uz), in mm; contours labelled in mm, the bold one is zero.",
                partial(figures.study_differences, data),
            )
        )
    return plots


def _stability(data: RunData) -> list[Plot]:
    """The stability map, when the workspace has the stability variables; its caption names
    the margin it shows and only what it draws (:func:`reports.figures.stability_caption`)."""
    if stability_grids(data) is None:
        return []
    return [
        Plot(
            "stability",
            "Stability map",
            figures.stability_caption(data),
            partial(figures.stability_map, data),
        )
    ]


def _fit(data: RunData) -> list[Plot]:
    """The study's Fig. 5, the CV curves and the error maps, when the run has a fit (the
    surfaces and the maps only with the polynomials evaluated, ``surrogates.nc``)."""
    if data.fit is None:
        return []
    cv = Plot(
        "cv",
        "Cross-validation error against order",
        "Leave-one-out RMSE of each order tried (fit.json cv); the star marks the order used.",
        partial(figures.cv_curves, data),
    )
    if data.surrogates is None:
        return [cv]
    surfaces = Plot(
        "surfaces",
        "Fitted surfaces and rod data (study Fig. 5)",
        "Surfaces: the polynomials of fit.json (evaluated by softreach fit, surrogates.nc); "
        "blue points: rod data of workspace.nc"
        + ("; black wireframe: the study's Tables 1–2." if data.study_evaluated else ".")
        + _conformal_caption(data),
        partial(figures.surfaces, data),
    )
    error_maps = Plot(
        "error_maps",
        "Surrogate error maps",
        "Surrogate − rod (signed, in mm; diverging map, white at zero) of the fit on the full "
        "grid at every converged case. The dashed box is the inner box of the extrapolation "
        "test (fitted inside, evaluated on the hatched rest); circles are the held-out "
        "points of the interpolation test when fit.json lists them.",
        partial(figures.error_maps, data),
    )
    return [surfaces, cv, error_maps]


def _conformal_caption(data: RunData) -> str:
    """The surrogates' prediction intervals (fit.json conformal) for Fig. 5's caption, "" when
    fit.json has none."""
    rows = uncertainty.surrogate_rows(data)
    if not rows:
        return ""
    each = "; ".join(
        f"{r['name']} ± {mm(r['max'], 2)} mm at most (mean ± {mm(r['mean'], 2)} mm)"
        for r in rows
    )
    level = f"{100 * rows[0]['level']:g} %"
    method = uncertainty.method_words(rows[0]["method"])
    return (
        f" The {level} prediction interval of each polynomial against the rod (fit.json "
        f"conformal, {method}): {each}. It is given in each panel's title, not drawn: at "
        "this scale it would lie within the surface."
    )


def _validation(data: RunData) -> list[Plot]:
    """The rod-vs-FEM map, each rod's error (unless the map shows it) and the tips."""
    val = data.validation
    if val is None:
        return []
    plots = [
        Plot(
            "validation_map",
            "Rod vs FEM tip error",
            "Tip error |u_FEM − u_rod| in mm at each validation point over (Fe, Fc); "
            "squares with a thick edge did not converge (their error is at a reduced load). "
            "A map run ([fem] points = \"grid\" or a stride) shows it in % of L over the "
            "whole map, for each rod; crosses did not converge.",
            partial(figures.validation_map, data),
        )
    ]
    # a map run has the rods' errors in its map
    if "identified_tip_error_percent_length" in val and figures.grid_shape(val) is None:
        bands = any(f"{name}_low" in val and f"{name}_high" in val
                    for name in figures.ROD_ERRORS.values() if name in val)
        plots.append(
            Plot(
                "validation_rods",
                "Geometry-derived and FEM-identified rod vs FEM",
                "Tip error in % of L of the study's rod (geometry-derived section), of the rod "
                "identified from four small-load FEM solves (none of them a validation point) "
                "and of that rod with the FEM's gain law (gains that grow with Fc, set at the "
                "points with Fe = 0: zero error there by construction), at each point"
                + ("; error bars: the spread over the uncertain FEM inputs ([fem.bands], "
                   "validation.nc *_low, *_high)." if bands
                   else "; [fem.bands] is off, so no spread over the FEM's inputs is shown."),
                partial(figures.validation_rods, data),
            )
        )
    plots.append(
        Plot(
            "validation_tips",
            "Rod and FEM tip positions",
            "Rod (circles) and FEM (triangles) tip positions of validation.nc, over the rod "
            "workspace of workspace.nc.",
            partial(figures.validation_tips, data),
        )
    )
    return plots


def _dynamics(data: RunData) -> list[Plot]:
    """The study's Fig. 3, when the run has a ``trajectory.nc`` with a tip coordinate."""
    traj = data.trajectory
    if traj is None or not any(n in traj for n in figures.TRAJECTORY_TIP):
        return []
    return [
        Plot(
            "trajectory",
            "Tip against time (study Fig. 3)",
            "Tip coordinates of trajectory.nc against time, and its energies when recorded.",
            partial(figures.trajectory_tip, data),
        )
    ]


def _calibration(data: RunData) -> list[Plot]:
    """The calibration's residual map, when the run has a calibration with residuals."""
    if not calibration.has_residuals(data):
        return []
    return [
        Plot(
            calibration.FIGURE,
            "Calibration residuals",
            calibration.FIGURE_CAPTION,
            partial(calibration.residual_figure, data),
        )
    ]
