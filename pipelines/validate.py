"""The validate stage: the 3D FEM (femcheck) against the rod at chosen points of the workspace.

``run_validation(config, workspace_path, out_dir)`` builds the module from ``[robot]`` and
``[fem]``, meshes it, solves the FEM at each ``[fem] points`` pair (default: the four corners and
the centre of the sweep grid), warm-starting each point from the previous converged one, takes
the rod's tip at the same (Fe, Fc) from ``workspace.nc`` (or solves the rod there when the point
is off the grid) and writes ``out_dir/validation.nc`` and ``out_dir/fem/*.vtu`` (schema in
docs/CONTRACTS.md). A point whose Newton fails is recorded with its reason; the others finish.

Resume: given ``checkpoint_dir`` (the stage passes ``out_dir/.cache/validate-<key>``, ``key`` from
:func:`validation_key`), each finished point is kept there as ``point_<k>.npz`` (its results and
the converged state with the loads it reached) the moment it completes. A rerun reuses every
whole record, warm-starts the next unsolved point from the stored state of the previous
converged one, exactly as the uninterrupted run would, and solves only the rest; the finished
stage writes ``validation.nc`` atomically and removes the folder.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from pipelines.atomic import atomic_path
from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.version import __version__

VALIDATION = "validation.nc"
FEM_DIR = "fem"

CHECKPOINT_FORMAT = 2
"""Bumped whenever what a point record holds changes (old records are then recomputed)."""

#: The one meaning of Fc in the rod and in the FEM (validation.nc attribute).
CHAMBER_FORCE_DEFINITION = (
    "Fc = p * pi * r_i^2: the chamber pressure times the undeformed bore area. The rod takes Fc "
    "(moment Fc a, and Fc/EA with moment+axial); the FEM applies the pressure p = Fc / (pi "
    "r_i^2) as a follower load; chamber_force_carried is what that pressure pushes on the "
    "deformed end face")

#: Config sections that determine validation.nc (with the softreach version).
KEY_SECTIONS = ("robot", "load", "sweep", "solver", "fem")

#: femcheck.geometry.ModuleGeometry field -> config key, for one-line errors.
GEOMETRY_KEYS = {
    "length": "robot.length",
    "chamber_centres": "robot.chambers.offset",
    "inner_radius": "robot.chambers.inner_radius",
    "outer_radius": "robot.chambers.outer_radius",
    "base_cap_thickness": "fem.caps.base_thickness",
    "end_cap_thickness": "fem.caps.end_thickness",
    "cap_rim_width": "fem.caps.rim_width",
    "link_position_fractions": "fem.links.positions",
    "link_thickness": "fem.links.thickness",
    "rings_per_gap": "fem.rings.per_gap",
    "ring_width": "fem.rings.width",
    "ring_thickness": "fem.rings.thickness",
    "ring_youngs_modulus": "fem.rings.youngs_modulus",
    "ring_poissons_ratio": "fem.rings.poisson_ratio",
    "h": "fem.mesh_size",
    "chamber_h": "fem.chamber_mesh_size",
    "corner_h": "fem.corner_mesh_size",
}


@dataclass(frozen=True)
class RodTip:
    """The rod's tip at one point: position and displacement (3,) [m], and whether it converged."""

    position: np.ndarray
    displacement: np.ndarray
    converged: bool


def chamber_centres(config: Config) -> np.ndarray:
    """Lab (x, y) centre of each chamber at the clamp [m], shape (count, 2), chamber 1 first.

    The rod's layout (:func:`rodsim.chamber_layout`, components along the section directors
    d1, d2) mapped into the lab with the rod's clamp directors: ``c1 d1 + c2 d2``. For the
    default robot hanging along -z (d1 = +x, d2 = -y) chamber 1 is at (-offset, 0) and
    chamber 2 on the +y side.
    """
    from pipelines.model import build_rod
    from rodsim import chamber_layout

    chambers = config.robot.chambers
    directors = build_rod(config).base_directors
    layout = chamber_layout(chambers.count, chambers.offset)
    lab = layout[:, :1] * directors[0] + layout[:, 1:2] * directors[1]
    return lab[:, :2] + 0.0


def chamber_pressures_at(config: Config, chamber_force: float) -> list[float]:
    """Pressure of each chamber [Pa] at swept chamber force ``chamber_force`` [N].

    :func:`chamber_forces_at` converted once with :func:`pipelines.model.chamber_pressure` over
    the rod section's ``chamber_area``.
    """
    from pipelines.model import build_rod, chamber_pressure

    area = build_rod(config).modules[0].section.chamber_area
    return [float(chamber_pressure(f, area)) for f in chamber_forces_at(config, chamber_force)]


