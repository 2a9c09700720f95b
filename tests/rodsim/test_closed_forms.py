"""The static solver against closed-form solutions of rod theory."""

import numpy as np
import pytest

from rodsim import Loads, Module, Rod, Section, solve, tube_bundle

from .conftest import DEFAULT_MODULE, DISCRETE
from .elastica import cantilever_tip


def observed_order(sizes, errors) -> float:
    """Slope of log(error) against log(element size)."""
    return float(np.polyfit(np.log(sizes), np.log(errors), 1)[0])


@pytest.mark.parametrize("elements", [10, 50])
def test_uniform_rest_curvature_without_load_is_a_circular_arc(make_rod, elements):
    # chamber actuation kappa0 = Fc a / EI; with no load every joint takes kappa0, so each
    # element chord lies along the arc's tangent at its midpoint: nodes sit on the circle up to
    # the chord shortening (kappa l)^2 / 24 per element, accumulated along the rod
    section = tube_bundle(**DEFAULT_MODULE)
    rod = Rod((Module(0.108, elements, section),))
    eq = solve(rod, Loads(chamber_forces=(np.array([10.0]),)))
    kappa = 10.0 * 0.0113 / section.bend_twist[1]
    s = np.linspace(0.0, 0.108, elements + 1)
    exact = np.column_stack([(1 - np.cos(kappa * s)) / kappa, 0 * s, -np.sin(kappa * s) / kappa])
    chord_error = 0.108 * (kappa * 0.108 / elements) ** 2 / 24
    assert eq.converged
    assert np.abs(eq.positions - exact).max() <= 2 * chord_error


def test_tip_moment_bends_the_rod_into_an_arc_of_curvature_m_over_ei(make_rod):
    rod = make_rod(40, bending=2.0)
    moment = 2.0 * np.pi / 2  # quarter circle: kappa L = pi / 2
    eq = solve(rod, Loads(tip_moment=np.array([0.0, -moment, 0.0])))
    radius = 2 / np.pi
    assert np.allclose(eq.tip, [radius, 0.0, -radius], atol=(np.pi / 2 / 40) ** 2 / 24 * 2)


@pytest.mark.parametrize("load_parameter", [0.5, 1.0, 2.0, 5.0, 10.0])
def test_tip_loaded_cantilever_matches_the_elliptic_integral_elastica(make_rod, load_parameter):
    rod = make_rod(50, horizontal=True)
    eq = solve(rod, Loads(tip_force=np.array([0.0, 0.0, -load_parameter])))
    reach, deflection = cantilever_tip(load_parameter)
    assert eq.converged
    assert np.hypot(eq.tip[0] - reach, eq.tip[2] + deflection) <= 1e-3


def test_cantilever_tip_error_converges_at_second_order(make_rod):
    # the discrete rod (the shooting solver's order is tested in test_shooting.py)
    sizes = np.array([12, 25, 50, 100])
    reach, deflection = cantilever_tip(5.0)
    errors = []
    for n in sizes:
        rod = make_rod(int(n), horizontal=True)
        tip = solve(rod, Loads(tip_force=np.array([0, 0, -5.0])), settings=DISCRETE).tip
        errors.append(np.hypot(tip[0] - reach, tip[2] + deflection))
    assert observed_order(1.0 / sizes, errors) == pytest.approx(2.0, abs=0.15)


def test_pyelastica_clamp_is_only_first_order_accurate(make_rod):
    # PyElastica holds the whole first element fixed: half an element of the most bent part
    # of the cantilever is rigid, an O(h) error the half-length clamp joint removes
    sizes = np.array([25, 50, 100])
    reach, deflection = cantilever_tip(1.0)
    errors = []
    for n in sizes:
        rod = make_rod(int(n), horizontal=True, constitutive="pyelastica")
        tip = solve(rod, Loads(tip_force=np.array([0, 0, -1.0]))).tip
        errors.append(np.hypot(tip[0] - reach, tip[2] + deflection))
    assert observed_order(1.0 / sizes, errors) == pytest.approx(1.0, abs=0.15)


