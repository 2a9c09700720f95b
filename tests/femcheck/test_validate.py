"""Specification of the validate stage (pipelines.validate.stage) on a short, coarse module.

The module is 50 mm long with one link and one ring per span, meshed at 5 mm, under small loads
(Fe <= 0.2 N, Fc <= 0.3 N) so that every point converges in a few Newton iterations.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import meshio
import numpy as np
import pytest
import xarray as xr

import femcheck.mesh
import femcheck.point
from pipelines.config import default_config, parse_config
from pipelines.errors import UserError
from pipelines.files.keys import stage_key
from pipelines.files.meshcache import mesh_cache_dir, user_cache_dir
from pipelines.model import build_rod
from pipelines.stages import validate_stage
from pipelines.sweep.solve import run_sweep
from pipelines.validate.module import fem_geometry, fem_material
from pipelines.validate.points import (
    chamber_pressures_at,
    grid_axes,
    half_model_applies,
    solve_chains,
    solve_order,
    validation_points,
)
from pipelines.validate.rods import rod_tips

CONTRACT_VARS = [
    "Fe", "Fc", "pressure", "fem_x", "fem_y", "fem_z", "fem_ux", "fem_uy", "fem_uz", "rod_x",
    "rod_y", "rod_z", "rod_ux", "rod_uy", "rod_uz", "diff_x", "diff_y", "diff_z", "tip_error",
    "tip_error_percent_length", "dofs", "newton_iterations", "load_steps", "wall_time",
    "converged", "load_fraction", "reason", "chamber_force_carried", "chamber_volume_ratio",
]


def small_config(cache_dir=None, **fem):
    """The coarse module; its meshes cached in ``cache_dir``, default the user cache dir."""
    cache_dir = user_cache_dir() / "meshes" if cache_dir is None else cache_dir
    return parse_config({
        "robot": {"length": 0.05, "elements": 10},
        "sweep": {"Fe": {"values": [0.0, 0.2]}, "Fc": {"values": [0.0, 0.3]}},
        "execution": {"workers": 1},
        "fit": {"order": 1},
        "fem": {"mesh_size": 0.005, "links": {"positions": [0.5]}, "rings": {"per_gap": 1},
                "cache_dir": str(cache_dir), **fem},
    })


@pytest.fixture(scope="module", autouse=True)
def user_cache(tmp_path_factory):
    """A user cache dir of this module's own ($XDG_CACHE_HOME), shared by its runs."""
    with pytest.MonkeyPatch.context() as patch:
        home = tmp_path_factory.mktemp("xdg")
        patch.setenv("XDG_CACHE_HOME", str(home))
        yield home / "softreach"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    config = small_config(folder / "meshes")
    run_sweep(config, show_progress=False).to_netcdf(folder / "workspace.nc")
    return folder


NO_IDENTIFICATION = {"enabled": False, "load_fraction": 0.01}


@pytest.fixture(scope="module")
def validation(run_dir):
    config = small_config(identify=NO_IDENTIFICATION)
    path = validate_stage(config, run_dir, workspace=run_dir / "workspace.nc")
    with xr.open_dataset(path) as dataset:
        return dataset.load()


@pytest.fixture(scope="module")
def identified_validation(run_dir, tmp_path_factory):
    """The same validation with the FEM-identified rod (four more FEM solves)."""
    out = tmp_path_factory.mktemp("identified")
    path = validate_stage(small_config(), out, workspace=run_dir / "workspace.nc")
    with xr.open_dataset(path) as dataset:
        return dataset.load()


def test_validation_file_carries_the_contract_variables_with_units(validation):
    for name in CONTRACT_VARS:
        assert validation[name].dims == ("point",)
        assert {"units", "long_name"} <= set(validation[name].attrs)
    assert {"config", "softreach_version", "mesh_size", "vtu_files", "linear_solver",
            "chamber_force_definition"} <= set(validation.attrs)
    # unset refinements record the size used there: the mesh size
    assert validation.attrs["chamber_mesh_size"] == validation.attrs["corner_mesh_size"] == 0.005


def test_default_points_are_the_grid_corners_and_every_one_reaches_full_load(validation):
    corners = {(fe, fc) for fe in (0.0, 0.2) for fc in (0.0, 0.3)}
    assert set(zip(validation.Fe.values, validation.Fc.values, strict=True)) == corners
    np.testing.assert_array_equal(validation.converged.values, 1)
    np.testing.assert_array_equal(validation.load_fraction.values, 1.0)
    assert all(reason == "" for reason in validation.reason.values)


