"""Resumable validation: a ``softreach validate`` killed with SIGKILL is finished by a rerun.

A real subprocess solves three FEM points of a coarse module (the small module of
test_validate.py), is killed once two point records exist under
``DIR/.cache/validate-<key>/``; the rerun solves only the third point, in at most the
unfinished fraction of an uninterrupted run plus 2 s, and writes a validation.nc whose data are
bit-identical to the uninterrupted run's.

PARDISO factorises with several threads and is then not reproducible to the last bit (two
solves of the same point differ by ~1e-12 relative), so every solve here runs MKL on one
thread: in this process through ``MKL_Set_Num_Threads``, in the subprocess through
``MKL_NUM_THREADS``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

import femcheck.point
from femcheck.solver import mkl_threads
from pipelines.config import load_config
from pipelines.files.keys import stage_key
from pipelines.stages import validate_stage
from pipelines.sweep.solve import run_sweep
from pipelines.validate.fem import PointRecords, PointSolution
from pipelines.validate.points import solve_order

#: A killed FEM validation resumed (20 s): the slow tier (`make test-slow`).
pytestmark = pytest.mark.slow

ROOT = Path(__file__).parents[2]

CONFIG = """\
title = "resume test"

[robot]
length = 0.05
elements = 10

[sweep.Fe]
values = [0.0, 0.2]

[sweep.Fc]
values = [0.0, 0.3]

[execution]
workers = 1

[fit]
order = 1

