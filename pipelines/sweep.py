"""The sweep stage: a config in, the workspace (``workspace.nc``) out."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from pipelines.atomic import atomic_path
from pipelines.config import Config, config_from_json
from pipelines.errors import Interrupted
from pipelines.executor import check_stop, executor_for, graceful_interrupts
from pipelines.model import build_rod, chamber_pressure, load_family, solver_settings
from pipelines.progress import progress_unordered
from pipelines.version import __version__
from rodsim import Solution, Status, solve_path
from rodsim.status import flag_attributes

# Below this many cases a sweep takes well under a second in one process, less than starting a
# process pool would cost, so it runs inline unless [execution] workers says otherwise.
INLINE_BELOW = 5000


@dataclass(frozen=True)
class Chunk:
    """A block of load paths, one per chamber force, each loaded in Fe (a picklable task).

    ``starts`` holds the pressurised, unloaded states (Fe = 0) at ``chamber_forces``, as
    :func:`pressurise` gives them; without it the block pressurises itself.
    """

    config_json: str
    tip_loads: np.ndarray  # N, all Fe values of the grid
    chamber_forces: np.ndarray  # N, the block's Fc values
    starts: Solution | None = None


def pressurise(config: Config, chamber_forces: np.ndarray) -> Solution:
    """The unloaded robot pressurised quasi-statically through ``chamber_forces`` [N] in
    increasing order, from the straight rod: the first half of the loading protocol."""
    rod = build_rod(config)
    values = np.column_stack([np.zeros(len(chamber_forces)), chamber_forces])
    return solve_path(rod, load_family(config, rod), values, settings=solver_settings(config))


def solve_chunk(chunk: Chunk) -> dict[str, np.ndarray]:
    """Solve one block of load paths; arrays shaped (Fe, Fc, ...) in grid order.

    The loading protocol: pressurise the unloaded robot to Fc, then raise the tip load from 0
    through the Fe values (see :func:`run_sweep`). Each path depends only on its own Fc, so the
    result does not depend on how the grid was cut into blocks.
    """
    config = config_from_json(chunk.config_json)
    rod = build_rod(config)
    family = load_family(config, rod)
    settings = solver_settings(config)
    starts = chunk.starts if chunk.starts is not None else pressurise(config, chunk.chamber_forces)
    columns = []
    for j, chamber_force in enumerate(chunk.chamber_forces):
        check_stop()
        values = np.column_stack([chunk.tip_loads, np.full(len(chunk.tip_loads), chamber_force)])
        start = starts[j]
        columns.append(
            solve_path(
                rod, family, values, settings=settings, start=start if start.stable else None
            )
        )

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

    The state at (Fe, Fc) is the one reached quasi-statically from the unloaded, straight rod
    by pressurising first (Fc from 0 at Fe = 0, through the grid's Fc values) and then loading
    (Fe from 0 at that Fc, through the grid's Fe values), as the study does. Along each path
    every state's stability is checked; where it is lost, the critical load is located and the
    path continues on a stable branch (:func:`rodsim.solve_path`). The pressurised states are
    computed once; the load paths are split into blocks of ``[execution] chunk_paths`` Fc
    values, one task each (inline, in a process pool or on a Dask cluster). Each path depends
    only on its Fc, so the results do not depend on the blocks or where they ran.

    With ``checkpoint`` (a folder owned by this stage and these inputs), each block is kept
    there the moment it is solved and blocks already kept are not solved again: a sweep that
    was killed resumes where it stopped, with the same result.
    """
    tip_loads = config.sweep.Fe.grid()
    chamber_forces = config.sweep.Fc.grid()
    size = config.execution.chunk_paths
    start = time.perf_counter()
    pressurised = pressurise(config, chamber_forces)
    chunks = [
        Chunk(
            config.to_json(),
            tip_loads,
            chamber_forces[j : j + size],
            pressurised[j : j + size],
        )
        for j in range(0, len(chamber_forces), size)
    ]
    parts: list[dict[str, np.ndarray] | None] = [
        _load_part(checkpoint, k, chunk) if checkpoint else None for k, chunk in enumerate(chunks)
    ]
    todo = [k for k, part in enumerate(parts) if part is None]
    workers = config.execution.workers
    if workers is None and len(tip_loads) * len(chamber_forces) < INLINE_BELOW:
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
    merged = {
        k: np.concatenate([p[k] for p in parts], axis=1 if parts[0][k].ndim > 1 else 0)
        for k in parts[0]
    }
    return workspace_dataset(config, tip_loads, chamber_forces, merged, elapsed)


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
    shape = (len(chunk.tip_loads), len(chunk.chamber_forces))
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


