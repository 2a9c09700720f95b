"""The sweep stage: a config in, the workspace (``workspace.nc``) out."""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pipelines.atomic import atomic_path
from pipelines.axes import axes_of, chamber_grid, robots, study_axes
from pipelines.config import Config, config_from_json
from pipelines.errors import Interrupted
from pipelines.executor import check_stop, executor_for, graceful_interrupts
from pipelines.model import build_rod, chamber_pressure, load_family, solver_settings
from pipelines.ncfile import Contents, Field
from pipelines.progress import progress_unordered
from pipelines.version import __version__
from rodsim import LoadFamily, Rod, Solution, Status, snake_order, solve_path, solve_paths
from rodsim.status import flag_attributes

if TYPE_CHECKING:
    import xarray as xr

# Below this many cases a sweep takes well under a second in one process, less than starting a
# process pool would cost, so it runs inline unless [execution] workers says otherwise.
INLINE_BELOW = 5000


@dataclass(frozen=True)
class Chunk:
    """A block of load paths of one robot, one per chamber state, each loaded in Fe (a
    picklable task).

    ``chamber_values`` holds each path's chamber forces [N] / pressures [Pa], one column per
    chamber axis of ``config_json`` (the robot's config, with no robot axes); ``starts`` the
    pressurised, unloaded states (Fe = 0) there, as :func:`pressurise` gives them; without it
    the block pressurises itself.
    """

    config_json: str
    tip_loads: np.ndarray  # N, all Fe values of the grid
    chamber_values: np.ndarray  # (paths, chamber axes)
    starts: Solution | None = None


def _family(config: Config, rod):
    return load_family(config, rod, chambers=[a.chamber for a in axes_of(config, "chamber")])


@functools.lru_cache(maxsize=4)
def _robot(config_json: str) -> tuple[Config, Rod, LoadFamily]:
    """A task's robot from its config text, set up once per process (tasks of one robot
    share it; a pure function of the text)."""
    config = config_from_json(config_json)
    rod = build_rod(config)
    return config, rod, _family(config, rod)


def pressurise(config: Config, chamber_values: np.ndarray) -> Solution:
    """The unloaded robot pressurised quasi-statically from the straight rod through the
    chamber states ``chamber_values`` (rows of :func:`pipelines.axes.chamber_grid`), along
    a snake path through their grid (each state a neighbour of the last): the first half of
    the loading protocol. Returned in the order of the rows."""
    rod = build_rod(config)
    shape = tuple(len(a.values) for a in axes_of(config, "chamber"))
    order = snake_order(shape) if len(chamber_values) == math.prod(shape) else None
    if order is None:  # any other list of states: in the order given
        order = np.arange(len(chamber_values))
    values = np.column_stack([np.zeros(len(chamber_values)), chamber_values[order]])
    path = solve_path(rod, _family(config, rod), values, settings=solver_settings(config))
    return path[np.argsort(order)]


def solve_chunk(chunk: Chunk) -> dict[str, np.ndarray]:
    """Solve one block of load paths; arrays shaped (Fe, paths, ...).

    The loading protocol: pressurise the unloaded robot to each chamber state, then raise the
    tip load from 0 through the Fe values (see :func:`run_sweep`). Each path depends only on
    its own chamber state, so the result does not depend on how the grid was cut into blocks.
    """
    config, rod, family = _robot(chunk.config_json)
    starts = chunk.starts if chunk.starts is not None else pressurise(config, chunk.chamber_values)
    check_stop()
    if chunk.tip_loads.tolist() == [0.0] and bool(np.all(starts.stable)):
        # no tip load to raise: each path is its pressurised state (Fe = 0) itself
        columns = [starts[j : j + 1] for j in range(len(starts))]
    else:
        columns = _load_paths(config, rod, family, chunk, starts)

    def stacked(field: str) -> np.ndarray:
        return np.stack([getattr(c, field) for c in columns], axis=1)

    critical = np.array([_first_critical(c) for c in columns], dtype=float).reshape(-1, 2)
    return {
        "centerline": stacked("positions"),
        "status": stacked("status"),
        "iterations": stacked("iterations"),
        "residual": stacked("residual"),
        "unstable_modes": stacked("unstable_modes"),
        "stability_margin": stacked("stability_margin"),
        "critical_Fe": critical[:, 0],
        "critical_kind": critical[:, 1].astype(np.int8),
    }


