"""Stop latency: how long each long-running command takes to end after Ctrl-C or SIGTERM
(issue 30: within a second, exit 130, saying what it kept).

Each command is started as a user starts it, in a fresh process. Once it is busy (the first
piece of work kept in its run folder, or a fixed wait where a stage keeps nothing before its
first piece ends: the FEM's meshing, a calibration's first fit, the report's figures) the
signal is sent, and the time to the process's exit, its exit code and its last line are
printed side by side. The stop is checked between chunks of compiled work (the dynamics'
loop returns every 128 steps, the sweep between tasks) and between the FEM's Python-level
steps, so the latency is one chunk or one linear solve; a stopped command then exits without
the interpreter's teardown (about 0.4 s with numba loaded).

    .venv/bin/python benchmarks/stop_latency.py [--signal INT|TERM] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: A robot of 200 elements: one segment of its dynamics takes about a second.
FINE_ROBOT = "[robot]\nelements = 200\n[execution]\nmemory_budget = 1e11\n"
#: The study's box on a fine grid, inline: a task of 16 load paths takes about 0.1 s.
FINE_SWEEP = ("[sweep]\nFe = { start = 0.0, stop = 6.0, step = 0.015 }\n"
              "Fc = { start = 0.0, stop = 10.0, step = 0.0125 }\ncenterline = false\n"
              "[execution]\nworkers = 1\nchunk_paths = 16\n")
#: The FEM at its default mesh: each point takes minutes.
FEM_ON = "[fem]\nenabled = true\n"


def commands(folder: Path) -> dict[str, tuple[list[str], str | float]]:
    """Each command's arguments and when it is busy: a glob in its --out, or seconds."""
    (folder / "fine.toml").write_text(FINE_ROBOT)
    (folder / "sweep.toml").write_text(FINE_SWEEP)
    (folder / "fem.toml").write_text(FEM_ON)
    return {
        "simulate": (["simulate", str(folder / "fine.toml"), "--Fe", "3", "--Fc", "5",
                      "--t-end", "2", "--out", str(folder / "sim")],
                     ".cache/simulate-*/segment_00000.npz"),
        "sweep": (["sweep", str(folder / "sweep.toml"), "--out", str(folder / "sweep")],
                  ".cache/sweep-*/paths_00000.npz"),
        "validate": (["run", str(folder / "fem.toml"), "--out", str(folder / "fem")], 25.0),
        "calibrate": (["calibrate", str(folder / "sweep-data" / "workspace.nc"),
                       "--compare-laws", "--out", str(folder / "cal")], 8.0),
        "report": (["report", str(folder / "sweep-data")], 3.0),
    }


def stop_after_busy(args: list[str], busy: str | float, out: Path, sig: int) -> tuple:
    """Start, wait until busy, signal; (seconds to exit, exit code, last stderr line)."""
    running = subprocess.Popen([sys.executable, "-m", "pipelines.cli", *args],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    started = time.perf_counter()
    while running.poll() is None:
        ready = (time.perf_counter() - started > busy if isinstance(busy, float)
                 else any(out.glob(busy)))
        if ready:
            break
        time.sleep(0.005)
    sent = time.perf_counter()
    running.send_signal(sig)
    _, stderr = running.communicate()
    lines = stderr.strip().splitlines() or [""]
    return time.perf_counter() - sent, running.returncode, lines[-1][:160]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--signal", choices=["INT", "TERM"], default="INT")
    parser.add_argument("--only", nargs="*", help="commands to time (default: all)")
    options = parser.parse_args()
    sig = getattr(signal, f"SIG{options.signal}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        table = commands(folder)
        if options.only is None or {"calibrate", "report"} & set(options.only):
            # the calibration's data and the report's run: the default sweep
            subprocess.run([sys.executable, "-m", "pipelines.cli", "sweep", "--out",
                            str(folder / "sweep-data")], check=True, capture_output=True)
        print(f"{'command':<10} {'SIG' + options.signal:>8}  exit  last line")
        for name, (args, busy) in table.items():
            if options.only and name not in options.only:
                continue
            out = Path(args[args.index("--out") + 1] if "--out" in args else args[1])
            seconds, code, line = stop_after_busy(args, busy, out, sig)
            print(f"{name:<10} {seconds:7.2f}s  {code:>4}  {line}")


if __name__ == "__main__":
    main()
