"""The sweep's check cases: loads drawn uniformly in a two-axis study's box, solved by its
loading protocol (pipelines.sweep.check), on which the fit calibrates its intervals."""

import numpy as np
import pytest

from pipelines.config import parse_config
from pipelines.fit.workspace import fit_workspace
from pipelines.predict.rows import Rows
from pipelines.predict.solve import predict_rows
from pipelines.sweep.solve import run_sweep

SWEEP = {"Fe": {"values": [0.0, 2.0, 4.0]}, "Fc": {"values": [1.0, 4.0, 7.0, 10.0]}}
ROBOT = {"elements": 16}


def _sweep(sweep: dict | None = None, **sections) -> object:
    config = parse_config({"robot": ROBOT, "sweep": {**SWEEP, **(sweep or {})}, **sections})
    return run_sweep(config, show_progress=False)


@pytest.fixture(scope="module")
def workspace():
    return _sweep({"check_cases": 40})


def test_a_two_axis_sweep_draws_as_many_check_cases_as_its_grid_by_default():
    assert _sweep().sizes["check"] == 12


def test_the_check_cases_fill_the_box_of_the_axes(workspace):
    fe, fc = workspace["check_Fe"].values, workspace["check_Fc"].values
    assert fe.size == 40 and (0.0 <= fe).all() and (fe <= 4.0).all()
    assert (1.0 <= fc).all() and (fc <= 10.0).all()
    # uniform draws: 40 of them leave no quarter of either range empty (p < 4 * 0.75^40)
    assert len(np.unique(np.floor(fe / 1.0))) == 4 and len(np.unique(np.floor(fc / 2.25))) >= 4
    assert workspace["check_ux"].attrs["units"] == "m"


def test_each_check_case_is_the_case_the_loading_protocol_reaches_there(workspace):
    # predict walks the same protocol (the chambers at Fe = 0, then the tip load) by its own
    # code: the tips agree to the solver's tolerance
    loads = np.column_stack([workspace["check_Fe"].values, workspace["check_Fc"].values])
    robot = parse_config({"robot": {**ROBOT, "actuators": [
        {"name": "Fc", "module": 1, "chamber": 1, "unit": "N"}]}})
    tips = predict_rows(robot, Rows(loads, [], [[]] * len(loads))).positions[:, 0]
    rest = np.array([0.0, 0.0, -0.108])
    for k, axis in enumerate("xyz"):
        assert np.abs(workspace[f"check_u{axis}"].values - (tips[:, k] - rest[k])).max() <= 1e-9
    assert workspace["check_converged"].values.all() and workspace["check_stable"].values.all()


def test_the_check_cases_are_set_by_their_seed_not_by_how_the_sweep_is_cut(workspace):
    cut = _sweep({"check_cases": 40}, execution={"chunk_paths": 1})
    other = _sweep({"check_cases": 40, "check_seed": 1})
    for name in ("check_Fe", "check_Fc", "check_ux", "check_uz"):
        assert np.array_equal(cut[name].values, workspace[name].values)
    assert not np.array_equal(other["check_Fe"].values, workspace["check_Fe"].values)


def test_a_study_of_more_axes_draws_none_and_its_fit_falls_back_to_the_jackknife():
    three = _sweep({"Fc2": {"values": [0.0, 5.0]}})
    assert "check" not in three.sizes
    plain = _sweep({"check_cases": 0})
    assert "check_Fe" not in plain
    assert fit_workspace(plain, order=1)["outputs"]["ux"]["conformal"]["method"] == "jackknife+"


def test_the_fit_of_a_sweep_calibrates_its_interval_on_the_check_cases(workspace):
    block = fit_workspace(workspace, order=2)["outputs"]["ux"]["conformal"]
    assert block["method"] == "split" and block["held_out"]["cases"] == 40
