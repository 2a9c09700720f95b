"""The fourth-order shooting solver (rodsim.shooting) against closed forms, the discrete
solver's continuum limit and the discrete tangent's stability verdicts."""

import numpy as np
import pytest

from rodsim import (
    LoadFamily,
    Loads,
    Module,
    Rod,
    Section,
    SolverSettings,
    StabilityTest,
    frame_from_direction,
    snake_order,
    solve,
    solve_path,
    tube_bundle,
)
from rodsim.shooting import ShootingSolver, shooting_solve, solve_path_shooting

from .conftest import DEFAULT_MODULE, DISCRETE, HORIZONTAL, PLANAR_SECTION, TANGENT
from .elastica import cantilever_tip
from .test_paths import two_segment_elastica_tip
from .test_stability import TIP_DOWN, shear_stretch_critical_load, standing

SECTION = tube_bundle(**DEFAULT_MODULE)
UNITS = (Loads(tip_force=np.array([0.0, 0.0, -1.0])), Loads(chamber_forces=(np.array([1.0]),)))
NO_CHECK = SolverSettings(check_stability=False)
#: Newton to 1e-12 of the torque scale (near round-off): a tip is then its discretisation's,
#: not where the stopping test left it.
TIGHT = SolverSettings(relative_tolerance=1e-12)
TIGHT_DISCRETE = SolverSettings(method="discrete", relative_tolerance=1e-12)


def default_rod(elements: int = 50, actuation: str = "moment") -> Rod:
    return Rod((Module(0.108, elements, SECTION),), actuation=actuation)


def study_grid(step: float = 1.0) -> np.ndarray:
    fe = np.arange(0.0, 6.0 + 1e-9, step)
    fc = np.arange(0.0, 10.0 + 1e-9, step)
    cases = np.array(np.meshgrid(fe, fc, indexing="ij")).reshape(2, -1).T
    return cases[snake_order((len(fe), len(fc)))]


def observed_order(steps, errors) -> float:
    return float(np.polyfit(np.log(1.0 / np.asarray(steps)), np.log(errors), 1)[0])


def discrete_limit(rod_of, loads, sizes=(200, 400), settings=DISCRETE) -> np.ndarray:
    """Richardson extrapolation of the discrete (second-order) tip: the continuum tip to
    O(h^4)."""
    coarse, fine = (solve(rod_of(n), loads, settings=settings).tip for n in sizes)
    return (4.0 * fine - coarse) / 3.0


def test_tip_error_on_the_study_grid_converges_at_fourth_order():
    rod, cases = default_rod(), study_grid(1.0)
    reference = solve_path_shooting(rod, LoadFamily(UNITS), cases, settings=NO_CHECK, steps=512)
    steps = [4, 8, 16, 32]
    errors = []
    for n in steps:
        path = solve_path_shooting(rod, LoadFamily(UNITS), cases, settings=NO_CHECK, steps=n)
        assert path.converged.all()
        errors.append(np.abs(path.tip - reference.tip).max())
    assert observed_order(steps, errors) >= 3.8
    assert errors[2] < 3e-8  # 16 steps (the default 20: 7.5e-9 m)


def test_the_default_robot_agrees_with_the_discrete_solvers_continuum_limit():
    # Both solvers discretise the same continuum rod. The discrete tip extrapolated from 200
    # and 400 elements is its tip to O(h^4); the shooting tip must approach that limit at
    # RK4's fourth order (halving the step divides the difference by 2^4), which it cannot
    # if the two converge to different rods. Newton runs to 1e-12 here: at the default 1e-10
    # the discrete tip stops ~2e-10 m short of its limit, more than the RK4 error measured.
    loads = Loads(tip_force=np.array([0.0, 0.0, -3.0]), chamber_forces=(np.array([5.0]),))
    limit = discrete_limit(default_rod, loads, settings=TIGHT_DISCRETE)
    coarser = discrete_limit(default_rod, loads, sizes=(100, 200), settings=TIGHT_DISCRETE)
    steps = (32, 64)
    errors = [
        np.abs(shooting_solve(default_rod(), loads, settings=TIGHT, steps=n).tip - limit).max()
        for n in steps
    ]
    # the reference is good enough to measure that: its O(h^4) remainder, |limit - coarser|
    # / (2^4 - 1), is below 1 % of the 64-step difference
    assert np.abs(limit - coarser).max() / 15 < 0.01 * errors[1]
    # the error is C h^4 (1 + O(h)): the observed order from two steps is 4 + O(h)
    assert observed_order(steps, errors) == pytest.approx(4.0, abs=0.15)
    # and at 50 elements the discrete solver is off by its O(h^2) error, ~1e-6 m
    assert np.abs(solve(default_rod(), loads, settings=DISCRETE).tip - limit).max() > 1e-8


