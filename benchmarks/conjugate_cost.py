"""The conjugate-point test of a shooting state against the discrete tangent's (issue 25).

On the default robot over the study's 13 x 21 grid (Fe 0..6 N, Fc 0..10 N), each state solved
warm by the shooting solver, then certified both ways: the Jacobi-field pass and its test
(:mod:`rodsim._jacobi_kernels`) and the discrete tangent's inertia with its eigenvalue margin
(:mod:`rodsim.stability`). Prints the best-of-N cost of each per state (called from Python,
as the path driver would not: an upper bound), their ratio, and whether the two agree on the
number of unstable modes at every state. Timings are wall times on a shared machine: compare
the ratio.

    .venv/bin/python benchmarks/conjugate_cost.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pipelines.config import default_config
from pipelines.model import build_rod
from rodsim import LoadFamily, Loads
from rodsim.shooting import ShootingSolver


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="best of this many passes")
    args = parser.parse_args()
    rod = build_rod(default_config())
    family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
    solver = ShootingSolver(rod, family)
    cases = [(fe, fc) for fc in np.linspace(0.0, 10.0, 21) for fe in np.linspace(0.0, 6.0, 13)]
    best = {"conjugate": np.inf, "tangent": np.inf}
    agree = True
    for _ in range(args.repeat):
        spent = {"conjugate": 0.0, "tangent": 0.0}
        for fe, fc in cases:
            solver.solve([fe, fc])
            start = time.perf_counter()
            crossings = solver.conjugate_points()[0]
            middle = time.perf_counter()
            modes = solver.stability(np.array([1.0, fe, fc]))[0]
            spent["conjugate"] += middle - start
            spent["tangent"] += time.perf_counter() - middle
            agree &= crossings == modes
        for name in best:
            best[name] = min(best[name], spent[name] / len(cases))
    print(f"{len(cases)} states of the default robot, best of {args.repeat}")
    print(f"  conjugate-point test  {best['conjugate'] * 1e6:8.2f} us a state")
    print(f"  discrete tangent      {best['tangent'] * 1e6:8.2f} us a state")
    print(f"  ratio                 {best['tangent'] / best['conjugate']:8.2f}")
    print(f"  same unstable modes at every state: {agree}")


if __name__ == "__main__":
    main()
