"""The design search: a gradient optimiser over bounded config keys, from a few starts.

SLSQP (scipy) in the keys scaled to [0, 1] by their bounds, the objective scaled by its size
at the first start where it is a number and each limit by its bound, with the exact gradients
of :func:`pipelines.design.evaluate.evaluate`. It starts at the middle of the box and at
``starts - 1`` scrambled Sobol points; a start's end point counts when every limit holds to
:data:`FEASIBLE` (relative) and the state at every result's case is certified stable; the best
of those is the optimum. There its gradients are checked against central differences of whole
solves (:func:`gradient_check`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

from pipelines.config import Config
from pipelines.design.evaluate import evaluate
from pipelines.design.evaluation import Evaluation
from pipelines.design.spec import Limit, Result

__all__ = ["FEASIBLE", "Design", "gradient_check", "search", "violation"]

#: How far past its bound a limit may end, relative to the bound (or absolute where it is 0).
FEASIBLE = 1e-6
#: Relative step of the gradient check's central differences of whole solves: their
#: truncation (h / p)^2 times a result's nonlinearity is ~1e-8 here, and their round-off (the
#: solves' tolerance over h) is below it.
CHECK_STEP = 1e-4


@dataclass
class _Counted:
    """The results of one design problem, evaluated once per point (SLSQP asks for a value
    and then its gradient at the same point) and counted."""

    config: Config
    keys: Sequence[str]
    bounds: np.ndarray  # (k, 2)
    evaluations: int = 0
    cache: dict[tuple[float, ...], dict[str, Evaluation]] = field(default_factory=dict)

    def values(self, u: np.ndarray) -> np.ndarray:
        return self.bounds[:, 0] + np.clip(u, 0.0, 1.0) * (self.bounds[:, 1] - self.bounds[:, 0])

    def at(self, u: np.ndarray, result: Result) -> Evaluation:
        key = tuple(float(v) for v in u)
        found = self.cache.setdefault(key, {})
        if result.text not in found:
            self.evaluations += 1
            found[result.text] = evaluate(self.config, self.keys, self.values(u), result)
        return found[result.text]


@dataclass(frozen=True)
class Design:
    """The search's outcome: the best feasible, stable ``values`` of the keys (None when no
    start found one), its ``objective`` and ``limits`` evaluations, every start's end
    (``starts``) and the number of case ``evaluations`` (each a solve with its gradient)."""

    values: np.ndarray | None
    objective: Evaluation | None
    limits: list[Evaluation]
    starts: list[dict[str, Any]]
    evaluations: int
    seconds: float


def violation(limit: Limit, value: float) -> float:
    """How far ``value`` is past the limit's bound, relative to the bound (0 when it holds)."""
    over = value - limit.bound if limit.sense == "<=" else limit.bound - value
    return max(over, 0.0) / (abs(limit.bound) or 1.0)


def _gradient(evaluation: Evaluation, result: Result) -> np.ndarray:
    """The gradient of an evaluation, else ValueError: the case failed there (unconverged,
    a target out of reach), which ends that start."""
    if evaluation.gradient is None:
        raise ValueError(f"{result.text} has no value here (its case did not converge or its "
                         "target is out of reach)")
    return evaluation.gradient