def fem_geometry(config: Config):
    """The femcheck module geometry of ``config`` (``[robot]`` sizes, ``[fem]`` details), validated.

    Raises
    ------
    UserError
        The geometry cannot be built (a ring wider than its gap, ...), with the config key of
        the offending field.
    """
    from femcheck import GeometryError, ModuleGeometry

    robot, fem = config.robot, config.fem
    geometry = ModuleGeometry(
        length=robot.length,
        chamber_centres=tuple(map(tuple, chamber_centres(config))),
        inner_radius=robot.chambers.inner_radius,
        outer_radius=robot.chambers.outer_radius,
        base_cap_thickness=fem.caps.base_thickness,
        end_cap_thickness=fem.caps.end_thickness,
        cap_rim_width=fem.caps.rim_width,
        link_position_fractions=tuple(fem.links.positions),
        link_thickness=fem.links.thickness,
        rings_per_gap=fem.rings.per_gap,
        ring_width=fem.rings.width,
        ring_thickness=fem.rings.thickness,
        ring_youngs_modulus=fem.rings.youngs_modulus,
        ring_poissons_ratio=fem.rings.poisson_ratio,
        wall_through_links=fem.winding.enabled,
    )
    try:
        return geometry.validate()
    except GeometryError as error:
        raise _user_error(error) from None


def _user_error(error) -> UserError:
    return UserError(GEOMETRY_KEYS.get(error.field, f"fem.{error.field}"), error.value,
                     error.allowed)


def _check_supported(config: Config) -> None:
    """Loads and robots the FEM does not model are refused up front (exit 2, one line)."""
    robot, load = config.robot, config.load
    if robot.modules:
        raise UserError("robot.modules", len(robot.modules),
                        "validate models one module: omit [[robot.modules]]")
    direction = np.asarray(robot.base_direction) / np.linalg.norm(robot.base_direction)
    if not np.allclose(direction, [0.0, 0.0, -1.0], atol=1e-12):
        raise UserError("robot.base_direction", list(robot.base_direction),
                        "validate hangs the module along -z: [0, 0, -1]")
    if robot.base_normal is not None:
        normal = np.asarray(robot.base_normal, dtype=float)
        normal = normal - (normal @ direction) * direction
        if not np.allclose(normal / np.linalg.norm(normal), [1.0, 0.0, 0.0], atol=1e-9):
            raise UserError("robot.base_normal", list(robot.base_normal),
                            "validate puts chamber 1 on -x: omit it or give [1, 0, 0]")
    for key in ("tip_moment", "distributed_force"):
        if any(getattr(load, key)):
            raise UserError(f"load.{key}", list(getattr(load, key)),
                            "not modelled by the FEM: [0, 0, 0] for validate")


def grid_axes(config: Config) -> tuple[np.ndarray, np.ndarray] | None:
    """The Fe and Fc values [N] of the FEM map when ``[fem] points`` is ``"grid"`` or a
    stride (every i-th value from the first, the last always included), else None."""
    spec = config.fem.points
    if spec is None or isinstance(spec, list):
        return None
    stride = (1, 1) if spec == "grid" else spec.stride
    axes = []
    for values, step in zip((config.sweep.Fe.grid(), config.sweep.Fc.grid()), stride,
                            strict=True):
        picked = list(range(0, len(values), step))
        if picked[-1] != len(values) - 1:
            picked.append(len(values) - 1)
        axes.append(np.asarray(values, dtype=float)[picked])
    return axes[0], axes[1]


def validation_points(config: Config) -> np.ndarray:
    """The (Fe, Fc) pairs to check [N], shape (n, 2).

    ``[fem] points`` when it lists pairs; the map of :func:`grid_axes` (Fe outer, Fc inner)
    when it is ``"grid"`` or a stride; else the four corners of the sweep grid and the grid
    point nearest its centre (duplicates removed, so a one-value axis gives fewer points).
    """
    axes = grid_axes(config)
    if axes is not None:
        fe, fc = np.meshgrid(*axes, indexing="ij")
        return np.column_stack([fe.ravel(), fc.ravel()])
    if config.fem.points is not None:
        return np.asarray(config.fem.points, dtype=float).reshape(-1, 2)
    fe, fc = config.sweep.Fe.grid(), config.sweep.Fc.grid()
    centre = (fe[np.argmin(np.abs(fe - (fe[0] + fe[-1]) / 2))],
              fc[np.argmin(np.abs(fc - (fc[0] + fc[-1]) / 2))])
    points: list[tuple[float, float]] = []
    for pair in [(fe[0], fc[0]), (fe[-1], fc[0]), (fe[0], fc[-1]), (fe[-1], fc[-1]), centre]:
        if pair not in points:
            points.append((float(pair[0]), float(pair[1])))
    return np.asarray(points)


def solve_order(points: np.ndarray) -> list[int]:
    """Order of solving: greedy nearest neighbour from zero load in grid-scaled (Fe, Fc).

    Each point starts from the previous converged one, so short steps make easy paths.
    """
    scale = np.maximum(np.ptp(points, axis=0), 1e-12)
    scaled = points / scale
    here, left, order = np.zeros(2), list(range(len(points))), []
    while left:
        nearest = min(left, key=lambda k: (np.linalg.norm(scaled[k] - here), k))
        order.append(nearest)
        left.remove(nearest)
        here = scaled[nearest]
    return order


def solve_chains(config: Config, points: np.ndarray) -> list[list[int]]:
    """The points' solving order cut into warm-started chains (each solved by one task).

    A map (:func:`grid_axes`): the snake path through it (:func:`rodsim.snake_order`, each
    point a grid neighbour of the last) cut into ``chains`` contiguous pieces (the key of
    ``[fem] points``; default ``[execution] workers``, or 1); listed or default points: one
    chain, :func:`solve_order`.
    """
    axes = grid_axes(config)
    if axes is None:
        return [solve_order(points)]
    from rodsim import snake_order

    order = snake_order((axes[0].size, axes[1].size))
    spec = config.fem.points
    chains = getattr(spec, "chains", None) or config.execution.workers or 1
    return [piece.tolist() for piece in np.array_split(order, min(chains, order.size))]


