"""The model-form discrepancy process on the FEM: its coverage, and the adaptive choice.

1. A stride map of the default study (``[fem] points = { stride = [4, 5] }``: Fe 0, 2, 4, 6 N
   x Fc 0, 2.5, ..., 10 N, 20 points) on the 8 mm mesh: the discrepancy process's
   leave-one-out 95 % band holds what share of the 40 values (ux, uz at 20 points)?
2. The adaptive choice (``{ adaptive = 20, tolerance = 0.01 }``) on the same mesh: how many
   FEM points until the band's half width is within 1 % of L everywhere on the grid?

Each is a ``softreach validate`` of its own run folder (the sweep first). Minutes each.

Run: ``.venv/bin/python benchmarks/discrepancy_fem.py [--mesh 0.008] [--skip-map]``
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import xarray as xr

CLI = [sys.executable, "-m", "pipelines.cli"]


def validate(points: str, mesh: float, folder: Path) -> tuple[dict, dict | None, float]:
    folder.mkdir(parents=True)
    config = folder.parent / f"{folder.name}.toml"
    config.write_text(f"[fem]\nmesh_size = {mesh}\npoints = {points}\n[execution]\nworkers = 2\n")
    subprocess.run([*CLI, "sweep", str(config), "--out", str(folder)], check=True,
                   capture_output=True)
    started = time.perf_counter()
    subprocess.run([*CLI, "validate", str(config), "--out", str(folder)], check=True)
    wall = time.perf_counter() - started
    with xr.open_dataset(folder / "validation.nc") as ds:
        adaptive = json.loads(ds.attrs["adaptive"]) if "adaptive" in ds.attrs else None
        return json.loads(ds.attrs["discrepancy"]), adaptive, wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh", type=float, default=0.008)
    parser.add_argument("--skip-map", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        if not args.skip_map:
            summary, _, wall = validate("{ stride = [4, 5], chains = 2 }", args.mesh,
                                        Path(tmp) / "map")
            loo = summary["loo"]
            print(f"stride map: {loo['points']} points, leave-one-out 95 % band holds "
                  f"{100 * loo['coverage']:.1f} % of {loo['values']} values; widest band half "
                  f"width on the grid {1e3 * summary['band_half_width_max']:.3f} mm; "
                  f"validate {wall:.0f} s", flush=True)
        summary, adaptive, wall = validate("{ adaptive = 20, tolerance = 0.01 }", args.mesh,
                                           Path(tmp) / "adaptive")
        print(f"adaptive: {adaptive['solved']} points ({adaptive['stopped']}); widest half "
              f"width after each fit, % of L: "
              + ", ".join(f"{h:.2f}" for h in adaptive["widest_half_width_percent_length"])
              + f"; leave-one-out coverage {100 * summary['loo']['coverage']:.1f} %; validate "
              f"{wall:.0f} s; points {adaptive['order']}")


if __name__ == "__main__":
    main()
