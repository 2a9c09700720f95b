"""How fast the ``softreach`` command starts and finishes a small job, and where the time goes.

Usage::

    python benchmarks/cli_startup.py [--repeat N]

Measures, each in fresh processes, the wall time of

- ``softreach --version`` (parsing only: what every command pays before its work),
- ``softreach sweep --out TMP`` on the default grid (273 rod cases), warm: once to fill the
  numba cache and the OS file cache, then ``--repeat`` times; the goal is 1 s,
- ``import M`` alone for the libraries and softreach modules a sweep loads, so that the
  import share of the sweep is visible (imports overlap, so they do not add up).

Medians are printed side by side with the goal; the machine is shared, so compare ratios in one
run rather than numbers across runs.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOAL_SWEEP = 1.0
"""Seconds allowed for a warm ``softreach sweep`` on the default grid."""

MODULES = (
    "pydantic",
    "numpy",
    "scipy.linalg",
    "numba",
    "pandas",
    "xarray",
    "dask",
    "distributed",
    "rodsim",
    "pipelines.config",
    "pipelines.sweep",
    "pipelines.stages",
)
"""Imports timed one by one (each in its own interpreter)."""


def _softreach() -> str:
    """The ``softreach`` script beside this interpreter."""
    script = Path(sys.executable).with_name("softreach")
    if not script.is_file():
        raise SystemExit(f"{script} not found: pip install -e . first")
    return str(script)


def _wall(cmd: list[str], repeat: int) -> list[float]:
    """Wall times [s] of ``repeat`` runs of ``cmd``; a failing run stops the benchmark."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        times.append(time.perf_counter() - start)
        if done.returncode != 0:
            raise SystemExit(f"{' '.join(cmd)} failed: {done.stderr[-1000:]}")
    return times


def import_time(module: str, repeat: int) -> float:
    """Median wall time [s] of ``import module`` in a fresh interpreter (start-up excluded).

    Parameters
    ----------
    module : str
        Dotted module name.
    repeat : int
        Fresh interpreters to time.

    Returns
    -------
    float
    """
    code = f"import time; t = time.perf_counter(); import {module}; "
    code += "print(time.perf_counter() - t)"
    times = []
    for _ in range(repeat):
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True
        )
        times.append(float(out.stdout.strip()))
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    """Run the measurements and print them; exit 0 when the warm sweep meets the goal."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per measurement")
    args = parser.parse_args(argv)
    softreach = _softreach()
    version = _wall([softreach, "--version"], args.repeat)
    out = Path(tempfile.mkdtemp(prefix="cli-startup-"))
    try:
        _wall([softreach, "sweep", "--out", str(out)], 1)  # warm the caches
        sweep = _wall([softreach, "sweep", "--out", str(out)], args.repeat)
    finally:
        shutil.rmtree(out, ignore_errors=True)
    imports = {m: import_time(m, max(1, args.repeat // 2)) for m in MODULES}
    print(f"{'command':<34}{'median [s]':>12}{'min [s]':>10}{'goal [s]':>10}")
    print(f"{'softreach --version':<34}{statistics.median(version):>12.3f}{min(version):>10.3f}")
    print(
        f"{'softreach sweep (default, warm)':<34}{statistics.median(sweep):>12.3f}"
        f"{min(sweep):>10.3f}{GOAL_SWEEP:>10.2f}"
    )
    print(f"\n{'import alone':<34}{'median [s]':>12}{'share of sweep':>16}")
    for module, seconds in imports.items():
        share = seconds / statistics.median(sweep)
        print(f"{module:<34}{seconds:>12.3f}{share:>15.0%}")
    met = statistics.median(sweep) <= GOAL_SWEEP
    print(f"\nwarm sweep {'meets' if met else 'MISSES'} the {GOAL_SWEEP:g} s goal")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
