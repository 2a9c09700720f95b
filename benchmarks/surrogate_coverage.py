"""Coverage of the surrogates' jackknife+ intervals against rod cases off the fitting grid.

The default study's grid (Fe 0-6 N, Fc 0-10 N, 273 cases) is fitted at its order (3); then
N cases drawn uniformly in the same box are solved on the rod by the same loading protocol
(``softreach predict``'s rows: chamber 1 raised at Fe = 0, then the tip load), and each
output's 95 % jackknife+ interval (:mod:`pipelines.fit.conformal`) at those points is checked
for holding the rod's value. Expected about 95 % (at least 90 % is guaranteed for exchangeable
cases; grid and uniform cases are not quite that). Also per output: the interval's mean half
width beside the fit's RMS error.

Run: ``.venv/bin/python benchmarks/surrogate_coverage.py [--cases 2000] [--order 3]``
"""

from __future__ import annotations

import argparse

import numpy as np

from pipelines.config import default_config, parse_config
from pipelines.files.workspace import workspace_points
from pipelines.fit.conformal import LEVEL, jackknife_plus
from pipelines.fit.surrogate import Scaling
from pipelines.predict.rows import Rows
from pipelines.predict.solve import predict_rows
from pipelines.sweep.solve import run_sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=2000)
    parser.add_argument("--order", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    config = default_config()
    workspace = run_sweep(config, show_progress=False)
    rng = np.random.default_rng(args.seed)
    new = np.column_stack([rng.uniform(0, 6, args.cases), rng.uniform(0, 10, args.cases)])
    robot = parse_config({"robot": {"actuators": [
        {"name": "Fc", "module": 1, "chamber": 1, "unit": "N"}]}})
    tips = predict_rows(robot, Rows(new, [], [[]] * args.cases)).positions[:, 0]
    rest = np.array([0.0, 0.0, -config.robot.length])
    points = workspace_points(workspace)
    fe, fc = points.Fe, points.Fc
    for k, name in ((0, "ux"), (2, "uz")):
        values = points.outputs[name]
        scalings = dict(scaling_Fe=Scaling.from_values(fe), scaling_Fc=Scaling.from_values(fc))
        low, high = jackknife_plus(fe, fc, values, args.order, (new[:, 0], new[:, 1]),
                                   level=LEVEL, **scalings)
        truth = tips[:, k] - rest[k]
        inside = (low <= truth) & (truth <= high)
        print(f"{name}: {100 * inside.mean():.1f} % of {args.cases} rod cases inside the "
              f"{100 * LEVEL:g} % jackknife+ intervals of the order-{args.order} fit "
              f"(binomial sd {100 * np.sqrt(LEVEL * (1 - LEVEL) / args.cases):.1f} %); mean half "
              f"width {0.5e3 * np.mean(high - low):.3f} mm")


if __name__ == "__main__":
    main()