[fem]
mesh_size = 0.005
points = [[0.2, 0.0], [0.2, 0.3], [0.0, 0.3]]
links = {positions = [0.5]}
rings = {per_gap = 1}
identify = {enabled = false}  # its probes are solves too, not checkpointed: counted apart
"""
if os.environ.get("SOFTREACH_FEM_SOLVER") == "superlu":  # see conftest.py: the subprocess too
    CONFIG += 'linear_solver = "superlu"\n'


@pytest.fixture(scope="module")
def one_mkl_thread():
    """MKL (PARDISO) on one thread in this process for the module, then as before (nothing
    to do without MKL: the SuperLU fallback is single-threaded)."""
    with mkl_threads(1):
        yield


@pytest.fixture(scope="module")
def setup(tmp_path_factory, one_mkl_thread):
    """The config file and a swept workspace.nc."""
    folder = tmp_path_factory.mktemp("resume")
    path = folder / "study.toml"
    path.write_text(CONFIG)
    config = load_config(path)
    workspace = folder / "workspace.nc"
    run_sweep(config, show_progress=False).to_netcdf(workspace)
    return SimpleNamespace(folder=folder, path=path, config=config, workspace=workspace)


def _run_folder(setup, name: str) -> Path:
    out = setup.folder / name
    out.mkdir()
    (out / "workspace.nc").write_bytes(setup.workspace.read_bytes())
    return out


def _count_solves(monkeypatch) -> list[int]:
    calls: list[int] = []
    solve = femcheck.point.solve_point

    def counting(**kwargs):
        calls.append(1)
        return solve(**kwargs)

    monkeypatch.setattr(femcheck.point, "solve_point", counting)
    return calls


def _load(path: Path) -> xr.Dataset:
    with xr.open_dataset(path) as dataset:
        return dataset.load()


def test_a_validation_killed_after_two_points_resumes_with_only_the_third(
        setup, monkeypatch, capsys):
    reference_dir = _run_folder(setup, "uninterrupted")
    calls = _count_solves(monkeypatch)
    start = time.perf_counter()
    validate_stage(setup.config, reference_dir)
    full_time = time.perf_counter() - start
    assert len(calls) == 3
    reference = _load(reference_dir / "validation.nc")
    assert not any((reference_dir / ".cache").glob("validate-*"))

    out = _run_folder(setup, "killed")
    checkpoint = out / ".cache" / f"validate-{stage_key('validate', setup.config)}"
    log = (out / "log.txt").open("w")
    process = subprocess.Popen(
        [sys.executable, "-m", "pipelines.cli", "validate", str(setup.path), "--out", str(out)],
        cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
        env={**os.environ, "MKL_NUM_THREADS": "1"})
    deadline = time.monotonic() + 120.0
    try:
        while len(list(checkpoint.glob("point_*.npz"))) < 2:
            assert process.poll() is None, (out / "log.txt").read_text()
            assert time.monotonic() < deadline, "no second point record within 120 s"
            time.sleep(0.01)
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait()
        log.close()
    assert process.returncode == -signal.SIGKILL
    order = solve_order(np.asarray(setup.config.fem.points, dtype=float))
    assert order == [0, 1, 2]
    assert sorted(p.name for p in checkpoint.glob("point_*.npz")) == ["point_00.npz",
                                                                        "point_01.npz"]
    assert not (out / "validation.nc").exists()

    calls.clear()
    capsys.readouterr()
    start = time.perf_counter()
    validate_stage(setup.config, out)
    rerun_time = time.perf_counter() - start
    printed = capsys.readouterr().out
    assert len(calls) == 1
    assert printed.count("reused from") == 2 and "point 2 (Fe = 0.0 N, Fc = 0.3 N): converged" \
        in printed
    assert rerun_time <= full_time / 3 + 2.0, (rerun_time, full_time)
    assert not checkpoint.exists()

    resumed = _load(out / "validation.nc")
    assert set(resumed.data_vars) == set(reference.data_vars)
    for name in reference.data_vars:
        if name != "wall_time":  # a time, not a result
            np.testing.assert_array_equal(resumed[name].values, reference[name].values,
                                          strict=True, err_msg=name)
    assert resumed.attrs == reference.attrs
    for entry in json.loads(reference.attrs["vtu_files"]):
        assert (out / entry).read_bytes() == (reference_dir / entry).read_bytes(), entry


def _record_folder(setup, tmp_path) -> PointRecords:
    points = np.asarray(setup.config.fem.points, dtype=float)
    return PointRecords(tmp_path / "records", stage_key("validate", setup.config), points,
                        tmp_path)


def _converged(n: int = 5):
    loads = femcheck.point.Loads(np.array([0.0, 0.0, -0.2]), {"chamber_1": 1.0 / 3.0},
                                 np.array([0.0, 0.0, -9.81]))
    result = SimpleNamespace(converged=True, state=np.random.default_rng(1).normal(size=n),
                             loads=loads)
    solution = PointSolution(np.array([0.1, 0.0, -0.05]), np.array([0.1, 0.0, 0.0]), n, 7, 2, 1.5,
                         True, 1.0, "", "", 1.01)
    return result, solution


def test_a_record_gives_back_the_point_and_the_exact_warm_start(setup, tmp_path):
    records = _record_folder(setup, tmp_path)
    result, solution = _converged()
    records.save(1, solution, result)
    stored, (state, loads) = records.load(1, n_dofs=5)
    for name in solution.__dataclass_fields__:
        mine, back = getattr(solution, name), getattr(stored, name)
        np.testing.assert_array_equal(back, mine, err_msg=name)
        assert type(back) is type(mine), name
    np.testing.assert_array_equal(state, result.state, strict=True)
    np.testing.assert_array_equal(loads.tip_force, result.loads.tip_force, strict=True)
    np.testing.assert_array_equal(loads.gravity, result.loads.gravity, strict=True)
    assert loads.pressures == result.loads.pressures


@pytest.mark.parametrize("damage", ["truncated", "flipped", "other key", "other point",
                                    "wrong size", "vtu gone", "not a zip"])
def test_a_damaged_or_foreign_record_is_not_taken(setup, tmp_path, damage):
    records = _record_folder(setup, tmp_path)
    result, solution = _converged()
    if damage == "vtu gone":
        solution.vtu = "fem/point_01.vtu"
    records.save(1, solution, result)
    path = records.path(1)
    raw = path.read_bytes()
    if damage == "truncated":
        path.write_bytes(raw[: len(raw) // 2])
    elif damage == "flipped":
        state = result.state.tobytes()
        at = raw.index(state) + 3
        path.write_bytes(raw[:at] + bytes([raw[at] ^ 0xFF]) + raw[at + 1:])
    elif damage == "not a zip":
        path.write_text("garbage")
    n_dofs = 6 if damage == "wrong size" else 5
    if damage == "other key":
        records = PointRecords(records.folder, "0" * 64, records.points, tmp_path)
    if damage == "other point":
        records.points = records.points + 0.1
    assert records.load(1, n_dofs=n_dofs) is None


def test_a_damaged_record_is_solved_again_and_the_folder_removed(setup, tmp_path, monkeypatch):
    data = json.loads(setup.config.to_json())
    data["fem"]["points"] = [[0.0, 0.0]]
    config = type(setup.config).model_validate(data)
    out = _run_folder(setup, "damaged")
    checkpoint = out / ".cache" / f"validate-{stage_key('validate', config)}"
    checkpoint.mkdir(parents=True)
    (checkpoint / "point_00.npz").write_bytes(b"PK\x03\x04 cut short")
    calls = _count_solves(monkeypatch)
    path = validate_stage(config, out)
    assert len(calls) == 1
    assert int(_load(path).converged[0]) == 1
    assert not checkpoint.exists()
