"""Specification of the load-stepping Newton solver and the point-solve result.

Tolerances: converged states differ only by the Newton tolerance (relative_tolerance 1e-8 on
the residual),
so path independence and solver independence are asked to 1e-6 relative. The self-weight check
is linear (strain 1e-5) with ν = 0 and roller supports, for which u_z = ρg(2Lz' - z'²)/(2E) is
exact in P2; geometric nonlinearity is then the only error (~strain).
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
import scipy.sparse as sp
import skfem

import femcheck.solver as solver_module
from femcheck.material import MaterialSet, neo_hookean
from femcheck.point import FEMProblem, solve_point
from femcheck.solver import (
    PardisoSolver,
    SolverSettings,
    Status,
    SuperLUSolver,
    make_linear_solver,
)

A, LENGTH = 0.01, 0.06
needs_mkl = pytest.mark.skipif(not solver_module.pardiso_available(),
                               reason="MKL (PARDISO) has no wheel on this platform")


def beam(nx=2, nz=8, half=False):
    y0 = 0.0 if half else -A / 2
    m = skfem.MeshTet.init_tensor(np.linspace(-A / 2, A / 2, nx + 1),
                                  np.linspace(y0, A / 2, nx + 1),
                                  np.linspace(-LENGTH, 0, nz + 1))
    names = {"clamp": lambda x: x[2] > -1e-12, "tip": lambda x: x[2] < -LENGTH + 1e-12,
             "x0": lambda x: x[0] < -A / 2 + 1e-12, "y0": lambda x: x[1] < y0 + 1e-12,
             "chamber_1": lambda x: x[0] > A / 2 - 1e-12}
    if half:
        names["symmetry"] = lambda x: x[1] < 1e-12
    return m.with_boundaries(names)


@pytest.fixture(scope="module")
def problem():
    return FEMProblem(beam(), None, neo_hookean(1.0e6, 0.45))


def test_large_deflection_reaches_full_load_independently_of_the_steps(problem):
    # P L² / EI = 8: large rotation of the tip
    EI = 1.0e6 * A**4 / 12
    tip = (8 * EI / LENGTH**2, 0, 0)
    res = solve_point(problem=problem, tip_force=tip)
    assert res.converged and res.load_fraction == 1.0 and res.reason == ""
    stepped = solve_point(problem=problem, tip_force=tip,
                          settings=SolverSettings(initial_load_step=0.1, max_load_step=0.25))
    assert stepped.converged and stepped.load_steps >= 4
    np.testing.assert_allclose(stepped.tip_displacement, res.tip_displacement, rtol=1e-6)
    assert res.tip_displacement[0] > 0.5 * LENGTH
    assert res.tip_displacement[2] > 0.1 * LENGTH  # the tip rises as the beam swings over
    assert res.principal_stretch.shape == (problem.mesh.t.shape[1], 3)
    assert res.J.min() > 0
    mesh = res.to_meshio()
    assert mesh.point_data["displacement"].shape == (problem.mesh.p.shape[1], 3)
    # reference points plus the displacement field: Warp By Vector deforms it once
    np.testing.assert_array_equal(mesh.points, problem.mesh.p.T)


def test_progress_is_reported_after_every_iteration_and_ends_at_full_load(problem):
    seen = []
    res = solve_point(problem=problem, tip_force=(0.2, 0.0, -0.5), progress=seen.append,
                      settings=SolverSettings(initial_load_step=0.5))
    assert res.converged and res.load_steps == 2
    assert [s.newton_iterations for s in seen] == sorted(s.newton_iterations for s in seen)
    assert seen[-1].newton_iterations == res.newton_iterations
    assert seen[-1].residual_norm <= seen[-1].tolerance and seen[-1].fraction_done == 1.0
    assert {s.target for s in seen} == {0.5, 1.0}
    assert all(0.0 <= s.fraction_done <= 1.0 for s in seen)


def test_warm_start_along_a_path_gives_the_same_state(problem):
    target = (0.2, 0.0, -0.5)
    direct = solve_point(problem=problem, tip_force=target)
    first = solve_point(problem=problem, tip_force=(0.1, 0.0, -0.2))
    warm = solve_point(previous=first, tip_force=target)
    assert direct.converged and first.converged and warm.converged
    np.testing.assert_allclose(warm.tip_displacement, direct.tip_displacement, rtol=1e-6,
                               atol=1e-12)
    assert warm.newton_iterations <= direct.newton_iterations


@needs_mkl
def test_superlu_and_pardiso_agree():
    mesh = beam(nz=4)
    tip = (0.05, 0.0, -0.3)
    a = solve_point(mesh, None, neo_hookean(1e6, 0.45), tip_force=tip, linear_solver="pardiso")
    b = solve_point(mesh, None, neo_hookean(1e6, 0.45), tip_force=tip, linear_solver="superlu")
    np.testing.assert_allclose(a.tip_displacement, b.tip_displacement, rtol=1e-6)


def test_failure_is_reported_never_as_converged(problem):
    # a follower pressure of 50 shear moduli on one face has no equilibrium nearby
    res = solve_point(problem=problem, chamber_pressures=(50 * 1e6 / 2.9,),
                      settings=SolverSettings(min_load_step=0.05, max_iterations=10))
    assert not res.converged
    assert res.status in (Status.LOAD_STEP_TOO_SMALL, Status.MAX_LOAD_STEPS)
    assert res.load_fraction < 1.0
    assert res.reason
    assert res.loads.pressures["chamber_1"] == pytest.approx(
        res.load_fraction * 50 * 1e6 / 2.9)


def test_self_weight_of_a_hanging_bar():
    rho, g, E = 1000.0, 9.81, 1.0e6
    mesh = beam(nz=4)
    mats = MaterialSet(neo_hookean(E, 0.0, density=rho))
    problem = FEMProblem(mesh, None, mats, fixed={"clamp": (2,), "x0": (0,), "y0": (1,)})
    res = solve_point(problem=problem, gravity=(0, 0, -g))
    assert res.converged
    assert -res.tip_displacement[2] == pytest.approx(rho * g * LENGTH**2 / (2 * E), rel=1e-3)


def test_half_model_fixes_uy_and_refuses_y_loads():
    half = FEMProblem(beam(half=True), None, neo_hookean(1e6, 0.45))
    full = FEMProblem(beam(), None, neo_hookean(1e6, 0.45))
    assert half.half and not full.half
    tip = (0.05, 0.0, -0.3)
    a = solve_point(problem=half, tip_force=tip)
    b = solve_point(problem=full, tip_force=tip)
    np.testing.assert_allclose(a.tip_displacement, b.tip_displacement, rtol=0,
                               atol=2e-3 * a.tip_displacement[0])
    with pytest.raises(ValueError, match="half model"):
        half.make_loads(tip_force=(0.0, 0.1, 0.0))


def test_superlu_solves_zero_diagonals_and_repeats_itself_bit_for_bit():
    # the incompressible pressure block has zero pivots: SuperLU must still solve exactly
    A = sp.csr_matrix((np.r_[0.0, 1.0, 1.0, 0.0, 2.0, 2.0, 1.0], np.r_[0, 1, 0, 1, 2, 1, 2],
                       np.r_[0, 2, 5, 7]), shape=(3, 3))
    b = np.array([1.0, 2.0, 3.0])
    np.testing.assert_allclose(A @ SuperLUSolver().solve(A, b), b, rtol=1e-12)
    mesh = beam(nz=4)
    tip = (0.05, 0.0, -0.3)
    runs = [solve_point(mesh, None, neo_hookean(1e6, 0.45), tip_force=tip,
                        linear_solver="superlu") for _ in range(2)]
    assert runs[0].problem.solver.name == "superlu"
    np.testing.assert_array_equal(runs[0].state, runs[1].state)


def test_auto_picks_pardiso_with_mkl_and_superlu_without(monkeypatch):
    expected = "pardiso" if solver_module.pardiso_available() else "superlu"
    assert make_linear_solver("auto").name == expected
    solver_module._mkl_library.cache_clear()
    monkeypatch.setitem(sys.modules, "pypardiso", None)  # import fails as without the wheel
    try:
        assert not solver_module.pardiso_available()
        assert make_linear_solver("auto").name == "superlu"
        with solver_module.mkl_threads(1):  # nothing to set without MKL
            pass
    finally:
        solver_module._mkl_library.cache_clear()


@needs_mkl
def test_pardiso_solves_a_zero_diagonal_and_its_general_mode_fallback_works():
    # structurally symmetric with zero pivots, like the incompressible pressure block
    A = sp.csr_matrix((np.r_[0.0, 1.0, 1.0, 0.0, 2.0, 2.0, 1.0], np.r_[0, 1, 0, 1, 2, 1, 2],
                       np.r_[0, 2, 5, 7]), shape=(3, 3))
    b = np.array([1.0, 2.0, 3.0])
    fast = PardisoSolver()
    np.testing.assert_allclose(A @ fast.solve(A, b), b, rtol=1e-12)
    forced = PardisoSolver(check=-1.0)  # reject every fast solve
    np.testing.assert_allclose(A @ forced.solve(A, b), b, rtol=1e-12)
    assert forced.fallbacks == 1


@needs_mkl
def test_pardiso_solves_an_unsymmetric_matrix_through_its_general_mode():
    # the symmetric mode reads the upper triangle only, so it solves [[2, 1], [1, 3]] here:
    # the residual check on the whole matrix rejects that and the general mode solves A
    A = sp.csr_matrix(np.array([[2.0, 1.0], [0.5, 3.0]]))
    b = np.array([1.0, 2.0])
    solver = PardisoSolver()
    np.testing.assert_allclose(A @ solver.solve(A, b), b, rtol=1e-12)
    assert solver.fallbacks == 1
