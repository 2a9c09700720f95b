"""The study configuration: TOML in, validated pydantic models out (SI units throughout).

``load_config(path)`` reads a file, ``default_config()`` the embedded default (the study's grid
on the default robot); both raise :class:`pipelines.errors.UserError` with the dotted key, the
value and what is allowed.
"""

from __future__ import annotations

import json
import math
import os
import re
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator
from pydantic import Strict as StrictType

from pipelines.errors import UserError
from rodsim import SolverSettings, min_chamber_offset

#: The rod solver's own defaults, the one source of the ``[solver]`` defaults.
ROD_SOLVER = SolverSettings()

# Strict scalars: a TOML string ("yes", "3") is refused where a number or a boolean is
# expected, a float (2.0) where a whole number is, and a boolean where a number is. An int
# is accepted where a float is (``length = 1`` is one metre): pydantic's strict float takes
# ints (but not bools) and returns a float.
Float = Annotated[float, StrictType()]
Int = Annotated[int, StrictType()]
Bool = Annotated[bool, StrictType()]
PositiveFloat = Annotated[Float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[Float, Field(ge=0, allow_inf_nan=False)]
FiniteFloat = Annotated[Float, Field(allow_inf_nan=False)]
PoissonRatio = Annotated[Float, Field(gt=-1.0, lt=0.5)]
Vector = tuple[FiniteFloat, FiniteFloat, FiniteFloat]

#: How far from 1 the length of a direction may be (a unit vector written with ~10 digits).
UNIT_TOLERANCE = 1e-9
#: Fraction of the machine's RAM that the sweep's results may take when
#: ``[execution] memory_budget`` is not given.
RAM_FRACTION = 0.25
#: float64 values stored per case besides the centreline (tip, status, residual, stability...).
PER_CASE_VALUES = 20


class Strict(BaseModel):
    """Base of every section: unknown keys are errors (a typo must not pass silently)."""

    model_config = ConfigDict(extra="forbid", frozen=True)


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
    """``[robot.chambers]``: equally spaced tubes (radii and offset in m)."""

    count: Annotated[Int, Field(ge=2, le=12)]
    inner_radius: PositiveFloat  # m
    outer_radius: PositiveFloat  # m
    offset: PositiveFloat  # chamber axis to robot axis, m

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


class ModuleSpec(Strict):
    """One module of a multi-module robot; unset sections fall back to the robot's."""

    length: PositiveFloat
    elements: Annotated[Int, Field(ge=2, le=100_000)]
    stiffness: Stiffness | None = None
    material: Material | None = None
    chambers: Chambers | None = None


def check_unit(key: str, vector: tuple[float, float, float]) -> None:
    """UserError under ``key`` unless ``vector`` has length 1 within :data:`UNIT_TOLERANCE`.

    Examples
    --------
    >>> check_unit("load.direction", (0.6, 0.0, -0.8))
    >>> check_unit("load.direction", (0.0, 0.0, -2.0))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: load.direction = [0.0, 0.0, -2.0]: a unit vector (... length 2)
    """
    length = math.hypot(*vector)  # no overflow warning for huge components
    if not abs(length - 1.0) <= UNIT_TOLERANCE:
        raise UserError(
            key,
            list(vector),
            f"a unit vector (length 1 within {UNIT_TOLERANCE:g}; "
            f"this one has length {length:.12g})",
        )


class Robot(Strict):
    """``[robot]``: the rod, its clamp, its laws and its section (SI units)."""

    length: PositiveFloat  # m
    elements: Annotated[Int, Field(ge=2, le=100_000)]
    base_direction: Vector
    base_normal: Vector | None = None  # d1 at the clamp; absent: e_x projected
    constitutive: Literal["linear", "pyelastica"]
    actuation: Literal["moment", "moment+axial"]
    # effective actuation gains (rodsim.Section): moment bending_gain Fc a, stretch axial_gain Fc
    bending_gain: PositiveFloat
    axial_gain: FiniteFloat
    gravity: Vector  # m/s^2
    stiffness: Stiffness | None = None
    material: Material
    chambers: Chambers
    modules: list[ModuleSpec] | None = None  # when given, [robot] length/elements are unused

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
    "Fe, Fc, Fc1..FcN, pressure1..pressureN, load.angle, or a numeric config key of "
    "[robot], [load] or [solver] by its dotted name in quotes, e.g. \"robot.length\""
)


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


