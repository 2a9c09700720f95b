"""The validation points: which (Fe, Fc) the FEM is solved at, in which order, in how many
warm-started chains, and the chambers' forces and pressures there."""

from __future__ import annotations

import numpy as np

from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.model import build_rod, chamber_pressure
from rodsim import snake_order


def grid_axes(config: Config) -> tuple[np.ndarray, np.ndarray] | None:
    """The Fe and Fc values [N] of the FEM map when ``[fem] points`` is ``"grid"`` or a
    stride (every i-th value from the first, the last always included), else None."""
    spec = config.fem.points
    if spec is None or isinstance(spec, list) or hasattr(spec, "adaptive"):
        return None
    stride = (1, 1) if spec == "grid" else spec.stride
    axes = []
    for values, step in zip((config.sweep.Fe.grid(), config.sweep.Fc.grid()), stride,
                            strict=True):
        picked = list(range(0, len(values), step))
        if picked[-1] != len(values) - 1:
            picked.append(len(values) - 1)
        axes.append(np.asarray(values, dtype=float)[picked])
    return axes[0], axes[1]


def validation_points(config: Config) -> np.ndarray:
    """The (Fe, Fc) pairs to check [N], shape (n, 2).

    ``[fem] points`` when it lists pairs; the map of :func:`grid_axes` (Fe outer, Fc inner)
    when it is ``"grid"`` or a stride; the candidates of an adaptive choice, every point of
    the sweep grid (Fe outer, Fc inner); else the four corners of the sweep grid and the grid
    point nearest its centre (duplicates removed, so a one-value axis gives fewer points).
    """
    axes = grid_axes(config)
    if hasattr(config.fem.points, "adaptive"):
        axes = (config.sweep.Fe.grid(), config.sweep.Fc.grid())
    if axes is not None:
        fe, fc = np.meshgrid(*axes, indexing="ij")
        return np.column_stack([fe.ravel(), fc.ravel()])
    if config.fem.points is not None:
        return np.asarray(config.fem.points, dtype=float).reshape(-1, 2)
    return corners_and_centre(config)


def corners_and_centre(config: Config) -> np.ndarray:
    """The four corners of the sweep grid and its point nearest the centre (n, 2) [N]."""
    fe, fc = config.sweep.Fe.grid(), config.sweep.Fc.grid()
    centre = (fe[np.argmin(np.abs(fe - (fe[0] + fe[-1]) / 2))],
              fc[np.argmin(np.abs(fc - (fc[0] + fc[-1]) / 2))])
    points: list[tuple[float, float]] = []
    for pair in [(fe[0], fc[0]), (fe[-1], fc[0]), (fe[0], fc[-1]), (fe[-1], fc[-1]), centre]:
        if pair not in points:
            points.append((float(pair[0]), float(pair[1])))
    return np.asarray(points)


def solve_order(points: np.ndarray) -> list[int]:
    """Order of solving: greedy nearest neighbour from zero load in grid-scaled (Fe, Fc).

    Each point starts from the previous converged one, so short steps make easy paths.
    """
    scale = np.maximum(np.ptp(points, axis=0), 1e-12)
    scaled = points / scale
    here, left, order = np.zeros(2), list(range(len(points))), []
    while left:
        nearest = min(left, key=lambda k: (np.linalg.norm(scaled[k] - here), k))
        order.append(nearest)
        left.remove(nearest)
        here = scaled[nearest]
    return order


def solve_chains(config: Config, points: np.ndarray) -> list[list[int]]:
    """The points' solving order cut into warm-started chains (each solved by one task).

    A map (:func:`grid_axes`): the snake path through it (:func:`rodsim.snake_order`, each
    point a grid neighbour of the last) cut into ``chains`` contiguous pieces (the key of
    ``[fem] points``; default ``[execution] workers``, or 1); listed or default points: one
    chain, :func:`solve_order`.
    """
    axes = grid_axes(config)
    if axes is None:
        return [solve_order(points)]
    order = snake_order((axes[0].size, axes[1].size))
    spec = config.fem.points
    chains = getattr(spec, "chains", None) or config.execution.workers or 1
    return [piece.tolist() for piece in np.array_split(order, min(chains, order.size))]


def chamber_forces_at(config: Config, chamber_force: float) -> list[float]:
    """Force on each chamber of the module [N]: swept Fc on chamber 1 plus ``[load]`` fixed ones."""
    count = config.robot.chambers.count
    forces = [0.0] * count
    if config.load.chamber_forces is not None:
        for k, value in enumerate(config.load.chamber_forces[0]):
            forces[k] += float(value)
    if 1 in (config.sweep.actuated_modules or [1]):
        forces[0] += float(chamber_force)
    return forces


def chamber_pressures_at(config: Config, chamber_force: float) -> list[float]:
    """Pressure of each chamber [Pa] at swept chamber force ``chamber_force`` [N].

    :func:`chamber_forces_at` converted once with :func:`pipelines.model.chamber_pressure` over
    the rod section's ``chamber_area``.
    """
    area = build_rod(config).modules[0].section.chamber_area
    return [float(chamber_pressure(f, area)) for f in chamber_forces_at(config, chamber_force)]


def half_model_applies(config: Config, points: np.ndarray) -> bool:
    """Whether the FEM may be cut along y = 0: every load in the x-z plane at every point.

    Raises
    ------
    UserError
        ``[fem] half_model = true`` for loads that are not symmetric.
    """
    direction = np.asarray(config.load.direction)
    count = config.robot.chambers.count
    symmetric = direction[1] == 0.0 and config.robot.gravity[1] == 0.0
    for _, chamber_force in points:
        forces = chamber_forces_at(config, chamber_force)
        symmetric &= all(forces[k] == forces[(count - k) % count] for k in range(count))
    if config.fem.half_model is True and not symmetric:
        raise UserError("fem.half_model", True,
                        "the loads leave the x-z plane (y load or asymmetric chambers): "
                        "'auto' or false")
    return symmetric if config.fem.half_model == "auto" else bool(config.fem.half_model)