def test_unloaded_fem_and_rod_tips_sit_at_the_tip_face_centre(validation):
    unloaded = validation.where((validation.Fe == 0) & (validation.Fc == 0), drop=True)
    for source in ("fem", "rod"):
        tip = [float(unloaded[f"{source}_{axis}"][0]) for axis in "xyz"]
        np.testing.assert_allclose(tip, [0.0, 0.0, -0.05], atol=1e-12)
    assert float(unloaded.tip_error[0]) == pytest.approx(0.0, abs=1e-12)


def test_the_unloaded_point_is_unstretched(validation):
    unloaded = validation.where((validation.Fe == 0) & (validation.Fc == 0), drop=True)
    assert float(unloaded.max_principal_stretch[0]) == pytest.approx(1.0, abs=1e-9)


def test_tip_error_is_the_distance_between_fem_and_rod_displacements(validation):
    du = np.array([validation[f"fem_u{a}"] - validation[f"rod_u{a}"] for a in "xyz"])
    np.testing.assert_allclose(validation.tip_error, np.linalg.norm(du, axis=0), rtol=1e-12)
    np.testing.assert_allclose(validation.tip_error_percent_length,
                               100 * validation.tip_error / 0.05, rtol=1e-12)


def test_differences_are_fem_minus_rod_positions(validation):
    for axis in "xyz":
        np.testing.assert_allclose(validation[f"diff_{axis}"],
                                   validation[f"fem_{axis}"] - validation[f"rod_{axis}"])


def test_pressure_is_chamber_force_over_bore_area(validation):
    np.testing.assert_allclose(validation.pressure, validation.Fc / (math.pi * 0.004**2))


def test_chamber_pressure_bends_both_models_toward_plus_x(validation):
    actuated = validation.where(validation.Fc > 0, drop=True)
    assert np.all(actuated.fem_ux > 0) and np.all(actuated.rod_ux > 0)


def test_each_point_has_a_deformed_mesh_with_displacement(validation, run_dir):
    files = json.loads(validation.attrs["vtu_files"])
    assert len(files) == validation.sizes["point"]
    mesh = meshio.read(run_dir / files[-1])
    assert {"displacement"} <= set(mesh.point_data)
    assert {"max_principal_stretch", "von_mises"} <= set(mesh.cell_data)


def test_the_portable_solver_forced_by_the_config_gives_the_same_validation(
        validation, run_dir, tmp_path):
    # SuperLU and PARDISO solve the same Newton systems: the converged states differ only by
    # the Newton tolerance (1e-8 of the load), far below 1e-9 m on these 0.05 m tips
    # (and equilibria do not depend on the path that reached them)
    config = small_config(linear_solver="superlu", points=[[0.2, 0.3]], write_vtu=False,
                          identify=NO_IDENTIFICATION)
    path = validate_stage(config, tmp_path, workspace=run_dir / "workspace.nc")
    same = validation.where((validation.Fe == 0.2) & (validation.Fc == 0.3), drop=True)
    with xr.open_dataset(path) as forced:
        assert forced.attrs["linear_solver"] == "superlu"
        assert validation.attrs["linear_solver"] in ("pardiso", "superlu")
        for axis in "xyz":
            np.testing.assert_allclose(forced[f"fem_u{axis}"], same[f"fem_u{axis}"],
                                       rtol=0, atol=1e-9)


def test_fc_has_one_meaning_and_the_chamber_s_real_push_is_reported(validation):
    # Fc = p pi r_i^2 on both sides; the pressure on the dilated bore's end face pushes more
    assert "p * pi * r_i^2" in validation.attrs["chamber_force_definition"]
    actuated = validation.where(validation.Fc > 0, drop=True)
    assert np.all(actuated.chamber_volume_ratio > 1.0)
    # at 6 kPa (0.04 mu) the end face, held by its cap, barely dilates: the push is Fc to 1 %
    np.testing.assert_allclose(actuated.chamber_force_carried, actuated.Fc, rtol=1e-2)
    idle = validation.where(validation.Fc == 0, drop=True)
    np.testing.assert_allclose(idle.chamber_force_carried, 0.0, atol=1e-12)