def workspace_dataset(
    config: Config,
    tip_loads: np.ndarray,
    chamber_forces: np.ndarray,
    solved: dict[str, np.ndarray],
    elapsed: float,
) -> xr.Dataset:
    """Assemble workspace.nc's Dataset (schema in the README) from solved arrays."""
    rod = build_rod(config)
    centerline = solved["centerline"]
    tip = centerline[:, :, -1, :]
    straight_tip = rod.reference_positions[-1]
    section = rod.modules[0].section
    grid = ("Fe", "Fc")

    def var(data, long_name, units, dims=grid):
        return xr.Variable(dims, data, {"long_name": long_name, "units": units})

    data = {
        axis: var(tip[..., k], f"tip {axis} position (clamp at the origin)", "m")
        for k, axis in enumerate("xyz")
    }
    for k, axis in enumerate("xyz"):
        data[f"u{axis}"] = var(
            tip[..., k] - straight_tip[k],
            f"tip {axis} displacement from the unloaded, unactuated tip",
            "m",
        )
    status = solved["status"]
    data["converged"] = var(
        (status == Status.CONVERGED).astype(np.int8), "1 if the case converged", "1"
    )
    data["status"] = xr.Variable(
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
    data["critical_Fe"] = var(
        solved["critical_Fe"],
        "first tip load along the path at this Fc where stability is lost (NaN: none)",
        "N",
        ("Fc",),
    )
    data["critical_kind"] = xr.Variable(
        ("Fc",),
        solved["critical_kind"],
        {
            "long_name": "kind of that critical point",
            "flag_values": [0, 1, 2],
            "flag_meanings": "none bifurcation limit_point",
        },
    )
    coords = {
        "Fe": ("Fe", tip_loads, {"long_name": "tip load along [load] direction", "units": "N"}),
        "Fc": ("Fc", chamber_forces, {"long_name": "force of chamber 1", "units": "N"}),
        "chamber_pressure": (
            "Fc",
            chamber_pressure(chamber_forces, section.chamber_area),
            {"long_name": "pressure of chamber 1, Fc / chamber_area", "units": "Pa"},
        ),
        "node": (
            "node",
            np.arange(centerline.shape[2]),
            {"long_name": "node index from the clamp"},
        ),
        "xyz": ("xyz", ["x", "y", "z"]),
    }
    attrs = {
        "title": config.title,
        "softreach_version": __version__,
        "config": config.to_json(),
        "length": rod.length,
        "elements": rod.elements,
        "constitutive": rod.constitutive,
        "actuation": rod.actuation,
        "bending_stiffness": float(section.bend_twist[0]),
        "torsion_stiffness": float(section.bend_twist[2]),
        "axial_stiffness": float(section.shear_stretch[2]),
        "shear_stiffness": float(section.shear_stretch[0]),
        "linear_density": float(section.linear_density),
        "chamber_area": float(section.chamber_area),
        "chamber_offset": float(np.linalg.norm(section.chamber_positions[0])),
        "chamber_positions": section.chamber_positions.ravel().tolist(),
        "chamber_positions_note": "chamber centres (d1, d2) in the section frame, m, chamber 1 "
        "first, flattened",
        "solve_time": elapsed,
        "units_note": "SI units: m, N, Pa, kg, s",
        "loading_protocol": "quasi-static from the unloaded straight rod: Fc raised at Fe = 0 "
        "through the grid's Fc values, then Fe raised from 0 through the grid's Fe values at "
        "that Fc; on loss of stability the path continues on a stable branch",
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