def chamber_forces_at(config: Config, chamber_force: float) -> list[float]:
    """Force on each chamber of the module [N]: swept Fc on chamber 1 plus ``[load]`` fixed ones."""
    count = config.robot.chambers.count
    forces = [0.0] * count
    if config.load.chamber_forces is not None:
        for k, value in enumerate(config.load.chamber_forces[0]):
            forces[k] += float(value)
    if 1 in (config.sweep.actuated_modules or [1]):
        forces[0] += float(chamber_force)
    return forces


def half_model_applies(config: Config, points: np.ndarray) -> bool:
    """Whether the FEM may be cut along y = 0: every load in the x-z plane at every point.

    Raises
    ------
    UserError
        ``[fem] half_model = true`` for loads that are not symmetric.
    """
    direction = np.asarray(config.load.direction)
    count = config.robot.chambers.count
    symmetric = direction[1] == 0.0 and config.robot.gravity[1] == 0.0
    for _, chamber_force in points:
        forces = chamber_forces_at(config, chamber_force)
        symmetric &= all(forces[k] == forces[(count - k) % count] for k in range(count))
    if config.fem.half_model is True and not symmetric:
        raise UserError("fem.half_model", True,
                        "the loads leave the x-z plane (y load or asymmetric chambers): "
                        "'auto' or false")
    return symmetric if config.fem.half_model == "auto" else bool(config.fem.half_model)


def fem_material(config: Config, geometry):
    """Materials of the FEM model, per mesh subdomain.

    Silicone from ``[robot.material]`` (Neo-Hookean, or Yeoh with the same small-strain shear
    modulus, C10 = E / (4 (1 + nu))), rings from ``[fem.rings]``, links from ``[fem.links]``
    when it gives them a modulus (else silicone), hoop fibres of ``[fem] hoop_modulus`` [Pa] in
    the tube walls (none when 0).
    """
    from femcheck import module_materials, neo_hookean, yeoh

    material, fem = config.robot.material, config.fem
    silicone = None
    if fem.material_model == "yeoh":
        c10 = material.youngs_modulus / (4.0 * (1.0 + material.poisson_ratio))
        silicone = yeoh(c10, fem.yeoh_c20_over_c10 * c10, fem.yeoh_c30_over_c10 * c10,
                        poisson_ratio=material.poisson_ratio, density=material.density,
                        name="silicone")
    materials = module_materials(geometry, material.youngs_modulus, material.poisson_ratio,
                                 density=material.density, silicone=silicone,
                                 hoop_modulus=fem.hoop_modulus or None,
                                 winding=fem.winding.femcheck_parameters())
    if fem.links.youngs_modulus is None or not geometry.link_position_fractions:
        return materials
    links = neo_hookean(fem.links.youngs_modulus, fem.links.poisson_ratio,
                        density=material.density, name="links")
    return dataclasses.replace(materials, by_subdomain={**materials.by_subdomain, "links": links})


def _same_rod(config: Config, workspace: xr.Dataset) -> None:
    stored = json.loads(workspace.attrs.get("config", "{}"))
    mine = json.loads(config.to_json())
    for section in ("robot", "load", "solver"):
        if stored.get(section) != mine[section]:
            raise UserError("workspace.nc", f"[{section}] differs",
                            "a workspace swept with this config (run `softreach sweep` first)")


def rod_tips(config: Config, workspace: xr.Dataset, points: np.ndarray) -> list[RodTip]:
    """The rod's tip at each (Fe, Fc): read from the grid, or solved when off the grid."""
    from pipelines.model import build_rod

    fe, fc = workspace["Fe"].values, workspace["Fc"].values
    straight_tip = build_rod(config).reference_positions[-1]
    tips = []
    for tip_load, chamber_force in points:
        i = np.nonzero(np.isclose(fe, tip_load, rtol=0, atol=1e-9 * max(1.0, np.ptp(fe))))[0]
        j = np.nonzero(np.isclose(fc, chamber_force, rtol=0, atol=1e-9 * max(1.0, np.ptp(fc))))[0]
        if i.size and j.size:
            case = workspace.isel(Fe=int(i[0]), Fc=int(j[0]))
            position = np.array([float(case[a]) for a in ("x", "y", "z")])
            converged = bool(int(case["converged"]))
        else:
            position, converged = _solved_tip(config, tip_load, chamber_force)
        tips.append(RodTip(position, position - straight_tip, converged))
    return tips


def _solved_tip(config: Config, tip_load: float, chamber_force: float) -> tuple[np.ndarray, bool]:
    """The rod's tip [m] at (Fe, Fc) by the sweep's loading protocol, and whether it converged."""
    from pipelines.sweep import Chunk, solve_chunk
    from rodsim import Status as RodStatus

    solved = solve_chunk(Chunk(config.to_json(), np.array([tip_load]),
                               np.array([chamber_force])))
    return (solved["centerline"][0, 0, -1],
            int(solved["status"][0, 0]) == int(RodStatus.CONVERGED))


