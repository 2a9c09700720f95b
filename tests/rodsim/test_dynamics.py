"""Rod dynamics against beam theory, the static solver and conservation laws."""

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq, curve_fit

from rodsim import LoadFamily, Loads, Module, Rod, Section, solve, tube_bundle
from rodsim import _dynamics_kernels as dk
from rodsim import dynamics as dy
from rodsim.dynamics import (
    Damping,
    DynamicsSettings,
    LoadHistory,
    RodState,
    generalized_alpha_coefficients,
    simulate,
)

from .conftest import DEFAULT_MODULE, DISCRETE, HORIZONTAL

#: The first dynamics call compiles its kernels (minutes cold): the slow tier (`make test-slow`).
pytestmark = pytest.mark.slow

#: Euler-Bernoulli's first root of 1 + cos(b) cosh(b) = 0 (clamped-free), and the second.
BETA_1, BETA_2 = 1.8751, 4.6941


def slender_rod(elements: int = 16) -> Rod:
    """A horizontal cantilever with EI = 1 N m^2, rho A = 1 kg/m, L = 1 m whose shear and
    stretch (1e5 N) and rotary inertia (EI/EA = 1e-5 m^2) are negligible: Euler-Bernoulli."""
    section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e5, shear=1e5, linear_density=1.0)
    return Rod((Module(1.0, elements, section),), base_directors=HORIZONTAL)


def robot(elements: int, **options) -> Rod:
    """The default module (the study's robot), clamped horizontally unless told otherwise."""
    options.setdefault("base_directors", HORIZONTAL)
    return Rod((Module(0.108, elements, tube_bundle(**DEFAULT_MODULE)),), **options)


def euler_bernoulli_omega(bending: float, density: float, length: float) -> float:
    """First bending angular frequency of a cantilever, rad/s."""
    return BETA_1**2 * np.sqrt(bending / (density * length**4))


def timoshenko_omega(bending, shear, density, rotary, length) -> float:
    """First angular frequency of a clamped-free Timoshenko beam (shear and rotary inertia).

    Free vibration ``kGA (w'' - psi') + rho A w^2 w = 0``, ``EI psi'' + kGA (w' - psi) +
    rho I w^2 psi = 0``; from the clamp (w = psi = 0) the free end needs ``psi' = 0`` and
    ``w' = psi``: the first root of that 2 x 2 determinant above half Euler-Bernoulli's value.
    """

    def mismatch(omega: float) -> float:
        a = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-density * omega**2 / shear, 0.0, 0.0, 1.0],
                [0.0, 0.0, 0.0, 1.0],
                [0.0, -shear / bending, (shear - rotary * omega**2) / bending, 0.0],
            ]
        )
        p = expm(a * length)
        return p[3, 1] * (p[1, 3] - p[2, 3]) - p[3, 3] * (p[1, 1] - p[2, 1])

    grid = np.linspace(0.5, 1.05, 111) * euler_bernoulli_omega(bending, density, length)
    signs = np.sign([mismatch(w) for w in grid])
    k = int(np.flatnonzero(signs[:-1] != signs[1:])[0])
    return brentq(mismatch, grid[k], grid[k + 1], xtol=1e-12)


def first_mode_omega(time: np.ndarray, signal: np.ndarray, guess: float) -> tuple[float, float]:
    """Angular frequency and decay rate of the first mode: a least-squares fit of a constant
    plus two damped cosines (the first two bending modes, ``omega_2 ~ 6.27 omega_1``)."""

    def model(t, c, a1, w1, p1, s1, a2, w2, p2, s2):
        return (
            c
            + a1 * np.exp(-s1 * t) * np.cos(w1 * t + p1)
            + a2 * np.exp(-s2 * t) * np.cos(w2 * t + p2)
        )

    amplitude = 0.5 * np.ptp(signal)
    start = [signal.mean(), amplitude, guess, 0.0, 0.0, 0.02 * amplitude,
             (BETA_2 / BETA_1) ** 2 * guess, 0.0, 0.0]
    fit, _ = curve_fit(model, time, signal, p0=start, maxfev=20000)
    return abs(fit[2]), fit[4]


