"""Presets: named configs laid over the default, below a user's file; `paper` is the study."""

import tomllib
from pathlib import Path

import numpy as np
import xarray as xr

from pipelines.cli import main
from pipelines.config import default_config, load_config, parse_config
from pipelines.config.presets import preset_data, preset_names
from pipelines.fit.tables import study_surrogate
from pipelines.sweep.solve import run_sweep

ROOT = Path(__file__).resolve().parents[2]


def test_the_paper_preset_reproduces_the_studys_polynomials_over_their_grid():
    # The study's goal for its own rod: tips within 0.3 mm rms of Tables 1-2 over the grid
    # it states (Fe 0-6 N, Fc 0-10 N, steps 0.5 N), Table 1 the tip x, Table 2 the tip uz.
    workspace = run_sweep(load_config(None, preset="paper"), show_progress=False)
    fe, fc = np.meshgrid(workspace.Fe, workspace.Fc, indexing="ij")
    dx = study_surrogate("x")(fe, fc) - workspace.x.values
    dz = study_surrogate("z")(fe, fc) - workspace.uz.values
    distance = np.hypot(dx, dz)
    assert workspace.sizes["Fe"] * workspace.sizes["Fc"] == 273
    assert np.sqrt(np.mean(distance**2)) <= 0.3e-3
    assert workspace.attrs["constitutive"] == "pyelastica"
    assert workspace.attrs["actuation"] == "moment"


def test_a_config_file_overrides_the_preset_key_by_key(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("[robot]\nelements = 20\n")
    config = load_config(path, preset="paper")
    paper = preset_data("paper")["robot"]
    assert config.robot.elements == 20  # the file's
    assert config.robot.constitutive == paper["constitutive"]  # the preset's
    assert config.robot.stiffness.bending == paper["stiffness"]["bending"]
    assert config.robot.material == default_config().robot.material  # the default's


def test_every_shipped_preset_is_a_valid_config_and_is_package_data():
    assert preset_names() == ["fine-mesh", "paper"]
    for name in preset_names():
        parse_config(preset_data(name))
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "presets/*.toml" in project["tool"]["setuptools"]["package-data"]["pipelines.config"]


def test_config_show_prints_the_preset_and_config_check_accepts_it(tmp_path, capsys):
    assert main(["config", "show", "--preset", "paper"]) == 0
    printed = capsys.readouterr().out
    assert tomllib.loads(printed) == preset_data("paper")
    path = tmp_path / "paper.toml"
    path.write_text(printed)
    assert main(["config", "check", str(path)]) == 0


def test_an_unknown_preset_is_one_line_exit_2_and_nothing_written(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["sweep", "--preset", "papr", "--out", str(out)]) == 2
    message = capsys.readouterr().err.strip()
    assert message.splitlines() == [message] and "--preset = 'papr'" in message
    assert "paper" in message and not out.exists()


def test_sweep_with_a_preset_stores_the_presets_robot(tmp_path, capsys):
    grid = tmp_path / "grid.toml"
    grid.write_text("[sweep]\nFe = { values = [0.0, 6.0] }\nFc = { values = [0.0, 10.0] }\n")
    assert main(["sweep", str(grid), "--preset", "paper", "--out", str(tmp_path / "run")]) == 0
    capsys.readouterr()
    with xr.open_dataset(tmp_path / "run" / "workspace.nc") as workspace:
        bending = workspace.attrs["bending_stiffness"]
    assert bending == preset_data("paper")["robot"]["stiffness"]["bending"]


def test_the_fine_mesh_preset_is_the_mesh_study_s_walls_h_2_and_edges_h_4():
    # its header quotes the mesh study's (walls, edges) = (1.5, 0.75) mm row at h = 3 mm: the
    # preset keeps h and the default's reinforcement, so only these two sizes may differ
    config = load_config(None, preset="fine-mesh")
    default = default_config()
    assert config.fem.mesh_size == default.fem.mesh_size == 0.003
    assert config.fem.chamber_mesh_size == default.fem.mesh_size / 2
    assert config.fem.corner_mesh_size == default.fem.mesh_size / 4
    assert config.fem.model_copy(update={"chamber_mesh_size": None,
                                         "corner_mesh_size": None}) == default.fem
