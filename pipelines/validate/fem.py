"""The FEM solves of a validation: each point warm-started from the previous converged one,
kept as a record the moment it is done (a killed stage resumes from the records), one chain of
points per task when the points are a map cut into chains."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import femcheck.point
from femcheck.point import Loads
from femcheck.solver import mkl_threads
from pipelines.config import config_from_json
from pipelines.execution.executor import executor_for
from pipelines.execution.progress import PointProgress
from pipelines.files.keys import RECORD_FORMAT
from pipelines.files.meshcache import study_mesh
from pipelines.files.names import FEM_DIR
from pipelines.files.records import RecordFolder
from pipelines.files.vtu import write_vtu
from pipelines.validate.module import fem_geometry, fem_material
from pipelines.validate.points import chamber_pressures_at, solve_order


@dataclass
class PointSolution:
    """What validation.nc records of one point's FEM solve (NaN tips where it did not
    converge; ``reason`` says why)."""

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


class PointRecords:
    """The per-point records of one validation, ``point_<k>.npz`` in a :class:`RecordFolder`.

    A record holds every :class:`PointSolution` field and, for a converged point, the free
    unknowns and the loads it reached (what the next point warm-starts from), plus the key and
    the point's (Fe, Fc) so that a record of another validation is never taken. No pickles.
    """

    def __init__(self, folder: Path, key: str, points: np.ndarray, out_dir: Path) -> None:
        self.records = RecordFolder(folder, "point_", digits=2)
        self.folder, self.key, self.points, self.out_dir = folder, key, points, out_dir

    def path(self, k: int) -> Path:
        """The record file of point ``k``."""
        return self.records.path(k)

    def save(self, k: int, solution: PointSolution, result=None) -> None:
        """Keep point ``k``'s solution (and, converged, the state ``result`` reached)."""
        arrays = {
            "format": np.int64(RECORD_FORMAT["validate"]), "key": np.str_(self.key),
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
        self.records.save(k, arrays)

    def load(self, k: int, n_dofs: int):
        """``(solution, start)`` of point ``k`` from its record, or None when there is no
        whole, matching record; ``start`` is ``(state, loads)`` for a converged point, else
        None."""
        fields = self.records.load(k)
        if fields is None:
            return None
        try:
            if (int(fields["format"]) != RECORD_FORMAT["validate"] or str(fields["key"]) != self.key
                    or int(fields["index"]) != k
                    or not np.array_equal(fields["point"], self.points[k])):
                return None
            solution = PointSolution(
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


def solve_points(config, geometry, mesh, points, out_dir: Path,
                  records: PointRecords | None = None,
                  progress: PointProgress | None = None,
                  order: list[int] | Callable[[list[PointSolution]], Iterator[int]] | None = None
                  ) -> tuple[list[PointSolution], str, object]:
    """Solve (or reuse) the points of ``order`` (default: all, :func:`solve_order`; a callable
    is given the solutions as they fill in and yields each next point, as the adaptive
    choice does), each warm-started from the previous converged one; the solutions (NaN for
    points not in ``order``), the linear solver's name and the FEM problem (None when it could
    not be set up)."""
    direction = np.asarray(config.load.direction, dtype=float)
    direction /= np.linalg.norm(direction)
    nan3 = np.full(3, np.nan)
    solutions = [PointSolution(nan3, nan3) for _ in points]
    try:
        problem = femcheck.point.FEMProblem(mesh, geometry, fem_material(config, geometry),
                                            linear_solver=config.fem.linear_solver)
    except (ValueError, RuntimeError, ArithmeticError) as error:
        for solution in solutions:
            solution.reason = f"FEM set-up failed: {error}"
        print(f"validate: FEM set-up failed: {error}")
        return solutions, config.fem.linear_solver, None
    start = None  # (state, loads) of the previous converged point
    sequence = (solve_order(points) if order is None
                else order(solutions) if callable(order) else order)
    for k in sequence:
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
            solutions[k] = PointSolution(nan3, nan3, problem.n_dofs,
                                     wall_time=time.perf_counter() - begin,
                                     reason=f"{type(error).__name__}: {error}")
            print(f"validate: point {k} (Fe = {tip_load} N, Fc = {chamber_force} N) failed: "
                  f"{solutions[k].reason}")
            if records is not None:
                records.save(k, solutions[k])
            if progress is not None:
                progress.finish_point()
            continue
        solution = PointSolution(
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
    records: PointRecords | None
    points: np.ndarray
    order: list[int]
    half: bool


def _solve_chain(chain: _Chain) -> tuple[list[tuple[int, PointSolution]], str]:
    """Solve one chain in this process (or a worker): its own mesh (from the cache) and
    problem, warm starts along the chain; the chain's ``(index, solution)`` pairs and the
    linear solver's name."""
    config = config_from_json(chain.config_json)
    out_dir = Path(chain.out_dir)
    geometry = fem_geometry(config)
    mesh = study_mesh(config.fem, geometry, half=chain.half, out_dir=out_dir)
    with mkl_threads(config.fem.solver_threads):
        solutions, name, _ = solve_points(config, geometry, mesh, chain.points, out_dir,
                                           chain.records, None, chain.order)
    return [(k, solutions[k]) for k in chain.order], name


def solve_in_chains(config, geometry, mesh, points, out_dir: Path, records: PointRecords | None,
                  chains: list[list[int]]) -> tuple[list[PointSolution], str, object]:
    """The chains as independent tasks (a local pool or Dask, ``[execution]``); the
    solutions, the linear solver's name and, for the identification, a problem of this
    process (None when it cannot be set up)."""
    nan3 = np.full(3, np.nan)
    solutions = [PointSolution(nan3, nan3) for _ in points]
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


def _write_vtu(result, out_dir: Path, index: int) -> str:
    """The point's deformed mesh as ``fem/point_XX.vtu`` in the run folder; its relative path."""
    relative = Path(FEM_DIR) / f"point_{index:02d}.vtu"
    write_vtu(result.to_meshio(), out_dir / relative)
    return relative.as_posix()
