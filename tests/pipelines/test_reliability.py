"""A run folder vouches for itself: damaged or foreign results are recomputed, runs do not mix,
and a killed or interrupted sweep resumes where it stopped with the same result."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pipelines.cli import main
from pipelines.files.runfolder import claim

#: Whole runs in subprocesses, killed and resumed (minutes): the slow tier (`make test-slow`).
pytestmark = pytest.mark.slow

LARGE_TOML = """
title = "a sweep of about ten seconds"
[sweep]
Fe = { start = 0.0, stop = 6.0, step = 0.02 }
Fc = { start = 0.0, stop = 10.0, step = 0.02 }
[execution]
chunk_paths = 25
workers = 1
[fem]
enabled = false
"""


MEDIUM_TOML = LARGE_TOML.replace("step = 0.02 }\nFc", "step = 0.1 }\nFc")


def _run(config: Path, out: Path, capsys) -> tuple[int, str]:
    code = main(["run", str(config), "--out", str(out)])
    captured = capsys.readouterr()
    return code, captured.out + captured.err


def _variables(path: Path) -> dict[str, np.ndarray]:
    with xr.open_dataset(path) as ds:
        return {name: ds[name].values.copy() for name in ds.data_vars}


@pytest.fixture(scope="module")
def _finished_once(tmp_path_factory):
    from tests.pipelines.conftest import SMALL_TOML

    folder = tmp_path_factory.mktemp("finished")
    (folder / "small.toml").write_text(SMALL_TOML)
    assert main(["run", str(folder / "small.toml"), "--out", str(folder / "run")]) == 0
    return folder / "run"


@pytest.fixture
def finished_run(tmp_path, _finished_once):
    """A finished run of the small config (a copy per test)."""
    out = tmp_path / "run"
    shutil.copytree(_finished_once, out)
    return out


@pytest.mark.parametrize("damage", ["truncate", "empty", "garbage"])
def test_a_damaged_workspace_is_detected_and_recomputed(finished_run, small_config, capsys, damage):
    workspace = finished_run / "workspace.nc"
    original = _variables(workspace)
    data = workspace.read_bytes()
    workspace.write_bytes(
        {"truncate": data[: len(data) // 2], "empty": b"", "garbage": os.urandom(len(data))}[damage]
    )
    code, output = _run(small_config, finished_run, capsys)
    assert code == 0
    assert "sweep stage reruns: workspace.nc changed" in output
    recomputed = _variables(workspace)
    assert all(np.array_equal(original[k], recomputed[k], equal_nan=True) for k in original)


def test_edited_fit_coefficients_are_not_trusted(finished_run, small_config, capsys):
    fit_path = finished_run / "fit.json"
    fit = json.loads(fit_path.read_text())
    original = fit["outputs"]["ux"]["coefficients"]
    fit["outputs"]["ux"]["coefficients"] = [10 * c for c in original]
    fit_path.write_text(json.dumps(fit))
    code, output = _run(small_config, finished_run, capsys)
    assert code == 0
    assert "fit stage reruns: fit.json changed" in output
    assert json.loads(fit_path.read_text())["outputs"]["ux"]["coefficients"] == original


@pytest.mark.parametrize("content", [b"{not json", b"", b'{"version": 2, "stages": [1, 2]}'])
def test_a_damaged_stage_record_is_a_warning_and_a_full_recompute(
    finished_run, small_config, capsys, content
):
    (finished_run / ".cache" / "stages.json").write_bytes(content)
    code, output = _run(small_config, finished_run, capsys)
    assert code == 0
    assert "stages.json is unreadable" in output
    assert "Traceback" not in output
    assert "sweep stage: done" in output and "report stage: done" in output


def test_a_workspace_swept_with_another_config_is_not_fitted(tmp_path, small_config, capsys):
    out = tmp_path / "run"
    assert _run(small_config, out, capsys)[0] == 0
    other = tmp_path / "other.toml"
    other.write_text(small_config.read_text().replace("elements = 12", "elements = 14"))
    assert main(["sweep", str(other), "--out", str(out)]) == 0
    code, output = _run(small_config, out, capsys)
    assert code == 0
    assert "sweep stage reruns" in output
    with xr.open_dataset(out / "workspace.nc") as ds:
        assert ds.elements == 12


def test_a_second_command_on_a_busy_folder_exits_2_naming_the_holder(
    tmp_path, small_config, capsys
):
    out = tmp_path / "run"
    with claim(out):
        code, output = _run(small_config, out, capsys)
    assert code == 2
    assert f"pid {os.getpid()} holds" in output
    assert not (out / "workspace.nc").exists()


def test_stale_temporary_files_of_a_killed_write_are_removed(tmp_path, small_config, capsys):
    out = tmp_path / "run"
    out.mkdir()
    stale = [out / ".workspace.nc.x1.part", out / "report" / ".index.html.x2.part"]
    for path in stale:
        path.parent.mkdir(exist_ok=True)
        path.write_text("half")
    assert _run(small_config, out, capsys)[0] == 0
    assert not any(p.exists() for p in stale)


def _sweep_process(config: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "pipelines.cli", "sweep", str(config), "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _wait_for_parts(out: Path, count: int, process: subprocess.Popen) -> list[Path]:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        parts = sorted(out.glob(".cache/sweep-*/paths_*.npz"))
        if len(parts) >= count:
            return parts
        assert process.poll() is None, process.communicate()
        time.sleep(0.05)
    raise AssertionError("the sweep kept no tasks in time")


@pytest.fixture(scope="module")
def large(tmp_path_factory):
    """A ~10 s sweep solved once uninterrupted, and its result."""
    folder = tmp_path_factory.mktemp("large")
    config = folder / "large.toml"
    config.write_text(LARGE_TOML)
    assert main(["sweep", str(config), "--out", str(folder / "whole")]) == 0
    return config, _variables(folder / "whole" / "workspace.nc")


def test_a_killed_sweep_resumes_with_the_same_result(tmp_path, large, capsys):
    config, whole = large
    out = tmp_path / "killed"
    process = _sweep_process(config, out)
    _wait_for_parts(out, 5, process)
    process.send_signal(signal.SIGKILL)
    process.wait()
    kept = len(list(out.glob(".cache/sweep-*/paths_*.npz")))
    total = 21  # 501 Fc values in tasks of 25 paths
    assert main(["sweep", str(config), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert f"sweep: {kept} of {total} tasks kept by an earlier, stopped run" in said
    resumed = _variables(out / "workspace.nc")
    assert all(np.array_equal(whole[k], resumed[k], equal_nan=True) for k in whole)
    assert not list(out.glob(".cache/sweep-*"))  # the kept tasks go once merged


@pytest.fixture(scope="module")
def medium(tmp_path_factory):
    """A ~2 s sweep solved once uninterrupted."""
    folder = tmp_path_factory.mktemp("medium")
    config = folder / "medium.toml"
    config.write_text(MEDIUM_TOML)
    assert main(["sweep", str(config), "--out", str(folder / "whole")]) == 0
    return config, _variables(folder / "whole" / "workspace.nc")


def test_ctrl_c_stops_at_once_and_says_what_was_kept(tmp_path, medium):
    config, whole = medium
    out = tmp_path / "interrupted"
    process = _sweep_process(config, out)
    _wait_for_parts(out, 3, process)
    before = len(list(out.glob(".cache/sweep-*/paths_*.npz")))
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=30)
    # at once: the task in hand, and one that ended while the signal was sent, at most
    # (the time it takes: benchmarks/stop_latency.py)
    kept = len(list(out.glob(".cache/sweep-*/paths_*.npz")))
    assert before <= kept <= before + 2
    assert process.returncode == 130
    assert "sweep tasks are kept in" in err and "Traceback" not in err
    assert main(["sweep", str(config), "--out", str(out)]) == 0
    resumed = _variables(out / "workspace.nc")
    assert all(np.array_equal(whole[k], resumed[k], equal_nan=True) for k in whole)


def test_pool_workers_die_with_a_killed_parent(tmp_path, medium):
    import psutil

    config, _ = medium
    pooled = tmp_path / "pooled.toml"
    pooled.write_text(config.read_text().replace("workers = 1", "workers = 2"))
    out = tmp_path / "pooled"
    process = _sweep_process(pooled, out)
    _wait_for_parts(out, 2, process)
    workers = psutil.Process(process.pid).children(recursive=True)
    assert workers, "the sweep should run in a pool of worker processes"
    process.send_signal(signal.SIGKILL)
    process.wait()
    _, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive, f"orphaned workers: {[p.pid for p in alive]}"


def _variables_and_steps(path: Path) -> dict[str, np.ndarray]:
    with xr.open_dataset(path) as ds:
        found = {name: ds[name].values.copy() for name in ds.data_vars}
        found.update({name: np.array(ds.attrs[name]) for name in
                      ("steps", "rejected_steps", "newton_iterations")})
        return found


@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL],
                         ids=["ctrl-c", "sigterm", "kill"])
def test_a_stopped_simulation_resumes_to_the_uninterrupted_trajectory(tmp_path, stop):
    # a stop inside a segment keeps the segment so far (a kill: the whole segments before);
    # the same command goes on from there, step for step
    case = ["--Fe", "3", "--Fc", "5", "--t-end", "0.6", "--damping", "0.2"]
    assert main(["simulate", *case, "--out", str(tmp_path / "whole")]) == 0
    out = tmp_path / "stopped"
    running = subprocess.Popen([sys.executable, "-m", "pipelines.cli", "simulate", *case,
                                "--out", str(out)], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    while not list(out.glob(".cache/simulate-*/segment_00000.npz")):
        assert running.poll() is None, running.communicate()
        time.sleep(0.005)
    running.send_signal(stop)
    _, err = running.communicate(timeout=60)
    assert running.returncode == (-9 if stop == signal.SIGKILL else 130), err
    assert "Traceback" not in err
    assert main(["simulate", *case, "--out", str(out)]) == 0
    whole = _variables_and_steps(tmp_path / "whole" / "trajectory.nc")
    resumed = _variables_and_steps(out / "trajectory.nc")
    assert all(np.array_equal(whole[k], resumed[k], equal_nan=True) for k in whole)
    assert not list(out.glob(".cache/simulate-*"))  # the kept segments go once joined


def test_a_run_stopped_in_its_fem_check_says_what_it_kept(tmp_path):
    # before: gmsh's own handlers ended the process on SIGTERM without a word once it had
    # meshed, and Ctrl-C said "no result was written" beside a finished workspace.nc
    config = tmp_path / "fem.toml"
    config.write_text("[fem]\nenabled = true\n")
    out = tmp_path / "run"
    running = subprocess.Popen([sys.executable, "-m", "pipelines.cli", "run", str(config),
                                "--quick", "--out", str(out)], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    while not list(out.glob(".cache/validate-*/point_*.npz")):
        assert running.poll() is None, running.communicate()
        time.sleep(0.01)
    running.send_signal(signal.SIGTERM)
    _, err = running.communicate(timeout=60)
    assert running.returncode == 130, err
    kept = len(list(out.glob(".cache/validate-*/point_*.npz")))
    assert err == (f"softreach run: interrupted; workspace.nc written and up to date; {kept} "
                   f"finished FEM points are kept in {next(out.glob('.cache/validate-*'))}; "
                   "the same command resumes from them\n")