def solved_rod_tips(config: Config, points: np.ndarray) -> list[RodTip]:
    """The tip of ``config``'s rod at each (Fe, Fc), each solved by the sweep's protocol."""
    from pipelines.model import build_rod

    straight_tip = build_rod(config).reference_positions[-1]
    tips = []
    for tip_load, chamber_force in points:
        position, converged = _solved_tip(config, float(tip_load), float(chamber_force))
        tips.append(RodTip(position, position - straight_tip, converged))
    return tips


def validation_key(config: Config) -> str:
    """SHA-256 (hex) of what determines the validation: ``[robot]``, ``[load]``, ``[sweep]``,
    ``[solver]``, ``[fem]``, the softreach version and :data:`CHECKPOINT_FORMAT`.

    ``[execution]``, ``[fit]`` and the title do not change a point's result.
    """
    data = json.loads(config.to_json())
    payload = {section: data[section] for section in KEY_SECTIONS}
    payload["softreach_version"] = __version__
    payload["checkpoint_format"] = CHECKPOINT_FORMAT
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def run_validation(config: Config, workspace_path: str | Path, out_dir: str | Path, *,
                   checkpoint_dir: str | Path | None = None) -> Path:
    """Solve the FEM at the validation points and write ``out_dir/validation.nc``.

    Parameters
    ----------
    config : Config
        Resolved configuration; ``[robot]`` and ``[fem]`` define the 3D model.
    workspace_path : path-like
        The rod sweep (``workspace.nc``) of the same config.
    out_dir : path-like
        Run folder; receives ``validation.nc`` and ``fem/point_XX.vtu`` (and the mesh cache
        ``.cache/meshes/`` unless ``[fem] cache_dir`` is given).
    checkpoint_dir : path-like, optional
        Folder of the per-point records (see the module docstring); ``None``: no records, every
        point is solved. Records whose key is not :func:`validation_key` of ``config``, or that
        cannot be read whole, are ignored and their points solved again.

    Returns
    -------
    Path
        The written ``validation.nc``.

    Raises
    ------
    UserError
        Unsupported robot or loads, an invalid geometry (before meshing), a workspace swept
        with another robot or a ``[fem] cache_dir`` outside the run folder and the user cache.
    """
    from femcheck import GeometryError
    from pipelines.meshcache import mesh_cache_dir, study_mesh

    out_dir = Path(out_dir)
    _check_supported(config)
    mesh_cache_dir(config.fem.cache_dir, out_dir)  # refuse a bad cache_dir before any work
    geometry = fem_geometry(config)
    points = validation_points(config)
    half = half_model_applies(config, points)
    with xr.open_dataset(workspace_path) as stored:
        workspace = stored.load()
    _same_rod(config, workspace)
    rods = rod_tips(config, workspace, points)
    fem = config.fem
    try:
        mesh = study_mesh(fem, geometry, half=half, out_dir=out_dir)
    except GeometryError as error:
        raise _user_error(error) from None
    records = None if checkpoint_dir is None else _Records(
        Path(checkpoint_dir), validation_key(config), points, out_dir)
    from femcheck.solver import mkl_threads

    chains = solve_chains(config, points)
    with mkl_threads(config.fem.solver_threads), _FemProgress(len(points)) as progress:
        if len(chains) == 1:
            solutions, solver_name, problem = _solve_points(config, geometry, mesh, points,
                                                            out_dir, records, progress,
                                                            chains[0])
        else:
            solutions, solver_name, problem = _solve_chains(config, geometry, mesh, points,
                                                            out_dir, records, chains)
        identified = None
        if config.fem.identify.enabled and problem is not None:
            from pipelines.validate_probes import run_identification

            identified = run_identification(
                config, problem, points, np.array([s.tip_displacement for s in solutions]),
                np.array([s.converged for s in solutions]))
    dataset = _dataset(config, geometry, points, rods, solutions, half, mesh, solver_name)
    dataset.attrs["fem_chains"] = len(chains)
    axes = grid_axes(config)
    if axes is not None:
        dataset.attrs["grid_shape"] = [axes[0].size, axes[1].size]
    if identified is not None:
        dataset = _with_identified(dataset, identified, geometry.length, config)
    if config.fem.bands.enabled:
        from pipelines.validate_bands import with_bands

        dataset = with_bands(dataset, config, points, rods, out_dir)
    path = out_dir / VALIDATION
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp)
    if records is not None:
        shutil.rmtree(records.folder, ignore_errors=True)
    return path


@dataclass
class _Solution:
    tip_position: np.ndarray
    tip_displacement: np.ndarray
    dofs: int = 0
    newton_iterations: int = 0
    load_steps: int = 0
    wall_time: float = 0.0
    converged: bool = False
    load_fraction: float = 0.0
    reason: str = ""
    vtu: str = ""
    max_stretch: float = float("nan")
    chamber_force_carried: float = float("nan")
    chamber_volume_ratio: float = float("nan")


_FLOAT_FIELDS = ("wall_time", "load_fraction", "max_stretch", "chamber_force_carried",
                 "chamber_volume_ratio")
