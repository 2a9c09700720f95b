"""FEM points chosen where they narrow the model-form band most.

``[fem] points = { adaptive = N, tolerance = t }``: the candidates are the sweep grid's
points. The FEM is solved first at the grid's corners and centre (nearest-neighbour order,
each warm-started from the last), then, one point at a time, at the candidate where the
discrepancy process (:mod:`pipelines.validate.discrepancy`, fitted to the points so far) has
the widest 95 % band, ``1.96 sd`` of ``ux`` or ``uz``; it stops when that widest half width is
at most ``t`` times the robot's length, or after ``N`` points. Each choice depends only on the
results before it, so a resumed run (its points read back from their records) makes the same
choices.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from pipelines.validate.discrepancy import MIN_POINTS, OUTPUTS, Z95, fit_discrepancy
from pipelines.validate.points import solve_order

__all__ = ["AdaptiveChoice", "adaptive_summary"]


class AdaptiveChoice:
    """The adaptive order of ``points`` (candidates, (n, 2) [N]) given the rod's tips there
    (``rods``, each with ``displacement`` [m]): call it with the solutions list that the FEM
    fills in (:func:`pipelines.validate.fem.solve_points`); :attr:`history` records each
    step's widest half width [m] after the fit, :attr:`stopped` why it ended."""

    def __init__(self, points: np.ndarray, rods: list[Any], *, first: np.ndarray,
                 max_points: int, tolerance: float) -> None:
        self.points, self.max_points, self.tolerance = points, max_points, tolerance
        self.rod = np.array([[r.displacement[0], r.displacement[2]] for r in rods])
        span = np.ptp(points, axis=0)
        span[span == 0] = 1.0
        self.scaled = (points - points.min(axis=0)) / span
        self.first = [int(np.argmin(np.abs(points - p).sum(axis=1))) for p in first]
        self.history: list[float] = []
        self.order: list[int] = []
        self.stopped = ""

    def widest(self, solutions: list[Any]) -> tuple[float, int | None]:
        """The widest half width [m] of the band over the candidates, and the unsolved
        candidate where it is (None when every candidate is solved)."""
        done = [k for k, s in enumerate(solutions) if s.converged and s.load_fraction == 1.0]
        fem = np.array([[solutions[k].tip_displacement[0], solutions[k].tip_displacement[2]]
                        for k in done])
        half = np.zeros(len(self.points))
        for j, _ in enumerate(OUTPUTS):
            model = fit_discrepancy(self.scaled[done], fem[:, j] - self.rod[done, j])
            half = np.maximum(half, Z95 * model.predict(self.scaled, return_std=True)[1])
        tried = {k for k, s in enumerate(solutions) if s.dofs or s.reason}
        open_ = [k for k in range(len(self.points)) if k not in tried]
        return float(half.max()), (max(open_, key=lambda k: (half[k], -k)) if open_ else None)

    def __call__(self, solutions: list[Any]) -> Iterator[int]:
        start = [self.first[k] for k in solve_order(self.points[self.first])]
        for k in dict.fromkeys(start):  # the corners and the centre, once each
            self.order.append(k)
            yield k
        while True:
            if sum(s.converged for s in solutions) < MIN_POINTS:
                self.stopped = f"fewer than {MIN_POINTS} points converged"
                return
            widest, where = self.widest(solutions)
            self.history.append(widest)
            if widest <= self.tolerance:
                self.stopped = "band within the tolerance"
                return
            if where is None or len([s for s in solutions if s.dofs or s.reason]) >= (
                    self.max_points):
                self.stopped = "adaptive points reached"
                return
            self.order.append(where)
            yield where


def adaptive_summary(choice: AdaptiveChoice, length: float) -> dict[str, Any]:
    """validation.nc's ``adaptive`` attribute: the settings, the points in the order solved,
    the widest half width after each fit [m and % of L] and why it stopped."""
    return {"max_points": choice.max_points, "tolerance": choice.tolerance / length,
            "solved": len(choice.order),
            "order": [choice.points[k].tolist() for k in choice.order],
            "widest_half_width": choice.history,
            "widest_half_width_percent_length": [100 * h / length for h in choice.history],
            "stopped": choice.stopped}