def test_axial_tip_load_stretches_the_rod_by_pl_over_ea(make_rod):
    rod = make_rod(20, axial=180.0, length=0.108)
    eq = solve(rod, Loads(tip_force=np.array([0.0, 0.0, -6.0])))
    assert eq.tip[2] == pytest.approx(-0.108 * (1 + 6.0 / 180.0), rel=1e-12)


def test_small_transverse_tip_load_gives_the_timoshenko_deflection(make_rod):
    # shear makes a third of the deflection here, so a missing or wrong shear term fails;
    # the load is small enough that the geometric nonlinearity (~alpha^2) is below 1e-6
    bending, length, shear = 1.0, 1.0, 6.0
    load = 1e-3
    rod = make_rod(100, bending=bending, shear=shear, horizontal=True)
    eq = solve(rod, Loads(tip_force=np.array([0.0, 0.0, -load])))
    expected = load * length**3 / (3 * bending) + load * length / shear
    assert -eq.tip[2] == pytest.approx(expected, rel=1e-3)


def test_horizontal_rod_under_self_weight_sags_by_wl4_over_8ei(make_rod):
    # the static end state of the study's Fig. 3 (damped beam under gravity); small load
    bending, density, g = 1.0, 1e-3, 9.81
    rod = make_rod(100, bending=bending, density=density, horizontal=True)
    eq = solve(rod, Loads(gravity=np.array([0.0, 0.0, -g])))
    w = density * g
    assert -eq.tip[2] == pytest.approx(w / (8 * bending), rel=1e-3)


def test_large_tip_load_converges_on_the_physical_branch(make_rod):
    # PL^2/EI = 20: Newton from the straight rod would wind the rod into a loop; the step cap
    # and load continuation keep the solution on the primary branch (tip above the load line)
    eq = solve(make_rod(50, horizontal=True), Loads(tip_force=np.array([0.0, 0.0, -20.0])))
    reach, deflection = cantilever_tip(20.0)
    assert eq.converged
    assert np.hypot(eq.tip[0] - reach, eq.tip[2] + deflection) <= 2e-3


def test_clamped_free_column_buckles_at_pi2_ei_over_4l2(make_rod):
    # the straight column under axial compression P stays an equilibrium; the smallest
    # eigenvalue of its tangent stiffness changes sign at Euler's critical load
    from rodsim import tangent_stiffness

    rod = make_rod(60, bending=1.0)
    critical = np.pi**2 / 4
    smallest = []
    for factor in (0.95, 1.05):
        loads = Loads(tip_force=np.array([0.0, 0.0, critical * factor]))
        eq = solve(rod, loads)
        tangent = tangent_stiffness(rod, loads, eq)
        smallest.append(np.linalg.eigvals(tangent).real.min())
    assert smallest[0] > 0 > smallest[1]


def test_section_of_three_tubes_has_the_parallel_axis_stiffness():
    s = tube_bundle(**DEFAULT_MODULE)
    area = 3 * np.pi * (0.0075**2 - 0.004**2)
    own = 3 * np.pi / 4 * (0.0075**4 - 0.004**4)
    # three tubes at 120 degrees: sum of squared distances to either bending axis is 3 a^2 / 2
    inertia = own + area / 3 * 1.5 * 0.0113**2
    assert s.shear_stretch[2] == pytest.approx(4.75e5 * area)
    assert s.bend_twist[0] == pytest.approx(4.75e5 * inertia)
    assert s.bend_twist[1] == pytest.approx(4.75e5 * inertia)
    assert s.linear_density == pytest.approx(1100 * area)
    assert s.chamber_area == pytest.approx(np.pi * 0.004**2)


# The default module by hand: three tubes ri = 4 mm, ro = 7.5 mm at a = 11.3 mm from the axis,
# E = 4.75e5 Pa, nu = 0.49, so G = E / (2 (1 + nu)) = 4.75e5 / 2.98 = 159395.97315436242 Pa;
# per tube A = pi (ro^2 - ri^2) = pi * 4.025e-5 m^2. Evaluated in exact rational arithmetic
# (40 digits of pi), not with rodsim.


