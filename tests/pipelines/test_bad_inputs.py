"""The bad-input catalogue: every user mistake is refused before any work is done.

Each case runs ``softreach`` in-process and asserts: exit code 2 (1 for a target the robot
cannot reach), exactly one line naming the key (on stderr; on stdout for exit 1), no
traceback anywhere, and no file created or changed in the folder of the case (the out folder
included: files and their modification times are compared before and after).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pipelines.cli import main

#: A grid small enough that the cases that do solve (inverse, exit 1) take a second.
SMALL = """
[robot]
elements = 8
[sweep]
Fe = { start = 0.0, stop = 2.0, step = 1.0 }
Fc = { start = 0.0, stop = 4.0, step = 1.0 }
[fem]
enabled = false
"""
#: A 100001 x 10001 = 1e9-case grid (about 1.4 TB of results).
HUGE = """
[sweep]
Fe = { start = 0.0, stop = 1.0, step = 1e-5 }
Fc = { start = 0.0, stop = 10.0, step = 0.001 }
"""


@dataclass(frozen=True)
class Case:
    argv: Callable[[Path], list[str]]  # the command line, given the case's folder
    key: str  # must appear in the one line
    code: int = 2


def _write(folder: Path, name: str, text: str | bytes) -> str:
    path = folder / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return str(path)


def config_case(toml: str, key: str, command: str = "sweep") -> Case:
    """A config file with ``toml`` given to ``command`` (with a fresh out folder)."""

    def argv(folder: Path) -> list[str]:
        config = _write(folder, "bad.toml", toml)
        if command == "config":
            return ["config", "check", config]
        if command == "inverse":
            return ["inverse", "--config", config, "--Fe", "1", "--x", "0.01"]
        return [command, config, "--out", str(folder / "out")]

    return Case(argv, key)


def _workspace(folder: Path, names=("ux", "uz"), shape=(3, 4)) -> str:
    fe, fc = np.arange(float(shape[0])), np.arange(float(shape[1]))
    data = {n: (("Fe", "Fc"), np.zeros(shape)) for n in names}
    path = folder / "workspace.nc"
    xr.Dataset(data, coords={"Fe": fe, "Fc": fc}).to_netcdf(path)
    return str(path)


def _damaged(folder: Path) -> str:
    """A workspace cut short: the netCDF signature, but not the data."""
    whole = Path(_workspace(folder))
    damaged = folder / "damaged.nc"
    damaged.write_bytes(whole.read_bytes()[:200])
    whole.unlink()
    return str(damaged)


def _existing_out(folder: Path) -> str:
    """An out folder holding an earlier result, which a refused command must not touch."""
    out = folder / "out"
    out.mkdir()
    (out / "keep.txt").write_text("an earlier result\n")
    return str(out)


def _unwritable(folder: Path) -> str:
    out = folder / "locked"
    out.mkdir()
    out.chmod(0o500)
    probe = out / "probe"
    try:
        probe.write_text("")
    except OSError:
        return str(out)
    probe.unlink()
    out.chmod(0o700)
    pytest.skip("this user (root?) can write into a read-only folder: nothing to refuse")


def _run_without_fit(folder: Path) -> str:
    run = folder / "run"
    run.mkdir()
    _workspace(run)
    return str(run)


CONFIG_CASES = {
    # keys and types
    "unknown key": config_case("[robot]\nlenght = 0.1\n", "robot.lenght"),
    "unknown section": config_case("[robots]\nlength = 0.1\n", "robots"),
    "unknown key in fem": config_case("[fem]\nmeshsize = 0.003\n", "fem.meshsize"),
    "wrong type": config_case('[robot]\nelements = "many"\n', "robot.elements"),
    "string for a number": config_case('[robot]\nlength = "0.1"\n', "robot.length"),
    "string for a whole number": config_case('[robot]\nelements = "12"\n', "robot.elements"),
    "string for a bool": config_case('[fem]\nenabled = "yes"\n', "fem.enabled", "run"),
    "string for a bool (vtu)": config_case('[fem]\nwrite_vtu = "no"\n', "fem.write_vtu"),
    "bool for a number": config_case(
        "[robot.material]\ndensity = true\n", "robot.material.density"
    ),
    "decimal for a whole number": config_case("[robot]\nelements = 12.5\n", "robot.elements"),
    "string title": config_case("title = 5\n", "title"),
    "string solver iterations": config_case(
        '[solver]\nmax_iterations = "30"\n', "solver.max_iterations"
    ),
    "tolerance too loose": config_case(
        "[solver]\nrelative_tolerance = 0.1\n", "solver.relative_tolerance"
    ),
    # robot
    "negative length": config_case("[robot]\nlength = -0.1\n", "robot.length"),
    "infinite length": config_case("[robot]\nlength = inf\n", "robot.length"),
    "one element": config_case("[robot]\nelements = 1\n", "robot.elements"),
    "zero elements": config_case("[robot]\nelements = 0\n", "robot.elements", "run"),
    "chambers overlapping": config_case(
        "[robot.chambers]\noffset = 0.008\n", "robot.chambers.offset"
    ),
    "inner >= outer radius": config_case(
        "[robot.chambers]\ninner_radius = 0.008\n", "robot.chambers.inner_radius"
    ),
    "one chamber": config_case("[robot.chambers]\ncount = 1\n", "robot.chambers.count"),
    "poisson 0.5": config_case(
        "[robot.material]\npoisson_ratio = 0.5\n", "robot.material.poisson_ratio"
    ),
    "zero modulus": config_case(
        "[robot.material]\nyoungs_modulus = 0.0\n", "robot.material.youngs_modulus"
    ),
    "bad constitutive literal": config_case(
        '[robot]\nconstitutive = "nonlinear"\n', "robot.constitutive"
    ),
    "bad actuation literal": config_case('[robot]\nactuation = "torque"\n', "robot.actuation"),
    "gravity of two components": config_case("[robot]\ngravity = [0.0, -9.81]\n", "robot.gravity"),
    "base direction not unit": config_case(
        "[robot]\nbase_direction = [0.0, 0.0, -0.5]\n", "robot.base_direction"
    ),
    "normal parallel to the direction": config_case(
        "[robot]\nbase_normal = [0.0, 0.0, 2.0]\n", "robot.base_normal"
    ),
    "zero normal": config_case("[robot]\nbase_normal = [0.0, 0.0, 0.0]\n", "robot.base_normal"),
    # load
    "zero direction": config_case("[load]\ndirection = [0.0, 0.0, 0.0]\n", "load.direction"),
    "direction of length 2": config_case(
        "[load]\ndirection = [0.0, 0.0, -2.0]\n", "load.direction", "run"
    ),
    "direction of length 1e-12": config_case(
        "[load]\ndirection = [0.0, 0.0, -1e-12]\n", "load.direction"
    ),
    "chamber forces for too many chambers": config_case(
        "[load]\nchamber_forces = [[0.0, 1.0, 2.0, 3.0]]\n", "load.chamber_forces[0]"
    ),
    "chamber forces for two modules of one": config_case(
        "[load]\nchamber_forces = [[0.0], [1.0]]\n", "load.chamber_forces"
    ),
    "negative chamber force": config_case(
        "[load]\nchamber_forces = [[-1.0]]\n", "load.chamber_forces"
    ),
    # sweep
    "zero step": config_case(
        "[sweep]\nFe = { start = 0.0, stop = 6.0, step = 0.0 }\n", "sweep.Fe.step"
    ),
    "negative step": config_case(
        "[sweep]\nFc = { start = 0.0, stop = 6.0, step = -1.0 }\n", "sweep.Fc.step"
    ),
    "stop < start": config_case(
        "[sweep]\nFe = { start = 2.0, stop = 1.0, step = 0.5 }\n", "sweep.Fe.stop"
    ),
    "missing step": config_case("[sweep]\nFe = { start = 0.0, stop = 1.0 }\n", "sweep.Fe.step"),
    "values not increasing": config_case(
        "[sweep]\nFc = { values = [0.0, 2.0, 1.0] }\n", "sweep.Fc.values"
    ),
    "values repeated": config_case(
        "[sweep]\nFc = { values = [0.0, 1.0, 1.0] }\n", "sweep.Fc.values"
    ),
    "empty values": config_case("[sweep]\nFe = { values = [] }\n", "sweep.Fe.values"),
    "values and start": config_case(
        "[sweep]\nFe = { values = [0.0, 1.0], start = 0.0 }\n", "sweep.Fe"
    ),
    "nan value": config_case("[sweep]\nFe = { values = [0.0, nan] }\n", "sweep.Fe.values"),
    "actuated module out of range": config_case(
        "[sweep]\nactuated_modules = [2]\n", "sweep.actuated_modules"
    ),
    "actuated module 0": config_case("[sweep]\nactuated_modules = [0]\n", "sweep.actuated_modules"),
    # axes beyond Fe and Fc
    "Fc beside Fc1": config_case(
        "[sweep]\nFc = { values = [0.0] }\nFc1 = { values = [0.0] }\n", "sweep.Fc1"
    ),
    "a chamber the robot lacks": config_case("[sweep]\nFc4 = { values = [0.0] }\n", "sweep.Fc4"),
    "a chamber swept twice": config_case(
        "[sweep]\nFc2 = { values = [0.0] }\npressure2 = { values = [0.0] }\n", "sweep.pressure2"
    ),
    "an unknown axis": config_case("[sweep]\nFd = { values = [0.0] }\n", "sweep.Fd"),
    "a misspelt config key": config_case(
        '[sweep]\n"robot.lenght" = { values = [0.1] }\n', 'sweep."robot.lenght"'
    ),
    "a config key that is no number": config_case(
        '[sweep]\n"robot.actuation" = { values = [1.0] }\n', 'sweep."robot.actuation"'
    ),
    "a config key outside robot, load, solver": config_case(
        '[sweep]\n"fem.mesh_size" = { values = [0.003] }\n', 'sweep."fem.mesh_size"'
    ),
    "a robot value the robot refuses": config_case(
        '[sweep]\n"robot.length" = { values = [-0.1, 0.1] }\n', 'sweep."robot.length"'
    ),
    "a decimal value of a whole-number key": config_case(
        '[sweep]\n"robot.elements" = { values = [10.5] }\n', 'sweep."robot.elements"'
    ),
    "fit inputs not sweep axes": config_case(
        '[fit]\ninputs = ["Fe", "robot.length"]\n', "fit.inputs", "config"
    ),
    "1e9-case grid (config check)": config_case(HUGE, "sweep", "config"),
    "1e9-case grid (run)": config_case(HUGE, "sweep", "run"),
    "1e9-case grid (sweep)": config_case(HUGE, "sweep"),
    "grid above the memory budget": config_case(
        "[execution]\nmemory_budget = 1e5\n", "sweep", "config"
    ),
    "memory budget as a string": config_case(
        '[execution]\nmemory_budget = "4 GB"\n', "execution.memory_budget"
    ),
    # fit, execution
    "fit order too high for the grid (run)": config_case(
        SMALL + "[fit]\norder = 4\n", "fit.order", "run"
    ),
    "fit order too high for the grid (check)": config_case(
        SMALL + "[fit]\norder = 4\n", "fit.order", "config"
    ),
    "fit order 0": config_case("[fit]\norder = 0\n", "fit.order"),
    "fit order as a string": config_case('[fit]\norder = "3"\n', "fit.order"),
    "fit max_order 0": config_case("[fit]\nmax_order = 0\n", "fit.max_order"),
    "scheduler not tcp://": config_case(
        '[execution]\nscheduler = "localhost:8786"\n', "execution.scheduler"
    ),
    "centerline as a string": config_case('[sweep]\ncenterline = "no"\n', "sweep.centerline"),
    "unknown certificate": config_case('[solver]\ncertificate = "eigen"\n', "solver.certificate"),
    "check cases on a study of three axes": config_case(
        '[sweep]\ncheck_cases = 50\nFc2 = {values = [0.0, 1.0]}\n', "sweep.check_cases"),
    "negative check cases": config_case("[sweep]\ncheck_cases = -1\n", "sweep.check_cases"),
    "zero chunk_paths": config_case("[execution]\nchunk_paths = 0\n", "execution.chunk_paths"),
    "zero workers": config_case("[execution]\nworkers = 0\n", "execution.workers"),
    # fem
    "negative mesh size": config_case("[fem]\nmesh_size = -0.003\n", "fem.mesh_size"),
    "chamber mesh coarser than the mesh": config_case(
        "[fem]\nchamber_mesh_size = 0.01\n", "fem.chamber_mesh_size"
    ),
    "corner mesh coarser than the mesh": config_case(
        "[fem]\ncorner_mesh_size = 0.01\n", "fem.corner_mesh_size"
    ),
    "fem points empty": config_case("[fem]\npoints = []\n", "fem.points"),
    "fem point of one value": config_case("[fem]\npoints = [[1.0]]\n", "fem.points"),
    "half_model literal": config_case('[fem]\nhalf_model = "maybe"\n', "fem.half_model"),
    "material model literal": config_case(
        '[fem]\nmaterial_model = "mooney"\n', "fem.material_model"
    ),
    "links not increasing": config_case(
        "[fem.links]\npositions = [0.5, 0.25]\n", "fem.links.positions"
    ),
    "link beyond the tip": config_case("[fem.links]\npositions = [1.5]\n", "fem.links.positions"),
    "negative rings per gap": config_case("[fem.rings]\nper_gap = -1\n", "fem.rings.per_gap"),
    "linear solver literal": config_case('[fem]\nlinear_solver = "mumps"\n', "fem.linear_solver"),
    "bad config for inverse": config_case("[robot]\nelements = 1\n", "robot.elements", "inverse"),
}

FILE_CASES = {
    "missing config": Case(lambda d: ["sweep", str(d / "absent.toml"), "--out", str(d / "o")],
                           "CONFIG"),
    "missing config (check)": Case(lambda d: ["config", "check", str(d / "absent.toml")],
                                   "CONFIG"),
    "config not TOML": Case(
        lambda d: ["sweep", _write(d, "c.toml", "[robot\nlength = "), "--out", str(d / "o")],
        "CONFIG",
    ),
    "config not UTF-8": Case(
        lambda d: ["config", "check", _write(d, "c.toml", "title = 'été'\n".encode("latin-1"))],
        "CONFIG",
    ),
    "config is a folder": Case(lambda d: ["run", str(d), "--out", str(d / "o")], "CONFIG"),
    "--out is a file": Case(
        lambda d: ["sweep", "--out", _write(d, "results.txt", "not a folder\n")], "--out"
    ),
    "--out is a file (run)": Case(
        lambda d: ["run", "--out", _write(d, "results.txt", "not a folder\n")], "--out"
    ),
    "--out below a file": Case(
        lambda d: ["sweep", "--out", _write(d, "results.txt", "x\n") + "/run"], "--out"
    ),
    "--out empty": Case(lambda d: ["sweep", "--out", ""], "--out"),
    "--out empty (run)": Case(lambda d: ["run", "--out", ""], "--out"),
    "--out unwritable": Case(lambda d: ["sweep", "--out", _unwritable(d)], "--out"),
    "--scheduler not an address": Case(
        lambda d: ["sweep", "--out", str(d / "o"), "--scheduler", "host:8786"], "--scheduler"
    ),
    "--out missing": Case(lambda d: ["sweep"], "--out"),
    "validate without a workspace": Case(lambda d: ["validate", "--out", _existing_out(d)],
                                         "--out"),
    "validate into a file": Case(lambda d: ["validate", "--out", _write(d, "f.txt", "x")],
                                 "--out"),
    "fit on a text file": Case(
        lambda d: ["fit", _write(d, "ws.nc", "Fe,Fc,ux\n0,0,0\n"), "--out", _existing_out(d)],
        "WORKSPACE",
    ),
    "fit on a missing file": Case(
        lambda d: ["fit", str(d / "absent.nc"), "--out", str(d / "o")], "WORKSPACE"
    ),
    "fit on a folder": Case(lambda d: ["fit", str(d), "--out", str(d / "o")], "WORKSPACE"),
    "fit on a damaged netCDF": Case(
        lambda d: ["fit", _damaged(d), "--out", str(d / "o")],
        "WORKSPACE",
    ),
    "fit --inputs not axes of the workspace": Case(
        lambda d: ["fit", _workspace(d), "--inputs", "Fe,robot.length", "--out", _existing_out(d)],
        "--inputs",
    ),
    "fit --inputs one name": Case(
        lambda d: ["fit", _workspace(d), "--inputs", "Fe", "--out", _existing_out(d)], "--inputs"
    ),
    "fit --order 0": Case(
        lambda d: ["fit", _workspace(d), "--order", "0", "--out", _existing_out(d)], "--order"
    ),
    "fit --order -1": Case(
        lambda d: ["fit", _workspace(d), "--order", "-1", "--out", str(d / "o")], "--order"
    ),
    "fit --order two": Case(
        lambda d: ["fit", _workspace(d), "--order", "two", "--out", str(d / "o")], "--order"
    ),
    "fit --max-order 0": Case(
        lambda d: ["fit", _workspace(d), "--order", "auto", "--max-order", "0", "--out",
                   str(d / "o")],
        "--max-order",
    ),
    "fit order the workspace cannot support": Case(
        lambda d: ["fit", _workspace(d), "--order", "5", "--out", _existing_out(d)], "--order"
    ),
    "fit on a workspace without uz": Case(
        lambda d: ["fit", _workspace(d, names=("ux",)), "--out", str(d / "o")], "uz"
    ),
    "fit --out is a file": Case(
        lambda d: ["fit", _workspace(d), "--out", _write(d, "f.txt", "x")], "--out"
    ),
    "report on an empty folder": Case(lambda d: ["report", _existing_out(d)], "workspace.nc"),
    "report on a missing folder": Case(lambda d: ["report", str(d / "absent")], "DIR"),
    "inverse --Fe nan": Case(lambda d: ["inverse", "--Fe", "nan", "--x", "0.01"], "--Fe"),
    "inverse --x nan": Case(lambda d: ["inverse", "--Fe", "3", "--x", "nan"], "--x"),
    "inverse --Fe abc": Case(lambda d: ["inverse", "--Fe", "abc", "--x", "0.01"], "--Fe"),
    "inverse --Fe outside the grid": Case(
        lambda d: ["inverse", "--Fe", "100", "--x", "0.01"], "--Fe"
    ),
    "inverse --order 0": Case(
        lambda d: ["inverse", "--Fe", "1", "--x", "0.01", "--order", "0"], "--order"
    ),
    "inverse --order too high for the grid": Case(
        lambda d: ["inverse", "--config", _write(d, "s.toml", SMALL), "--Fe", "1", "--x",
                   "0.01", "--order", "4"],
        "--order",
    ),
    "inverse --run without fit.json": Case(
        lambda d: ["inverse", "--run", _run_without_fit(d), "--Fe", "1", "--x", "0.01"],
        "fit.json",
    ),
    "inverse CONFIG and --config": Case(
        lambda d: ["inverse", _write(d, "a.toml", SMALL), "--config", _write(d, "b.toml", SMALL),
                   "--Fe", "1", "--x", "0.01"],
        "--config",
    ),
    "inverse without --x or --target": Case(lambda d: ["inverse", "--Fe", "1"], "--target"),
    "inverse --x and --target": Case(
        lambda d: ["inverse", "--Fe", "1", "--x", "0.01", "--target", "0,0,-0.1"], "--target"
    ),
    "inverse --target of two numbers": Case(
        lambda d: ["inverse", "--Fe", "1", "--target", "0.01,-0.1"], "--target"
    ),
    "inverse --target with a word": Case(
        lambda d: ["inverse", "--Fe", "1", "--target", "0.01,zero,-0.1"], "--target"
    ),
    "inverse --target on a one-chamber sweep": Case(
        lambda d: ["inverse", "--Fe", "1", "--target", "0.01,0,-0.1"], "sweep"
    ),
    "inverse target unreachable": Case(
        lambda d: ["inverse", "--config", _write(d, "s.toml", SMALL), "--Fe", "1", "--x",
                   "0.5", "--order", "2"],
        "x = 0.5",
        code=1,
    ),
}

CASES = {**CONFIG_CASES, **FILE_CASES}


def _snapshot(folder: Path) -> dict[str, tuple[int, int] | None]:
    """Every file below ``folder`` with its size and modification time; folders as None."""
    state: dict[str, tuple[int, int] | None] = {}
    for path in sorted(folder.rglob("*")):
        rel = str(path.relative_to(folder))
        state[rel] = None if path.is_dir() else (path.stat().st_size, path.stat().st_mtime_ns)
    return state


def test_the_catalogue_has_at_least_45_cases():
    assert len(CASES) >= 45


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_is_one_line_naming_the_key_and_changes_nothing(name, tmp_path, capsys):
    case = CASES[name]
    argv = case.argv(tmp_path)
    before = _snapshot(tmp_path)
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    finally:
        for locked in tmp_path.glob("locked"):
            locked.chmod(0o700)
    captured = capsys.readouterr()
    assert code == case.code, (captured.out, captured.err)
    assert "Traceback" not in captured.out + captured.err
    message = captured.err if case.code == 2 else captured.out
    lines = message.strip().splitlines()
    assert len(lines) == 1, message
    assert case.key in lines[0]
    if case.code == 2:
        assert lines[0].startswith(f"softreach {argv[0]}: error: ") if argv else True
        assert captured.out == ""
    after = _snapshot(tmp_path)
    for folder in set(after) - set(before):  # a new folder may only be an empty out folder
        assert after[folder] is None and not any((tmp_path / folder).iterdir()), folder
    assert {k: v for k, v in after.items() if v is not None} == {
        k: v for k, v in before.items() if v is not None
    }


def test_the_billion_case_grid_is_refused_from_its_estimate_without_being_built(
    tmp_path, capsys
):
    config = _write(tmp_path, "huge.toml", HUGE)
    tracemalloc.start()
    try:
        assert main(["config", "check", config]) == 2
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    message = capsys.readouterr().err
    # the (Fe, Fc) pairs alone would take 1e9 x 2 x 8 B = 16 GB: a check that built the grid,
    # or anything per case, would allocate GBs; 100 MB is a tenth of a byte per case (the
    # imports of a first call take ~15 MB)
    assert peak < 100e6
    assert "1e+09 cases" in message and "GB estimated" in message


def test_the_installed_command_prints_one_line_and_no_traceback(tmp_path):
    config = _write(tmp_path, "bad.toml", '[fem]\nenabled = "yes"\n')
    for argv in (["run", config, "--out", str(tmp_path / "o")], ["fit", config, "--out", "x"]):
        done = subprocess.run(
            [sys.executable, "-m", "pipelines.cli", *argv],
            capture_output=True,
            text=True,
            timeout=120,
            cwd=tmp_path,
            env={**os.environ, "PYTHONWARNINGS": "default"},
        )
        assert done.returncode == 2
        assert "Traceback" not in done.stdout + done.stderr
        assert len(done.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_an_int_is_accepted_where_a_float_is_expected(tmp_path, capsys):
    config = _write(tmp_path, "ints.toml", "[robot]\nlength = 1\n[load]\ndirection = [0, 0, -1]\n")
    assert main(["config", "check", config]) == 0


def test_a_unit_direction_written_with_ten_digits_is_accepted(tmp_path, capsys):
    text = "[load]\ndirection = [0.7071067812, 0.0, -0.7071067812]\n"
    assert main(["config", "check", _write(tmp_path, "d.toml", text)]) == 0


def test_an_out_folder_that_cannot_be_written_is_refused_and_left_as_it_was(
    tmp_path, capsys, monkeypatch
):
    # root writes into read-only folders, so the refusal of the write is simulated
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr("pipelines.files.outdir.tempfile.mkstemp", refuse)
    out = tmp_path / "new" / "run"
    assert main(["sweep", "--out", str(out)]) == 2
    message = capsys.readouterr().err.strip()
    assert len(message.splitlines()) == 1 and "--out" in message and "Permission" in message
    assert list(tmp_path.iterdir()) == []