class Sweep(Strict):
    """``[sweep]``: the axes of the study, each ``{start, stop, step}`` or ``{values}``.

    ``Fe`` (tip load, N) and the study's ``Fc`` (force of chamber 1, N) come first; more axes
    follow in the order written (:data:`AXIS_NAMES`); ``Fc1`` or ``pressure1`` replaces ``Fc``.
    """

    model_config = ConfigDict(extra="allow", frozen=True)
    __pydantic_extra__: dict[str, Axis] = Field(init=False)

    Fe: Axis  # tip load magnitude, N
    Fc: Axis | None = None  # force of chamber 1, N (absent when Fc1 or pressure1 is swept)
    actuated_modules: list[Annotated[Int, Field(ge=1)]] | None = None  # 1-based; default all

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
            elif name != "Fe" and name.split(".")[0] not in SWEEPABLE_SECTIONS:
                raise UserError(axis_key(name), axis.model_dump(exclude_none=True), AXIS_NAMES)
        return self

    def axes(self) -> dict[str, Axis]:
        """Every swept axis by its config name, in the declared order (Fe first)."""
        first = {"Fe": self.Fe} | ({"Fc": self.Fc} if self.Fc is not None else {})
        return first | dict(self.__pydantic_extra__ or {})

    def cases(self) -> int:
        """Number of cases of the grid, without building it."""
        return math.prod(axis.count() for axis in self.axes().values())


class Solver(Strict):
    """``[solver]``: omitted keys take the rod solver's own defaults (rodsim.SolverSettings)."""

    relative_tolerance: Annotated[Float, Field(gt=0, lt=1e-3)] = ROD_SOLVER.relative_tolerance
    max_iterations: Annotated[Int, Field(ge=1, le=1000)] = ROD_SOLVER.max_iterations
    max_rotation_step: Annotated[Float, Field(gt=0, le=3.0)] = ROD_SOLVER.max_rotation_step
    min_load_step: Annotated[Float, Field(gt=0, lt=1)] = ROD_SOLVER.min_load_step
    method: Literal["shooting", "discrete"] = ROD_SOLVER.method  # shooting: 4th order (linear law)
    shooting_steps: Annotated[Int, Field(ge=2, le=100_000)] = ROD_SOLVER.shooting_steps


#: Address schemes of a Dask scheduler (as pipelines.executor accepts them).
SCHEDULER_SCHEMES = ("tcp://", "tls://", "inproc://")


def check_scheduler(key: str, address: str) -> str:
    """``address`` if it looks like a Dask scheduler address, else UserError under ``key``."""
    scheme = next((s for s in SCHEDULER_SCHEMES if address.startswith(s)), None)
    if scheme is None or len(address) == len(scheme):
        raise UserError(key, address, "a Dask scheduler address like tcp://host:8786")
    return address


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


# --- fem section ---


class FemRings(Strict):
    """Reinforcement rings on every tube (femcheck.geometry.ModuleGeometry ring fields)."""

    per_gap: Annotated[Int, Field(ge=0, le=50)]  # rings per tube in each span between plates
    width: PositiveFloat  # axial, m
    thickness: PositiveFloat  # radial, m
    youngs_modulus: PositiveFloat  # Pa
    poisson_ratio: PoissonRatio


class FemWinding(Strict):
    """``[fem.winding]``: a double-helix thread winding on every tube's outer wall (the
    as-built reinforcement of fibre-reinforced chambers, femcheck.winding.FibreWinding)."""

    enabled: Bool
    angle_deg: Annotated[Float, Field(gt=0.0, le=90.0)]  # helix angle to the tube axis, deg
    pitch: PositiveFloat  # m, axial spacing of one family's turns along a generator
    fibre_diameter: PositiveFloat  # m
    fibre_modulus: PositiveFloat  # Pa
    toe_strain: NonNegativeFloat  # Green strain of the thread's toe (stiffness ramps up), -

    def femcheck_parameters(self) -> dict[str, float] | None:
        """The winding in femcheck's SI terms (angle in rad) for ``module_materials``; None
        when it is off."""
        if not self.enabled:
            return None
        return {"angle": math.radians(self.angle_deg), "pitch": self.pitch,
                "fibre_diameter": self.fibre_diameter, "fibre_modulus": self.fibre_modulus,
                "toe_strain": self.toe_strain}


