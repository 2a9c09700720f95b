"""``softreach design`` against a fine grid of the same bounds (issue 29's example).

Maximise the lateral reach ux at (Fe, Fc) = (3 N, 10 N), hanging, while a 1 N sideways push
at the tip (load.angle = 90 deg, Fc = 0) deflects it at most 20 mm, over the module's length
0.06-0.20 m and its chamber offset 9-14 mm. Prints the design's optimum, its constraint and
wall time (through the CLI), and the best feasible point of an N x M grid of the same bounds
on the same model (the discrete rod), side by side.

Run: ``.venv/bin/python benchmarks/design_grid.py [--lengths 57] [--offsets 41]``
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pipelines.config import default_config
from pipelines.design.evaluate import evaluate
from pipelines.design.spec import parse_limit, parse_result

OBJECTIVE = "ux@Fe=3,Fc=10"
LIMIT = "ux@Fe=1,Fc=0,load.angle=90 <= 0.02"
BOUNDS = {"robot.length": (0.06, 0.20), "robot.chambers.offset": (0.009, 0.014)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lengths", type=int, default=57)
    parser.add_argument("--offsets", type=int, default=41)
    args = parser.parse_args()
    vary = ",".join(f"{k}={lo}:{hi}" for k, (lo, hi) in BOUNDS.items())
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pipelines.cli", "design", "--maximize",
                        OBJECTIVE, "--subject-to", LIMIT, "--vary", vary, "--out", tmp],
                       check=True, capture_output=True)
        wall = time.perf_counter() - start
        found = json.loads((Path(tmp) / "design.json").read_text())
    limit = found["constraints"][0]
    print(f"design: ux = {1e3 * found['objective']['value']:.4f} mm at "
          + ", ".join(f"{k} = {v:.6g}" for k, v in found["optimum"].items())
          + f"; limit {1e3 * limit['value']:.6f} mm (bound {1e3 * limit['bound']:g} mm, "
          f"relative excess {max(limit['value'] / limit['bound'] - 1, 0):.1e}); gradient "
          f"check {found['gradient_check']['max_relative_error']:.1e}; "
          f"{found['evaluations']} evaluations, {wall:.1f} s wall through the CLI")
    config, keys = default_config(), list(BOUNDS)
    objective, constraint = parse_result(OBJECTIVE, "-"), parse_limit(LIMIT)
    start = time.perf_counter()
    best = (-np.inf, None, None)
    for length in np.linspace(*BOUNDS["robot.length"], args.lengths):
        for offset in np.linspace(*BOUNDS["robot.chambers.offset"], args.offsets):
            x = np.array([length, offset])
            side = evaluate(config, keys, x, constraint.result, gradient=False)
            if not (side.stable and side.value <= constraint.bound):
                continue
            reach = evaluate(config, keys, x, objective, gradient=False)
            if reach.stable and reach.value > best[0]:
                best = (reach.value, x, side.value)
    print(f"grid {args.lengths} x {args.offsets}: best feasible ux = {1e3 * best[0]:.4f} mm at "
          f"length {best[1][0]:.6g} m, offset {best[1][1]:.6g} m (limit "
          f"{1e3 * best[2]:.4f} mm), {time.perf_counter() - start:.1f} s")
    print(f"design / grid reach: {found['objective']['value'] / best[0]:.5f}")


if __name__ == "__main__":
    main()
