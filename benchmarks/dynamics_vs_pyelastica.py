"""Rod dynamics: softreach's implicit schemes (midpoint, generalised-alpha) against PyElastica
1.0's position Verlet.

The same damped run in both (the seed study's way to statics): the default robot, 50
elements, PyElastica's discrete equations (``constitutive="pyelastica"``; the robot's
stiffness, mass and mass second moments written into PyElastica's rod), chamber 1 at
Fc = 5 N from t = 0 (rest curvature Fc a / EI), a tip load Fe = 3 N ramped on over 0.02 s,
PyElastica's AnalyticalLinearDamper with ``uniform_damping_constant = 2 omega_1``. Prints:

1. softreach's own explicit scheme against PyElastica at PyElastica's step 0.01 L / n (the
   same equations: the tip histories must agree to round-off);
2. the reference motion (adaptive midpoint at tolerance 1e-10, cross-checked by Richardson
   extrapolation of the explicit scheme, which the damper's splitting makes first order);
3. PyElastica at 1, 2 and 4 times its step (2/omega_max is 4.8 times it), the midpoint rule
   and generalised-alpha (rho_inf 0.5) at tolerances 1e-4 ... 1e-9, five a decade: tip-history
   error against the reference (at each run's own output instants), steps, mean step and wall
   time; then the step-size and wall-time ratios at equal accuracy, and side by side per
   scheme;
4. the acceptance numbers of the dynamics: first period against Euler-Bernoulli (a slender
   cantilever) and Timoshenko (the robot), the damped end state against the static solver,
   and the energy of the undamped midpoint rule over 100 periods.
5. the damped run as a way to statics: when the tip is within 1e-6 L of the static solution
   for good, in PyElastica and in both implicit schemes (steps and wall time to get there).

Wall times are the fastest of :data:`REPEATS` runs (PyElastica's of :data:`REPEATS_PYELASTICA`).

Run: ``.venv/bin/python benchmarks/dynamics_vs_pyelastica.py`` (needs the ``bench`` extra).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rodsim import (
    Damping,
    DynamicsSettings,
    LoadFamily,
    LoadHistory,
    Loads,
    Module,
    Rod,
    RodState,
    Section,
    SolverSettings,
    rod_inertia,
    simulate,
    solve,
    tube_bundle,
)

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from tests.rodsim.conftest import DEFAULT_MODULE, HORIZONTAL  # noqa: E402
from tests.rodsim.test_dynamics import (  # noqa: E402
    euler_bernoulli_omega,
    first_mode_omega,
    timoshenko_omega,
)

LENGTH = 0.108
ELEMENTS = 50
FE, FC = 3.0, 5.0  # N
SECTION = tube_bundle(**DEFAULT_MODULE)
OMEGA_1 = euler_bernoulli_omega(SECTION.bend_twist[0], SECTION.linear_density, LENGTH)
NU = 2.0 * OMEGA_1  # PyElastica's uniform damping constant, 1/s
PYELASTICA_STEP = 0.01 * LENGTH / ELEMENTS  # s
SAMPLE = 5e-4  # s between recorded PyElastica tips


@dataclass(frozen=True)
class Case:
    """A damped run: Fc ramped on over ``fc_ramp`` s (0: a step at t = 0), Fe over ``fe_ramp``."""

    name: str
    fc_ramp: float
    fe_ramp: float
    t_end: float


#: The protocol of benchmarks/pyelastica_compare.py (the study's, in PyElastica), and a
#: pneumatic one: pressure and payload rising together over 0.1 s, as a valve fills a chamber.
CASES = (Case("Fc step at t = 0, Fe ramped over 0.02 s", 0.0, 0.02, 1.0),
         Case("Fc and Fe ramped together over 0.1 s", 0.1, 0.1, 1.0))


def pyelastica_run(case: Case, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
    """PyElastica 1.0's damped run at step ``dt``: (times, tips, wall time s). A ramped Fc
    sets ``rest_kappa`` before each step to its value at the step's middle, where PyElastica
    evaluates the forces."""
    import elastica as ea

    class Simulation(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
        pass

    youngs = DEFAULT_MODULE["youngs_modulus"]
    area = SECTION.shear_stretch[2] / youngs
    rod = ea.CosseratRod.straight_rod(
        ELEMENTS,
        np.zeros(3),
        np.array([0.0, 0.0, -1.0]),
        np.array([1.0, 0.0, 0.0]),
        LENGTH,
        np.sqrt(area / np.pi),
        DEFAULT_MODULE["density"],
        youngs_modulus=youngs,
        shear_modulus=youngs / (2 * (1 + DEFAULT_MODULE["poisson_ratio"])),
    )
    rod.shear_matrix[:] = np.diag(SECTION.shear_stretch)[:, :, None]
    rod.bend_matrix[:] = np.diag(SECTION.bend_twist)[:, :, None]
    _, inertia = rod_inertia(Rod((Module(LENGTH, ELEMENTS, SECTION),)))
    rod.mass_second_moment_of_inertia[:] = np.stack([np.diag(j) for j in inertia], axis=-1)
    rod.inv_mass_second_moment_of_inertia[:] = np.stack(
        [np.diag(1.0 / j) for j in inertia], axis=-1
    )
    kappa = FC * np.linalg.norm(SECTION.chamber_positions[0]) / SECTION.bend_twist[1]
    rod.rest_kappa[1, :] = kappa if case.fc_ramp == 0 else 0.0
    sim = Simulation()
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    sim.add_forcing_to(rod).using(
        ea.EndpointForces,
        start_force=np.zeros(3),
        end_force=np.array([0.0, 0.0, -FE]),
        ramp_up_time=case.fe_ramp,
    )
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=NU, time_step=dt)
    sim.finalize()
    stepper = ea.PositionVerlet()
    steps = int(round(case.t_end / dt))
    every = max(1, int(round(SAMPLE / dt)))
    times, tips = [0.0], [rod.position_collection[:, -1].copy()]
    t = 0.0
    start = time.perf_counter()
    for s in range(steps):
        if case.fc_ramp:
            rod.rest_kappa[1, :] = kappa * min(1.0, (t + 0.5 * dt) / case.fc_ramp)
        t = stepper.step(sim, t, dt)
        if (s + 1) % every == 0:
            times.append(t)
            tips.append(rod.position_collection[:, -1].copy())
    wall = time.perf_counter() - start
    tips = np.array(tips)
    if not np.all(np.isfinite(tips)) or np.abs(tips).max() > 10 * LENGTH:
        wall = np.nan  # diverged
    return np.array(times), tips, wall


def our_rod() -> Rod:
    return Rod((Module(LENGTH, ELEMENTS, SECTION),), constitutive="pyelastica")


def our_history(case: Case) -> LoadHistory:
    family = LoadFamily((Loads(tip_force=[0, 0, -1.0]), Loads(chamber_forces=([1.0],))))
    times = sorted({0.0, case.fc_ramp, case.fe_ramp})
    values = [[FE * min(1.0, t / case.fe_ramp), FC * (min(1.0, t / case.fc_ramp)
                                                       if case.fc_ramp else 1.0)] for t in times]
    return LoadHistory(family, times, values)


#: The implicit schemes compared (generalised-alpha at DynamicsSettings' rho_inf).
SCHEMES = ("midpoint", "generalized_alpha")
#: The tolerances tried, five a decade: "equal accuracy" is the loosest one at least as accurate
#: as PyElastica, so the ladder's spacing bounds how far the match can miss (10^0.2 = 1.6x in
#: tolerance, about 1.2x in step for a second-order scheme).
TOLERANCES = tuple(float(f"{t:.3g}") for t in np.logspace(-4, -9, 26))


#: Runs timed per measurement, the fastest kept: an implicit run takes milliseconds, and on a
#: shared machine one context switch is a large share of that (PyElastica's seconds-long runs
#: are timed REPEATS_PYELASTICA times).
REPEATS = 5
REPEATS_PYELASTICA = 3


def implicit(case: Case, tolerance: float, scheme: str = "midpoint", repeats: int = 1):
    """softreach's implicit run of ``case``; with ``repeats`` > 1 the same run (the results are
    identical, run to run) that many times, returned with the fastest wall time."""
    settings = DynamicsSettings(scheme=scheme, tolerance=tolerance)
    runs = [simulate(our_rod(), our_history(case), t_end=case.t_end,
                     damping=Damping(analytical=NU), settings=settings) for _ in range(repeats)]
    return min(runs, key=lambda run: run.wall_time)


def fastest_pyelastica(case: Case, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
    """:func:`pyelastica_run`, its wall time the fastest of :data:`REPEATS_PYELASTICA`."""
    runs = [pyelastica_run(case, dt) for _ in range(REPEATS_PYELASTICA)]
    return runs[0][0], runs[0][1], min(run[2] for run in runs)


def verlet(case: Case, dt: float, every: int):
    settings = DynamicsSettings(scheme="verlet", time_step=dt, record_every=every)
    return simulate(our_rod(), our_history(case), t_end=case.t_end,
                    damping=Damping(analytical=NU), settings=settings)


def history_error(times, tips, ref_times, ref_tips) -> float:
    """Largest tip distance from the reference at a run's own output instants, / L."""
    reference = np.column_stack([np.interp(times, ref_times, ref_tips[:, k]) for k in range(3)])
    return float(np.linalg.norm(tips - reference, axis=1).max() / LENGTH)


