"""`softreach sweep`: the workspace file, its schema, and the grid solved in full."""

import numpy as np
import pytest
import xarray as xr

from pipelines.cli import main
from pipelines.config import default_config, parse_config
from pipelines.errors import UserError
from pipelines.sweep.solve import run_sweep
from rodsim import StabilityTest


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
    assert np.abs(ds.y).max() < 1e-9 * 0.108  # zero to the solver's tolerance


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


@pytest.mark.slow  # starts a Dask cluster of two processes: 9 s
def test_results_do_not_depend_on_the_executor(small_config):
    from distributed import LocalCluster

    from pipelines.config import load_config

    config = load_config(small_config)
    config = config.model_copy(
        update={"execution": config.execution.model_copy(update={"chunk_paths": 2, "workers": 1})}
    )
    inline = run_sweep(config, show_progress=False)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as cluster:
        remote = run_sweep(config, scheduler=cluster.scheduler_address, show_progress=False)
    for name in ("x", "z", "centerline", "iterations", "converged"):
        assert np.array_equal(inline[name].values, remote[name].values)


STANDING = {
    "robot": {"base_direction": [0.0, 0.0, 1.0]},
    "sweep": {"Fe": {"start": 0.0, "stop": 4.5, "step": 0.25}, "Fc": {"values": [0.0, 0.05]}},
    "fem": {"enabled": False},
}


def _standing(chunk_paths: int, workers: int, centerline: bool = True) -> xr.Dataset:
    config = parse_config(
        {**STANDING, "sweep": {**STANDING["sweep"], "centerline": centerline},
         "execution": {"chunk_paths": chunk_paths, "workers": workers}}
    )
    return run_sweep(config, show_progress=False)


@pytest.mark.parametrize("centerline", [True, False])
def test_a_standing_sweep_is_the_same_bits_however_it_was_cut_into_tasks(centerline):
    # past buckling: cases certified by conjugate points, handed to the tangent and to the
    # discrete solver, a critical load located; every variable the same, bit for bit
    reference = _standing(1, 1, centerline)
    assert set(np.unique(reference.stability_test)) == {1, 2, 3}
    for chunk_paths, workers in ((8, 1), (100, 1), (1, 2)):
        other = _standing(chunk_paths, workers, centerline)
        for name in reference.data_vars:
            assert np.array_equal(other[name], reference[name], equal_nan=True), name


def test_a_sweep_without_centrelines_has_the_same_tips_bit_for_bit():
    full, tips = _standing(8, 1), _standing(8, 1, centerline=False)
    assert "centerline" not in tips and "node" not in tips.dims
    for name in tips.data_vars:
        assert np.array_equal(tips[name], full[name], equal_nan=True), name


def test_a_standing_column_is_reported_buckled_and_stable_past_its_critical_load():
    ds = _standing(8, 1)
    critical = float(ds.critical_Fe.sel(Fc=0.0))
    assert 2.9 < critical < 3.0  # P (1 + P/GA - P/EA) = pi^2 EI / 4L^2 gives 2.9398 N
    assert int(ds.critical_kind.sel(Fc=0.0)) == 1
    beyond = ds.sel(Fe=slice(critical, None), Fc=0.0)
    assert (beyond.stable == 1).all()
    assert (np.hypot(beyond.x, beyond.y) > 1e-3).all()  # not the straight, unstable column
    # a small chamber force is an imperfection: no bifurcation, the rod bends to +x early
    assert np.isnan(float(ds.critical_Fe.sel(Fc=0.05)))
    assert float(ds.x.sel(Fe=4.5, Fc=0.05)) > 0.01


def test_the_default_study_is_stable_everywhere_by_its_conjugate_points(default_workspace):
    ds = default_workspace
    assert int(ds.stable.sum()) == ds.stable.size
    # hanging, in tension: det T of the tip-started Jacobi fields is least, 1, at the tip (up
    # to RK4's error in a rotation, 5e-8), so no case needs the tangent
    assert (ds.stability_test == int(StabilityTest.CONJUGATE_POINTS)).all()
    assert float(ds.conjugate_margin.min()) >= 1.0 - 5e-8
    assert np.isnan(ds.stability_margin).all()
    assert np.isnan(ds.critical_Fe).all()


def test_the_tangent_certificate_agrees_with_the_conjugate_points_on_the_default_study(
    default_workspace,
):
    config = parse_config({"solver": {"certificate": "tangent"}})
    ds = run_sweep(config, show_progress=False)
    assert np.array_equal(ds.stable.values, default_workspace.stable.values)
    assert (ds.stability_test == int(StabilityTest.DISCRETE_TANGENT)).all()
    assert np.isnan(ds.conjugate_margin).all()
    # the same states: the certificate decides nothing else
    assert np.array_equal(ds.centerline.values, default_workspace.centerline.values)
    # the unloaded module's lowest mode is torsion: margin pi^2 GJ / (4 EI) = 1.656
    assert float(ds.stability_margin.sel(Fe=0, Fc=0)) == pytest.approx(
        np.pi**2 / 4 * ds.torsion_stiffness / ds.bending_stiffness, rel=1e-3
    )


def test_pressurised_far_past_the_study_the_loaded_robot_escapes_out_of_plane():
    # over-curled (Fc = 56 N, the tip above its lowest point) the planar state under a tip
    # load loses stability to a sideways mode
    config = parse_config(
        {
            "sweep": {
                "Fe": {"start": 0.0, "stop": 5.0, "step": 1.0},
                "Fc": {"values": [10.0, 56.0]},
            },
            "fem": {"enabled": False},
        }
    )
    ds = run_sweep(config, show_progress=False)
    assert np.isnan(float(ds.critical_Fe.sel(Fc=10.0)))
    critical = float(ds.critical_Fe.sel(Fc=56.0))
    assert 0.0 < critical < 5.0
    assert int(ds.critical_kind.sel(Fc=56.0)) == 1
    assert (ds.stable == 1).all()
    # at Fc = 56 N the bent-over robot leaves the x-z plane once it carries more than that
    assert np.abs(ds.y.sel(Fc=56.0).sel(Fe=slice(None, critical))).max() < 1e-12
    assert (np.abs(ds.y.sel(Fc=56.0).sel(Fe=slice(critical, None))) > 1e-3).all()


def test_the_memory_budget_counts_a_tip_per_case_without_centrelines():
    # a million cases at 50 elements: 51 x 3 + 20 float64 a case, 1.39 GB, with centrelines;
    # 3 + 20, 0.18 GB, without
    million = {"Fe": {"start": 0.0, "stop": 6.0, "step": 0.006},
               "Fc": {"start": 0.0, "stop": 10.0, "step": 0.01}}
    with pytest.raises(UserError, match=r"1\.39 GB.*centerline = false"):
        parse_config({"sweep": million, "execution": {"memory_budget": 1e9}})
    parse_config({"sweep": {**million, "centerline": False},
                  "execution": {"memory_budget": 0.19e9}})
    with pytest.raises(UserError, match=r"0\.184 GB"):
        parse_config({"sweep": {**million, "centerline": False},
                      "execution": {"memory_budget": 0.18e9}})
