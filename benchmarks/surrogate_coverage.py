"""Coverage of the surrogates' conformal intervals against rod cases drawn across the box.

The default study's grid (Fe 0-6 N, Fc 0-10 N, 273 cases) is swept with its check cases
(``[sweep] check_cases``, drawn uniformly in the box: :mod:`pipelines.sweep.check`) and fitted
at its order (3); each output's 95 % split-conformal interval (fit.json ``conformal``,
:mod:`pipelines.fit.conformal`) is checked for holding the rod at N more cases drawn the same
way with another seed. Repeated over ``--seeds`` draws of the check cases: split conformal
says the coverage of a new case is between 95 % and 95 % + 1/(n + 1) on average over the
draws, one draw's coverage spread by about sqrt(0.05 0.95 / (n + 2)). Beside it, the
jackknife+ of the grid alone (what the fit uses without check cases).

Run: ``.venv/bin/python benchmarks/surrogate_coverage.py [--seeds 20] [--cases 2000]``
"""

from __future__ import annotations

import argparse

import numpy as np

from pipelines.config import default_config
from pipelines.files.workspace import workspace_points
from pipelines.fit.conformal import LEVEL, jackknife_plus
from pipelines.fit.surrogate import Scaling, surrogate_from_fit
from pipelines.fit.workspace import fit_workspace
from pipelines.sweep.check import check_fields
from pipelines.sweep.solve import run_sweep


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--cases", type=int, default=2000)
    parser.add_argument("--order", type=int, default=3)
    args = parser.parse_args()
    config = default_config()

    def drawn(count: int, seed: int):  # the config with another draw of check cases
        sweep = config.sweep.model_copy(update={"check_cases": count, "check_seed": seed})
        return config.model_copy(update={"sweep": sweep})

    truth = {k: v.data for k, v in check_fields(drawn(args.cases, 10_000)).items()}
    at = (truth["check_Fe"], truth["check_Fc"])
    workspace = run_sweep(config, show_progress=False)
    grid = workspace.drop_vars([n for n in workspace.data_vars if n.startswith("check_")])
    coverage: dict[str, list[float]] = {"ux": [], "uz": []}
    for seed in range(args.seeds):
        checks = check_fields(drawn(config.sweep.check_count(), seed))
        ws = grid.assign({name: (f.dims, f.data, f.attrs) for name, f in checks.items()})
        fit = fit_workspace(ws, order=args.order)
        for name in coverage:
            block = fit["outputs"][name]["conformal"]
            assert block["method"] == "split"
            centre = surrogate_from_fit(fit, name)(*at)
            inside = np.abs(truth[f"check_{name}"] - centre) <= block["half_width"]
            coverage[name].append(100 * float(inside.mean()))
    n = config.sweep.check_count()
    print(f"split conformal, {n} check cases a draw, {args.seeds} draws, each checked on "
          f"{args.cases} other rod cases; expected mean {100 * LEVEL:g}-"
          f"{100 * (LEVEL + 1 / (n + 1)):.1f} %, sd of a draw "
          f"{100 * np.sqrt(LEVEL * (1 - LEVEL) / (n + 2)):.1f} %")
    for name, values in coverage.items():
        v = np.array(values)
        spread = v.std(ddof=1) if v.size > 1 else float("nan")
        print(f"  {name}: the default draw (seed 0) {v[0]:.1f} %; mean {v.mean():.1f} %, sd "
              f"{spread:.1f} %, range "
              f"{v.min():.1f}-{v.max():.1f} %, draws inside 93-97 %: "
              f"{int(((v >= 93) & (v <= 97)).sum())} of {v.size}")
    points = workspace_points(grid)
    scalings = dict(scaling_Fe=Scaling.from_values(points.Fe),
                    scaling_Fc=Scaling.from_values(points.Fc))
    for name in coverage:
        low, high = jackknife_plus(points.Fe, points.Fc, points.outputs[name], args.order, at,
                                   level=LEVEL, **scalings)
        value = truth[f"check_{name}"]
        print(f"  {name}, jackknife+ of the grid alone: "
              f"{100 * np.mean((low <= value) & (value <= high)):.1f} %")


if __name__ == "__main__":
    main()