_INT_FIELDS = ("dofs", "newton_iterations", "load_steps")


class _Records:
    """The per-point records of one validation: ``<folder>/point_<k>.npz``, each written whole.

    A record holds every :class:`_Solution` field and, for a converged point, the free unknowns
    and the loads it reached (what the next point warm-starts from), plus the key and the
    point's (Fe, Fc) so that a record of another validation is never taken. No pickles.
    """

    def __init__(self, folder: Path, key: str, points: np.ndarray, out_dir: Path) -> None:
        self.folder, self.key, self.points, self.out_dir = folder, key, points, out_dir

    def path(self, k: int) -> Path:
        return self.folder / f"point_{k:02d}.npz"

    def save(self, k: int, solution: _Solution, result=None) -> None:
        arrays = {
            "format": np.int64(CHECKPOINT_FORMAT), "key": np.str_(self.key),
            "index": np.int64(k), "point": np.asarray(self.points[k], dtype=float),
            "tip_position": np.asarray(solution.tip_position, dtype=float),
            "tip_displacement": np.asarray(solution.tip_displacement, dtype=float),
            "converged": np.bool_(solution.converged), "reason": np.str_(solution.reason),
            "vtu": np.str_(solution.vtu),
        }
        arrays.update({name: np.float64(getattr(solution, name)) for name in _FLOAT_FIELDS})
        arrays.update({name: np.int64(getattr(solution, name)) for name in _INT_FIELDS})
        if result is not None and result.converged:
            names = sorted(result.loads.pressures)
            arrays.update({
                "state": np.asarray(result.state, dtype=float),
                "tip_force": np.asarray(result.loads.tip_force, dtype=float),
                "gravity": np.asarray(result.loads.gravity, dtype=float),
                "pressure_names": np.array(names, dtype=str),
                "pressure_values": np.array([result.loads.pressures[n] for n in names],
                                            dtype=float),
            })
        with atomic_path(self.path(k)) as tmp, open(tmp, "wb") as stream:
            np.savez(stream, **arrays)

    def load(self, k: int, n_dofs: int):
        """``(solution, start)`` of point ``k`` from its record, or None when there is no
        whole, matching record; ``start`` is ``(state, loads)`` for a converged point, else
        None."""
        from femcheck.point import Loads

        path = self.path(k)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                fields = {name: data[name] for name in data.files}
        except Exception:  # noqa: BLE001 - a damaged record of any kind is solved again
            return None
        try:
            if (int(fields["format"]) != CHECKPOINT_FORMAT or str(fields["key"]) != self.key
                    or int(fields["index"]) != k
                    or not np.array_equal(fields["point"], self.points[k])):
                return None
            solution = _Solution(
                fields["tip_position"].astype(float).reshape(3),
                fields["tip_displacement"].astype(float).reshape(3),
                converged=bool(fields["converged"]), reason=str(fields["reason"]),
                vtu=str(fields["vtu"]),
                **{name: float(fields[name]) for name in _FLOAT_FIELDS},
                **{name: int(fields[name]) for name in _INT_FIELDS})
            if solution.vtu and not (self.out_dir / solution.vtu).is_file():
                return None
            if not solution.converged:
                return solution, None
            state = fields["state"].astype(float)
            if state.shape != (n_dofs,) or not np.all(np.isfinite(state)):
                return None
            names = [str(n) for n in fields["pressure_names"]]
            loads = Loads(fields["tip_force"].astype(float).reshape(3),
                          dict(zip(names, map(float, fields["pressure_values"]), strict=True)),
                          fields["gravity"].astype(float).reshape(3))
            return solution, (state, loads)
        except (KeyError, ValueError, TypeError):
            return None


class _FemProgress:
    """A rich progress line for the FEM stage on a terminal (silent otherwise): the points
    done plus the current point's estimated share (:attr:`NewtonProgress.fraction_done`),
    with the Newton iteration, the residual and an ETA. femcheck only calls back."""

    def __init__(self, total: int, *, show: bool = True) -> None:
        self.total, self.show, self.done = total, show and sys.stderr.isatty(), 0
        self._bar = self._task = None
        self.label = ""

    def __enter__(self) -> _FemProgress:
        if self.show:
            from rich.progress import (
                BarColumn,
                Progress,
                TaskProgressColumn,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                 TaskProgressColumn(), TimeElapsedColumn(),
                                 TextColumn("ETA"), TimeRemainingColumn(), transient=True)
            self._bar.__enter__()
            self._task = self._bar.add_task("FEM", total=self.total)
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)

    def start_point(self, label: str) -> None:
        self.label = label

    def finish_point(self) -> None:
        self.done += 1
        if self._bar is not None:
            self._bar.update(self._task, completed=self.done)

    def __call__(self, state) -> None:
        if self._bar is not None:
            self._bar.update(
                self._task, completed=self.done + state.fraction_done,
                description=f"FEM {self.done + 1}/{self.total} {self.label} it "
                            f"{state.newton_iterations} |R| {state.residual_norm:.0e}")


