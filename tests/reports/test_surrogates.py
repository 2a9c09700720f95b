"""The polynomials the report draws come from surrogates.nc (the fit stage's evaluation): what
the report checks of it and of fit.json, and a run folder without it (an older softreach's, or
a fit.json written by hand)."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from reports import ReportError, figures
from reports.data import load_run
from reports.surrogates import on_fine_grid

from .conftest import make_run, quick_report, write_surrogates

LEFT_OUT = ("surfaces", "error_maps", "study_difference")
"""The figures drawn from the evaluated polynomials."""


@pytest.fixture(scope="module")
def older_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run folder with fit.json (and its study block) but no surrogates.nc, and its report."""
    run = make_run(tmp_path_factory.mktemp("older") / "run", validation=False)
    (run / "surrogates.nc").unlink()
    quick_report(run)
    return run


def _text(run: Path) -> str:
    return " ".join((run / "report" / "index.html").read_text(encoding="utf-8").split())


def test_without_surrogates_nc_the_figures_of_the_polynomials_are_left_out(
    older_run: Path,
) -> None:
    images = set(re.findall(r'<img src="([^"]+)"', _text(older_run)))
    for name in LEFT_OUT:
        assert f"{name}.png" not in images
        assert not (older_run / "report" / f"{name}.png").exists()
    assert {"workspace.png", "cv.png", "centerlines.png"} <= images


def test_without_surrogates_nc_the_page_names_the_file_and_the_command(older_run: Path) -> None:
    text = _text(older_run)
    note = "No <code>surrogates.nc</code> in this run folder"
    assert text.count(note) == 2, "in the study's section and the surrogates' section"
    assert text.count("run <code>softreach fit DIR/workspace.nc --out DIR</code>") == 2


def test_without_surrogates_nc_the_study_s_dashed_lines_are_left_out(older_run: Path) -> None:
    fig = figures.workspace_lines(load_run(older_run))
    assert not [ln for ln in fig.axes[0].get_lines() if ln.get_linestyle() == "--"]


def test_without_surrogates_nc_fit_json_s_numbers_are_still_shown(older_run: Path) -> None:
    fit = json.loads((older_run / "fit.json").read_text())
    text = _text(older_run)
    study = fit["study"]["outputs"]["x"]
    assert f"{study['rmse'] * 1e3:.3g} mm RMS" in text  # the study's comparison, as stored
    for out in fit["outputs"].values():
        assert f"{out['rmse'] * 1e3:.4g}" in text
    assert "(differs from fit.json)" not in text, "no RMSE recomputed, so no disagreement"


def test_surrogates_nc_of_another_grid_is_a_report_error(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory(fit=False, validation=False)
    other = run_factory(validation=False, n_fc=7)
    (run / "fit.json").write_text((other / "fit.json").read_text())
    (run / "surrogates.nc").write_bytes((other / "surrogates.nc").read_bytes())
    with pytest.raises(ReportError, match="the workspace's Fc"):
        load_run(run)


def test_surrogates_nc_lacking_an_output_of_fit_json_is_a_report_error(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory(validation=False)
    with xr.open_dataset(run / "surrogates.nc") as stored:
        fewer = stored.drop_vars("uz_fine").load()
    fewer.to_netcdf(run / "surrogates.nc")
    with pytest.raises(ReportError, match="uz_fine"):
        load_run(run)


def test_surrogates_nc_of_an_edited_fit_json_is_a_report_error(
    run_factory: Callable[..., Path],
) -> None:
    # the polynomials drawn must be those of the fit.json shown: an edited coefficient (a
    # valid file) leaves a surrogates.nc whose recorded digest is of the old text
    run = run_factory(validation=False)
    fit = json.loads((run / "fit.json").read_text())
    fit["outputs"]["ux"]["coefficients"][0] += 1e-3
    (run / "fit.json").write_text(json.dumps(fit, indent=2) + "\n")
    with pytest.raises(ReportError, match="fit_sha256"):
        load_run(run)


def test_a_coefficient_list_one_short_is_a_report_error(run_factory: Callable[..., Path]) -> None:
    run = run_factory(validation=False)
    fit = json.loads((run / "fit.json").read_text())
    fit["outputs"]["uz"]["coefficients"].pop()
    (run / "fit.json").write_text(json.dumps(fit))
    with pytest.raises(ReportError, match="outputs.uz.coefficients"):
        load_run(run)


def test_the_drawn_surface_is_the_stored_polynomial_on_30_by_30_loads_over_the_grid(
    run_factory: Callable[..., Path],
) -> None:
    # a plane written into fit.json: surrogates.nc (as the fit stage writes it) holds that plane
    run = run_factory(validation=False)
    fit = json.loads((run / "fit.json").read_text())
    fit["outputs"]["ux"]["coefficients"] = [2e-3, 1e-4, -3e-4] + [0.0] * 7  # [m, m/N]
    (run / "fit.json").write_text(json.dumps(fit))
    write_surrogates(run)
    data = load_run(run)
    assert data.surrogates is not None
    fe, fc, values = on_fine_grid(data.surrogates, "ux")
    expected_fe, expected_fc = np.meshgrid(
        np.linspace(0.0, 6.0, 30), np.linspace(0.0, 10.0, 30), indexing="ij"
    )  # the synthetic sweep's box, 0-6 N x 0-10 N
    np.testing.assert_allclose(fe, expected_fe, rtol=0, atol=1e-15)
    np.testing.assert_allclose(fc, expected_fc, rtol=0, atol=1e-15)
    np.testing.assert_allclose(values, 2e-3 + 1e-4 * fe - 3e-4 * fc, rtol=0, atol=1e-15)
