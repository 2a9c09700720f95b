"""Specification of the module under the default extreme load (Fe = 6 N, Fc = 10 N), coarse.

A short module (50 mm, one link, one ring per span) on a 5 mm half mesh keeps this in CI. At
Fc = 10 N the chamber pressure is p = 10 N / (π (4 mm)²) = 199 kPa = 1.25 μ, twice the inflation
limit of a free Neo-Hookean tube with b/a = 1.875 (μ ln(b/a) = 0.63 μ): without reinforcement
along the whole chamber there is no equilibrium, and the solver must say so rather than report a
partial load; with the default smeared hoop fibres the full load is reached. Chamber 1 sits on
the -x side, so its pressure bends the module toward +x; the hanging load pulls the tip down.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from femcheck import SolverSettings, Status
from femcheck.mesh import build_mesh
from femcheck.point import FEMProblem, module_materials, solve_point

from .study import HOOP_MODULUS, NU, E, short_module

GEOMETRY = short_module()
RHO = 1070.0  # kg/m^3 (no gravity here: it only needs a value)
CHAMBER_AREA = math.pi * 0.004**2  # m^2, bore of the study's tubes
PRESSURE = 10.0 / CHAMBER_AREA  # Pa: Fc = 10 N


@pytest.fixture(scope="module")
def mesh(tmp_path_factory):
    return build_mesh(GEOMETRY, 0.005, half=True)


def test_pressure_exceeds_the_free_tube_inflation_limit():
    mu = E / (2 * (1 + NU))
    p = PRESSURE
    assert p > 1.9 * mu * math.log(GEOMETRY.outer_radius / GEOMETRY.inner_radius)


def test_hoop_reinforced_module_reaches_full_load(mesh):
    problem = FEMProblem(mesh, GEOMETRY, module_materials(GEOMETRY, E, NU, density=RHO,
                                                          hoop_modulus=HOOP_MODULUS))
    assert problem.half
    assert problem.materials.reinforcement.modulus == HOOP_MODULUS
    res = solve_point(problem=problem, tip_force=(0, 0, -6.0),
                      chamber_pressures=(PRESSURE, 0, 0))
    assert res.converged and res.load_fraction == 1.0 and res.reason == ""
    assert res.status is Status.CONVERGED and res.detail == ""
    assert res.tip_displacement[0] > 0.05 * GEOMETRY.length
    assert res.tip_displacement[2] < 0
    assert res.tip_displacement[1] == 0.0
    assert res.J.min() > 0
    # the dilated chamber pushes on more than its undeformed bore, Fc = p pi r_i^2 = 10 N
    # (measured +13 %), along the tip's axis, which the bending turned toward +x
    chamber = res.chambers["chamber_1"]
    assert chamber.volume_ratio > 1.1
    assert np.linalg.norm(chamber.end_force) > 1.05 * 10.0
    assert chamber.end_force[0] > 0 > chamber.end_force[2]


@pytest.mark.slow  # a Newton run to failure (15-35 s)
def test_rings_alone_balloon_and_the_failure_is_reported(mesh):
    problem = FEMProblem(mesh, GEOMETRY, module_materials(GEOMETRY, E, NU, density=RHO,
                                                          hoop_modulus=None))
    assert problem.materials.reinforcement is None
    res = solve_point(problem=problem, tip_force=(0, 0, -6.0),
                      chamber_pressures=(PRESSURE, 0, 0),
                      settings=SolverSettings(min_load_step=0.05))
    assert not res.converged
    assert res.status is Status.LOAD_STEP_TOO_SMALL
    assert 0.0 < res.load_fraction < 1.0
    assert res.reason.startswith(Status.LOAD_STEP_TOO_SMALL.message)
    assert "load fraction" in res.detail
    assert res.principal_stretch[:, 0].max() > 1.5
