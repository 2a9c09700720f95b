"""From a validated config to rodsim objects: the robot, its loads, its solver; p <-> Fc."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np

from pipelines.config import Chambers, Config, Material, Stiffness
from pipelines.errors import UserError
from rodsim import (
    LoadFamily,
    Loads,
    Module,
    Rod,
    Section,
    Solution,
    SolverSettings,
    chamber_layout,
    frame_from_direction,
    solve_path,
    tube_bundle,
)


def chamber_pressure(force: float | np.ndarray, area: float) -> float | np.ndarray:
    """Chamber pressure from the chamber force: ``p = F / A`` [Pa].

    The one place where the study's chamber force ``Fc`` [N] and the air pressure meet;
    ``area`` is the bore area of one chamber, :attr:`rodsim.Section.chamber_area` [m^2].

    Examples
    --------
    >>> round(chamber_pressure(2.0, np.pi * 0.004**2))
    39789
    """
    if not area > 0.0:
        raise UserError("chamber_area", area, "a positive area in m^2")
    return force / area


def section_of(stiffness: Stiffness | None, material: Material, chambers: Chambers) -> Section:
    """The rod section: given effective values, else derived from the tube geometry.

    The chamber layout and bore area always come from ``chambers`` (they turn pressure into
    chamber force and moment).
    """
    derived = tube_bundle(
        count=chambers.count,
        inner_radius=chambers.inner_radius,
        outer_radius=chambers.outer_radius,
        offset=chambers.offset,
        youngs_modulus=material.youngs_modulus,
        poisson_ratio=material.poisson_ratio,
        density=material.density,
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
    modules = tuple(
        dataclasses.replace(m, section=dataclasses.replace(
            m.section, bending_gain=robot.bending_gain, axial_gain=robot.axial_gain))
        for m in modules)
    normal = None if robot.base_normal is None else np.asarray(robot.base_normal)
    return Rod(
        modules=modules,
        base_position=np.zeros(3),
        base_directors=frame_from_direction(np.asarray(robot.base_direction), normal),
        constitutive=robot.constitutive,
        actuation=robot.actuation,
    )


#: A swept chamber quantity: (chamber number from 1, "force" in N or "pressure" in Pa).
ChamberAxis = tuple[int, str]


def load_family(
    config: Config, rod: Rod, *, chambers: Sequence[ChamberAxis] = ((1, "force"),)
) -> LoadFamily:
    """The sweep's loads ``base + Fe * (1 N tip load) + sum_k v_k * (unit of chamber k)``.

    ``base`` holds the fixed loads of ``[load]`` and gravity; the tip load acts along
    ``[load] direction``. Each entry of ``chambers`` adds one component acting on that chamber
    of every module of ``[sweep] actuated_modules``: 1 N of chamber force (``"force"``), or
    1 Pa of pressure (``"pressure"``: the force ``p * A`` with each module's own bore area).
    The default, chamber 1's force, is the study's ``(Fe, Fc)`` family.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> config = default_config()
    >>> rod = build_rod(config)
    >>> family = load_family(config, rod, chambers=((1, "force"), (2, "pressure")))
    >>> [round(float(f[1]), 9) for f in family.at((0.0, 0.0, 1e5)).chamber_forces]
    [5.026548246]
    """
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
    components = [Loads(tip_force=np.asarray(load.direction) / np.linalg.norm(load.direction))]
    for chamber, kind in chambers:
        per_module = []
        for k, module in enumerate(rod.modules):
            section = module.section
            if k + 1 in actuated and chamber > section.chamber_count:
                raise UserError(
                    "sweep", f"chamber {chamber}", f"chambers 1..{section.chamber_count} of "
                    f"module {k + 1}"
                )
            unit = np.zeros(chamber)
            if k + 1 in actuated:
                unit[chamber - 1] = section.chamber_area if kind == "pressure" else 1.0
            per_module.append(unit)
        components.append(Loads(chamber_forces=tuple(per_module)))
    base = Loads(
        tip_moment=np.asarray(load.tip_moment),
        gravity=np.asarray(config.robot.gravity),
        distributed_force=np.asarray(load.distributed_force),
        chamber_forces=() if fixed is None else tuple(np.asarray(f, dtype=float) for f in fixed),
    )
    return LoadFamily(tuple(components), base=base)


def solver_settings(config: Config) -> SolverSettings:
    """The ``[solver]`` section as rodsim settings."""
    return SolverSettings(**config.solver.model_dump())


Forward = Callable[[float, float], float]


def rod_forward(config: Config) -> Forward:
    """The rod solver's tip x as ``forward(Fe, Fc)`` [m] for a resolved config.

    Built exactly as ``softreach sweep`` builds its cases (:func:`build_rod`,
    :func:`load_family`, the config's solver settings).

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> forward = rod_forward(default_config())
    >>> forward(0.0, 0.0)   # the straight rod hangs from the origin
    0.0
    """
    rod = build_rod(config)
    return solver_forward(rod, load_family(config, rod), settings=solver_settings(config))


def rod_tip(config: Config, tip_load: float, chamber_force: float) -> np.ndarray:
    """The rod's tip (x, y, z) [m] at tip load ``tip_load`` and chamber-1 force
    ``chamber_force`` [N], reached from the unloaded rod as :func:`rod_forward` does.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> np.round(rod_tip(default_config(), 3.0, 5.0) * 1e3, 2).tolist()   # mm
    [10.74, 0.0, -109.03]
    """
    rod = build_rod(config)
    case = solve_path(
        rod,
        load_family(config, rod),
        np.array([[0.0, chamber_force], [tip_load, chamber_force]]),
        settings=solver_settings(config),
    )[-1]
    if not case.converged:
        raise RuntimeError(f"rod solver did not converge at Fe = {tip_load:g} N, "
                           f"Fc = {chamber_force:g} N ({case.message})")
    return np.asarray(case.tip, dtype=float)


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
    rod: Rod, family: LoadFamily, *, settings: SolverSettings | None = None
) -> Forward:
    """The rod solver's tip x as ``forward(Fe, Fc)`` [m] for a rod and a two-parameter family.

    The load case is ``family.at((Fe, Fc))`` (e.g. a 1 N tip force along the load direction
    and a 1 N force in chamber 1). Each solve starts from the previous converged equilibrium
    (the inverse's Fc values are close together), so each costs a few Newton iterations.

    Raises
    ------
    RuntimeError
        If the rod solver does not converge at the requested case.

    Examples
    --------
    >>> from rodsim import LoadFamily, Loads, Module, Rod, Section
    >>> section = Section.isotropic(bending=0.015, torsion=0.01, axial=180.0, shear=48.0,
    ...                             linear_density=0.4)
    >>> rod = Rod((Module(0.1, 20, section),))
    >>> family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]),
    ...                      Loads(tip_moment=[0.0, -0.015, 0.0])))
    >>> forward = solver_forward(rod, family)
    >>> round(forward(0.0, 1.0), 6)     # an arc of curvature 1 1/m: x = (1 - cos(0.1)) / 1
    0.004996
    """
    state: dict[str, Solution] = {}

    def forward(Fe: float, Fc: float) -> float:
        case = solve_path(
            rod,
            family,
            np.array([[float(Fe), float(Fc)]]),
            settings=settings,
            start=state.get("last"),
        )[0]
        if not case.converged:
            raise RuntimeError(
                f"rod solver did not converge at Fe = {Fe:g} N, Fc = {Fc:g} N ({case.message})"
            )
        state["last"] = case
        return float(case.tip[0])

    return forward
