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
from rodsim import Rod

__all__ = ["Evaluation", "case_robots"]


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


@dataclass(frozen=True)
class Evaluation:
    """A result's ``value`` (its SI unit) at a design point, its ``gradient`` (per unit of each
    varied key; None when not asked) and the state's ``converged`` and ``stable`` flags."""

    value: float
    gradient: np.ndarray | None
    converged: bool
    stable: bool
