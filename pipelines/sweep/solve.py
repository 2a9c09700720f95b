"""The sweep: a study cut into tasks of load paths, solved anywhere, laid out on its axes."""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from pipelines.config import Config, config_from_json
from pipelines.config.axes import axes_of, chamber_grid, robots, study_axes
from pipelines.errors import Interrupted
from pipelines.execution.executor import check_stop, executor_for, graceful_interrupts
from pipelines.execution.progress import progress_unordered
from pipelines.files.netcdf import Contents
from pipelines.files.records import RecordFolder
from pipelines.model import build_rod, load_paths, pressurise, solver_settings, study_family
from pipelines.sweep.check import check_fields
from pipelines.sweep.workspace import workspace_contents
from rodsim import CriticalKind, LoadFamily, Rod, Solution

if TYPE_CHECKING:
    import xarray as xr

# Below this many cases a sweep takes under half a second in one process (about 20 us a
# certified case), less than starting a process pool costs (each worker imports the packages and
# loads the compiled kernels: about a second; measured even at 15,600 cases, a 193 x 321 grid
# gains 3 % from two workers), so it runs inline unless [execution] workers says otherwise.
INLINE_BELOW = 20000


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


def chamber_shape(config: Config) -> tuple[int, ...]:
    """The shape of the grid of the chamber axes (the snake path of :func:`pressurise` runs
    through it)."""
    return tuple(len(a.values) for a in axes_of(config, "chamber"))


@functools.lru_cache(maxsize=4)
def _robot(config_json: str) -> tuple[Config, Rod, LoadFamily]:
    """A task's robot from its config text, set up once per process (tasks of one robot
    share it; a pure function of the text)."""
    config = config_from_json(config_json)
    rod = build_rod(config)
    return config, rod, study_family(config, rod)


def solve_chunk(chunk: Chunk) -> dict[str, np.ndarray]:
    """Solve one block of load paths; arrays shaped (Fe, paths, ...).

    The loading protocol (:func:`pipelines.model.pressurise`, then
    :func:`pipelines.model.load_paths`): pressurise the unloaded robot to each chamber state,
    then raise the tip load from 0 through the Fe values. Each path depends only on its own
    chamber state, so the result does not depend on how the grid was cut into blocks.
    """
    config, rod, family = _robot(chunk.config_json)
    settings = solver_settings(config)
    starts = chunk.starts
    if starts is None:
        starts = pressurise(rod, family, chunk.chamber_values, settings=settings,
                            grid_shape=chamber_shape(config))
    check_stop()
    columns = load_paths(rod, family, chunk.chamber_values, chunk.tip_loads, starts,
                         settings=settings, tip_only=not config.sweep.centerline)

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
        "stability_test": stacked("stability_test"),
        "conjugate_margin": stacked("conjugate_margin"),
        "critical_Fe": critical[:, 0],
        "critical_kind": critical[:, 1].astype(np.int8),
    }


def _first_critical(path: Solution) -> tuple[float, int]:
    """Tip load [N] and kind (:class:`rodsim.CriticalKind`) of the first critical point along a
    path in Fe (NaN and ``NONE`` if there is none)."""
    crossed = np.flatnonzero(path.critical_kind != CriticalKind.NONE)
    if not crossed.size:
        return math.nan, int(CriticalKind.NONE)
    k = crossed[0]
    return float(path.critical_values[k, 0]), int(path.critical_kind[k])


def run_sweep(
    config: Config,
    *,
    scheduler: str | None = None,
    show_progress: bool = True,
    records: RecordFolder | None = None,
) -> xr.Dataset:
    """Solve the ``[sweep]`` grid of ``config`` and return it as a self-describing Dataset.

    Every robot of the study (each combination of its robot axes,
    :func:`pipelines.config.robots`) follows the study's loading protocol from its unloaded,
    straight rod (:mod:`pipelines.model`): pressurise first (the chamber states reached along
    a snake path through the chamber axes' grid at Fe = 0; for the study's one axis Fc, in
    increasing order), then load (Fe from 0 at that chamber state, through the grid's Fe
    values). Along each path every state's stability is checked; where it is lost, the
    critical load is located and the path continues on a stable branch
    (:func:`rodsim.solve_path`). The pressurised states are computed once; the load paths are
    split into blocks of ``[execution] chunk_paths`` chamber states, one task each (inline, in
    a process pool or on a Dask cluster). Each path depends only on its chamber state, so the
    results do not depend on the blocks or where they ran.

    Parameters
    ----------
    config : Config
        The study: ``[robot]``, ``[load]``, ``[sweep]``, ``[solver]`` decide the results,
        ``[execution]`` where they are computed.
    scheduler : str, optional
        A Dask scheduler address (``tcp://host:8786``); else ``[execution] scheduler``, else
        local processes or inline.
    show_progress : bool
        A progress bar on a terminal.
    records : RecordFolder, optional
        Where each block is kept the moment it is solved; blocks already kept there are not
        solved again, so a sweep that was killed resumes where it stopped, with the same
        result (:func:`pipelines.stages.sweep_stage` passes one owned by these inputs).

    Returns
    -------
    xarray.Dataset
        The ``workspace.nc`` content (schema in ``docs/CONTRACTS.md``): tip positions and
        displacements [m], status, stability and centrelines on the study's axes.

    Raises
    ------
    pipelines.errors.Interrupted
        Ctrl-C or SIGTERM; it says which blocks were kept.

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> study = parse_config({"sweep": {"Fe": {"values": [0.0, 3.0]}, "Fc": {"values": [5.0]}}})
    >>> workspace = run_sweep(study, show_progress=False)
    >>> np.round(workspace.ux.values * 1e3, 2).tolist()   # mm, at Fc = 5 N
    [[22.01], [10.74]]
    """
    return sweep_contents(config, scheduler=scheduler, show_progress=show_progress,
                          records=records).to_dataset()