def _load_paths(config, rod, family, chunk: Chunk, starts: Solution) -> list[Solution]:
    """The second half of the protocol: Fe raised from each pressurised state (a state that
    is not stable is no start; that path begins at the unloaded rod)."""
    return solve_paths(
        rod,
        family,
        [
            np.column_stack([chunk.tip_loads, np.tile(chamber, (len(chunk.tip_loads), 1))])
            for chamber in chunk.chamber_values
        ],
        settings=solver_settings(config),
        starts=[starts[j] if starts[j].stable else None for j in range(len(starts))],
    )


def _first_critical(path: Solution) -> tuple[float, int]:
    """Tip load [N] and kind of the first critical point along a path in Fe (NaN, 0 if none)."""
    crossed = np.flatnonzero(path.critical_kind > 0)
    if not crossed.size:
        return math.nan, 0
    k = crossed[0]
    return float(path.critical_values[k, 0]), int(path.critical_kind[k])


def run_sweep(
    config: Config,
    scheduler: str | None = None,
    show_progress: bool = True,
    *,
    checkpoint: Path | None = None,
) -> xr.Dataset:
    """Solve the ``[sweep]`` grid of ``config`` and return it as a self-describing Dataset.

    Every robot of the study (each combination of its robot axes, :func:`pipelines.axes.robots`)
    follows the study's loading protocol from its unloaded, straight rod: pressurise first (the
    chamber states reached along a snake path through the chamber axes' grid at Fe = 0; for
    the study's one axis Fc, in increasing order), then load (Fe from 0 at that chamber state,
    through the grid's Fe values). Along each path every state's stability is checked; where
    it is lost, the critical load is located and the path continues on a stable branch
    (:func:`rodsim.solve_path`). The pressurised states are computed once; the load paths are
    split into blocks of ``[execution] chunk_paths`` chamber states, one task each (inline, in a
    process pool or on a Dask cluster). Each path depends only on its chamber state, so the
    results do not depend on the blocks or where they ran.

    With ``checkpoint`` (a folder owned by this stage and these inputs), each block is kept
    there the moment it is solved and blocks already kept are not solved again: a sweep that
    was killed resumes where it stopped, with the same result.
    """
    return sweep_contents(config, scheduler, show_progress, checkpoint=checkpoint).to_dataset()


def sweep_contents(
    config: Config,
    scheduler: str | None = None,
    show_progress: bool = True,
    *,
    checkpoint: Path | None = None,
) -> Contents:
    """:func:`run_sweep`'s workspace as plain arrays, to be written as ``workspace.nc``
    without loading xarray (:func:`pipelines.ncfile.write_netcdf`)."""
    tip_loads = axes_of(config, "load")[0].values
    size = config.execution.chunk_paths
    start = time.perf_counter()
    chunks, owners = [], []
    for r, (_, robot) in enumerate(robots(config)):
        chamber_values = chamber_grid(robot)
        pressurised = pressurise(robot, chamber_values)
        for j in range(0, len(chamber_values), size):
            chunks.append(
                Chunk(robot.to_json(), tip_loads, chamber_values[j : j + size],
                      pressurised[j : j + size])
            )
            owners.append(r)
    parts: list[dict[str, np.ndarray] | None] = [
        _load_part(checkpoint, k, chunk) if checkpoint else None for k, chunk in enumerate(chunks)
    ]
    todo = [k for k, part in enumerate(parts) if part is None]
    workers = config.execution.workers
    if workers is None and config.sweep.cases() < INLINE_BELOW:
        workers = 1
    try:
        with (
            graceful_interrupts(),
            executor_for(len(todo), scheduler or config.execution.scheduler, workers) as ex,
        ):
            pending = [chunks[k] for k in todo]
            for index, part in progress_unordered(
                ex, solve_chunk, pending, label="sweep", show=show_progress
            ):
                parts[todo[index]] = part
                if checkpoint:
                    _save_part(checkpoint, todo[index], part)
    except KeyboardInterrupt:
        done = sum(part is not None for part in parts)
        kept = (
            f"{done} of {len(chunks)} sweep tasks are kept in {checkpoint}; the same command "
            "resumes from them"
            if checkpoint
            else "nothing was kept (an in-memory sweep)"
        )
        raise Interrupted(kept) from None
    elapsed = time.perf_counter() - start
    solved = _study_arrays(config, parts, owners)
    return workspace_contents(config, solved, elapsed)


