"""``softreach calibrate DATA.csv CONFIG`` on a robot's own rows (actuators and markers).

The data are made by the rod itself with known parameters (a two-segment arm under gravity,
markers at the joint and beyond the tip), exact or with Gaussian noise of known size, so the
expectations are the parameters themselves and the noise.
"""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from pipelines.calibrate.rows import _linear_map, calibrate_rows, row_data
from pipelines.cli import main
from pipelines.config import load_config
from pipelines.predict.parameters import RobotParameters
from pipelines.predict.rows import Rows
from pipelines.predict.solve import predict_rows

from .conftest import command_in_process

REPO = Path(__file__).resolve().parents[2]
ARM = REPO / "examples" / "two_segment_arm.toml"
#: The truth: segment 1 30 % stiffer in bending, segment 2 20 % softer, the clamp moved.
TRUTH = {"bending.1": 1.3, "bending.2": 0.8, "frame_offset": [0.002, -0.001, 0.003]}
PARAMS = "bending.1,bending.2,frame_offset"
MARKERS = [f"{m}_{a}" for m in ("mid", "tip") for a in "xyz"]


def _arm_rows(path: Path, seed: int, count: int, noise: float, params: str = PARAMS,
              theta: np.ndarray | None = None) -> None:
    """``count`` rows of the arm at random pressures (0-500 mbar) and tip loads (0-0.5 N),
    the markers where the true arm puts them (``params`` at ``theta``; by default
    :data:`TRUTH`) plus N(0, noise) per coordinate."""
    config = load_config(ARM)
    rng = np.random.default_rng(seed)
    values = np.column_stack([rng.uniform(0, 0.5, count), rng.uniform(0, 5e4, (count, 3))])
    if theta is None:
        theta = np.array([np.log(TRUTH["bending.1"]), np.log(TRUTH["bending.2"]),
                          *TRUTH["frame_offset"]])
    truth = RobotParameters(config, params).config_at(theta)
    true = predict_rows(truth, Rows(values, [], [[]] * count)).positions
    measured = true + rng.normal(0.0, noise, true.shape)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["row", "Fe", "p1", "p2", "p4", *MARKERS])
        for k in range(count):
            writer.writerow([k, repr(float(values[k, 0])),
                             *(repr(float(v / 100.0)) for v in values[k, 1:]),  # mbar
                             *(repr(float(v)) for v in measured[k].ravel())])


def _calibrated(tmp_path: Path, seed: int, count: int, noise: float, holdout=None,
                params: str = PARAMS, theta: np.ndarray | None = None):
    data = tmp_path / f"arm{seed}.csv"
    _arm_rows(data, seed, count, noise, params, theta)
    config = load_config(ARM)
    from pipelines.predict.rows import read_rows

    return calibrate_rows(config, row_data(read_rows(data, config), config, holdout), params)


def test_exact_rows_give_back_the_parameters_they_were_made_with(tmp_path):
    found = _calibrated(tmp_path, seed=0, count=12, noise=0.0)
    # the rows' markers converge to ~1e-12 m; the factors are then found to ~1e-8
    assert found.values["bending.1"] == pytest.approx(1.3, rel=1e-7)
    assert found.values["bending.2"] == pytest.approx(0.8, rel=1e-7)
    assert found.values["frame_offset"] == pytest.approx(TRUTH["frame_offset"], abs=1e-9)


def test_exact_rows_give_back_a_length_a_turn_of_the_chambers_and_the_frames_rotation(
    tmp_path
):
    # segment 2 10 % longer, segment 1's chambers turned by 7 degrees, the clamp tilted
    params = "length.2,chamber_angle.1,frame_rotation"
    found = _calibrated(tmp_path, seed=1, count=16, noise=0.0, params=params,
                        theta=np.array([np.log(1.1), 7.0, 0.02, -0.01, 0.03]))
    assert found.values["length.2"] == pytest.approx(1.1, rel=1e-7)
    assert found.values["chamber_angle.1"] == pytest.approx(7.0, abs=1e-6)
    assert found.values["frame_rotation"] == pytest.approx([0.02, -0.01, 0.03], abs=1e-8)


