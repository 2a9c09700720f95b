"""Speed of the static rod solver: the study's grid, scaling in elements and cases, the CLI.

Timings are best-of-N wall times on this (shared, noisy) machine; the ratios printed side by
side are what to compare. Goals: the 273-case default grid <= 50 ms warm on one core
(<= 0.2 ms a case); cost linear in elements and in cases; `softreach sweep` <= 3 s warm; and
>= 1e4 x faster than PyElastica per case (measured here, in the same run, when the ``bench``
extra is installed).

Run: ``.venv/bin/python benchmarks/speed.py``
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pipelines.config import default_config
from pipelines.model import build_rod
from rodsim import LoadFamily, Loads, Module, Rod, snake_order, solve_path

#: The default robot's section, from the embedded default config (the one place it is set).
SECTION = build_rod(default_config()).modules[0].section
UNITS = [Loads(tip_force=np.array([0.0, 0.0, -1.0])), Loads(chamber_forces=(np.array([1.0]),))]


def grid_cases(fe_step: float, fc_step: float) -> np.ndarray:
    fe = np.arange(0.0, 6.0 + 1e-9, fe_step)
    fc = np.arange(0.0, 10.0 + 1e-9, fc_step)
    cases = np.array(np.meshgrid(fe, fc, indexing="ij")).reshape(2, -1).T
    return cases[snake_order((len(fe), len(fc)))]


def best_time(elements: int, cases: np.ndarray, repeats: int = 5) -> tuple[float, bool]:
    rod = Rod((Module(0.108, elements, SECTION),))
    solve_path(rod, LoadFamily(UNITS), cases[:3])  # compile / warm up
    best, ok = np.inf, True
    for _ in range(repeats):
        start = time.perf_counter()
        result = solve_path(rod, LoadFamily(UNITS), cases)
        best = min(best, time.perf_counter() - start)
        ok &= bool(result.converged.all())
    return best, ok


def slope(x: list[float], y: list[float]) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def main() -> None:
    study = grid_cases(0.5, 0.5)
    grid_time, ok = best_time(50, study, repeats=10)
    print(
        f"default grid: {len(study)} cases, 50 elements: {grid_time * 1e3:.1f} ms "
        f"({grid_time / len(study) * 1e3:.3f} ms a case), all converged: {ok}"
    )

    sizes = [25, 50, 100, 200, 400]
    times = [best_time(n, study, repeats=3)[0] for n in sizes]
    print(
        "elements: "
        + ", ".join(f"{n}: {t * 1e3:.1f} ms" for n, t in zip(sizes, times, strict=True))
    )
    print(f"  log-log slope in elements: {slope(sizes, times):.2f} (1 = linear)")

    steps = [(0.5, 0.5), (0.25, 0.25), (0.1, 0.1), (0.05, 0.05)]
    grids = [grid_cases(*s) for s in steps]
    times = [best_time(50, g, repeats=2)[0] for g in grids]
    counts = [len(g) for g in grids]
    print(
        "cases: " + ", ".join(f"{c}: {t * 1e3:.0f} ms" for c, t in zip(counts, times, strict=True))
    )
    print(f"  log-log slope in cases: {slope(counts, times):.2f} (1 = linear)")

    with tempfile.TemporaryDirectory() as tmp:
        command = [str(Path(sys.executable).with_name("softreach")), "sweep", "--out", tmp]
        subprocess.run(command, check=True, capture_output=True)  # warm the numba cache
        cli = []
        for _ in range(3):
            start = time.perf_counter()
            subprocess.run(command, check=True, capture_output=True)
            cli.append(time.perf_counter() - start)
    print(f"`softreach sweep` end to end, warm: {min(cli):.2f} s (goal <= 3 s)")

    try:
        import elastica  # noqa: F401
    except ImportError:
        print("PyElastica not installed (pip install -e '.[bench]'): no ratio measured")
        return
    sys.path.insert(0, str(Path(__file__).parent))
    from pyelastica_compare import pyelastica_tip

    pyelastica_tip(0.0, 10.0, SECTION)  # compile PyElastica's kernels outside the timing
    walls = [pyelastica_tip(fe, fc, SECTION)[2] for fe, fc in [(0.0, 10.0), (3.0, 5.0), (6.0, 0.0)]]
    per_case = grid_time / len(study)
    print(
        f"PyElastica, critically damped, per case: {np.median(walls):.2f} s "
        f"(whole grid ~{np.median(walls) * len(study) / 60:.1f} min); softreach per case in the "
        f"grid: {per_case * 1e3:.3f} ms; ratio {np.median(walls) / per_case:.0f}"
    )


if __name__ == "__main__":
    main()
