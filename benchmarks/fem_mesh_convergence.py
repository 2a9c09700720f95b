"""Mesh convergence of the femcheck tip at one load point: observed order and Richardson limit.

Usage::

    python benchmarks/fem_mesh_convergence.py                      # (6, 10) N, h = 5, 4, 3, 2.25 mm
    python benchmarks/fem_mesh_convergence.py --point 3 5 --sizes 0.004 0.003 0.00225
    python benchmarks/fem_mesh_convergence.py --config variant.toml   # another model
    python benchmarks/fem_mesh_convergence.py --chamber-ratio 0.5     # chamber walls at h / 2
    python benchmarks/fem_mesh_convergence.py --chamber-ratio 0.5 --corner-ratio 0.25
    python benchmarks/fem_mesh_convergence.py --sizes 0.003 --walls 0.003 0.0015 0.00075 \
        --corners 0.0015 0.00075 0.000375             # a family at fixed h (docs/femcheck.md)

The default module of ``pipelines/default.toml`` (or of ``--config``: its reinforcement, half
model), each size solved from zero load with MKL on one thread. For every size it prints
unknowns, Newton iterations, wall time, peak memory and the tip displacement; then, from the
three finest sizes (which must have a constant ratio r), for the tip's magnitude and for its x
and z components, the observed order ``p = ln((u1 - u2) / (u2 - u3)) / ln r``, the Richardson
limit ``u3 + (u3 - u2) / (r^p - 1)`` and each size's distance from that limit in per cent. A
non-monotone sequence (successive differences of opposite sign) has no meaningful order: it is
flagged and the spread of the finest three is printed instead; so are differences that do not
shrink (p <= 0: the sizes are not yet in the asymptotic range). ``--jitter N`` solves each
size N more times on meshes of the geometry with its chamber centres moved by k nm (k = 1..N,
a change of the tip far below 1e-6 relative): gmsh then triangulates differently, and the
spread of those tips is the noise of the unstructured mesh at that size. ``--chamber-ratio R``
meshes the chamber walls at ``chamber_h = R h`` and ``--corner-ratio C`` the re-entrant edges
(bore rims at the caps, tube walls at the plate and ring faces) at ``corner_h = C h``
(``femcheck.build_mesh``), so that the family stays similar as h shrinks. ``--walls`` and
``--corners`` instead give those sizes themselves [m], one per run at the one h of ``--sizes``
(a size equal to h: not refined); the order and limit are then over the walls' sizes (or the
corners', without ``--walls``), which must shrink at a constant ratio.

Every size also prints the axial force the pressure applies at rest on each loaded chamber's
end face, as a fraction of ``p pi ri^2`` (the rod's Fc): 100 % up to the P2 interpolation of the
curved bore, less where the curving of the bore's mid-edge nodes was undone to keep an element
valid (straight chords: the end face becomes a polygon and the chamber force drops with it).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import resource
import time

import numpy as np

from femcheck import FEMProblem, build_mesh, solve_point
from femcheck.solver import mkl_threads
from pipelines.config import Config, default_config, load_config
from pipelines.validate.module import fem_geometry, fem_material
from pipelines.validate.points import chamber_pressures_at


def peak_memory_gb() -> float:
    """Peak resident memory of this process [GB]."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2


def rest_chamber_forces(problem: FEMProblem, geometry, pressures: list[float]) -> str:
    """The axial end-face force of every loaded chamber at rest, in per cent of p pi ri^2."""
    loads = problem.make_loads(chamber_pressures=pressures)
    measures = problem.chamber_measures(np.zeros(problem.n_dofs), loads)
    nominal = math.pi * geometry.inner_radius**2
    return ", ".join(
        f"{name} {100.0 * -m.end_force[2] / (loads.pressures[name] * nominal):.2f} %"
        for name, m in sorted(measures.items()) if loads.pressures.get(name, 0.0) != 0.0)