def _study_arrays(
    config: Config, parts: list[dict[str, np.ndarray]], owners: list[int]
) -> dict[str, np.ndarray]:
    """The blocks' arrays joined and laid out on the study's axes in the declared order:
    grid fields (axes..., node, xyz), path fields (axes but Fe...)."""
    axes = study_axes(config)
    robot_axes = [a for a in axes if a.role == "robot"]
    chamber_axes = [a for a in axes if a.role == "chamber"]
    natural = [*robot_axes, axes_of(config, "load")[0], *chamber_axes]
    robot_shape = tuple(len(a.values) for a in robot_axes)
    chamber_shape = tuple(len(a.values) for a in chamber_axes)
    n_fe = len(natural[len(robot_axes)].values)
    names = [a.name for a in natural]
    grid_order = [names.index(a.name) for a in axes]
    path_names = [a.name for a in natural if a.role != "load"]
    path_order = [path_names.index(a.name) for a in axes if a.role != "load"]
    merged = {}
    for name in parts[0]:
        path_field = parts[0][name].ndim == 1
        per_robot = []
        for r in range(max(owners) + 1):
            mine = [p[name] for p, o in zip(parts, owners, strict=True) if o == r]
            joined = np.concatenate(mine, axis=0 if path_field else 1)
            extra = joined.shape[1 if path_field else 2 :]
            per_robot.append(
                joined.reshape(chamber_shape + extra)
                if path_field
                else joined.reshape((n_fe, *chamber_shape, *extra))
            )
        array = np.stack(per_robot).reshape(robot_shape + per_robot[0].shape)
        order = path_order if path_field else grid_order
        merged[name] = array.transpose([*order, *range(len(order), array.ndim)])
    return merged


def _part_path(checkpoint: Path, index: int) -> Path:
    return checkpoint / f"paths_{index:05d}.npz"


def _save_part(checkpoint: Path, index: int, part: dict[str, np.ndarray]) -> None:
    """Keep one solved block, whole or not at all."""
    with atomic_path(_part_path(checkpoint, index)) as tmp, tmp.open("wb") as handle:
        np.savez(handle, **part)


def _load_part(checkpoint: Path, index: int, chunk: Chunk) -> dict[str, np.ndarray] | None:
    """A kept block if it is there, complete and of this block's shape; else None (solve it)."""
    path = _part_path(checkpoint, index)
    if not path.is_file():
        return None
    shape = (len(chunk.tip_loads), len(chunk.chamber_values))
    try:
        with np.load(path, allow_pickle=False) as stored:
            part = {name: stored[name] for name in PART_FIELDS}
    except (OSError, ValueError, KeyError, EOFError):
        return None
    grid_ok = all(part[name].shape[:2] == shape for name in PART_FIELDS[:6])
    column_ok = all(part[name].shape == shape[1:] for name in PART_FIELDS[6:])
    return part if grid_ok and column_ok else None


#: What a solved block holds (see :func:`solve_chunk`): six arrays on (Fe, Fc, ...), two on Fc.
PART_FIELDS = (
    "centerline",
    "status",
    "iterations",
    "residual",
    "unstable_modes",
    "stability_margin",
    "critical_Fe",
    "critical_kind",
)


