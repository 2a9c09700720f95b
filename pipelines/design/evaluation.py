"""What one result of a design point is (its value, its gradient and the state's flags), and
the robot it is evaluated on."""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from pipelines.config import Config, with_value
from pipelines.design.spec import Result
from pipelines.model import build_rod
from rodsim import LoadFamily, Rod, Solution, SolverSettings, solve_path

__all__ = ["Evaluation", "case_robots", "coordinate", "protocol_state", "rest_tip_slope"]


def protocol_state(rod: Rod, family: LoadFamily, fe: float, fc: float,
                   settings: SolverSettings) -> Solution:
    """The state at tip load ``fe`` and chamber force ``fc`` [N] of the family ``(Fe, F)`` by
    the study's protocol from the straight rod: the chamber force at Fe = 0, then the load."""
    return solve_path(rod, family, np.array([[0.0, fc], [fe, fc]]), settings=settings)[-1]


def coordinate(name: str, tip: np.ndarray, rod: Rod) -> float:
    """The tip coordinate ``name`` [m] (x, y or z, or ux, uy or uz: its move from the straight
    tip of ``rod``) of the tip position ``tip``."""
    axis = "xyz".index(name[-1])
    return float(tip[axis] - (rod.rest_tip[axis] if name.startswith("u") else 0.0))


def case_robots(config: Config, keys: Sequence[str], result: Result
                ) -> Callable[[tuple[float, ...]], tuple[Config, Rod]]:
    """``robot(values) -> (config, rod)`` of ``result``'s case at the design ``values`` of
    ``keys``: the config with them and the case's own keys set. Cached, because the
    sensitivities build the robot at ``p +- h`` and the displacement's and the volume's
    gradients need the same robots again."""

    @functools.lru_cache(maxsize=32)
    def robot(values: tuple[float, ...]) -> tuple[Config, Rod]:
        case = with_value(config, {**dict(zip(keys, values, strict=True)), **result.settings})
        return case, build_rod(case)

    return robot


def rest_tip_slope(robot: Callable[[tuple[float, ...]], tuple[Config, Rod]], p: np.ndarray,
                   steps: np.ndarray, axis: int) -> np.ndarray:
    """``d rest_tip[axis] / dp_j`` [m per unit of each key]: how the straight tip moves with
    the design (a length), by central differences of the robots at ``p +- steps`` (the
    sensitivities' own steps, so :func:`case_robots`' cache has them). A displacement's
    gradient is the tip's minus this."""
    slope = np.empty(len(p))
    for j, h in enumerate(steps):
        step = np.eye(len(p))[j] * h
        slope[j] = (robot(tuple(map(float, p + step)))[1].rest_tip[axis]
                    - robot(tuple(map(float, p - step)))[1].rest_tip[axis]) / (2 * h)
    return slope


@dataclass(frozen=True)
class Evaluation:
    """A result's ``value`` (its SI unit) at a design point, its ``gradient`` (per unit of each
    varied key; None when not asked) and the state's ``converged`` and ``stable`` flags."""

    value: float
    gradient: np.ndarray | None
    converged: bool
    stable: bool
