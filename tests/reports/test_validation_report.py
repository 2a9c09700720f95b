"""The validation section for what validate writes beyond the basic comparison: the
FEM-identified rod, a map over the grid ([fem] points = "grid" or a stride) and bands."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from reports.data import load_run
from reports.figures import grid_shape, validation_map, validation_rods
from tests.reports.conftest import make_run, quick_report


def _text(index: Path) -> str:
    return " ".join(index.read_text(encoding="utf-8").split())


@pytest.fixture(scope="module")
def mapped_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run whose validation.nc is a 2 x 2 map with both rods' errors and bands."""
    run = make_run(tmp_path_factory.mktemp("mapped") / "run")
    path = run / "validation.nc"
    with xr.open_dataset(path) as ds:
        val = ds.load().isel(point=[0, 1, 0, 1])
    ws = xr.open_dataset(run / "workspace.nc")
    fe, fc = ws["Fe"].values[[0, -1]], ws["Fc"].values[[0, -1]]
    val = val.assign_coords(point=np.arange(4))
    val["Fe"].values[:] = np.repeat(fe, 2)
    val["Fc"].values[:] = np.tile(fc, 2)
    val["converged"].values[:] = 1
    val["reason"].values[:] = ""
    val["vtu_file"] = ("point", np.array([""] * 4, dtype=object))
    val.attrs["vtu_files"] = "[]"
    val.attrs["grid_shape"] = [2, 2]
    percent = np.array([0.0, 1.0, 2.0, 3.0])
    val["tip_error_percent_length"].values[:] = percent
    val["identified_tip_error_percent_length"] = ("point", percent / 4, {"units": "%"})
    for name in ("tip_error_percent_length", "identified_tip_error_percent_length"):
        val[f"{name}_low"] = ("point", val[name].values * 0.5, {"units": "%"})
        val[f"{name}_high"] = ("point", val[name].values * 1.5, {"units": "%"})
    val.attrs["identified_rod"] = json.dumps({"bending": {"value": 0.03, "units": "N m^2"}})
    val.attrs["geometric_rod"] = json.dumps({"bending": {"value": 0.02, "units": "N m^2"}})
    val = val.assign_coords(variant=("variant", np.array(["a=1", "a=2"], dtype=object)))
    val.to_netcdf(path)
    return run


def test_a_map_run_draws_each_rod_s_error_over_the_grid(mapped_run: Path) -> None:
    data = load_run(mapped_run)
    assert grid_shape(data.validation) == (2, 2)
    fig = validation_map(data)
    maps = [ax for ax in fig.axes if ax.collections and ax.get_label() != "<colorbar>"]
    assert [ax.get_title() for ax in maps] == ["geometry-derived rod: max 3 % of L",
                                               "FEM-identified rod: max 0.75 % of L"]


def test_the_rods_figure_shows_the_band_as_error_bars(mapped_run: Path) -> None:
    fig = validation_rods(load_run(mapped_run))
    ax = fig.axes[0]
    caps = [line for line in ax.lines if line.get_linestyle() == "None"]
    # each bar with a band gets its two caps: 2 rods x 4 points x 2
    assert sum(len(line.get_xdata()) for line in caps) == 2 * 4 * 2


def test_the_page_has_the_identified_rod_the_bands_and_their_spread(mapped_run: Path) -> None:
    text = _text(quick_report(mapped_run))
    assert "FEM-identified" in text
    # a map run shows each rod's error as a map, not as bars per point
    assert "validation_map.png" in text and "validation_rods.png" not in text
    assert "<td>1.5</td>" in text  # identified EI over the geometry-derived one
    assert "spread over the uncertain FEM inputs" in text
    assert "error spans 1.5–4.5 % of L" in text  # the worst point's (3 %) band


@pytest.fixture(scope="module")
def gain_law_run(mapped_run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The mapped run with the rod of the FEM's gain law: its node at (Fe, Fc) = (0, max) has
    the largest error (a node is matched by construction in a real run; here it tells the
    finding's held-out maximum from the map's)."""
    run = make_run(tmp_path_factory.mktemp("gain_law") / "run")
    with xr.open_dataset(mapped_run / "validation.nc") as ds:
        val = ds.load()
    val["gain_law_tip_error_percent_length"] = ("point", np.array([0.0, 0.9, 0.5, 0.25]),
                                                {"units": "%"})
    val["gain_law_node"] = ("point", np.array([0, 1, 0, 0], dtype=np.int8), {"units": "1"})
    fc = float(val["Fc"].values.max())
    val.attrs["gain_law"] = json.dumps({"chamber_force": {"value": [0.0, fc], "units": "N"},
                                        "bending_gain": {"value": [1.25, 1.625], "units": "1"},
                                        "axial_gain": {"value": [1.125, 1.5], "units": "1"}})
    val.to_netcdf(run / "validation.nc")
    return run


def test_a_gain_law_run_maps_the_third_rod_and_lists_the_law_s_nodes(gain_law_run: Path) -> None:
    fig = validation_map(load_run(gain_law_run))
    maps = [ax for ax in fig.axes if ax.collections and ax.get_label() != "<colorbar>"]
    assert maps[-1].get_title() == "identified rod, FEM gain law: max 0.9 % of L"
    text = _text(quick_report(gain_law_run))
    assert "The FEM's gain law" in text
    assert "<td>1.625</td><td>1.5</td>" in text  # the node at the largest Fc
    # the finding names the worst held-out point (0.5 %), not the node (0.9 %)
    assert "with them it is at most 0.5 % of L off at the" in text
