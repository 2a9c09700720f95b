"""``softreach calibrate``: its time on the study's grid, and synthetic recovery over seeds.

1. Time (warm, after one untimed run that compiles): the study's Tables 1-2 on their grid
   (273 cases, 546 tip values) calibrated for the paper preset's parameters (bending, axial,
   actuation_gain) with each law, and for the default parameters (with shear) with the linear
   law. Goal: <= 10 s for one law. The sweep itself is timed alongside (the unit of work).
2. Recovery: tips of the default grid from the rod with known parameters (bending x 1.2,
   axial x 0.7, shear x SHEAR, moment arm x 0.9 of the default robot; ``softreach sweep``'s
   own solver), plus independent Gaussian noise of 0.1 mm on ux and uz, seeds 0..N-1,
   calibrated from the default robot. Counts how often each true parameter lies in its 95 %
   interval (expected 95 %: binomial, 20 seeds give 19 on average, >= 18 with probability
   0.92), and how often all four do at once (lower: the four intervals are not a joint
   region); prints the noise estimate against 0.1 mm, and the same counts for the Wald
   intervals. ``--shear 1.5`` is a robot whose shear the data bound loosely from above.
3. ``--jacobians``: the same three calibrations (and the synthetic seed 0) with the exact
   Jacobian (the tips' sensitivities, what calibrate uses) and with central differences of
   whole sweeps (what it used before), side by side: the fitted values' largest relative
   difference and each one's time, warm.

Run: ``.venv/bin/python benchmarks/calibrate_speed.py [--seeds 20] [--shear 0.6] [--skip-time]
[--jacobians]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pipelines.calibrate.data import TipData, read_tip_data
from pipelines.calibrate.fit import calibrate
from pipelines.calibrate.model import TipModel
from pipelines.calibrate.parameters import start_values
from pipelines.calibrate.result import rms
from pipelines.config import parse_config
from pipelines.sweep.solve import run_sweep

NOISE = 1e-4  # m
PAPER = ("bending", "axial", "actuation_gain")
DEFAULT = ("bending", "axial", "shear", "actuation_gain")


def timing() -> None:
    for law, names in (
        (("pyelastica", "moment"), PAPER),
        (("linear", "moment"), PAPER),
        (("linear", "moment"), DEFAULT),
    ):
        config = parse_config({"robot": {"constitutive": law[0], "actuation": law[1]}})
        data = read_tip_data("study", config)
        calibrate(data, config, names)  # compile, warm the caches
        start = time.perf_counter()
        result = calibrate(data, config, names)
        elapsed = time.perf_counter() - start
        sweep_start = time.perf_counter()
        run_sweep(config, show_progress=False)
        sweep_time = time.perf_counter() - sweep_start
        distance = rms(result.tip_distance()) * 1e3
        print(
            f"study grid, {law[0]}/{law[1]}, {','.join(names)}: {elapsed:.2f} s warm "
            f"({result.evaluations} sweeps, {result.iterations} iterations; one run_sweep "
            f"{sweep_time:.3f} s); tip distance rms {distance:.4f} mm"
        )


def _timed_fit(data: TipData, config, names) -> tuple[dict[str, float], float, int]:
    calibrate(data, config, names)  # compile, warm the caches
    start = time.perf_counter()
    result = calibrate(data, config, names)
    return result.values, time.perf_counter() - start, result.evaluations


def jacobians() -> None:
    exact_jacobian = TipModel.jacobian
    cases = [
        (law, names, "study", None)
        for law, names in (
            (("pyelastica", "moment"), PAPER),
            (("linear", "moment"), PAPER),
            (("linear", "moment"), DEFAULT),
        )
    ] + [(("linear", "moment"), DEFAULT, "synthetic seed 0", 0)]
    for law, names, label, seed in cases:
        config = parse_config({"robot": {"constitutive": law[0], "actuation": law[1]}})
        data = read_tip_data("study", config) if seed is None else synthetic(seed, 0.6)
        runs = {}
        for kind in ("exact", "differences"):
            TipModel.jacobian = exact_jacobian if kind == "exact" else (
                lambda self, theta, law, *, clean: self.difference_jacobian(theta, law,
                                                                            clean=clean))
            runs[kind] = _timed_fit(data, config, names)
        TipModel.jacobian = exact_jacobian
        difference = max(abs(runs["exact"][0][n] / runs["differences"][0][n] - 1) for n in names)
        print(
            f"{label}, {law[0]}/{law[1]}, {','.join(names)}: values agree to {difference:.1e} "
            f"relative; exact Jacobian {runs['exact'][1]:.2f} s ({runs['exact'][2]} sweeps), "
            f"differences {runs['differences'][1]:.2f} s ({runs['differences'][2]} sweeps)"
        )


def synthetic(seed: int, shear: float) -> TipData:
    """The recovery's data of ``seed``: the default grid's tips of the true robot plus noise."""
    tips, _ = _truth_tips(shear)
    rng = np.random.default_rng(seed)
    observed = {q: tips[q].values + NOISE * rng.standard_normal(tips[q].size) for q in ("ux", "uz")}
    return TipData(tips.Fe.values, tips.Fc.values, observed, f"seed {seed}", "synthetic")


def _truth_tips(shear: float):
    """The true robot's tips on the default grid (stacked over cases) and its parameters."""
    config = parse_config({})
    start = start_values(config)
    truth = {
        "bending": 1.2 * start["bending"],
        "axial": 0.7 * start["axial"],
        "shear": shear * start["shear"],
        "actuation_gain": 0.9,
    }
    stiffness = {k: truth[k] for k in ("bending", "axial", "shear")} | {
        "torsion": start["torsion"]
    }
    offset = truth["actuation_gain"] * config.robot.chambers.offset
    robot = parse_config({"robot": {"stiffness": stiffness, "chambers": {"offset": offset}}})
    return run_sweep(robot, show_progress=False).stack(case=("Fe", "Fc")), truth


