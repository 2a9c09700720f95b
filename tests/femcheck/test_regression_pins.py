"""Regression pins: FEM tip displacements of the default study's five points on a coarse mesh.

The default robot and ``[fem]`` settings (``pipelines/default.toml``) at ``mesh_size = 5 mm``
(the coarse size of the other tests), half model, each point warm-started from the previous
one. The numbers were recorded with the code before the femcheck refactor, in the validate
stage's order (0, 0), (3, 5), (6, 0), (6, 10), (0, 10) N for (Fe, Fc) (chamber forces converted
inside femcheck, chambers at femcheck's own angles, mesh read back from its file cache); the
refactored code must give them within the tolerance below. The test walks the cheaper order
(0, 0), (6, 0), (3, 5), (6, 10), (0, 10) (49 Newton iterations instead of 75): the equilibria do
not depend on the path (both orders agree to 1e-12 m). They are not a statement of accuracy
(5 mm is far from converged in h), only of "nothing changed"; re-record them, with a reason,
when the model is meant to change (mesh, material, loads or solver). They assume the gmsh
version of the venv.

Re-recorded on 2026-12-17: where curving a chord onto a bore or wall would make an element too
flat, the interior mid-edge nodes around it now follow the wall (``curve_to_cylinders``)
instead of the element staying straight; at 5 mm that keeps 13 more wall nodes on their
cylinders and moves the pressure points' tips by 1.1-1.2 % (the old values: ux 10.109 / 15.563
/ 42.028 mm at (3, 5) / (6, 10) / (0, 10) N).
"""

from __future__ import annotations

import numpy as np
import pytest

import femcheck
from pipelines.config import parse_config
from pipelines.validate.module import fem_geometry, fem_material
from pipelines.validate.points import chamber_pressures_at, half_model_applies, validation_points

#: The FEM at the default points (40 s): the slow tier (`make test-slow`).
pytestmark = pytest.mark.slow

MESH_SIZE = 0.005  # m
ORDER = [(0.0, 0.0), (6.0, 0.0), (3.0, 5.0), (6.0, 10.0), (0.0, 10.0)]  # (Fe, Fc) [N]

#: (Fe, Fc) [N] -> FEM tip-face centre displacement (ux, uy, uz) [m], recorded with the
#: wall-following curving (see the module docstring).
PINS = {
    (0.0, 0.0): (0.0, 0.0, 0.0),
    (3.0, 5.0): (0.010223148269312088, 0.0, -0.00293728904074392),
    (6.0, 0.0): (-5.326573889582373e-05, 0.0, -0.0022873526184744473),
    (6.0, 10.0): (0.0157359464798358, 0.0, -0.006221731564104705),
    (0.0, 10.0): (0.04254223018635819, 0.0, 0.005612578916077194),
}

#: Tolerance from the Newton tolerance. Newton stops when ||R|| <= relative_tolerance ||f_ext||
#: (f_ext: the nodal load vector). The residual left in the equations moves the state by
#: K^-1 R. Its worst effect on the tip is when it acts as one net force along the softest
#: (bending) mode: spread over the N free unknowns, a residual of norm ||R|| sums to a net force
#: of at most sqrt(N) ||R||, and the tip moves by that force times the module's tip compliance,
#: the load-to-stiffness scale max |u| / max F = 42 mm / 10 N that the pins themselves show.
#: So |du_tip| <= relative_tolerance ||f_ext|| sqrt(N) COMPLIANCE for each of the two states
#: compared (before and after): SAFETY = 3 covers the two plus the warm-start chain. This
#: gives 2e-8 m (6, 0) to 5e-7 m (6, 10): below 5 um, i.e. a real change (1 % in the modulus
#: moves the tip by ~1e-4 m) is caught.
COMPLIANCE = 0.042 / 10.0  # m/N
SAFETY = 3.0


@pytest.fixture(scope="module")
def solved():
    config = parse_config({"fem": {"mesh_size": MESH_SIZE}})
    geometry = fem_geometry(config)
    points = validation_points(config)
    assert {tuple(p) for p in points.tolist()} == set(PINS) == set(ORDER)
    mesh = femcheck.build_mesh(geometry, MESH_SIZE,
                               half=half_model_applies(config, points))
    problem = femcheck.FEMProblem(mesh, geometry, fem_material(config, geometry))
    direction = np.asarray(config.load.direction) / np.linalg.norm(config.load.direction)
    results, previous = {}, None
    for fe, fc in ORDER:
        pressures = chamber_pressures_at(config, fc)
        result = femcheck.solve_point(
            problem=problem, previous=previous, tip_force=fe * direction,
            chamber_pressures={f"chamber_{i + 1}": p for i, p in enumerate(pressures) if p},
            gravity=config.robot.gravity)
        load_norm = problem.evaluate(result.state, result.loads, want_tangent=False)[3]
        results[(float(fe), float(fc))] = result, load_norm, problem.n_dofs
        previous = result
    return results


@pytest.mark.parametrize("point", list(PINS), ids=[f"Fe={fe:g},Fc={fc:g}" for fe, fc in PINS])
def test_fem_tip_displacement_is_pinned(solved, point):
    result, load_norm, unknowns = solved[point]
    assert result.converged, result.reason
    relative_tolerance = femcheck.SolverSettings().relative_tolerance
    tolerance = SAFETY * relative_tolerance * load_norm * np.sqrt(unknowns) * COMPLIANCE
    print(f"{point}: tolerance {tolerance:.3g} m, "
          f"difference {np.abs(result.tip_displacement - PINS[point]).max():.3g} m")
    assert tolerance < 5e-6  # a pin, not a loose check: below 5 um on a 108 mm module
    np.testing.assert_allclose(result.tip_displacement, PINS[point], rtol=0, atol=tolerance)
