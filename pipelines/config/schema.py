"""The study configuration's schema: one strict pydantic model per section, and the whole.

Every value of a :class:`Config` comes from the user's TOML laid over the embedded default
(``pipelines/config/default.toml``, the one place that holds the default robot and study;
:mod:`pipelines.config.loading`). SI units throughout. A bad value is a
:class:`pipelines.errors.UserError` naming the dotted key, the value and what is allowed.
"""

from __future__ import annotations

import json
import math
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from pipelines.config.base import (
    FiniteFloat,
    Float,
    Int,
    NonNegativeFloat,
    PoissonRatio,
    PositiveFloat,
    Strict,
    Vector,
    check_unit,
)
from pipelines.config.budget import check_results_size
from pipelines.config.fem import FemConfig
from pipelines.config.sweep import (
    AXIS_NAMES,
    LOAD_ANGLE,
    Sweep,
    actuator_axis,
    axis_key,
    chamber_axis,
)
from pipelines.config.uncertainty import Uncertainty
from pipelines.config.units import ACTUATOR_UNITS
from pipelines.errors import UserError
from pipelines.execution.scheduler import check_scheduler
from rodsim import (
    Actuation,
    Certificate,
    Constitutive,
    Section,
    SolverMethod,
    SolverSettings,
    chambered_section,
    min_chamber_offset,
    tube_section,
)

#: The rod solver's own defaults, the one source of the ``[solver]`` defaults.
ROD_SOLVER = SolverSettings()


class Stiffness(Strict):
    """Effective section values; when given they replace the ones derived from geometry."""

    bending: PositiveFloat  # EI, N m^2
    axial: PositiveFloat  # EA, N
    shear: PositiveFloat  # shear stiffness including the shear factor, N
    torsion: PositiveFloat  # GJ, N m^2
    linear_density: NonNegativeFloat = 0.0  # kg/m


class Material(Strict):
    """``[robot.material]``: the silicone (E in Pa, density in kg/m^3)."""

    youngs_modulus: PositiveFloat  # Pa
    poisson_ratio: PoissonRatio
    density: NonNegativeFloat  # kg/m^3


class Chambers(Strict):
    """``[robot.chambers]``: equally spaced tubes (radii and offset in m); or chambers of any
    shape and place, each by its ``area`` (m^2) and its ``angles`` (degrees about the axis from
    d1 toward d2) at ``offset`` (its area centroid from the axis, m), for a section of given
    effective stiffness."""

    count: Annotated[Int, Field(ge=2, le=12)]
    inner_radius: PositiveFloat  # m
    outer_radius: PositiveFloat  # m
    offset: PositiveFloat  # chamber axis (area centroid) to robot axis, m
    area: PositiveFloat | None = None  # m^2, each chamber; absent: the tube's bore
    angles: list[FiniteFloat] | None = None  # degrees; absent: chamber 1 on -d1, equally spaced

    @model_validator(mode="after")
    def _angles(self) -> Chambers:
        if self.angles is not None:
            turns = sorted(round(a % 360.0, 9) for a in self.angles)
            if len(self.angles) != self.count or len(set(turns)) != len(turns):
                raise UserError("robot.chambers.angles", self.angles,
                                f"{self.count} distinct angles in degrees, one per chamber")
        return self

    @model_validator(mode="after")
    def _geometry(self) -> Chambers:
        if self.inner_radius >= self.outer_radius:
            raise UserError(
                "robot.chambers.inner_radius",
                self.inner_radius,
                f"must be smaller than outer_radius = {self.outer_radius}",
            )
        least = min_chamber_offset(self.count, self.outer_radius)
        if self.offset <= least:
            raise UserError(
                "robot.chambers.offset",
                self.offset,
                f"tubes of outer radius {self.outer_radius} m overlap: {self.count} chambers "
                f"need offset > {least:.6g} m",
            )
        return self


