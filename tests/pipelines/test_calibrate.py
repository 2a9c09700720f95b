"""softreach calibrate: rod parameters from tip data, their intervals, what the data cannot tell.

The data are made by `softreach sweep`'s own solver (run_sweep) for a rod with known
parameters, so every expectation is a known truth, a statistical law of the noise added, or a
symmetry of the rod (tips at one load depend on the bending stiffness and the moment arm only
through their ratio).
"""

import csv
import json
import math
import tomllib

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from pipelines.calibrate import fit as fit_module
from pipelines.calibrate import model as model_module
from pipelines.calibrate.data import TipData, read_tip_data
from pipelines.calibrate.files import calibration_texts
from pipelines.calibrate.fit import calibrate
from pipelines.calibrate.model import TipModel
from pipelines.calibrate.parameters import LAWS, PARAMETERS, start_values
from pipelines.cli import main
from pipelines.config import load_config, parse_config
from pipelines.errors import Interrupted
from pipelines.files.atomic import write_text
from pipelines.files.toml import toml_text
from pipelines.stages import calibrate_stage
from pipelines.sweep.solve import run_sweep

#: A grid that loads the rod in bending, stretch and shear (42 cases, 84 tip values).
GRID = {"Fe": {"start": 0.0, "stop": 6.0, "step": 1.0}, "Fc": {"start": 0.0, "stop": 10.0,
                                                               "step": 2.0}}
NAMES = ("bending", "axial", "shear", "actuation_gain")
FACTORS = {"bending": 1.2, "axial": 0.7, "shear": 0.6, "actuation_gain": 0.9}
NOISE = 1e-4  # m


def _truth_and_start():
    start_config = parse_config({"sweep": GRID})
    start = start_values(start_config)
    truth = {name: FACTORS[name] * (1.0 if name == "actuation_gain" else start[name])
             for name in NAMES}
    stiffness = {k: truth[k] for k in ("bending", "axial", "shear")} | {
        "torsion": start["torsion"]
    }
    offset = truth["actuation_gain"] * start_config.robot.chambers.offset
    robot = parse_config(
        {"sweep": GRID, "robot": {"stiffness": stiffness, "chambers": {"offset": offset}}}
    )
    return truth, robot, start_config


TRUTH, TRUE_ROBOT, START = _truth_and_start()


@pytest.fixture(scope="module")
def tips():
    """The true rod's tips on GRID, one case per row."""
    return run_sweep(TRUE_ROBOT, show_progress=False).stack(case=("Fe", "Fc"))


def _data(tips, seed=None, keep=None):
    rng = np.random.default_rng(seed)
    keep = np.ones(tips.Fe.size, dtype=bool) if keep is None else keep
    observed = {
        q: tips[q].values[keep] + (0.0 if seed is None else NOISE)
        * rng.standard_normal(int(keep.sum()))
        for q in ("ux", "uz")
    }
    return TipData(tips.Fe.values[keep], tips.Fc.values[keep], observed, "truth", "synthetic")


def _write_csv(path, tips, *, noise_seed=None, drop=(), nan_at=None, extra=None):
    data = _data(tips, noise_seed)
    columns = {"Fe": data.Fe, "Fc": data.Fc, "ux": data.observed["ux"],
               "uy": np.zeros(data.points), "uz": data.observed["uz"]}
    if extra:
        columns.update(extra)
    names = [c for c in columns if c not in drop]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        for k in range(data.points):
            row = [repr(float(columns[c][k])) for c in names]
            if nan_at is not None and k == nan_at:
                row[names.index("uz")] = "nan"
            writer.writerow(row)
    return path


def test_exact_tips_of_a_rod_give_its_parameters_back(tips):
    result = calibrate(_data(tips), START, NAMES)
    # the solver's own tolerance (1e-10 of the torque) limits this: measured 1e-9 (the model
    # is smooth in its parameters: they are rounded to 7 digits only in the calibrated config)
    for name in NAMES:
        assert result.values[name] == pytest.approx(TRUTH[name], rel=1e-7), name
    assert all(result.determined) and not result.ran_off
    assert result.sigma < 1e-8  # m: the solver's noise


