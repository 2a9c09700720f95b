"""Compile the numba kernels that many tests share into numba's on-disk cache, before the suite.

``make test`` runs this before pytest. The kernels are ``@njit(cache=True)``: from a fresh clone
both pytest-xdist workers would otherwise compile the same ones for themselves at the same
time (the shooting solver's path walk alone takes a minute), and so would the commands and
process pools the tests start before the cache holds them. Here each compiles once, in two
processes side by side, and every test process loads the machine code from the cache.

The groups call the solvers on tiny problems through the same code as the tests, so the
kernels compile for the signatures the tests call them with (numba keeps one cache entry per
signature and source file: other argument types would compile again). Kernels that few test
files use (the dynamics', the sensitivities' block solve, the FEM kernel's tests' direct calls)
are left to them: one worker compiles each while the other runs tests. The groups share
callees: the discrete tangent of :mod:`rodsim.stability` is compiled by the discrete group's
path walk, in time for the shooting group's walk to load it from the cache; were it not there
yet, that walk would compile it too, which costs time and nothing else.

Nothing here is needed for a test to pass: without it each test compiles what it uses. A group
that fails is reported and does not stop ``make test`` (the tests then show the failure). With
the cache filled a run takes seconds.

Usage, from the repository's root: ``python -m tests.warm_numba`` (both groups, in parallel)
or ``python -m tests.warm_numba GROUP`` (one group, in this process).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: The default study's module (as tests/rodsim/conftest.py states it), on a coarse rod.
MODULE = dict(count=3, inner_radius=0.004, outer_radius=0.0075, offset=0.0113,
              youngs_modulus=4.75e5, poisson_ratio=0.49, density=1100.0)


def _rod_and_load():
    from rodsim import Loads, Module, Rod, tube_bundle

    rod = Rod((Module(0.108, 8, tube_bundle(**MODULE)),))
    return rod, Loads(tip_force=np.array([0.0, 0.0, -0.1]))


def shooting() -> None:
    """The shooting solver: a single solve and its conjugate-point test, then the path walk
    (which reuses the single solve's Newton), then a path's compiled tip sensitivities (the
    calibration's Jacobian)."""
    from rodsim import LoadFamily, Module, Rod, ShootingSolver, sensitivities, solve_path

    rod, load = _rod_and_load()
    family = LoadFamily((load,))
    ShootingSolver(rod, family).solve(np.ones(1))
    path = solve_path(rod, family, np.array([[0.0], [1.0]]))

    def build(p: np.ndarray) -> tuple[Rod, LoadFamily]:
        return Rod((Module(p[0], 8, rod.modules[0].section),)), family

    sensitivities(build, np.array([0.108]), path, tip_only=True)


def discrete() -> None:
    """The discrete solver's path walk (the discrete tangent inside), then the FEM's kernels
    (a pressurised, fibre-wound tube)."""
    import femcheck
    from rodsim import SolverSettings, solve

    rod, load = _rod_and_load()
    solve(rod, load, settings=SolverSettings(method="discrete"))

    tube = femcheck.ClosedTube(inner_radius=0.004, outer_radius=0.0075, length=0.02,
                               cap_thickness=0.004)
    winding = {"angle": 1.0, "pitch": 1.5e-3, "fibre_diameter": 2e-4, "fibre_modulus": 3e10,
               "toe_strain": 0.0}
    materials = femcheck.module_materials(tube, 4.75e5, 0.49, density=0.0, hoop_modulus=None,
                                          winding=winding)
    femcheck.solve_point(femcheck.build_mesh(tube, 0.004), tube, materials,
                         chamber_pressures=(100.0,))


GROUPS = {"shooting": shooting, "discrete": discrete}


def main(argv: list[str]) -> int:
    began = time.perf_counter()
    if argv:
        (name,) = argv
        GROUPS[name]()
        print(f"numba warm-up: {name} in {time.perf_counter() - began:.0f} s", flush=True)
        return 0
    running = {
        name: subprocess.Popen([sys.executable, "-m", "tests.warm_numba", name], cwd=ROOT)
        for name in GROUPS
    }
    failed = [name for name, process in running.items() if process.wait() != 0]
    print(f"numba warm-up: {time.perf_counter() - began:.0f} s in all"
          + (f"; {', '.join(failed)} failed (the tests compile those kernels)" if failed else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