def comparison(case: Case) -> None:
    print(f"case: {case.name}; Fe = {FE} N, Fc = {FC} N, {ELEMENTS} elements, damper "
          f"nu = 2 omega_1 = {NU:.1f} 1/s, t = 0 .. {case.t_end} s")
    every = int(round(SAMPLE / PYELASTICA_STEP))
    pe_t, pe_tip, pe_wall = fastest_pyelastica(case, PYELASTICA_STEP)
    ours = verlet(case, PYELASTICA_STEP, every)
    same = np.linalg.norm(ours.tip[: len(pe_tip)] - pe_tip, axis=1).max() / LENGTH
    print(f"1. softreach's position Verlet vs PyElastica 1.0 at dt = {PYELASTICA_STEP:.3g} s: "
          f"max tip difference {same:.2e} L (wall {ours.wall_time:.2f} s vs {pe_wall:.2f} s)")
    reference = implicit(case, 1e-10)
    half = verlet(case, PYELASTICA_STEP / 2, 2 * every)
    quarter = verlet(case, PYELASTICA_STEP / 4, 4 * every)
    rows = min(len(half.tip), len(quarter.tip))
    richardson = 2 * quarter.tip[:rows] - half.tip[:rows]
    cross = history_error(quarter.time[:rows], richardson, reference.time, reference.tip)
    print(f"2. reference: midpoint at tolerance 1e-10 ({reference.steps} steps); Richardson "
          f"extrapolation of Verlet (dt/2, dt/4) differs from it by {cross:.1e} L")
    print("3. tip-history error against the reference")
    print(f"   {'run':<34} {'error / L':>10} {'steps':>8} {'mean step s':>12} {'wall s':>8}")
    pe_rows = {}
    for factor in (1, 2, 4):
        dt = factor * PYELASTICA_STEP
        t, tip, wall = pe_t, pe_tip, pe_wall
        if factor > 1:
            t, tip, wall = fastest_pyelastica(case, dt)
        steps = int(round(case.t_end / dt))
        if np.isnan(wall):
            print(f"   PyElastica dt = {factor} x 0.01 L/n        diverged")
            continue
        error = history_error(t, tip, reference.time, reference.tip)
        pe_rows[factor] = (error, steps, dt, wall)
        print(f"   {'PyElastica dt = ' + str(factor) + ' x 0.01 L/n':<34} {error:10.2e} "
              f"{steps:8d} {dt:12.3e} {wall:8.2f}")
    summary = []
    for scheme in SCHEMES:
        ours_rows = []
        for tolerance in TOLERANCES:
            run = implicit(case, tolerance, scheme, REPEATS)
            error = history_error(run.time, run.tip, reference.time, reference.tip)
            mean = case.t_end / run.steps
            ours_rows.append((tolerance, error, run.steps, mean, run.wall_time))
            print(f"   {scheme + ', tolerance ' + format(tolerance, 'g'):<34} {error:10.2e} "
                  f"{run.steps:8d} {mean:12.3e} {run.wall_time:8.2f}")
        print(f"   {scheme}: ratios at equal accuracy (the loosest tolerance at least as "
              f"accurate):")
        for factor, (error, _, dt, wall) in pe_rows.items():
            match = [r for r in ours_rows if r[1] <= error]
            if not match:
                print(f"   PyElastica {factor} x: no tolerance tried reaches {error:.2e} L")
                continue
            tolerance, our_error, our_steps, our_step, our_wall = match[0]
            print(f"   vs PyElastica {factor} x ({error:.1e} L): tolerance {tolerance:g} "
                  f"({our_error:.1e} L): mean step {our_step / dt:.0f} x larger, "
                  f"wall time {wall / our_wall:.0f} x less")
            if factor == 1:
                summary.append((scheme, error, our_error, our_step / dt, wall / our_wall))
    print(f"   side by side at PyElastica's step ({case.name}):")
    print(f"   {'scheme':<18} {'PyElastica error/L':>18} {'ours error/L':>12} "
          f"{'step ratio':>10} {'wall ratio':>10}")
    for scheme, error, our_error, step_ratio, wall_ratio in summary:
        print(f"   {scheme:<18} {error:18.2e} {our_error:12.2e} {step_ratio:10.0f} "
              f"{wall_ratio:10.0f}")