@pytest.mark.slow  # a coverage over repeated noisy calibrations: 9 s
def test_noisy_tips_lie_in_their_95_percent_intervals(tips):
    # 0.1 mm of Gaussian noise on every tip value, three seeds: each of the 12 (seed,
    # parameter) pairs lies in its 95 % interval with probability 0.95, so at least 10 of
    # them do with probability 0.98 (binomial); the noise estimate follows chi^2(n - p).
    # The stretch P L / EA is nearly linear in the axial compliance: there the profile
    # likelihood interval is the Wald one.
    inside = 0
    for seed in range(3):
        result = calibrate(_data(tips, seed), START, NAMES)
        for name in NAMES:
            low, high = result.interval(name)
            inside += low <= TRUTH[name] <= high
        low, high = stats.chi2.ppf([0.0005, 0.9995], result.dof) / result.dof
        assert NOISE * math.sqrt(low) < result.sigma < NOISE * math.sqrt(high)
        profile, wald = result.interval("axial"), result.wald_interval("axial")
        width = wald[1] - wald[0]
        assert abs(profile[0] - wald[0]) < 0.03 * width and abs(profile[1] - wald[1]) < 0.03 * width
    assert inside >= 10


def test_tips_at_one_load_cannot_separate_bending_from_the_actuation_gain(tips):
    # at Fe = 0 the rod bends by Fc a / EI alone and carries no force: only the ratio of the
    # moment arm to the bending stiffness is seen, and the shear not at all.
    unloaded = _data(tips, keep=tips.Fe.values == 0.0)
    result = calibrate(unloaded, START, ("bending", "actuation_gain", "shear"))
    start = start_values(START)
    assert result.determined == (False, False, False)
    assert result.interval("bending") is None and result.interval("actuation_gain") is None
    ratio = result.values["actuation_gain"] / result.values["bending"]
    assert ratio == pytest.approx(TRUTH["actuation_gain"] / TRUTH["bending"], rel=1e-6)
    # not arbitrary: along what the data do not see, the parameters stay where they started
    # (to the precision of that direction, the finite differences' ~1e-5, times the step)
    product = result.values["actuation_gain"] * result.values["bending"]
    assert product == pytest.approx(start["bending"], rel=1e-4)
    assert result.values["shear"] == start["shear"]
    text = " ".join(result.warnings)
    assert "bending, actuation_gain cannot be separated" in text
    assert "do not depend on shear" in text


@pytest.mark.slow  # three laws fitted, one of them the pyelastica law's cold compile (~50 s)
def test_comparing_the_laws_finds_the_one_that_made_the_data():
    grid = {"Fe": {"values": [0.0, 3.0, 6.0]}, "Fc": {"values": [0.0, 5.0, 10.0]}}
    made = parse_config({"sweep": grid, "robot": {"constitutive": "pyelastica",
                                                  "actuation": "moment+axial", "elements": 10}})
    cases = run_sweep(made, show_progress=False).stack(case=("Fe", "Fc"))
    data = TipData(cases.Fe.values, cases.Fc.values,
                   {"ux": cases.ux.values, "uz": cases.uz.values}, "made", "synthetic")
    start = parse_config({"sweep": grid, "robot": {"elements": 10}})
    result = calibrate(data, start, ("bending",), laws=LAWS)
    assert result.law == ("pyelastica", "moment+axial")
    assert [row["rms"] for row in result.laws] == sorted(row["rms"] for row in result.laws)
    assert result.laws[0]["rms"] < 1e-8 < result.laws[1]["rms"]


def test_the_calibrated_config_sweeps_to_the_calibrated_tips(tips, tmp_path):
    result = calibrate(_data(tips, seed=7), START, NAMES)
    texts = calibration_texts(result, config_data={"sweep": GRID}, command="test")
    assert set(texts) == {"calibration.json", "residuals.csv", "calibrated.toml"}
    for name, text in texts.items():
        write_text(tmp_path / name, text)
    again = run_sweep(load_config(tmp_path / "calibrated.toml"), show_progress=False)
    swept = again.stack(case=("Fe", "Fc"))
    model = np.concatenate([swept.ux.values, swept.uz.values])
    assert np.abs(model - result.model).max() < 1e-8  # m (values rounded to 7 digits)
    content = json.loads((tmp_path / "calibration.json").read_text())
    correlation = np.array(content["correlation"]["matrix"], dtype=float)
    assert np.allclose(correlation, correlation.T) and np.allclose(np.diag(correlation), 1.0)
    with (tmp_path / "residuals.csv").open() as handle:
        residuals = np.array([float(row["residual"]) for row in csv.DictReader(handle)])
    assert content["residuals"]["rms"] == pytest.approx(np.sqrt(np.mean(residuals**2)))
    for name in NAMES:
        entry = content["parameters"][name]
        assert entry["ci95"][0] < entry["value"] < entry["ci95"][1]
        assert entry["config_key"] == PARAMETERS[name].key


