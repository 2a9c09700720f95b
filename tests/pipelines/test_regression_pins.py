"""Regression pins: the default study's order-3 fit, recorded before the fit refactor.

The numbers below are the ux and uz monomial coefficients (Eq. (14) order, SI) of
``fit_workspace(run_sweep(default_config()), order=3)``, re-recorded on 2026-12-15 when the
default rod solver became the fourth-order shooting solver (they moved by up to 1e-4 relative,
the discrete 50-element scheme's error; the fit itself was checked bit-identical across the
split of ``pipelines/fit.py`` before that). A change of the rod model, the sweep or the fit that
moves them beyond the tolerance fails here.

Tolerance. The rod solver stops at a torque residual of ``relative_tolerance = 1e-10`` of the
torque scale, which bounds the tip error by ``2.7e-7 L`` (L = 0.108 m; the derivation is in
``test_regression_pins_sweep.py``). A least-squares fit
maps a data perturbation ``dy`` to ``dc = pinv(M) dy`` (M: monomial design matrix of the used
cases), so with ``|dy_k| <= eps_tip`` every point, ``|dc_j| <= sum_k |pinv(M)_jk| eps_tip``:
this is the fit's conditioning as it acts on each coefficient (3e-5 .. 3e-3 relative with
that bound). The fit's own round-off (cond ~ 3 in the scaled basis, then an exact conversion)
is ~1e-16 relative and negligible.
"""

from __future__ import annotations

import numpy as np
import pytest

from pipelines.config import default_config
from pipelines.files.workspace import workspace_points
from pipelines.fit.workspace import fit_workspace
from pipelines.sweep.solve import run_sweep

PINNED = {
    "ux": [
        0.0006495239919901298,
        -0.0015322115126154444,
        0.004288975986106202,
        0.0006327828252776796,
        -0.0009328892890216537,
        -1.2965447170953114e-05,
        -6.773825902799391e-05,
        7.505154167460775e-05,
        4.317106953141252e-06,
        -4.680056485895738e-07,
    ],
    "uz": [
        -8.166504248849475e-05,
        -0.0008844238100925035,
        0.00022455060367936768,
        0.0002217027735502939,
        -0.0002384142321740117,
        8.774139728847462e-05,
        -3.1353949013625317e-05,
        3.9204944812745957e-05,
        -1.472783106173707e-05,
        -4.8349647172463786e-08,
    ],
}
#: Tip error left by the rod solver's tolerance, relative to the robot's length [-].
TIP_ERROR_PER_LENGTH = 3e-7
SAFETY = 1.0


@pytest.fixture(scope="module")
def default_fit():
    config = default_config()
    workspace = run_sweep(config, show_progress=False)
    return config, workspace, fit_workspace(workspace, order=3)


def coefficient_tolerance(workspace, length: float) -> np.ndarray:
    """|dc_j| for tip errors of TIP_ERROR_PER_LENGTH * L at every used case [SI]."""
    points = workspace_points(workspace)
    E, C = points.Fe, points.Fc
    exponents = [(d - k, k) for d in range(4) for k in range(d + 1)]  # Eq. (14)
    design = np.column_stack([E**i * C**j for i, j in exponents])
    bound = np.abs(np.linalg.pinv(design)).sum(axis=1) * TIP_ERROR_PER_LENGTH * length
    return SAFETY * bound


@pytest.mark.parametrize("name", ["ux", "uz"])
def test_default_study_order_3_coefficients_are_pinned(default_fit, name):
    config, workspace, fit = default_fit
    out = fit["outputs"][name]
    assert out["order"] == 3 and fit["cases"]["used"] == fit["cases"]["total"] == 13 * 21
    tolerance = coefficient_tolerance(workspace, config.robot.length)
    got, pinned = np.array(out["coefficients"]), np.array(PINNED[name])
    assert np.all(np.abs(got - pinned) <= tolerance), (got - pinned) / tolerance
