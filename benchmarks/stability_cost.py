"""What the stability check costs: the default sweep with and without it, side by side.

The sweep protocol (pressurise along Fc at Fe = 0, then load each Fc path in Fe) is solved with
``SolverSettings(check_stability=False)`` and with the check, alternating, so that the shared
machine's noise hits both alike; medians and their ratio are printed. Goal: the check adds at
most 100 % (ratio <= 2.0). Also prints the share of the checked sweep spent in the check.

Run: ``.venv/bin/python benchmarks/stability_cost.py [--elements N] [--repeats K]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pipelines.config import default_config
from pipelines.model import build_rod
from rodsim import LoadFamily, Loads, Module, Rod, SolverSettings, solve_path

#: The default robot's section, from the embedded default config (the one place it is set).
SECTION = build_rod(default_config()).modules[0].section
FAMILY = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
TIP_LOADS = np.arange(0.0, 6.0 + 1e-9, 0.5)  # N, the study's grid
CHAMBER_FORCES = np.arange(0.0, 10.0 + 1e-9, 0.5)  # N


def sweep(rod: Rod, settings: SolverSettings) -> float:
    """Wall time of the default grid under the sweep's loading protocol, s."""
    start = time.perf_counter()
    row = solve_path(
        rod,
        FAMILY,
        np.column_stack([np.zeros_like(CHAMBER_FORCES), CHAMBER_FORCES]),
        settings=settings,
    )
    for j, chamber_force in enumerate(CHAMBER_FORCES):
        values = np.column_stack([TIP_LOADS, np.full_like(TIP_LOADS, chamber_force)])
        solve_path(rod, FAMILY, values, settings=settings, start=row[j])
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--elements", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    rod = Rod((Module(0.108, args.elements, SECTION),))
    off, on = SolverSettings(check_stability=False), SolverSettings()
    sweep(rod, off), sweep(rod, on)  # compile
    times = {"without": [], "with": []}
    for _ in range(args.repeats):
        times["without"].append(sweep(rod, off))
        times["with"].append(sweep(rod, on))
    without, with_check = np.median(times["without"]), np.median(times["with"])
    cases = TIP_LOADS.size * CHAMBER_FORCES.size
    print(f"default grid, {cases} cases, {args.elements} elements, medians of {args.repeats}:")
    for label, value in (("without", without), ("with", with_check)):
        print(
            f"  {label:>7} stability check  {value * 1e3:8.2f} ms"
            f"  ({value / cases * 1e6:.1f} us a case)"
        )
    print(f"  ratio with / without     {with_check / without:8.2f}   (goal <= 2.00)")
    print(f"  share of the check       {1 - without / with_check:8.1%}")


if __name__ == "__main__":
    main()
