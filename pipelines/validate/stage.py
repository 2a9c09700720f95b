"""The validate stage's compute: the FEM at the validation points beside the rod's tips.

:func:`run_validation` builds the module from ``[robot]`` and ``[fem]``, meshes it (the mesh
cache of :mod:`pipelines.files.meshcache`), solves the FEM at each ``[fem] points`` pair
(default: the four corners and the centre of the sweep grid), each warm-started from the
previous converged one, takes the rod's tip at the same (Fe, Fc) from the workspace (or solves
it by the loading protocol when the point is off the grid), identifies a rod from the FEM and
returns ``validation.nc``'s content; ``pipelines.stages.validate_stage`` writes it. A point
whose Newton fails is recorded with its reason; the others finish.

Resume: given a records folder (the stage passes ``DIR/.cache/validate-<key>``), each finished
point is kept there as ``point_<k>.npz`` (its results and the converged state with the loads it
reached) the moment it completes. A rerun reuses every whole record, warm-starts the next
unsolved point from the stored state of the previous converged one, exactly as the
uninterrupted run would, and solves only the rest.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import xarray as xr

from femcheck import GeometryError
from femcheck.solver import mkl_threads
from pipelines.config import Config
from pipelines.execution.progress import PointProgress
from pipelines.files.keys import stage_key
from pipelines.files.meshcache import mesh_cache_dir, study_mesh
from pipelines.validate.adaptive import AdaptiveChoice, adaptive_summary
from pipelines.validate.bands import with_bands
from pipelines.validate.dataset import validation_dataset, with_identified
from pipelines.validate.discrepancy import with_discrepancy
from pipelines.validate.fem import PointRecords, solve_in_chains, solve_points
from pipelines.validate.module import check_supported, fem_geometry, geometry_error
from pipelines.validate.points import (
    corners_and_centre,
    grid_axes,
    half_model_applies,
    solve_chains,
    validation_points,
)
from pipelines.validate.probes import run_identification
from pipelines.validate.rods import check_same_rod, rod_tips


def run_validation(config: Config, workspace: xr.Dataset, out_dir: str | Path, *,
                   records_folder: str | Path | None = None) -> xr.Dataset:
    """Solve the FEM at the validation points; ``validation.nc``'s content.

    Parameters
    ----------
    config : Config
        Resolved configuration; ``[robot]`` and ``[fem]`` define the 3D model.
    workspace : xarray.Dataset
        The rod sweep (``workspace.nc``) of the same config, loaded.
    out_dir : path-like
        Run folder; receives ``fem/point_XX.vtu`` as each point finishes (and the mesh cache
        ``.cache/meshes/`` unless ``[fem] cache_dir`` is given).
    records_folder : path-like, optional
        Folder of the per-point records (see the module docstring); ``None``: no records,
        every point is solved. Records of another key (:func:`pipelines.files.keys.stage_key`
        of the validate stage) or that cannot be read whole are ignored and their points
        solved again.

    Returns
    -------
    xarray.Dataset
        ``validation.nc``'s content (schema in docs/CONTRACTS.md).

    Raises
    ------
    UserError
        Unsupported robot or loads, an invalid geometry (before meshing), a workspace swept
        with another robot or a ``[fem] cache_dir`` outside the run folder and the user cache.
    """
    out_dir = Path(out_dir)
    check_supported(config)
    mesh_cache_dir(config.fem.cache_dir, out_dir)  # refuse a bad cache_dir before any work
    geometry = fem_geometry(config)
    points = validation_points(config)
    half = half_model_applies(config, points)
    check_same_rod(config, workspace)
    rods = rod_tips(config, workspace, points)
    try:
        mesh = study_mesh(config.fem, geometry, half=half, out_dir=out_dir)
    except GeometryError as error:
        raise geometry_error(error) from None
    records = None if records_folder is None else PointRecords(
        Path(records_folder), stage_key("validate", config), points, out_dir)
    chains = solve_chains(config, points)
    adaptive = config.fem.points if hasattr(config.fem.points, "adaptive") else None
    choice = None
    if adaptive is not None:
        choice = AdaptiveChoice(points, rods, first=corners_and_centre(config),
                                max_points=adaptive.adaptive,
                                tolerance=adaptive.tolerance * geometry.length)
    total = len(points) if choice is None else adaptive.adaptive
    with mkl_threads(config.fem.solver_threads), PointProgress(total) as progress:
        if choice is not None or len(chains) == 1:
            solutions, solver_name, problem = solve_points(config, geometry, mesh, points,
                                                           out_dir, records, progress,
                                                           choice or chains[0])
        else:
            solutions, solver_name, problem = solve_in_chains(config, geometry, mesh, points,
                                                              out_dir, records, chains)
        if choice is not None:  # the points chosen, in the order solved
            points = points[choice.order]
            rods = [rods[k] for k in choice.order]
            solutions = [solutions[k] for k in choice.order]
        identified = None
        if config.fem.identify.enabled and problem is not None:
            identified = run_identification(
                config, problem, points, np.array([s.tip_displacement for s in solutions]),
                np.array([s.converged for s in solutions]))
    dataset = validation_dataset(config, geometry, points, rods, solutions, half, mesh,
                                 solver_name)
    dataset.attrs["fem_chains"] = 1 if choice is not None else len(chains)
    if choice is not None:
        dataset.attrs["adaptive"] = json.dumps(adaptive_summary(choice, geometry.length))
    axes = grid_axes(config)
    if axes is not None:
        dataset.attrs["grid_shape"] = [axes[0].size, axes[1].size]
    if identified is not None:
        dataset = with_identified(dataset, identified, geometry.length, config)
    if config.fem.bands.enabled:
        dataset = with_bands(dataset, config, points, rods, out_dir)
    return with_discrepancy(dataset, workspace)