def test_a_fitted_length_keeps_each_marker_at_its_fraction_of_its_module():
    robot = RobotParameters(load_config(ARM), "length.1,length.2")
    # mid sits at the joint (s = 0.1: the end of module 1), tip at the end of module 2
    longer_first = robot.config_at(np.array([np.log(1.2), 0.0])).robot.markers
    assert [m.s for m in longer_first] == pytest.approx([0.12, 0.22], abs=1e-15)
    shorter_second = robot.config_at(np.array([0.0, np.log(0.5)])).robot.markers
    assert [m.s for m in shorter_second] == pytest.approx([0.1, 0.15], abs=1e-15)


def test_a_turn_of_the_chambers_turns_their_equal_spacing():
    turned = RobotParameters(load_config(ARM), "chamber_angle.1").config_at(np.array([7.0]))
    # chamber 1 at 180 degrees, the others 120 apart (rodsim.chamber_layout), each turned
    assert turned.robot.modules[0].chambers.angles == pytest.approx([187.0, 307.0, 427.0])
    assert turned.robot.modules[1].chambers.angles == pytest.approx([180.0, 300.0, 420.0])


def test_noisy_rows_hold_the_true_parameters_in_their_95_percent_intervals(tmp_path):
    found = _calibrated(tmp_path, seed=3, count=40, noise=3e-4)
    for name in ("bending.1", "bending.2"):
        low, high = found.intervals[name]
        assert low <= TRUTH[name] <= high
    for (low, high), true in zip(found.intervals["frame_offset"], TRUTH["frame_offset"],
                                 strict=True):
        assert low <= true <= high
    # the residual is the noise: sigma^2 chi^2(n - p) / (n - p), n = 240 values, p = 5
    assert found.residual_rms == pytest.approx(3e-4, rel=0.2)


@pytest.mark.slow  # 20 calibrations of 40 rows
def test_the_intervals_cover_the_truth_in_at_least_18_of_20_seeds(tmp_path):
    covered = {name: 0 for name in ("bending.1", "bending.2", "x", "y", "z")}
    for seed in range(20):
        found = _calibrated(tmp_path, seed=100 + seed, count=40, noise=3e-4)
        for name in ("bending.1", "bending.2"):
            covered[name] += found.intervals[name][0] <= TRUTH[name] <= found.intervals[name][1]
        for axis, (low, high), true in zip("xyz", found.intervals["frame_offset"],
                                           TRUTH["frame_offset"], strict=True):
            covered[axis] += low <= true <= high
    assert min(covered.values()) >= 18, covered


def test_held_out_rows_are_predicted_to_the_noise_and_the_linear_map_is_fitted_beside(
    tmp_path
):
    found = _calibrated(tmp_path, seed=5, count=60, noise=3e-4, holdout=("row", 40, 59))
    held = found.holdout
    assert held["rows"] == 20 and found.rows == 40
    # a distance of three N(0, s) coordinates: rms sqrt(3) s, here 0.52 mm, within sampling
    for marker in ("mid", "tip"):
        assert held["calibrated"][marker]["rms"] == pytest.approx(np.sqrt(3) * 3e-4, rel=0.3)
        assert held["uncalibrated"][marker]["rms"] > 3 * held["calibrated"][marker]["rms"]
        assert held["linear_map"][marker]["rms"] > 0


def test_an_affine_data_map_is_recovered_by_the_linear_map():
    rng = np.random.default_rng(0)
    inputs = rng.uniform(0, 1, (10, 2))
    measured = (0.1 + inputs @ np.array([[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0]]))[:, None, :]
    data = type("D", (), {"rows": Rows(inputs, [], []), "observed": measured,
                          "fitted": np.arange(10) < 6})()
    assert _linear_map(data) == pytest.approx(measured, abs=1e-12)


@pytest.fixture(scope="module")
def held_out(tmp_path_factory):
    """A calibration through the CLI on 30 noisy rows of the arm, rows 20-29 held out: the
    data file and the output folder."""
    folder = tmp_path_factory.mktemp("held_out")
    data = folder / "arm.csv"
    _arm_rows(data, seed=7, count=30, noise=3e-4)
    out = folder / "cal"
    assert main(["calibrate", str(data), str(ARM), "--params", PARAMS, "--holdout", "row=20:29",
                 "--out", str(out)]) == 0
    return data, out


