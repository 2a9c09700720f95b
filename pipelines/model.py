"""From a validated config to rodsim objects: the robot, and the loads of the sweep."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipelines.config import Chambers, Config, Material, Stiffness
from pipelines.errors import UserError
from rodsim import Loads, Module, Rod, Section, chamber_layout, frame_from_direction, tube_bundle


def section_of(stiffness: Stiffness | None, material: Material, chambers: Chambers) -> Section:
    """The rod section: given effective values, else derived from the tube geometry.

    The chamber layout and bore area always come from ``chambers`` (they turn pressure into
    chamber force and moment).
    """
    derived = tube_bundle(
        chambers.count,
        chambers.inner_radius,
        chambers.outer_radius,
        chambers.offset,
        material.youngs_modulus,
        material.poisson_ratio,
        material.density,
    )
    if stiffness is None:
        return derived
    return Section.isotropic(
        bending=stiffness.bending,
        torsion=stiffness.torsion,
        axial=stiffness.axial,
        shear=stiffness.shear,
        linear_density=stiffness.linear_density,
        chamber_positions=chamber_layout(chambers.count, chambers.offset),
        chamber_area=derived.chamber_area,
    )


def build_rod(config: Config) -> Rod:
    """The robot of ``config`` as a :class:`rodsim.Rod` (modules in series from the clamp)."""
    robot = config.robot
    if robot.modules:
        modules = tuple(
            Module(
                spec.length,
                spec.elements,
                section_of(
                    spec.stiffness if spec.stiffness is not None else robot.stiffness,
                    spec.material or robot.material,
                    spec.chambers or robot.chambers,
                ),
            )
            for spec in robot.modules
        )
    else:
        modules = (
            Module(
                robot.length,
                robot.elements,
                section_of(robot.stiffness, robot.material, robot.chambers),
            ),
        )
    normal = None if robot.base_normal is None else np.asarray(robot.base_normal)
    return Rod(
        modules=modules,
        base_position=np.zeros(3),
        base_directors=frame_from_direction(np.asarray(robot.base_direction), normal),
        constitutive=robot.constitutive,
        actuation=robot.actuation,
    )


@dataclass(frozen=True, eq=False)
class SweepLoads:
    """Loads of a sweep: ``base + Fe * per_tip_load + Fc * per_chamber_force``."""

    base: Loads
    per_tip_load: Loads
    per_chamber_force: Loads


def sweep_loads(config: Config, rod: Rod) -> SweepLoads:
    """The fixed loads and the loads per newton of Fe and of Fc, from ``[load]`` and ``[sweep]``."""
    load = config.load
    count = len(rod.modules)
    fixed = load.chamber_forces
    if fixed is not None:
        if len(fixed) != count:
            raise UserError("load.chamber_forces", fixed, f"one list per module ({count})")
        for k, (forces, module) in enumerate(zip(fixed, rod.modules, strict=True)):
            if len(forces) > module.section.chamber_count:
                raise UserError(
                    f"load.chamber_forces[{k}]",
                    forces,
                    f"at most {module.section.chamber_count} forces (chambers of module {k + 1})",
                )
    actuated = config.sweep.actuated_modules or list(range(1, count + 1))
    for index in actuated:
        if index > count:
            raise UserError("sweep.actuated_modules", actuated, f"module numbers 1..{count}")
    unit = tuple(np.array([1.0 if k + 1 in actuated else 0.0]) for k in range(count))
    direction = np.asarray(load.direction) / np.linalg.norm(load.direction)
    base = Loads(
        tip_moment=np.asarray(load.tip_moment),
        gravity=np.asarray(config.robot.gravity),
        distributed_force=np.asarray(load.distributed_force),
        chamber_forces=() if fixed is None else tuple(np.asarray(f, dtype=float) for f in fixed),
    )
    return SweepLoads(
        base=base,
        per_tip_load=Loads(tip_force=direction),
        per_chamber_force=Loads(chamber_forces=unit),
    )
