"""Sensitivities of a static state (rodsim.sensitivity) against closed forms and re-solves."""

from dataclasses import replace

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
    chamber_layout,
    sensitivities,
    solve,
    solve_path,
    tangent_stiffness,
    tube_bundle,
)
from rodsim.markers import marker_positions

from .conftest import DEFAULT_MODULE, DISCRETE, HORIZONTAL

#: Newton converged to 1e-13 of the torque scale: the re-solved states are good to ~1e-13
#: relative, so their central differences at step 1e-4 carry ~1e-9 relative round-off.
TIGHT = SolverSettings(method="discrete", relative_tolerance=1e-13)
#: The shooting solver at the same tolerance (its torque misfit at the tip).
TIGHT_SHOOTING = SolverSettings(relative_tolerance=1e-13)
#: Relative step of the central differences of whole solves: truncation (H/p)^2 |p^2 f'''/
#: 6 f'| ~ 1e-8 times the problem's nonlinearity (O(1)), round-off 1e-13 / 1e-4 = 1e-9.
SOLVE_STEP = 1e-4
#: The default module's section (tests/rodsim/conftest.py), the centre of the random robots.
DEFAULT = tube_bundle(**DEFAULT_MODULE)


def cantilever(n: int):
    """``build`` of a horizontal cantilever, ``p = (EI N m^2, F N, L m)``, a tip force F down."""

    def build(p):
        bending, force, length = p
        section = Section.isotropic(
            bending=bending, torsion=bending, axial=1e12, shear=6.0, linear_density=1.0
        )
        rod = Rod((Module(length, n, section),), base_directors=HORIZONTAL)
        return rod, Loads(tip_force=np.array([0.0, 0.0, -force]))

    return build


def test_cantilever_tip_sensitivities_are_the_discrete_timoshenko_deflections_derivatives():
    # The discrete rod's small-load deflection, summed element by element: joint j carries
    # the curvature F (L - s_j) / EI over its length (l/2 at the clamp, l inside), element i
    # turns by their sum, the tip moves by sum l theta_i = F l^3 / EI (n^3/3 + n/6), i.e.
    # F L^3 / (3 EI) (1 + 1 / (2 n^2)), plus the exact shear F L / kGA. Its derivatives in
    # EI, F, L (n fixed) are expected to 1e-6: the geometric nonlinearity is (F L^2/EI)^2
    # ~ 1e-8 at F = 1e-4 N, the differences ~1e-9; the continuum's would be 1/(2 n^2) =
    # 2e-4 off at n = 50, which this tolerance tells apart.
    n, kga = 50, 6.0
    p = np.array([1.3, 1e-4, 0.9])
    bending, force, length = p
    build = cantilever(n)
    out = sensitivities(build, p, solve(*build(p), settings=DISCRETE), margin=False,
                        settings=DISCRETE)
    factor = 1.0 + 1.0 / (2 * n**2)
    expected = -np.array(
        [
            -force * length**3 / (3 * bending**2) * factor,
            length**3 / (3 * bending) * factor + length / kga,
            force * length**2 / bending * factor + force / kga,
        ]
    )
    assert out.d_tip[2] == pytest.approx(expected, rel=1e-6)
    # the other components: the load is in the x-z plane, and shortening is second order
    assert np.abs(out.d_tip[1]).max() <= 1e-12


