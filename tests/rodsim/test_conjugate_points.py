"""Stability from the Jacobi equations of a shooting solution: conjugate points.

Expectations are derived by hand: on a straight column under a dead compression P the Jacobi
fields that start at the free tip with dtheta = 1, dm = 0 solve EI_i theta'' + P theta = 0,
so T(sigma) = diag(cos(k_1 (L - sigma)), cos(k_2 (L - sigma)), 1) with k_i = sqrt(P / EI_i);
its determinant is least at the clamp. The discrete tangent's inertia is the reference for the
number of unstable modes (rodsim.stability).
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from rodsim import (
    LoadFamily,
    Loads,
    Module,
    Rod,
    Section,
    SolverSettings,
    StabilityTest,
    frame_from_direction,
    solve_path,
    tube_bundle,
)
from rodsim.shooting import ShootingSolver

from .conftest import DEFAULT_MODULE, DISCRETE, PLANAR_SECTION, TANGENT
from .test_stability import shear_stretch_critical_load

UP = frame_from_direction(np.array([0.0, 0.0, 1.0]))
TIP_DOWN = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]),))
#: Two bending planes of stiffness 1 and 2 N m^2 on a 1 m column: Euler loads pi^2/4 and pi^2/2.
UNEQUAL = Section(bend_twist=[1.0, 2.0, 3.0], shear_stretch=[1e9, 1e9, 1e9], linear_density=1.0)


def column(section: Section, elements: int = 50, length: float = 1.0) -> ShootingSolver:
    """A column standing on its clamp (along +z), compressed by the tip load."""
    return ShootingSolver(Rod((Module(length, elements, section),), base_directors=UP), TIP_DOWN)


def test_an_unloaded_rod_has_no_conjugate_point_and_the_margin_one():
    solver = column(UNEQUAL)
    assert solver.solve([0.0]).converged
    crossings, margin, change = solver.conjugate_points()
    assert crossings == 0
    assert margin == pytest.approx(1.0, abs=1e-12)
    assert change == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("load", [0.5, 1.0, 2.0])
def test_a_compressed_column_s_margin_is_the_product_of_the_two_cosines(load):
    solver = column(UNEQUAL)
    assert solver.solve([load]).converged
    crossings, margin, _ = solver.conjugate_points()
    expected = np.cos(np.sqrt(load)) * np.cos(np.sqrt(load / 2.0))
    # RK4's error is of the order (k h)^4 (k = sqrt(P / EI), h = L / steps); 1/EA = 1e-9 / N
    assert margin == pytest.approx(expected, abs=(np.sqrt(load) / solver.steps) ** 4)
    assert crossings == 0


def test_the_margin_converges_at_the_fourth_order_of_rk4():
    errors = []
    for steps in (10, 20, 40):
        rod = Rod((Module(1.0, 50, UNEQUAL),), base_directors=UP)
        solver = ShootingSolver(rod, TIP_DOWN, steps=steps)
        assert solver.solve([2.0]).converged
        errors.append(solver.conjugate_points()[1] - np.cos(np.sqrt(2.0)) * np.cos(1.0))
    orders = np.log2(np.abs(errors[:-1]) / np.abs(errors[1:]))
    assert orders == pytest.approx([4.0, 4.0], abs=0.1)


@pytest.mark.parametrize(("load", "modes"), [(2.3, 0), (2.6, 1), (4.8, 1), (5.1, 2), (8.0, 2)])
def test_each_bending_plane_past_its_euler_load_adds_an_unstable_mode(load, modes):
    # Euler loads pi^2/4 = 2.467 N and pi^2/2 = 4.935 N (EI = 1 and 2 N m^2, L = 1 m)
    solver = column(UNEQUAL)
    assert solver.solve([load]).converged  # the straight state, unstable past the first
    assert solver.conjugate_points()[0] == modes
    assert solver.stability(np.array([1.0, load]))[0] == modes  # the discrete tangent agrees


def test_the_margin_vanishes_at_the_shear_and_stretch_corrected_euler_load():
    base = tube_bundle(**DEFAULT_MODULE)
    bending, shear, axial = base.bend_twist[0], base.shear_stretch[0], base.shear_stretch[2]
    # the second plane made 1.5 times as stiff, so that the first crossing is a simple one
    section = Section(
        bend_twist=[bending, 1.5 * bending, base.bend_twist[2]],
        shear_stretch=base.shear_stretch,
        linear_density=base.linear_density,
    )
    solver = column(section, length=0.108)
    expected = shear_stretch_critical_load(bending, shear, axial, 0.108)

    def margin(load: float) -> float:
        assert solver.solve([load], cold=True).converged
        return solver.conjugate_points()[1]

    critical = brentq(margin, 0.5 * expected, 1.2 * expected, xtol=1e-12)
    assert critical == pytest.approx(expected, rel=1e-6)


def test_the_planar_over_curled_robot_is_unstable_out_of_plane_where_the_tangent_says():
    # the default robot with 5 N at its tip, pressurised far past the study's range and kept
    # planar (warm starts from the planar states): a sideways mode is unstable from between
    # 48 and 50 N to between 64 and 66 N (the discrete tangent's inertia, test_stability)
    rod = Rod((Module(0.108, 50, tube_bundle(**DEFAULT_MODULE)),))
    family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
    solver = ShootingSolver(rod, family)
    modes, reference = [], []
    chamber_forces = np.arange(0.0, 70.0, 2.0)
    for chamber_force in chamber_forces:
        assert solver.solve([5.0, chamber_force]).converged
        modes.append(solver.conjugate_points()[0])
        reference.append(solver.stability(np.array([1.0, 5.0, chamber_force]))[0])
    assert modes == reference
    assert chamber_forces[np.flatnonzero(modes)].tolist() == list(range(50, 66, 2))


def test_approaching_a_fold_the_margin_falls_to_zero_with_the_tangent_s():
    # out-of-plane modes made stiff: the planar over-curled state folds back near Fc = 55.8 N
    # (a limit point, test_stability): no mode is unstable before it, and both margins vanish
    rod = Rod((Module(0.108, 50, PLANAR_SECTION),))
    family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
    solver = ShootingSolver(rod, family)
    margins, tangent_margins = [], []
    for chamber_force in [50.0, 55.0, 55.5, 55.7, 55.8]:
        assert solver.solve([5.0, chamber_force]).converged
        crossings, margin, _ = solver.conjugate_points()
        modes, tangent_margin = solver.stability(np.array([1.0, 5.0, chamber_force]))
        assert crossings == modes == 0
        margins.append(margin)
        tangent_margins.append(tangent_margin)
    assert np.all(np.diff(margins) < 0) and np.all(np.diff(tangent_margins) < 0)
    assert margins[-1] < 0.05 * margins[0] and tangent_margins[-1] < 0.05 * tangent_margins[0]


def test_every_state_of_the_study_s_grid_is_certified_as_the_tangent_certifies_it():
    # the default robot hanging, Fe 0-6 N and Fc 0-10 N (the study's box): in tension the
    # tip-started fields grow towards the clamp (cosh, not cos), so det T is least, 1, at the tip
    # (unloaded but bent, T only rotates: det T = 1 up to RK4's error in a rotation, 20 steps
    # of (kappa h)^5 / 120 with kappa L <= 1 rad over the box, 5e-8)
    rod = Rod((Module(0.108, 50, tube_bundle(**DEFAULT_MODULE)),))
    family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
    solver = ShootingSolver(rod, family)
    for chamber_force in np.linspace(0.0, 10.0, 11):
        for tip_load in np.linspace(0.0, 6.0, 13):
            assert solver.solve([tip_load, chamber_force]).converged
            crossings, margin, _ = solver.conjugate_points()
            modes = solver.stability(np.array([1.0, tip_load, chamber_force]))[0]
            assert crossings == modes == 0
            assert margin >= 1.0 - 5e-8


def test_the_path_walk_certifies_the_study_s_grid_by_conjugate_points_alone():
    # the default robot hanging (tension): every margin is 1, far from the threshold, so no
    # state needs the tangent, and the verdicts are the tangent's
    rod = Rod((Module(0.108, 50, tube_bundle(**DEFAULT_MODULE)),))
    family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
    cases = np.array([(fe, fc) for fc in np.linspace(0, 10, 11) for fe in np.linspace(0, 6, 13)])
    ours = solve_path(rod, family, cases)
    reference = solve_path(rod, family, cases, settings=TANGENT)
    assert (ours.stability_test == StabilityTest.CONJUGATE_POINTS).all()
    assert ours.stable.all() and reference.stable.all()
    assert np.isnan(ours.stability_margin).all()
    assert np.array_equal(ours.positions, reference.positions)


def test_a_column_swept_past_buckling_is_handed_to_the_tangent_before_its_critical_load():
    # round section: both planes buckle at once, a double conjugate point that det T touches
    # without a sign change; det T = cos^2(pi/2 sqrt(P / P_cr)) falls below the certificate's
    # 0.05 at 0.73 P_cr, from where the tangent decides and the critical load is the tangent's
    section = tube_bundle(**DEFAULT_MODULE)
    rod = Rod((Module(0.108, 50, section),), base_directors=UP)
    loads = np.arange(0.0, 4.01, 0.25)[:, None]
    ours = solve_path(rod, TIP_DOWN, loads)
    reference = solve_path(rod, TIP_DOWN, loads, settings=TANGENT)
    critical = shear_stretch_critical_load(
        section.bend_twist[0], section.shear_stretch[0], section.shear_stretch[2], 0.108
    )
    assert np.array_equal(ours.stable, reference.stable) and ours.stable.all()
    conjugate = ours.stability_test == StabilityTest.CONJUGATE_POINTS
    assert (loads[conjugate, 0] < 0.73 * critical).all()
    assert (loads[~conjugate, 0] > 0.6 * critical).all()
    crossed = np.flatnonzero(ours.critical_kind == 1)
    assert crossed.size == 1
    located = ours.critical_values[crossed[0], 0]
    assert located == reference.critical_values[crossed[0], 0]
    # the discrete tangent's second-order error at 50 elements, (pi / 2n)^2 / 12 = 8e-5
    assert located == pytest.approx(critical, rel=1e-4)


@pytest.mark.parametrize("settings", [None, TANGENT, DISCRETE], ids=["conjugate", "tangent",
                                                                    "discrete"])
def test_a_path_solved_for_its_tips_alone_is_the_full_path_s_tips_bit_for_bit(settings):
    # the over-curled robot past its out-of-plane bifurcation: cases certified, handed to the
    # tangent and to the discrete solver, with a critical point located; Fc then Fe varied so
    # that the walk leaves the line of its last cases (the predictor needs the last shape)
    rod = Rod((Module(0.108, 50, tube_bundle(**DEFAULT_MODULE)),))
    family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
    cases = np.array([(5.0, fc) for fc in np.arange(40.0, 58.0, 2.0)] + [(4.0, 56.0), (3.0, 54.0)])
    full = solve_path(rod, family, cases, settings=settings)
    tips = solve_path(rod, family, cases, settings=settings, tip_only=True)
    assert (full.critical_kind == 1).sum() == 1
    assert tips.positions.shape == (len(cases), 1, 3) and tips.directors.shape[1] == 0
    assert np.array_equal(tips.positions[:, 0], full.tip)
    for name in ("status", "iterations", "unstable_modes", "stability_test", "critical_kind"):
        assert np.array_equal(getattr(tips, name), getattr(full, name))
    for name in ("residual", "stability_margin", "conjugate_margin", "critical_values"):
        assert np.array_equal(getattr(tips, name), getattr(full, name), equal_nan=True)


def test_a_simple_critical_load_is_located_on_the_shooting_path_at_fourth_order():
    # unequal bending planes: the conjugate point is simple, det T changes sign, and the
    # bisection runs on shooting solutions (RK4: 20 steps leave ~1e-6 here); with the tangent
    # the discrete solver locates it, at its second order, (pi / 2n)^2 / 12 = 8e-5 at 50
    loads = np.arange(0.0, 3.01, 0.25)[:, None]
    critical = shear_stretch_critical_load(1.0, 1e9, 1e9, 1.0)
    located = {}
    for name, settings in (("conjugate", None), ("tangent", TANGENT)):
        path = solve_path(column(UNEQUAL).rod, TIP_DOWN, loads, settings=settings)
        crossed = np.flatnonzero(path.critical_kind == 1)
        assert crossed.size == 1 and path.stable.all()
        located[name] = path.critical_values[crossed[0], 0]
    assert located["conjugate"] == pytest.approx(critical, rel=1e-5)
    assert located["tangent"] == pytest.approx(critical, rel=1e-4)
    assert abs(located["conjugate"] - critical) < abs(located["tangent"] - critical)


@pytest.mark.slow  # four paths to a bifurcation, one at 80 RK4 steps, one at 100 elements: 12-25 s
def test_the_over_curled_robot_s_bifurcation_by_shooting_is_the_discrete_solvers_limit():
    # the out-of-plane bifurcation of the robot pressurised far past the study (kappa L ~ 5):
    # located on the shooting path it barely moves with the RK4 steps (fourth order); the
    # discrete solver's location converges to it at second order in the elements
    family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
    values = np.column_stack([np.full(8, 5.0), np.arange(40.0, 56.0, 2.0)])

    def critical(elements: int, settings) -> float:
        rod = Rod((Module(0.108, elements, tube_bundle(**DEFAULT_MODULE)),))
        path = solve_path(rod, family, values, settings=settings)
        crossed = np.flatnonzero(path.critical_kind == 1)
        assert crossed.size == 1 and path.stable.all()
        return float(path.critical_values[crossed[0], 1])

    limit = critical(50, SolverSettings(shooting_steps=80))
    assert critical(50, None) == pytest.approx(limit, rel=3e-5)  # 20 steps: (kappa h)^4
    coarse, fine = (critical(n, TANGENT) - limit for n in (50, 100))
    assert 3.0 < coarse / fine < 5.0  # second order
    assert abs(fine) / limit < 2e-4
