"""Sweep throughput: the cost of a certified case through the CLI and in-process (issue 25).

Prints, in one run and side by side:

1. In-process, one load path of 1001 tip loads (Fe 0..6 N at Fc = 5 N) on the default robot,
   best of N: the walk's cost a case without a stability check, with the conjugate-point
   certificate, and with the discrete tangent's inertia for every state (the former
   certificate), with and without the shapes (``tip_only``), at the default 20 RK4 steps and at
   7 (the peer's step count: 6.3e-7 m on the study's grid against 7.5e-9 m at 20,
   ``benchmarks/shooting_vs_peer.py``).
2. Through the CLI, as a user runs a study: ``softreach sweep`` on the 13 x 21, 49 x 81,
   97 x 161 and 193 x 321 (Fe, Fc) grids of the study's box, warm (a first run fills numba's
   cache), best of N wall times; the marginal cost of a case is the slope of a least-squares
   line through the four (a process starts in about 1.5 s, so the two small grids alone leave
   the slope to the noise). Grids above 20000 cases run on two local processes unless
   ``workers`` is set: here ``workers = 1`` throughout, so the slope is one core's. Variants:
   the certificate, the tangent, ``[sweep] centerline = false``, and 7 RK4 steps.
3. The peer's figure (a C++ RK4 shooting solver without a stability check): measured outside
   this project and given with ``--peer LABEL=US`` (default: the issue's figure, 7.3 us a case
   for ContinuumRobotExamples ``Cpp_5`` at 7 steps, measured in the same run as 62 us for the
   CLI then). The peer is not built here: it needs Eigen and Qt's qmake (this machine has
   neither). Recipe: ``git clone https://github.com/JohnDTill/ContinuumRobotExamples``, install
   Eigen 3 and Qt 5, ``cd 01_Statics/03_CSG_IK_Speedup/Cpp_5 && qmake && make``, then time its
   rod integration per case at 7 steps on the same machine as this script.
4. With ``--million``: the 1001 x 1001 study with ``centerline = false`` on two workers, its
   wall time (goal: 30 s), whether every case converged and was certified, the largest
   resident memory; with ``--check-cuts`` the same study inline and with ``chunk_paths`` 1 and
   100, compared with it variable by variable, bit for bit.

Timings are wall times on a shared machine: compare the ratios printed side by side.

    .venv/bin/python benchmarks/sweep_throughput.py [--repeat 3] [--million [--check-cuts]]
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pipelines.config import default_config
from pipelines.model import build_rod
from rodsim import LoadFamily, Loads, SolverSettings
from rodsim.shooting import ShootingSolver

#: The issue's peer figure: ContinuumRobotExamples Cpp_5 (7 RK4 steps, 6.3e-7 m), us a case.
PEER_ISSUE = ("Cpp_5, 7 steps (as measured in the issue)", 7.3)
#: The CLI grids (Fe step, Fc step) over the study's box Fe 0..6 N, Fc 0..10 N.
GRIDS = ((0.5, 0.5), (0.125, 0.125), (0.0625, 0.0625), (0.03125, 0.03125))
#: CLI variants: label -> extra config lines.
VARIANTS = {
    "conjugate certificate": "",
    "conjugate, centerline = false": "[sweep]\ncenterline = false",
    "conjugate, no centreline, 7 steps": (
        "[sweep]\ncenterline = false\n[solver]\nshooting_steps = 7"
    ),
    "tangent (former certificate)": '[solver]\ncertificate = "tangent"',
}
UNITS = (Loads(tip_force=np.array([0.0, 0.0, -1.0])), Loads(chamber_forces=(np.array([1.0]),)))


def in_process(repeat: int) -> list[tuple[str, float]]:
    """Per-case cost [s] of the compiled walk along one path of 1001 tip loads."""
    rod = build_rod(default_config())
    family = LoadFamily(UNITS)
    params = np.column_stack([np.ones(1001), np.linspace(0.0, 6.0, 1001), np.full(1001, 5.0)])
    rows = []
    for steps in (20, 7):
        for label, check, certificate, shapes in (
            ("no stability check, tips", False, "conjugate", False),
            ("conjugate certificate, tips", True, "conjugate", False),
            ("conjugate certificate, shapes", True, "conjugate", True),
            ("tangent, shapes", True, "tangent", True),
        ):
            settings = SolverSettings(
                check_stability=check, certificate=certificate, shooting_steps=steps
            )
            solver = ShootingSolver(rod, family, settings)
            controls = solver.controls(params)
            solver.walk(None, params[:3], controls, shapes=shapes)  # compile / load the cache
            best = np.inf
            for _ in range(repeat):
                start = time.perf_counter()
                out = solver.walk(None, params, controls, shapes=shapes)
                best = min(best, time.perf_counter() - start)
            assert int(out[-1]) == len(params), "the walk stopped"
            rows.append((f"{steps:2d} steps, {label}", best / len(params)))
    return rows


def _sweep_seconds(config: Path, out: Path, repeat: int) -> float:
    """Best wall time [s] of ``softreach sweep CONFIG --out OUT`` (a fresh folder each run)."""
    best = np.inf
    for k in range(repeat + 1):  # the first run fills numba's cache for this variant
        folder = out / f"run{k}"
        start = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "pipelines.cli", "sweep", str(config), "--out", str(folder)],
            check=True,
            capture_output=True,
        )
        if k:
            best = min(best, time.perf_counter() - start)
    return best


def cli(repeat: int, tmp: Path) -> list[tuple[str, float, list[float]]]:
    """Per variant: the marginal cost of a case [s] and the best wall times of the grids."""
    rows = []
    for v, (label, extra) in enumerate(VARIANTS.items()):
        counts, seconds = [], []
        for g, (fe_step, fc_step) in enumerate(GRIDS):
            text = (
                f"[sweep]\nFe = {{ start = 0.0, stop = 6.0, step = {fe_step} }}\n"
                f"Fc = {{ start = 0.0, stop = 10.0, step = {fc_step} }}\n"
                "[execution]\nworkers = 1\n"
            )
            config = tmp / f"v{v}g{g}.toml"
            config.write_text(_merge(text, extra))
            counts.append((round(6.0 / fe_step) + 1) * (round(10.0 / fc_step) + 1))
            seconds.append(_sweep_seconds(config, tmp / f"v{v}g{g}", repeat))
        slope = float(np.polyfit(counts, seconds, 1)[0])
        rows.append((label, slope, seconds))
    return rows


def _merge(base: str, extra: str) -> str:
    """``base`` TOML with the lines of ``extra`` added to its tables (both small and flat)."""
    tables: dict[str, list[str]] = {}
    current = ""
    for line in (base + "\n" + extra).splitlines():
        if line.startswith("["):
            current = line
            tables.setdefault(current, [])
        elif line.strip():
            tables.setdefault(current, []).append(line)
    return "\n".join(f"{name}\n" + "\n".join(lines) for name, lines in tables.items()) + "\n"


def million(tmp: Path, check_cuts: bool) -> None:
    """The 1001 x 1001 study without centrelines on two workers; optionally the cuts."""
    import xarray as xr

    def run(name: str, execution: str) -> tuple[float, Path]:
        config = tmp / f"{name}.toml"
        config.write_text(
            "[sweep]\nFe = { start = 0.0, stop = 6.0, step = 0.006 }\n"
            "Fc = { start = 0.0, stop = 10.0, step = 0.01 }\ncenterline = false\n"
            f"[execution]\n{execution}\n"
        )
        return _sweep_seconds(config, tmp / name, 1), tmp / name / "run1" / "workspace.nc"

    seconds, path = run("million", "workers = 2\nchunk_paths = 8")
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1e3
    with xr.open_dataset(path) as ds:
        cases = ds.converged.size
        converged = int(ds.converged.sum())
        certified = int((ds.stability_test == 1).sum())
        stable = int(ds.stable.sum())
    print(f"\n1001 x 1001 = {cases} cases, centerline = false, two workers: {seconds:.1f} s wall"
          f" (goal 30 s); converged {converged}, stable {stable}, certified by conjugate "
          f"points {certified}; largest child resident memory {peak:.0f} MB")
    if not check_cuts:
        return
    with xr.open_dataset(path) as reference:
        for name, execution in (
            ("inline", "workers = 1\nchunk_paths = 8"),
            ("chunks1", "workers = 2\nchunk_paths = 1"),
            ("chunks100", "workers = 2\nchunk_paths = 100"),
        ):
            seconds, other_path = run(name, execution)
            with xr.open_dataset(other_path) as other:
                same = all(
                    np.array_equal(other[v].values, reference[v].values, equal_nan=True)
                    for v in reference.data_vars
                )
            print(f"  {name:10s} ({execution.replace(chr(10), ', ')}): {seconds:.1f} s, "
                  f"every variable bit-identical: {same}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    parser.add_argument("--peer", metavar="LABEL=US", help="the peer's cost a case, us")
    parser.add_argument("--million", action="store_true", help="the 1001 x 1001 study too")
    parser.add_argument("--check-cuts", action="store_true",
                        help="with --million: inline and chunk_paths 1, 100 compared bit for bit")
    args = parser.parse_args()
    peer = PEER_ISSUE
    if args.peer:
        label, _, value = args.peer.rpartition("=")
        peer = (label, float(value))
    print("In-process: the compiled walk along one path of 1001 tip loads, us a case")
    for label, cost in in_process(args.repeat):
        print(f"  {label:45s} {cost * 1e6:8.2f}")
    with tempfile.TemporaryDirectory() as folder:
        tmp = Path(folder)
        rows = cli(args.repeat, tmp)
        print("\nCLI `softreach sweep`, one worker: marginal cost of a case (slope over the "
              "13x21, 49x81, 97x161, 193x321 grids), us, and best wall times, s")
        for label, slope, seconds in rows:
            times = ", ".join(f"{s:.2f}" for s in seconds)
            print(f"  {label:45s} {slope * 1e6:8.2f}   ({times})")
        print(f"  {'peer: ' + peer[0]:45s} {peer[1]:8.2f}")
        certified = rows[0][1] * 1e6
        print(f"\n  certified case / peer: {certified / peer[1]:.2f} at 20 steps, "
              f"{rows[2][1] * 1e6 / peer[1]:.2f} at the peer's 7 steps without centrelines; "
              f"tangent / certificate: {rows[3][1] / rows[0][1]:.1f}")
        if args.million:
            million(tmp, args.check_cuts)


if __name__ == "__main__":
    main()
