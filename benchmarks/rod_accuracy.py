"""Accuracy of the static rod solver against closed forms, with observed convergence orders.

Prints the tip error of the tip-loaded cantilever (elliptic-integral elastica) for
PL^2/EI = 0.5 ... 20 at 50 elements for both laws, and the observed order under refinement.

Run from the repository root: ``.venv/bin/python -m benchmarks.rod_accuracy``
"""

from __future__ import annotations

import numpy as np

from rodsim import Loads, Module, Rod, Section, frame_from_direction, solve
from tests.rodsim.elastica import cantilever_tip

HORIZONTAL = frame_from_direction(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))


def tip_error(elements: int, load_parameter: float, constitutive: str) -> tuple[float, int]:
    section = Section.isotropic(
        bending=1.0, torsion=1.0, axial=1e12, shear=1e12, linear_density=1.0
    )
    rod = Rod(
        (Module(1.0, elements, section),), base_directors=HORIZONTAL, constitutive=constitutive
    )
    eq = solve(rod, Loads(tip_force=np.array([0.0, 0.0, -load_parameter])))
    reach, deflection = cantilever_tip(load_parameter)
    return float(np.hypot(eq.tip[0] - reach, eq.tip[2] + deflection)), eq.load_steps


def main() -> None:
    print("tip error / L at 50 elements (goal <= 1e-3 for PL^2/EI in 0.5..10)")
    print(f"{'PL2/EI':>7} {'linear':>10} {'pyelastica':>11} {'load steps':>10}")
    for alpha in (0.5, 1.0, 2.0, 5.0, 10.0, 20.0):
        linear, steps = tip_error(50, alpha, "linear")
        pyelastica, _ = tip_error(50, alpha, "pyelastica")
        print(f"{alpha:7.1f} {linear:10.2e} {pyelastica:11.2e} {steps:10d}")
    sizes = np.array([12, 25, 50, 100, 200])
    for law in ("linear", "pyelastica"):
        errors = [tip_error(int(n), 5.0, law)[0] for n in sizes]
        order = np.polyfit(np.log(1.0 / sizes), np.log(errors), 1)[0]
        listed = ", ".join(f"{n}: {e:.2e}" for n, e in zip(sizes, errors, strict=True))
        print(f"{law}: PL^2/EI = 5, error by elements {listed}; observed order {order:.2f}")


if __name__ == "__main__":
    main()