def tip_at(config: Config, h: float, point: tuple[float, float], shift: float = 0.0,
           chamber_ratio: float | None = None, corner_ratio: float | None = None) -> np.ndarray:
    """Tip displacement (3,) [m] at mesh size h [m] (chamber walls at ``chamber_ratio * h``,
    re-entrant edges at ``corner_ratio * h``), chamber centres moved by ``shift`` [m] along x;
    prints the solve's counts and times."""
    geometry = fem_geometry(config)
    if shift:
        geometry = dataclasses.replace(geometry, chamber_centres=tuple(
            (x + shift, y) for x, y in geometry.chamber_centres))
    t0 = time.perf_counter()
    chamber_h = None if chamber_ratio is None else chamber_ratio * h
    corner_h = None if corner_ratio is None else corner_ratio * h
    mesh = build_mesh(geometry, h, half=True, chamber_h=chamber_h, corner_h=corner_h)
    problem = FEMProblem(mesh, geometry, fem_material(config, geometry))
    fe, fc = point
    pressures = chamber_pressures_at(config, fc)
    with mkl_threads(1):
        res = solve_point(problem=problem, tip_force=(0, 0, -fe), chamber_pressures=pressures)
    u = res.tip_displacement
    walls = f", chamber walls {chamber_h * 1e3:.3f} mm" if chamber_h else ""
    walls += f", corners {corner_h * 1e3:.3f} mm" if corner_h else ""
    forces = rest_chamber_forces(problem, geometry, pressures)
    print(f"h = {h * 1e3:.3f} mm{walls}{f' (centres + {shift * 1e9:g} nm)' if shift else ''}: "
          f"{problem.n_dofs} unknowns, converged {res.converged}, "
          f"{res.newton_iterations} iterations, {res.load_steps} load steps, solve "
          f"{res.wall_time:.1f} s (total {time.perf_counter() - t0:.1f} s), peak "
          f"{peak_memory_gb():.2f} GB, tip u = ({u[0] * 1e3:.4f}, {u[2] * 1e3:.4f}) mm"
          f"{f'; chamber force at rest {forces} of p pi ri^2' if forces else ''}", flush=True)
    return u if res.converged else np.full(3, np.nan)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--point", type=float, nargs=2, default=[6.0, 10.0],
                        metavar=("FE", "FC"), help="tip force and chamber force [N]")
    parser.add_argument("--sizes", type=float, nargs="+",
                        default=[0.005, 0.004, 0.003, 0.00225], help="element sizes [m]")
    parser.add_argument("--config", help="a study TOML (default: the embedded default)")
    parser.add_argument("--jitter", type=int, default=0,
                        help="extra meshes per size with the chamber centres moved by k nm")
    parser.add_argument("--chamber-ratio", type=float, default=None,
                        help="mesh the chamber walls at this fraction of each size (chamber_h)")
    parser.add_argument("--corner-ratio", type=float, default=None,
                        help="mesh the re-entrant edges at this fraction of each size (corner_h)")
    parser.add_argument("--walls", type=float, nargs="+",
                        help="chamber-wall sizes [m], one run each at the one h of --sizes")
    parser.add_argument("--corners", type=float, nargs="+",
                        help="re-entrant-edge sizes [m], one run each (with or without --walls)")
    args = parser.parse_args()
    config = load_config(args.config) if args.config else default_config()
    if args.walls or args.corners:
        family(config, args)
        return
    sizes = sorted(args.sizes, reverse=True)
    refine = {"chamber_ratio": args.chamber_ratio, "corner_ratio": args.corner_ratio}
    tips = np.array([tip_at(config, h, tuple(args.point), **refine) for h in sizes])
    for h, tip in zip(sizes, tips, strict=True):
        if args.jitter:
            moved = [np.linalg.norm(tip_at(config, h, tuple(args.point), 1e-9 * k, **refine))
                     for k in range(1, args.jitter + 1)]
            spread = np.ptp([np.linalg.norm(tip), *moved])
            print(f"h = {h * 1e3:.3f} mm: mesh noise {spread * 1e3:.4f} mm "
                  f"({100.0 * spread / np.linalg.norm(tip):.3f} % of |u|) over "
                  f"{args.jitter + 1} triangulations", flush=True)
    if len(sizes) < 3:
        return
    h1, h2, h3 = sizes[-3:]
    if not math.isclose(h1 / h2, h2 / h3, rel_tol=1e-6):
        print(f"the three finest sizes need a constant ratio (got {h1 / h2:.4f}, {h2 / h3:.4f})")
        return
    for label, values in (("|u|", np.linalg.norm(tips, axis=1)), ("u_x", tips[:, 0]),
                          ("u_z", tips[:, 2])):
        richardson(label, sizes, values)


def family(config: Config, args: argparse.Namespace) -> None:
    """Solve the runs (h, walls[i], corners[i]) at one h; order and limit over the refined
    sizes."""
    if len(args.sizes) != 1:
        raise SystemExit("--walls / --corners need exactly one h in --sizes")
    (h,) = args.sizes
    count = len(args.walls or args.corners)
    walls, corners = args.walls or [h] * count, args.corners or [h] * count
    if len(walls) != len(corners):
        raise SystemExit("--walls and --corners need as many sizes each")
    tips = np.array([tip_at(config, h, tuple(args.point), chamber_ratio=w / h,
                            corner_ratio=c / h) for w, c in zip(walls, corners, strict=True)])
    scale = list(args.walls or args.corners)
    if len(scale) < 3 or not math.isclose(scale[-3] / scale[-2], scale[-2] / scale[-1],
                                          rel_tol=1e-6):
        print("order and limit need three sizes at a constant ratio")
        return
    for label, values in (("|u|", np.linalg.norm(tips, axis=1)), ("u_x", tips[:, 0]),
                          ("u_z", tips[:, 2])):
        richardson(label, scale, values)


def richardson(label: str, sizes: list[float], values: np.ndarray) -> None:
    """Print the observed order and Richardson limit of one tip quantity [m] from the three
    finest sizes (constant ratio), or why there is none."""
    ratio = sizes[-3] / sizes[-2]
    u1, u2, u3 = values[-3:]
    d12, d23 = u1 - u2, u2 - u3
    if d12 * d23 <= 0.0:
        spread = 100.0 * (values[-3:].max() - values[-3:].min()) / abs(u3)
        print(f"{label}: NOT monotone (differences {d12 * 1e3:.4f}, {d23 * 1e3:.4f} mm): no "
              f"order; the finest three spread over {spread:.3f} % of {label}")
        return
    if abs(d23) >= abs(d12):
        # the differences do not shrink: the sizes are not yet in the asymptotic range
        print(f"{label}: differences {d12 * 1e3:.4f}, {d23 * 1e3:.4f} mm do not shrink: no "
              f"order (not asymptotic); last change {100.0 * (u3 - u2) / abs(u3):+.3f} %")
        return
    order = math.log(d12 / d23) / math.log(ratio)
    limit = u3 + (u3 - u2) / (ratio**order - 1.0)
    print(f"{label} observed order {order:.2f} (size ratio {ratio:.4f}); Richardson limit "
          f"{limit * 1e3:.4f} mm")
    for h, value in zip(sizes, values, strict=True):
        print(f"  size {h * 1e3:.3f} mm: {label} = {value * 1e3:.4f} mm, "
              f"{100.0 * (value - limit) / abs(limit):+.3f} % from the limit")


if __name__ == "__main__":
    main()
