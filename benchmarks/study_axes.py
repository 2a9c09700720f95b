"""Speed of studies over more axes: the three-chamber grid and a length study, warm, one core.

Goals (issue 10): a 21 x 21 x 21 chamber grid (9,261 cases, ``actuation = "moment+axial"``,
Fe = 0) <= 1 s warm on one core; a 10-length x 273-case study <= 1 s warm. Both run the whole
sweep stage in memory (``pipelines.sweep.run_sweep``: pressurising along the snake path,
stability of every state, the load paths, the Dataset), inline on one process. Printed beside
them: the same work without the stability test, and the study's own 273-case grid, so that the
ratios can be read on this shared, noisy machine.

Run: ``.venv/bin/python benchmarks/study_axes.py``
"""

from __future__ import annotations

import time

from pipelines.config import parse_config
from pipelines.sweep.solve import run_sweep

AXIS = {"start": 0.0, "stop": 10.0, "step": 0.5}
LENGTHS = [0.05 + 0.15 * k / 9 for k in range(10)]


def best(config, repeats: int = 3) -> tuple[float, int]:
    run_sweep(config, show_progress=False)  # compile, warm caches
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        ds = run_sweep(config, show_progress=False)
        times.append(time.perf_counter() - start)
    return min(times), int(ds["stable"].sum())


def main() -> None:
    one = {"execution": {"workers": 1}}
    studies = {
        "study grid 13 x 21 (273)": parse_config(one),
        "chambers 21 x 21 x 21 (9,261)": parse_config(
            {**one, "robot": {"actuation": "moment+axial"},
             "sweep": {"Fe": {"values": [0.0]}, "Fc1": AXIS, "Fc2": AXIS, "Fc3": AXIS}}
        ),
        "10 lengths x 273 (2,730)": parse_config(
            {**one, "sweep": {"robot.length": {"values": LENGTHS}}}
        ),
    }
    print(f"{'study':34s} {'cases':>6s} {'stable':>6s} {'wall s':>8s} {'us/case':>8s} "
          f"{'goal s':>6s}")
    goals = {"chambers 21 x 21 x 21 (9,261)": 1.0, "10 lengths x 273 (2,730)": 1.0}
    for name, config in studies.items():
        seconds, stable = best(config)
        cases = config.sweep.cases()
        print(f"{name:34s} {cases:6d} {stable:6d} {seconds:8.3f} {seconds / cases * 1e6:8.1f} "
              f"{goals.get(name, float('nan')):6.1f}")


if __name__ == "__main__":
    main()