def test_the_calibrated_config_predicts_what_the_calibration_reported(tmp_path, held_out):
    data, out = held_out
    report = json.loads((out / "calibration.json").read_text())
    assert report["kind"] == "rows" and report["rows_fitted"] == 20
    assert main(["predict", str(out / "calibrated.toml"), str(data), "--out",
                 str(tmp_path / "pred")]) == 0
    with (tmp_path / "pred" / "predictions.csv").open() as handle:
        table = list(csv.DictReader(handle))[20:]
    for marker in ("mid", "tip"):
        distance = [np.linalg.norm([float(r[f"{marker}_{a}"]) - float(r[f"{marker}_{a}_measured"])
                                    for a in "xyz"]) for r in table]
        # the written values are rounded to 10 digits: 1e-11 m
        assert np.sqrt(np.mean(np.square(distance))) == pytest.approx(
            report["holdout"]["calibrated"][marker]["rms"], abs=1e-9)


def test_rows_csv_holds_each_row_its_set_and_every_models_markers(held_out):
    data, out = held_out
    report = json.loads((out / "calibration.json").read_text())
    assert report["rows_file"] == "rows.csv" and report["markers"] == ["mid", "tip"]
    assert report["robot_length"] == pytest.approx(0.2, abs=1e-15)
    with (out / "rows.csv").open() as handle:
        table = list(csv.DictReader(handle))
    with data.open() as handle:
        given = list(csv.DictReader(handle))
    assert [r["set"] for r in table] == ["fitted"] * 20 + ["held_out"] * 10
    assert all(r[k] == g[k] for r, g in zip(table, given, strict=True) for k in g)  # as written
    for model in ("calibrated", "uncalibrated", "linear_map"):
        for marker in ("mid", "tip"):
            distance = [np.linalg.norm([float(r[f"{marker}_{a}_{model}"])
                                        - float(r[f"{marker}_{a}"]) for a in "xyz"])
                        for r in table[20:]]
            assert np.sqrt(np.mean(np.square(distance))) == pytest.approx(
                report["holdout"][model][marker]["rms"], rel=1e-12)
    assert {r["converged"] for r in table} == {"1"}
    # and the folder's report is the calibration's page, its verdict first
    assert main(["report", str(out)]) == 0
    page = (out / "report" / "index.html").read_text()
    assert "Calibration on rows" in page and "linear map" in page
    assert (out / "report" / "rows_errors.svg").is_file()


@pytest.mark.parametrize(
    ("options", "said"),
    [
        (["--params", "bending.3"], "--params = 'bending.3': comma-separated names"),
        (["--params", "bending,bending.1"], "--params = 'bending.1': one parameter per quantity"),
        (["--params", "stiffness.2,axial.2"], "--params = 'axial.2': one parameter per quantity"),
        (["--params", "frame_offset.1"], "--params = 'frame_offset.1': comma-separated names"),
        (["--params", "axial_gain"], "--params = 'axial_gain': axial_gain with [robot] actuation"),
        (["--holdout", "row=5"], "--holdout = 'row=5': COLUMN=LO:HI"),
        (["--holdout", "hold=0:3"], "--holdout = 'hold': a column of the data"),
        (["--compare-laws"], "--compare-laws = True: none with data rows"),
        (["--holdout", "name=0:3"], "DATA arm.csv line 2, column name = 'a': a finite number"),
        (["--data", "row,p1,p2,p4,tip_x\n0,0,0,0,nan\n"],
         "DATA arm.csv line 2, column tip_x = 'nan': a finite number"),
        (["--data", "row,p1,p2,p4\n0,0,0,0\n"], "measured markers (mid_x, tip_x, ... in m)"),
    ],
    ids=["no-such-module", "both", "stiffness-and-one", "frame-per-module", "axial-gain-unseen",
         "no-range", "no-column", "laws", "label-holdout",
         "nan-marker", "no-marker"],
)
def test_a_bad_calibration_on_rows_is_one_line_and_writes_nothing(tmp_path, capsys, options,
                                                                  said):
    data = tmp_path / "arm.csv"
    rows = "row,name,p1,p2,p4,tip_x\n0,a,0,0,0,0.0\n1,b,100,0,0,0.001\n"
    if options[0] == "--data":
        rows, options = options[1], []
    data.write_text(rows)
    code, stderr = command_in_process(capsys, "calibrate", str(data), str(ARM), *options,
                                      "--out", str(tmp_path / "cal"))
    assert code == 2 and stderr.count("\n") == 1, stderr
    assert said in stderr
    assert not (tmp_path / "cal").exists()