class Shape(Strict):
    """``[robot.shape]`` (or a module's ``shape``): the section as a designer draws it, of
    ``[robot.material]``: a disc of ``outer_radius`` with a central bore (``bore_radius``, 0:
    none) and ``count`` equal chambers, round (``chamber_radius`` at ``chamber_offset`` from the
    axis) or sectors of an annulus (between ``bore_radius + inner_wall`` and ``outer_radius -
    outer_wall``, split by straight septa of ``septum``), at ``angles`` (degrees from d1 toward
    d2; absent: chamber 1 on -d1, equally spaced); ``chambers = "none"``: a plain disc or tube
    (a connector, a passive link). All lengths in m (:func:`rodsim.chambered_section`).

    ``outer_radius_end``: the outer radius at the module's end, linear in between (a taper,
    the chambers' own sizes kept: sector chambers follow the outer wall); the module is then
    ``pieces`` uniform pieces (default: one per two elements), each of the section at its
    middle, so the taper is resolved to second order in the piece length.
    """

    outer_radius: PositiveFloat  # m, at the module's start
    outer_radius_end: PositiveFloat | None = None  # m: a linear taper to this
    pieces: Annotated[Int, Field(ge=1)] | None = None
    bore_radius: NonNegativeFloat = 0.0  # m
    chambers: Literal["round", "sector", "none"]
    count: Annotated[Int, Field(ge=2, le=12)] | None = None
    angles: list[FiniteFloat] | None = None  # degrees
    chamber_radius: PositiveFloat | None = None  # m, round
    chamber_offset: PositiveFloat | None = None  # m, round
    outer_wall: PositiveFloat | None = None  # m, sector
    inner_wall: PositiveFloat | None = None  # m, sector
    septum: NonNegativeFloat | None = None  # m, sector

    def chamber_count(self) -> int:
        """Number of chambers (0 for a plain disc or tube)."""
        return 0 if self.chambers == "none" else int(self.count or 0)

    def radius_at(self, fraction: float) -> float:
        """Outer radius at ``fraction`` (0..1) of the module's length, m."""
        end = self.outer_radius if self.outer_radius_end is None else self.outer_radius_end
        return self.outer_radius + (end - self.outer_radius) * fraction

    def section(self, material: Material, outer_radius: float) -> Section:
        """The rodsim section of this shape at ``outer_radius`` (m) of ``material``
        (:func:`rodsim.chambered_section`, :func:`rodsim.tube_section` without chambers);
        ValueError for no design."""
        common = dict(outer_radius=outer_radius, bore_radius=self.bore_radius,
                      youngs_modulus=material.youngs_modulus,
                      poisson_ratio=material.poisson_ratio, density=material.density)
        if self.chambers == "none":
            return tube_section(**common)
        angles = None if self.angles is None else np.deg2rad(np.asarray(self.angles, dtype=float))
        return chambered_section(
            **common, count=self.count, chamber=self.chambers, angles=angles,
            chamber_radius=self.chamber_radius, chamber_offset=self.chamber_offset,
            outer_wall=self.outer_wall, inner_wall=self.inner_wall, septum=self.septum)


class ModuleSpec(Strict):
    """One module of a multi-module robot; unset sections fall back to the robot's."""

    length: PositiveFloat
    elements: Annotated[Int, Field(ge=2, le=100_000)]
    stiffness: Stiffness | None = None
    material: Material | None = None
    chambers: Chambers | None = None
    shape: Shape | None = None  # absent: [robot.shape], else the chambers' tubes
    mass: PositiveFloat | None = None  # kg: the module's weight (replaces its linear density)
    bending_gain: PositiveFloat | None = None  # absent: [robot] bending_gain
    axial_gain: FiniteFloat | None = None  # absent: [robot] axial_gain


#: A data column's name: letters, digits and underscores, not starting with a digit.
ColumnName = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", max_length=64)]