@pytest.mark.parametrize("scheme", ["midpoint", "generalized_alpha"])
def test_first_bending_period_of_a_slender_cantilever_is_euler_bernoulli(scheme):
    # gravity switched on at t = 0 below a straight horizontal cantilever: it swings about its
    # sag (g / 8 of L: small amplitude) with the period 2 pi / (1.8751^2 sqrt(EI / rho A L^4));
    # at the steps that resolve it, generalised-alpha's numerical damping leaves it alone
    rod = slender_rod()
    history = LoadHistory.constant(Loads(gravity=[0.0, 0.0, -0.08]))
    expected = euler_bernoulli_omega(1.0, 1.0, 1.0)
    run = simulate(rod, history, t_end=3 * 2 * np.pi / expected,
                   settings=DynamicsSettings(scheme=scheme))
    omega, _ = first_mode_omega(run.time, run.tip[:, 2], expected)
    assert 2 * np.pi / omega == pytest.approx(2 * np.pi / expected, rel=0.01)


def test_first_period_of_the_robot_is_timoshenkos_with_shear_and_rotary_inertia():
    # the study's Fig. 3 (undamped): the default module clamped horizontally, gravity switched
    # on. A stubby rod (L / radius of gyration = 12): shear (kGA) and rotary inertia (rho I)
    # lengthen the period by 9 % over Euler-Bernoulli; Timoshenko's beam predicts it
    section = tube_bundle(**DEFAULT_MODULE)
    bending, shear = section.bend_twist[1], section.shear_stretch[0]
    density = section.linear_density
    rotary = DEFAULT_MODULE["density"] * bending / DEFAULT_MODULE["youngs_modulus"]  # rho I
    expected = timoshenko_omega(bending, shear, density, rotary, 0.108)
    run = simulate(robot(20), LoadHistory.constant(Loads(gravity=[0, 0, -9.81])), t_end=0.4)
    omega, _ = first_mode_omega(run.time, run.tip[:, 2], expected)
    assert omega == pytest.approx(expected, rel=0.01)
    assert euler_bernoulli_omega(bending, density, 0.108) / omega - 1 > 0.08


@pytest.mark.parametrize("scheme", ["midpoint", "generalized_alpha"])
@pytest.mark.parametrize("constitutive", ["linear", "pyelastica"])
def test_damped_motion_comes_to_rest_on_the_static_solution(constitutive, scheme):
    # the study's Fig. 3B and its use of PyElastica: all loads switched on at t = 0 (gravity,
    # a 3 N tip load, 5 N in chamber 1) on the hanging robot, the first mode damped critically;
    # the rest state is the discrete static solver's equilibrium
    rod = robot(12, base_directors=np.diag([1.0, -1.0, -1.0]), constitutive=constitutive)
    loads = Loads(tip_force=[0, 0, -3.0], chamber_forces=([5.0],), gravity=[0, 0, -9.81])
    section = rod.modules[0].section
    omega = euler_bernoulli_omega(section.bend_twist[1], section.linear_density, 0.108)
    run = simulate(rod, LoadHistory.constant(loads), t_end=1.5, damping=Damping.ratio(1.0, omega),
                   settings=DynamicsSettings(scheme=scheme))
    static = solve(rod, loads, settings=DISCRETE)
    assert np.abs(run.final.positions - static.positions).max() <= 1e-6 * 0.108


def test_undamped_implicit_midpoint_keeps_the_energy_over_ten_periods():
    # released from a large deflection (tip load P L^2 / EI = 1, tip 30 % of L down) with a
    # fixed step of 1/50 period: the midpoint rule has no numerical damping and, symplectic,
    # no drift; 100 periods are in benchmarks/dynamics_vs_pyelastica.py
    rod = slender_rod(12)
    bent = solve(rod, Loads(tip_force=[0, 0, -1.0]), settings=DISCRETE)
    period = 2 * np.pi / euler_bernoulli_omega(1.0, 1.0, 1.0)
    settings = DynamicsSettings(time_step=period / 50, adaptive=False)
    run = simulate(rod, LoadHistory.constant(Loads()), t_end=10 * period,
                   initial=RodState.at_rest(rod, bent), settings=settings)
    energy = run.kinetic_energy + run.potential_energy
    assert run.tip[0, 2] < -0.3
    assert np.abs(energy - energy[0]).max() <= 1e-3 * energy[0]


