"""softreach's `pyelastica` law against PyElastica 1.0 itself, damped to rest.

Both get identical discrete parameters (50 elements, the default robot's stiffness written
straight into PyElastica's shear and bend matrices, rest curvature Fc a / EI as the study set
it). PyElastica runs with its own time stepper and an analytical linear damper that critically
damps the first bending mode, until the tip moves less than 1e-9 L in 0.05 s of simulated time.
Prints the largest tip difference (goal <= 1e-5 L) and the wall-time ratio per case.

Run: ``.venv/bin/python benchmarks/pyelastica_compare.py`` (needs the ``bench`` extra).
"""

from __future__ import annotations

import time

import numpy as np

from pipelines.config import default_config
from pipelines.model import build_rod
from rodsim import Loads, Module, Rod, Section, solve

CONFIG = default_config()
LENGTH = CONFIG.robot.length
MATERIAL = CONFIG.robot.material
ELEMENTS = 50
CASES = [(0.0, 10.0), (6.0, 10.0), (3.0, 5.0), (6.0, 0.0)]  # (Fe, Fc) in N


def default_section() -> Section:
    """The default robot's section, from the embedded default config."""
    return build_rod(CONFIG).modules[0].section


def pyelastica_tip(fe: float, fc: float, section: Section) -> tuple[np.ndarray, float, float]:
    """Tip of PyElastica's damped rod at rest; returns (tip, simulated time s, wall time s)."""
    import elastica as ea

    class Simulation(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
        pass

    area = section.shear_stretch[2] / MATERIAL.youngs_modulus
    radius = np.sqrt(area / np.pi)
    rod = ea.CosseratRod.straight_rod(
        ELEMENTS,
        np.zeros(3),
        np.array([0.0, 0.0, -1.0]),
        np.array([1.0, 0.0, 0.0]),
        LENGTH,
        radius,
        MATERIAL.density,
        youngs_modulus=MATERIAL.youngs_modulus,
        shear_modulus=MATERIAL.youngs_modulus / (2 * (1 + MATERIAL.poisson_ratio)),
    )
    rod.shear_matrix[:] = np.diag(section.shear_stretch)[:, :, None]
    rod.bend_matrix[:] = np.diag(section.bend_twist)[:, :, None]
    offset = np.linalg.norm(section.chamber_positions[0])
    rod.rest_kappa[1, :] = fc * offset / section.bend_twist[1]
    sim = Simulation()
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    dt = 0.01 * LENGTH / ELEMENTS
    if fe:
        sim.add_forcing_to(rod).using(
            ea.EndpointForces,
            start_force=np.zeros(3),
            end_force=np.array([0.0, 0.0, -fe]),
            ramp_up_time=0.02,
        )
    # first cantilever bending mode; a damping rate of twice it damps that mode critically
    omega = 1.8751**2 * np.sqrt(section.bend_twist[0] / (section.linear_density * LENGTH**4))
    sim.dampen(rod).using(
        ea.AnalyticalLinearDamper, uniform_damping_constant=2 * omega, time_step=dt
    )
    sim.finalize()
    stepper = ea.PositionVerlet()
    block = int(round(0.05 / dt))
    t, start = 0.0, time.perf_counter()
    last = rod.position_collection[:, -1].copy()
    while t < 30.0:
        for _ in range(block):
            t = stepper.step(sim, t, dt)
        tip = rod.position_collection[:, -1].copy()
        if np.linalg.norm(tip - last) < 1e-9 * LENGTH and t > 0.1:
            break
        last = tip
    return tip, t, time.perf_counter() - start


def softreach_tip(fe: float, fc: float, section: Section) -> tuple[np.ndarray, float]:
    rod = Rod((Module(LENGTH, ELEMENTS, section),), constitutive="pyelastica")
    loads = Loads(tip_force=np.array([0.0, 0.0, -fe]), chamber_forces=(np.array([fc]),))
    solve(rod, loads)  # compile / warm up
    start = time.perf_counter()
    repeats = 20
    for _ in range(repeats):
        eq = solve(rod, loads)
    return eq.tip, (time.perf_counter() - start) / repeats


def main() -> None:
    section = default_section()
    print(
        f"{'Fe N':>5} {'Fc N':>5} {'|tip diff| / L':>15} {'sim time s':>10} "
        f"{'PyElastica s':>12} {'softreach s':>12} {'ratio':>9}"
    )
    worst = 0.0
    ratios = []
    for fe, fc in CASES:
        reference, simulated, wall = pyelastica_tip(fe, fc, section)
        ours, ours_wall = softreach_tip(fe, fc, section)
        difference = np.linalg.norm(reference - ours) / LENGTH
        worst = max(worst, difference)
        ratios.append(wall / ours_wall)
        print(
            f"{fe:5.1f} {fc:5.1f} {difference:15.2e} {simulated:10.2f} {wall:12.2f} "
            f"{ours_wall:12.2e} {wall / ours_wall:9.0f}"
        )
    print(f"largest tip difference: {worst:.2e} L (goal <= 1e-5 L)")
    print(
        f"wall-time ratio PyElastica / softreach per case (cold solve): "
        f"min {min(ratios):.0f}, median {np.median(ratios):.0f}"
    )


if __name__ == "__main__":
    main()