def search(config: Config, keys: Sequence[str], bounds: np.ndarray, objective: Result,
           *, maximize: bool, limits: Sequence[Limit], starts: int = 3) -> Design:
    """Optimise ``objective`` over the ``keys`` within ``bounds`` (k, 2) under ``limits``."""
    clock = time.perf_counter()
    problem = _Counted(config, keys, np.asarray(bounds, dtype=float))
    k = len(keys)
    points = [np.full(k, 0.5), *qmc.Sobol(k, scramble=True, seed=0).random(max(starts - 1, 0))]
    sign = -1.0 if maximize else 1.0
    # the objective's size at the first start where it is a number (SLSQP stops at once on
    # an objective of 1e5, a pressure in Pa, unscaled); the starts are evaluated anyway
    sizes = (abs(problem.at(u0, objective).value) for u0 in points)
    scale = next((v for v in sizes if np.isfinite(v) and v), 1.0)
    scales = [abs(limit.bound) or 1.0 for limit in limits]
    span = np.ptp(problem.bounds, axis=1)  # the keys' ranges: d key / d u

    def fun(u: np.ndarray) -> tuple[float, np.ndarray]:
        e = problem.at(u, objective)
        return sign * e.value / scale, sign * _gradient(e, objective) * span / scale

    def constraint(i: int) -> dict[str, Any]:
        limit, size = limits[i], scales[i]
        flip = 1.0 if limit.sense == "<=" else -1.0  # as bound - value >= 0, or value - bound

        def g(u: np.ndarray) -> float:
            return flip * (limit.bound - problem.at(u, limit.result).value) / size

        def dg(u: np.ndarray) -> np.ndarray:
            return -flip * _gradient(problem.at(u, limit.result), limit.result) * span / size

        return {"type": "ineq", "fun": g, "jac": dg}

    ends = []
    for u0 in points:
        try:
            run = minimize(fun, u0, jac=True, method="SLSQP", bounds=[(0.0, 1.0)] * k,
                           constraints=[constraint(i) for i in range(len(limits))],
                           options={"ftol": 1e-12, "maxiter": 200})
            message, u = str(run.message), np.clip(run.x, 0.0, 1.0)
        except (TypeError, ValueError) as failure:  # an unconverged case: no gradient there
            message, u = f"stopped: {failure}", u0
        ends.append(_end(problem, u, objective, limits, message))
    feasible = [e for e in ends if e["feasible"]]
    best = (max if maximize else min)(feasible, key=lambda e: e["objective"]) if feasible else None
    u = best["u"] if best else None
    return Design(
        problem.values(u) if u is not None else None,
        problem.at(u, objective) if u is not None else None,
        [problem.at(u, limit.result) for limit in limits] if u is not None else [],
        [{**{n: v for n, v in e.items() if n != "u"},
          "values": problem.values(e["u"]).tolist()} for e in ends],
        problem.evaluations, time.perf_counter() - clock,
    )


def _end(problem: _Counted, u: np.ndarray, objective: Result, limits: Sequence[Limit],
         message: str) -> dict[str, Any]:
    """A start's end point: its objective, the largest limit violation, whether every case
    is converged and stable, and whether it counts (feasible)."""
    got = problem.at(u, objective)
    held = [problem.at(u, limit.result) for limit in limits]
    worst = max((violation(limit, e.value) for limit, e in zip(limits, held, strict=True)),
                default=0.0)
    stable = all(e.converged and e.stable for e in (got, *held))
    return {"u": u, "objective": got.value, "violation": worst, "stable": stable,
            "feasible": bool(stable and worst <= FEASIBLE), "message": message}


def gradient_check(config: Config, keys: Sequence[str], values: np.ndarray,
                   results: Sequence[Result]) -> float:
    """The largest relative difference, over ``results``, between the exact gradient at
    ``values`` and central differences of whole solves (step :data:`CHECK_STEP` of each key's
    size), relative to the gradient's largest component."""
    worst = 0.0
    for result in results:
        exact = evaluate(config, keys, values, result).gradient
        assert exact is not None
        approx = np.empty_like(exact)
        for j, v in enumerate(values):
            h = CHECK_STEP * (abs(v) or 1.0)
            step = np.zeros_like(values)
            step[j] = h
            up = evaluate(config, keys, values + step, result, gradient=False).value
            down = evaluate(config, keys, values - step, result, gradient=False).value
            approx[j] = (up - down) / (2 * h)
        worst = max(worst, float(np.abs(approx - exact).max() / (np.abs(exact).max() or 1.0)))
    return worst