def to_rest(case: Case, gap: float = 1e-6) -> None:
    """The damped run as a way to statics: when is the tip within ``gap`` L of the static
    solver's for good, after how many steps and how much wall time."""
    static = solve(our_rod(), Loads(tip_force=[0, 0, -FE], chamber_forces=([FC],)),
                   settings=SolverSettings(method="discrete"))

    def settled(times, tips) -> int:
        far = np.flatnonzero(np.linalg.norm(tips - static.tip, axis=1) > gap * LENGTH)
        return int(far[-1]) + 1 if far.size else 0

    pe_t, pe_tip, pe_wall = fastest_pyelastica(case, PYELASTICA_STEP)
    k = settled(pe_t, pe_tip)
    pe_time = pe_t[k]
    pe_steps = int(round(pe_time / PYELASTICA_STEP))
    pe_cost = pe_wall * pe_steps / round(case.t_end / PYELASTICA_STEP)
    print(f"5. damped to statics ({case.name}): tip within {gap:g} L of the static solver's "
          f"from t = {pe_time:.3f} s on in PyElastica ({pe_steps} steps, {pe_cost:.2f} s wall)")
    for scheme in SCHEMES:
        for tolerance in (1e-4, 1e-5, 1e-6):
            run = implicit(case, tolerance, scheme, REPEATS)
            k = settled(run.time, run.tip)
            if k >= len(run.time):
                print(f"   {scheme} tolerance {tolerance:g}: not within {gap:g} L by "
                      f"{case.t_end} s")
                continue
            cost = run.wall_time * k / run.steps
            print(f"   {scheme} tolerance {tolerance:g}: from t = {run.time[k]:.3f} s on, {k} "
                  f"steps ({pe_steps / max(k, 1):.0f} x fewer), {cost:.3f} s wall "
                  f"({pe_cost / cost:.0f} x less)")


