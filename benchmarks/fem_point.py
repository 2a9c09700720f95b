"""Speed of the femcheck point solve on the default module (mesh convergence:
``benchmarks/fem_mesh_convergence.py``).

Usage::

    python benchmarks/fem_point.py                 # one point (Fe = 6 N, Fc = 10 N), default mesh
    python benchmarks/fem_point.py --five          # the five default points, warm-started
    python benchmarks/fem_point.py --solvers       # one tangent: PARDISO vs SuperLU
    python benchmarks/fem_point.py --solvers pardiso --walls 0.0015 --corners 0.00075
    python benchmarks/fem_point.py --five --walls 0.0021213 --corners 0.0010607   # refined

Prints DOFs, set-up, assembly and solve time per Newton iteration, iterations, load steps, wall
time and peak memory (resident set, from ``getrusage``). Half model (the default loads act in
the x-z plane); geometry, silicone, rings, hoop fibres and the Fc -> pressure conversion all come
from the embedded default config (``pipelines/default.toml``) through ``pipelines.validate.stage``.
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

from femcheck import FEMProblem, ModuleGeometry, build_mesh, solve_point
from femcheck.solver import PardisoSolver, SuperLUSolver
from pipelines.config import default_config
from pipelines.validate.module import fem_geometry, fem_material
from pipelines.validate.points import chamber_pressures_at

CONFIG = default_config()
DEFAULT_MESH_SIZE = CONFIG.fem.mesh_size
"""Default element size [m], ``[fem] mesh_size`` (chosen from the convergence study, see
docs/femcheck.md)."""

FIVE_POINTS = [(0.0, 0.0), (6.0, 0.0), (3.0, 5.0), (0.0, 10.0), (6.0, 10.0)]  # (Fe, Fc) [N]


def peak_memory_gb() -> float:
    """Peak resident memory of this process [GB]."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2


def build(h: float, geometry: ModuleGeometry, walls: float | None = None,
          corners: float | None = None) -> FEMProblem:
    """The default module's half-model problem at size h, chamber walls and re-entrant edges
    at ``walls`` and ``corners`` [m] (None: h)."""
    t0 = time.perf_counter()
    mesh = build_mesh(geometry, h, half=True, chamber_h=walls, corner_h=corners)
    t_mesh = time.perf_counter() - t0
    problem = FEMProblem(mesh, geometry, fem_material(CONFIG, geometry))
    refined = [f"{name} {size * 1e3:.3f} mm" for name, size in (("walls", walls),
                                                                  ("edges", corners)) if size]
    sizes = f" ({', '.join(refined)})" if refined else ""
    print(f"h = {h * 1e3:.2f} mm{sizes}: {mesh.t.shape[1]} tets, {problem.n_dofs} DOFs, "
          f"mesh {t_mesh:.1f} s, set-up {problem.setup_time:.1f} s, nnz {problem.K.nnz}")
    return problem


def pressures(Fc: float) -> list[float]:
    """Chamber pressures [Pa] at chamber force ``Fc`` [N] on chamber 1."""
    return chamber_pressures_at(CONFIG, Fc)


def report(label: str, res) -> None:
    u = res.tip_displacement
    print(f"{label}: converged={res.converged} load_fraction={res.load_fraction:.4f} "
          f"tip u = ({u[0] * 1e3:.3f}, {u[1] * 1e3:.3f}, {u[2] * 1e3:.3f}) mm, "
          f"iterations={res.newton_iterations}, load steps={res.load_steps}, "
          f"assembly/it={res.assembly_time_per_iteration:.3f} s, "
          f"solve/it={res.solve_time_per_iteration:.3f} s, wall={res.wall_time:.1f} s, "
          f"max stretch={res.principal_stretch[:, 0].max():.3f}"
          + (f", reason: {res.reason}" if res.reason else ""))


def one_point(h: float, geometry: ModuleGeometry, walls: float | None = None,
              corners: float | None = None, Fe: float = 6.0, Fc: float = 10.0):
    t0 = time.perf_counter()
    problem = build(h, geometry, walls, corners)
    res = solve_point(problem=problem, tip_force=(0, 0, -Fe), chamber_pressures=pressures(Fc))
    report(f"Fe = {Fe} N, Fc = {Fc} N", res)
    print(f"total wall (mesh + set-up + solve) {time.perf_counter() - t0:.1f} s, "
          f"peak memory {peak_memory_gb():.2f} GB, "
          f"PARDISO general-mode fallbacks {getattr(problem.solver, 'fallbacks', 0)}")
    return res


def five_points(h: float, geometry: ModuleGeometry, walls: float | None = None,
                corners: float | None = None) -> None:
    t0 = time.perf_counter()
    problem = build(h, geometry, walls, corners)
    previous = None
    for Fe, Fc in FIVE_POINTS:
        res = solve_point(problem=problem, previous=previous, tip_force=(0, 0, -Fe),
                          chamber_pressures=pressures(Fc))
        report(f"Fe = {Fe} N, Fc = {Fc} N", res)
        previous = res if res.converged else None
    print(f"five points: total wall {time.perf_counter() - t0:.1f} s, "
          f"peak memory {peak_memory_gb():.2f} GB, "
          f"PARDISO general-mode fallbacks {getattr(problem.solver, 'fallbacks', 0)}")


def solvers(h: float, geometry: ModuleGeometry, names: list[str], walls: float | None = None,
            corners: float | None = None) -> None:
    problem = build(h, geometry, walls, corners)
    loads = problem.make_loads((0, 0, -6.0), chamber_pressures=pressures(10.0))
    R, K, _, _ = problem.evaluate(np.zeros(problem.n_dofs), loads)
    t0 = time.perf_counter()
    problem.evaluate(np.zeros(problem.n_dofs), loads)
    print(f"assembly (residual + tangent) {time.perf_counter() - t0:.3f} s, "
          f"peak memory so far {peak_memory_gb():.2f} GB")
    chosen = {"pardiso": (PardisoSolver, 2), "superlu": (SuperLUSolver, 1)}
    for make, repeats in (chosen[name] for name in names):
        solver = make()
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            x = solver.solve(K, -R)
            times.append(time.perf_counter() - t0)
        rel = np.linalg.norm(K @ x + R) / np.linalg.norm(R)
        again = f", repeat (ordering reused) {times[1]:.2f} s" if repeats > 1 else ""
        print(f"{solver.name}: first solve {times[0]:.2f} s{again}, relative residual {rel:.1e}, "
              f"peak memory so far {peak_memory_gb():.2f} GB", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--h", type=float, default=DEFAULT_MESH_SIZE, help="element size [m]")
    parser.add_argument("--five", action="store_true")
    parser.add_argument("--solvers", nargs="*", choices=("pardiso", "superlu"),
                        help="time one tangent's solve (default: both solvers)")
    parser.add_argument("--walls", type=float, help="chamber-wall element size [m]")
    parser.add_argument("--corners", type=float, help="re-entrant-edge element size [m]")
    args = parser.parse_args()
    geometry = fem_geometry(CONFIG)
    if args.solvers is not None:
        solvers(args.h, geometry, args.solvers or ["pardiso", "superlu"], args.walls,
                args.corners)
    elif args.five:
        five_points(args.h, geometry, args.walls, args.corners)
    else:
        one_point(args.h, geometry, args.walls, args.corners)


if __name__ == "__main__":
    main()