def test_rayleigh_damping_decays_the_first_mode_at_alpha_over_2_plus_beta_omega_squared_over_2():
    # modal damping of C = alpha M + beta K: mode 1 decays as exp(-(alpha + beta w1^2) t / 2)
    rod = slender_rod()
    omega = euler_bernoulli_omega(1.0, 1.0, 1.0)
    damping = Damping(mass=0.2, stiffness=0.004)
    run = simulate(rod, LoadHistory.constant(Loads(gravity=[0.0, 0.0, -0.08])), t_end=8.0,
                   damping=damping)
    _, decay = first_mode_omega(run.time, run.tip[:, 2], omega)
    assert decay == pytest.approx(0.5 * (0.2 + 0.004 * omega**2), rel=0.03)


def test_energy_taken_by_damping_is_the_energy_the_rod_loses():
    # with constant loads kinetic + potential + dissipated is conserved (to the integration
    # error): the dissipated energy is the work of the damping forces
    rod = robot(8, base_directors=np.diag([1.0, -1.0, -1.0]))
    loads = Loads(tip_force=[0, 0, -2.0], chamber_forces=([4.0],))
    run = simulate(rod, LoadHistory.constant(loads), t_end=0.3,
                   damping=Damping(mass=30.0, stiffness=1e-4, analytical=20.0))
    lost = run.potential_energy[0] - run.potential_energy[-1] - run.kinetic_energy[-1]
    assert run.dissipated_energy[-1] == pytest.approx(lost, rel=1e-4)


def test_pyelasticas_analytical_damper_is_mass_proportional_damping():
    # PyElastica's uniform exp(-nu dt) decay of v and omega solves m dv/dt = -nu m v,
    # J dw/dt = -nu J w: Rayleigh's alpha = nu, integrated by splitting instead
    rod = robot(8, base_directors=np.diag([1.0, -1.0, -1.0]))
    history = LoadHistory.constant(Loads(tip_force=[0, 0, -2.0], chamber_forces=([4.0],)))
    settings = DynamicsSettings(tolerance=1e-8)
    split = simulate(rod, history, t_end=0.1, damping=Damping(analytical=40.0), settings=settings)
    inside = simulate(rod, history, t_end=0.1, damping=Damping(mass=40.0), settings=settings)
    assert np.abs(split.final.positions - inside.final.positions).max() <= 1e-6 * 0.108


def test_explicit_verlet_and_implicit_midpoint_integrate_the_same_equations():
    # PyElastica's position Verlet (a step of 1 us) and the adaptive midpoint rule, both second
    # order, from the same start under a ramped tip load: their tips agree to their errors
    rod = robot(8, base_directors=np.diag([1.0, -1.0, -1.0]), constitutive="pyelastica")
    family = LoadFamily((Loads(tip_force=[0, 0, -1.0]), Loads(chamber_forces=([1.0],))))
    history = LoadHistory(family, [0.0, 0.01], [[0.0, 5.0], [3.0, 5.0]])
    verlet = DynamicsSettings(scheme="verlet", time_step=1e-6, record_every=1000)
    explicit = simulate(rod, history, t_end=0.03, settings=verlet)
    implicit = simulate(rod, history, t_end=0.03, settings=DynamicsSettings(tolerance=1e-9))
    assert np.abs(explicit.final.positions - implicit.final.positions).max() <= 1e-6 * 0.108


def test_the_implicit_scheme_is_stable_far_beyond_the_explicit_limit():
    # position Verlet is stable below ~2 / omega_max (the element-scale axial waves); the
    # midpoint rule at 100 times PyElastica's step keeps the energy of the motion
    rod = robot(8, base_directors=np.diag([1.0, -1.0, -1.0]))
    history = LoadHistory.constant(Loads(tip_force=[0, 0, -1.0]))
    pyelastica_step = 0.01 * 0.108 / 8
    with pytest.raises(RuntimeError, match="diverged"):
        simulate(rod, history, t_end=0.05,
                 settings=DynamicsSettings(scheme="verlet", time_step=10 * pyelastica_step))
    settings = DynamicsSettings(time_step=100 * pyelastica_step, adaptive=False)
    run = simulate(rod, history, t_end=0.5, settings=settings)
    energy = run.kinetic_energy + run.potential_energy
    assert np.abs(energy - energy[0]).max() <= 1e-3 * np.ptp(run.potential_energy)


