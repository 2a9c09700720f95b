"""Buckling of the standing module: the critical load against the closed form.

Run: ``.venv/bin/python examples/standing_column.py``
"""

from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from pipelines.config import load_config
from pipelines.sweep.solve import run_sweep

config = load_config(Path(__file__).with_name("standing.toml"))
workspace = run_sweep(config, show_progress=False)
EI, GA, EA, L = (
    workspace.attrs[k]
    for k in ("bending_stiffness", "shear_stiffness", "axial_stiffness", "length")
)
euler = np.pi**2 * EI / (4 * L**2)
closed_form = brentq(lambda p: p * (1 + p / GA - p / EA) - euler, 0.0, euler)
found = float(workspace.critical_Fe.sel(Fc=0.0))
print(f"Euler load pi^2 EI / 4L^2          {euler:.4f} N")
print(f"with shear and stretch (closed)    {closed_form:.4f} N")
print(f"rod solver, 50 elements            {found:.4f} N  ({found / closed_form - 1:+.1e})")
# which test decided each case: the conjugate points of the shooting solution, or the discrete
# tangent where their margin is near zero (a buckled round column: both planes at once)
tests = dict(zip(workspace.stability_test.attrs["flag_values"],
                 workspace.stability_test.attrs["flag_meanings"].split(), strict=True))
for fc in workspace.Fc.values:
    tip = workspace.sel(Fe=5.0, Fc=fc)
    print(
        f"Fc = {fc:4.2f} N, Fe = 5 N: tip at ({float(tip.x) * 1e3:6.1f}, {float(tip.y) * 1e3:6.1f},"
        f" {float(tip.z) * 1e3:6.1f}) mm, stable = {int(tip.stable)}"
        f" ({tests[int(tip.stability_test)]}: conjugate margin {float(tip.conjugate_margin):.3f},"
        f" tangent margin {float(tip.stability_margin):.3f})"
    )
