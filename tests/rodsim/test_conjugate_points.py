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

from rodsim import LoadFamily, Loads, Module, Rod, Section, frame_from_direction, tube_bundle
from rodsim.shooting import ShootingSolver

from .conftest import DEFAULT_MODULE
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
    bending = 0.01476
    section = Section(
        bend_twist=[100 * bending, bending, 1.0],
        shear_stretch=[37.5, 37.5, 180.2],
        linear_density=0.4,
        chamber_positions=[[-0.0113, 0.0]],
    )
    rod = Rod((Module(0.108, 50, section),))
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
    rod = Rod((Module(0.108, 50, tube_bundle(**DEFAULT_MODULE)),))
    family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]), Loads(chamber_forces=([1.0],))))
    solver = ShootingSolver(rod, family)
    for chamber_force in np.linspace(0.0, 10.0, 11):
        for tip_load in np.linspace(0.0, 6.0, 13):
            assert solver.solve([tip_load, chamber_force]).converged
            crossings, margin, _ = solver.conjugate_points()
            modes = solver.stability(np.array([1.0, tip_load, chamber_force]))[0]
            assert crossings == modes == 0
            assert margin >= 1.0 - 1e-12
