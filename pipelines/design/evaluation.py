"""What one result of a design point is: its value, its gradient and the state's flags."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Evaluation"]


@dataclass(frozen=True)
class Evaluation:
    """A result's ``value`` (its SI unit) at a design point, its ``gradient`` (per unit of each
    varied key; None when not asked) and the state's ``converged`` and ``stable`` flags."""

    value: float
    gradient: np.ndarray | None
    converged: bool
    stable: bool