def workspace_contents(
    config: Config, solved: dict[str, np.ndarray], elapsed: float
) -> Contents:
    """Assemble workspace.nc's contents (schema in docs/CONTRACTS.md) from the solved arrays
    on the study's axes (:func:`_study_arrays`)."""
    axes = study_axes(config)
    grid = tuple(a.name for a in axes)
    path_dims = tuple(a.name for a in axes if a.role != "load")
    robot_dims = tuple(a.name for a in axes if a.role == "robot")
    robot_shape = tuple(len(a.values) for a in axes if a.role == "robot")
    rods = [build_rod(robot) for _, robot in robots(config)]
    centerline = solved["centerline"]
    tip = centerline[..., -1, :]
    # the straight tip of each robot, broadcast over the grid (robot axes may sit anywhere)
    straight = np.array([r.reference_positions[-1] for r in rods]).reshape((*robot_shape, 3))
    straight = _on_grid(straight, robot_dims, grid)

    def var(data, long_name, units, dims=grid):
        return Field(dims, data, {"long_name": long_name, "units": units})

    data = {
        axis: var(tip[..., k], f"tip {axis} position (clamp at the origin)", "m")
        for k, axis in enumerate("xyz")
    }
    for k, axis in enumerate("xyz"):
        data[f"u{axis}"] = var(
            tip[..., k] - straight[..., k],
            f"tip {axis} displacement from the unloaded, unactuated tip",
            "m",
        )
    status = solved["status"]
    data["converged"] = var(
        (status == Status.CONVERGED).astype(np.int8), "1 if the case converged", "1"
    )
    data["status"] = Field(
        grid,
        status.astype(np.int8),
        {"long_name": "how the rod solve ended (rodsim.Status)", **flag_attributes()},
    )
    data["iterations"] = var(solved["iterations"].astype(np.int32), "Newton iterations", "1")
    data["residual"] = var(solved["residual"], "max-norm of the torque balance", "N m")
    data["centerline"] = var(centerline, "rod centreline nodes", "m", (*grid, "node", "xyz"))
    converged = status == Status.CONVERGED
    unstable = solved["unstable_modes"]
    data["stable"] = var(
        (converged & (unstable == 0)).astype(np.int8),
        "1 if the case converged to a stable equilibrium",
        "1",
    )
    data["unstable_modes"] = var(
        np.where(converged, unstable, -1).astype(np.int8),
        "negative eigenvalues of the tangent stiffness (-1 where not converged)",
        "1",
    )
    data["stability_margin"] = var(
        np.where(converged, solved["stability_margin"], np.nan),
        "lowest eigenvalue of the tangent stiffness per unit rotation and length, in units "
        "of EI/L^2 (pi^2/4 for an unloaded cantilever's bending; < 0 unstable)",
        "1",
    )
    chambers = [a for a in axes if a.role == "chamber"]
    where = "this Fc" if [a.name for a in chambers] == ["Fc"] else "this chamber state"
    data["critical_Fe"] = var(
        solved["critical_Fe"],
        f"first tip load along the path at {where} where stability is lost (NaN: none)",
        "N",
        path_dims,
    )
    data["critical_kind"] = Field(
        path_dims,
        solved["critical_kind"],
        {
            "long_name": "kind of that critical point",
            "flag_values": [0, 1, 2],
            "flag_meanings": "none bifurcation limit_point",
        },
    )
    coords = {
        a.name: Field((a.name,), a.values, {"long_name": a.long_name, "units": a.units})
        for a in axes
    }
    areas = np.array([r.modules[0].section.chamber_area for r in rods]).reshape(robot_shape)
    for a in chambers:
        coords.update(_converted_coordinate(a, areas, robot_dims, grid))
    coords["node"] = Field(
        ("node",), np.arange(centerline.shape[-2]), {"long_name": "node index from the clamp"}
    )
    coords["xyz"] = Field(("xyz",), np.array(["x", "y", "z"]))
    properties = [_robot_properties(r) for r in rods]
    attrs = {
        "title": config.title,
        "softreach_version": __version__,
        "config": config.to_json(),
    }
    for name, (value, units, long_name) in properties[0].items():
        if any(p[name][0] != value for p in properties):  # varies with a robot axis
            values = np.array([p[name][0] for p in properties]).reshape(robot_shape)
            data[name] = var(values, long_name, units, robot_dims)
        else:
            attrs[name] = value
    layouts = np.array([r.modules[0].section.chamber_positions.ravel() for r in rods])
    if np.any(layouts != layouts[0]):  # e.g. a study over robot.chambers.offset
        data["chamber_positions"] = var(
            layouts.reshape((*robot_shape, -1)), "chamber centres (d1, d2) in the section "
            "frame, chamber 1 first, flattened", "m", (*robot_dims, "chamber_coordinate")
        )
    else:
        attrs["chamber_positions"] = layouts[0].tolist()
    attrs.update(
        {
            "chamber_positions_note": "chamber centres (d1, d2) in the section frame, m, "
            "chamber 1 first, flattened",
            "solve_time": elapsed,
            "units_note": "SI units: m, N, Pa, kg, s",
            "loading_protocol": _protocol(chambers, robot_dims),
        }
    )
    if robot_dims:
        attrs["robot_axes"] = list(robot_dims)
    return Contents(data, coords, attrs)


