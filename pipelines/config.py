"""The study configuration: TOML in, validated pydantic models out (SI units throughout).

``load_config(path)`` reads a file, ``default_config()`` the embedded default (the study's grid
on the default robot); both raise :class:`pipelines.errors.UserError` with the dotted key, the
value and what is allowed.
"""

from __future__ import annotations

import json
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from pipelines.errors import UserError
from rodsim import SolverSettings, min_chamber_offset

#: The rod solver's own defaults, the one source of the ``[solver]`` defaults.
ROD_SOLVER = SolverSettings()

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
Vector = tuple[FiniteFloat, FiniteFloat, FiniteFloat]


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
    youngs_modulus: PositiveFloat  # Pa
    poisson_ratio: Annotated[float, Field(gt=-1.0, lt=0.5)]
    density: NonNegativeFloat  # kg/m^3


class Chambers(Strict):
    count: Annotated[int, Field(ge=2, le=12)]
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
    elements: Annotated[int, Field(ge=2, le=100_000)]
    stiffness: Stiffness | None = None
    material: Material | None = None
    chambers: Chambers | None = None


class Robot(Strict):
    length: PositiveFloat  # m
    elements: Annotated[int, Field(ge=2, le=100_000)]
    base_direction: Vector
    base_normal: Vector | None = None  # d1 at the clamp; absent: e_x projected
    constitutive: Literal["linear", "pyelastica"]
    actuation: Literal["moment", "moment+axial"]
    gravity: Vector  # m/s^2
    stiffness: Stiffness | None = None
    material: Material
    chambers: Chambers
    modules: list[ModuleSpec] | None = None  # when given, [robot] length/elements are unused

    @model_validator(mode="after")
    def _directions(self) -> Robot:
        if np.linalg.norm(self.base_direction) == 0:
            raise UserError("robot.base_direction", list(self.base_direction), "a non-zero vector")
        if self.base_normal is not None:
            d = np.asarray(self.base_direction) / np.linalg.norm(self.base_direction)
            normal = np.asarray(self.base_normal)
            if np.linalg.norm(normal - (normal @ d) * d) < 1e-9 * max(np.linalg.norm(normal), 1):
                raise UserError(
                    "robot.base_normal",
                    list(self.base_normal),
                    "a vector not parallel to base_direction",
                )
        return self


class Load(Strict):
    direction: Vector  # unit direction of the tip load Fe
    tip_moment: Vector  # fixed tip moment in every case, N m
    distributed_force: Vector  # fixed, N/m
    chamber_forces: list[list[NonNegativeFloat]] | None = None  # fixed, per module, N

    @model_validator(mode="after")
    def _direction(self) -> Load:
        if np.linalg.norm(self.direction) == 0:
            raise UserError("load.direction", list(self.direction), "a non-zero vector")
        return self


class Axis(Strict):
    """A swept quantity: ``{start, stop, step}`` (stop included) or ``{values = [...]}``."""

    start: FiniteFloat | None = None
    stop: FiniteFloat | None = None
    step: FiniteFloat | None = None
    values: list[FiniteFloat] | None = None

    def grid(self) -> np.ndarray:
        if self.values is not None:
            return np.asarray(self.values, dtype=float)
        count = int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1
        return self.start + self.step * np.arange(count)


def _check_axis(name: str, axis: Axis) -> None:
    key = f"sweep.{name}"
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


class Sweep(Strict):
    Fe: Axis  # tip load magnitude, N
    Fc: Axis  # force of chamber 1, N
    actuated_modules: list[Annotated[int, Field(ge=1)]] | None = None  # 1-based; default all

    @model_validator(mode="after")
    def _axes(self) -> Sweep:
        _check_axis("Fe", self.Fe)
        _check_axis("Fc", self.Fc)
        return self


class Solver(Strict):
    """``[solver]``: omitted keys take the rod solver's own defaults (rodsim.SolverSettings)."""

    relative_tolerance: Annotated[float, Field(gt=0, lt=1e-3)] = ROD_SOLVER.relative_tolerance
    max_iterations: Annotated[int, Field(ge=1, le=1000)] = ROD_SOLVER.max_iterations
    max_rotation_step: Annotated[float, Field(gt=0, le=3.0)] = ROD_SOLVER.max_rotation_step
    min_load_step: Annotated[float, Field(gt=0, lt=1)] = ROD_SOLVER.min_load_step


class Execution(Strict):
    scheduler: str | None = None  # "tcp://host:port" sends work to a Dask cluster
    workers: Annotated[int, Field(ge=1, le=256)] | None = None  # local processes; absent: cores
    chunk_paths: Annotated[int, Field(ge=1)]  # load paths (one per Fc value) per sweep task


class Fit(Strict):
    order: Annotated[int, Field(ge=1, le=12)] | Literal["auto"]
    max_order: Annotated[int, Field(ge=1, le=12)]


# --- fem section ---


class FemRings(Strict):
    """Reinforcement rings on every tube (femcheck.geometry.ModuleGeometry ring fields)."""

    per_gap: Annotated[int, Field(ge=0, le=50)]  # rings per tube in each span between plates
    width: PositiveFloat  # axial, m
    thickness: PositiveFloat  # radial, m
    youngs_modulus: PositiveFloat  # Pa
    poisson_ratio: Annotated[float, Field(gt=-1.0, lt=0.5)]


