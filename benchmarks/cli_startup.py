"""How fast the ``softreach`` command starts and finishes a small job, and where the time goes.

Usage::

    python benchmarks/cli_startup.py [--repeat N] [--baseline REV_OR_DIR] [--tree DIR]

Measures, each in fresh processes, the wall time of

- ``softreach --version`` (parsing only: what every command pays before its work),
- ``softreach sweep --out TMP`` on the default grid (273 rod cases), warm: once to fill the
  numba cache and the OS file cache, then ``--repeat`` times, each into a fresh run folder; the
  goal is 1 s,
- ``import M`` alone for the libraries and softreach modules a sweep loads, so that the
  import share of the sweep is visible (imports overlap, so they do not add up),
- the phases of one warm sweep in one process (imports, numba's loading of the compiled
  solver, the solve, the file), from :func:`phases`.

With ``--baseline``, the same is measured for another source tree (a folder, or a git revision
checked out in a temporary worktree under /tmp and removed afterwards), the runs of the two trees
interleaved so that the machine's load falls on both alike; the columns stand side by side with
their ratio. The machine is shared, so compare ratios in one run rather than numbers across runs.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

GOAL_SWEEP = 1.0
"""Seconds allowed for a warm ``softreach sweep`` on the default grid."""

REPO = Path(__file__).resolve().parents[1]

SWEEP = "softreach sweep (default, warm)"
"""Label of the measurement the goal is about."""

MODULES = (
    "pydantic",
    "numpy",
    "scipy.linalg",
    "numba",
    "netCDF4",
    "pandas",
    "xarray",
    "dask",
    "distributed",
    "rodsim",
    "pipelines.config",
    "pipelines.sweep.solve",
    "pipelines.stages",
)
"""Imports timed one by one (each in its own interpreter)."""

#: The ``softreach`` console script, run from a source tree (its folder first on sys.path).
SOFTREACH = "import sys; from pipelines.cli import main; sys.exit(main())"

#: One warm sweep in one process, its phases timed: run by :func:`phases` in a source tree.
PHASES = r"""
import json, sys, tempfile, time
t0 = time.perf_counter()
from numba.core import base
refresh = [0.0]
_refresh = base.BaseContext.refresh
def timed(self):
    t = time.perf_counter(); _refresh(self); refresh[0] += time.perf_counter() - t
base.BaseContext.refresh = timed
t_numba = time.perf_counter()
import pipelines.cli, pipelines.config, pipelines.stages, pipelines.sweep.solve, rodsim
t_imports = time.perf_counter()
from pipelines import stages, sweep
from pipelines.config import default_config
config = default_config()
first = time.perf_counter()
sweep.sweep_contents(config, show_progress=False) if hasattr(sweep, "sweep_contents") else \
    sweep.run_sweep(config, show_progress=False)
t_first = time.perf_counter()
out = sweep.sweep_contents(config, show_progress=False) if hasattr(sweep, "sweep_contents") \
    else sweep.run_sweep(config, show_progress=False)
t_second = time.perf_counter()
with tempfile.TemporaryDirectory() as folder:
    stages.write_dataset(out, __import__("pathlib").Path(folder) / "workspace.nc")
t_write = time.perf_counter()
print(json.dumps({
    "phase: import numba": t_numba - t0,
    "phase: import softreach (config, stages, sweep, rodsim)": t_imports - t_numba,
    "phase: default config": first - t_imports,
    "phase: first sweep (numba loads the solver)": t_first - first,
    "phase:   of which numba registries (refresh)": refresh[0],
    "phase: second sweep (solve + assemble)": t_second - t_first,
    "phase: write workspace.nc": t_write - t_second,
}))
"""


def _children_cpu() -> float:
    """CPU time [s] (user + system) of the finished child processes so far."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _wall(cmd: list[str], cwd: Path) -> tuple[float, float]:
    """Wall and CPU time [s] of one run of ``cmd`` in ``cwd``; a failing run stops the
    benchmark. On a loaded machine the CPU time is the closer estimate of the wall time the
    command takes on an idle one (it runs on one core)."""
    cpu = _children_cpu()
    start = time.perf_counter()
    done = subprocess.run(cmd, capture_output=True, text=True, check=False, cwd=cwd)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed in {cwd}: {done.stderr[-1000:]}")
    return seconds, _children_cpu() - cpu


def _softreach(tree: Path, *args: str) -> list[str]:
    return [sys.executable, "-c", SOFTREACH, *args]


