"""``[sweep]``: the axes of a study and what each key may name.

An axis is ``{start, stop, step}`` (stop included) or ``{values = [...]}``. Its key is ``Fe``
(the tip load), ``Fc`` (chamber 1's force, the study's axis), a chamber axis ``Fc<k>`` [N] or
``pressure<k>`` [Pa], the ``name`` of one of ``[[robot.actuators]]`` (in that actuator's
unit; checked against the robot by the whole config), ``load.angle`` [deg], or any numeric
key of ``[robot]``, ``[load]`` or ``[solver]`` by its dotted name (:data:`AXIS_NAMES`).
"""

from __future__ import annotations

import math
import re
from typing import Annotated

import numpy as np
from pydantic import ConfigDict, Field, model_validator

from pipelines.config.base import Bool, FiniteFloat, Int, Strict
from pipelines.errors import UserError


class Axis(Strict):
    """A swept quantity: ``{start, stop, step}`` (stop included) or ``{values = [...]}``."""

    start: FiniteFloat | None = None
    stop: FiniteFloat | None = None
    step: FiniteFloat | None = None
    values: list[FiniteFloat] | None = None

    def count(self) -> int:
        """Number of points of the axis, without building it."""
        if self.values is not None:
            return len(self.values)
        return int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1

    def grid(self) -> np.ndarray:
        """The axis values, ascending, in the axis' unit."""
        if self.values is not None:
            return np.asarray(self.values, dtype=float)
        return self.start + self.step * np.arange(self.count())


def axis_key(name: str) -> str:
    """The dotted key of a ``[sweep]`` axis as a user writes it (quoted when dotted).

    Examples
    --------
    >>> axis_key("Fe"), axis_key("robot.length")
    ('sweep.Fe', 'sweep."robot.length"')
    """
    return f'sweep."{name}"' if "." in name else f"sweep.{name}"


def _check_axis(name: str, axis: Axis) -> None:
    key = axis_key(name)
    if axis.values is not None:
        if any(v is not None for v in (axis.start, axis.stop, axis.step)):
            raise UserError(
                key, axis.model_dump(exclude_none=True), "either values or start/stop/step"
            )
        if not axis.values:
            raise UserError(f"{key}.values", axis.values, "at least one value")
        if len(set(axis.values)) != len(axis.values) or sorted(axis.values) != axis.values:
            raise UserError(f"{key}.values", axis.values, "strictly increasing values")
        return
    for part in ("start", "stop", "step"):
        if getattr(axis, part) is None:
            raise UserError(f"{key}.{part}", None, "start, stop and step are all required")
    if axis.step <= 0:
        raise UserError(f"{key}.step", axis.step, "a step > 0")
    if axis.stop < axis.start:
        raise UserError(f"{key}.stop", axis.stop, f"stop >= start = {axis.start}")
    if (axis.stop - axis.start) / axis.step > 1e6:
        raise UserError(f"{key}.step", axis.step, "at most a million points per axis")


#: ``[sweep]`` keys that name a chamber: ``Fc<k>`` its force [N], ``pressure<k>`` its pressure
#: [Pa] (the force is ``p * A`` with the bore area); ``Fc`` is ``Fc1``, the study's axis.
CHAMBER_AXIS = re.compile(r"(Fc|pressure)([1-9][0-9]*)")
#: Config sections whose numeric keys may be swept by their dotted names.
SWEEPABLE_SECTIONS = ("robot", "load", "solver")
#: A swept quantity that is no config key: the tip load's angle from -z towards +x in the
#: x-z plane, degrees (it replaces ``[load] direction`` by ``(sin a, 0, -cos a)``).
LOAD_ANGLE = "load.angle"
#: What a ``[sweep]`` key may be, in words.
AXIS_NAMES = (
    "Fe, Fc, Fc1..FcN, pressure1..pressureN, an actuator's name, load.angle, or a numeric "
    "config key of [robot], [load] or [solver] by its dotted name in quotes, e.g. "
    "\"robot.length\""
)
#: The default number of check cases of a large grid (``[sweep] check_cases``): the split
#: conformal interval's coverage then lies within about 0.7 % of its level (one sd).
CHECK_CASES_MAX = 1000
#: What an actuator's name looks like (``[[robot.actuators]]`` ``name``).
ACTUATOR_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def chamber_axis(name: str) -> tuple[int, str] | None:
    """``(chamber number, "force" | "pressure")`` of a chamber axis name, else None.

    Examples
    --------
    >>> chamber_axis("Fc"), chamber_axis("Fc3"), chamber_axis("pressure2"), chamber_axis("Fe")
    ((1, 'force'), (3, 'force'), (2, 'pressure'), None)
    """
    if name == "Fc":
        return 1, "force"
    match = CHAMBER_AXIS.fullmatch(name)
    if match is None:
        return None
    return int(match.group(2)), "force" if match.group(1) == "Fc" else "pressure"


