"""Studies over any axes: robot axes, more chambers, pressures and load angles in one sweep."""

import math

import numpy as np
import pytest

from pipelines.config import parse_config
from pipelines.fit.groups import fit_study, group_fits
from pipelines.fit.workspace import fit_workspace
from pipelines.sweep.solve import run_sweep

GRID = {"Fe": {"values": [0.0, 1.0, 2.0, 3.0]}, "Fc": {"values": [0.0, 2.5, 5.0, 7.5, 10.0]}}
ROBOT = {"elements": 12}
LENGTHS = [0.06, 0.108, 0.15]


def _sweep(sweep: dict, robot: dict | None = None, **sections) -> object:
    config = parse_config({"robot": {**ROBOT, **(robot or {})}, "sweep": sweep, **sections})
    return run_sweep(config, show_progress=False)


@pytest.fixture(scope="module")
def length_study():
    return _sweep({**GRID, "robot.length": {"values": LENGTHS}})


def test_a_robot_axis_is_one_dim_after_the_load_and_chamber_axes(length_study):
    assert length_study["x"].dims == ("Fe", "Fc", "robot.length")
    assert length_study["centerline"].dims == ("Fe", "Fc", "robot.length", "node", "xyz")
    assert length_study["critical_Fe"].dims == ("Fc", "robot.length")
    assert length_study["robot.length"].attrs["units"] == "m"
    assert length_study["length"].values.tolist() == LENGTHS


def test_a_robot_axis_sweep_equals_the_separate_runs_for_each_value(length_study):
    for length in LENGTHS:
        alone = _sweep(GRID, {"length": length})
        both = length_study.sel({"robot.length": length})
        for name in ("centerline", "ux", "uz"):
            assert float(np.abs(both[name] - alone[name]).max()) <= 1e-12
        assert (both["status"] == alone["status"]).all()


def test_results_do_not_depend_on_how_the_chamber_grid_is_cut_into_tasks():
    sweep = {"Fe": {"values": [0.0, 2.0]}, "Fc": {"values": [0.0, 5.0, 10.0]},
             "Fc2": {"values": [0.0, 4.0, 8.0]}}
    whole = _sweep(sweep, execution={"chunk_paths": 9})
    cut = _sweep(sweep, execution={"chunk_paths": 2})
    for name in ("centerline", "status", "stability_margin", "critical_Fe"):
        assert np.array_equal(whole[name].values, cut[name].values, equal_nan=True)


def test_a_pressure_axis_is_the_force_axis_over_the_bore_area():
    forces = _sweep(GRID)
    area = float(forces.attrs["chamber_area"])
    pressures = _sweep({"Fe": GRID["Fe"], "pressure1": {"values": [f / area for f in
                                                                     GRID["Fc"]["values"]]}})
    assert pressures["x"].dims == ("Fe", "pressure1")
    assert np.allclose(pressures["force1"].values, GRID["Fc"]["values"], rtol=1e-15)
    # the same loads up to the rounding of F / A * A: equal tips well within 1e-9 L
    assert float(np.abs(pressures["x"].values - forces["x"].values).max()) <= 1e-9 * 0.108


def test_a_load_angle_of_zero_is_the_default_tip_load_along_minus_z():
    angled = _sweep({**GRID, "load.angle": {"values": [0.0]}})
    plain = _sweep(GRID)
    assert float(np.abs(angled["x"].isel({"load.angle": 0}) - plain["x"]).max()) <= 1e-15


def test_a_sideways_tip_load_bends_the_straight_rod_as_a_timoshenko_cantilever():
    # P perpendicular to the unactuated rod: delta = P L^3 / (3 EI) + P L / (k G A) at small
    # load; the geometric correction is O((P L^2 / EI)^2) ~ 1e-4 relative at P = 0.01 N
    study = _sweep({"Fe": {"values": [0.0, 0.01]}, "Fc": {"values": [0.0]},
                    "load.angle": {"values": [90.0]}})
    load, length = 0.01, float(study.attrs["length"])
    ei, ga = float(study.attrs["bending_stiffness"]), float(study.attrs["shear_stiffness"])
    expected = load * length**3 / (3 * ei) + load * length / ga
    ux = float(study["ux"].sel(Fe=0.01, Fc=0.0).isel({"load.angle": 0}))
    assert ux == pytest.approx(expected, rel=1e-3)


def test_a_study_is_fitted_per_robot_as_the_separate_runs_are(length_study):
    fit = fit_study(length_study, order=3, max_order=3)
    assert fit["groups"]["dims"] == ["robot.length"]
    for at, group in group_fits(fit):
        alone = fit_workspace(length_study.sel(at), order=3, max_order=3)
        for name in ("ux", "uz"):
            ours, theirs = group["outputs"][name], alone["outputs"][name]
            assert ours["coefficients"] == theirs["coefficients"]
            assert ours["linear_share"] == theirs["linear_share"]