def random_robot(seed: int):
    """``(build, p)`` of a random two-module robot hanging along -z: each module's EI, GJ,
    kGA, EA within +-30 % of the default module's, its length, the chamber offset, a tip
    load of 0-6 N in a random direction and 0-10 N in chambers 1 and 2 of the first module.

    ``p = (EI, GJ, kGA, EA of module 1, the same of module 2, L1, L2 m, offset m, tip force
    (3) N, Fc1, Fc2 N)``.
    """
    rng = np.random.default_rng(seed)
    stiffness = np.tile(np.r_[DEFAULT.bend_twist[1:], DEFAULT.shear_stretch[1:]], 2)
    direction = rng.normal(size=3)
    p = np.concatenate(
        [
            stiffness * rng.uniform(0.7, 1.3, size=8),
            rng.uniform(0.08, 0.13, size=2),
            [0.0113 * rng.uniform(0.8, 1.2)],
            rng.uniform(0.0, 6.0) * direction / np.linalg.norm(direction),
            rng.uniform(0.0, 10.0, size=2),
        ]
    )

    def build(p):
        modules = []
        for k in range(2):
            bending, torsion, shear, axial = p[4 * k : 4 * k + 4]
            section = Section.isotropic(
                bending=bending,
                torsion=torsion,
                axial=axial,
                shear=shear,
                linear_density=DEFAULT.linear_density,
                chamber_positions=chamber_layout(3, p[10]),
            )
            modules.append(Module(p[8 + k], 20, section))
        chambers = (np.array([p[14], p[15], 0.0]), np.zeros(3))
        return Rod(tuple(modules)), Loads(tip_force=p[11:14], chamber_forces=chambers)

    return build, p


def resolved_differences(build, p, quantity, settings=TIGHT):
    """Central differences of ``quantity(rod, loads, solution)`` over whole re-solves by the
    solver of ``settings``, one column (the last axis) per parameter, step ``SOLVE_STEP
    max(|p_j|, 1e-3)``."""
    columns = []
    for j in range(p.size):
        h = SOLVE_STEP * max(abs(p[j]), 1e-3)
        values = []
        for sign in (1, -1):
            q = p.copy()
            q[j] += sign * h
            rod, loads = build(q)
            values.append(quantity(rod, loads, solve(rod, loads, settings=settings)))
        columns.append((values[0] - values[1]) / (2 * h))
    return np.stack(columns, axis=-1)


