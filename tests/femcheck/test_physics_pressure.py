"""Specification of the chamber pressure load: its cap force, the curved bore and its order.

The axial force that the pressure puts on the cap closing a bore equals p times the projected
cap area; with the P2 nodes moved onto the true cylinder it must equal p π r_i² to < 0.5 % (the
issue's bound) at every mesh used here, while the straight-sided polygon is short by several %.
A closed cavity carries no net force. The geometric error of the curved bore decays with an
observed order > 2 (quadratic interpolation of a circle: the area error is O(h^4)).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from femcheck.geometry import ClosedTube
from femcheck.material import neo_hookean
from femcheck.mesh import build_mesh
from femcheck.point import FEMProblem

TUBE = ClosedTube(inner_radius=0.004, outer_radius=0.0075, length=0.04, cap_thickness=0.004)
MATERIAL = neo_hookean(0.475e6, 0.49)


def cap_force(problem: FEMProblem, pressure: float) -> float:
    """Axial force [N] of the pressure on the cap at the free end of the bore."""
    facets = problem.chambers["chamber_1"]
    z = problem.disc.X[facets.nodes[:, :3], 2].mean(axis=1)
    at_cap = np.abs(z - (-TUBE.length + TUBE.cap_thickness)) < 1e-9
    return float(-pressure * facets.area_vectors()[at_cap].sum(axis=(0, 1))[2])


@pytest.mark.parametrize("h", [0.004, 0.003])
def test_cap_force_equals_p_pi_ri2_with_curved_bore(h):
    mesh = build_mesh(TUBE, h)
    curved = FEMProblem(mesh, TUBE, MATERIAL)
    straight = FEMProblem(mesh, TUBE, MATERIAL, curve=False)
    p = 1.0e5
    exact = p * math.pi * TUBE.inner_radius**2
    # the force on the cap pushes it away from the cavity, toward -z
    assert -cap_force(curved, p) == pytest.approx(exact, rel=5e-3)
    assert -cap_force(straight, p) < (1 - 1e-2) * exact
    net = curved.chambers["chamber_1"].resultant(p)
    assert np.abs(net).max() <= 1e-10 * exact


def test_chamber_loads_are_pressures_and_only_of_chambers_in_the_mesh():
    mesh = build_mesh(TUBE, 0.004)
    problem = FEMProblem(mesh, TUBE, MATERIAL)
    loads = problem.make_loads(chamber_pressures=(4.0e4,))
    assert loads.pressures == {"chamber_1": 4.0e4}
    with pytest.raises(TypeError):
        problem.make_loads(chamber_forces=(2.0,))
    with pytest.raises(ValueError, match="chamber_2"):
        problem.make_loads(chamber_pressures=(1.0, 1.0))


def test_curved_bore_area_error_converges_faster_than_second_order():
    hs = np.array([0.004, 0.003, 0.002])
    errors = []
    for h in hs:
        problem = FEMProblem(build_mesh(TUBE, h), TUBE, MATERIAL)
        exact = math.pi * TUBE.inner_radius**2
        errors.append(abs(-cap_force(problem, 1.0) - exact) / exact)
    order = np.polyfit(np.log(hs), np.log(errors), 1)[0]
    assert order > 2.0
    assert errors[-1] < 5e-4


@pytest.mark.parametrize("half", [False, True])
def test_chamber_volume_and_end_push_scale_exactly_under_a_uniform_dilation(half):
    # x = λ X (no clamp held here) maps every volume by λ³ and every area by λ²: the chamber's
    # volume ratio is λ³ and its end-face push λ² p times the reference face area (π r_i² to
    # the curved-bore accuracy), along -z; a half model reports the full body's numbers
    # (at 4 mm the half model's end face has four triangles and two uncurved rim edges)
    mesh = build_mesh(TUBE, 0.003, half=half)
    problem = FEMProblem(mesh, TUBE, MATERIAL, fixed={})
    stretch, p = 1.1, 3.0e4
    u = (stretch - 1.0) * problem.disc.X
    full = np.zeros(problem.disc.n_dofs)
    full[: 3 * problem.disc.n_nodes] = u.ravel()
    loads = problem.make_loads(chamber_pressures=(p,))
    measure = problem.chamber_measures(full[~problem.disc.fixed], loads)["chamber_1"]
    assert measure.volume_ratio == pytest.approx(stretch**3, rel=1e-12)
    push = stretch**2 * p * math.pi * TUBE.inner_radius**2
    np.testing.assert_allclose(measure.end_force, [0.0, 0.0, -push], rtol=5e-3,
                               atol=1e-12 * push)


@pytest.mark.parametrize("half", [False, True])
def test_the_tangent_of_a_pressurised_closed_chamber_is_symmetric(half):
    # follower pressure on a closed surface is conservative (its work is p times the change
    # of the enclosed volume), so its load stiffness is the volume's second derivative and
    # the whole tangent symmetric, at any deformed state; the half model's symmetry plane
    # closes the cut chamber (u_y = 0 there). PARDISO's symmetric mode relies on it.
    problem = FEMProblem(build_mesh(TUBE, 0.004, half=half), TUBE, MATERIAL)
    rng = np.random.default_rng(3)
    free = np.flatnonzero(~problem.disc.fixed)
    x = 2e-4 * rng.standard_normal(free.size)  # m: a rough state, far from any equilibrium
    loads = problem.make_loads(chamber_pressures=(3.0e4,))
    K = problem.evaluate(x, loads)[1].copy()  # (the problem refills one matrix)
    unloaded = problem.evaluate(x, problem.make_loads(chamber_pressures=(0.0,)))[1]
    assert abs(K - unloaded).max() > 1e-6 * abs(K).max()  # the load stiffness is in K
    assert abs(K - K.T).max() < 1e-12 * abs(K).max()