def test_the_linear_share_of_a_plane_is_one_and_of_a_bowl_is_zero():
    fe, fc = np.meshgrid(np.arange(5.0), np.arange(6.0), indexing="ij")
    import xarray as xr

    ds = xr.Dataset(
        {"ux": (("Fe", "Fc"), 1e-3 * fe - 2e-3 * fc), "uz": (("Fe", "Fc"), (fe - 2.0) ** 2)},
        coords={"Fe": np.arange(5.0), "Fc": np.arange(6.0)},
    )
    outputs = fit_study(ds, order=2)["outputs"]
    assert outputs["ux"]["linear_share"] == pytest.approx(1.0, abs=1e-12)
    assert outputs["uz"]["linear_share"] == pytest.approx(0.0, abs=1e-9)
    assert not math.isnan(outputs["uz"]["linear_share"])


def test_a_three_chamber_run_writes_its_reachable_volume_and_its_page(tmp_path):
    from pipelines.cli import main

    config = tmp_path / "three.toml"
    config.write_text(
        '[robot]\nactuation = "moment+axial"\nelements = 8\n'
        "[sweep]\nFe = { values = [0.0, 2.0] }\n"
        + "".join(f"Fc{k} = {{ values = [0.0, 5.0, 10.0] }}\n" for k in (1, 2, 3))
        + '[fit]\ninputs = ["Fc1", "Fc2"]\norder = 1\nmax_order = 1\n[fem]\nenabled = false\n'
    )
    assert main(["run", str(config), "--out", str(tmp_path / "run")]) == 0
    import json

    reach = json.loads((tmp_path / "run" / "reach3d.json").read_text())
    first, loaded = reach["loads"]
    assert first["valid"] and loaded["valid"]
    # a tip load pulls the tip back towards the axis: the reachable volume shrinks
    assert 0.0 < loaded["volume"] < first["volume"]
    assert "cm³" in (tmp_path / "run" / "report" / "index.html").read_text()


ARM = {"gravity": [0.0, 0.0, -9.81],
       "modules": [{"length": 0.1, "elements": 10}, {"length": 0.1, "elements": 10}],
       "actuators": [{"name": "p1", "module": 1, "chamber": 1, "unit": "mbar"},
                     {"name": "T", "module": 2, "kind": "tendon", "unit": "N",
                      "angle": 90.0, "offset": [0.008]}]}
ARM_SWEEP = {"Fe": {"values": [0.0, 0.2]}, "p1": {"values": [0.0, 150.0, 300.0]},
             "T": {"values": [0.0, 0.5]}}


def test_an_actuator_axis_is_in_si_and_replaces_the_studys_fc():
    config = parse_config({"robot": ARM, "sweep": ARM_SWEEP})
    assert list(config.sweep.axes()) == ["Fe", "p1", "T"]
    assert config.fit_inputs() == ("Fe", "p1")
    workspace = run_sweep(config, show_progress=False)
    assert workspace["p1"].values.tolist() == [0.0, 15000.0, 30000.0]  # 1 mbar = 100 Pa
    assert workspace["p1"].attrs["units"] == "Pa" and workspace["T"].attrs["units"] == "N"


def test_a_sweep_of_actuators_puts_the_tip_where_predict_puts_each_row():
    from pipelines.predict.rows import Rows
    from pipelines.predict.solve import predict_rows

    config = parse_config({"robot": ARM, "sweep": ARM_SWEEP})
    workspace = run_sweep(config, show_progress=False)
    cases = np.array([[fe, p, t] for fe in (0.0, 0.2) for p in (0.0, 1.5e4, 3e4)
                      for t in (0.0, 0.5)])
    # predict's rows: each case from the straight robot, its actuators in SI (Pa, N)
    tips = predict_rows(config, Rows(cases, [], [[]] * len(cases))).positions[:, 0]
    swept = np.array([[float(workspace[c].sel(Fe=fe, p1=p, T=t)) for c in "xyz"]
                      for fe, p, t in cases])
    # both converge to the rod's relative tolerance (1e-10 of the length, 2e-11 m)
    assert swept == pytest.approx(tips, abs=1e-9)
    assert workspace["stable"].all()


@pytest.mark.parametrize(
    ("sweep", "said"),
    [({"p9": {"values": [0.0, 1.0]}}, "no actuator is named p9"),
     ({"Fc2": {"values": [0.0, 1.0]}, "p1": {"values": [0.0, 1.0]}},
      "actuator axes or chamber axes"),],
    ids=["unknown-actuator", "both-kinds"],
)
def test_an_actuator_axis_names_an_actuator_and_comes_alone(sweep, said):
    from pipelines.errors import UserError

    with pytest.raises(UserError, match=said):
        parse_config({"robot": ARM, "sweep": {"Fe": {"values": [0.0]}, **sweep}})
