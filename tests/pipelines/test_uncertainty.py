"""``[uncertainty]``: the uncertain inputs drawn and carried to the workspace's bands.

Expectations from closed forms: at Fe = 0 a chamber force bends the rod into a circular arc
of curvature ``gain F a / EI``, so the tip is a monotone function of the gain and its band is
that function of the gain's own quantiles.
"""

import json
import math

import numpy as np
import pytest
from scipy import stats

from pipelines.config import default_config, parse_config
from pipelines.errors import UserError
from pipelines.stages import sweep_stage
from pipelines.sweep.solve import run_sweep
from pipelines.uncertainty.bands import band_contents
from pipelines.uncertainty.samples import draw

from .conftest import command_in_process

GAIN = {"uncertainty": {"samples": 256, "robot.bending_gain": {"normal": [1.0, 0.05]}},
        "sweep": {"Fe": {"values": [0.0]}, "Fc": {"values": [1.0, 4.0]}},
        "robot": {"elements": 20}}


def _arc_ux(gain: float, force: float) -> float:
    """The tip's sideways displacement of the default module bent by ``force`` in chamber 1
    at Fe = 0: an arc of curvature gain F a / EI over L (inextensible: moment actuation)."""
    config = default_config()
    from pipelines.model import build_rod

    bending = float(build_rod(config).modules[0].section.bend_twist[1])
    kappa = gain * force * config.robot.chambers.offset / bending
    return (1 - math.cos(kappa * config.robot.length)) / kappa


def test_a_normal_gain_gives_the_tips_band_at_its_own_quantiles():
    config = parse_config(GAIN)
    fields, attrs, _ = band_contents(config, show_progress=False)
    # the 2.5 % and 97.5 % quantiles of N(1, 0.05), mapped by the monotone arc; 256 Sobol
    # points place a quantile to ~1/256 in probability: 3.5 % of the half width here
    for k, force in enumerate((1.0, 4.0)):
        low = _arc_ux(1.0 + 0.05 * stats.norm.ppf(0.025), force)
        high = _arc_ux(1.0 + 0.05 * stats.norm.ppf(0.975), force)
        half = 0.5 * (high - low)
        assert float(fields["ux_low"].data[0, k]) == pytest.approx(low, abs=0.05 * half)
        assert float(fields["ux_high"].data[0, k]) == pytest.approx(high, abs=0.05 * half)
    assert fields["stable_fraction"].data.tolist() == [[1.0, 1.0]]
    assert json.loads(attrs["uncertainty_inputs"]) == ["robot.bending_gain"]


def test_the_drawn_gains_are_normal_with_the_given_mean_and_sd():
    gains = draw(parse_config(GAIN)).values[:, 0]
    # Sobol points through the normal's inverse: mean and sd to far better than 1/sqrt(256)
    assert gains.mean() == pytest.approx(1.0, abs=0.002)
    assert gains.std() == pytest.approx(0.05, rel=0.02)


@pytest.mark.slow  # starts a process pool
def test_the_bands_do_not_depend_on_how_the_samples_are_cut_into_tasks():
    one = band_contents(parse_config({**GAIN, "execution": {"workers": 1}}), show_progress=False)
    two = band_contents(parse_config({**GAIN, "execution": {"workers": 2}}), show_progress=False)
    for name in ("ux_low", "ux_high", "uz_low", "uz_high"):
        assert np.array_equal(one[0][name].data, two[0][name].data)


def test_a_calibrations_covariance_draws_the_calibrated_keys(tmp_path):
    # a calibration's two parameters with known log standard errors, correlated 0.5: the
    # drawn logarithms have that covariance (to the Sobol points' accuracy)
    config = default_config()
    from pipelines.calibrate.parameters import start_values

    start = start_values(config)
    stiffness = {k: start[k] for k in ("bending", "axial", "shear", "torsion")}
    calibration = {"kind": "measurements", "parameters": {
        "bending": {"config_key": "robot.stiffness.bending", "config_value": start["bending"],
                    "log_standard_error": 0.02},
        "axial": {"config_key": "robot.stiffness.axial", "config_value": start["axial"],
                  "log_standard_error": 0.04}},
        "correlation": {"parameters": ["bending", "axial"], "matrix": [[1.0, 0.5], [0.5, 1.0]]}}
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps(calibration))
    drawn = draw(parse_config({"robot": {"stiffness": stiffness},
                               "uncertainty": {"from": str(path), "samples": 1024}}))
    logs = np.log([[c.robot.stiffness.bending, c.robot.stiffness.axial]
                   for c in drawn.configs])
    expected = np.array([[0.02**2, 0.5 * 0.02 * 0.04], [0.5 * 0.02 * 0.04, 0.04**2]])
    assert np.cov(logs.T) == pytest.approx(expected, rel=0.05)
    # a config that is not the calibration's is refused: its bands would be of another robot
    with pytest.raises(UserError, match="the config of that calibration"):
        draw(parse_config({"uncertainty": {"from": str(path)}}))