class Actuator(Strict):
    """``[[robot.actuators]]``: named as the data column that holds its value.

    - ``kind = "chamber"`` (default): one chamber of one module driven on its own (``unit``:
      a pressure, or the chamber force in N);
    - ``kind = "tendon"``: a tendon pulled at the clamp with a tension in N, fixed in the
      cross-sections at ``angle`` (degrees from d1 toward d2) and ``offset`` from the axis (m:
      one value, or the values at the clamp and at the anchor, linear in between), anchored at
      the end of ``module``: in every module it passes it pulls as a chamber force of -T there
      (the internal wrench of a tendon parallel to the axis in that module; its compression
      counts with ``actuation = "moment+axial"``).
    """

    name: ColumnName
    module: Annotated[Int, Field(ge=1)]  # 1-based from the clamp; a tendon's anchor module
    unit: Literal[ACTUATOR_UNITS]  # type: ignore[valid-type]
    kind: Literal["chamber", "tendon"] = "chamber"
    chamber: Annotated[Int, Field(ge=1)] | None = None  # 1-based, a chamber's
    offset: list[PositiveFloat] | None = None  # m, a tendon's: [r] or [r_clamp, r_anchor]
    angle: FiniteFloat | None = None  # degrees, a tendon's

    @model_validator(mode="after")
    def _kind(self) -> Actuator:
        if self.kind == "chamber":
            if self.chamber is None or self.offset is not None or self.angle is not None:
                raise UserError(f"robot.actuators {self.name}", self.kind,
                                "a chamber actuator with chamber and no offset or angle")
        elif (self.chamber is not None or self.angle is None or self.offset is None
              or len(self.offset) not in (1, 2) or self.unit != "N"):
            raise UserError(f"robot.actuators {self.name}", self.kind,
                            "a tendon with angle (degrees), offset ([r] or [r_clamp, "
                            "r_anchor], m), unit = \"N\" (tension) and no chamber")
        return self


class Marker(Strict):
    """``[[robot.markers]]``: a point fixed to the cross-section at arc length ``s`` of the
    unloaded robot (m, from the clamp), ``offset`` (m) in its section frame (d1, d2, d3); its
    data columns are ``<name>_x``, ``<name>_y``, ``<name>_z`` (m, base frame)."""

    name: ColumnName
    s: NonNegativeFloat  # m
    offset: Vector = (0.0, 0.0, 0.0)  # m, section frame