def _solve_points(config, geometry, mesh, points, out_dir: Path,
                  records: _Records | None = None,
                  progress: _FemProgress | None = None,
                  order: list[int] | None = None) -> tuple[list[_Solution], str, object]:
    """Solve (or reuse) the points of ``order`` (default: all, :func:`solve_order`), each
    warm-started from the previous converged one; the solutions (NaN for points not in
    ``order``), the linear solver's name and the FEM problem (None when it could not be set
    up)."""
    import femcheck.point

    direction = np.asarray(config.load.direction, dtype=float)
    direction /= np.linalg.norm(direction)
    nan3 = np.full(3, np.nan)
    solutions = [_Solution(nan3, nan3) for _ in points]
    try:
        problem = femcheck.point.FEMProblem(mesh, geometry, fem_material(config, geometry),
                                            linear_solver=config.fem.linear_solver)
    except (ValueError, RuntimeError, ArithmeticError) as error:
        for solution in solutions:
            solution.reason = f"FEM set-up failed: {error}"
        print(f"validate: FEM set-up failed: {error}")
        return solutions, config.fem.linear_solver, None
    start = None  # (state, loads) of the previous converged point
    for k in solve_order(points) if order is None else order:
        tip_load, chamber_force = points[k]
        stored = records.load(k, problem.n_dofs) if records is not None else None
        if stored is not None:
            solutions[k] = stored[0]
            start = stored[1] or start
            print(f"validate: point {k} (Fe = {tip_load} N, Fc = {chamber_force} N): "
                  f"reused from {records.path(k)}")
            if progress is not None:
                progress.finish_point()
            continue
        pressures = chamber_pressures_at(config, chamber_force)
        warm = {} if start is None else {"start_state": start[0], "start_loads": start[1]}
        begin = time.perf_counter()
        if progress is not None:
            progress.start_point(f"({tip_load:g}, {chamber_force:g}) N")
        try:
            result = femcheck.point.solve_point(
                problem=problem, tip_force=tip_load * direction,
                chamber_pressures={f"chamber_{i + 1}": p for i, p in enumerate(pressures) if p},
                gravity=config.robot.gravity, progress=progress, **warm)
        except (ValueError, RuntimeError, ArithmeticError, np.linalg.LinAlgError) as error:
            solutions[k] = _Solution(nan3, nan3, problem.n_dofs,
                                     wall_time=time.perf_counter() - begin,
                                     reason=f"{type(error).__name__}: {error}")
            print(f"validate: point {k} (Fe = {tip_load} N, Fc = {chamber_force} N) failed: "
                  f"{solutions[k].reason}")
            if records is not None:
                records.save(k, solutions[k])
            if progress is not None:
                progress.finish_point()
            continue
        solution = _Solution(
            result.tip_position if result.converged else nan3,
            result.tip_displacement if result.converged else nan3,
            result.dofs, result.newton_iterations, result.load_steps, result.wall_time,
            result.converged, result.load_fraction, result.reason,
            max_stretch=float(result.principal_stretch[:, 0].max()))
        first = result.chambers.get("chamber_1")
        if result.converged and first is not None:
            solution.chamber_force_carried = float(np.linalg.norm(first.end_force))
            solution.chamber_volume_ratio = first.volume_ratio
        if config.fem.write_vtu:
            solution.vtu = _write_vtu(result, out_dir, k)
        solutions[k] = solution
        if records is not None:
            records.save(k, solution, result)
        if result.converged:
            start = (result.state, result.loads)
        status = "converged" if result.converged else f"stopped at {result.load_fraction:.0%}"
        print(f"validate: point {k} (Fe = {tip_load} N, Fc = {chamber_force} N): {status}, "
              f"{result.newton_iterations} iterations, {result.wall_time:.1f} s", flush=True)
        if progress is not None:
            progress.finish_point()
    return solutions, problem.solver.name, problem


@dataclass(frozen=True)
class _Chain:
    """One chain of points for a task (picklable: the config as JSON)."""

    config_json: str
    out_dir: str
    records: _Records | None
    points: np.ndarray
    order: list[int]
    half: bool


def _solve_chain(chain: _Chain) -> tuple[list[tuple[int, _Solution]], str]:
    """Solve one chain in this process (or a worker): its own mesh (from the cache) and
    problem, warm starts along the chain; the chain's ``(index, solution)`` pairs and the
    linear solver's name."""
    from femcheck.solver import mkl_threads
    from pipelines.config import config_from_json
    from pipelines.meshcache import study_mesh

    config = config_from_json(chain.config_json)
    out_dir = Path(chain.out_dir)
    geometry = fem_geometry(config)
    mesh = study_mesh(config.fem, geometry, half=chain.half, out_dir=out_dir)
    with mkl_threads(config.fem.solver_threads):
        solutions, name, _ = _solve_points(config, geometry, mesh, chain.points, out_dir,
                                           chain.records, None, chain.order)
    return [(k, solutions[k]) for k in chain.order], name