def test_the_sweep_reruns_when_the_calibration_it_draws_from_changes(tmp_path):
    from pipelines.calibrate.parameters import start_values

    start = start_values(default_config())
    calibration = {"kind": "measurements", "parameters": {"bending": {
        "config_key": "robot.stiffness.bending", "config_value": start["bending"],
        "log_standard_error": 0.01}},
        "correlation": {"parameters": ["bending"], "matrix": [[1.0]]}}
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps(calibration))
    stiffness = {k: start[k] for k in ("bending", "axial", "shear", "torsion")}
    config = parse_config({"robot": {"stiffness": stiffness, "elements": 12},
                           "sweep": GAIN["sweep"],
                           "uncertainty": {"from": str(path), "samples": 16}})
    out = tmp_path / "run"
    import xarray as xr

    sweep_stage(config, out)
    with xr.open_dataset(out / "workspace.nc") as ws:
        narrow = float(ws["ux_high"][0, 1] - ws["ux_low"][0, 1])
    calibration["parameters"]["bending"]["log_standard_error"] = 0.05
    path.write_text(json.dumps(calibration))
    sweep_stage(config, out)
    with xr.open_dataset(out / "workspace.nc") as ws:
        wide = float(ws["ux_high"][0, 1] - ws["ux_low"][0, 1])
    # the tip is ~ 1 / EI: five times the log scatter, about five times the band
    assert wide / narrow == pytest.approx(5.0, rel=0.1)


def test_the_workspace_keeps_the_nominal_robots_tips_inside_their_band(tmp_path):
    import xarray as xr

    nominal = run_sweep(parse_config({k: v for k, v in GAIN.items() if k != "uncertainty"}),
                        show_progress=False)
    sweep_stage(parse_config(GAIN), tmp_path)
    with xr.open_dataset(tmp_path / "workspace.nc") as ws:
        assert np.array_equal(ws["ux"].values, nominal["ux"].values)  # the user's robot
        assert (ws["ux_low"] < ws["ux"]).all() and (ws["ux"] < ws["ux_high"]).all()
        assert ws["ux_low"].attrs["units"] == "m"


@pytest.mark.parametrize(
    ("uncertainty", "said"),
    [({"samples": 100, "robot.bending_gain": {"normal": [1.0, 0.1]}},
      "uncertainty.samples = 100: a power of two"),
     ({"robot.nothing": {"normal": [1.0, 0.1]}}, 'uncertainty."robot.nothing"'),
     ({"robot.bending_gain": {"normal": [1.0, 0.1], "uniform": [0.0, 1.0]}}, "one of normal"),
     ({}, "from = a calibration.json, or dotted config keys"),
     ({"from": "no/such/calibration.json"}, "uncertainty.from = 'no/such/calibration.json'")],
    ids=["samples", "unknown-key", "two-distributions", "nothing", "no-file"],
)
def test_bad_uncertainty_is_one_line_naming_the_key(tmp_path, capsys, uncertainty, said):
    config = tmp_path / "bad.toml"
    lines = ["[uncertainty]"] + [
        f'"{k}" = ' + ("{" + ", ".join(f"{a} = {list(b)}" for a, b in v.items()) + "}"
                       if isinstance(v, dict) else json.dumps(v))
        for k, v in uncertainty.items()]
    config.write_text("\n".join(lines) + "\n")
    code, stderr = command_in_process(capsys, "sweep", str(config), "--out",
                                      str(tmp_path / "out"))
    assert code == 2 and stderr.count("\n") == 1, stderr
    assert said in stderr
    assert not (tmp_path / "out" / "workspace.nc").exists()