class Robot(Strict):
    """``[robot]``: the rod, its clamp, its laws and its section (SI units)."""

    length: PositiveFloat  # m
    elements: Annotated[Int, Field(ge=2, le=100_000)]
    base_direction: Vector
    base_position: Vector  # m: the clamp in the data's frame
    base_normal: Vector | None = None  # d1 at the clamp; absent: e_x projected
    constitutive: Constitutive
    actuation: Actuation
    # effective actuation gains (rodsim.Section): moment bending_gain Fc a, stretch axial_gain Fc
    bending_gain: PositiveFloat
    axial_gain: FiniteFloat
    gravity: Vector  # m/s^2
    stiffness: Stiffness | None = None
    material: Material
    chambers: Chambers
    shape: Shape | None = None  # when given, the section is this (not the chambers' tubes)
    mass: PositiveFloat | None = None  # kg, a single module's weight (replaces its density)
    modules: list[ModuleSpec] | None = None  # when given, [robot] length/elements are unused
    actuators: list[Actuator] | None = None  # chambers driven one by one (data, predict)
    markers: list[Marker] | None = None  # measured points (data, predict)

    def total_length(self) -> float:
        """The robot's length, m: its modules' or ``length``."""
        return sum(m.length for m in self.modules) if self.modules else self.length

    def layout(self, module: int) -> Chambers | Shape:
        """What gives module ``module``'s (1-based) section and chambers: its own shape or
        tubes, else the robot's shape, else the robot's tubes."""
        spec = self.modules[module - 1] if self.modules else None
        own = None if spec is None else spec.shape or spec.chambers
        return own or self.shape or self.chambers

    def chamber_count(self, module: int) -> int:
        """Chambers of module ``module`` (1-based)."""
        layout = self.layout(module)
        return layout.chamber_count() if isinstance(layout, Shape) else layout.count

    @model_validator(mode="after")
    def _actuators_and_markers(self) -> Robot:
        modules = self.modules or []
        count = max(len(modules), 1)
        names = ["Fe"]
        for k, actuator in enumerate(self.actuators or []):
            key = f"robot.actuators.{k}"
            if actuator.module > count:
                raise UserError(f"{key}.module", actuator.module, f"a module 1..{count}")
            chambers = self.chamber_count(actuator.module)
            if actuator.kind == "chamber" and actuator.chamber > chambers:
                raise UserError(f"{key}.chamber", actuator.chamber,
                                f"a chamber 1..{chambers} of module {actuator.module}"
                                if chambers else f"a module with chambers (module "
                                f"{actuator.module} has none)")
            names.append(actuator.name)
        length = self.total_length()
        for k, marker in enumerate(self.markers or []):
            if marker.s > length:
                raise UserError(f"robot.markers.{k}.s", marker.s,
                                f"an arc length within the robot, 0..{length:g} m")
            names += [f"{marker.name}_{axis}" for axis in "xyz"]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise UserError("robot.actuators, robot.markers", repeated[0],
                            "names whose data columns are distinct (and not Fe)")
        return self

    @model_validator(mode="after")
    def _shapes(self) -> Robot:
        """Every drawn shape is a design with room for its chambers at both its ends; a taper
        has the material's sections (not effective values) and pieces of two elements or
        more."""
        probe = Material(youngs_modulus=1.0, poisson_ratio=0.3, density=1.0)  # geometry only
        for k in range(1, len(self.modules or [self]) + 1):
            spec = self.modules[k - 1] if self.modules else None
            layout = self.layout(k)
            if not isinstance(layout, Shape):
                continue
            key = "robot.shape" if spec is None or spec.shape is None else (
                f"robot.modules.{k - 1}.shape")
            for radius in sorted({layout.outer_radius, layout.radius_at(1.0)}):
                try:
                    layout.section(probe, radius)
                except ValueError as error:
                    raise UserError(key, layout.model_dump(exclude_none=True),
                                    f"a design with room for its chambers at outer radius "
                                    f"{radius:g} m ({error})") from None
            if layout.outer_radius_end is None:
                continue
            stiffness = self.stiffness if spec is None or spec.stiffness is None else (
                spec.stiffness)
            elements = self.elements if spec is None else spec.elements
            if stiffness is not None:
                raise UserError(f"{key}.outer_radius_end", layout.outer_radius_end,
                                "none beside effective [stiffness] values (a taper derives "
                                "each piece's section from the material)")
            if layout.pieces is not None and layout.pieces > elements // 2:
                raise UserError(f"{key}.pieces", layout.pieces,
                                f"at most {elements // 2} (two of the module's {elements} "
                                "elements or more a piece)")
        return self

    @model_validator(mode="after")
    def _directions(self) -> Robot:
        check_unit("robot.base_direction", self.base_direction)
        if self.base_normal is not None:
            d = np.asarray(self.base_direction) / math.hypot(*self.base_direction)
            size = math.hypot(*self.base_normal)
            normal = np.asarray(self.base_normal) / (size if 0 < size < math.inf else 1.0)
            if size == 0 or not math.isfinite(size) or np.linalg.norm(
                normal - (normal @ d) * d
            ) < 1e-9:
                raise UserError(
                    "robot.base_normal",
                    list(self.base_normal),
                    "a vector not parallel to base_direction",
                )
        return self


class Load(Strict):
    """``[load]``: the direction of the tip load Fe and the loads fixed in every case."""

    direction: Vector  # unit direction of the tip load Fe
    tip_moment: Vector  # fixed tip moment in every case, N m
    distributed_force: Vector  # fixed, N/m
    chamber_forces: list[list[NonNegativeFloat]] | None = None  # fixed, per module, N

    @model_validator(mode="after")
    def _direction(self) -> Load:
        check_unit("load.direction", self.direction)
        return self


class Solver(Strict):
    """``[solver]``: omitted keys take the rod solver's own defaults (rodsim.SolverSettings)."""

    relative_tolerance: Annotated[Float, Field(gt=0, lt=1e-3)] = ROD_SOLVER.relative_tolerance
    max_iterations: Annotated[Int, Field(ge=1, le=1000)] = ROD_SOLVER.max_iterations
    max_rotation_step: Annotated[Float, Field(gt=0, le=3.0)] = ROD_SOLVER.max_rotation_step
    min_load_step: Annotated[Float, Field(gt=0, lt=1)] = ROD_SOLVER.min_load_step
    method: SolverMethod = ROD_SOLVER.method  # shooting: 4th order (linear law)
    shooting_steps: Annotated[Int, Field(ge=2, le=100_000)] = ROD_SOLVER.shooting_steps
    certificate: Certificate = ROD_SOLVER.certificate  # conjugate points; tangent: reference



