"""Specification of the constitutive kernel, the determinant and the consistent tangent.

Tolerances: central finite differences with step 1e-6 relative have truncation and round-off
errors near 1e-9; 1e-6 is asked. Homogeneous states are represented exactly by P2, so the
uniaxial checks are held to 1e-8 of the closed form.
"""

from __future__ import annotations

import numpy as np
import pytest
import skfem
from scipy.optimize import fsolve

from femcheck.assembly import _add_fibre, _stress_tangent
from femcheck.material import HoopReinforcement, Material, MaterialSet, neo_hookean, yeoh
from femcheck.point import FEMProblem, solve_point

C10, C20, C30, PRESSURE = 1.0e5, 2.0e4, 3.0e3, 5.0e4


def energy(F: np.ndarray, c10: float, c20: float, c30: float, p: float) -> float:
    """Mixed energy density W_iso(Ī1) + p (J - 1), written independently of the kernel."""
    J = np.linalg.det(F)
    e = J ** (-2.0 / 3.0) * np.sum(F * F) - 3.0
    return c10 * e + c20 * e**2 + c30 * e**3 + p * (J - 1.0)


def kernel(F: np.ndarray, want: bool = True):
    P = np.empty((3, 3))
    A = np.empty((3, 3, 3, 3))
    J, FiT = _stress_tangent(F, PRESSURE, C10, C20, C30, want, P, A)
    return J, FiT, P, A


@pytest.mark.parametrize("seed", range(5))
def test_determinant_and_inverse_match_numpy(seed):
    F = np.eye(3) + 0.4 * np.random.default_rng(seed).standard_normal((3, 3))
    J, FiT, _, _ = kernel(F)
    assert J == pytest.approx(np.linalg.det(F), rel=1e-13)
    if J > 0:
        np.testing.assert_allclose(FiT, np.linalg.inv(F).T, rtol=1e-12, atol=1e-12)


def test_inverted_state_is_flagged():
    F = np.diag([1.0, 1.0, -0.5])
    J, _, _, _ = kernel(F)
    assert J == pytest.approx(-0.5)


@pytest.mark.parametrize("seed", range(3))
def test_stress_is_energy_derivative_and_tangent_is_stress_derivative(seed):
    F = np.eye(3) + 0.3 * np.random.default_rng(seed).standard_normal((3, 3))
    if np.linalg.det(F) <= 0:
        F[:, 0] *= -1.0
    _, _, P, A = kernel(F)
    h = 1e-6
    P_fd = np.empty((3, 3))
    A_fd = np.empty((3, 3, 3, 3))
    for k in range(3):
        for ll in range(3):
            dF = np.zeros((3, 3))
            dF[k, ll] = h
            P_fd[k, ll] = (energy(F + dF, C10, C20, C30, PRESSURE)
                           - energy(F - dF, C10, C20, C30, PRESSURE)) / (2 * h)
            A_fd[:, :, k, ll] = (kernel(F + dF, False)[2] - kernel(F - dF, False)[2]) / (2 * h)
    assert np.abs(P - P_fd).max() <= 1e-6 * np.abs(P).max()
    assert np.abs(A - A_fd).max() <= 1e-6 * np.abs(A).max()


def box(nx=2, nz=3, a=0.01, length=0.02, extra=None):
    m = skfem.MeshTet.init_tensor(np.linspace(0, a, nx + 1), np.linspace(0, a, nx + 1),
                                  np.linspace(-length, 0, nz + 1))
    names = {"clamp": lambda x: x[2] > -1e-12, "tip": lambda x: x[2] < -length + 1e-12,
             "x0": lambda x: x[0] < 1e-12, "y0": lambda x: x[1] < 1e-12}
    names.update(extra or {})
    return m.with_boundaries(names)


def uniaxial_closed_form(mat: Material, traction: float) -> tuple[float, float]:
    """Axial and lateral stretch of a free bar under nominal axial traction [Pa]."""
    inv_k = mat.inverse_bulk

    def nominal(stretch):
        la, ll = stretch
        F = np.diag([ll, ll, la])
        J = la * ll * ll
        I1 = la * la + 2 * ll * ll
        e = J ** (-2 / 3) * I1 - 3
        w1 = mat.C10 + 2 * mat.C20 * e + 3 * mat.C30 * e * e
        p = (J - 1) / inv_k
        P = w1 * J ** (-2 / 3) * (2 * F - 2 / 3 * I1 * np.linalg.inv(F).T) + p * J * np.linalg.inv(
            F).T
        return [P[2, 2] - traction, P[0, 0]]

    la, ll = fsolve(nominal, [1.1, 0.95], xtol=1e-12)
    return la, ll


