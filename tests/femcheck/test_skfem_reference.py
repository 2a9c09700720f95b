"""The numba kernels against a scikit-fem forms implementation of the same mixed problem.

The reference is written independently with scikit-fem's Taylor–Hood elements (vector P2
displacement, P1 pressure), its bases, its quadrature and its numpy helpers, following the
pattern of scikit-fem's nearly incompressible hyperelastic example (ex36): the decoupled Yeoh /
Neo-Hookean energy ``W = C10 (Ī1 - 3) + C20 (Ī1 - 3)² + p (J - 1) - p²/(2K)``, its residual and a
hand-derived tangent (the directional derivative of the residual), plus the follower pressure
``p J F^-T N`` (Nanson) on a face with its own tangent. Both sides use the same 4-point
degree-2 tetrahedron rule (scikit-fem's ``intorder=2`` is that rule; checked below), on
straight tetrahedra and on curved (isoparametric) ones whose mid-edge nodes move alike on both
sides (scikit-fem's ``MeshTet2``), and the surface load is a degree-4 polynomial integrated
exactly by either side's rule, so residual and tangent must agree to round-off: 1e-10
relative is asked (measured: 4e-15 and 2e-15).

femcheck stores the pressure scaled, ``p = s q``, with its rows multiplied by ``s``
(``Discretization.pressure_scale``): the reference is mapped the same way, and onto femcheck's
node numbering through scikit-fem's ``nodal_dofs`` / ``edge_dofs``. Determinants come from
``skfem.helpers.det`` (numpy), not the autodiff helpers (the field notes report a sign error
in the 3x3 autodiff ``det`` of 12.0.1).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import skfem
from skfem import (
    Basis,
    BilinearForm,
    ElementTetP1,
    ElementTetP2,
    ElementVector,
    FacetBasis,
    LinearForm,
    asm,
)
from skfem.helpers import ddot, det, dot, grad, inv, mul, transpose
from skfem.quadrature import get_quadrature
from skfem.refdom import RefTet

from femcheck.assembly import TET_QP, TET_QW
from femcheck.material import Material, MaterialSet, neo_hookean, yeoh
from femcheck.point import FEMProblem

A, LENGTH = 0.01, 0.015  # m
PRESSURE = 4.0e4  # Pa, follower load on the face x = A
MATERIALS = {
    "neo-hookean": neo_hookean(0.475e6, 0.49),
    "yeoh": yeoh(1.1e5, 2.0e4, 3.0e3, poisson_ratio=0.45),
}


def kinematics(displacement) -> dict[str, np.ndarray]:
    """F, J, F^-T and tr C at the quadrature points of an interpolated displacement field
    (computed once and handed to the forms, which scikit-fem calls per pair of basis
    functions)."""
    F = grad(displacement) + np.eye(3)[:, :, None, None]
    return {"F": F, "J": det(F), "FiT": transpose(inv(F)), "I1": ddot(F, F)}


def state(w):
    return w["F"], w["J"], w["FiT"], w["I1"]


def make_forms(material: Material):
    """Residual and tangent forms of the mixed problem (reference, in Pa and m)."""
    c10, c20, c30 = material.C10, material.C20, material.C30
    inv_k = material.inverse_bulk

    def derivatives(e):
        return c10 + 2 * c20 * e + 3 * c30 * e * e, 2 * c20 + 6 * c30 * e

    def first_piola(w):
        F, J, FiT, I1 = state(w)
        a = J ** (-2.0 / 3.0)
        W1, _ = derivatives(a * I1 - 3.0)
        G = 2.0 * F - (2.0 / 3.0) * I1 * FiT
        return W1 * a * G + w["pres"] * J * FiT

    @LinearForm
    def residual_u(v, w):
        return ddot(first_piola(w), grad(v))

    @LinearForm
    def residual_p(q, w):
        _, J, _, _ = state(w)
        return (J - 1.0 - w["pres"] * inv_k) * q

    @BilinearForm
    def tangent_uu(du, v, w):
        F, J, FiT, I1 = state(w)
        H = grad(du)
        a = J ** (-2.0 / 3.0)
        e = a * I1 - 3.0
        W1, W2 = derivatives(e)
        G = 2.0 * F - (2.0 / 3.0) * I1 * FiT
        tr = ddot(FiT, H)  # d(ln J)[H]
        dI1 = 2.0 * ddot(F, H)
        dFiT = -mul(FiT, mul(transpose(H), FiT))
        da = -(2.0 / 3.0) * a * tr
        de = da * I1 + a * dI1
        dG = 2.0 * H - (2.0 / 3.0) * dI1 * FiT - (2.0 / 3.0) * I1 * dFiT
        dP = (W2 * de * a * G + W1 * da * G + W1 * a * dG
              + w["pres"] * J * (tr * FiT + dFiT))
        return ddot(dP, grad(v))

    @BilinearForm
    def tangent_up(dp, v, w):  # trial: pressure, test: displacement
        _, J, FiT, _ = state(w)
        return dp * J * ddot(FiT, grad(v))

    @BilinearForm
    def tangent_pu(du, q, w):  # trial: displacement, test: pressure
        _, J, FiT, _ = state(w)
        return q * J * ddot(FiT, grad(du))

    @BilinearForm
    def tangent_pp(dp, q, w):
        return -inv_k * dp * q

    return residual_u, residual_p, tangent_uu, tangent_up, tangent_pu, tangent_pp


@LinearForm
def follower_residual(v, w):
    """``+p ∫ J F^-T N · v dA``: the residual of the pressure ``-p n da`` on the solid."""
    _, J, FiT, _ = state(w)
    return PRESSURE * dot(mul(J * FiT, w.n), v)


@BilinearForm
def follower_tangent(du, v, w):
    _, J, FiT, _ = state(w)
    H = grad(du)
    dcof = J * (ddot(FiT, H) * FiT - mul(FiT, mul(transpose(H), FiT)))
    return PRESSURE * dot(mul(dcof, w.n), v)


def box_mesh() -> skfem.MeshTet:
    mesh = skfem.MeshTet.init_tensor(np.linspace(0, A, 3), np.linspace(0, A, 3),
                                     np.linspace(-LENGTH, 0, 4))
    return mesh.with_boundaries({"tip": lambda x: x[2] < -LENGTH + 1e-12,
                                 "chamber_1": lambda x: x[0] > A - 1e-12})


def curved(mesh: skfem.MeshTet) -> skfem.MeshTet2:
    """The same mesh with its mid-edge nodes moved by a smooth bulge (isoparametric P2)."""
    mid = 0.5 * (mesh.p[:, mesh.edges[0]] + mesh.p[:, mesh.edges[1]])
    bulge = 0.04 * A * np.sin(np.pi * mid[1] / A) * np.sin(np.pi * mid[2] / LENGTH)
    mid = mid + np.array([bulge, 0.5 * bulge, -bulge])
    return skfem.MeshTet2(np.hstack([mesh.p, mid]), mesh.t, _boundaries=mesh.boundaries)


def test_scikit_fem_order_2_rule_is_the_kernel_rule():
    points, weights = get_quadrature(RefTet, 2)
    ours = {tuple(np.round(p, 14)) for p in TET_QP}
    assert {tuple(np.round(p, 14)) for p in points.T} == ours
    np.testing.assert_allclose(weights, TET_QW, rtol=1e-15)


def femcheck_numbering(problem: FEMProblem, ub: Basis, pb: Basis) -> np.ndarray:
    """femcheck's free unknown of every reference unknown (displacement, then pressure)."""
    disc = problem.disc
    mesh = problem.mesh
    ours = np.empty(ub.N + pb.N, dtype=np.int64)
    for c in range(3):
        ours[ub.nodal_dofs[c]] = 3 * np.arange(mesh.p.shape[1]) + c
        ours[ub.edge_dofs[c]] = 3 * disc.edge_node(mesh.edges[0], mesh.edges[1]) + c
    ours[ub.N + pb.nodal_dofs[0]] = 3 * disc.n_nodes + np.arange(mesh.p.shape[1])
    return disc.free_index[ours]


