"""From a validated config to rodsim objects: the robot, and the loads of the sweep."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipelines.config import Chambers, Config, Material, Stiffness
from pipelines.errors import UserError
from rodsim import (
    Equilibrium,
    Loads,
    Module,
    Rod,
    Section,
    SolverSettings,
    chamber_layout,
    frame_from_direction,
    solve_path,
    tube_bundle,
)
from rodsim.solve import STATUS_NAMES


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


def solver_settings(config: Config) -> SolverSettings:
    """The ``[solver]`` section as rodsim settings."""
    s = config.solver
    return SolverSettings(
        s.relative_tolerance, s.max_iterations, s.max_rotation_step, s.min_load_step
    )


Forward = Callable[[float, float], float]


def rod_forward(config: Config) -> Forward:
    """The rod solver's tip x as ``forward(Fe, Fc)`` [m] for a resolved config.

    Built exactly as ``softreach sweep`` builds its cases (:func:`pipelines.model.build_rod`,
    :func:`pipelines.model.sweep_loads`, the config's solver settings).

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> forward = rod_forward(default_config())
    >>> forward(0.0, 0.0)   # the straight rod hangs from the origin
    0.0
    """
    rod = build_rod(config)
    loads = sweep_loads(config, rod)
    return solver_forward(
        rod,
        loads.per_tip_load,
        loads.per_chamber_force,
        base=loads.base,
        settings=solver_settings(config),
    )


def rest_tip_x(config: Config) -> float:
    """Tip x of the straight, unloaded robot of ``config`` [m]: ``x = rest_tip_x + ux``.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> rest_tip_x(default_config())
    0.0
    """
    return float(build_rod(config).reference_positions[-1, 0])


def solver_forward(
    rod: Rod,
    unit_Fe: Loads,
    unit_Fc: Loads,
    *,
    base: Loads | None = None,
    settings: SolverSettings | None = None,
) -> Forward:
    """The rod solver's tip x as ``forward(Fe, Fc)`` [m] for a rod and its unit loads.

    The load case is ``base + Fe * unit_Fe + Fc * unit_Fc`` (e.g. a 1 N tip force along the
    load direction and a 1 N force in chamber 1). Each solve starts from the previous
    converged equilibrium (the refinement's Fc values are close together), so each costs a
    few Newton iterations.

    Raises
    ------
    RuntimeError
        If the rod solver does not converge at the requested case.

    Examples
    --------
    >>> import numpy as np
    >>> from rodsim import Loads, Module, Rod, Section
    >>> rod = Rod((Module(0.1, 20, Section.isotropic(0.015, 0.01, 180.0, 48.0, 0.4)),))
    >>> forward = solver_forward(rod, Loads(tip_force=np.array([0.0, 0.0, -1.0])),
    ...                          Loads(tip_moment=np.array([0.0, -0.015, 0.0])))
    >>> round(forward(0.0, 1.0), 6)     # an arc of curvature 1 1/m: x = (1 - cos(0.1)) / 1
    0.004996
    """
    base = base or Loads()
    state: dict[str, Any] = {}

    def forward(Fe: float, Fc: float) -> float:
        values = np.array([[float(Fe), float(Fc)]])
        result = solve_path(
            rod,
            base,
            [unit_Fe, unit_Fc],
            values,
            settings,
            initial=state.get("equilibrium"),
            initial_values=state.get("values"),
        )
        if not result.converged[0]:
            raise RuntimeError(
                f"rod solver did not converge at Fe = {Fe:g} N, Fc = {Fc:g} N "
                f"({STATUS_NAMES[int(result.status[0])]})"
            )
        state["equilibrium"] = Equilibrium(
            positions=result.positions[0],
            directors=result.final_directors.copy(),
            converged=True,
            status="converged",
            iterations=int(result.iterations[0]),
            load_steps=int(result.load_steps[0]),
            residual=float(result.residual[0]),
        )
        state["values"] = np.array([1.0, float(Fe), float(Fc)])
        return float(result.positions[0, -1, 0])

    return forward
