"""Bad input: one line naming the key, exit code 2, and nothing written."""

import subprocess
import sys

import pytest

from pipelines.cli import main

BAD_CONFIGS = {
    "typo": ("[robot]\nlenght = 0.1\n", "robot.lenght"),
    "negative length": ("[robot]\nlength = -0.1\n", "robot.length"),
    "zero elements": ("[robot]\nelements = 0\n", "robot.elements"),
    "inner >= outer": ("[robot.chambers]\ninner_radius = 0.008\n", "robot.chambers.inner_radius"),
    "overlap": ("[robot.chambers]\noffset = 0.008\n", "robot.chambers.offset"),
    "zero direction": ("[load]\ndirection = [0.0, 0.0, 0.0]\n", "load.direction"),
    "zero step": ("[sweep]\nFe = { start = 0.0, stop = 6.0, step = 0.0 }\n", "sweep.Fe.step"),
    "negative step": ("[sweep]\nFc = { start = 0.0, stop = 6.0, step = -1.0 }\n", "sweep.Fc.step"),
}


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_bad_config_names_the_key_exits_2_and_writes_nothing(tmp_path, capsys, case):
    text, key = BAD_CONFIGS[case]
    config = tmp_path / "bad.toml"
    config.write_text(text)
    out = tmp_path / "run"
    assert main(["sweep", str(config), "--out", str(out)]) == 2
    message = capsys.readouterr().err.strip()
    assert len(message.splitlines()) == 1
    assert key in message
    assert not out.exists()


def test_the_installed_command_exits_2_without_a_traceback(tmp_path):
    config = tmp_path / "bad.toml"
    config.write_text("[robot]\nelements = 0\n")
    done = subprocess.run(
        [sys.executable, "-m", "pipelines.cli", "sweep", str(config), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert "robot.elements" in done.stderr


def test_config_show_prints_a_config_that_config_check_accepts(tmp_path, capsys):
    assert main(["config", "show"]) == 0
    path = tmp_path / "default.toml"
    path.write_text(capsys.readouterr().out)
    assert main(["config", "check", str(path)]) == 0


def test_missing_config_file_is_a_user_error(tmp_path, capsys):
    assert main(["config", "check", str(tmp_path / "absent.toml")]) == 2
    assert "absent.toml" in capsys.readouterr().err


def _workspace_without_uz(tmp_path):
    import numpy as np
    import xarray as xr

    fe, fc = np.arange(0.0, 3.0), np.arange(0.0, 4.0)
    path = tmp_path / "measured.nc"
    xr.Dataset({"ux": (("Fe", "Fc"), np.zeros((3, 4)))}, coords={"Fe": fe, "Fc": fc}).to_netcdf(
        path
    )
    return path


def test_fit_of_a_workspace_missing_a_variable_exits_2(tmp_path, capsys):
    out = tmp_path / "fit"
    assert main(["fit", str(_workspace_without_uz(tmp_path)), "--out", str(out)]) == 2
    assert "uz" in capsys.readouterr().err
    assert not (out / "fit.json").exists()


def test_fit_order_the_grid_cannot_support_exits_2(tmp_path, capsys):
    import numpy as np
    import xarray as xr

    fe, fc = np.arange(0.0, 3.0), np.arange(0.0, 4.0)
    grid = np.zeros((3, 4))
    path = tmp_path / "small.nc"
    xr.Dataset(
        {"ux": (("Fe", "Fc"), grid), "uz": (("Fe", "Fc"), grid)}, coords={"Fe": fe, "Fc": fc}
    ).to_netcdf(path)
    out = tmp_path / "fit"
    assert main(["fit", str(path), "--order", "5", "--out", str(out)]) == 2
    assert "--order" in capsys.readouterr().err
    assert not (out / "fit.json").exists()


def test_inverse_with_a_nan_target_exits_2(capsys):
    assert main(["inverse", "--Fe", "3", "--x", "nan"]) == 2
    assert "--x" in capsys.readouterr().err


def test_inverse_target_outside_the_workspace_exits_1_with_the_reachable_range(capsys):
    assert main(["inverse", "--Fe", "3", "--x", "0.5"]) == 1
    assert "reachable x in" in capsys.readouterr().out