def test_a_payload_dropped_at_t1_leaves_the_rod_at_rest_until_then_and_its_strain_energy_after():
    rod = slender_rod(10)
    family = LoadFamily((Loads(tip_force=[0, 0, -1.0]),))
    bent = solve(rod, family.at([0.1]), settings=DISCRETE)
    history = LoadHistory(family, [0.2, 0.2], [[0.1], [0.0]])
    run = simulate(rod, history, t_end=1.0, initial=RodState.at_rest(rod, bent))
    before = run.time <= 0.2
    assert 0.2 in run.time
    assert np.abs(run.positions[before] - bent.positions).max() <= 1e-9
    strain = run.potential_energy[0] - 0.1 * run.tip[0, 2]  # less the payload's -F.x
    after = run.kinetic_energy[~before] + run.potential_energy[~before]
    assert np.abs(after - strain).max() <= 1e-4 * strain


def generalized_alpha_amplification(omega_h: float, spectral_radius: float) -> np.ndarray:
    """One step of the generalised-alpha scheme on ``q'' = -omega^2 q`` as a matrix on
    ``(q, h v, h^2 a, h^2 vdot)``: ``q' = q + h v + h^2 ((1/2 - beta) a + beta a')``,
    ``v' = v + h ((1 - gamma) a + gamma a')``, ``(1 - alpha_m) a' + alpha_m a = (1 - alpha_f)
    vdot' + alpha_f vdot`` and ``vdot' = -omega^2 q'``, solved for the new state."""
    alpha_m, alpha_f, beta, gamma = generalized_alpha_coefficients(spectral_radius)
    w2 = omega_h**2
    # unknowns (q', hv', h^2 a', h^2 vdot') = lhs^-1 rhs (q, hv, h^2 a, h^2 vdot)
    lhs = np.array([[1.0, 0, -beta, 0], [0, 1.0, -gamma, 0],
                    [0, 0, 1 - alpha_m, -(1 - alpha_f)], [w2, 0, 0, 1.0]])
    rhs = np.array([[1.0, 1.0, 0.5 - beta, 0], [0, 1.0, 1 - gamma, 0],
                    [0, 0, -alpha_m, alpha_f], [0, 0, 0, 0]])
    return np.linalg.solve(lhs, rhs)


@pytest.mark.parametrize("spectral_radius", [0.0, 0.5, 0.9, 1.0])
def test_generalized_alpha_damps_a_mode_far_beyond_the_step_by_rho_inf_per_step(spectral_radius):
    # Chung and Hulbert's design: a mode with omega h >> 1 (a sudden load's axial and shear
    # waves at steps far beyond their period) is multiplied by rho_inf per step, while a
    # resolved one (omega h = 0.05) keeps its amplitude to O((omega h)^3) per step. The limit
    # is a repeated eigenvalue (a triple 0 for rho_inf = 0): approached as (omega h)^(-1/3)
    def radius(omega_h: float) -> float:
        step = generalized_alpha_amplification(omega_h, spectral_radius)
        return np.abs(np.linalg.eigvals(step)).max()

    assert radius(1e6) == pytest.approx(spectral_radius, abs=1e6 ** (-1 / 3))
    assert 1 - radius(0.05) <= 0.05**3


def test_stiffness_proportional_damping_needs_the_midpoint_rule():
    rod = slender_rod(4)
    with pytest.raises(ValueError, match="midpoint"):
        simulate(rod, LoadHistory.constant(Loads()), t_end=0.1, damping=Damping(stiffness=1e-3),
                 settings=DynamicsSettings(scheme="generalized_alpha"))


def _dense(lower, lower2, diag, upper) -> np.ndarray:
    """The banded tangent of ``step_jacobian`` as a dense matrix."""
    n, m = diag.shape[0], diag.shape[1]
    dense = np.zeros((n * m, n * m))
    for r in range(n):
        for c, block in ((r - 2, lower2), (r - 1, lower), (r, diag), (r + 1, upper)):
            if 0 <= c < n:
                dense[r * m:(r + 1) * m, c * m:(c + 1) * m] = block[r]
    return dense