def actuator_axis(name: str) -> bool:
    """Whether ``name`` is swept as an actuator (a name that is no other kind of axis).

    Examples
    --------
    >>> [actuator_axis(n) for n in ("p1", "Fc2", "Fe", "robot.length")]
    [True, False, False, False]
    """
    return (name not in ("Fe", "Fc", "actuated_modules", "centerline", "check_cases",
                         "check_seed")
            and chamber_axis(name) is None and ACTUATOR_NAME.fullmatch(name) is not None)


class Sweep(Strict):
    """``[sweep]``: the axes of the study, each ``{start, stop, step}`` or ``{values}``.

    ``Fe`` (tip load, N) and the study's ``Fc`` (force of chamber 1, N) come first; more axes
    follow in the order written (:data:`AXIS_NAMES`); ``Fc1`` or ``pressure1`` replaces ``Fc``,
    and so do actuator axes (which drive one chamber or tendon each, not chamber 1 of every
    module).
    """

    model_config = ConfigDict(extra="allow", frozen=True)
    __pydantic_extra__: dict[str, Axis] = Field(init=False)

    Fe: Axis  # tip load magnitude, N
    Fc: Axis | None = None  # force of chamber 1, N (absent when Fc1 or pressure1 is swept)
    actuated_modules: list[Annotated[Int, Field(ge=1)]] | None = None  # 1-based; default all
    centerline: Bool = True  # false: keep each case's tip, status and stability, no centreline
    # cases drawn uniformly at random in the box of a study over Fe and one chamber or actuator
    # axis, solved by the same protocol (workspace.nc check_*): the fit's conformal intervals
    # are calibrated and checked on them; default as many as the grid's cases, at most
    # CHECK_CASES_MAX
    check_cases: Annotated[Int, Field(ge=0)] | None = None
    check_seed: Int = 0  # seed of their draw

    @model_validator(mode="after")
    def _axes(self) -> Sweep:
        chambers: dict[int, str] = {}
        for name, axis in self.axes().items():
            _check_axis(name, axis)
            chamber = chamber_axis(name)
            if chamber is not None:
                if chamber[0] in chambers:
                    raise UserError(
                        f"sweep.{name}",
                        axis.model_dump(exclude_none=True),
                        f"one axis per chamber (chamber {chamber[0]} is already swept as "
                        f"{chambers[chamber[0]]})",
                    )
                chambers[chamber[0]] = name
            elif (name != "Fe" and not actuator_axis(name)
                  and name.split(".")[0] not in SWEEPABLE_SECTIONS):
                raise UserError(axis_key(name), axis.model_dump(exclude_none=True), AXIS_NAMES)
        if self.check_cases and not self.two_axis():
            raise UserError("sweep.check_cases", self.check_cases,
                            "0 for a study over more than Fe and one chamber or actuator axis "
                            "(the check cases are drawn in the box of those two)")
        if chambers and self.actuator_axes():
            raise UserError(f"sweep.{next(iter(chambers.values()))}", "beside actuator axes",
                            "actuator axes or chamber axes (Fc<k>, pressure<k>), not both")
        return self

    def actuator_axes(self) -> list[str]:
        """The swept actuators' names, in the declared order."""
        return [n for n in (self.__pydantic_extra__ or {}) if actuator_axis(n)]

    def axes(self) -> dict[str, Axis]:
        """Every swept axis by its config name, in the declared order (Fe first; ``Fc``
        left out when actuators are swept: they replace it)."""
        study = {"Fc": self.Fc} if self.Fc is not None and not self.actuator_axes() else {}
        return {"Fe": self.Fe} | study | dict(self.__pydantic_extra__ or {})

    def cases(self) -> int:
        """Number of cases of the grid, without building it."""
        return math.prod(axis.count() for axis in self.axes().values())

    def two_axis(self) -> bool:
        """Whether the study is over Fe and one chamber or actuator axis alone."""
        names = list(self.axes())
        return len(names) == 2 and (chamber_axis(names[1]) is not None
                                    or actuator_axis(names[1]))

    def check_count(self) -> int:
        """How many check cases the study draws (``check_cases``; 0 unless :meth:`two_axis`)."""
        if not self.two_axis():
            return 0
        return min(self.cases(), CHECK_CASES_MAX) if self.check_cases is None else self.check_cases