@pytest.mark.parametrize(("material", "youngs", "poisson"),
                         [(neo_hookean(0.475e6, 0.49), 0.475e6, 0.49),
                          (yeoh(0.11e6, 0.02e6, 0.0, poisson_ratio=0.3), 0.572e6, 0.3)],
                         ids=["neo-hookean", "yeoh"])
def test_a_small_uniaxial_test_measures_the_given_small_strain_constants(material, youngs,
                                                                          poisson):
    # a tensile test at strain 1e-7 measures E = stress / strain and nu = -lateral / axial
    # (for the Yeoh law E = 2 (2 C10) (1 + nu)); the stretches come from the energy alone
    traction = 1e-7 * youngs
    la, ll = uniaxial_closed_form(material, traction)
    assert traction / (la - 1) == pytest.approx(youngs, rel=1e-5)
    assert (1 - ll) / (la - 1) == pytest.approx(poisson, rel=1e-5)


def test_poisson_ratio_one_half_is_incompressible():
    assert neo_hookean(1e6, 0.5).inverse_bulk == 0.0


@pytest.mark.parametrize("material", [neo_hookean(1.0e6, 0.45),
                                      yeoh(1e5, 2e4, 3e3, poisson_ratio=0.45)],
                         ids=["neo-hookean", "yeoh"])
def test_homogeneous_uniaxial_large_stretch_matches_closed_form(material):
    a, length = 0.01, 0.02
    mesh = box(a=a, length=length)
    problem = FEMProblem(mesh, None, material, fixed={"clamp": (2,), "x0": (0,), "y0": (1,)})
    traction = 0.8 * material.shear_modulus
    res = solve_point(problem=problem, tip_force=(0, 0, -traction * a * a))
    assert res.converged and res.load_fraction == 1.0
    la, ll = uniaxial_closed_form(material, traction)
    assert la > 1.3
    assert -res.tip_displacement[2] == pytest.approx((la - 1) * length, rel=1e-8)
    corner = np.argmin(np.linalg.norm(mesh.p.T - [a, a, -length], axis=1))
    assert res.displacement[corner, 0] == pytest.approx((ll - 1) * a, rel=1e-8)
    np.testing.assert_allclose(res.principal_stretch[:, 0], la, rtol=1e-8)
    np.testing.assert_allclose(res.J, la * ll * ll, rtol=1e-8)
    sigma_zz = traction * la / (la * ll * ll)
    np.testing.assert_allclose(res.cauchy_stress[:, 2, 2], sigma_zz, rtol=1e-7)
    np.testing.assert_allclose(res.von_mises, sigma_zz, rtol=1e-7)


def test_global_tangent_matches_finite_differences_with_follower_pressure():
    mesh = box(extra={"chamber_1": lambda x: x[0] > 0.01 - 1e-12})
    problem = FEMProblem(mesh, None, yeoh(1e5, 2e4, 3e3, poisson_ratio=0.47))
    rng = np.random.default_rng(1)
    x = 2e-4 * rng.standard_normal(problem.n_dofs)
    loads = problem.make_loads((0.1, 0.2, -0.3), chamber_pressures={"chamber_1": 2e5})
    R, K, min_j, _ = problem.evaluate(x, loads)
    assert min_j > 0.5
    R, K = R.copy(), K.copy()
    v = rng.standard_normal(problem.n_dofs)
    eps = 1e-6 * np.linalg.norm(x) / np.linalg.norm(v)
    Rp = problem.evaluate(x + eps * v, loads)[0].copy()
    Rm = problem.evaluate(x - eps * v, loads)[0].copy()
    fd = (Rp - Rm) / (2 * eps)
    assert np.linalg.norm(K @ v - fd) <= 1e-6 * np.linalg.norm(fd)
    asym = K - K.T
    assert abs(asym).max() > 1e-6 * abs(K).max()  # the follower part is not symmetric