class FemLinks(Strict):
    """Linking plates (discs pierced by the bores) joining the tubes."""

    positions: list[Annotated[Float, Field(gt=0.0, lt=1.0)]]  # of length
    thickness: PositiveFloat  # m
    youngs_modulus: PositiveFloat | None = None  # Pa; None: silicone, as [robot.material]
    poisson_ratio: PoissonRatio  # used with youngs_modulus


class FemCaps(Strict):
    """Base cap (clamped face) and end cap (tip face); plates reach rim_width past the tubes."""

    base_thickness: PositiveFloat  # m
    end_thickness: PositiveFloat  # m
    rim_width: PositiveFloat  # m


class FemGridPoints(Strict):
    """``[fem] points = { stride = [i, j] }``: every i-th Fe and j-th Fc of the sweep grid (its
    last values always included), solved along a snake path in ``chains`` warm-started pieces
    (one task each; default ``[execution] workers`` or 1)."""

    stride: tuple[Annotated[Int, Field(ge=1)], Annotated[Int, Field(ge=1)]]
    chains: Annotated[Int, Field(ge=1, le=1024)] | None = None


class FemBands(Strict):
    """``[fem.bands]``: rod-vs-FEM spread over uncertain FEM inputs (pipelines.validate_bands)."""

    enabled: Bool
    # dotted config key -> [low, high]; the FEM is solved again for each variant
    inputs: dict[str, tuple[FiniteFloat, FiniteFloat]]
    design: Literal["one-at-a-time", "two-level"]
    mesh_sizes: list[PositiveFloat]  # m, each one more variant (the other inputs nominal)


class FemIdentify(Strict):
    """``[fem.identify]``: a rod identified from small-load FEM responses (pipelines.identify)."""

    enabled: Bool
    # probe loads: this fraction of the sweep's largest Fe (axial and lateral tip force) and Fc
    load_fraction: Annotated[Float, Field(gt=0.0, le=0.1)]