def recovery(seeds: int, shear: float) -> None:
    config = parse_config({})
    tips, truth = _truth_tips(shear)
    inside = {name: 0 for name in DEFAULT}
    wald = {name: 0 for name in DEFAULT}
    joint = 0
    sigmas, times = [], []
    for seed in range(seeds):
        data = synthetic(seed, shear)
        t0 = time.perf_counter()
        result = calibrate(data, config, DEFAULT)
        times.append(time.perf_counter() - t0)
        hits = {}
        for name in DEFAULT:
            interval = result.interval(name)
            hits[name] = interval is not None and interval[0] <= truth[name] <= interval[1]
            inside[name] += hits[name]
            approximate = result.wald_interval(name)
            wald[name] += approximate is not None and (
                approximate[0] <= truth[name] <= approximate[1]
            )
        joint += all(hits.values())
        sigmas.append(result.sigma)
        print(
            f"seed {seed:2d}: " + " ".join(f"{n}={'in ' if h else 'OUT'}" for n, h in hits.items())
            + f"  sigma {result.sigma * 1e3:.4f} mm, {times[-1]:.1f} s"
            + (f"  ran off: {','.join(result.ran_off)}" if result.ran_off else "")
        )
    print(
        f"recovery, {seeds} seeds, noise {NOISE * 1e3:g} mm, shear x {shear:g}: "
        + ", ".join(f"{n} {inside[n]}/{seeds}" for n in DEFAULT)
        + f"; all four at once {joint}/{seeds}; sigma mean {np.mean(sigmas) * 1e3:.4f} mm; "
        f"median {np.median(times):.1f} s per calibration"
    )
    print("  Wald intervals instead: " + ", ".join(f"{n} {wald[n]}/{seeds}" for n in DEFAULT))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--shear", type=float, default=0.6, help="true shear / default shear")
    parser.add_argument("--skip-time", action="store_true")
    parser.add_argument("--jacobians", action="store_true", help="exact against differences")
    args = parser.parse_args()
    if args.jacobians:
        jacobians()
        return
    if not args.skip_time:
        timing()
    recovery(args.seeds, args.shear)


if __name__ == "__main__":
    main()