def test_all_load_kinds_at_once_agree_with_the_discrete_limit():
    # tip force and moment off-plane, gravity, a distributed force, two chambers, axial
    # actuation: every term of the continuum equations, in 3D
    section = Section(
        bend_twist=[0.02, 0.015, 0.01],
        shear_stretch=[40.0, 50.0, 180.0],
        linear_density=0.4,
        chamber_positions=[[-0.01, 0.0], [0.005, 0.0087]],
    )

    def rod_of(n):
        return Rod((Module(0.108, n, section),), actuation="moment+axial")

    loads = Loads(
        tip_force=np.array([0.5, -0.3, -2.0]),
        tip_moment=np.array([0.01, 0.004, -0.003]),
        gravity=np.array([0.0, 0.0, -9.81]),
        distributed_force=np.array([1.0, 0.5, 0.0]),
        chamber_forces=(np.array([4.0, 2.0]),),
    )
    limit = discrete_limit(rod_of, loads)
    eq = shooting_solve(rod_of(50), loads, steps=64)
    assert eq.converged
    assert np.abs(eq.tip - limit).max() < 1e-9
    assert abs(eq.tip[1]) > 1e-4  # really out of plane


@pytest.mark.parametrize("load_parameter", [0.5, 2.0, 10.0, 20.0])
def test_tip_loaded_cantilever_matches_the_elastica_to_1e8(make_rod, load_parameter):
    # PL^2/EI = 20: Newton from m(0) = 0 would wind the rod into a loop; the predictor (the
    # load's moment on the last shape) keeps it on the primary branch
    rod = make_rod(50, horizontal=True)
    eq = shooting_solve(rod, Loads(tip_force=np.array([0.0, 0.0, -load_parameter])), steps=128)
    reach, deflection = cantilever_tip(load_parameter)
    assert eq.converged and eq.stable
    assert np.hypot(eq.tip[0] - reach, eq.tip[2] + deflection) <= 1e-8


def test_cantilever_error_converges_at_fourth_order(make_rod):
    reach, deflection = cantilever_tip(5.0)
    rod = make_rod(20, horizontal=True)
    steps, errors = [8, 16, 32, 64], []
    for n in steps:
        tip = shooting_solve(rod, Loads(tip_force=np.array([0, 0, -5.0])), steps=n).tip
        errors.append(np.hypot(tip[0] - reach, tip[2] + deflection))
    assert observed_order(steps, errors) == pytest.approx(4.0, abs=0.3)


def test_axial_tip_load_stretches_the_rod_by_pl_over_ea(make_rod):
    rod = make_rod(20, axial=180.0, length=0.108)
    eq = shooting_solve(rod, Loads(tip_force=np.array([0.0, 0.0, -6.0])))
    assert eq.tip[2] == pytest.approx(-0.108 * (1 + 6.0 / 180.0), rel=1e-12)
    assert np.allclose(eq.positions[:, 2], -np.linspace(0, 0.108, 21) * (1 + 6 / 180), rtol=1e-12)