class Execution(Strict):
    """``[execution]``: where the work runs; results do not depend on it."""

    scheduler: str | None = None  # "tcp://host:port" sends work to a Dask cluster
    workers: Annotated[Int, Field(ge=1, le=256)] | None = None  # local processes; absent: cores
    chunk_paths: Annotated[Int, Field(ge=1)]  # load paths (one per Fc value) per sweep task
    # largest size of the sweep's results, bytes; absent: a quarter of the machine's RAM
    memory_budget: PositiveFloat | None = None

    @model_validator(mode="after")
    def _scheduler(self) -> Execution:
        if self.scheduler is not None:
            check_scheduler("execution.scheduler", self.scheduler)
        return self


class Fit(Strict):
    """``[fit]``: the surrogates' total order, or ``auto`` (cross-validated)."""

    order: Annotated[Int, Field(ge=1, le=12)] | Literal["auto"]
    max_order: Annotated[Int, Field(ge=1, le=12)]
    # the two sweep axes the polynomials are fitted over, at every value of the other axes
    inputs: tuple[str, str]



class Simulate(Strict):
    """``[simulate]``: ``softreach simulate``, the robot's motion under loads applied at t = 0."""

    t_end: Annotated[Float, Field(gt=0, allow_inf_nan=False)]  # simulated time, s
    # damping ratio of the robot's first mode (mass-proportional Rayleigh damping); 1: critical
    damping: NonNegativeFloat
    tolerance: Annotated[Float, Field(gt=0, lt=1e-2)]  # local error per step / robot length
    scheme: Literal["midpoint", "generalized_alpha"]  # implicit scheme on SO(3)
    # generalised-alpha: amplification per step of modes far above 1 / step (1: none damped)
    spectral_radius: Annotated[Float, Field(ge=0, le=1)]