def acceptance() -> None:
    print("4. acceptance numbers")
    slender = Section.isotropic(bending=1.0, torsion=1.0, axial=1e5, shear=1e5,
                                linear_density=1.0)
    rod = Rod((Module(1.0, 16, slender),), base_directors=HORIZONTAL)
    omega = euler_bernoulli_omega(1.0, 1.0, 1.0)
    run = simulate(rod, LoadHistory.constant(Loads(gravity=[0, 0, -0.08])),
                   t_end=3 * 2 * np.pi / omega)
    measured, _ = first_mode_omega(run.time, run.tip[:, 2], omega)
    print(f"   period, slender cantilever (16 elements): {omega / measured - 1:+.3%} from "
          f"Euler-Bernoulli")
    bending, shear = SECTION.bend_twist[1], SECTION.shear_stretch[0]
    rotary = DEFAULT_MODULE["density"] * bending / DEFAULT_MODULE["youngs_modulus"]
    timoshenko = timoshenko_omega(bending, shear, SECTION.linear_density, rotary, LENGTH)
    for elements in (20, 50):
        robot = Rod((Module(LENGTH, elements, SECTION),), base_directors=HORIZONTAL)
        run = simulate(robot, LoadHistory.constant(Loads(gravity=[0, 0, -9.81])), t_end=0.4)
        measured, _ = first_mode_omega(run.time, run.tip[:, 2], timoshenko)
        print(f"   period, default robot horizontal under gravity ({elements} elements): "
              f"{timoshenko / measured - 1:+.3%} from Timoshenko, "
              f"{OMEGA_1 / measured - 1:+.2%} from Euler-Bernoulli "
              f"(Timoshenko itself {OMEGA_1 / timoshenko - 1:+.2%})")
    for law in ("linear", "pyelastica"):
        robot = Rod((Module(LENGTH, ELEMENTS, SECTION),), constitutive=law)
        loads = Loads(tip_force=[0, 0, -FE], chamber_forces=([FC],), gravity=[0, 0, -9.81])
        static = solve(robot, loads, settings=SolverSettings(method="discrete"))
        for scheme in SCHEMES:
            run = simulate(robot, LoadHistory.constant(loads), t_end=1.5,
                           damping=Damping.ratio(1.0, OMEGA_1),
                           settings=DynamicsSettings(scheme=scheme))
            gap = np.abs(run.final.positions - static.positions).max() / LENGTH
            print(f"   damped end state vs static solver ({law}, {scheme}, {ELEMENTS} elements, "
                  f"t = 1.5 s): {gap:.1e} L in {run.steps} steps, {run.wall_time:.2f} s")
    rod = Rod((Module(1.0, 12, slender),), base_directors=HORIZONTAL)
    bent = solve(rod, Loads(tip_force=[0, 0, -1.0]), settings=SolverSettings(method="discrete"))
    period = 2 * np.pi / omega
    for per_period in (25, 50):
        run = simulate(rod, LoadHistory.constant(Loads()), t_end=100 * period,
                       initial=RodState.at_rest(rod, bent),
                       settings=DynamicsSettings(time_step=period / per_period, adaptive=False,
                                                 record_every=5))
        energy = run.kinetic_energy + run.potential_energy
        drift = np.abs(energy - energy[0]).max() / energy[0]
        last = np.abs(energy[-len(energy) // 10 :] - energy[0]).max() / energy[0]
        print(f"   energy, undamped midpoint, 100 periods at {per_period} steps/period: "
              f"max {drift:.2e} of E0 (last 10 periods {last:.2e}), {run.wall_time:.2f} s")


if __name__ == "__main__":
    pyelastica_run(CASES[0], PYELASTICA_STEP * 4)  # compile PyElastica's kernels
    implicit(CASES[0], 1e-4)  # load softreach's compiled kernels
    for case in CASES:
        comparison(case)
    for case in CASES:
        to_rest(case)
    acceptance()