def test_small_transverse_tip_load_gives_the_timoshenko_deflection(make_rod):
    bending, length, shear, load = 1.0, 1.0, 6.0, 1e-3
    rod = make_rod(20, bending=bending, shear=shear, horizontal=True)
    eq = shooting_solve(rod, Loads(tip_force=np.array([0.0, 0.0, -load])))
    expected = load * length**3 / (3 * bending) + load * length / shear
    assert -eq.tip[2] == pytest.approx(expected, rel=1e-5)  # nonlinearity ~ alpha^2 ~ 1e-7


def test_horizontal_rod_under_self_weight_sags_by_wl4_over_8ei(make_rod):
    bending, density, g = 1.0, 1e-4, 9.81
    rod = make_rod(20, bending=bending, density=density, horizontal=True)
    eq = shooting_solve(rod, Loads(gravity=np.array([0.0, 0.0, -g])))
    assert -eq.tip[2] == pytest.approx(density * g / (8 * bending), rel=1e-5)


def test_rest_curvature_gives_the_circular_arc_at_every_node():
    rod = default_rod(10)
    eq = shooting_solve(rod, Loads(chamber_forces=(np.array([10.0]),)), steps=64)
    kappa = 10.0 * 0.0113 / SECTION.bend_twist[1]
    s = np.linspace(0.0, 0.108, 11)
    exact = np.column_stack([(1 - np.cos(kappa * s)) / kappa, 0 * s, -np.sin(kappa * s) / kappa])
    # no chord error here: the nodes are points of the continuum solution (RK4 and the
    # Hermite interpolant between the step nodes: a few 1e-9 m at the default 20 steps)
    assert np.abs(eq.positions - exact).max() < 1e-10
    default = shooting_solve(rod, Loads(chamber_forces=(np.array([10.0]),)))
    assert np.abs(default.positions - exact).max() < 1e-8
    # the directors at element midpoints: d3 is the arc's tangent there
    mid = 0.5 * (s[1:] + s[:-1])
    tangent = np.column_stack([np.sin(kappa * mid), 0 * mid, -np.cos(kappa * mid)])
    assert np.abs(eq.directors[:, 2] - tangent).max() < 1e-9
    assert np.allclose(np.einsum("nij,nkj->nik", eq.directors, eq.directors), np.eye(3))


@pytest.mark.parametrize("settings", [NO_CHECK, DISCRETE], ids=["shooting", "discrete"])
def test_actuation_gains_scale_the_arc_of_a_pressurised_module(settings):
    # unloaded, a chamber force F gives the rest curvature g_b F a / EI and the stretch
    # g_a F / EA: a circular arc of angle kappa0 s and radius (1 + sigma0) / kappa0
    gains = {"bending_gain": 0.6, "axial_gain": 2.5}
    section = tube_bundle(**DEFAULT_MODULE)
    section = Section.isotropic(
        bending=section.bend_twist[0], torsion=section.bend_twist[2],
        axial=section.shear_stretch[2], shear=section.shear_stretch[0], linear_density=0.0,
        chamber_positions=section.chamber_positions, chamber_area=section.chamber_area, **gains,
    )
    rod = Rod((Module(0.108, 50, section),), actuation="moment+axial")
    force = 10.0
    eq = solve(rod, Loads(chamber_forces=(np.array([force]),)), settings=settings)
    kappa = gains["bending_gain"] * force * 0.0113 / section.bend_twist[1]
    sigma = gains["axial_gain"] * force / section.shear_stretch[2]
    theta = kappa * 0.108
    radius = (1.0 + sigma) / kappa
    exact = radius * np.array([1.0 - np.cos(theta), 0.0, -np.sin(theta)])
    # shooting: RK4 at 20 steps, a few 1e-9 m; discrete: its polygon's nodes lie on a circle
    # (kappa0 l)^2 / 24 larger in radius (l = L / 50)
    bound = 1e-8 if settings is NO_CHECK else 2.0 * radius * (kappa * 0.108 / 50) ** 2 / 24
    assert np.abs(eq.tip - exact).max() < bound