def test_the_inverses_force_interval_is_the_force_over_the_gains_quantiles():
    # the tip depends on the chamber force through gain * Fc alone: each drawn robot needs
    # Fc_nominal / gain, so the interval's ends are Fc_nominal over the gain's quantiles
    from pipelines.uncertainty.inverse import force_band

    config = parse_config({**GAIN, "sweep": {"Fe": {"values": [0.0, 2.0]},
                                             "Fc": {"values": [0.0, 5.0, 10.0]}}})
    from pipelines.model import rod_forward

    nominal = 4.0
    target = rod_forward(config)(2.0, nominal)
    band = force_band(config, 2.0, target, nominal, (0.0, 10.0))
    forces = nominal / draw(config).values[:, 0]
    assert band["reached"] == 256
    assert band["Fc1_low"] == pytest.approx(np.quantile(forces, 0.025), rel=1e-6)
    assert band["Fc1_high"] == pytest.approx(np.quantile(forces, 0.975), rel=1e-6)


def test_the_three_forces_scale_with_the_drawn_youngs_modulus():
    # at Fe = 0 with moment+axial actuation the tip depends on F / E alone (curvature
    # F a / EI, stretch F / EA): each drawn robot needs the nominal forces times E / E0
    from pipelines.inverse.tip_3d import polish_for_config
    from pipelines.uncertainty.inverse import forces_band_3d

    axis = {"values": [0.0, 5.0, 10.0]}
    config = parse_config({"robot": {"actuation": "moment+axial", "elements": 10},
                           "sweep": {"Fe": {"values": [0.0]}, "Fc1": axis, "Fc2": axis,
                                     "Fc3": axis},
                           "uncertainty": {"samples": 16, "robot.material.youngs_modulus": {
                               "lognormal": [4.75e5, 1.1]}}})
    nominal = np.array([5.0, 2.0, 1.0])
    from pipelines.inverse.tip_3d import ChamberForward
    from pipelines.model import build_rod, load_family, solver_settings

    rod = build_rod(config)
    family = load_family(config, rod, chambers=((1, "force"), (2, "force"), (3, "force")))
    target = ChamberForward(rod, family, Fe=0.0, settings=solver_settings(config)).tip(nominal)
    assert polish_for_config(config, Fe=0.0, target=target, start=nominal)[1] < 1e-12
    band = forces_band_3d(config, 0.0, target, nominal, tolerance=1e-9)
    ratios = np.array([c.robot.material.youngs_modulus for c in draw(config).configs]) / 4.75e5
    assert band["reached"] == 16
    for k in range(3):
        expected = nominal[k] * np.quantile(ratios, [0.025, 0.975])
        assert [band[f"Fc{k + 1}_low"], band[f"Fc{k + 1}_high"]] == pytest.approx(expected,
                                                                                 rel=1e-6)


def test_the_reachable_volume_band_is_that_of_the_drawn_robots_each_swept_alone(tmp_path):
    # the band's ends are the quantiles of the volumes of the drawn robots, each swept and
    # its volume found as a study of its own
    import json as json_module

    from pipelines.sweep.reach3d import reach_from_workspace

    axis = {"values": [0.0, 5.0, 10.0]}
    base = {"robot": {"actuation": "moment+axial", "elements": 10},
            "sweep": {"Fe": {"values": [0.0]}, "Fc1": axis, "Fc2": axis, "Fc3": axis}}
    config = parse_config({**base, "uncertainty": {"samples": 64,
                           "robot.material.youngs_modulus": {"lognormal": [4.75e5, 1.1]}}})
    sweep_stage(config, tmp_path)
    load = json_module.loads((tmp_path / "reach3d.json").read_text())["loads"][0]
    moduli = np.array([c.robot.material.youngs_modulus for c in draw(config).configs])
    volumes = []
    for modulus in moduli:
        robot = parse_config({**base, "robot": {**base["robot"],
                                                "material": {"youngs_modulus": float(modulus)}}})
        volumes.append(reach_from_workspace(run_sweep(robot, show_progress=False))["loads"][0]
                       ["volume"])
    assert load["volume_valid_fraction"] == 1.0
    assert [load["volume_low"], load["volume_high"]] == pytest.approx(
        np.quantile(volumes, [0.025, 0.975]), rel=1e-9)