def test_fibre_stress_and_tangent_are_derivatives_of_the_fibre_energy():
    F = np.diag([1.2, 1.1, 0.9]) + 0.1 * np.random.default_rng(7).standard_normal((3, 3))
    a = np.array([0.6, 0.8, 0.0])
    kf = 3.0e5

    def w_fibre(F):
        i4 = np.sum((F @ a) ** 2)
        return kf / 4 * (i4 - 1) ** 2 if i4 > 1 else 0.0

    def fibre(F, want=True):
        P = np.zeros((3, 3))
        A = np.zeros((3, 3, 3, 3))
        _add_fibre(F, kf, a, want, P, A)
        return P, A

    assert np.sum((F @ a) ** 2) > 1.05
    P, A = fibre(F)
    h = 1e-6
    for k in range(3):
        for ll in range(3):
            dF = np.zeros((3, 3))
            dF[k, ll] = h
            assert (w_fibre(F + dF) - w_fibre(F - dF)) / (2 * h) == pytest.approx(
                P[k, ll], abs=1e-6 * np.abs(P).max())
            dP = (fibre(F + dF, False)[0] - fibre(F - dF, False)[0]) / (2 * h)
            assert np.abs(dP - A[:, :, k, ll]).max() <= 1e-6 * np.abs(A).max()
    # tension only: a shortened fibre carries nothing
    P0, A0 = fibre(np.diag([0.9, 0.9, 1.2]))
    assert not P0.any() and not A0.any()


def test_hoop_fibres_stiffen_lateral_expansion_exactly():
    """Compressed bar with fibres along x (hoop about an axis 1000 km away): closed form."""
    a_, length = 0.01, 0.02
    mesh = box(a=a_, length=length)
    silicone = neo_hookean(1.0e6, 0.45)
    hoop = HoopReinforcement(modulus=2.0e6, centres=((0.0, -1.0e6),), inner_radius=1.0e6 - 1.0,
                             outer_radius=1.0e6 + 1.0)
    problem = FEMProblem(mesh, None, MaterialSet(silicone, reinforcement=hoop),
                         fixed={"clamp": (2,), "x0": (0,), "y0": (1,)})
    traction = -0.3 * silicone.shear_modulus  # compression along z: the bar widens
    res = solve_point(problem=problem, tip_force=(0, 0, -traction * a_ * a_))
    assert res.converged
    kf = 0.5 * hoop.modulus

    def nominal(stretch):
        lx, ly, lz = stretch
        F = np.diag([lx, ly, lz])
        J = lx * ly * lz
        I1 = lx * lx + ly * ly + lz * lz
        FiT = np.linalg.inv(F).T
        P = silicone.C10 * J ** (-2 / 3) * (2 * F - 2 / 3 * I1 * FiT) + (
            (J - 1) * silicone.bulk_modulus * J * FiT)
        P[0, 0] += kf * (lx * lx - 1) * lx
        return [P[0, 0], P[1, 1], P[2, 2] - traction]

    lx, ly, lz = fsolve(nominal, [1.05, 1.05, 0.9], xtol=1e-12)
    assert ly > lx > 1.0 and lz < 0.95
    assert -res.tip_displacement[2] == pytest.approx((lz - 1) * length, rel=1e-6)
    corner = np.argmin(np.linalg.norm(mesh.p.T - [a_, a_, -length], axis=1))
    assert res.displacement[corner, 0] == pytest.approx((lx - 1) * a_, rel=1e-5)
    assert res.displacement[corner, 1] == pytest.approx((ly - 1) * a_, rel=1e-6)


def test_global_tangent_with_hoop_fibres_matches_finite_differences():
    mesh = box()
    hoop = HoopReinforcement(modulus=5.0e6, centres=((-0.002, -0.003),), inner_radius=0.0,
                             outer_radius=1.0)
    problem = FEMProblem(mesh, None, MaterialSet(neo_hookean(1e6, 0.45), reinforcement=hoop))
    rng = np.random.default_rng(3)
    x = 1.5e-4 * rng.standard_normal(problem.n_dofs)
    loads = problem.make_loads((0.0, 0.0, 0.0))
    R, K, min_j, _ = problem.evaluate(x, loads)
    assert min_j > 0.5
    R, K = R.copy(), K.copy()
    v = rng.standard_normal(problem.n_dofs)
    eps = 1e-6 * np.linalg.norm(x) / np.linalg.norm(v)
    fd = (problem.evaluate(x + eps * v, loads)[0] - problem.evaluate(x - eps * v, loads)[0]) / (
        2 * eps)
    assert np.linalg.norm(K @ v - fd) <= 1e-6 * np.linalg.norm(fd)