def test_a_failing_point_is_recorded_with_its_reason_and_the_others_finish(
        run_dir, tmp_path, monkeypatch):
    config = small_config(points=[[0.2, 0.0], [0.2, 0.3], [0.0, 0.3]],
                          identify=NO_IDENTIFICATION)
    solve = femcheck.point.solve_point

    def failing_at_full_pressure(*, chamber_pressures, tip_force, **kwargs):
        if chamber_pressures and tip_force[2] != 0:
            raise RuntimeError("Newton diverged (test)")
        return solve(chamber_pressures=chamber_pressures, tip_force=tip_force, **kwargs)

    monkeypatch.setattr(femcheck.point, "solve_point", failing_at_full_pressure)
    path = validate_stage(config, tmp_path, workspace=run_dir / "workspace.nc")
    with xr.open_dataset(path) as result:
        np.testing.assert_array_equal(result.converged.values, [1, 0, 1])
        assert "Newton diverged (test)" in str(result.reason.values[1])
        assert np.isnan(result.fem_ux.values[1]) and np.isfinite(result.fem_ux.values[[0, 2]]).all()


def test_a_ring_wider_than_its_gap_is_rejected_before_meshing(run_dir, tmp_path, monkeypatch):
    def no_gmsh(*args, **kwargs):
        raise AssertionError("gmsh called before validation")

    monkeypatch.setattr(femcheck.mesh.gmsh, "initialize", no_gmsh)
    config = small_config(rings={"per_gap": 1, "width": 0.03})
    with pytest.raises(UserError, match=r"^fem\.rings\.width = 0\.03: .*gap between links"):
        validate_stage(config, tmp_path, workspace=run_dir / "workspace.nc")
    assert not (tmp_path / "validation.nc").exists()


def test_a_workspace_of_another_robot_is_refused(run_dir, tmp_path):
    config = parse_config({**json.loads(small_config().to_json()),
                           "robot": {"length": 0.06, "elements": 10}})
    with pytest.raises(UserError, match="^workspace.nc"):
        validate_stage(config, tmp_path, workspace=run_dir / "workspace.nc")


def test_loads_the_fem_does_not_model_are_refused(run_dir, tmp_path):
    data = json.loads(small_config().to_json())
    data["load"]["tip_moment"] = [0.0, 0.01, 0.0]
    with pytest.raises(UserError, match=r"^load\.tip_moment"):
        validate_stage(parse_config(data), tmp_path, workspace=run_dir / "workspace.nc")


def test_off_grid_points_take_the_rod_solution_at_that_load(run_dir):
    config = small_config()
    with xr.open_dataset(run_dir / "workspace.nc") as workspace:
        (tip,) = rod_tips(config, workspace.load(), np.array([[0.1, 0.15]]))
    single = parse_config({**json.loads(config.to_json()),
                           "sweep": {"Fe": {"values": [0.1]}, "Fc": {"values": [0.15]}}})
    swept = run_sweep(single, show_progress=False).isel(Fe=0, Fc=0)
    np.testing.assert_allclose(tip.position, [float(swept[a]) for a in "xyz"], rtol=1e-12)


def test_default_points_of_the_study_are_its_corners_and_centre():
    np.testing.assert_array_equal(validation_points(default_config()),
                                  [[0, 0], [6, 0], [0, 10], [6, 10], [3, 5]])


def test_points_are_solved_from_the_smallest_load_outward():
    points = np.array([[6.0, 10.0], [0.0, 0.0], [3.0, 5.0]])
    assert solve_order(points) == [1, 2, 0]


def test_half_model_is_chosen_when_every_load_lies_in_the_x_z_plane():
    config = default_config()
    points = validation_points(config)
    assert half_model_applies(config, points)
    sideways = parse_config({**json.loads(config.to_json()),
                             "load": {"direction": list(np.array([0.0, 0.3, -1.0])
                                                        / math.hypot(0.3, 1.0))}})
    assert not half_model_applies(sideways, points)


def test_yeoh_silicone_keeps_the_small_strain_shear_modulus_of_the_config():
    config = parse_config({"fem": {"material_model": "yeoh"}})
    silicone = fem_material(config, fem_geometry(config))
    youngs, poisson = config.robot.material.youngs_modulus, config.robot.material.poisson_ratio
    assert 2 * silicone.default.C10 == pytest.approx(youngs / (2 * (1 + poisson)))
    assert silicone.default.C20 == pytest.approx(0.18 * silicone.default.C10)


