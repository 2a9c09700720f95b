"""Paths of load cases: warm starts, failures that do not stop the path, modules in series."""

import numpy as np
import pytest

from rodsim import (
    LoadFamily,
    Loads,
    Module,
    Rod,
    Section,
    Status,
    snake_order,
    solve,
    solve_path,
    tube_bundle,
)

from .conftest import DEFAULT_MODULE, DISCRETE


def test_a_case_that_cannot_converge_is_reported_and_the_path_goes_on(make_rod):
    # PyElastica's stretch law n = EA (e - 1) / e cannot carry a tension beyond EA
    rod = make_rod(10, axial=180.0, constitutive="pyelastica")
    tension = Loads(tip_force=np.array([0.0, 0.0, -1.0]))
    result = solve_path(rod, LoadFamily((tension,)), np.array([[10.0], [500.0], [20.0]]))
    assert result.converged.tolist() == [True, False, True]
    assert Status(int(result.status[1])) is Status.NO_STRETCH
    assert np.isnan(result.positions[1]).all()
    # no dilatation balances the tension, so there is no torque balance to measure: the
    # residual says so (infinite), never a small number that would read as converged
    assert result.residual[1] == np.inf
    # and the next case is solved as if alone: n = EA (e - 1) / e at n = 20 N, EA = 180 N
    # gives the stretch e = 1 / (1 - 20 / 180) = 9 / 8 of the 1 m rod
    assert result.positions[2, -1, 2] == pytest.approx(-9 / 8, rel=1e-12)


def test_warm_started_path_agrees_with_independent_cold_solves():
    section = tube_bundle(**DEFAULT_MODULE)
    rod = Rod((Module(0.108, 30, section),))
    units = [Loads(tip_force=np.array([0, 0, -1.0])), Loads(chamber_forces=(np.array([1.0]),))]
    grid = np.array(np.meshgrid([0.0, 3.0, 6.0], [0.0, 5.0, 10.0], indexing="ij")).reshape(2, -1).T
    order = snake_order((3, 3))
    path = solve_path(rod, LoadFamily(units), grid[order])
    for k, (fe, fc) in enumerate(grid[order]):
        cold = solve(rod, Loads(tip_force=np.array([0, 0, -fe]), chamber_forces=(np.array([fc]),)))
        assert np.abs(path.positions[k] - cold.positions).max() < 1e-9 * 0.108


def test_chamber_one_bends_the_default_rod_toward_plus_x_in_the_xz_plane():
    section = tube_bundle(**DEFAULT_MODULE)
    rod = Rod((Module(0.108, 20, section),))
    tip = solve(rod, Loads(chamber_forces=(np.array([5.0]),))).tip
    assert tip[0] > 0.01
    assert abs(tip[1]) < 1e-12


def test_two_identical_modules_in_series_are_one_module_of_twice_the_length():
    section = Section.isotropic(
        bending=0.015,
        torsion=0.01,
        axial=180.0,
        shear=48.0,
        linear_density=0.4,
        chamber_positions=[[-0.01, 0.0]],
    )
    one = Rod((Module(0.2, 40, section),))
    two = Rod((Module(0.1, 20, section), Module(0.1, 20, section)))
    loads_one = Loads(tip_force=np.array([0.5, 0, -2.0]), chamber_forces=(np.array([3.0]),))
    loads_two = Loads(
        tip_force=np.array([0.5, 0, -2.0]), chamber_forces=(np.array([3.0]), np.array([3.0]))
    )
    assert np.allclose(solve(one, loads_one).positions, solve(two, loads_two).positions, atol=1e-12)


def test_actuating_only_the_first_module_gives_an_arc_then_its_tangent():
    bending, force, offset, length = 0.015, 3.0, 0.01, 0.1
    section = Section.isotropic(
        bending=bending,
        torsion=0.01,
        axial=1e9,
        shear=1e9,
        linear_density=0.4,
        chamber_positions=[[-offset, 0.0]],
    )
    rod = Rod((Module(length, 50, section), Module(length, 50, section)))
    loads = Loads(chamber_forces=(np.array([force]), np.array([0.0])))
    tip = solve(rod, loads).tip
    kappa = force * offset / bending
    angle = kappa * length
    arc_end = np.array([(1 - np.cos(angle)) / kappa, -np.sin(angle) / kappa])
    expected = arc_end + length * np.array([np.sin(angle), -np.cos(angle)])
    # the joint between the modules averages the two rest curvatures over one element:
    # a first-order error of about kappa * l^2 at the junction
    assert np.abs(tip[[0, 2]] - expected).max() < 2 * kappa * (length / 50) ** 2


def test_a_path_started_from_one_of_its_cases_continues_where_it_left_off():
    section = tube_bundle(**DEFAULT_MODULE)
    rod = Rod((Module(0.108, 20, section),))
    family = LoadFamily(
        (Loads(tip_force=np.array([0, 0, -1.0])), Loads(chamber_forces=(np.array([1.0]),)))
    )
    whole = solve_path(rod, family, np.array([[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]]))
    resumed = solve_path(rod, family, np.array([[3.0, 6.0]]), start=whole[1])
    # the same equilibrium, reached from a neighbour instead of along the whole path
    assert np.abs(resumed.tip[0] - whole.tip[2]).max() < 1e-9 * 0.108


def two_segment_elastica_tip(bending, rest_curvature, lengths, load):
    """Tip (x, z) of an inextensible cantilever of two segments, clamped horizontally along +x,
    under a dead tip load ``load`` (N) down: on each segment theta' = kappa0 - P (x_L - x) / B
    (the moment of the tip load about the point s, plus the rest curvature), x' = cos theta,
    z' = sin theta; x_L is found by shooting. Integrated to 1e-13."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    def shoot(tip_x):
        state, start = [0.0, 0.0, 0.0], 0.0
        for b, k0, length in zip(bending, rest_curvature, lengths, strict=True):

            def rhs(s, u, b=b, k0=k0):
                return [np.cos(u[2]), np.sin(u[2]), k0 - load * (tip_x - u[0]) / b]

            state = solve_ivp(
                rhs, (start, start + length), state, method="DOP853", rtol=1e-13, atol=1e-15
            ).y[:, -1]
            start += length
        return state

    tip_x = brentq(lambda xl: shoot(xl)[0] - xl, -2.0, 2.0, xtol=1e-15)
    return shoot(tip_x)[:2]


def test_two_modules_of_different_sections_converge_at_second_order():
    # module 1 is three times stiffer in bending and pressurised; module 2 is passive
    from .conftest import HORIZONTAL

    bending, lengths, offset, force, load = (1.0, 0.3), (0.5, 0.5), 0.01, 50.0, 1.0
    expected = two_segment_elastica_tip(bending, (force * offset / bending[0], 0.0), lengths, load)
    sizes, errors = [10, 20, 40, 80], []
    for n in sizes:
        modules = tuple(
            Module(
                length,
                n // 2,
                Section.isotropic(
                    bending=b,
                    torsion=b,
                    axial=1e10,
                    shear=1e10,
                    linear_density=1.0,
                    chamber_positions=[[-offset, 0.0]],
                ),
            )
            for b, length in zip(bending, lengths, strict=True)
        )
        rod = Rod(modules, base_directors=HORIZONTAL)
        loads = Loads(tip_force=[0, 0, -load], chamber_forces=([force], [0.0]))
        tip = solve(rod, loads, settings=DISCRETE).tip  # the discrete rod's joints
        errors.append(np.hypot(tip[0] - expected[0], tip[2] - expected[1]))
    order = np.polyfit(np.log(1.0 / np.array(sizes)), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.1)
