"""The reachable volume as a design result: its value at a tip load and its exact gradient.

The volume of a three-chamber study at a tip load is the one ``reach3d.json`` gives
(:mod:`pipelines.sweep.reach3d`): enclosed by the image of the faces of the chamber box of the
config's three chamber axes, on their grid, certified a boundary by
:func:`pipelines.sweep.reach3d.check_boundary`. The face triangulation is the grid's, fixed,
so the volume is a smooth function of the face nodes' tips, and ``dV/dp = sum_v (dV/dx_v) .
(dx_v/dp)`` over those nodes: :func:`pipelines.sweep.reach3d.volume_gradient` times each node's
tip sensitivity (:func:`rodsim.sensitivities` of the grid's path at those nodes' cases, all
in one call, by the config's solver as every design result).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from pipelines.config import Config
from pipelines.config.axes import axes_of
from pipelines.design.evaluation import Evaluation, case_robots
from pipelines.design.spec import Result
from pipelines.errors import UserError
from pipelines.model import solver_settings, study_family
from pipelines.sweep.reach3d import (
    boundary_triangles,
    check_boundary,
    enclosed_volume,
    solve_chamber_grid,
    volume_gradient,
)
from rodsim import sensitivities

__all__ = ["volume_evaluation"]


def chamber_box(config: Config, option: str, text: str) -> tuple[np.ndarray, ...]:
    """The grid of the config's three chamber axes (their SI values), else UserError."""
    axes = axes_of(config, "chamber")
    if len(axes) != 3:
        raise UserError(option, text, "a config sweeping three chamber axes (Fc1, Fc2, Fc3 or "
                        "pressure1..3) for a volume, e.g. examples/workspace3d.toml")
    return tuple(np.asarray(a.values, dtype=float) for a in axes)


def volume_evaluation(config: Config, keys: Sequence[str], values: np.ndarray, result: Result,
                      *, gradient: bool = True) -> Evaluation:
    """The volume [m^3] at the result's tip load and design ``values`` of ``keys``, with its
    gradient [m^3 per unit of each key]; an :class:`pipelines.design.evaluation.Evaluation`
    (not converged where a case failed or the face image is no boundary)."""
    p = np.asarray(values, dtype=float)
    robots = case_robots(config, keys, result)

    @functools.lru_cache(maxsize=32)
    def robot(at: tuple[float, ...]):
        case, rod = robots(at)
        return case, rod, study_family(case, rod)

    case, rod, family = robot(tuple(map(float, p)))
    forces = chamber_box(case, "--maximize", result.text)
    settings = solver_settings(case)
    grid, path = solve_chamber_grid(rod, family, Fe=result.loads[0], forces=forces,
                                    settings=settings)
    check = check_boundary(grid.tips, grid.forces)
    if not check.valid:
        return Evaluation(float("nan"), None, False, False)
    points = grid.tips.reshape(-1, 3)
    triangles = boundary_triangles(grid.shape)
    signed = enclosed_volume(points, triangles)
    stable = bool(grid.stable.all())
    if not gradient:
        return Evaluation(abs(signed), None, True, stable)
    slope = np.sign(signed) * volume_gradient(points, triangles)
    nodes = np.unique(triangles)
    # the path's cases in grid order (it ran along a snake): the state of each face node
    cases = path[_grid_order(grid.shape)[nodes]]

    def build(q: np.ndarray):
        _, r, f = robot(tuple(map(float, q)))
        return r, f

    found = sensitivities(build, p, cases, tip_only=True, settings=settings)
    total = np.einsum("va,vak->k", slope[nodes], found.d_tip)
    return Evaluation(abs(signed), total, True, stable)


def _grid_order(shape: tuple[int, int, int]) -> np.ndarray:
    """For each flat grid index, its position on :func:`solve_chamber_grid`'s snake path."""
    from rodsim import snake_order

    order = snake_order(shape)
    where = np.empty(len(order), dtype=int)
    where[order] = np.arange(len(order))
    return where
