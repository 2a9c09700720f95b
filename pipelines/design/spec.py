"""What ``softreach design`` is asked: a result at a load case, bounds on config keys, limits.

A result is ``QUANTITY@KEY=V,KEY=V``: ``QUANTITY`` one of :data:`QUANTITIES` of the rod's
equilibrium at the load case the keys name: ``Fe`` (the tip load, N) and ``Fc`` (chamber 1's
force, N), both 0 when left out, and any other numeric config key by its dotted name (or
``load.angle`` in degrees) set for that case alone. A bound is ``KEY=LO:HI``; a limit
``RESULT <= V`` or ``RESULT >= V``, in the quantity's SI unit.

``pressureK`` (K = 1, 2, 3) is the pressure of chamber K [Pa] that puts the tip's *target*
coordinate at a value under the tip load: ``pressure1@Fe=1,ux=0.02`` is chamber 1's pressure
that puts ux at 0.02 m at Fe = 1 N, the other chambers unpressurised
(:mod:`pipelines.design.pressure`). Its case names exactly one target, one of
:data:`TARGETS` = T [m], and no ``Fc`` (the chamber's force is what it solves for).

Examples
--------
>>> case = parse_result("ux@Fe=1,Fc=0,load.angle=90", "--maximize")
>>> case.quantity, case.loads, case.settings
('ux', (1.0, 0.0), {'load.angle': 90.0})
>>> parse_result("pressure1@Fe=1,ux=0.02", "--minimize").target
('ux', 0.02)
>>> parse_limit("ux@Fe=1,load.angle=90 <= 0.02").bound
0.02
>>> parse_bounds(["robot.length=0.06:0.2,robot.chambers.offset=0.009:0.014"])
{'robot.length': (0.06, 0.2), 'robot.chambers.offset': (0.009, 0.014)}
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from pipelines.errors import UserError

__all__ = ["QUANTITIES", "TARGETS", "Limit", "Result", "parse_bounds", "parse_limit",
           "parse_result"]

#: The results a design may ask for, with their units: the tip's position and its displacement
#: from the straight tip [m], the stability margin (the tangent's lowest eigenvalue in units
#: of EI/L^2, > 0 stable), for a study of three chamber axes the reachable volume at the
#: tip load [m^3] (:mod:`pipelines.design.volume`), and the pressure of chamber 1, 2 or 3
#: that a target needs [Pa] (:mod:`pipelines.design.pressure`).
QUANTITIES = {"x": "m", "y": "m", "z": "m", "ux": "m", "uy": "m", "uz": "m",
              "stability_margin": "1", "volume": "m^3",
              "pressure1": "Pa", "pressure2": "Pa", "pressure3": "Pa"}
#: The coordinates a pressure's target may set [m]: the tip's position or its displacement.
TARGETS = ("x", "y", "z", "ux", "uy", "uz")
FORM = "QUANTITY@KEY=V,KEY=V (e.g. ux@Fe=3,Fc=10)"
PRESSURE_FORM = "e.g. pressure1@Fe=1,ux=0.02"
NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


@dataclass(frozen=True)
class Result:
    """A result at a load case: ``quantity`` at tip load and chamber force ``loads`` = (Fe, Fc)
    [N], with the config keys ``settings`` set for the case; ``text`` as written. A pressure's
    ``target`` is (coordinate, value [m]), Fc then 0; None for every other quantity."""

    quantity: str
    loads: tuple[float, float]
    settings: dict[str, float] = field(default_factory=dict)
    text: str = ""
    target: tuple[str, float] | None = None


@dataclass(frozen=True)
class Limit:
    """A constraint: ``result`` ``sense`` (``"<="`` or ``">="``) ``bound`` (its SI unit)."""

    result: Result
    sense: str
    bound: float
    text: str = ""


def _number(text: str, option: str, whole: str) -> float:
    if NUMBER.fullmatch(text.strip()) is None or not math.isfinite(float(text)):
        raise UserError(option, whole, "finite numbers (e.g. 0.02 or 1e-3)")
    return float(text)


def parse_result(text: str, option: str) -> Result:
    """A :class:`Result` from ``QUANTITY@KEY=V,...``, else UserError under ``option``."""
    quantity, at, case = text.strip().partition("@")
    if quantity not in QUANTITIES:
        raise UserError(option, text, f"{FORM}, QUANTITY one of {', '.join(QUANTITIES)}")
    values: dict[str, float] = {}
    for part in filter(None, (p.strip() for p in case.split(","))) if at else ():
        key, equals, value = part.partition("=")
        if not equals or not key.strip():
            raise UserError(option, text, FORM)
        values[key.strip()] = _number(value, option, text)
    target = _target(values, text, option) if quantity.startswith("pressure") else None
    loads = (values.pop("Fe", 0.0), values.pop("Fc", 0.0))
    if loads[0] < 0 or loads[1] < 0:
        raise UserError(option, text, "Fe >= 0 and Fc >= 0 (N)")
    return Result(quantity, loads, values, text.strip(), target)


def _target(values: dict[str, float], text: str, option: str) -> tuple[str, float]:
    """A pressure's target (taken out of ``values``), else UserError: exactly one of
    :data:`TARGETS`, no other quantity as a target and no ``Fc``."""
    named = [key for key in values if key in QUANTITIES]
    wrong = [key for key in named if key not in TARGETS]
    if wrong:
        raise UserError(option, text, f"a target one of {', '.join(TARGETS)} = T [m] "
                        f"({wrong[0]} is no target; {PRESSURE_FORM})")
    if len(named) != 1:
        raise UserError(option, text, f"exactly one target of {', '.join(TARGETS)} = T [m] "
                        f"(given {' and '.join(named) or 'none'}; {PRESSURE_FORM})")
    if "Fc" in values:
        raise UserError(option, text, "a pressure's case without Fc (chamber K's force is "
                        f"what it solves for, the others unpressurised; {PRESSURE_FORM})")
    return named[0], values.pop(named[0])


def parse_limit(text: str, option: str = "--subject-to") -> Limit:
    """A :class:`Limit` from ``RESULT <= V`` or ``RESULT >= V``, else UserError."""
    for sense in ("<=", ">="):
        if sense in text:
            left, _, right = text.partition(sense)
            return Limit(parse_result(left, option), sense, _number(right, option, text),
                         text.strip())
    raise UserError(option, text, f"'{FORM} <= V' or '... >= V'")


def parse_bounds(texts: list[str], option: str = "--vary") -> dict[str, tuple[float, float]]:
    """The varied config keys and their bounds from ``KEY=LO:HI[,KEY=LO:HI]`` (one or more
    ``--vary``), in the order written, else UserError."""
    bounds: dict[str, tuple[float, float]] = {}
    for text in texts:
        for part in filter(None, (p.strip() for p in text.split(","))):
            key, equals, span = part.partition("=")
            low, colon, high = span.partition(":")
            if not equals or not colon or not key.strip():
                raise UserError(option, part, "KEY=LO:HI (e.g. robot.length=0.06:0.2)")
            lo, hi = _number(low, option, part), _number(high, option, part)
            if not lo < hi:
                raise UserError(option, part, "bounds LO < HI")
            if key.strip() in bounds or key.strip() in ("Fe", "Fc"):
                raise UserError(option, part, "each config key once, not Fe or Fc (those are "
                                "the load case's, in the result)")
            bounds[key.strip()] = (lo, hi)
    if not bounds:
        raise UserError(option, " ".join(texts), "at least one KEY=LO:HI")
    return bounds
