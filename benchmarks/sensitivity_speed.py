"""What exact sensitivities cost: the tip's derivatives in k parameters by
:func:`rodsim.sensitivities` against the 2k whole re-solves of central differences.

The default-like module (the study's section, 0.108 m, 50 elements) under Fe = 3 N down, Fc =
5 N in chamber 1 and gravity; the parameters are, in this order, EI, GJ, kGA, EA, the length,
the chamber offset, Fe, Fc, the linear density and a force in chamber 2 (k = 1, 4, 10 take the
first k). Prints, side by side for each solver, the median wall time of the sensitivities of
its state (the tip and its rotations; ``tip_only``, compiled for the shooting solver; with the
margin), of its 2k re-solves (from the straight rod, as :func:`rodsim.solve` does) and their
ratio. Nothing is asserted.

Most of the sensitivities' time is the caller's ``build`` and the rod's discretisation
(``Loads.arrays``), twice per parameter; the kernels take a fifth of it.

Run: ``.venv/bin/python benchmarks/sensitivity_speed.py [--elements N] [--repeats R]`` (from
a worktree, with ``PYTHONPATH=.`` so that its rodsim is imported).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from pipelines.config import default_config
from pipelines.model import build_rod
from rodsim import (
    Loads,
    Module,
    Rod,
    Section,
    SolverSettings,
    chamber_layout,
    sensitivities,
    solve,
)

#: The default module's section (the embedded default config: its one statement).
DEFAULT = build_rod(default_config()).modules[0].section
#: EI, GJ (N m^2), kGA, EA (N), L (m), offset (m), Fe, Fc (N), density (kg/m), Fc2 (N).
PARAMETERS = np.array(
    [
        DEFAULT.bend_twist[0],
        DEFAULT.bend_twist[2],
        DEFAULT.shear_stretch[0],
        DEFAULT.shear_stretch[2],
        0.108,
        0.0113,
        3.0,
        5.0,
        DEFAULT.linear_density,
        0.0,
    ]
)


def builder(elements: int, k: int) -> Callable[[np.ndarray], tuple[Rod, Loads]]:
    """``build`` taking the first ``k`` parameters from ``p``, the rest at their values."""

    def build(p: np.ndarray) -> tuple[Rod, Loads]:
        q = np.concatenate([p, PARAMETERS[k:]])
        bending, torsion, shear, axial, length, offset, fe, fc, density, fc2 = q
        section = Section.isotropic(
            bending=bending,
            torsion=torsion,
            axial=axial,
            shear=shear,
            linear_density=density,
            chamber_positions=chamber_layout(3, offset),
        )
        loads = Loads(
            tip_force=np.array([0.0, 0.0, -fe]),
            gravity=np.array([0.0, 0.0, -9.81]),
            chamber_forces=(np.array([fc, fc2, 0.0]),),
        )
        return Rod((Module(length, elements, section),)), loads

    return build


def median_time(run: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``run()`` over ``repeats`` calls, s."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def resolves(build, p: np.ndarray, settings: SolverSettings) -> np.ndarray:
    """The tip's central differences over 2k whole solves (step 1e-4 relative), (3, k)."""
    columns = []
    for j in range(p.size):
        h = 1e-4 * (abs(p[j]) or 1.0)  # a parameter at zero: a step of 1e-4 of its unit
        step = h * np.eye(p.size)[j]
        tips = [solve(*build(p + s * step), settings=settings).tip for s in (1, -1)]
        columns.append((tips[0] - tips[1]) / (2 * h))
    return np.array(columns).T


def row(k: int, elements: int, repeats: int, method: str) -> str:
    """One line of the table: the times of k parameters by the solver ``method``, ms (the
    sensitivities of its state: general, ``tip_only``, with the margin; its 2k re-solves),
    the re-solves over the sensitivities, and how far the re-solves' differences are from the
    sensitivities (the largest error of a parameter's effect ``p_j d tip / dp_j`` over the
    largest effect: a check that both compute the same thing)."""
    settings = SolverSettings(method=method)
    build = builder(elements, k)
    p = PARAMETERS[:k].copy()
    eq = solve(*build(p), settings=settings)
    # one call of each first: numba compiles (or loads its cache) once per process
    exact = sensitivities(build, p, eq, settings=settings).d_tip
    sensitivities(build, p, eq, tip_only=True, settings=settings)
    scale = np.where(p != 0.0, np.abs(p), 1.0)
    misfit = np.abs(resolves(build, p, settings) - exact) * scale
    agreement = misfit.max() / (np.abs(exact) * scale).max()
    tip = median_time(lambda: sensitivities(build, p, eq, margin=False, settings=settings),
                      repeats)
    alone = median_time(lambda: sensitivities(build, p, eq, tip_only=True, settings=settings),
                        repeats)
    full = median_time(lambda: sensitivities(build, p, eq, settings=settings), repeats)
    again = median_time(lambda: resolves(build, p, settings), repeats)
    return (
        f"{k:>3} {method:>9} {1e3 * tip:>9.2f} {1e3 * alone:>9.2f} {1e3 * full:>9.2f} "
        f"{1e3 * again:>9.2f} {again / tip:>11.1f} {agreement:>10.1e}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    print(f"{args.elements} elements, median of {args.repeats}; times in ms")
    print(
        f"{'k':>3} {'solver':>9} {'sens tip':>9} {'tip_only':>9} {'+margin':>9} {'2k solves':>9} "
        f"{'solve/sens':>11} {'agreement':>10}"
    )
    for k in (1, 4, 10):
        for method in ("shooting", "discrete"):
            print(row(k, args.elements, args.repeats, method))


if __name__ == "__main__":
    main()