def test_links_get_their_own_law_only_when_given_a_modulus():
    default = parse_config({})
    stiff = parse_config({"fem": {"links": {"youngs_modulus": 2.0e9}}})
    for config, has_links in ((default, False), (stiff, True)):
        materials = fem_material(config, fem_geometry(config))
        assert ("links" in materials.by_subdomain) == has_links
    links = fem_material(
        stiff, fem_geometry(stiff)).by_subdomain["links"]
    assert 2 * links.C10 == pytest.approx(2.0e9 / (2 * 1.35))


def test_hoop_fibres_come_from_the_config_and_zero_switches_them_off():
    default = default_config()
    materials = fem_material(default, fem_geometry(default))
    assert materials.reinforcement.modulus == default.fem.hoop_modulus == 2.0e7
    rings_only = parse_config({"fem": {"hoop_modulus": 0.0}})
    materials = fem_material(rings_only,
                                                fem_geometry(rings_only))
    assert materials.reinforcement is None


def test_chamber_1_sits_on_minus_x_and_the_chambers_follow_the_rod_s_d2():
    # the default robot hangs along -z with d1 = +x, d2 = -y; rodsim puts chamber k at angle
    # pi + 2 pi (k - 1) / 3 in (d1, d2), so in the lab chamber 2 is on +y and chamber 3 on -y
    config = default_config()
    d1, d2, _ = build_rod(config).base_directors
    np.testing.assert_allclose(d1, [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(d2, [0, -1, 0], atol=1e-15)
    a = config.robot.chambers.offset
    expected = [[-a, 0.0], [a / 2, a * math.sqrt(3) / 2], [a / 2, -a * math.sqrt(3) / 2]]
    geometry = fem_geometry(config)
    np.testing.assert_allclose(geometry.chamber_centres, expected, atol=1e-15)


def test_chamber_pressures_are_the_rod_s_chamber_force_over_the_bore_area():
    config = default_config()
    pressures = chamber_pressures_at(config, 10.0)
    np.testing.assert_allclose(pressures, [10.0 / (math.pi * 0.004**2), 0.0, 0.0], rtol=1e-14)


def test_the_mesh_cache_lives_in_the_run_folder_unless_configured(run_dir, tmp_path):
    config = parse_config({**json.loads(small_config().to_json())})
    data = json.loads(config.to_json())
    data["fem"]["cache_dir"] = None
    data["fem"]["points"] = [[0.0, 0.0]]
    data["fem"]["write_vtu"] = False
    data["fem"]["identify"]["enabled"] = False
    validate_stage(parse_config(data), tmp_path, workspace=run_dir / "workspace.nc")
    assert [p.suffix for p in (tmp_path / ".cache" / "meshes").iterdir()] == [".npz"]


def test_quick_runs_mesh_at_5_mm_or_coarser():
    assert parse_config({"fem": {"mesh_size": 0.002}}).fem.quick().mesh_size == 0.005
    assert parse_config({"fem": {"mesh_size": 0.008}}).fem.quick().mesh_size == 0.008


@pytest.mark.parametrize("where", ["beside", "dotdot", "absolute"])
def test_a_mesh_cache_outside_the_run_folder_and_the_user_cache_is_refused(
        run_dir, tmp_path, monkeypatch, where):
    def no_gmsh(*args, **kwargs):
        raise AssertionError("gmsh called for a refused cache dir")

    monkeypatch.setattr(femcheck.mesh.gmsh, "initialize", no_gmsh)
    out = tmp_path / "run"
    out.mkdir()
    cache = {"beside": tmp_path / "elsewhere", "dotdot": out / ".." / "elsewhere",
             "absolute": Path("/var/tmp/softreach-meshes")}[where]
    config = small_config(cache)
    with pytest.raises(UserError, match=r"^fem\.cache_dir = .*inside the run folder"):
        validate_stage(config, out, workspace=run_dir / "workspace.nc")
    assert not cache.exists() and not (out / "validation.nc").exists()


def test_the_mesh_cache_may_live_in_the_run_folder_or_the_user_cache(tmp_path, user_cache):
    run = tmp_path / "run"
    assert mesh_cache_dir(run / "meshes", run) == (run / "meshes").resolve()
    assert mesh_cache_dir(user_cache / "m", run) == (user_cache / "m").resolve()
    assert mesh_cache_dir(None, run) == run / ".cache" / "meshes"


def test_a_symbolic_link_out_of_the_run_folder_is_no_way_out(tmp_path):
    run, outside = tmp_path / "run", tmp_path / "outside"
    run.mkdir()
    outside.mkdir()
    (run / "meshes").symlink_to(outside)
    with pytest.raises(UserError, match=r"^fem\.cache_dir"):
        mesh_cache_dir(run / "meshes", run)


def test_the_validation_key_changes_with_what_decides_the_points_only():
    config = small_config()
    data = json.loads(config.to_json())
    same = parse_config({**data, "title": "other", "execution": {"workers": 2}})
    finer = parse_config({**data, "fem": {**data["fem"], "mesh_size": 0.004}})
    heavier = parse_config({**data, "load": {**data["load"], "direction": [0.0, 0.0, 1.0]}})
    assert stage_key("validate", same) == stage_key("validate", config)
    assert len({stage_key("validate", c) for c in (config, finer, heavier)}) == 3


@pytest.mark.slow
def test_the_identified_rod_is_written_with_its_values_units_and_probes(identified_validation):
    validation = identified_validation
    identified = json.loads(validation.attrs["identified_rod"])
    assert {name: value["units"] for name, value in identified.items()} == {
        "axial": "N", "bending": "N m^2", "shear": "N", "bending_gain": "1", "axial_gain": "1"}
    assert validation.attrs["identification_failure"] == ""
    assert validation["identified_tip_error_percent_length"].attrs["units"] == "%"
    probes = json.loads(validation.attrs["identification_probes"])
    # 1 % of the sweep's largest Fe (0.2 N) and Fc (0.3 N): none is a validation point
    assert probes["lateral"]["value"] == pytest.approx(0.002)
    assert probes["chamber"]["value"] == pytest.approx(0.003)


@pytest.mark.slow
def test_the_identified_rod_reproduces_the_fem_s_small_load_responses(identified_validation):
    assert identified_validation.attrs["identification_response_mismatch"] < 1e-8


@pytest.mark.slow
def test_the_identified_rod_stretches_as_the_fem_under_a_pure_tip_load(identified_validation):
    validation = identified_validation
    # the axial probe is the same load 100 x smaller; the response is linear to the strain
    # (Fe / EA ~ 1e-3 here), so the identified rod must hold the FEM's stretch to 1 %
    at = validation.sel(point=int(np.flatnonzero((validation.Fe.values > 0)
                                                 & (validation.Fc.values == 0))[0]))
    assert float(at.identified_rod_uz) == pytest.approx(float(at.fem_uz), rel=0.01)
    assert float(at.identified_tip_error) < 0.01 * abs(float(at.fem_uz))


@pytest.mark.slow
def test_the_gain_law_rod_meets_the_fem_at_its_node_and_is_the_identified_rod_at_fc_0(
        identified_validation):
    validation = identified_validation
    assert validation.attrs["gain_law_failure"] == ""
    law = json.loads(validation.attrs["gain_law"])
    fe, fc = validation.Fe.values, validation.Fc.values
    node = (fe == 0) & (fc > 0)  # (0, 0.3) N: the one point with a chamber force alone
    assert validation.gain_law_node.values.astype(bool).tolist() == node.tolist()
    assert law["chamber_force"]["value"] == [0.0, 0.3]
    # the node's gains put the rod's tip on the FEM's, to the fit's 1e-9 L per component
    assert float(validation.gain_law_tip_error_percent_length[node][0]) < 2e-7
    # at Fc = 0 the law's gains are the small-load ones: the identified rod itself
    unloaded = fc == 0
    np.testing.assert_array_equal(validation.gain_law_tip_error.values[unloaded],
                                  validation.identified_tip_error.values[unloaded])
    assert validation.gain_law_bending_gain.values[unloaded][0] == pytest.approx(
        json.loads(validation.attrs["identified_rod"])["bending_gain"]["value"], rel=1e-15)


def test_a_grid_stride_takes_every_ith_value_and_always_the_last():
    config = parse_config({"fem": {"points": {"stride": [4, 5]}}})  # Fe 0..6 / 0.5, Fc 0..10
    fe, fc = grid_axes(config)
    np.testing.assert_allclose(fe, [0.0, 2.0, 4.0, 6.0])
    np.testing.assert_allclose(fc, [0.0, 2.5, 5.0, 7.5, 10.0])
    fe, _ = grid_axes(parse_config({"fem": {"points": {"stride": [5, 1]}}}))
    np.testing.assert_allclose(fe, [0.0, 2.5, 5.0, 6.0])
    assert validation_points(parse_config({"fem": {"points": "grid"}})).shape == (13 * 21, 2)


def test_a_map_is_solved_along_a_snake_cut_into_contiguous_chains():
    config = parse_config({"fem": {"points": {"stride": [4, 5], "chains": 3}}})
    points = validation_points(config)
    chains = solve_chains(config, points)
    assert len(chains) == 3
    assert sorted(k for chain in chains for k in chain) == list(range(len(points)))
    steps = np.array([4 * 0.5, 5 * 0.5])
    for chain in chains:
        for a, b in zip(chain, chain[1:], strict=False):
            # each point is one grid step from the previous one along one axis
            moved = np.abs(points[b] - points[a]) / steps
            assert sorted(moved.round(9).tolist()) == [0.0, 1.0]


@pytest.mark.slow
def test_chains_solved_as_separate_tasks_give_the_tips_of_one_path(validation, run_dir,
                                                                    tmp_path):
    # equilibria do not depend on the path that reached them: two chains, each from zero
    # load, end where the one warm-started path did, to the Newton tolerance (1e-8 of the load)
    config = small_config(points={"stride": [1, 1], "chains": 2}, write_vtu=False,
                          identify=NO_IDENTIFICATION)
    path = validate_stage(config, tmp_path, workspace=run_dir / "workspace.nc")
    with xr.open_dataset(path) as mapped:
        assert mapped.attrs["fem_chains"] == 2
        assert mapped.attrs["grid_shape"].tolist() == [2, 2]
        for fe, fc, ux, uz in zip(mapped.Fe.values, mapped.Fc.values, mapped.fem_ux.values,
                                  mapped.fem_uz.values, strict=True):
            same = validation.where((validation.Fe == fe) & (validation.Fc == fc), drop=True)
            np.testing.assert_allclose([ux, uz], [same.fem_ux.values[0], same.fem_uz.values[0]],
                                       rtol=0, atol=1e-9)


@pytest.mark.slow
def test_bands_spread_the_tip_error_over_the_uncertain_inputs(validation, run_dir, tmp_path):
    config = small_config(points=[[0.2, 0.3]], write_vtu=False,
                          identify={"enabled": False, "load_fraction": 0.01},
                          bands={"enabled": True, "design": "one-at-a-time",
                                 "inputs": {"fem.hoop_modulus": [1e7, 5e7]}, "mesh_sizes": []})
    path = validate_stage(config, tmp_path, workspace=run_dir / "workspace.nc")
    with xr.open_dataset(path) as banded:
        assert banded.variant.values.tolist() == ["fem.hoop_modulus=1e+07",
                                                  "fem.hoop_modulus=5e+07"]
        assert banded.band_converged.values.all()
        nominal = banded.tip_error_percent_length.values
        band = banded.band_tip_error_percent_length.values
        np.testing.assert_allclose(banded.tip_error_percent_length_low, band.min(axis=0).clip(
            max=nominal))
        np.testing.assert_allclose(banded.tip_error_percent_length_high, band.max(axis=0).clip(
            min=nominal))
        # the hoop fibres change the FEM: each variant's tip differs from the nominal one
        assert np.all(np.abs(banded.band_fem_ux.values - banded.fem_ux.values) > 1e-9)


@pytest.mark.slow
def test_each_band_variant_fits_its_own_gain_law(run_dir, tmp_path):
    config = small_config(points=[[0.0, 0.3], [0.2, 0.3]], write_vtu=False,
                          bands={"enabled": True, "design": "one-at-a-time",
                                 "inputs": {"fem.hoop_modulus": [1e7, 5e7]}, "mesh_sizes": []})
    path = validate_stage(config, tmp_path, workspace=run_dir / "workspace.nc")
    with xr.open_dataset(path) as banded:
        band = banded.band_gain_law_tip_error_percent_length.values  # (variant, point)
        # (0, 0.3) N is every variant's node: matched to the fit's 1e-9 L by its own law
        assert band.shape == (2, 2) and np.all(band[:, 0] < 2e-7)
        assert np.all(np.isfinite(band[:, 1])) and np.all(band[:, 1] > 1e-6)
        nominal = float(banded.gain_law_tip_error_percent_length.values[1])
        assert banded.gain_law_tip_error_percent_length_high.values[1] == max(
            nominal, band[:, 1].max())


def test_a_points_value_of_another_kind_is_refused_in_one_line():
    with pytest.raises(UserError, match=r"fem.points = 'gird': .*\"grid\", \{ stride"):
        parse_config({"fem": {"points": "gird"}})