class FemConfig(Strict):
    """``[fem]``: the 3D check of ``softreach validate`` (geometry from ``[robot]``)."""

    enabled: Bool  # run the validate stage inside `softreach run`
    mesh_size: PositiveFloat  # target tet size h, m
    chamber_mesh_size: PositiveFloat | None = None  # finer size on the chamber walls, m
    # finer size along the re-entrant edges (bore rims at the caps, tube walls at the plates
    # and at the rings), where the stress is singular, m
    corner_mesh_size: PositiveFloat | None = None
    # [Fe, Fc] pairs [N], "grid" (the whole sweep grid) or {stride = [i, j]}; None: corners
    # and centre
    points: list[tuple[FiniteFloat, FiniteFloat]] | Literal["grid"] | FemGridPoints | None = None
    half_model: Bool | Literal["auto"]  # auto: when every load lies in the x-z plane
    material_model: Literal["neo-hookean", "yeoh"]
    # smeared tension-only hoop fibres through the tube walls: a simplification of the
    # reinforcement, not a measured property (docs/femcheck.md, "Reinforcement"); 0 leaves
    # them out (rings only; the chambers then balloon before Fc = 10 N)
    hoop_modulus: NonNegativeFloat  # Pa
    yeoh_c20_over_c10: NonNegativeFloat  # Elastosil M4601 ratio (0.02 / 0.11 MPa)
    yeoh_c30_over_c10: NonNegativeFloat
    rings: FemRings
    winding: FemWinding
    links: FemLinks
    caps: FemCaps
    identify: FemIdentify
    bands: FemBands
    # auto: PARDISO where MKL loads, else SuperLU (portable); superlu forces the fallback
    linear_solver: Literal["auto", "pardiso", "superlu"]
    solver_threads: Annotated[Int, Field(ge=1, le=1024)] | None = None  # MKL; 1: reproducible
    cache_dir: str | None = None  # mesh cache; None: <run dir>/.cache/meshes
    write_vtu: Bool  # DIR/fem/*.vtu deformed meshes

    @model_validator(mode="before")
    @classmethod
    def _points_kind(cls, data: Any) -> Any:
        points = data.get("points") if isinstance(data, dict) else None
        if isinstance(points, str) and points != "grid" or isinstance(points, bool | int | float):
            raise UserError("fem.points", points,
                            '[[Fe, Fc], ...] in N, "grid" or { stride = [i, j] }')
        return data

    @model_validator(mode="after")
    def _sizes(self) -> FemConfig:
        for key in ("chamber_mesh_size", "corner_mesh_size"):
            size = getattr(self, key)
            if size is not None and size > self.mesh_size:
                raise UserError(f"fem.{key}", size, f"at most mesh_size = {self.mesh_size} m")
        if self.points is not None and not self.points:
            raise UserError("fem.points", self.points, "at least one [Fe, Fc] pair, or omit it")
        if sorted(set(self.links.positions)) != self.links.positions:
            raise UserError("fem.links.positions", self.links.positions,
                            "strictly increasing fractions of the length")
        return self

    def quick(self) -> FemConfig:
        """A coarse variant for ``softreach run --quick``: mesh size at least 5 mm."""
        return self.model_copy(update={"mesh_size": max(self.mesh_size, 0.005),
                                       "chamber_mesh_size": None, "corner_mesh_size": None})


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
    """A whole study. Every value comes from the user's TOML laid over the embedded default
    (``pipelines/default.toml``, the one place that holds the default robot and study)."""

    title: str
    robot: Robot
    load: Load
    sweep: Sweep
    solver: Solver
    execution: Execution
    fit: Fit
    fem: FemConfig
    simulate: Simulate

    @model_validator(mode="after")
    def _across_sections(self) -> Config:
        modules = self.robot.modules or [self.robot]
        fixed = self.load.chamber_forces
        if fixed is not None:
            if len(fixed) != len(modules):
                raise UserError(
                    "load.chamber_forces", fixed, f"one list per module ({len(modules)})"
                )
            for k, (forces, module) in enumerate(zip(fixed, modules, strict=True)):
                chambers = (module.chambers or self.robot.chambers).count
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
        axes = list(self.sweep.axes())
        inputs = self.fit_inputs()
        if len(set(inputs)) != 2 or any(n not in axes for n in inputs):
            raise UserError("fit.inputs", list(self.fit.inputs), f"two sweep axes of {axes}")
        check_results_size(self)
        return self

    def fit_inputs(self) -> tuple[str, str]:
        """``[fit] inputs`` as sweep axis names: ``Fc`` is chamber 1's axis under whichever
        name it is swept (``Fc1``, ``pressure1``)."""
        axes = self.sweep.axes()
        first = next((n for n in axes if chamber_axis(n) is not None and chamber_axis(n)[0] == 1),
                     "Fc")
        a, b = (first if n == "Fc" and "Fc" not in axes else n for n in self.fit.inputs)
        return a, b

    def _check_swept_keys(self, modules: list[Any]) -> None:
        """Chamber axes name chambers the actuated modules have; config axes name numeric
        keys, and every value they take gives a valid config."""
        actuated = self.sweep.actuated_modules or range(1, len(modules) + 1)
        fewest = min((modules[k - 1].chambers or self.robot.chambers).count for k in actuated)
        data = self.model_dump()
        for name, axis in self.sweep.axes().items():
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
                current = _dotted(data, name)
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

    def elements(self) -> int:
        """Elements of the whole rod (all modules)."""
        return sum(m.elements for m in self.robot.modules or [self.robot])

    def to_json(self) -> str:
        """The resolved configuration as JSON (stored in every result file)."""
        return self.model_dump_json()


