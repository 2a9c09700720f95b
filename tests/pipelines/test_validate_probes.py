"""The FEM probes of the identified rod (pipelines.validate.probes) on a plain bar.

On a slender solid cylinder beam theory holds to the FEM's mesh error: the stretch under an
axial tip load P is P L / (E pi R^2), the tip-face rotation under a lateral tip load Q is
Q L^2 / (2 E I) with I = pi R^4 / 4, and the tip deflection Q L^3 / (3 E I) (plus 0.3 % of shear
on this bar, L / R = 30, below the mesh error: shear is not identifiable here). The closed-form
checks of femcheck put this mesh's error at ~1 % (Timoshenko deflection -0.7 %, F L / EA
-0.06 %), so 2 % is asked.
"""

from __future__ import annotations

import math

import pytest

from femcheck.geometry import SolidCylinder
from femcheck.material import neo_hookean
from femcheck.mesh import build_mesh
from femcheck.point import FEMProblem, solve_point
from pipelines.validate.probes import tip_rotation

pytestmark = pytest.mark.slow  # a 3 mm bar mesh and two FEM solves (~15 s)

E, NU = 0.475e6, 0.49
BAR = SolidCylinder(radius=0.004, length=0.12)
AXIAL, LATERAL = 0.01, 2e-4  # N: linear regime (strain 4e-4, tip rotation 0.02 rad)


@pytest.fixture(scope="module")
def probes():
    problem = FEMProblem(build_mesh(BAR, 0.003), BAR, neo_hookean(E, NU))
    stretch = solve_point(problem=problem, tip_force=(0, 0, -AXIAL))
    bend = solve_point(problem=problem, tip_force=(LATERAL, 0, 0))
    assert stretch.converged and bend.converged
    return problem, stretch, bend


def test_the_axial_probe_identifies_ea_as_e_times_the_area(probes):
    _, stretch, _ = probes
    identified = AXIAL * BAR.length / -stretch.tip_displacement[2]
    assert identified == pytest.approx(E * math.pi * BAR.radius**2, rel=0.02)


def test_the_tip_face_rotation_identifies_ei_as_e_times_the_inertia(probes):
    problem, _, bend = probes
    identified = LATERAL * BAR.length**2 / (2 * tip_rotation(problem, bend.state))
    assert identified == pytest.approx(E * math.pi * BAR.radius**4 / 4, rel=0.02)


def test_the_tip_face_rotates_as_the_end_slope_of_the_bent_bar(probes):
    # theta = Q L^2 / (2 EI) against the deflection Q L^3 / (3 EI): theta = 1.5 d / L
    problem, _, bend = probes
    assert tip_rotation(problem, bend.state) == pytest.approx(
        1.5 * bend.tip_displacement[0] / BAR.length, rel=0.02)