def _chunks(config: Config) -> tuple[list[Chunk], list[int]]:
    """The study's tasks, and the robot (index in :func:`pipelines.config.robots`) of each:
    every robot pressurised once here, its load paths cut into blocks of
    ``[execution] chunk_paths``."""
    tip_loads = axes_of(config, "load")[0].values
    size = config.execution.chunk_paths
    chunks, owners = [], []
    for r, (_, robot) in enumerate(robots(config)):
        rod = build_rod(robot)
        chamber_values = chamber_grid(robot)
        pressurised = pressurise(rod, study_family(robot, rod), chamber_values,
                                 settings=solver_settings(robot),
                                 grid_shape=chamber_shape(robot))
        for j in range(0, len(chamber_values), size):
            chunks.append(
                Chunk(robot.to_json(), tip_loads, chamber_values[j : j + size],
                      pressurised[j : j + size])
            )
            owners.append(r)
    return chunks, owners


def sweep_contents(
    config: Config,
    *,
    scheduler: str | None = None,
    show_progress: bool = True,
    records: RecordFolder | None = None,
) -> Contents:
    """:func:`run_sweep`'s workspace as plain arrays, to be written as ``workspace.nc``
    without loading xarray (:func:`pipelines.files.netcdf.write_netcdf`)."""
    start = time.perf_counter()
    chunks, owners = _chunks(config)
    parts: list[dict[str, np.ndarray] | None] = [
        _kept_part(records, k, chunk) if records else None for k, chunk in enumerate(chunks)
    ]
    todo = [k for k, part in enumerate(parts) if part is None]
    if len(todo) < len(chunks):
        print(f"sweep: {len(chunks) - len(todo)} of {len(chunks)} tasks kept by an earlier, "
              f"stopped run of these inputs; solving the other {len(todo)}", flush=True)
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
                if records:
                    records.save(todo[index], part)
    except KeyboardInterrupt:
        done = sum(part is not None for part in parts)
        kept = (
            f"{done} of {len(chunks)} sweep tasks are kept in {records.folder}; the same "
            "command resumes from them"
            if records
            else "nothing was kept (an in-memory sweep)"
        )
        raise Interrupted(kept) from None
    solved = _study_arrays(config, parts, owners)
    checks = check_fields(config)  # a fraction of the grid's time (each its own load path)
    contents = workspace_contents(config, solved, time.perf_counter() - start)
    return Contents({**contents.data_vars, **checks}, contents.coords, contents.attrs)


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


def _kept_part(records: RecordFolder, index: int, chunk: Chunk) -> dict[str, np.ndarray] | None:
    """A kept block if it is there, complete and of this block's shape; else None (solve it)."""
    stored = records.load(index)
    if stored is None or any(name not in stored for name in PART_FIELDS):
        return None
    part = {name: stored[name] for name in PART_FIELDS}
    shape = (len(chunk.tip_loads), len(chunk.chamber_values))
    grid_ok = all(part[name].shape[:2] == shape for name in PART_FIELDS[:8])
    column_ok = all(part[name].shape == shape[1:] for name in PART_FIELDS[8:])
    return part if grid_ok and column_ok else None


#: What a solved block holds (see :func:`solve_chunk`): eight arrays on (Fe, Fc, ...) (the
#: centreline, or the tip alone without ``[sweep] centerline``, first), two on Fc.
PART_FIELDS = (
    "centerline",
    "status",
    "iterations",
    "residual",
    "unstable_modes",
    "stability_margin",
    "stability_test",
    "conjugate_margin",
    "critical_Fe",
    "critical_kind",
)