def _dotted(data: dict[str, Any], name: str) -> Any:
    """The value at a dotted key of a config mapping, or None."""
    node: Any = data
    for part in name.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def with_value(config: Config, values: dict[str, float]) -> Config:
    """``config`` with the swept config keys in ``values`` set, and those axes removed from
    ``[sweep]``: one robot of a study over robot axes.

    A key whose default is a whole number takes whole values only; :data:`LOAD_ANGLE` [deg]
    sets ``[load] direction`` to ``(sin a, 0, -cos a)``.

    Examples
    --------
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
        *path, leaf = name.split(".")
        node = data
        for part in path:
            node = node[part]
        node[leaf] = int(value) if isinstance(node[leaf], int) and value == int(value) else value
    return parse_config(data)


def results_bytes(cases: int, elements: int) -> int:
    """Estimated size in bytes of the sweep's results: per case the centreline (elements + 1
    nodes x 3 float64) and :data:`PER_CASE_VALUES` other float64 values.

    Examples
    --------
    >>> results_bytes(273, 50)
    377832
    """
    return cases * ((elements + 1) * 3 * 8 + PER_CASE_VALUES * 8)


def default_memory_budget() -> float:
    """:data:`RAM_FRACTION` of the machine's physical memory in bytes (16 GB if unknown)."""
    try:
        ram = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        ram = 0
    return RAM_FRACTION * (ram if ram > 0 else 64e9)


def check_results_size(config: Config) -> None:
    """UserError naming the sweep grid when its results would exceed the memory budget
    (``[execution] memory_budget``, default :func:`default_memory_budget`); computed from
    the axes' counts, without building the grid."""
    cases = config.sweep.cases()
    estimate = results_bytes(cases, config.elements())
    explicit = config.execution.memory_budget
    budget = explicit if explicit is not None else default_memory_budget()
    if estimate > budget:
        source = "[execution] memory_budget" if explicit is not None else (
            f"{RAM_FRACTION:g} of this machine's RAM; set [execution] memory_budget"
        )
        counts = " x ".join(str(axis.count()) for axis in config.sweep.axes().values())
        raise UserError(
            "sweep",
            f"{counts} = {cases:.4g} cases",
            f"results within the memory budget: about {estimate / 1e9:.3g} GB estimated "
            f"> {budget / 1e9:.3g} GB ({source})",
        )


def fit_terms(order: int) -> int:
    """Number of terms of a full polynomial of total ``order`` in (Fe, Fc)."""
    return (order + 1) * (order + 2) // 2


def check_fit_order(
    config: Config, order: int | str | None = None, key: str = "fit.order"
) -> None:
    """UserError under ``key`` when the sweep grid cannot determine a fit of ``order``
    (default ``[fit] order``): on an ``nFe x nFc`` grid a full polynomial of total order k
    is determined only if k < nFe and k < nFc (then its (k+1)(k+2)/2 terms are at most the
    cases); ``"auto"`` needs order 1 and a case more, for its cross-validation.

    Not part of the config's own validation (a config only swept or validated may have a
    grid too small to fit): ``softreach run``, ``config check`` and ``inverse`` call it before
    any solve.

    Examples
    --------
    >>> small = parse_config({"sweep": {"Fe": {"values": [0.0, 1.0]}, "Fc": {"values": [0.0]}}})
    >>> check_fit_order(small)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: fit.order = 3: an order the grid determines: order 3 needs ...
    """
    order = config.fit.order if order is None else order
    first, second = config.fit_inputs()
    axes = config.sweep.axes()
    n_fe, n_fc = axes[first].count(), axes[second].count()
    grid = f"the sweep grid has {n_fe} {first} x {n_fc} {second} values"
    k = 1 if order == "auto" else int(order)
    if min(n_fe, n_fc) <= k:
        what = "auto (its lowest order, 1)" if order == "auto" else f"order {k}"
        raise UserError(
            key,
            order,
            f"an order the grid determines: {what} needs at least {k + 1} values of each of "
            f"{first} and {second} ({fit_terms(k)} terms); {grid}",
        )
    if order == "auto" and n_fe * n_fc <= fit_terms(1):
        raise UserError(key, order, f"at least {fit_terms(1) + 1} cases for auto; {grid}")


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


#: Tables whose keys are one value each: a user's table replaces the default's whole (so does
#: every ``[sweep]`` axis: a ``{values = [...]}`` axis must not inherit ``start/stop/step``).
ATOMIC_TABLES = ("robot.stiffness", "fem.bands.inputs")  # and every axis of [sweep]
#: Module sub-tables that fall back to the robot's (per key) when a module gives them.
MODULE_SECTIONS = ("material", "chambers", "stiffness")