@pytest.mark.parametrize("scheme", [dk.MIDPOINT, dk.GENERALIZED_ALPHA])
@pytest.mark.parametrize("constitutive", ["linear", "pyelastica"])
def test_the_banded_tangent_is_the_whole_derivative_of_the_step_residual(constitutive, scheme):
    # Newton's tangent keeps the blocks r-2 .. r+1 of each block row (the second lower band:
    # the pyelastica law's Voronoi dilatation); every other entry of the residual's derivative
    # vanishes, and the kept ones equal central differences, on a curved rod in motion. The
    # tangent's forward differences (step sqrt(eps)) are good to ~sqrt(eps) of the residual's
    # scale, which mixes N and N m rows: ~1e-5 of a column's largest entry
    rod = robot(6, base_directors=np.diag([1.0, -1.0, -1.0]), constitutive=constitutive)
    loads = Loads(tip_force=[0.5, 0, -2.0], chamber_forces=([4.0],))
    bent = solve(rod, loads, settings=DISCRETE)
    n = rod.elements
    rng = np.random.default_rng(1)
    x, Q = bent.positions, bent.directors
    v = 0.05 * rng.standard_normal((n + 1, 3))
    om = 2.0 * rng.standard_normal((n, 3))
    v[0] = 0.0
    w, kappa = np.empty((n, 3)), np.empty((n, 3))
    model = dy._model(rod, Damping(mass=5.0))
    dk.strains(model[0], x, Q, w, kappa)
    acc = 0.3 * rng.standard_normal((n + 1, 3))
    alpha = 20.0 * rng.standard_normal((n, 3))
    acc[0] = 0.0
    state = (x, v, Q, om, w, kappa, acc, alpha, acc.copy(), alpha.copy())
    arrays = tuple(np.ascontiguousarray(a) for a in loads.arrays(rod))
    coef = np.array([scheme, *generalized_alpha_coefficients(0.5)], dtype=float)
    h = 2e-3
    u = np.concatenate([h * om, h * v[1:]], axis=1)
    res = np.empty((n, 6))
    assert dk.step_residual(model, arrays, state, h, u, coef, res)
    bands = [np.zeros((n, 6, 6)) for _ in range(4)]
    assert dk.step_jacobian(model, arrays, state, h, u, coef, res, *bands)
    tangent = _dense(*bands)
    central = np.empty_like(tangent)
    for column in range(6 * n):
        i, k = divmod(column, 6)
        step = 1e-6 if k < 3 else 1e-6 * rod.rest_lengths.min()
        sides = []
        for sign in (1.0, -1.0):
            up = u.copy()
            up[i, k] += sign * step
            out = np.empty((n, 6))
            assert dk.step_residual(model, arrays, state, h, up, coef, out)
            sides.append(out.ravel())
        central[:, column] = (sides[0] - sides[1]) / (2 * step)
    scale = np.abs(central).max(axis=0)
    outside = _dense(*(np.ones((n, 6, 6)) for _ in range(4))) == 0
    bound = np.broadcast_to(1e-12 * scale, central.shape)
    assert np.all(np.abs(central[outside]) <= bound[outside])
    assert np.all(np.abs(tangent - central) <= 1e-5 * scale)


@pytest.mark.parametrize("second_band", [False, True])
def test_the_block_factorisation_solves_the_banded_system_as_a_dense_solver_does(second_band):
    """block_factor + block_solve against numpy's dense LU on a random, well-conditioned
    matrix of 6 x 6 blocks (a second lower band as the ``pyelastica`` law has): the same
    solution to round-off (condition number x machine epsilon)."""
    rng = np.random.default_rng(7)
    nb, m = 9, dk.BLOCK
    lower, lower2, upper = (rng.standard_normal((nb, m, m)) for _ in range(3))
    diag = rng.standard_normal((nb, m, m)) + 8.0 * np.eye(m)
    if not second_band:
        lower2[:] = 0.0
    dense = np.zeros((nb * m, nb * m))
    for r in range(nb):
        rows = slice(r * m, (r + 1) * m)
        dense[rows, rows] = diag[r]
        if r > 0:
            dense[rows, (r - 1) * m : r * m] = lower[r]
        if r > 1:
            dense[rows, (r - 2) * m : (r - 1) * m] = lower2[r]
        if r + 1 < nb:
            dense[rows, (r + 1) * m : (r + 2) * m] = upper[r]
    inverse, gain, gain2 = (np.zeros((nb, m, m)) for _ in range(3))
    piv = np.zeros((nb, m), dtype=np.int64)
    assert dk.block_factor(lower, lower2, diag.copy(), upper, inverse, piv, gain, gain2)
    rhs = rng.standard_normal((nb, m))
    expected = np.linalg.solve(dense, rhs.ravel())
    out = np.empty((nb, m))
    dk.block_solve(inverse, gain, gain2, upper, rhs.copy(), out)
    bound = 100 * np.linalg.cond(dense) * np.finfo(float).eps
    assert np.abs(out.ravel() - expected).max() <= bound * np.abs(expected).max()
