"""The sweep stage: a config in, the workspace (``workspace.nc``) out."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import xarray as xr

from pipelines.config import Config, config_from_json
from pipelines.executor import executor_for
from pipelines.model import build_rod, chamber_pressure, load_family, solver_settings
from pipelines.progress import progress_map
from pipelines.version import __version__
from rodsim import Status, snake_order, solve_path
from rodsim.status import flag_attributes

# Below this many cases a sweep takes well under a second in one process, less than starting a
# process pool would cost, so it runs inline unless [execution] workers says otherwise.
INLINE_BELOW = 5000


@dataclass(frozen=True)
class Chunk:
    """A block of Fe rows, solved as one warm-started snake path (a picklable task)."""

    config_json: str
    tip_loads: np.ndarray  # N, the block's Fe values
    chamber_forces: np.ndarray  # N, all Fc values


def solve_chunk(chunk: Chunk) -> dict[str, np.ndarray]:
    """Solve one block of the grid; arrays shaped (Fe, Fc, ...) in grid order."""
    config = config_from_json(chunk.config_json)
    rod = build_rod(config)
    family = load_family(config, rod)
    shape = (len(chunk.tip_loads), len(chunk.chamber_forces))
    grid = np.array(np.meshgrid(chunk.tip_loads, chunk.chamber_forces, indexing="ij"))
    cases = grid.reshape(2, -1).T
    order = snake_order(shape)
    result = solve_path(rod, family, cases[order], settings=solver_settings(config))
    back = np.argsort(order)
    return {
        "centerline": result.positions[back].reshape(*shape, -1, 3),
        "status": result.status[back].reshape(shape),
        "iterations": result.iterations[back].reshape(shape),
        "residual": result.residual[back].reshape(shape),
    }


def run_sweep(
    config: Config, scheduler: str | None = None, show_progress: bool = True
) -> xr.Dataset:
    """Solve the ``[sweep]`` grid of ``config`` and return it as a self-describing Dataset.

    The grid is split into blocks of ``[execution] chunk_rows`` Fe rows; each block is one task
    (run inline, in a process pool or on a Dask cluster: the blocks, and so the results, are
    the same everywhere).
    """
    tip_loads = config.sweep.Fe.grid()
    chamber_forces = config.sweep.Fc.grid()
    rows = config.execution.chunk_rows
    chunks = [
        Chunk(config.to_json(), tip_loads[i : i + rows], chamber_forces)
        for i in range(0, len(tip_loads), rows)
    ]
    workers = config.execution.workers
    if workers is None and len(tip_loads) * len(chamber_forces) < INLINE_BELOW:
        workers = 1
    start = time.perf_counter()
    with executor_for(len(chunks), scheduler or config.execution.scheduler, workers) as ex:
        parts = progress_map(ex, solve_chunk, chunks, "sweep", show_progress)
    elapsed = time.perf_counter() - start
    merged = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return workspace_dataset(config, tip_loads, chamber_forces, merged, elapsed)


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
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