def test_default_section_twists_as_one_body_with_the_bundles_polar_moment():
    # The tubes tied by the links twist as one body about the robot axis (the model of
    # rodsim.section.tube_bundle): GJ = G sum_i (J_tube + A a^2), the polar moment of each
    # annulus, J_tube = pi (ro^4 - ri^4) / 2 (torsion of a circular tube), moved to the robot
    # axis by the parallel-axis theorem (for the non-circular bundle an upper bound of
    # Saint-Venant's torsion constant)
    #   J_tube = pi / 2 * (3.1640625e-9 - 2.56e-10) = pi * 1.45403125e-9 m^4
    #   A a^2  = pi * 4.025e-5 * 1.2769e-4          = pi * 5.1395225e-9 m^4
    #   J      = 3 pi (1.45403125e-9 + 5.1395225e-9) = pi * 1.978066125e-8 m^4
    #   GJ     = 159395.97315436242 * pi * 1.978066125e-8 = 0.009905308903161222 N m^2
    torsion = 0.009905308903161222
    assert tube_bundle(**DEFAULT_MODULE).bend_twist[2] == pytest.approx(torsion, rel=1e-12)


def test_default_section_shears_with_cowpers_factor_of_a_hollow_circle():
    # Each tube shears with Cowper's coefficient of a hollow circular section (Cowper 1966,
    # J. Appl. Mech. 33:335, Table 1): k = 6 (1 + nu) (1 + m^2)^2 / ((7 + 6 nu) (1 + m^2)^2
    # + (20 + 12 nu) m^2), m = ri / ro = 8 / 15, so m^2 = 64 / 225, (1 + m^2)^2 = 83521 / 50625:
    #   k   = 8.94 * 1.6497975308641975 / (9.94 * 1.6497975308641975 + 25.88 * 64 / 225)
    #       = 14.749189925925926 / (16.398987456790123 + 7.361422222222222)
    #       = 37333887 / 60143537 = 0.6207464486167483
    #   kGA = k G 3 A = 0.6207464486167483 * 159395.97315436242 * pi * 1.2075e-4
    #       = 0.6207464486167483 * 60.46643410653006 = 37.53432423214716 N
    shear = 37.53432423214716
    s = tube_bundle(**DEFAULT_MODULE)
    assert s.shear_stretch[0] == pytest.approx(shear, rel=1e-12)
    assert s.shear_stretch[1] == pytest.approx(shear, rel=1e-12)


def test_exact_jacobian_matches_finite_differences_in_a_bent_twisted_state():
    from rodsim import kernels

    rng = np.random.default_rng(1)
    section = Section(
        bend_twist=[0.02, 0.015, 0.01], shear_stretch=[40.0, 50.0, 180.0], linear_density=0.4
    )
    rod = Rod((Module(0.108, 12, section),))
    loads = Loads(tip_force=np.array([1.0, 2.0, -3.0]), tip_moment=np.array([0.01, -0.02, 0.0]))
    node_forces, moment, kappa0, sigma0 = loads.arrays(rod)
    load_data = (
        kappa0 + rng.normal(size=kappa0.shape),
        sigma0,
        kernels.internal_forces(node_forces),
        moment,
    )
    directors = np.empty((12, 3, 3))
    turns = np.cumsum(rng.normal(size=(rod.free_elements, 3)) * 0.3, axis=0)
    kernels.rotate_elements(rod.initial_directors(), turns, directors)
    w, residual = np.empty((12, 3)), np.empty((rod.free_elements, 3))
    kernels.torque_residual(rod.kernel_data, load_data, directors, w, residual)
    exact = kernels.jacobian_linear(rod.kernel_data, load_data, directors, w, rod.free_elements)
    numeric = kernels.jacobian_blocks(rod.kernel_data, load_data, directors, residual)
    scale = np.abs(exact[1]).max()
    # forward differences with step h = 1e-8 rad are good to ~h * |d2T| + eps / h ~ 1e-7 scale
    for a, b in zip(exact, numeric, strict=True):
        assert np.abs(a - b).max() <= 1e-6 * scale