class Config(Strict):
    """A whole study, validated and frozen: every value comes from the user's TOML laid over
    the embedded default (``pipelines/config/default.toml``, the one place that holds the
    default robot and study; :func:`pipelines.config.load_config`). SI units throughout.

    Attributes
    ----------
    title : str
        Written into every result file.
    robot : Robot
        ``[robot]``: the rod (length [m], elements, clamp direction, constitutive and actuation
        laws, gains, gravity [m/s^2]), its material [Pa, kg/m^3], its chambers [m] or
        effective ``[robot.stiffness]`` [N m^2, N], or ``[[robot.modules]]`` in series.
    load : Load
        ``[load]``: the direction of the tip load Fe and the loads fixed in every case
        (tip moment [N m], distributed force [N/m], chamber forces [N]).
    sweep : Sweep
        ``[sweep]``: the study's axes (``Fe`` [N], ``Fc`` [N], further chambers, config keys).
    solver : Solver
        ``[solver]``: the rod solver's method and tolerances (:class:`rodsim.SolverSettings`).
    execution : Execution
        ``[execution]``: where the work runs (workers, a Dask scheduler, task size, memory
        budget [bytes]); results never depend on it.
    fit : Fit
        ``[fit]``: the surrogates' order and inputs.
    fem : FemConfig
        ``[fem]``: the 3D check (mesh sizes [m], materials [Pa], reinforcement, points).
    simulate : Simulate
        ``[simulate]``: ``softreach simulate``'s time [s], damping ratio and scheme.

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> config = parse_config({"robot": {"length": 0.15}})
    >>> config.robot.length, config.robot.chambers.offset, config.elements()
    (0.15, 0.0113, 50)
    >>> config.robot.length = 0.2  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pydantic_core._pydantic_core.ValidationError: 1 validation error for Robot
    ...
    """

    title: str
    robot: Robot
    load: Load
    sweep: Sweep
    solver: Solver
    execution: Execution
    fit: Fit
    fem: FemConfig
    simulate: Simulate
    uncertainty: Uncertainty | None = None

    @model_validator(mode="after")
    def _across_sections(self) -> Config:
        modules = self.robot.modules or [self.robot]
        fixed = self.load.chamber_forces
        if fixed is not None:
            if len(fixed) != len(modules):
                raise UserError(
                    "load.chamber_forces", fixed, f"one list per module ({len(modules)})"
                )
            for k, forces in enumerate(fixed):
                chambers = self.robot.chamber_count(k + 1)
                if len(forces) > chambers:
                    raise UserError(
                        f"load.chamber_forces[{k}]",
                        forces,
                        f"at most {chambers} forces (chambers of module {k + 1})",
                    )
        actuated = self.sweep.actuated_modules
        if actuated is not None and (not actuated or max(actuated) > len(modules)):
            raise UserError("sweep.actuated_modules", actuated, f"module numbers 1..{len(modules)}")
        self._check_swept_keys(modules)
        self._check_uncertain_keys()
        axes = list(self.sweep.axes())
        inputs = self.fit_inputs()
        if len(set(inputs)) != 2 or any(n not in axes for n in inputs):
            raise UserError("fit.inputs", list(self.fit.inputs), f"two sweep axes of {axes}")
        check_results_size([a.count() for a in self.sweep.axes().values()], self.elements(),
                           self.execution.memory_budget, centerline=self.sweep.centerline)
        return self

    def fit_inputs(self) -> tuple[str, str]:
        """``[fit] inputs`` as sweep axis names: ``Fc`` is chamber 1's axis under whichever
        name it is swept (``Fc1``, ``pressure1``), or the first swept actuator."""
        axes = self.sweep.axes()
        first = next((n for n in axes if chamber_axis(n) is not None and chamber_axis(n)[0] == 1
                      or actuator_axis(n)), "Fc")
        a, b = (first if n == "Fc" and "Fc" not in axes else n for n in self.fit.inputs)
        return a, b

    def _check_swept_keys(self, modules: list[Any]) -> None:
        """Chamber axes name chambers the actuated modules have; config axes name numeric
        keys, and every value they take gives a valid config."""
        # a robot without chambers (tendons, links) is refused a chamber axis by the sweep
        # itself: here its default Fc must not refuse it for predict and calibrate
        actuated = self.sweep.actuated_modules or [
            k for k in range(1, len(modules) + 1) if self.robot.chamber_count(k)]
        fewest = min((self.robot.chamber_count(k) for k in actuated), default=math.inf)
        data = self.model_dump()
        actuators = [a.name for a in self.robot.actuators or []]
        for name, axis in self.sweep.axes().items():
            if actuator_axis(name):
                if name not in actuators:
                    raise UserError(axis_key(name), axis.model_dump(exclude_none=True),
                                    f"{AXIS_NAMES} (no actuator is named {name}: "
                                    f"{actuators or 'none is given'})")
                continue
            chamber = chamber_axis(name)
            if chamber is not None:
                if chamber[0] > fewest:
                    raise UserError(
                        axis_key(name), axis.model_dump(exclude_none=True),
                        f"a chamber the actuated modules have (1..{fewest})",
                    )
                continue
            if name == "Fe":
                continue
            if name != LOAD_ANGLE:
                current = dotted(data, name)
                if isinstance(current, bool) or not isinstance(current, int | float):
                    raise UserError(
                        axis_key(name), axis.model_dump(exclude_none=True),
                        f"{AXIS_NAMES} ({name} is "
                        f"{'not a key' if current is None else 'not a number'} of this config)",
                    )
            for value in axis.grid():
                try:
                    with_value(self, {name: float(value)})
                except UserError as error:
                    raise UserError(
                        axis_key(name), float(value), f"a value that gives a valid config: {error}"
                    ) from None

    def _check_uncertain_keys(self) -> None:
        """``[uncertainty]``'s keys name numeric config keys of the robot, the load or the
        solver that no sweep axis sets."""
        if self.uncertainty is None:
            return
        data = self.model_dump()
        axes = self.sweep.axes()
        robot_axes = [n for n in axes if n != "Fe" and chamber_axis(n) is None
                      and not actuator_axis(n)]
        if robot_axes:
            raise UserError("uncertainty", self.uncertainty.describe(),
                            f"a study of one robot (not over {robot_axes[0]}): the samples "
                            "stand for its uncertain inputs")
        for name, distribution in self.uncertainty.inputs().items():
            key = f'uncertainty."{name}"'
            current = dotted(data, name)
            if name.split(".")[0] not in ("robot", "load") or isinstance(current, bool) or (
                    not isinstance(current, int | float)):
                raise UserError(key, distribution.model_dump(exclude_none=True),
                                "a numeric config key of [robot] or [load] by its dotted name "
                                f"({name} is {'not a key' if current is None else 'not a number'}"
                                " of this config)")
            if name in axes:
                raise UserError(key, distribution.model_dump(exclude_none=True),
                                "a key no [sweep] axis sets")

    def elements(self) -> int:
        """Elements of the whole rod (all modules)."""
        return sum(m.elements for m in self.robot.modules or [self.robot])

    def to_json(self) -> str:
        """The resolved configuration as JSON (stored in every result file; ``[uncertainty]
        from`` by that name)."""
        return self.model_dump_json(by_alias=True)


