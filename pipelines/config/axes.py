"""The axes of a study: what each ``[sweep]`` key varies, its values, units and role.

A study's cases are the product of its axes, in the order declared (``Fe`` first). Each axis
plays one of three roles in the loading protocol (:func:`pipelines.sweep.run_sweep`):

- ``load``: the tip load ``Fe`` [N], raised from 0 along a path at each chamber state;
- ``chamber``: a chamber's force ``Fc<k>`` [N] (``Fc`` is ``Fc1``) or pressure
  ``pressure<k>`` [Pa], or an actuator of ``[[robot.actuators]]`` by its name (written in its
  unit, held here in SI: Pa or N); the chambers are pressurised along a snake path through
  their grid before the tip is loaded;
- ``robot``: any other swept config key (``"robot.length"``, ``"load.angle"``...): every value
  is a separate robot, solved by the whole protocol on its own.

Examples
--------
>>> from pipelines.config import parse_config
>>> study = parse_config({"sweep": {"Fc2": {"values": [0.0, 1.0]},
...                                 "robot.length": {"values": [0.06, 0.15]}}})
>>> [(a.name, a.role, a.units, len(a.values)) for a in study_axes(study)]
[('Fe', 'load', 'N', 13), ('Fc', 'chamber', 'N', 21), ('Fc2', 'chamber', 'N', 2), \
('robot.length', 'robot', 'm', 2)]
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Literal

import numpy as np

from pipelines.config.schema import Config, with_value
from pipelines.config.sweep import LOAD_ANGLE, actuator_axis, chamber_axis
from pipelines.config.units import is_pressure, to_si

#: Units of the numeric keys a study may sweep, by their last name part (``docs/CONTRACTS.md``).
KEY_UNITS = {
    "length": "m",
    "elements": "1",
    "youngs_modulus": "Pa",
    "poisson_ratio": "1",
    "density": "kg m-3",
    "count": "1",
    "inner_radius": "m",
    "outer_radius": "m",
    "offset": "m",
    "bending": "N m2",
    "axial": "N",
    "shear": "N",
    "torsion": "N m2",
    "linear_density": "kg m-1",
    "relative_tolerance": "1",
    "max_iterations": "1",
    "max_rotation_step": "rad",
    "min_load_step": "1",
    "shooting_steps": "1",
    "angle": "degree",
}

Role = Literal["load", "chamber", "robot"]


@dataclass(frozen=True)
class StudyAxis:
    """One axis of a study: ``name`` as in ``[sweep]``, its ascending ``values`` in ``units``.

    ``chamber`` is ``(number from 1, "force" | "pressure")`` for a chamber axis, else None;
    ``actuator`` the name of a swept actuator, else None.
    """

    name: str
    values: np.ndarray
    units: str
    long_name: str
    role: Role
    chamber: tuple[int, str] | None = None
    actuator: str | None = None

    @property
    def drive(self) -> tuple[int, str] | str | None:
        """What a chamber-role axis drives (:func:`pipelines.model.load_family`'s entries):
        its chamber, or its actuator's name."""
        return self.chamber or self.actuator


def study_axes(config: Config) -> tuple[StudyAxis, ...]:
    """The axes of ``config``'s ``[sweep]``, in the declared order."""
    axes = []
    actuators = {a.name: a for a in config.robot.actuators or []}
    for name, axis in config.sweep.axes().items():
        chamber = chamber_axis(name)
        if actuator_axis(name):
            unit = actuators[name].unit
            units = "Pa" if is_pressure(unit) else "N"
            long_name = f"actuator {name} ({actuators[name].kind}), given in {unit}"
            axes.append(StudyAxis(name, to_si(axis.grid(), unit), units, long_name, "chamber",
                                  actuator=name))
        elif name == "Fe":
            long_name = "tip load along [load] direction"
            axes.append(StudyAxis(name, axis.grid(), "N", long_name, "load"))
        elif chamber is not None:
            number, kind = chamber
            units = "N" if kind == "force" else "Pa"
            long_name = f"{kind} of chamber {number}"
            axes.append(StudyAxis(name, axis.grid(), units, long_name, "chamber", chamber))
        else:
            long_name = (
                "angle of the tip load from -z towards +x in the x-z plane"
                if name == LOAD_ANGLE
                else f"config key {name}"
            )
            units = KEY_UNITS[name.rsplit(".", 1)[-1]]
            axes.append(StudyAxis(name, axis.grid(), units, long_name, "robot"))
    return tuple(axes)


def axes_of(config: Config, role: Role) -> tuple[StudyAxis, ...]:
    """The axes of one role, in the declared order."""
    return tuple(a for a in study_axes(config) if a.role == role)


def robots(config: Config) -> Iterator[tuple[tuple[int, ...], Config]]:
    """Every robot of the study: its index on the robot axes (C order) and its config, which
    has the swept keys set and no robot axes left. A study without robot axes is one robot,
    ``((), config)``."""
    swept = axes_of(config, "robot")
    for index in itertools.product(*(range(len(a.values)) for a in swept)):
        values = {a.name: float(a.values[i]) for a, i in zip(swept, index, strict=True)}
        yield index, with_value(config, values) if values else config


def chamber_grid(config: Config) -> np.ndarray:
    """Every combination of the chamber axes' values, (combinations, chamber axes), in C
    order of the chamber axes (one row of zero columns when none is swept)."""
    chambers = axes_of(config, "chamber")
    mesh = np.meshgrid(*(a.values for a in chambers), indexing="ij")
    return np.stack([m.ravel() for m in mesh], axis=1) if chambers else np.zeros((1, 0))
