"""A design problem from its command-line words, checked, solved, and its files' contents.

``design.json`` (schema in docs/CONTRACTS.md): the optimum's keys, the objective and each
limit at the optimum and at the start (the middle of the box), the sensitivities of each there,
the gradient check, every start's end and the number of evaluations; ``design.toml``: the
config with the optimum laid over it, ready for ``softreach run``.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipelines.config import Config, parse_config, with_value
from pipelines.config.schema import dotted
from pipelines.design.optimise import CHECK_STEP, FEASIBLE, gradient_check, search, violation
from pipelines.design.spec import (
    QUANTITIES,
    Limit,
    Result,
    parse_bounds,
    parse_limit,
    parse_result,
)
from pipelines.errors import UserError
from pipelines.files.toml import toml_text
from pipelines.model import solver_settings
from pipelines.version import __version__

__all__ = ["Problem", "design_files", "parse_problem"]

#: Sections whose numeric keys a design may vary or a result's case may set.
SECTIONS = ("robot", "load")
CASE_KEYS = ("load.angle",)


@dataclass(frozen=True)
class Problem:
    """What to optimise: ``objective`` (maximised or not), ``limits`` and ``bounds`` of the
    varied config keys (in the order given, their config units)."""

    config: Config
    objective: Result
    maximize: bool
    limits: tuple[Limit, ...]
    bounds: dict[str, tuple[float, float]]


def _check_key(config: Config, data: dict[str, Any], key: str, value: float, option: str,
               text: str) -> None:
    """UserError unless ``key`` is a numeric config key of :data:`SECTIONS` (or a case key)
    that takes ``value``; ``data`` is ``config`` as a mapping."""
    if key not in CASE_KEYS:
        current = dotted(data, key)
        if key.split(".")[0] not in SECTIONS or isinstance(current, bool) or not isinstance(
                current, int | float):
            raise UserError(option, text, "numeric config keys of [robot] or [load] by their "
                            f"dotted names ({key} is "
                            f"{'not a key' if current is None else 'not a number'} here)")
    try:
        with_value(config, {key: value})
    except UserError as error:
        raise UserError(option, text, f"values the config takes ({error})") from None


def parse_problem(config: Config, *, maximize: str | None, minimize: str | None,
                  subject_to: list[str], vary: list[str]) -> Problem:
    """The problem of ``softreach design``'s options, every key and bound checked (one-line
    UserError naming the option, the value and what is allowed, before anything is solved)."""
    if (maximize is None) == (minimize is None):
        raise UserError("--maximize/--minimize", maximize or minimize or "none",
                        "exactly one of them")
    option = "--maximize" if maximize is not None else "--minimize"
    objective = parse_result(maximize or minimize or "", option)
    limits = tuple(parse_limit(text) for text in subject_to)
    bounds = parse_bounds(vary)
    data = json.loads(config.to_json())
    for key, (low, high) in bounds.items():
        for value in (low, high):
            _check_key(config, data, key, value, "--vary", f"{key}={low}:{high}")
    for result, where in ((objective, option), *((lim.result, "--subject-to") for lim in limits)):
        if result.quantity == "volume":
            from pipelines.design.volume import chamber_box

            chamber_box(config, where, result.text)
        if result.target is not None:
            from pipelines.design.pressure import check_pressure

            check_pressure(config, where, result)
        for key, value in result.settings.items():
            if key in bounds:
                raise UserError(where, result.text, f"a case that does not set a varied key "
                                f"({key} is varied)")
            _check_key(config, data, key, value, where, result.text)
    return Problem(config, objective, maximize is not None, limits, bounds)


def _number(value: float) -> float | None:
    """``value`` for JSON: None where it is no number (a case that failed: an unconverged
    state, a target out of reach)."""
    return float(value) if np.isfinite(value) else None


def _result_json(result: Result, value: float, gradient: np.ndarray | None,
                 keys: list[str]) -> dict[str, Any]:
    return {"result": result.text, "quantity": result.quantity,
            "units": QUANTITIES[result.quantity], "value": value,
            "sensitivities": (None if gradient is None else
                              {k: float(g) for k, g in zip(keys, gradient, strict=True)})}


def design_files(problem: Problem, *, starts: int = 3) -> tuple[dict[str, Any], str]:
    """Solve ``problem``: ``design.json``'s content and ``design.toml``'s text.

    Raises
    ------
    UserError
        No start ends feasible and stable (nothing is written).
    """
    from pipelines.design.evaluate import evaluate

    keys = list(problem.bounds)
    bounds = np.array([problem.bounds[k] for k in keys])
    found = search(problem.config, keys, bounds, problem.objective, maximize=problem.maximize,
                   limits=problem.limits, starts=starts)
    if found.values is None or found.objective is None:
        closest = min(found.starts, key=lambda s: (not s["stable"], s["violation"]))
        raise UserError("--subject-to", "; ".join(lim.text for lim in problem.limits),
                        f"limits some stable point within the bounds meets (the closest start "
                        f"ended {closest['violation']:.3g} past its bound, relative"
                        f"{'' if closest['stable'] else ', not stable'})")
    middle = bounds.mean(axis=1)
    results = [problem.objective, *(lim.result for lim in problem.limits)]
    start = [evaluate(problem.config, keys, middle, r) for r in results]
    check = gradient_check(problem.config, keys, found.values, results)
    optimum = {k: float(v) for k, v in zip(keys, found.values, strict=True)}
    content = {
        "softreach_version": __version__,
        "sense": "maximize" if problem.maximize else "minimize",
        "model": f"the config's solver ({solver_settings(problem.config).method}: what "
                 "softreach run solves with design.toml; the sensitivities are exact for it), "
                 "each case by the study's protocol from the straight rod; SLSQP (scipy) from "
                 f"{len(found.starts)} starts",
        "bounds": {k: list(problem.bounds[k]) for k in keys},
        "optimum": optimum,
        "start": {k: float(v) for k, v in zip(keys, middle, strict=True)},
        "objective": {**_result_json(problem.objective, found.objective.value,
                                     found.objective.gradient, keys),
                      "start_value": _number(start[0].value)},
        "constraints": [
            {**_result_json(lim.result, e.value, e.gradient, keys), "sense": lim.sense,
             "bound": lim.bound, "start_value": _number(s.value),
             "met": bool(violation(lim, e.value) <= FEASIBLE)}
            for lim, e, s in zip(problem.limits, found.limits, start[1:], strict=True)],
        "stable": all(e.stable for e in (found.objective, *found.limits)),
        "gradient_check": {"max_relative_error": check,
                           "method": f"central differences of whole solves, step {CHECK_STEP:g} "
                                     "of each key's value, against the exact sensitivities"},
        "starts": [{**s, "objective": _number(s["objective"]),
                    "violation": _number(s["violation"])} for s in found.starts],
        "evaluations": found.evaluations,
        "wall_time": found.seconds,
    }
    return content, design_toml(problem.config, optimum)


def design_toml(config: Config, optimum: dict[str, float]) -> str:
    """The config with ``optimum`` laid over it as TOML (unset keys, None, left out); it reads
    back as the same config."""
    designed = with_value(config, optimum).to_json()

    def kept(node: Any) -> Any:
        if isinstance(node, dict):
            return {k: kept(v) for k, v in node.items() if v is not None}
        return node

    text = ("# softreach design: the config with the optimum of design.json laid over it\n"
            + toml_text(kept(json.loads(designed))))
    if parse_config(tomllib.loads(text)).to_json() != designed:
        raise RuntimeError("design.toml does not read back as the optimum's config")
    return text
