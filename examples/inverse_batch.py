"""Chamber forces (and pressures) for a batch of tip targets under different loads.

Run: ``.venv/bin/python examples/inverse_batch.py``
"""

import numpy as np

from pipelines.config import default_config
from pipelines.fit.workspace import fit_workspace
from pipelines.inverse.tip_x import invert_tip_x_batch
from pipelines.model import rod_forward
from pipelines.sweep.solve import run_sweep

config = default_config()
workspace = run_sweep(config, show_progress=False)
fit = fit_workspace(workspace, order=4)
tip_loads = np.array([0.0, 2.0, 4.0, 6.0])
targets = np.array([0.03, 0.02, 0.015, 0.01])
results = invert_tip_x_batch(
    tip_loads,
    targets,
    fit,
    forward=rod_forward(config),
    chamber_area=workspace.attrs["chamber_area"],
)
for r in results:
    if r.status == "unreachable":
        print(
            f"Fe = {r.Fe:.1f} N, x = {r.x * 1e3:.1f} mm: unreachable "
            f"(x in [{r.x_range[0] * 1e3:.1f}, {r.x_range[1] * 1e3:.1f}] mm)"
        )
    else:
        print(
            f"Fe = {r.Fe:.1f} N, x = {r.x * 1e3:.1f} mm: Fc = {r.Fc:.4f} N, "
            f"p = {r.pressure / 1e3:.2f} kPa, residual {r.residual:.1e} m"
        )