def _solve_chains(config, geometry, mesh, points, out_dir: Path, records: _Records | None,
                  chains: list[list[int]]) -> tuple[list[_Solution], str, object]:
    """The chains as independent tasks (a local pool or Dask, ``[execution]``); the
    solutions, the linear solver's name and, for the identification, a problem of this
    process (None when it cannot be set up)."""
    import femcheck.point
    from pipelines.executor import executor_for

    nan3 = np.full(3, np.nan)
    solutions = [_Solution(nan3, nan3) for _ in points]
    half = "symmetry" in (mesh.boundaries or {})
    tasks = [_Chain(config.to_json(), str(out_dir), records, points, order, half)
             for order in chains]
    names = []
    execution = config.execution
    with executor_for(len(tasks), execution.scheduler, execution.workers) as executor:
        for _, (pairs, name) in executor.map_unordered(_solve_chain, tasks):
            names.append(name)
            for k, solution in pairs:
                solutions[k] = solution
    try:
        problem = femcheck.point.FEMProblem(mesh, geometry, fem_material(config, geometry),
                                            linear_solver=config.fem.linear_solver)
    except (ValueError, RuntimeError, ArithmeticError):
        problem = None
    return solutions, names[0] if names else config.fem.linear_solver, problem


def rod_tip_errors(tips: list, fem: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A rod's tip displacements (n, 3) [m] (NaN where it did not converge, all NaN without
    ``tips``) and their distances [m] from the FEM's ``fem`` (n, 3)."""
    shown = np.array([t.displacement if t.converged else np.full(3, np.nan) for t in tips]
                     ) if tips else np.full(fem.shape, np.nan)
    return shown, np.linalg.norm(fem - shown, axis=1)


def _rod_tip_variables(out: xr.Dataset, prefix: str, label: str, tips: list,
                       length: float) -> None:
    """Add ``{prefix}_rod_u[xyz]``, ``{prefix}_tip_error`` [m] and
    ``{prefix}_tip_error_percent_length`` [%] of a rod's ``tips`` against the FEM of ``out``."""
    shown, error = rod_tip_errors(
        tips, np.column_stack([out[f"fem_u{a}"].values for a in "xyz"]))
    for k, axis in enumerate("xyz"):
        out[f"{prefix}_rod_u{axis}"] = ("point", shown[:, k], {
            "long_name": f"{label}: tip {axis} displacement", "units": "m"})
    out[f"{prefix}_tip_error"] = ("point", error, {
        "long_name": f"norm of FEM minus {label} tip displacement", "units": "m"})
    out[f"{prefix}_tip_error_percent_length"] = ("point", 100.0 * error / length, {
        "long_name": f"{label}: tip error in percent of the module length", "units": "%"})


def _with_identified(dataset: xr.Dataset, run, length: float, config: Config) -> xr.Dataset:
    """``dataset`` with the FEM-identified rod (:mod:`pipelines.validate_probes`) added: its
    tip displacements and error at every point, its values, probes and the FEM's responses;
    then the same for that rod with the FEM's gain law, with the law and its nodes."""
    import dataclasses as dc

    from pipelines.identify import geometric_parameters

    out = dataset.copy()
    _rod_tip_variables(out, "identified", "FEM-identified rod", run.tips, length)
    _rod_tip_variables(out, "gain_law", "FEM-identified rod with the FEM's gain law",
                       run.law_tips, length)
    nodes = np.zeros(out.sizes["point"], dtype=np.int8) if run.law_nodes is None \
        else run.law_nodes.astype(np.int8)
    out["gain_law_node"] = ("point", nodes, {
        "long_name": "1 where this point (Fe = 0, Fc > 0) set a node of the gain law: the rod "
                     "matches the FEM's x and z there by construction", "units": "1"})
    gains = np.array([run.law.at(float(fc)) for fc in out["Fc"].values]) \
        if run.law is not None else np.full((out.sizes["point"], 2), np.nan)
    for k, name in enumerate(("bending_gain", "axial_gain")):
        out[f"gain_law_{name}"] = ("point", gains[:, k], {
            "long_name": f"the gain law's {name.replace('_', ' ')} at this point's Fc",
            "units": "1"})
    parameters = None if run.identified is None else run.identified.parameters
    out.attrs.update({
        "identified_rod": json.dumps({} if parameters is None else parameters.with_units()),
        "geometric_rod": json.dumps(geometric_parameters(config).with_units()),
        "identification_probes": json.dumps({
            name: {"value": value, "units": "N"} for name, value in
            dc.asdict(run.probes).items()}),
        "identification_responses": json.dumps({} if run.responses is None else {
            name: {"value": value, "units": "rad" if name.endswith("rotation") else "m"}
            for name, value in dc.asdict(run.responses).items()}),
        "identification_newton_iterations": run.newton_iterations,
        "identification_wall_time": run.wall_time,
        "identification_fixed_point_iterations": 0 if run.identified is None
        else run.identified.iterations,
        "identification_response_mismatch": np.nan if run.identified is None
        else run.identified.response_mismatch,
        "identification_failure": run.failure,
        "identified_rod_note": "a uniform rod (moment+axial actuation) whose small-load tip "
        "responses equal the FEM's (pipelines.identify); the validation points are not used",
        "gain_law": json.dumps({} if run.law is None else run.law.with_units()),
        "gain_law_failure": run.failure or run.law_failure,
        "gain_law_note": "the identified rod with gains that vary with Fc: at each node the "
        "gains with which it reaches the FEM tip under that chamber force alone (Fe = 0), the "
        "small-load gains at Fc = 0, linear in between, held beyond the last node "
        "(pipelines.identify.GainLaw); gain_law_node marks the points that set a node",
    })
    return out