def test_calibrate_from_a_csv_on_the_command_line(tips, tmp_path, capsys):
    extra = {"temperature": np.full(tips.Fe.size, 20.0)}  # a further quantity, constant
    data = _write_csv(tmp_path / "tips.csv", tips, noise_seed=3, extra=extra)
    out = tmp_path / "cal"
    assert main(["calibrate", str(data), "--params", "bending,actuation_gain",
                 "--select", "temperature=20", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "bending" in printed and "95 %" in printed
    content = json.loads((out / "calibration.json").read_text())
    assert content["data"]["quantities"] == ["ux", "uz"]  # uy = 0 throughout: not observed
    assert content["data"]["points"] == tips.Fe.size
    assert tomllib.loads((out / "calibrated.toml").read_text())["robot"]["chambers"]["offset"]


def test_a_calibration_stopped_after_its_first_profile_resumes_to_the_same_result(
    tips, tmp_path, monkeypatch
):
    data = _data(tips, seed=5)
    names = ("bending", "actuation_gain")
    whole = calibrate(data, START, names)
    calls = {"profiles": 0}
    original = fit_module.profile_bounds

    def stop_at_the_second(*args, **kwargs):
        calls["profiles"] += 1
        if calls["profiles"] == 2:
            raise KeyboardInterrupt
        return original(*args, **kwargs)

    monkeypatch.setattr(fit_module, "profile_bounds", stop_at_the_second)
    stage = {"config": START, "names": names, "out": tmp_path, "laws": None,
             "config_data": {"sweep": GRID}, "command": "softreach calibrate"}
    with pytest.raises(Interrupted, match="the same command resumes"):
        calibrate_stage(data, **stage)
    (kept,) = (tmp_path / ".cache").glob("calibrate-*")
    assert len(list(kept.glob("*.npz"))) == 2  # the fit and the first profile
    calls["profiles"] = 2  # from here on each call counts once more
    monkeypatch.setattr(fit_module, "least_squares", None)  # the fit is kept: not called
    _, resumed = calibrate_stage(data, **stage)
    assert calls["profiles"] == 3  # only the second parameter's profile was computed
    assert resumed.values == whole.values and resumed.profile == whole.profile
    np.testing.assert_array_equal(resumed.residual, whole.residual)
    assert resumed.evaluations == whole.evaluations
    assert not kept.exists()


BAD_DATA = {
    "a missing column": ({"drop": ("uz",)}, "bending", "missing: uz"),
    "a NaN": ({"nan_at": 4}, "bending", "line 6, column uz"),
    "an unknown parameter": ({}, "bending,stifness", "--params = 'stifness'"),
    "fewer points than parameters": ({"keep": 2}, "bending,axial,shear", "at least 3 points"),
    "a further quantity that varies": (
        {"extra": "temperature ramp"}, "bending", "--select temperature=VALUE"
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_DATA))
def test_bad_tip_data_is_one_line_exit_2_and_nothing_written(tips, tmp_path, capsys, case):
    options, params, expected = dict(BAD_DATA[case][0]), *BAD_DATA[case][1:]
    keep = options.pop("keep", None)
    if options.get("extra") == "temperature ramp":
        options["extra"] = {"temperature": np.arange(float(tips.Fe.size))}
    path = _write_csv(tmp_path / "tips.csv", tips, **options)
    if keep is not None:
        lines = path.read_text().splitlines()
        path.write_text("\n".join(lines[: keep + 1]) + "\n")
    out = tmp_path / "cal"
    assert main(["calibrate", str(path), "--params", params, "--out", str(out)]) == 2
    message = capsys.readouterr().err.strip()
    assert len(message.splitlines()) == 1 and expected in message
    assert not out.exists()


def test_a_coefficient_table_is_evaluated_on_the_sweep_grid(tmp_path):
    # ux = 1 mm + 2 mm/N Fc, uz = -0.5 mm/N Fe (Eq. (14) order, as `softreach fit` writes it)
    table = tmp_path / "coefficients.csv"
    table.write_text("coefficient,term,units,ux,uz\nc0,1,m,0.001,0.0\nc1,Fe,m/N,0.0,-0.0005\n"
                     "c2,Fc,m/N,0.002,0.0\n")
    data = read_tip_data(str(table), START)
    assert data.points == 42 and data.kind == "polynomial"
    np.testing.assert_allclose(data.observed["ux"], 0.001 + 0.002 * data.Fc, atol=1e-15)
    np.testing.assert_allclose(data.observed["uz"], -0.0005 * data.Fe, atol=1e-15)


def test_a_validation_file_gives_the_fem_tips_of_the_points_that_reached_full_load(tmp_path):
    path = tmp_path / "validation.nc"
    point = ("point", [0, 1, 2])
    xr.Dataset({
        "Fe": ("point", [0.0, 3.0, 6.0]), "Fc": ("point", [0.0, 5.0, 10.0]),
        "fem_ux": ("point", [0.0, 0.01, 0.02]), "fem_uy": ("point", [0.0, 0.0, 0.0]),
        "fem_uz": ("point", [0.0, -0.002, -0.004]), "converged": ("point", [1, 1, 0]),
        "load_fraction": ("point", [1.0, 1.0, 0.6]),
    }, coords={"point": point}).to_netcdf(path)
    data = read_tip_data(str(path), START)
    assert data.kind == "validation" and data.skipped == 1
    assert data.Fe.tolist() == [0.0, 3.0] and data.observed["ux"].tolist() == [0.0, 0.01]


def test_toml_text_reads_back_as_the_same_mapping():
    mapping = {"title": "a \"quoted\" title", "robot": {"length": 0.1, "elements": 20,
               "base_direction": [0.0, 0.0, -1.0], "stiffness": {"bending": 1e-05}},
               "sweep": {"Fe": {"values": [0.0, 1.5]}, "robot.length": {"values": [0.1]}},
               "fem": {"enabled": False, "points": [[0.0, 0.0], [6.0, 10.0]]}}
    assert tomllib.loads(toml_text(mapping)) == mapping


def _model_and_point(tips):
    law = (START.robot.constitutive, START.robot.actuation)
    model = TipModel(START, _data(tips), NAMES)
    theta = np.array([0.1, -0.2, 0.05, -0.1])
    model.residual(theta, law)
    return model, theta, law


def test_the_exact_jacobian_is_the_limit_of_central_differences_of_sweeps(tips, monkeypatch):
    # Central differences of whole sweeps at a log-step h carry a truncation (h^2 / 6)
    # f'''/f' -- the bending and the gain columns: halving h quarters their distance to the
    # exact Jacobian -- and the sweeps' noise, the solver's tolerance (~1e-11 m at the tip)
    # over 2 h, which against the smallest column (shear, ~8e-4 m per unit of log kGA) is
    # ~6e-6 at h = 1e-3. Measured: 1.1e-6 (bending, 2e-3), 2.8e-7 (bending, 1e-3), 6.5e-6
    # (shear, 1e-3) on the study's grid.
    model, theta, law = _model_and_point(tips)
    exact = model.exact_jacobian(theta, law)
    distance = {}
    for step in (2e-3, 1e-3):
        monkeypatch.setattr(model_module, "FD_STEP", step)
        differences = model.difference_jacobian(theta, law, clean=True)
        distance[step] = np.abs(exact - differences).max(axis=0) / np.abs(exact).max(axis=0)
    assert np.all(distance[1e-3] <= 1e-5)
    bending = NAMES.index("bending")
    assert distance[2e-3][bending] / distance[1e-3][bending] == pytest.approx(4.0, rel=0.25)


@pytest.mark.slow  # two calibrations with their profiles: 10 s
def test_the_exact_jacobian_fits_the_parameters_the_differences_fit(tips, monkeypatch):
    # The same least squares with either Jacobian ends at the same minimum; the stopping
    # rule (a step below 1e-3 standard errors) leaves each within 1e-3 SE ~ 1e-6 relative
    # of it with the noise of 0.1 mm. Measured: 1.1e-6 on the study's grid (benchmarks/
    # calibrate_speed.py --jacobians), 7.5e-7 here (shear).
    data = _data(tips, seed=0)
    exact = calibrate(data, START, NAMES)
    monkeypatch.setattr(TipModel, "jacobian", lambda self, theta, law, *, clean:
                        self.difference_jacobian(theta, law, clean=clean))
    differences = calibrate(data, START, NAMES)
    for name in NAMES:
        assert exact.values[name] == pytest.approx(differences.values[name], rel=2e-6), name
