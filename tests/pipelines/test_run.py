"""`softreach run`: all stages into one folder, each rerun only when its inputs changed."""

import json

import pytest

from pipelines.cli import main
from pipelines.config import load_config
from pipelines.run import run_all


def _stage_times(out):
    return {
        p.name: p.stat().st_mtime_ns
        for p in (out / "workspace.nc", out / "fit.json", out / "report" / "index.html")
    }


@pytest.mark.slow  # a whole run with the FEM and the report, twice (15 s)
def test_run_writes_every_stage_and_reruns_nothing_when_nothing_changed(
    tmp_path, small_config, capsys
):
    out = tmp_path / "run"
    assert main(["run", str(small_config), "--out", str(out)]) == 0
    first = _stage_times(out)
    capsys.readouterr()
    assert main(["run", str(small_config), "--out", str(out)]) == 0
    # the stage record found every stage's key and outputs unchanged: no stage ran
    said = capsys.readouterr().out.splitlines()
    for stage in ("sweep", "fit", "report"):
        assert f"{stage} stage: up to date (inputs unchanged, outputs verified)" in said
    assert not [line for line in said if "stage: done in" in line or "reruns" in line]
    assert _stage_times(out) == first


@pytest.mark.slow  # two whole runs (25 s)
def test_changing_only_the_fit_order_reruns_fit_and_report_only(tmp_path, small_config):
    out = tmp_path / "run"
    run_all(load_config(small_config), out)
    first = _stage_times(out)
    changed = tmp_path / "order2.toml"
    changed.write_text(small_config.read_text() + "\n[fit]\norder = 2\n")
    run_all(load_config(changed), out)
    second = _stage_times(out)
    assert second["workspace.nc"] == first["workspace.nc"]
    assert second["fit.json"] != first["fit.json"]
    assert second["index.html"] != first["index.html"]
    assert json.loads((out / "fit.json").read_text())["outputs"]["ux"]["order"] == 2


@pytest.mark.slow  # a whole run with a failing stage (11 s)
def test_a_failed_stage_leaves_no_result_file_and_keeps_earlier_ones(tmp_path, small_config):
    out = tmp_path / "run"
    run_all(load_config(small_config), out)
    (out / "fit.json").unlink()
    bad = tmp_path / "bad.toml"
    # order 12 has 91 terms: more than the 5 x 11 = 55 points of the grid
    bad.write_text(small_config.read_text() + "\n[fit]\norder = 12\nmax_order = 12\n")
    assert main(["run", str(bad), "--out", str(out)]) == 2
    assert (out / "workspace.nc").exists()
    assert not (out / "fit.json").exists()
    assert not list(out.glob(".*.part"))


def test_quick_run_coarsens_the_grid_the_rod_and_the_fem_mesh():
    from pipelines.config import default_config
    from pipelines.run import quick_config

    config = default_config()
    quick = quick_config(config)
    assert quick.sweep.Fe.step == 2 * config.sweep.Fe.step
    assert quick.sweep.Fc.step == 2 * config.sweep.Fc.step
    assert quick.robot.elements == 20
    assert quick.fem.mesh_size >= 0.005 > config.fem.mesh_size
    assert quick.fem.enabled == config.fem.enabled
