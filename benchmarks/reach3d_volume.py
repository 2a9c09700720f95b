"""The three-chamber reachable volume: grid convergence, independent checks, load, and speed.

For the default robot with ``actuation = "moment+axial"`` and chamber forces in [0, 10] N:

1. speed: one warm-started snake path through a 21 x 21 x 21 chamber grid (9261 cases) with
   ``rodsim.solve_path``, with and without the stability check (medians of ``--repeats``);
2. the volume enclosed by the image of the box's faces (:mod:`pipelines.sweep.reach3d`) on grids of
   n = 5, 9, 17, 33 points per chamber: the sequence, the observed order, the Richardson limit
   and the boundary check (sign of det J on every Kuhn tetrahedron, self-intersections);
3. independent estimates: the Gauss-Legendre integral of ``|det J|`` over the force box with
   ``J`` from central differences of rod solves at the Gauss points (equal to the volume when
   the map is injective, which item 2's check establishes), and Monte-Carlo membership (the
   winding number of the n = 17 face image about random points in the tips' bounding box);
4. the convex hull's volume beside it (why a hull is wrong here);
5. the volume against the tip load Fe.

Run: ``.venv/bin/python benchmarks/reach3d_volume.py [--quick] [--repeats K]``
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from scipy.spatial import ConvexHull

from pipelines.config import parse_config
from pipelines.model import build_rod, load_family, solver_settings
from pipelines.sweep.reach3d import (
    CM3,
    check_boundary,
    monte_carlo_volume,
    reachable_volume,
    solve_chamber_grid,
)
from rodsim import snake_order, solve_path

FMAX = 10.0  # N
THREE = ((1, "force"), (2, "force"), (3, "force"))


def setup():
    config = parse_config({"robot": {"actuation": "moment+axial"}})
    rod = build_rod(config)
    return rod, load_family(config, rod, chambers=THREE), solver_settings(config)


def speed(rod, family, settings, repeats: int) -> None:
    n = 21
    forces = (np.linspace(0.0, FMAX, n),) * 3
    print(f"1. speed: {n}^3 = {n**3} cases, one snake path, {rod.elements} elements")
    solve_chamber_grid(rod, family, Fe=0.0, forces=forces, settings=settings)  # compile
    for label, chosen in (
        ("with stability check", settings),
        ("without stability check", dataclasses.replace(settings, check_stability=False)),
    ):
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            grid, _ = solve_chamber_grid(rod, family, Fe=0.0, forces=forces, settings=chosen)
            times.append(time.perf_counter() - start)
        assert grid.converged.all()
        median = float(np.median(times))
        print(f"   {label:26s} median {median:.3f} s  ({n**3 / median:,.0f} cases/s)")


def gauss_volume(rod, family, settings, Fe: float, points: int) -> tuple[float, float]:
    """Integral of |det d tip/dF| over the box and the smallest det J, by Gauss-Legendre."""
    nodes, weights = np.polynomial.legendre.leggauss(points)
    f, w = 0.5 * FMAX * (nodes + 1.0), 0.5 * FMAX * weights
    grid = np.stack(np.meshgrid(f, f, f, indexing="ij"), axis=-1).reshape(-1, 3)
    weight = np.einsum("i,j,k->ijk", w, w, w).ravel()
    order = snake_order((points,) * 3)
    h = 1e-3  # N: central-difference error ~h^2 |d3 tip| ~ 1e-10 relative
    offsets = np.vstack([np.zeros(3), *[s * e for e in np.eye(3) * h for s in (1.0, -1.0)]])
    values = (grid[order][:, None, :] + offsets[None]).reshape(-1, 3)
    path = solve_path(
        rod, family, np.column_stack([np.full(len(values), Fe), values]), settings=settings
    )
    assert path.converged.all()
    tips = path.tip.reshape(len(order), 7, 3)
    jac = np.stack([(tips[:, 1 + 2 * k] - tips[:, 2 + 2 * k]) / (2 * h) for k in range(3)], axis=-1)
    det = np.linalg.det(jac)
    return float((np.abs(det) * weight[order]).sum()), float(det.min())


def convergence(rod, family, settings, Fe: float, sizes, samples: int) -> dict:
    print(f"\n2.-4. Fe = {Fe:g} N: volume of the face image [cm^3]")
    volumes, grids = [], []
    for n in sizes:
        forces = (np.linspace(0.0, FMAX, n),) * 3
        grid, _ = solve_chamber_grid(rod, family, Fe=Fe, forces=forces, settings=settings)
        check = check_boundary(grid.tips, grid.forces)
        volume = reachable_volume(grid.tips)
        volumes.append(volume)
        grids.append(grid)
        print(
            f"   n = {n:3d}: V = {volume / CM3:.6f}  valid {check.valid} (det J in "
            f"[{check.det_min:.3e}, {check.det_max:.3e}] m^3/N^3, folded {check.folded}, "
            f"self-intersections {check.self_intersections}, stable {bool(grid.stable.all())})"
        )
    v = np.array(volumes)
    diffs = np.diff(v)
    orders = np.log2(np.abs(diffs[:-1] / diffs[1:]))
    p = orders[-1]
    limit = v[-1] + diffs[-1] / (2**p - 1)
    print(
        f"   differences {np.round(diffs / CM3, 6).tolist()}, "
        f"observed orders {np.round(orders, 3).tolist()}"
    )
    print(
        f"   Richardson limit {limit / CM3:.6f}; relative error per grid "
        f"{[f'{e:.2e}' for e in np.abs(v / limit - 1)]}"
    )
    for q in (6, 8, 10):
        gv, det_min = gauss_volume(rod, family, settings, Fe, q)
        print(
            f"   Gauss-Legendre {q:2d}^3 points: int |det J| = {gv / CM3:.6f} "
            f"(rel. to limit {gv / limit - 1:+.2e}; min det J {det_min:.3e} > 0)"
        )
    rng = np.random.default_rng(1)
    start = time.perf_counter()
    member = grids[min(2, len(grids) - 1)]  # n = 17: the winding number costs samples x faces
    mc, error, other = monte_carlo_volume(member.tips, samples=samples, rng=rng)
    print(
        f"   Monte Carlo, {samples} points, n = {member.shape[0]} face image: {mc / CM3:.4f} +- "
        f"{error / CM3:.4f} (rel. to limit {mc / limit - 1:+.2e}; {other} points wound twice; "
        f"{time.perf_counter() - start:.0f} s)"
    )
    hull = ConvexHull(grids[-1].tips.reshape(-1, 3)).volume
    print(
        f"   convex hull of the tips: {hull / CM3:.4f} = {hull / limit:.2f} x the reachable volume"
    )
    return {"limit": limit, "volumes": v}


def against_load(rod, family, settings, loads, n: int) -> None:
    print(f"\n5. volume against the tip load (n = {n} and {2 * n - 1}, Richardson, order 2)")
    print("   Fe [N]   V [cm^3]   change vs Fe = 0   valid")
    first = None
    for Fe in loads:
        vs = []
        valid = True
        for m in (n, 2 * n - 1):
            forces = (np.linspace(0.0, FMAX, m),) * 3
            grid, _ = solve_chamber_grid(rod, family, Fe=Fe, forces=forces, settings=settings)
            valid &= check_boundary(grid.tips, grid.forces).valid
            vs.append(reachable_volume(grid.tips))
        volume = vs[1] + (vs[1] - vs[0]) / 3.0
        first = volume if first is None else first
        print(f"   {Fe:6.2f}   {volume / CM3:9.4f}   {volume / first - 1:+8.2%}          {valid}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="coarser grids, fewer samples")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rod, family, settings = setup()
    speed(rod, family, settings, args.repeats)
    sizes = (5, 9, 17) if args.quick else (5, 9, 17, 33)
    samples = 2000 if args.quick else 60000
    for Fe in (0.0,) if args.quick else (0.0, 3.0):
        convergence(rod, family, settings, Fe, sizes, samples)
    loads = (0.0, 3.0, 6.0) if args.quick else tuple(float(f) for f in np.arange(0.0, 6.5, 1.0))
    against_load(rod, family, settings, loads, 9)


if __name__ == "__main__":
    main()