def _write_vtu(result, out_dir: Path, index: int) -> str:
    import meshio

    relative = Path(FEM_DIR) / f"point_{index:02d}.vtu"
    with atomic_path(out_dir / relative) as tmp:
        meshio.write(tmp, result.to_meshio(), file_format="vtu")
    return relative.as_posix()


def _dataset(config, geometry, points, rods, solutions, half, mesh,
             solver_name: str) -> xr.Dataset:
    from femcheck import geometry_fields

    def var(values, long_name, units, dtype=float):
        return ("point", np.asarray(values, dtype=dtype),
                {"long_name": long_name, "units": units})

    fem_position = np.array([s.tip_position for s in solutions])
    fem_displacement = np.array([s.tip_displacement for s in solutions])
    rod_position = np.array([r.position for r in rods])
    rod_displacement = np.array([r.displacement for r in rods])
    chamber_pressure = [chamber_pressures_at(config, fc)[0] for _, fc in points]
    error = np.linalg.norm(fem_displacement - rod_displacement, axis=1)
    reasons = ["; ".join(text for text in (s.reason, "" if r.converged else
                                           "rod case did not converge") if text)
               for s, r in zip(solutions, rods, strict=True)]
    data = {
        "Fe": var(points[:, 0], "tip load along [load] direction", "N"),
        "Fc": var(points[:, 1], "force of chamber 1", "N"),
        "pressure": var(chamber_pressure, "pressure of chamber 1, Fc / (pi r_i^2)", "Pa"),
    }
    for k, axis in enumerate("xyz"):
        data[f"fem_{axis}"] = var(fem_position[:, k], f"FEM tip-face centre {axis}", "m")
        data[f"rod_{axis}"] = var(rod_position[:, k], f"rod tip {axis}", "m")
    for k, axis in enumerate("xyz"):
        data[f"fem_u{axis}"] = var(fem_displacement[:, k], f"FEM tip {axis} displacement", "m")
        data[f"rod_u{axis}"] = var(rod_displacement[:, k], f"rod tip {axis} displacement", "m")
    for k, axis in enumerate("xyz"):
        data[f"diff_{axis}"] = var(fem_position[:, k] - rod_position[:, k],
                                   f"FEM minus rod tip {axis}", "m")
    data["tip_error"] = var(error, "norm of FEM minus rod tip displacement", "m")
    data["tip_error_percent_length"] = var(100.0 * error / geometry.length,
                                           "tip error in percent of the module length", "%")
    data["dofs"] = var([s.dofs for s in solutions], "FEM free unknowns", "1", np.int64)
    data["newton_iterations"] = var([s.newton_iterations for s in solutions],
                                    "Newton iterations (linear solves)", "1", np.int64)
    data["load_steps"] = var([s.load_steps for s in solutions], "accepted load steps", "1",
                             np.int64)
    data["wall_time"] = var([s.wall_time for s in solutions], "FEM wall time of the point", "s")
    data["converged"] = var([s.converged for s in solutions], "1 if the full load was reached",
                            "1", np.int8)
    data["load_fraction"] = var([s.load_fraction for s in solutions],
                                "reached fraction of the path to the point's load", "1")
    data["max_principal_stretch"] = var([s.max_stretch for s in solutions],
                                        "largest element principal stretch reached", "1")
    data["chamber_force_carried"] = var(
        [s.chamber_force_carried for s in solutions],
        "chamber 1: pressure times the deformed area of the face closing its free end", "N")
    data["chamber_volume_ratio"] = var([s.chamber_volume_ratio for s in solutions],
                                       "chamber 1: deformed over undeformed volume", "1")
    data["reason"] = ("point", np.array(reasons, dtype=object),
                      {"long_name": "why the point stopped short ('' if ok)", "units": ""})
    data["vtu_file"] = ("point", np.array([s.vtu for s in solutions], dtype=object),
                        {"long_name": "deformed mesh of the point, relative to the run folder "
                         "('' if none)", "units": ""})
    attrs = {
        "title": config.title,
        "config": config.to_json(),
        "softreach_version": __version__,
        "mesh_size": config.fem.mesh_size,
        # the sizes used on the chamber walls and at the re-entrant edges (mesh_size if unset)
        "chamber_mesh_size": config.fem.chamber_mesh_size or config.fem.mesh_size,
        "corner_mesh_size": config.fem.corner_mesh_size or config.fem.mesh_size,
        "mesh_tetrahedra": int(mesh.t.shape[1]),
        "mesh_vertices": int(mesh.p.shape[1]),
        "half_model": int(half),
        "material_model": config.fem.material_model,
        "hoop_modulus": config.fem.hoop_modulus,
        "linear_solver": solver_name,
        "chamber_force_definition": CHAMBER_FORCE_DEFINITION,
        "fem_geometry": json.dumps(geometry_fields(geometry)),
        "rod_stiffness": "config [robot.stiffness]" if config.robot.stiffness is not None
        else "derived from [robot.material] and [robot.chambers]",
        "length": geometry.length,
        "vtu_files": json.dumps([s.vtu for s in solutions if s.vtu]),
        "units_note": "SI units: m, N, Pa, kg, s",
    }
    return xr.Dataset(data, coords={"point": np.arange(len(points))}, attrs=attrs)