def _overlay(default: dict[str, Any], user: dict[str, Any], where: str = "") -> dict[str, Any]:
    """``user`` laid over ``default``: tables merge key by key, everything else replaces."""
    out = dict(default)
    for key, value in user.items():
        path = f"{where}.{key}" if where else key
        below = out.get(key)
        atomic = path in ATOMIC_TABLES or path.startswith("sweep.")
        if isinstance(value, dict) and isinstance(below, dict) and not atomic:
            out[key] = _overlay(below, value, path)
        else:
            out[key] = value
    return out


def resolve(data: dict[str, Any]) -> dict[str, Any]:
    """The user's config mapping laid over the embedded default (see :data:`ATOMIC_TABLES`).

    A module of ``[[robot.modules]]`` that gives ``material``, ``chambers`` or ``stiffness``
    inherits the robot's values of the keys it leaves out.

    Examples
    --------
    >>> resolved = resolve({"robot": {"material": {"youngs_modulus": 1e6}}})
    >>> resolved["robot"]["material"]["youngs_modulus"], resolved["robot"]["material"]["density"]
    (1000000.0, 1100.0)
    """
    default = tomllib.loads(default_toml())
    sweep = data.get("sweep")
    if isinstance(sweep, dict):
        first = [k for k in ("Fc1", "pressure1") if sweep.get(k) is not None]
        if first and sweep.get("Fc") is not None:
            raise UserError(
                f"sweep.{first[0]}", sweep[first[0]], "no Fc beside it (Fc is Fc1, chamber 1)"
            )
        if first:
            del default["sweep"]["Fc"]  # chamber 1 is swept under its other name
    merged = _overlay(default, data)
    robot = merged.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("modules"), list):
        modules = []
        for spec in robot["modules"]:
            if isinstance(spec, dict):
                spec = dict(spec)
                for section in MODULE_SECTIONS:
                    inherited = robot.get(section)
                    if isinstance(spec.get(section), dict) and isinstance(inherited, dict):
                        spec[section] = _overlay(inherited, spec[section])
            modules.append(spec)
        robot = {**robot, "modules": modules}
        merged["robot"] = robot
    return merged


def parse_config(data: dict[str, Any]) -> Config:
    """Validate a configuration mapping laid over the embedded default; raises UserError
    naming the first bad key."""
    try:
        return Config.model_validate(resolve(data))
    except ValidationError as error:
        raise _from_validation_error(error) from None


def load_config(path: str | Path | None, *, preset: str | None = None) -> Config:
    """Read and validate a TOML config; ``None`` gives the embedded default.

    ``preset`` names a shipped preset (:mod:`pipelines.presets`): it is laid over the default
    and the file over it; an unknown name is a UserError under ``--preset``.
    """
    if path is None:
        return default_config() if preset is None else parse_config(_with_preset(preset, {}))
    path = Path(path)
    if not path.is_file():
        raise UserError("CONFIG", str(path), "an existing TOML file")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise UserError("CONFIG", str(path), "a UTF-8 TOML file") from None
    except OSError as error:
        raise UserError("CONFIG", str(path), f"a readable TOML file ({error.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise UserError("CONFIG", str(path), f"valid TOML ({error})") from None
    return parse_config(data if preset is None else _with_preset(preset, data))


def _with_preset(preset: str, data: dict[str, Any]) -> dict[str, Any]:
    """``data`` laid over the shipped preset ``preset`` (the hook of :func:`load_config`)."""
    from pipelines.presets import over_preset

    return over_preset(preset, data)


def default_toml() -> str:
    """The embedded default configuration, as shipped (TOML text with comments)."""
    return resources.files("pipelines").joinpath("default.toml").read_text()


def default_config() -> Config:
    """The embedded default study (the seed study's grid on the default module)."""
    return parse_config({})


def config_from_json(text: str) -> Config:
    """Inverse of :meth:`Config.to_json` (reads the ``config`` attribute of result files)."""
    return parse_config(json.loads(text))