def dotted(data: dict[str, Any], name: str) -> Any:
    """The value at a dotted key of a config mapping, or None.

    Examples
    --------
    >>> dotted({"robot": {"length": 0.1}}, "robot.length"), dotted({}, "robot.length")
    (0.1, None)
    """
    node: Any = data
    for part in name.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def set_dotted(data: dict[str, Any], name: str, value: Any) -> None:
    """Set the (existing) dotted key ``name`` of a config mapping to ``value``; a key whose
    value is a whole number takes a whole ``value`` as one."""
    *path, leaf = name.split(".")
    node = data
    for part in path:
        node = node[part]
    node[leaf] = int(value) if isinstance(node[leaf], int) and value == int(value) else value


def with_value(config: Config, values: dict[str, float]) -> Config:
    """``config`` with the swept config keys in ``values`` set, and those axes removed from
    ``[sweep]``: one robot of a study over robot axes.

    A key whose default is a whole number takes whole values only; :data:`LOAD_ANGLE` [deg]
    sets ``[load] direction`` to ``(sin a, 0, -cos a)``.

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> study = parse_config({"sweep": {"robot.length": {"values": [0.06, 0.15]}}})
    >>> list(study.sweep.axes())
    ['Fe', 'Fc', 'robot.length']
    >>> robot = with_value(study, {"robot.length": 0.15})
    >>> robot.robot.length, list(robot.sweep.axes())
    (0.15, ['Fe', 'Fc'])
    """
    data = json.loads(config.to_json())
    for name, value in values.items():
        data["sweep"].pop(name, None)
        if name == LOAD_ANGLE:
            angle = math.radians(value)
            data["load"]["direction"] = [math.sin(angle), 0.0, -math.cos(angle)]
            continue
        set_dotted(data, name, value)
    return validated(data)


def _key(loc: tuple[Any, ...]) -> str:
    """Dotted key of a pydantic error location, without pydantic's union-branch labels.

    Examples
    --------
    >>> _key(("fem", "points", "list[tuple[float, float]]", 0, 1))
    'fem.points.0.1'
    >>> _key(("simulate", "integrator"))  # a key that merely begins like a type name stays
    'simulate.integrator'
    """
    names = ("int", "float", "bool", "str")
    labels = ("function-", "constrained-", "literal[", "list[", "tuple[")

    def label(part: Any) -> bool:
        return isinstance(part, str) and (part in names or part.startswith(labels))

    return ".".join(str(p) for p in loc if not label(p)) or "config"


#: What strict scalars accept, in words (pydantic's error types).
TYPE_WORDS = {
    "float_type": "a number (not a string or a boolean; no quotes)",
    "int_type": "a whole number (not a string, a boolean or a decimal; no quotes)",
    "bool_type": "true or false (a TOML boolean, no quotes)",
}


def validated(data: dict[str, Any]) -> Config:
    """A resolved config mapping (every key present, as :meth:`Config.to_json` gives it)
    validated into a :class:`Config`; raises UserError naming the first bad key."""
    try:
        return Config.model_validate(data)
    except ValidationError as error:
        raise _from_validation_error(error) from None


def _from_validation_error(error: ValidationError) -> UserError:
    first = error.errors()[0]
    inner = first.get("ctx", {}).get("error")
    if isinstance(inner, UserError):
        return inner
    key = _key(first["loc"])
    if first["type"] == "extra_forbidden":
        return UserError(
            key, first["input"], "unknown key (check its spelling; see `softreach config show`)"
        )
    if first["type"] in TYPE_WORDS:
        return UserError(key, first.get("input"), TYPE_WORDS[first["type"]])
    return UserError(key, first.get("input"), first["msg"].replace("Value error, ", ""))
