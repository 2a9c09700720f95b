"""``softreach simulate``: trajectory.nc as docs/CONTRACTS.md describes it, and bad input."""

import json

import numpy as np
import pytest
import xarray as xr

from pipelines.cli import main
from pipelines.config import load_config
from pipelines.files.records import RecordFolder
from pipelines.model import build_rod
from pipelines.simulate import trajectory
from rodsim import Loads, SolverSettings, solve

#: `softreach simulate` compiles the dynamics kernels (minutes cold): the slow tier.
pytestmark = pytest.mark.slow

SMALL = """
[robot]
elements = 8
"""


@pytest.fixture
def small(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path


def test_simulate_writes_a_self_describing_trajectory_and_its_figure(small, tmp_path):
    out = tmp_path / "run"
    code = main(["simulate", str(small), "--Fe", "3", "--Fc", "5", "--t-end", "0.05",
                 "--damping", "1", "--out", str(out)])
    assert code == 0
    with xr.open_dataset(out / "trajectory.nc") as data:
        assert dict(data.sizes) == {"time": data.sizes["time"], "node": 9, "xyz": 3}
        for name in ("x", "y", "z", "kinetic_energy", "potential_energy", "dissipated_energy",
                     "centerline", "step_size", "time"):
            assert {"units", "long_name"} <= set(data[name].attrs), name
        assert data["centerline"].dims == ("time", "node", "xyz")
        assert json.loads(data.attrs["config"])["robot"]["elements"] == 8
        # the default start: the straight robot hanging from the origin, at rest
        assert float(data.time[0]) == 0.0 and float(data.time[-1]) == pytest.approx(0.05)
        assert [float(data[c][0]) for c in "xyz"] == pytest.approx([0.0, 0.0, -0.108])
        assert float(data.kinetic_energy[0]) == 0.0
        assert data.attrs["Fe"] == 3.0 and data.attrs["Fc"] == 5.0
    assert (out / "trajectory_tip.png").stat().st_size > 0
    assert (out / "trajectory_tip.svg").stat().st_size > 0


def test_from_static_without_a_payload_the_robot_stays_in_its_static_shape(small, tmp_path):
    # the start is the discrete solver's equilibrium under Fc alone; with Fe = 0 nothing changes
    out = tmp_path / "run"
    assert main(["simulate", str(small), "--Fe", "0", "--Fc", "5", "--t-end", "0.02",
                 "--from-static", "--out", str(out)]) == 0
    rod = build_rod(load_config(small))
    static = solve(rod, Loads(chamber_forces=([5.0],)), settings=SolverSettings(method="discrete"))
    with xr.open_dataset(out / "trajectory.nc") as data:
        centerline = data["centerline"].values
    assert np.abs(centerline - static.positions).max() <= 1e-9 * 0.108


CASE = ["--Fe", "3", "--Fc", "5", "--t-end", "0.05", "--damping", "0.5"]


def _contents(path) -> xr.Dataset:
    """A trajectory, all but its wall time (exact values: NaN equals NaN, nothing else
    differs by a bit in ``xr.testing.assert_identical``)."""
    with xr.open_dataset(path) as data:
        del data.attrs["wall_time"]
        return data.load()


def _stop_after_saving(monkeypatch, saved: int) -> list:
    """Ctrl-C once ``saved`` segments are kept; the indices kept."""
    kept, save = [], RecordFolder.save

    def save_then_stop(records, index, arrays):
        if len(kept) == saved:
            raise KeyboardInterrupt
        save(records, index, arrays)
        kept.append(index)

    monkeypatch.setattr(RecordFolder, "save", save_then_stop)
    return kept


def test_a_simulation_stopped_after_two_segments_resumes_to_the_uninterrupted_trajectory(
    small, tmp_path, monkeypatch, capsys
):
    assert main(["simulate", str(small), *CASE, "--out", str(tmp_path / "whole")]) == 0
    out = tmp_path / "stopped"
    monkeypatch.setattr(trajectory, "SEGMENT_RECORDS", 40)  # cut where the whole run was not
    kept = _stop_after_saving(monkeypatch, 2)
    assert main(["simulate", str(small), *CASE, "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert kept == [0, 1] and "of the 0.05 s simulated are kept in" in err
    assert "the same command resumes" in err and not (out / "trajectory.nc").exists()
    assert len(list(out.glob(".cache/simulate-*/segment_*.npz"))) == 2
    monkeypatch.undo()
    monkeypatch.setattr(trajectory, "SEGMENT_RECORDS", 40)
    starts, integrate = [], trajectory.integrate
    monkeypatch.setattr(trajectory, "integrate",
                        lambda *a, resume, **k: starts.append(resume) or integrate(
                            *a, resume=resume, **k))
    assert main(["simulate", str(small), *CASE, "--out", str(out)]) == 0
    assert [s.steps for s in starts] == [80]  # from the end of the kept two, 40 steps each
    xr.testing.assert_identical(_contents(out / "trajectory.nc"),
                                _contents(tmp_path / "whole" / "trajectory.nc"))
    assert not list(out.glob(".cache/simulate-*"))  # the kept segments go once written


def test_a_damaged_kept_segment_is_simulated_again(small, tmp_path, monkeypatch):
    assert main(["simulate", str(small), *CASE, "--out", str(tmp_path / "whole")]) == 0
    out = tmp_path / "stopped"
    monkeypatch.setattr(trajectory, "SEGMENT_RECORDS", 40)
    _stop_after_saving(monkeypatch, 3)
    assert main(["simulate", str(small), *CASE, "--out", str(out)]) == 130
    (damaged,) = out.glob(".cache/simulate-*/segment_00001.npz")
    damaged.write_bytes(damaged.read_bytes()[:1000])  # segment 2 follows no longer either
    monkeypatch.undo()
    resumed = []
    load = RecordFolder.load
    monkeypatch.setattr(RecordFolder, "load",
                        lambda records, index: resumed.append(index) or load(records, index))
    assert main(["simulate", str(small), *CASE, "--out", str(out)]) == 0
    assert resumed == [0, 1]  # segment 0 reused, from segment 1 on simulated again
    xr.testing.assert_identical(_contents(out / "trajectory.nc"),
                                _contents(tmp_path / "whole" / "trajectory.nc"))


@pytest.mark.parametrize(
    ("argv", "key"),
    [
        (["--Fe", "1", "--Fc", "1", "--t-end", "0"], "--t-end"),
        (["--Fe", "1", "--Fc", "1", "--t-end", "nan"], "--t-end"),
        (["--Fe", "1", "--Fc", "1", "--damping", "-0.5"], "--damping"),
        (["--Fe", "inf", "--Fc", "1"], "--Fe"),
        (["--Fe", "1", "--Fc", "nan"], "--Fc"),
    ],
)
def test_bad_input_is_one_line_naming_the_key_and_writes_nothing(argv, key, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]
    assert not out.exists()


@pytest.mark.parametrize(
    ("toml", "key"),
    [
        ("[simulate]\nt_end = -1.0\n", "simulate.t_end"),
        ("[simulate]\ntolerance = 0.5\n", "simulate.tolerance"),
        ("[simulate]\nsteps = 10\n", "simulate.steps"),
    ],
)
def test_a_bad_simulate_section_is_refused(toml, key, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(toml)
    out = tmp_path / "run"
    assert main(["simulate", str(path), "--Fe", "1", "--Fc", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]
    assert not out.exists()