@pytest.mark.parametrize("geometry", ["straight", "curved"])
@pytest.mark.parametrize("name", list(MATERIALS))
def test_kernel_residual_and_tangent_equal_the_scikit_fem_forms(name, geometry):
    material = MATERIALS[name]
    mesh = box_mesh()
    problem = FEMProblem(mesh, None, MaterialSet(material), fixed={})
    assert problem.n_dofs == 3 * problem.disc.n_nodes + mesh.p.shape[1]  # nothing held
    reference_mesh = mesh
    if geometry == "curved":  # femcheck's mid-edge nodes where scikit-fem's MeshTet2 has them
        reference_mesh = curved(mesh)
        edge_nodes = problem.disc.edge_node(mesh.edges[0], mesh.edges[1])
        problem.disc.X[edge_nodes] = reference_mesh.doflocs[:, mesh.p.shape[1]:].T
        problem.disc.update_geometry()
    ub = Basis(reference_mesh, ElementVector(ElementTetP2()), intorder=2)
    pb = Basis(reference_mesh, ElementTetP1(), intorder=2)
    fb = FacetBasis(reference_mesh, ElementVector(ElementTetP2()),
                    facets=mesh.boundaries["chamber_1"], intorder=4)
    rng = np.random.default_rng(11)
    # a smooth large deformation (strains ~0.2, bending) plus nodal noise, m
    X = ub.doflocs
    gradient = 0.15 * rng.standard_normal((3, 3))
    curvature = 20.0 * rng.standard_normal(3)  # 1/m
    u_field = gradient @ X + np.outer(curvature, X[2] ** 2)
    component = np.zeros(ub.N, dtype=int)
    for c in range(3):
        component[ub.nodal_dofs[c]] = c
        component[ub.edge_dofs[c]] = c
    u_ref = u_field[component, np.arange(ub.N)] + 5e-5 * rng.standard_normal(ub.N)
    p_ref = material.shear_modulus * (0.3 + 0.2 * rng.standard_normal(pb.N))  # Pa
    fields = {**kinematics(ub.interpolate(u_ref)), "pres": pb.interpolate(p_ref)}
    facet_fields = kinematics(fb.interpolate(u_ref))
    res_u, res_p, k_uu, k_up, k_pu, k_pp = make_forms(material)
    R_u = asm(res_u, ub, **fields) + asm(follower_residual, fb, **facet_fields)
    R_p = asm(res_p, pb, **fields)
    K_uu = asm(k_uu, ub, **fields) + asm(follower_tangent, fb, **facet_fields)
    K_up, K_pu, K_pp = asm(k_up, pb, ub, **fields), asm(k_pu, ub, pb, **fields), asm(
        k_pp, pb, **fields)
    assert K_up.shape == (ub.N, pb.N) and K_pu.shape == (pb.N, ub.N)

    # the same state in femcheck's unknowns: scaled pressure q = p / s, pressure rows times s
    s = problem.disc.pressure_scale
    ours = femcheck_numbering(problem, ub, pb)
    assert np.all(ours >= 0) and np.unique(ours).size == problem.n_dofs
    x = np.empty(problem.n_dofs)
    x[ours] = np.concatenate([u_ref, p_ref / s])
    scale = np.concatenate([np.ones(ub.N), np.full(pb.N, s)])
    R_ref = np.empty(problem.n_dofs)
    R_ref[ours] = scale * np.concatenate([R_u, R_p])
    K_ref = sp.diags(scale) @ sp.bmat([[K_uu, K_up], [K_pu, K_pp]]) @ sp.diags(scale)
    K_ref = K_ref.tocoo()
    K_ref = sp.csr_matrix((K_ref.data, (ours[K_ref.row], ours[K_ref.col])),
                          shape=(problem.n_dofs,) * 2)

    loads = problem.make_loads(chamber_pressures={"chamber_1": PRESSURE})
    R, K, min_j, _ = problem.evaluate(x, loads)
    assert 0.5 < min_j < 0.95  # a genuinely deformed state
    assert np.linalg.norm(R - R_ref) <= 1e-10 * np.linalg.norm(R_ref)
    assert sp.linalg.norm(K - K_ref) <= 1e-10 * sp.linalg.norm(K_ref)
    assert abs(K_ref - K_ref.T).max() > 1e-6 * abs(K_ref).max()  # the follower tangent
