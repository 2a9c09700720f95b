"""Coverage of the workspace's parameter bands against a known truth, through the CLI.

The truth: the default robot with bending x 1.1 and axial x 0.9 (its other stiffnesses the
default's). Its grid tips (``softreach sweep``'s solver, 273 cases) plus Gaussian noise of
0.2 mm on ux and uz, seeds 0..N-1, written as a CSV; ``softreach calibrate`` fits bending and
axial from the default robot; then ``softreach sweep`` of the calibrated.toml with
``[uncertainty] from`` that calibration (256 Sobol samples) gives each case's 95 % band of
ux and uz. Counts how often the noise-free true tips lie inside (expected 95 %: the bands are
pointwise; within one seed the cases share the parameters' error, so the seeds scatter far
more than cases would), with the spread over seeds and the sweep's wall time.

Run: ``.venv/bin/python benchmarks/uncertainty_coverage.py [--seeds 20] [--first 0]``
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr

from pipelines.calibrate.parameters import start_values
from pipelines.config import parse_config
from pipelines.sweep.solve import run_sweep

NOISE = 2e-4  # m
CLI = [sys.executable, "-m", "pipelines.cli"]


def truth() -> xr.Dataset:
    start = start_values(parse_config({}))
    stiffness = {"bending": 1.1 * start["bending"], "axial": 0.9 * start["axial"],
                 "shear": start["shear"], "torsion": start["torsion"],
                 "linear_density": 0.0}
    return run_sweep(parse_config({"robot": {"stiffness": stiffness}}), show_progress=False)


def one_seed(tips: xr.Dataset, seed: int, folder: Path) -> tuple[float, float]:
    """The share of the true ux, uz inside the bands, and the band sweep's wall time."""
    rng = np.random.default_rng(seed)
    data = folder / f"tips{seed}.csv"
    with data.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["Fe", "Fc", "ux", "uz"])
        for fe in tips.Fe.values:
            for fc in tips.Fc.values:
                case = tips.sel(Fe=fe, Fc=fc)
                writer.writerow([repr(float(fe)), repr(float(fc)),
                                 repr(float(case.ux) + NOISE * rng.standard_normal()),
                                 repr(float(case.uz) + NOISE * rng.standard_normal())])
    cal = folder / f"cal{seed}"
    subprocess.run([*CLI, "calibrate", str(data), "--params", "bending,axial", "--out",
                    str(cal)], check=True, capture_output=True)
    config = folder / f"bands{seed}.toml"
    config.write_text((cal / "calibrated.toml").read_text()
                      + f'\n[uncertainty]\nfrom = "{cal / "calibration.json"}"\nsamples = 256\n'
                      f"seed = {seed}\n")
    started = time.perf_counter()
    subprocess.run([*CLI, "sweep", str(config), "--out", str(folder / f"run{seed}")],
                   check=True, capture_output=True)
    wall = time.perf_counter() - started
    with xr.open_dataset(folder / f"run{seed}" / "workspace.nc") as ws:
        inside = [(ws[f"{q}_low"] <= tips[q]) & (tips[q] <= ws[f"{q}_high"]) for q in ("ux", "uz")]
        return float(np.mean([i.values.mean() for i in inside])), wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first", type=int, default=0, help="the first seed")
    args = parser.parse_args()
    tips = truth()
    shares, walls = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.first, args.first + args.seeds):
            share, wall = one_seed(tips, seed, Path(tmp))
            shares.append(share)
            walls.append(wall)
            print(f"seed {seed:2d}: {100 * share:5.1f} % of the 546 true tip values inside the "
                  f"95 % bands; band sweep {wall:.1f} s wall", flush=True)
    shares = np.array(shares)
    print(f"coverage over {args.seeds} seeds: {100 * shares.mean():.1f} % (per seed: median "
          f"{100 * np.median(shares):.1f} %, min {100 * shares.min():.1f} %, max "
          f"{100 * shares.max():.1f} %, sd {100 * shares.std(ddof=1):.1f} %); sweep with 256 "
          f"samples: median {np.median(walls):.1f} s wall")


if __name__ == "__main__":
    main()
