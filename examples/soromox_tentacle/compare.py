"""The tentacle example: calibrate the rod on the authors' first 8 holds, predict the other
14, and print the per-marker errors beside the ones SoRoMoX publishes.

    python examples/soromox_tentacle/compare.py [OUT]

The published errors (``paper_results/secVa_system_identification/data``, commit 4f03054) are
means over holds of each marker's 3D error norm (m): ``errnorm_before_id`` over the 8
identification holds at their start parameters, ``errnorm_zero`` over all 22 at their
identified ones, ``errnorm_pred`` over all 22 with their learned (neural-network) residual
force added, trained on those same 22 holds: an in-sample figure, not a prediction. The same
statistic of ours is printed for the same holds, and the RMS the calibration reports for the
14 held-out ones, with the affine data map's.
"""

from __future__ import annotations

import csv
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from pipelines.cli import main as softreach

HERE = Path(__file__).resolve().parent
LENGTH = 0.36  # m
#: SoRoMoX's published errors, m (errnorm_before_id.npy, errnorm_zero.npy, errnorm_pred.npy).
PUBLISHED_BEFORE = (0.01047611, 0.01109959, 0.02530917, 0.10044542)
PUBLISHED_AFTER = (0.01190574, 0.01075257, 0.01199649, 0.02839124)
PUBLISHED_RESIDUAL = (0.0081014, 0.00653084, 0.00493057, 0.00606216)
MARKERS = ("m1", "m2", "m3", "m4")


def mean_norms(table: list[dict[str, str]], holds: range) -> np.ndarray:
    """Per marker, the mean over ``holds`` of the 3D distance predicted-measured, m."""
    return np.array([np.mean([np.linalg.norm([float(table[h][f"{m}_{a}"])
                                              - float(table[h][f"{m}_{a}_measured"])
                                              for a in "xyz"]) for h in holds])
                     for m in MARKERS])


def predictions(config: Path, out: Path) -> list[dict[str, str]]:
    softreach(["predict", str(config), str(HERE / "holds.csv"), "--out", str(out)])
    with (out / "predictions.csv").open() as handle:
        return list(csv.DictReader(handle))


def run(out: Path) -> dict[str, np.ndarray]:
    """Calibrate, predict; the error table (m) by column."""
    softreach(["calibrate", str(HERE / "holds.csv"), str(HERE / "tentacle.toml"), "--params",
               "stiffness,density", "--holdout", "hold=8:21", "--out", str(out / "cal")])
    report = json.loads((out / "cal" / "calibration.json").read_text())
    start = predictions(HERE / "tentacle.toml", out / "start")
    calibrated = predictions(out / "cal" / "calibrated.toml", out / "calibrated")
    held = report["holdout"]
    return {
        "start, 8 holds (mean norm)": mean_norms(start, range(8)),
        "SoRoMoX start, 8 holds": np.array(PUBLISHED_BEFORE),
        "calibrated, 22 holds (mean norm)": mean_norms(calibrated, range(22)),
        "SoRoMoX identified, 22 holds": np.array(PUBLISHED_AFTER),
        "SoRoMoX + learned residual, 22 (in sample)": np.array(PUBLISHED_RESIDUAL),
        "calibrated, 14 held out (mean norm)": mean_norms(calibrated, range(8, 22)),
        "calibrated, 14 held out (RMS)": np.array([held["calibrated"][m]["rms"]
                                                   for m in MARKERS]),
        "affine data map, 14 held out (RMS)": np.array([held["linear_map"][m]["rms"]
                                                        for m in MARKERS]),
    }


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp())
    table = run(out)
    print(f"{'mm (% of L)':<44}" + "".join(f"{m:>16}" for m in MARKERS))
    for label, errors in table.items():
        print(f"{label:<44}" + "".join(f"{e * 1e3:9.2f} ({e / LENGTH * 100:4.1f})"
                                       for e in errors))


if __name__ == "__main__":
    main()