class FemLinks(Strict):
    """Linking plates (discs pierced by the bores) joining the tubes."""

    positions: list[Annotated[float, Field(gt=0.0, lt=1.0)]]  # of length
    thickness: PositiveFloat  # m
    youngs_modulus: PositiveFloat | None = None  # Pa; None: silicone, as [robot.material]
    poisson_ratio: Annotated[float, Field(gt=-1.0, lt=0.5)]  # used with youngs_modulus


class FemCaps(Strict):
    """Base cap (clamped face) and end cap (tip face); plates reach rim_width past the tubes."""

    base_thickness: PositiveFloat  # m
    end_thickness: PositiveFloat  # m
    rim_width: PositiveFloat  # m


class FemConfig(Strict):
    """``[fem]``: the 3D check of ``softreach validate`` (geometry from ``[robot]``)."""

    enabled: bool  # run the validate stage inside `softreach run`
    mesh_size: PositiveFloat  # target tet size h, m
    chamber_mesh_size: PositiveFloat | None = None  # finer size on the chamber walls, m
    points: list[tuple[FiniteFloat, FiniteFloat]] | None = None  # [Fe, Fc] pairs, N
    half_model: bool | Literal["auto"]  # auto: when every load lies in the x-z plane
    material_model: Literal["neo-hookean", "yeoh"]
    # smeared tension-only hoop fibres in the tube walls (docs/femcheck.md, "Reinforcement");
    # 0 leaves them out (rings only; the chambers then balloon before Fc = 10 N)
    hoop_modulus: NonNegativeFloat  # Pa
    yeoh_c20_over_c10: NonNegativeFloat  # Elastosil M4601 ratio (0.02 / 0.11 MPa)
    yeoh_c30_over_c10: NonNegativeFloat
    rings: FemRings
    links: FemLinks
    caps: FemCaps
    linear_solver: Literal["pardiso", "superlu"]
    cache_dir: str | None = None  # mesh cache; None: <run dir>/.cache/meshes
    write_vtu: bool  # DIR/fem/*.vtu deformed meshes

    @model_validator(mode="after")
    def _sizes(self) -> FemConfig:
        if self.chamber_mesh_size is not None and self.chamber_mesh_size > self.mesh_size:
            raise UserError("fem.chamber_mesh_size", self.chamber_mesh_size,
                            f"at most mesh_size = {self.mesh_size} m")
        if self.points is not None and not self.points:
            raise UserError("fem.points", self.points, "at least one [Fe, Fc] pair, or omit it")
        if sorted(set(self.links.positions)) != self.links.positions:
            raise UserError("fem.links.positions", self.links.positions,
                            "strictly increasing fractions of the length")
        return self

    def quick(self) -> FemConfig:
        """A coarse variant for ``softreach run --quick``: mesh size at least 5 mm."""
        return self.model_copy(update={"mesh_size": max(self.mesh_size, 0.005),
                                       "chamber_mesh_size": None})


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

    def to_json(self) -> str:
        """The resolved configuration as JSON (stored in every result file)."""
        return self.model_dump_json()


def _key(loc: tuple[Any, ...]) -> str:
    """Dotted key of a pydantic error location, without pydantic's union-branch labels."""
    labels = ("function-", "constrained-", "literal[", "int", "float", "str", "list[", "tuple[")
    parts = [str(p) for p in loc if not (isinstance(p, str) and p.startswith(labels))]
    return ".".join(parts) or "config"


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
    return UserError(key, first.get("input"), first["msg"].replace("Value error, ", ""))


#: Tables whose keys are one value each: a user's table replaces the default's whole (a
#: ``{values = [...]}`` axis must not inherit the default's ``start/stop/step``).
ATOMIC_TABLES = ("sweep.Fe", "sweep.Fc", "robot.stiffness")
#: Module sub-tables that fall back to the robot's (per key) when a module gives them.
MODULE_SECTIONS = ("material", "chambers", "stiffness")


def _overlay(default: dict[str, Any], user: dict[str, Any], where: str = "") -> dict[str, Any]:
    """``user`` laid over ``default``: tables merge key by key, everything else replaces."""
    out = dict(default)
    for key, value in user.items():
        path = f"{where}.{key}" if where else key
        below = out.get(key)
        if isinstance(value, dict) and isinstance(below, dict) and path not in ATOMIC_TABLES:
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
    merged = _overlay(tomllib.loads(default_toml()), data)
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


def load_config(path: str | Path | None) -> Config:
    """Read and validate a TOML config; ``None`` gives the embedded default."""
    if path is None:
        return default_config()
    path = Path(path)
    if not path.is_file():
        raise UserError("CONFIG", str(path), "an existing TOML file")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise UserError("CONFIG", str(path), f"valid TOML ({error})") from None
    return parse_config(data)


def default_toml() -> str:
    """The embedded default configuration, as shipped (TOML text with comments)."""
    return resources.files("pipelines").joinpath("default.toml").read_text()


def default_config() -> Config:
    """The embedded default study (the seed study's grid on the default module)."""
    return parse_config({})


def config_from_json(text: str) -> Config:
    """Inverse of :meth:`Config.to_json` (reads the ``config`` attribute of result files)."""
    return parse_config(json.loads(text))