@pytest.mark.slow  # a coverage over many calibrations: 10 s
def test_predicts_intervals_hold_95_percent_of_new_measurements(tmp_path):
    # calibrated on 40 rows; 200 new rows of the same arm with fresh noise: 1200 coordinates,
    # of which 95 % +- 3 binomial standard deviations (0.6 %) must fall inside
    fit, new = tmp_path / "fit.csv", tmp_path / "new.csv"
    _arm_rows(fit, seed=11, count=40, noise=3e-4)
    _arm_rows(new, seed=12, count=200, noise=3e-4)
    out = tmp_path / "cal"
    assert main(["calibrate", str(fit), str(ARM), "--params", PARAMS, "--out", str(out)]) == 0
    assert main(["predict", str(out / "calibrated.toml"), str(new), "--out",
                 str(tmp_path / "pred")]) == 0
    with (tmp_path / "pred" / "predictions.csv").open() as handle:
        table = list(csv.DictReader(handle))
    inside = [float(r[f"{c}_low"]) <= float(r[f"{c}_measured"]) <= float(r[f"{c}_high"])
              for r in table for c in MARKERS]
    assert len(inside) == 1200
    assert 0.93 <= np.mean(inside) <= 0.97


def test_a_calibrated_config_edited_after_its_calibration_gets_no_intervals(tmp_path, capsys):
    data = tmp_path / "fit.csv"
    _arm_rows(data, seed=13, count=12, noise=3e-4)
    out = tmp_path / "cal"
    assert main(["calibrate", str(data), str(ARM), "--params", "bending", "--out",
                 str(out)]) == 0
    edited = out / "calibrated.toml"
    edited.write_text(edited.read_text().replace("gravity = [0.0, 0.0, -9.81]",
                                                 "gravity = [0.0, 0.0, -9.8]"))
    code, stderr = command_in_process(capsys, "predict", str(edited), str(data), "--out",
                                      str(tmp_path / "pred"))
    assert code == 2 and "no prediction interval would hold" in stderr


TENTACLE = REPO / "examples" / "soromox_tentacle"


def test_the_tentacle_example_ships_with_its_licence_and_its_source():
    notice = (TENTACLE / "LICENSE-soromox.txt").read_text()
    assert "Copyright (c) 2025-2026 SoRoMoX contributors" in notice
    assert "Permission is hereby granted, free of charge" in notice
    assert "tud-phi/soromox" in (TENTACLE / "README.md").read_text()


def test_the_tentacle_calibrated_on_8_holds_predicts_the_other_14(tmp_path):
    # the authors' split; E and rho as one factor each. Pins: a change of the result must be
    # deliberate (their own identified model: 11.9, 10.8, 12.0, 28.4 mm, mean norms, 22 holds)
    out = tmp_path / "cal"
    assert main(["calibrate", str(TENTACLE / "holds.csv"), str(TENTACLE / "tentacle.toml"),
                 "--params", "stiffness,density", "--holdout", "hold=8:21", "--out",
                 str(out)]) == 0
    report = json.loads((out / "calibration.json").read_text())
    assert report["converged"] and report["rows_fitted"] == 8
    assert report["parameters"]["stiffness"]["value"] == pytest.approx(0.75106, rel=1e-4)
    assert report["parameters"]["density"]["value"] == pytest.approx(0.76553, rel=1e-4)
    held = report["holdout"]
    assert held["rows"] == 14
    found = [held["calibrated"][m]["rms"] for m in ("m1", "m2", "m3", "m4")]
    assert found == pytest.approx([0.01034, 0.00886, 0.00983, 0.01812], abs=2e-5)
    # the physics beats the start everywhere and the data map beyond the first marker
    for marker in ("m2", "m3", "m4"):
        assert held["calibrated"][marker]["rms"] < held["linear_map"][marker]["rms"]
        assert held["calibrated"][marker]["rms"] < held["uncalibrated"][marker]["rms"]
