"""Matplotlib figures of a run (Agg, no pyplot state): the study's Figs. 4A, 4B and 5 and more.

Every figure function takes a loaded :class:`reports.data.RunData` and returns a matplotlib
figure; :func:`save` writes it in each of :data:`FORMATS`. One module per kind of figure:

- :mod:`~reports.figures.style`: palette, colour maps, fonts, saving (PNG, SVG, PDF);
- :mod:`~reports.figures.axes`: axes several figures share (x–z in mm, maps over Fe, Fc);
- :mod:`~reports.figures.workspace`: centrelines (Fig. 4A) and the tip workspace (Fig. 4B);
- :mod:`~reports.figures.fit`: fitted surfaces (Fig. 5), CV curves, error maps, the study's
  polynomials minus our rod;
- :mod:`~reports.figures.validation`: rod vs FEM;
- :mod:`~reports.figures.stability`: the stability map;
- :mod:`~reports.figures.robot`: the module drawn to scale;
- :mod:`~reports.figures.dynamics`: the tip against time (Fig. 3);
- :mod:`~reports.figures.summary`: the run at a glance, under the verdict.

The names below are those the rest of reports uses; helpers stay in their modules.
"""

from reports.figures.dynamics import TRAJECTORY_TIP, trajectory_tip
from reports.figures.fit import cv_curves, error_maps, study_differences, surfaces
from reports.figures.robot import robot_geometry, robot_sketch
from reports.figures.stability import stability_caption, stability_map
from reports.figures.style import (
    COLOUR_MAPS,
    DPI,
    FORMATS,
    MM,
    PALETTE,
    VECTOR_FORMATS,
    colour_map,
    raster_formats,
    save,
)
from reports.figures.summary import panels as summary_panels
from reports.figures.summary import summary
from reports.figures.validation import (
    ROD_ERRORS,
    grid_shape,
    validation_map,
    validation_rods,
    validation_tips,
)
from reports.figures.workspace import centerlines, pick_fe_index, workspace_lines

__all__ = [
    "COLOUR_MAPS",
    "DPI",
    "FORMATS",
    "MM",
    "PALETTE",
    "ROD_ERRORS",
    "TRAJECTORY_TIP",
    "VECTOR_FORMATS",
    "centerlines",
    "colour_map",
    "cv_curves",
    "error_maps",
    "grid_shape",
    "pick_fe_index",
    "raster_formats",
    "robot_geometry",
    "robot_sketch",
    "save",
    "stability_caption",
    "stability_map",
    "study_differences",
    "summary",
    "summary_panels",
    "surfaces",
    "trajectory_tip",
    "validation_map",
    "validation_rods",
    "validation_tips",
    "workspace_lines",
]