def sweep_time(tree: Path) -> tuple[float, float]:
    """Wall and CPU time [s] of ``softreach sweep`` on the default grid into a fresh run
    folder."""
    out = Path(tempfile.mkdtemp(prefix="cli-startup-"))
    try:
        return _wall(_softreach(tree, "sweep", "--out", str(out / "run")), tree)
    finally:
        shutil.rmtree(out, ignore_errors=True)


def import_time(module: str, tree: Path) -> float:
    """Wall time [s] of ``import module`` in a fresh interpreter in ``tree`` (start-up excluded).

    Parameters
    ----------
    module : str
        Dotted module name.
    tree : Path
        Source tree whose folder comes first on ``sys.path``.

    Returns
    -------
    float
    """
    code = f"import time; t = time.perf_counter(); import {module}; "
    code += "print(time.perf_counter() - t)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=tree
    )
    return float(out.stdout.strip())


def phases(tree: Path) -> dict[str, float]:
    """Seconds per phase of one warm sweep in one process (see :data:`PHASES`)."""
    out = subprocess.run(
        [sys.executable, "-c", PHASES], capture_output=True, text=True, check=True, cwd=tree
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


@contextlib.contextmanager
def source_tree(spec: str) -> Iterator[Path]:
    """A folder as it is, or a git revision checked out in a temporary worktree (removed
    afterwards)."""
    if Path(spec).is_dir():
        yield Path(spec).resolve()
        return
    folder = Path(tempfile.mkdtemp(prefix="cli-startup-tree-")) / "tree"
    subprocess.run(
        ["git", "-C", str(REPO), "worktree", "add", "--detach", str(folder), spec],
        check=True, capture_output=True,
    )
    try:
        yield folder
    finally:
        subprocess.run(
            ["git", "-C", str(REPO), "worktree", "remove", "--force", str(folder)],
            check=False, capture_output=True,
        )
        shutil.rmtree(folder.parent, ignore_errors=True)


def _median(values: list[float]) -> float:
    return statistics.median(values)


def measure(trees: dict[str, Path], repeat: int) -> dict[str, dict[str, list[float]]]:
    """Every measurement for every tree, the trees' runs interleaved."""
    for tree in trees.values():
        sweep_time(tree)  # warm numba's cache (compiles in a new tree) and the file cache
    times: dict[str, dict[str, list[float]]] = {name: {} for name in trees}
    for _ in range(repeat):
        for name, tree in trees.items():
            got = times[name]
            for label, (wall, cpu) in (
                ("softreach --version", _wall(_softreach(tree, "--version"), tree)),
                (SWEEP, sweep_time(tree)),
            ):
                got.setdefault(label, []).append(wall)
                got.setdefault(f"{label}: CPU time", []).append(cpu)
    for _ in range(max(1, repeat // 2)):
        for module in MODULES:
            for name, tree in trees.items():
                times[name].setdefault(f"import {module}", []).append(import_time(module, tree))
        for name, tree in trees.items():
            for phase, seconds in phases(tree).items():
                times[name].setdefault(phase, []).append(seconds)
    return times


def main(argv: list[str] | None = None) -> int:
    """Run the measurements and print them; exit 0 when the warm sweep meets the goal."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="runs per measurement")
    parser.add_argument(
        "--baseline", help="a source folder or git revision to measure side by side"
    )
    parser.add_argument(
        "--tree", default=str(REPO), help="the source folder measured (default: this one)"
    )
    args = parser.parse_args(argv)
    with contextlib.ExitStack() as stack:
        trees = {"this tree": Path(args.tree).resolve()}
        if args.baseline:
            trees = {"baseline": stack.enter_context(source_tree(args.baseline)), **trees}
        times = measure(trees, args.repeat)
    names = list(trees)
    header = f"{'median of runs [s]':<50}" + "".join(f"{n:>12}" for n in names)
    header += f"{'ratio':>8}" if len(names) == 2 else ""
    print(header)
    for key in times[names[-1]]:
        row = [_median(times[n].get(key, [float("nan")])) for n in names]
        line = f"{key:<50}" + "".join(f"{v:>12.3f}" for v in row)
        if len(names) == 2 and row[0] > 0:
            line += f"{row[1] / row[0]:>8.2f}"
        print(line)
    sweep = _median(times["this tree"][SWEEP])
    cpu = _median(times["this tree"][f"{SWEEP}: CPU time"])
    met = sweep <= GOAL_SWEEP
    print(f"\nwarm sweep of this tree: median {sweep:.3f} s wall ({cpu:.3f} s CPU); "
          f"{'meets' if met else 'MISSES'} the {GOAL_SWEEP:g} s goal")
    return 0 if met else 1


if __name__ == "__main__":
    sys.exit(main())
