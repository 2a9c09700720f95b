"""The femcheck point solve of this tree against a git revision's, side by side in one run.

Usage::

    python benchmarks/fem_compare.py                       # (6, 10) N at 5 mm, HEAD vs tree
    python benchmarks/fem_compare.py --h 0.003 --five      # the five default points, warm-started
    python benchmarks/fem_compare.py --rev 945a5e1 --solvers pardiso superlu --repeats 2

Each variant runs in its own process (the revision from ``git archive`` in a temporary folder,
this tree from its own folder), alternating so that the shared machine's load falls on both
alike, with MKL on one thread. It prints, per variant and repeat: unknowns, Newton iterations,
load steps, mean time per assembly and per linear solve, wall time of the solves (mesh and set-up
excluded, the same gmsh mesh on both sides) and the peak resident memory of the process; then
the ratio of the medians. The tip displacements of both sides are printed too: a speed-up that
moves them is a change of model, not of speed.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
from io import BytesIO
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time
import numpy as np
from femcheck import FEMProblem, build_mesh, solve_point
from femcheck.solver import mkl_threads
from pipelines.config import default_config
from pipelines.validate.stage import chamber_pressures_at, fem_geometry, fem_material

h, solver, points = float(sys.argv[1]), sys.argv[2], json.loads(sys.argv[3])
config = default_config()
geometry = fem_geometry(config)
mesh = build_mesh(geometry, h, half=True)
problem = FEMProblem(mesh, geometry, fem_material(config, geometry), linear_solver=solver)
out = {"dofs": problem.n_dofs, "points": []}
previous = None
with mkl_threads(1):
    begin = time.perf_counter()
    for fe, fc in points:
        r = solve_point(problem=problem, previous=previous, tip_force=(0, 0, -fe),
                        chamber_pressures=chamber_pressures_at(config, fc))
        previous = r if r.converged else None
        out["points"].append({"point": [fe, fc], "converged": bool(r.converged),
                              "iterations": r.newton_iterations, "load_steps": r.load_steps,
                              "assembly": r.assembly_time_per_iteration,
                              "solve": r.solve_time_per_iteration, "wall": r.wall_time,
                              "tip_mm": (1e3 * r.tip_displacement).tolist()})
    out["wall"] = time.perf_counter() - begin
out["peak_gb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2
print("RESULT " + json.dumps(out))
"""

FIVE = [(0.0, 0.0), (6.0, 0.0), (3.0, 5.0), (6.0, 10.0), (0.0, 10.0)]  # validate's order


def checkout(rev: str, folder: Path) -> Path:
    """``git archive`` of ``rev`` unpacked into ``folder`` (nothing in the repository
    changes)."""
    data = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True,
                          capture_output=True).stdout
    with tarfile.open(fileobj=BytesIO(data)) as archive:
        archive.extractall(folder, filter="data")
    return folder


def run(source: Path, h: float, solver: str, points) -> dict:
    env = {**os.environ, "PYTHONPATH": str(source), "MKL_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", CHILD, str(h), solver, json.dumps(points)],
                          cwd=source, env=env, capture_output=True, text=True, check=False)
    for line in done.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"{source}: {done.stderr[-2000:]}")


def describe(label: str, result: dict) -> str:
    its = sum(p["iterations"] for p in result["points"])
    # per-iteration means over the points that iterated (the unloaded point's lone assembly
    # carries numba's first call)
    asm = sum(p["assembly"] * p["iterations"] for p in result["points"]) / max(its, 1)
    sol = sum(p["solve"] * p["iterations"] for p in result["points"]) / max(its, 1)
    tips = "; ".join(f"({p['point'][0]:g}, {p['point'][1]:g}): "
                     + ", ".join(f"{v:.4f}" for v in p["tip_mm"])
                     + f" [{p['iterations']} it, {p['wall']:.1f} s]" for p in result["points"])
    ok = all(p["converged"] for p in result["points"])
    return (f"{label:28s} dofs {result['dofs']}, converged {ok}, iterations {its}, "
            f"per assembly {asm:.3f} s, per solve {sol:.3f} s, wall {result['wall']:.1f} s, "
            f"peak {result['peak_gb']:.2f} GB\n{'':30s}tip mm [iterations, wall] {tips}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rev", default="HEAD", help="git revision to compare with")
    parser.add_argument("--h", type=float, default=0.005, help="element size [m]")
    parser.add_argument("--five", action="store_true", help="the five default points")
    parser.add_argument("--solvers", nargs="+", default=["pardiso"],
                        help="linear solvers of this tree to run (the revision runs pardiso)")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    points = FIVE if args.five else [(6.0, 10.0)]
    with tempfile.TemporaryDirectory() as tmp:
        old = checkout(args.rev, Path(tmp))
        walls: dict[str, list[float]] = {}
        for repeat in range(args.repeats):
            variants = [(f"{args.rev} pardiso", old, "pardiso")]
            variants += [(f"tree {name}", ROOT, name) for name in args.solvers]
            for label, source, solver in variants:
                result = run(source, args.h, solver, points)
                walls.setdefault(label, []).append(result["wall"])
                print(f"[{repeat + 1}] " + describe(label, result), flush=True)
    base = sorted(walls[f"{args.rev} pardiso"])[len(walls[f"{args.rev} pardiso"]) // 2]
    for label, values in walls.items():
        median = sorted(values)[len(values) // 2]
        print(f"{label:28s} median wall {median:.1f} s, {base / median:.2f} x the revision's "
              "speed")


if __name__ == "__main__":
    main()
