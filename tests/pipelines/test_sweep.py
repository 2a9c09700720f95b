"""`softreach sweep`: the workspace file, its schema, and the grid solved in full."""

import numpy as np
import pytest
import xarray as xr

from pipelines.cli import main
from pipelines.config import default_config, parse_config
from pipelines.sweep import run_sweep


@pytest.fixture(scope="module")
def default_workspace(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    assert main(["sweep", "--out", str(out)]) == 0
    with xr.open_dataset(out / "workspace.nc") as ds:
        return ds.load()


def test_default_sweep_is_the_studys_grid(default_workspace):
    ds = default_workspace
    assert ds.Fe.values.tolist() == [0.5 * k for k in range(13)]
    assert ds.Fc.values.tolist() == [0.5 * k for k in range(21)]


def test_every_case_of_the_default_grid_converges(default_workspace):
    assert int(default_workspace.converged.sum()) == 13 * 21


def test_every_variable_states_its_units(default_workspace):
    for name in ("x", "y", "z", "ux", "uy", "uz", "residual", "centerline"):
        assert default_workspace[name].attrs["units"] in ("m", "N m")
    assert default_workspace.Fe.attrs["units"] == "N"
    assert default_workspace.Fc.attrs["units"] == "N"


def test_workspace_carries_the_resolved_config(default_workspace):
    config = parse_config(__import__("json").loads(default_workspace.attrs["config"]))
    assert config == default_config()


def test_displacement_is_measured_from_the_straight_hanging_tip(default_workspace):
    ds = default_workspace
    assert np.allclose(ds.uz, ds.z + 0.108)
    assert float(ds.ux.sel(Fe=0, Fc=0)) == 0.0
    assert float(ds.uz.sel(Fe=0, Fc=0)) == 0.0


def test_chamber_force_moves_the_tip_to_plus_x_and_y_stays_zero(default_workspace):
    ds = default_workspace
    assert (ds.x.sel(Fe=0).diff("Fc") > 0).all()
    assert np.abs(ds.y).max() < 1e-12


def test_tip_load_lowers_the_tip(default_workspace):
    assert (default_workspace.uz.sel(Fc=0).diff("Fe") < 0).all()


def test_centerline_ends_at_the_tip(default_workspace):
    ds = default_workspace
    assert np.allclose(ds.centerline.isel(node=-1).sel(xyz="z"), ds.z)
    assert np.allclose(ds.centerline.isel(node=0), 0.0)


def test_ten_times_finer_grid_converges_everywhere():
    config = parse_config(
        {
            "sweep": {
                "Fe": {"start": 0, "stop": 6, "step": 0.05},
                "Fc": {"start": 0, "stop": 10, "step": 0.05},
            },
            "execution": {"workers": 1},
        }
    )
    ds = run_sweep(config, show_progress=False)
    assert ds.converged.shape == (121, 201)
    assert int(ds.converged.sum()) == 121 * 201


def test_results_do_not_depend_on_the_executor(small_config):
    from distributed import LocalCluster

    from pipelines.config import load_config

    config = load_config(small_config)
    config = config.model_copy(
        update={"execution": config.execution.model_copy(update={"chunk_rows": 2, "workers": 1})}
    )
    inline = run_sweep(config, show_progress=False)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        remote = run_sweep(config, scheduler=cluster.scheduler_address, show_progress=False)
    for name in ("x", "z", "centerline", "iterations", "converged"):
        assert np.array_equal(inline[name].values, remote[name].values)