def effects(derivatives: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``p_j d/dp_j``: the change of each quantity per relative change of each parameter
    (a parameter at zero counts as 1), in the quantity's units."""
    return derivatives * np.where(p != 0.0, np.abs(p), 1.0)


def within(computed, reference, p, floor: float) -> bool:
    """Whether every component of the effects agrees to 1e-6 of the largest effect of its
    parameter on those quantities, or to ``floor`` (the differences' round-off, in the
    quantities' units) where that is larger."""
    got, want = effects(computed, p), effects(reference, p)
    axes = tuple(range(want.ndim - 1))
    allowed = 1e-6 * np.abs(want).max(axis=axes, keepdims=True) + floor
    return bool(np.all(np.abs(got - want) <= allowed))


MARKERS = np.array([0.03, 0.108, 0.17])
OFFSETS = np.array([[0.01, 0.0, 0.0], [0.0, 0.012, 0.0], [0.0, 0.0, 0.0]])
EPS = np.finfo(float).eps
#: The position round-off of the sensitivities per relative change of a parameter, per m of
#: rod: ten times eps / (2 h) at their step h = 1e-6 (see the test below).
ROUND_OFF = 10 * EPS / 2e-6


def shot(build, p):
    """The shooting solver's state of ``build(p)`` at TIGHT_SHOOTING, checked to be its own
    (certified by its conjugate-point test, not handed to the discrete solver)."""
    eq = solve(*build(p), settings=TIGHT_SHOOTING)
    assert eq.stability_test == StabilityTest.CONJUGATE_POINTS
    return eq


#: The random robots by each solver: seed 0's cold shooting solve hands over to the discrete
#: solver (tested below), so the shooting solver's own states are those of seeds 1 and 2.
SOLVED = [(0, TIGHT), (1, TIGHT), (2, TIGHT), (1, TIGHT_SHOOTING), (2, TIGHT_SHOOTING)]


@pytest.mark.parametrize(("seed", "settings"), SOLVED)
def test_tip_and_marker_sensitivities_match_central_differences_of_whole_solves(seed, settings):
    # Relative error 1e-6 per parameter. Where a parameter barely moves a point (GJ moves
    # the tip by nm) both difference schemes resolve its effect only to their round-off,
    # eps |x| / (2 h) per relative change of p_j: eps L / 2e-6 ~ 2e-11 m for the
    # sensitivities' step 1e-6 (allowed: ten times that, for the sum over the elements),
    # 100 times less for the re-solves' 1e-4 (their states are good to ~eps). Measured
    # (seeds 0-2): 9.4e-8 relative at most on the 44 of 48 parameters that move a point by
    # more than 1e-4 m, 2.6e-11 m on the others (module 2's GJ, kGA: down to 2e-7 m); by
    # the shooting solver (its own equilibrium, the continuum's RK4 map), 1.1e-7 and 5e-11 m.
    build, p = random_robot(seed)
    eq = solve(*build(p), settings=settings) if settings is TIGHT else shot(build, p)
    assert eq.stable
    out = sensitivities(
        build, p, eq, marker_arc_lengths=MARKERS, marker_offsets=OFFSETS, margin=False,
        settings=settings,
    )
    reference = resolved_differences(
        build,
        p,
        lambda rod, loads, s: np.vstack([s.tip, marker_positions(rod, s, MARKERS, OFFSETS)]),
        settings,
    )
    computed = np.concatenate([out.d_tip[None], out.d_markers], axis=0)
    assert within(computed, reference, p, floor=ROUND_OFF * build(p)[0].length)


def dense_spectrum(rod: Rod, loads: Loads, solution) -> np.ndarray:
    """Eigenvalues of ``K v = lambda M v`` (K the public tangent symmetrised, M the element
    lengths) over EI / L^2, independently of rodsim.sensitivity: the first is the margin."""
    k = tangent_stiffness(rod, loads, solution)
    weights = np.repeat(rod.rest_lengths, 3) ** -0.5
    symmetric = 0.5 * (k + k.T) * weights[:, None] * weights[None, :]
    return np.linalg.eigvalsh(symmetric) / rod.bending_scale


def dense_margin(rod: Rod, loads: Loads, solution) -> float:
    return float(dense_spectrum(rod, loads, solution)[0])


def test_the_tangent_is_symmetric_to_second_order_so_its_margin_is_the_symmetric_parts():
    # The torque balance is the energy's gradient in the rotations only to second order in
    # the joint rotations (the couple A(kappa x m D) is the first two terms of the inverse
    # SO(3) Jacobian), so the tangent's antisymmetric part is O(h^2) in a twisted 3D state.
    # An eigenvalue moves by the square of an antisymmetric perturbation: the non-symmetric
    # tangent's lowest eigenvalue is then the symmetric part's (rodsim's margin, whose
    # derivative rodsim.sensitivity takes) to O(h^4), so no left eigenvectors are needed.
    loads = Loads(tip_force=np.array([2.0, 1.0, -3.0]), chamber_forces=(np.array([10.0, 4.0]),))
    asymmetry = []
    for n in (20, 40):
        rod = Rod((Module(0.108, n, DEFAULT),))
        k = tangent_stiffness(rod, loads, solve(rod, loads, settings=TIGHT))
        weights = np.repeat(rod.rest_lengths, 3) ** -0.5
        a = k * weights[:, None] * weights[None, :] / rod.bending_scale
        asymmetry.append(np.abs(a - a.T).max() / np.abs(a).max())
        symmetric = np.linalg.eigvalsh(0.5 * (a + a.T))[0]
        assert np.linalg.eigvals(a).real.min() == pytest.approx(
            symmetric, abs=asymmetry[-1] ** 2 * symmetric
        )
    assert np.log2(asymmetry[0] / asymmetry[1]) == pytest.approx(2.0, abs=0.3)


@pytest.mark.parametrize(("seed", "settings"), [(0, TIGHT), (1, TIGHT), (2, TIGHT_SHOOTING)])
def test_margin_sensitivity_matches_central_differences_of_the_resolved_margin(seed, settings):
    # Relative error 1e-6 per parameter, or the round-off floor: the margin is a low
    # eigenvalue (~1) of a matrix of norm |A| ~ 4 n^2 in the same units, so a difference of
    # it carries eps |A| / (2 h) per relative change: ~8e-7 for the sensitivities' step
    # 1e-6 (their truncation, ~3e3 (h/p)^2, is 3e-9), 100 times less for the re-solves'.
    # Measured (seeds 0-2): 7.4e-8 at most (4e-7 relative on the effects above 0.1). A
    # shooting state's margin is the discrete tangent's at that state, as the solver's:
    # 8.4e-8 (seed 2).
    build, p = random_robot(seed)
    rod, loads = build(p)
    eq = solve(rod, loads, settings=settings) if settings is TIGHT else shot(build, p)
    out = sensitivities(build, p, eq, settings=settings)
    spectrum = dense_spectrum(rod, loads, eq)
    assert out.multiplicity == 1
    # two backward-stable eigensolvers agree to a few eps |A| (|A| the largest eigenvalue)
    assert out.margin == pytest.approx(spectrum[0], abs=4 * EPS * np.abs(spectrum).max())
    if settings is TIGHT:
        assert out.margin == pytest.approx(float(eq.stability_margin), rel=1e-5)
    reference = resolved_differences(build, p, dense_margin, settings)
    assert np.array_equal(out.d_margin, out.d_margin_left)
    floor = EPS * np.abs(spectrum).max() / 2e-6
    assert within(out.d_margin[None], reference[None], p, floor=floor)


def test_a_repeated_lowest_eigenvalue_has_the_one_sided_derivatives_of_its_cluster():
    # The three-chamber section is symmetric: a straight column of it has two bending modes
    # of one eigenvalue. Unloaded, torsion is lower (pi^2 GJ / 4 EI, GJ < EI); an axial
    # compression lowers bending one for one (here by P L^2 / EI_max = 1, below torsion).
    # p = a factor on the EI_1 of the distal module (the clamp module, twice as stiff, fixes
    # EI / L^2): raising EI_1 stiffens only the mode bending about d1, so the lowest
    # eigenvalue (the other mode's) stays: right derivative 0; lowering it softens that
    # mode, which becomes the lowest: left derivative its own. One-sided differences of the
    # re-solved margin at step 1e-5 check both to O(h) (1e-5 relative).
    young = DEFAULT_MODULE["youngs_modulus"]
    stiff = tube_bundle(**{**DEFAULT_MODULE, "youngs_modulus": 2 * young})
    push = 2 * DEFAULT.bend_twist[0] / 0.216**2

    def build(p):
        distal = Section(
            bend_twist=DEFAULT.bend_twist * [p[0], 1.0, 1.0],
            shear_stretch=DEFAULT.shear_stretch,
            linear_density=DEFAULT.linear_density,
            chamber_positions=DEFAULT.chamber_positions,
        )
        rod = Rod((Module(0.108, 20, stiff), Module(0.108, 20, distal)))
        return rod, Loads(tip_force=np.array([0.0, 0.0, push]))

    p = np.array([1.0])
    out = sensitivities(build, p, solve(*build(p), settings=TIGHT), settings=TIGHT)
    h = 1e-5
    margins = [dense_margin(*build(q), solve(*build(q), settings=TIGHT)) for q in (p + h, p - h)]
    assert out.multiplicity == 2
    assert out.d_margin[0] == pytest.approx((margins[0] - out.margin) / h, abs=1e-4)
    assert out.d_margin_left[0] == pytest.approx((out.margin - margins[1]) / h, rel=1e-4)
    assert out.d_margin_left[0] > 0.1


def test_a_case_the_shooting_solver_handed_over_is_linearised_as_the_discrete_rod():
    # Seed 0's cold shooting solve goes to the discrete solver (its Newton fails from the
    # straight rod), so what solve returns is the discrete rod's equilibrium: its
    # sensitivities are that rod's, bit for bit, though the settings say shooting.
    build, p = random_robot(0)
    eq = solve(*build(p), settings=TIGHT_SHOOTING)
    assert eq.stability_test == StabilityTest.DISCRETE_TANGENT
    shooting, discrete = (sensitivities(build, p, eq, settings=s) for s in (TIGHT_SHOOTING, TIGHT))
    assert np.array_equal(shooting.d_tip, discrete.d_tip)
    assert np.array_equal(shooting.d_margin, discrete.d_margin)


def test_the_two_solvers_sensitivities_differ_by_the_discrete_rods_truncation():
    # The discrete rod is second order in the element length, the shooting solver fourth
    # order in its step: their sensitivities differ by the discrete rod's O(h^2), which
    # falls by four when the elements double (the shooting solver's error, (h/L)^4 at 20
    # steps ~ 1e-6 of the discrete one's, aside).
    gaps = []
    for n in (20, 40):
        def build(q, n=n):
            rod, loads = random_robot(1)[0](q)
            return Rod(tuple(replace(m, elements=n) for m in rod.modules)), loads

        p = random_robot(1)[1]
        d, s = (sensitivities(build, p, solve(*build(p), settings=st), margin=False,
                              settings=st) for st in (TIGHT, TIGHT_SHOOTING))
        gaps.append(np.abs(effects(s.d_tip - d.d_tip, p)).max())
    assert np.log2(gaps[0] / gaps[1]) == pytest.approx(2.0, abs=0.2)


def test_a_paths_tips_compiled_at_once_are_each_cases_general_sensitivities():
    # tip_only runs every shooting case of a path in one compiled call, the same differences
    # in the same order of work: they differ by where Newton stopped (1e-13 of the torque
    # scale) and the differences' round-off, eps / 1e-6 = 2e-10 of the largest effect
    # (measured 3e-9); the path's values pick each case of the family.
    robot, p = random_robot(1)

    def build(q):
        rod, loads = robot(q)
        family = LoadFamily((Loads(tip_force=loads.tip_force / np.linalg.norm(loads.tip_force)),
                             Loads(chamber_forces=(np.array([1.0, 0.0, 0.0]), np.zeros(3)))))
        return rod, family

    rod, family = build(p)
    path = solve_path(rod, family, [[1.0, 2.0], [3.0, 5.0], [4.0, 8.0]], settings=TIGHT_SHOOTING)
    assert np.all(path.stability_test == StabilityTest.CONJUGATE_POINTS)
    out = sensitivities(build, p, path, tip_only=True, settings=TIGHT_SHOOTING)
    assert out.d_tip.shape == (3, 3, p.size) and out.d_rotations.size == 0
    for i, values in enumerate(path.values):
        def case(q, values=values):
            rod, family = build(q)
            return rod, family.at(values)

        general = sensitivities(case, p, path[i], margin=False, settings=TIGHT_SHOOTING)
        assert np.abs(effects(out.d_tip[i] - general.d_tip, p)).max() <= 1e-8 * np.abs(
            effects(general.d_tip, p)).max()


def test_pyelastica_law_tip_sensitivities_match_whole_solves_and_its_margin_is_refused():
    # The pyelastica law's tangent is a forward difference (1e-8 relative), which the
    # solve of dQ/dp inherits: measured 3.4e-7 relative at most (module 2's GJ, which
    # moves the tip by nm, aside: the round-off floor, as above).
    # Differencing that tangent once more for the margin would leave ~1e-2: refused.
    linear_build, p = random_robot(1)

    def build(q):
        rod, loads = linear_build(q)
        return Rod(rod.modules, constitutive="pyelastica"), loads

    eq = solve(*build(p), settings=TIGHT)
    out = sensitivities(build, p, eq, margin=False)
    reference = resolved_differences(build, p, lambda rod, loads, s: s.tip)
    assert within(out.d_tip, reference, p, floor=ROUND_OFF * build(p)[0].length)
    with pytest.raises(ValueError, match="linear law"):
        sensitivities(build, p, eq)


def test_a_single_cases_margin_and_multiplicity_are_plain_numbers():
    # a single case has no case axis: its margin a float, its cluster's size an int, as
    # documented (a numpy scalar would not go into JSON as a Python number does)
    build, p = random_robot(1)
    out = sensitivities(build, p, solve(*build(p), settings=TIGHT), settings=TIGHT)
    assert type(out.margin) is float and type(out.multiplicity) is int
    assert out.d_tip.shape == (3, p.size) and out.d_margin.shape == (p.size,)
