"""``softreach design`` against a fine grid of the same bounds (issue 29's examples).

``--case 2d`` (default): maximise the lateral reach ux at (Fe, Fc) = (3 N, 10 N), hanging,
while a 1 N sideways push at the tip (load.angle = 90 deg, Fc = 0) deflects it at most 20 mm.
``--case 3d``: maximise the reachable volume at Fe = 3 N of the three chambers at pressures up
to 100 kPa (a 5^3 grid of pressures, the "moment+axial" actuation) while the stability margin
at (3 N, 10 N) stays at least 1.6. Both over the module's length 0.06-0.20 m and its chamber
offset 9-14 mm. Prints the design's optimum, its limit and wall time (through the CLI), and
the best feasible point of an N x M grid of the same bounds on the same model (the config's
solver), side by side.

Run: ``.venv/bin/python benchmarks/design_grid.py [--case 2d|3d] [--lengths N] [--offsets M]``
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

from pipelines.config import default_config, load_config
from pipelines.design.evaluate import evaluate
from pipelines.design.spec import parse_limit, parse_result

CASES = {
    "2d": ("ux@Fe=3,Fc=10", "ux@Fe=1,Fc=0,load.angle=90 <= 0.02", None),
    "3d": ("volume@Fe=3", "stability_margin@Fe=3,Fc=10 >= 1.6", """
[robot]
actuation = "moment+axial"
[sweep]
Fe = { values = [3.0] }
pressure1 = { start = 0.0, stop = 1.0e5, step = 2.5e4 }
pressure2 = { start = 0.0, stop = 1.0e5, step = 2.5e4 }
pressure3 = { start = 0.0, stop = 1.0e5, step = 2.5e4 }
[fem]
enabled = false
"""),
}
BOUNDS = {"robot.length": (0.06, 0.20), "robot.chambers.offset": (0.009, 0.014)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=sorted(CASES), default="2d")
    parser.add_argument("--lengths", type=int, default=None, help="default 57 (2d), 15 (3d)")
    parser.add_argument("--offsets", type=int, default=None, help="default 41 (2d), 11 (3d)")
    args = parser.parse_args()
    objective_text, limit_text, toml = CASES[args.case]
    lengths = args.lengths or (57 if args.case == "2d" else 15)
    offsets = args.offsets or (41 if args.case == "2d" else 11)
    vary = ",".join(f"{k}={lo}:{hi}" for k, (lo, hi) in BOUNDS.items())
    with tempfile.TemporaryDirectory() as tmp:
        config_args = []
        if toml is not None:
            (Path(tmp) / "design.toml").write_text(toml)
            config_args = [str(Path(tmp) / "design.toml")]
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pipelines.cli", "design", *config_args,
                        "--maximize", objective_text, "--subject-to", limit_text, "--vary", vary,
                        "--out", str(Path(tmp) / "out")], check=True, capture_output=True)
        wall = time.perf_counter() - start
        found = json.loads((Path(tmp) / "out" / "design.json").read_text())
        config = load_config(config_args[0]) if config_args else default_config()
    limit = found["constraints"][0]
    over = (limit["value"] - limit["bound"]) * (1 if limit["sense"] == "<=" else -1)
    print(f"design: {objective_text} = {found['objective']['value']:.6g} at "
          + ", ".join(f"{k} = {v:.6g}" for k, v in found["optimum"].items())
          + f"; limit {limit['value']:.9g} (bound {limit['bound']:g}, relative excess "
          f"{max(over, 0) / abs(limit['bound']):.1e}"
          f"); gradient check {found['gradient_check']['max_relative_error']:.1e}; "
          f"{found['evaluations']} evaluations, {wall:.1f} s wall through the CLI")
    keys = list(BOUNDS)
    objective, constraint = parse_result(objective_text, "-"), parse_limit(limit_text)
    start = time.perf_counter()
    best = (-np.inf, None, None)
    for length in np.linspace(*BOUNDS["robot.length"], lengths):
        for offset in np.linspace(*BOUNDS["robot.chambers.offset"], offsets):
            x = np.array([length, offset])
            side = evaluate(config, keys, x, constraint.result, gradient=False)
            held = side.value <= constraint.bound if constraint.sense == "<=" else (
                side.value >= constraint.bound)
            if not (side.stable and held):
                continue
            got = evaluate(config, keys, x, objective, gradient=False)
            if got.stable and got.value > best[0]:
                best = (got.value, x, side.value)
    print(f"grid {lengths} x {offsets}: best feasible {objective_text} = {best[0]:.6g} at "
          f"length {best[1][0]:.6g} m, offset {best[1][1]:.6g} m (limit {best[2]:.6g}), "
          f"{time.perf_counter() - start:.1f} s")
    print(f"design / grid: {found['objective']['value'] / best[0]:.5f}")


if __name__ == "__main__":
    main()