def test_two_modules_of_different_sections_match_the_two_segment_elastica():
    bending, lengths, offset, force, load = (1.0, 0.3), (0.5, 0.5), 0.01, 50.0, 1.0
    expected = two_segment_elastica_tip(bending, (force * offset / bending[0], 0.0), lengths, load)
    modules = tuple(
        Module(
            length,
            10,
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
    errors = []
    for steps in (16, 32, 64):
        tip = shooting_solve(rod, loads, steps=steps).tip
        errors.append(np.hypot(tip[0] - expected[0], tip[2] - expected[1]))
    assert errors[2] < 1e-8
    # fourth order across the module joint (2^4 = 16)
    assert errors[0] / errors[1] > 12 and errors[1] / errors[2] > 12


def test_warm_path_agrees_with_cold_single_solves_and_the_fast_entry():
    rod, cases = default_rod(), study_grid(2.0)
    family = LoadFamily(UNITS)
    path = solve_path_shooting(rod, family, cases)
    solver = ShootingSolver(rod, family)
    assert path.converged.all() and path.stable.all()
    for k, (fe, fc) in enumerate(cases):
        loads = Loads(tip_force=np.array([0, 0, -fe]), chamber_forces=(np.array([fc]),))
        cold = shooting_solve(rod, loads)
        assert np.abs(path.positions[k] - cold.positions).max() < 1e-10
        fast = solver.solve([fe, fc])  # warm from the previous case
        assert np.abs(fast.positions - cold.positions).max() < 1e-10
        assert fast.unstable_modes == 0
        assert fast.stability_test == path.stability_test[k] == StabilityTest.CONJUGATE_POINTS
        assert fast.conjugate_margin == pytest.approx(path.conjugate_margin[k], rel=1e-6)
    # a start from a discrete solution (its clamp moment from its shape)
    discrete = solve_path(rod, family, cases[:1], settings=DISCRETE)
    resumed = solver.solve(cases[0], start=discrete[0])
    assert np.abs(resumed.positions - path.positions[0]).max() < 1e-10


@pytest.mark.slow  # a column swept past buckling by both solvers: 13 s
def test_stability_of_the_standing_column_agrees_with_the_discrete_tangent():
    bending, shear, axial = (
        SECTION.bend_twist[0],
        SECTION.shear_stretch[0],
        SECTION.shear_stretch[2],
    )
    expected = shear_stretch_critical_load(bending, shear, axial, 0.108)
    loads = np.arange(0.0, 4.01, 0.25)[:, None]
    rod = standing(SECTION)
    ours = solve_path_shooting(rod, LoadFamily((TIP_DOWN,)), loads, settings=TANGENT)
    theirs = solve_path(rod, LoadFamily((TIP_DOWN,)), loads, settings=DISCRETE)
    assert ours.stable.all()
    # before the critical load: the same verdicts, and the margin is the lowest eigenvalue of
    # the discrete tangent (dense check: bending, lowered by the compression, takes over from
    # torsion as the lowest mode at about 1.2 N)
    below = np.flatnonzero(loads[:, 0] < expected)
    assert (ours.unstable_modes[below] == theirs.unstable_modes[below]).all()
    for k in below:
        case = Loads(tip_force=np.array([0.0, 0.0, -loads[k, 0]]))
        exact = lowest_eigenvalue(rod, case, theirs[k])
        # (inverse iteration stops on a Rayleigh-quotient change of 1e-7: near the crossing
        # of the two lowest modes that leaves ~1e-5)
        assert ours.stability_margin[k] == pytest.approx(exact, rel=1e-4)
    # past it the discrete solver takes over: it locates the bifurcation and buckles the rod
    crossed = np.flatnonzero(ours.critical_kind == 1)
    assert crossed.size == 1
    assert ours.critical_values[crossed[0], 0] == pytest.approx(expected, rel=5e-3)
    assert np.allclose(ours.critical_values[crossed[0]], theirs.critical_values[crossed[0]])
    assert np.abs(ours.tip[-1] - theirs.tip[-1]).max() < 1e-9


def lowest_eigenvalue(rod, loads, equilibrium) -> float:
    """The margin by a dense eigensolver: lowest eigenvalue of the symmetric discrete tangent
    in the metric of the element lengths, in units of EI / L^2."""
    from rodsim import tangent_stiffness

    k = tangent_stiffness(rod, loads, equilibrium)
    w = np.sqrt(np.repeat(rod.rest_lengths[rod.elements - rod.free_elements :], 3))
    k = 0.5 * (k + k.T) / np.outer(w, w)
    return float(np.linalg.eigvalsh(k)[0] / rod.bending_scale)


def test_margins_of_a_bent_robot_agree_with_the_discrete_solvers():
    rod, cases = default_rod(), study_grid(3.0)
    ours = solve_path_shooting(rod, LoadFamily(UNITS), cases, settings=TANGENT)
    theirs = solve_path(rod, LoadFamily(UNITS), cases, settings=DISCRETE)
    assert (ours.unstable_modes == theirs.unstable_modes).all()
    for k, (fe, fc) in enumerate(cases):
        loads = Loads(tip_force=np.array([0, 0, -fe]), chamber_forces=(np.array([fc]),))
        # the margin reported is the discrete tangent's at the continuum state...
        assert ours.stability_margin[k] == pytest.approx(
            lowest_eigenvalue(rod, loads, ours[k]), rel=1e-5
        )
        # ...which is O(h^2) from the discrete equilibrium: the margins agree to ~1e-6
        assert ours.stability_margin[k] == pytest.approx(
            lowest_eigenvalue(rod, loads, theirs[k]), rel=1e-5
        )


def test_the_pyelastica_law_is_left_to_the_discrete_solver(make_rod):
    with pytest.raises(ValueError, match="linear law"):
        ShootingSolver(make_rod(10, constitutive="pyelastica"), LoadFamily(UNITS[:1]))


def test_an_upside_down_clamp_frame_and_a_base_offset_are_honoured():
    base = np.array([0.1, -0.2, 0.3])
    frame = frame_from_direction(np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    rod = Rod((Module(0.108, 20, SECTION),), base_position=base, base_directors=frame)
    loads = Loads(tip_force=np.array([0.3, 0.0, -2.0]), chamber_forces=(np.array([4.0]),))
    ours = shooting_solve(rod, loads, steps=64)

    def rod_of(n):
        return Rod((Module(0.108, n, SECTION),), base_position=base, base_directors=frame)

    assert np.abs(ours.tip - discrete_limit(rod_of, loads)).max() < 1e-9
    assert np.allclose(ours.positions[0], base)


def test_a_fold_is_handed_to_the_discrete_solver_and_the_path_resumes_by_shooting():
    # test_stability's fold: the planar over-curled state folds and the rod snaps through
    rod = Rod((Module(0.108, 50, PLANAR_SECTION),))
    family = LoadFamily((TIP_DOWN, Loads(chamber_forces=([1.0],))))
    forces = np.arange(50.0, 60.5, 1.0)
    values = np.column_stack([np.full_like(forces, 5.0), forces])
    # (64 steps: the curled rod has kappa L ~ 5 rad, ~1e-5 m at the default 20)
    ours = solve_path_shooting(rod, family, values, steps=64)
    theirs = solve_path(rod, family, values, settings=DISCRETE)
    folds = np.flatnonzero(ours.critical_kind == 2)
    assert folds.tolist() == np.flatnonzero(theirs.critical_kind == 2).tolist()
    assert folds.size == 1
    assert ours.critical_values[folds[0]] == pytest.approx(theirs.critical_values[folds[0]])
    assert ours.stable.all()
    # after the snap, shooting again: the continuum solution, not the discrete one
    after = folds[0] + 2
    polished = ShootingSolver(rod, family, steps=64).solve(values[after], start=ours[after])
    assert np.abs(ours.tip[after] - polished.tip).max() < 1e-8
    assert np.abs(theirs.tip[after] - polished.tip).max() > 1e-6