def _robot_properties(rod) -> dict[str, tuple[object, str, str]]:
    """The properties of one robot recorded in workspace.nc: name -> (value, units, long_name).

    A global attribute when every robot of the study has the same value; else a data variable
    on the robot axes.
    """
    section = rod.modules[0].section
    return {
        "length": (rod.length, "m", "length of the robot"),
        "elements": (rod.elements, "1", "elements of the rod"),
        "constitutive": (rod.constitutive, "", "constitutive law"),
        "actuation": (rod.actuation, "", "actuation law"),
        "bending_stiffness": (float(section.bend_twist[0]), "N m2", "bending stiffness EI"),
        "torsion_stiffness": (float(section.bend_twist[2]), "N m2", "torsion stiffness GJ"),
        "axial_stiffness": (float(section.shear_stretch[2]), "N", "axial stiffness EA"),
        "shear_stiffness": (float(section.shear_stretch[0]), "N", "shear stiffness"),
        "linear_density": (float(section.linear_density), "kg m-1", "mass per unit length"),
        "chamber_area": (float(section.chamber_area), "m2", "bore area of one chamber"),
        "chamber_offset": (
            float(np.linalg.norm(section.chamber_positions[0])),
            "m",
            "chamber axis to robot axis",
        ),
        "bending_gain": (section.bending_gain, "1", "actuation gain on the chamber moment"),
        "axial_gain": (section.axial_gain, "1", "actuation gain on the chamber stretch force"),
    }


def _on_grid(array: np.ndarray, dims: tuple[str, ...], grid: tuple[str, ...]) -> np.ndarray:
    """An array on ``dims`` (+ trailing dims) broadcast to the grid's dims in their order."""
    lead = len(dims)
    order = sorted(range(lead), key=lambda k: grid.index(dims[k]))
    moved = array.transpose([*order, *range(lead, array.ndim)])
    shape = [1] * len(grid)
    for k in order:
        shape[grid.index(dims[k])] = array.shape[k]
    return moved.reshape((*shape, *array.shape[lead:]))


def _converted_coordinate(axis, areas, robot_dims, grid) -> dict[str, Field]:
    """The other unit of a chamber axis, p = F / A: the study's ``chamber_pressure`` for
    ``Fc``, ``pressure<k>`` for ``Fc<k>``, ``Fc<k>``... force for ``pressure<k>``."""
    number, kind = axis.chamber
    if kind == "force":
        name = "chamber_pressure" if axis.name == "Fc" else f"pressure{number}"
        meaning = f"pressure of chamber {number}, {axis.name} / chamber_area"
        units = "Pa"
    else:
        name, meaning, units = f"force{number}", f"force of chamber {number}, p * chamber_area", "N"
    area_dims = tuple(d for d in grid if d in robot_dims)
    if len({float(a) for a in np.ravel(areas)}) <= 1:
        area = float(np.ravel(areas)[0])
        values = chamber_pressure(axis.values, area) if kind == "force" else axis.values * area
        return {name: Field((axis.name,), values, {"long_name": meaning, "units": units})}
    order = [robot_dims.index(d) for d in area_dims]
    area = np.transpose(areas, order)[..., None]
    values = chamber_pressure(axis.values, area) if kind == "force" else axis.values * area
    return {name: Field((*area_dims, axis.name), values, {"long_name": meaning, "units": units})}


def _protocol(chambers, robot_dims) -> str:
    """The loading protocol in one sentence (workspace.nc's ``loading_protocol``)."""
    if [a.name for a in chambers] == ["Fc"] and not robot_dims:
        return (
            "quasi-static from the unloaded straight rod: Fc raised at Fe = 0 through the "
            "grid's Fc values, then Fe raised from 0 through the grid's Fe values at that Fc; "
            "on loss of stability the path continues on a stable branch"
        )
    names = ", ".join(a.name for a in chambers) or "no chamber"
    robots_part = f" for each robot ({', '.join(robot_dims)}) on its own" if robot_dims else ""
    return (
        f"quasi-static from the unloaded straight rod{robots_part}: the chambers ({names}) "
        "pressurised at Fe = 0 along a snake path through their grid (each state a neighbour "
        "of the last), then Fe raised from 0 through the grid's Fe values at each chamber "
        "state; on loss of stability the path continues on a stable branch"
    )
