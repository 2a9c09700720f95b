"""Regression pins of the default study's rod sweep: any change of these numbers is deliberate.

The pinned tips were first recorded from the first landing (commit 7f4da86, the discrete
50-element rod) and re-recorded when the fourth-order shooting solver became the default: they
moved by at most 1.1e-6 m, the discrete scheme's discretisation error.

Tolerance, from the stopping rule of the discrete solver (the looser of the two): Newton stops
when every element's torque residual is below r = relative_tolerance * (EI/L + Fe_max L +
Fc_max a) = 1e-10 * 0.90 N m. A residual r (3 per element, 50 elements) moves the rotations
by at most |K^-1| |r|_2 <= sqrt(150) r / lambda_min, with lambda_min >= 1.5 (EI/L^2) l =
4.1e-3 N m/rad the lowest eigenvalue of the tangent (margin >= 1.5 on this grid), and the tip
by at most L times that: 2.9e-8 m = 2.7e-7 L. The pins hold to 3e-7 L.
"""

import numpy as np
import pytest

from pipelines.config import default_config
from pipelines.sweep.solve import run_sweep

LENGTH = 0.108  # m, the default robot
TOLERANCE = 3e-7 * LENGTH  # m

#: (Fe, Fc) in N -> tip (x, z) in m (shooting, 20 RK4 steps).
PINS = {
    (0.0, 0.0): (0.0, -0.10799999999999992),
    (6.0, 0.0): (0.0, -0.11159620453302113),
    (0.0, 10.0): (0.042165130443924934, -0.09610651589841336),
    (6.0, 10.0): (0.01397104839008409, -0.11022379182528752),
    (3.0, 5.0): (0.010738835183045223, -0.10902993710314866),
}


@pytest.fixture(scope="module")
def workspace():
    return run_sweep(default_config(), show_progress=False)


@pytest.mark.parametrize("loads", list(PINS), ids=lambda p: f"Fe={p[0]:g},Fc={p[1]:g}")
def test_default_study_tip_is_pinned(workspace, loads):
    case = workspace.sel(Fe=loads[0], Fc=loads[1])
    assert int(case.converged) == 1
    assert abs(float(case.x) - PINS[loads][0]) <= TOLERANCE
    assert abs(float(case.z) - PINS[loads][1]) <= TOLERANCE


def test_a_pure_tip_load_only_stretches_the_rod_by_fe_l_over_ea(workspace):
    # straight rod, axial dead load: u_z = -Fe L / EA exactly for the linear law
    axial = workspace.attrs["axial_stiffness"]
    expected = -6.0 * LENGTH / axial
    assert float(workspace.uz.sel(Fe=6.0, Fc=0.0)) == pytest.approx(expected, abs=TOLERANCE)


def test_the_grid_stores_status_and_pressure(workspace):
    assert (workspace.status.values == 0).all()
    area = workspace.attrs["chamber_area"]
    assert np.allclose(workspace.chamber_pressure * area, workspace.Fc, rtol=1e-15)
