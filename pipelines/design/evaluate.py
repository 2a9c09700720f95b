"""One result of a design point: the rod at the result's load case, its value and exact gradient.

The robot is the config with the varied keys set (:func:`pipelines.config.with_value`, so any
numeric key) and the case's own keys; its equilibrium is reached by the study's protocol (the
chamber force at Fe = 0, then the tip load) from the straight rod, by the config's own solver
(the shooting solver by default, fourth order): the model ``softreach run`` solves with
design.toml, whose sensitivities :func:`rodsim.sensitivities` gives exactly (by the implicit
function theorem on the equilibrium that solver found). The reachable volume
(:mod:`pipelines.design.volume`) and the pressure a target needs
(:mod:`pipelines.design.pressure`) are evaluated in modules of their own, on the same model.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pipelines.config import Config
from pipelines.design.evaluation import (
    Evaluation,
    case_robots,
    coordinate,
    protocol_state,
    rest_tip_slope,
)
from pipelines.design.spec import Result
from pipelines.model import load_family, solver_settings
from rodsim import Loads, Rod, sensitivities

__all__ = ["evaluate"]

#: The sensitivities' relative step for the stability margin: its round-off floor is
#: ``eps |A| / (2 h)`` in margin units (|A| ~ 4 n^2), 1e-7 at rodsim's default 1e-6, which is
#: 2e-6 of a small margin gradient; at 1e-5 it is 1e-8, and the truncation (h / p)^2 times the
#: state's nonlinearity (~3e3: rodsim.sensitivity) 3e-7.
MARGIN_STEP = 1e-5


def evaluate(config: Config, keys: Sequence[str], values: np.ndarray, result: Result, *,
             gradient: bool = True) -> Evaluation:
    """``result`` at the design point ``values`` of ``keys`` (their config units).

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> from pipelines.design.spec import parse_result
    >>> config = parse_config({"robot": {"elements": 20}})
    >>> out = evaluate(config, ["robot.length"], np.array([0.108]),
    ...                parse_result("ux@Fc=5", "--maximize"))
    >>> round(out.value * 1e3, 1), bool(out.gradient[0] > 0), out.stable   # mm; longer: more
    (22.0, True, True)
    """
    p = np.asarray(values, dtype=float)
    if result.quantity == "volume":
        from pipelines.design.volume import volume_evaluation

        return volume_evaluation(config, keys, p, result, gradient=gradient)
    if result.target is not None:  # pressureK@...: the pressure a target needs
        from pipelines.design.pressure import pressure_evaluation

        return pressure_evaluation(config, keys, p, result, gradient=gradient)
    robot = case_robots(config, keys, result)

    def build(q: np.ndarray) -> tuple[Rod, Loads]:
        case, rod = robot(tuple(map(float, q)))
        return rod, load_family(case, rod).at(result.loads)

    case, rod = robot(tuple(map(float, p)))
    family = load_family(case, rod)
    settings = solver_settings(case)
    end = protocol_state(rod, family, *result.loads, settings)
    converged, stable = bool(end.converged), bool(end.stable)
    if not converged:
        return Evaluation(float("nan"), None, False, False)
    if result.quantity == "stability_margin":  # the tangent's, as the sensitivities define it
        found = sensitivities(build, p, end, margin=True, relative_step=MARGIN_STEP,
                              settings=settings)
        return Evaluation(found.margin, np.asarray(found.d_margin) if gradient else None,
                          converged, stable)
    axis = "xyz".index(result.quantity[-1])
    value = coordinate(result.quantity, end.tip, rod)
    if not gradient:
        return Evaluation(value, None, converged, stable)
    found = sensitivities(build, p, end, tip_only=True, settings=settings)
    slope = found.d_tip[axis].copy()
    if result.quantity.startswith("u"):  # the straight tip moves with p (a length) too
        slope -= rest_tip_slope(robot, p, found.steps, axis)
    return Evaluation(value, slope, converged, stable)
