"""How sure the page is: the uncertainty budget, its card, and the bands on the figures.

The run below is conftest's synthetic run (L = 112 mm; Fe = 0, 1.5, 3, 4.5, 6 N; Fc = 0, 2,
..., 10 N; the case (6, 10) N not converged) with, written here by hand:

- workspace.nc's [uncertainty] band: ux ± 1 mm and uz ± 0.5 mm at every case, but ux from
  -1 to +4 mm at (Fe, Fc) = (4.5, 4) N: the parameters' half width is 2.5 mm there, in x;
- validation.nc (conftest's three points, FEM tip = rod tip + (0.6, 0, -0.4) mm times 1, 2, 3,
  the third not converged): the model form is 2 * sqrt(0.52) = 1.4422 mm at the second point,
  (3, 6) N; [fem.bands]' tip_error_percent_length spans -0.1/+0.3, -0.2/+0.6 and -2/+8 % of L
  about the three points' values: half spreads 0.2, 0.4 and (not converged) 5 % of L, so the
  FEM band is 0.4 % of L = 0.448 mm at (3, 6) N; the discrepancy model's sd is 0.1 mm but
  0.5 mm in ux at (6, 5) N, so 1.96 sd = 0.98 mm there, its leave-one-out coverage 8 of 9;
- fit.json's conformal blocks: ux 0.2 mm mean / 0.3 mm max (2 held-out cases, coverage 1),
  uz 0.1 / 0.6 mm (coverage 0.5): the surrogate's half width is 0.6 mm, in z.

So the parameters dominate (2.5 mm), then the model form (1.44 mm), the surrogate (0.6 mm) and
the FEM band (0.448 mm).
"""

from __future__ import annotations

import html
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from matplotlib.container import ErrorbarContainer

from reports import workspace3d
from reports.data import load_run
from reports.figures import surfaces, workspace_lines
from reports.page import uncertainty
from reports.page.figure_list import plots

from .conftest import LENGTH, make_run, quick_report, write_surrogates

WIDE = (3, 2)  # (Fe, Fc) = (4.5, 4) N: the widest band, in x


def _text(index: Path) -> str:
    return html.unescape(" ".join(index.read_text(encoding="utf-8").split()))


def _add_band(run: Path) -> None:
    path = run / "workspace.nc"
    with xr.open_dataset(path) as ds:
        ws = ds.load()
    dims = ("Fe", "Fc")
    ux, uz = ws["ux"].values, ws["uz"].values
    high_x = ux + 1e-3
    high_x[WIDE] = ux[WIDE] + 4e-3
    for name, values in (("ux_low", ux - 1e-3), ("ux_high", high_x),
                         ("uy_low", ws["uy"].values), ("uy_high", ws["uy"].values),
                         ("uz_low", uz - 0.5e-3), ("uz_high", uz + 0.5e-3)):
        ws[name] = (dims, values, {"units": "m"})
    ws["stable_fraction"] = (dims, np.ones(ux.shape), {"units": "1"})
    ws["converged_fraction"] = (dims, np.ones(ux.shape), {"units": "1"})
    ws.attrs["uncertainty"] = json.dumps({"from": None, "samples": 64, "seed": 0, "level": 0.95,
                                          "robot.bending_gain": {"normal": [1.0, 0.05]}})
    ws.attrs["uncertainty_inputs"] = json.dumps(["robot.bending_gain"])
    ws.attrs["uncertainty_fixed"] = "[]"
    ws.attrs["uncertainty_method"] = "scrambled Sobol points"
    ws.to_netcdf(path)


def _add_conformal(run: Path) -> None:
    fit = json.loads((run / "fit.json").read_text())
    for name, mean, worst, coverage in (("ux", 0.2e-3, 0.3e-3, 1.0), ("uz", 0.1e-3, 0.6e-3, 0.5)):
        fit["outputs"][name]["conformal"] = {
            "method": "jackknife+", "level": 0.95, "half_width_mean": mean,
            "half_width_max": worst, "held_out": {"cases": 2, "coverage": coverage}}
    (run / "fit.json").write_text(json.dumps(fit))
    write_surrogates(run)


def _add_fem_uncertainty(run: Path) -> None:
    path = run / "validation.nc"
    with xr.open_dataset(path) as ds:
        val = ds.load()
    pct = val["tip_error_percent_length"].values
    for name in ("tip_error_percent_length", "identified_tip_error_percent_length"):
        val[name] = ("point", pct, {"units": "%"})
        val[f"{name}_low"] = ("point", pct - [0.1, 0.2, 2.0], {"units": "%"})
        val[f"{name}_high"] = ("point", pct + [0.3, 0.6, 8.0], {"units": "%"})
    val = val.assign_coords(variant=("variant", ["fem.hoop_modulus=5e+06",
                                                 "fem.hoop_modulus=2e+07"]))
    val.attrs["band_inputs"] = json.dumps({"fem.hoop_modulus": [5e6, 2e7], "fem.mesh_size": []})
    grid = ("grid_Fe", "grid_Fc")
    sd = np.full((3, 3), 0.1e-3)
    sd_x = sd.copy()
    sd_x[2, 1] = 0.5e-3  # (6, 5) N
    corrected = np.zeros((3, 3))
    val["discrepancy_ux"] = (grid, corrected, {"units": "m"})
    val["discrepancy_ux_sd"] = (grid, sd_x, {"units": "m"})
    val["discrepancy_uz"] = (grid, corrected, {"units": "m"})
    val["discrepancy_uz_sd"] = (grid, sd, {"units": "m"})
    for name in ("ux", "uz"):
        val[f"corrected_{name}"] = (grid, corrected, {"units": "m"})
        val[f"corrected_{name}_low"] = (grid, corrected - 1e-3, {"units": "m"})
        val[f"corrected_{name}_high"] = (grid, corrected + 1e-3, {"units": "m"})
    val = val.assign_coords(grid_Fe=("grid_Fe", [0.0, 3.0, 6.0]),
                            grid_Fc=("grid_Fc", [0.0, 5.0, 10.0]))
    val.attrs["discrepancy"] = json.dumps({"method": "Gaussian process", "outputs": ["ux", "uz"],
                                           "loo": {"points": 9, "coverage": 8 / 9,
                                                   "level": 0.95}})
    val.to_netcdf(path)


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """conftest's run with fit and validation and none of the uncertainty."""
    return make_run(tmp_path_factory.mktemp("budget") / "base")


@pytest.fixture(scope="module")
def banded(base: Path) -> Path:
    """The base run with every source of the budget assessed."""
    run = base.parent / "banded"
    shutil.copytree(base, run)
    _add_band(run)
    _add_conformal(run)
    _add_fem_uncertainty(run)
    return run


@pytest.fixture(scope="module")
def banded_page(banded: Path) -> str:
    return _text(quick_report(banded))


@pytest.fixture(scope="module")
def plain_page(base: Path) -> str:
    """The page of a run folder of workspace.nc alone, as an older softreach wrote it."""
    run = base.parent / "plain"
    run.mkdir()
    shutil.copyfile(base / "workspace.nc", run / "workspace.nc")
    return _text(quick_report(run))


def _source(run: Path, key: str) -> uncertainty.Source:
    budget = uncertainty.section(load_run(run))
    return next(s for s in budget["sources"] if s.key == key)


def _summary(page: str) -> str:
    start = page.index('<section id="findings">')
    return page[start : page.index("</section>", start)]


def test_the_parameters_are_the_widest_half_band_of_x_and_z_over_the_grid(banded: Path) -> None:
    source = _source(banded, "parameters")
    assert source.half_width == pytest.approx(2.5e-3)
    assert source.where == "Fe = 4.5 N, Fc = 4 N, in x"


def test_the_parameters_are_given_in_percent_of_the_length_too(banded: Path) -> None:
    assert _source(banded, "parameters").percent == pytest.approx(100 * 2.5e-3 / LENGTH)


def test_the_model_form_is_the_largest_tip_error_of_a_converged_point(banded: Path) -> None:
    source = _source(banded, "model_form")
    assert source.half_width == pytest.approx(2 * np.sqrt(0.52) * 1e-3)
    assert source.where == "Fe = 3 N, Fc = 6 N"


def test_the_discrepancy_is_1_96_sd_where_its_sd_is_largest(banded: Path) -> None:
    found = uncertainty.discrepancy(load_run(banded), LENGTH)
    assert found is not None
    assert found["half_width"] == pytest.approx(1.959964 * 0.5e-3, rel=1e-6)
    assert (found["Fe"], found["Fc"], found["axis"]) == (6.0, 5.0, "x")
    assert (found["points"], found["coverage"]) == (9, pytest.approx(8 / 9))


def test_the_fem_band_is_half_the_widest_spread_of_a_converged_point(banded: Path) -> None:
    source = _source(banded, "fem_band")
    assert source.percent == pytest.approx(0.4)
    assert source.half_width == pytest.approx(0.4e-2 * LENGTH)
    assert source.where == "Fe = 3 N, Fc = 6 N"


def test_the_surrogate_is_the_widest_conformal_half_width_of_ux_and_uz(banded: Path) -> None:
    source = _source(banded, "surrogate")
    assert source.half_width == pytest.approx(0.6e-3)
    assert "in z" in source.where


def test_the_fem_mesh_is_stated_from_its_source_not_computed(banded: Path) -> None:
    source = _source(banded, "fem_mesh")
    assert source.stated and not source.ranked
    assert source.percent == 0.34 and "docs/femcheck.md" in source.what


def test_the_dominant_source_is_the_largest_assessed_one(banded: Path) -> None:
    budget = uncertainty.section(load_run(banded))
    assert budget["dominant"].key == "parameters"
    assert budget["not_assessed"] == []


def test_the_card_names_the_dominant_source_with_its_numbers(banded_page: str) -> None:
    assert ("largest: parameters, ± 2.5 mm = 2.2 % of L at Fe = 4.5 N, Fc = 4 N, in x"
            in _summary(banded_page))


def test_the_card_lists_the_other_sources_largest_first(banded_page: str) -> None:
    assert ("Beside it: model form 1.44 mm = 1.3 % of L; surrogate ± 0.6 mm = 0.54 % of L; "
            "FEM reinforcement band ± 0.448 mm = 0.4 % of L." in _summary(banded_page))


def test_the_card_gives_what_the_discrepancy_model_leaves(banded: Path) -> None:
    data = load_run(banded)
    ws = data.workspace
    for name in ("ux_low", "ux_high", "uz_low", "uz_high"):  # the model form now dominates
        del ws[name]
    _, meaning, _ = uncertainty.finding_text(uncertainty.section(data))
    assert "± 0.98 mm = 0.87 % of L is left at 95 %" in meaning
    assert "cover 88.9 % of 9 FEM points" in meaning


def test_without_the_band_the_parameters_are_named_not_assessed(banded: Path) -> None:
    data = load_run(banded)
    for name in ("ux_low", "ux_high", "uz_low", "uz_high"):
        del data.workspace[name]
    headline, meaning, bad = uncertainty.finding_text(uncertainty.section(data))
    assert headline.startswith("largest: model form, 1.44 mm")
    assert "Not assessed, so possibly larger: parameters — no [uncertainty] in the config." in (
        meaning)
    assert bad


def test_the_band_holds_the_nominal_tip_at_every_converged_case(banded: Path) -> None:
    checks = uncertainty.section(load_run(banded))["checks"]
    assert checks[0] == {"text": "The nominal tip (workspace.nc ux, uz) lies inside the "
                                 "parameter band at 29 of 29 converged cases.", "ok": True}


def test_a_nominal_tip_outside_its_band_is_flagged(banded: Path) -> None:
    data = load_run(banded)
    data.workspace["ux_high"].values[0, 0] = data.workspace["ux"].values[0, 0] - 1e-6
    check = uncertainty.section(data)["checks"][0]
    assert "at 28 of 29 converged cases" in check["text"] and not check["ok"]


def test_a_run_of_workspace_nc_alone_builds_and_says_the_parameters_are_not_assessed(
    plain_page: str,
) -> None:
    assert "not assessed: no [uncertainty] in the config: add an [uncertainty] section" in (
        plain_page)


def test_a_run_of_workspace_nc_alone_assesses_no_source(plain_page: str) -> None:
    assert "no source of the tip's uncertainty assessed" in _summary(plain_page)


def test_every_page_states_the_fem_decisions(plain_page: str) -> None:
    for decision in ("The default 3 mm mesh stays", "labelled simplification",
                     "validated only at the points that set none of its gains",
                     "ten times faster FEM is withdrawn on this machine"):
        assert decision in plain_page


def test_a_fit_without_conformal_blocks_leaves_the_surrogate_not_assessed(base: Path) -> None:
    assert _source(base, "surrogate").missing == "not assessed: fit.json has no conformal block"


def test_a_validation_without_bands_says_the_fem_band_was_not_run(base: Path) -> None:
    assert _source(base, "fem_band").missing == "not run ([fem.bands] is off)"


def _band_segments(fig: object) -> np.ndarray:
    ax = fig.axes[0]  # type: ignore[attr-defined]
    found = [c for c in ax.collections if c.get_gid() == "parameter_band"]
    return np.array(found[0].get_segments()) if found else np.empty((0, 2, 2))


def test_the_workspace_figure_draws_the_band_at_each_converged_tip(banded: Path) -> None:
    segments = _band_segments(workspace_lines(load_run(banded)))
    assert len(segments) == 2 * 29  # a bar in x and one in z at each converged case


def test_the_workspace_figure_draws_the_band_from_its_low_to_its_high_end(banded: Path) -> None:
    data = load_run(banded)
    x, z = (data.workspace[k].values[WIDE] * 1e3 for k in ("x", "z"))
    segments = _band_segments(workspace_lines(data))
    assert np.isclose(segments, [[x - 1.0, z], [x + 4.0, z]]).all(axis=(1, 2)).any()


def test_the_workspace_figure_has_no_band_without_one(base: Path) -> None:
    assert len(_band_segments(workspace_lines(load_run(base)))) == 0


def _draws_error_bars(fig: object) -> bool:
    return any(
        any(isinstance(c, ErrorbarContainer) for c in ax.containers)
        or any(c.get_gid() == "parameter_band" for c in ax.collections)
        for ax in fig.axes  # type: ignore[attr-defined]
    )


@pytest.mark.parametrize("with_bands", [False, True])
def test_no_caption_promises_error_bars_that_are_not_drawn(
    base: Path, banded: Path, with_bands: bool
) -> None:
    data = load_run(banded if with_bands else base)
    if not with_bands:  # the figure of each rod's error, with no band to draw
        val = data.validation
        val["identified_tip_error_percent_length"] = val["tip_error_percent_length"]
    promised = [p for p in plots(data, 2) if "error bar" in p.caption.lower()]
    assert [p.name for p in promised] == (["workspace", "validation_rods"] if with_bands
                                          else [])
    for plot in promised:
        assert _draws_error_bars(plot.draw()), plot.name


def test_fig_5_gives_each_polynomial_s_interval_in_its_title_and_caption(banded: Path) -> None:
    data = load_run(banded)
    titles = [ax.get_title() for ax in surfaces(data).axes]
    assert any("95 % interval vs rod: ± 0.6 mm at most" in t for t in titles)
    caption = next(p.caption for p in plots(data, 2) if p.name == "surfaces")
    assert "uz ± 0.6 mm at most (mean ± 0.1 mm)" in caption


LOADS = [
    {"Fe": 0.0, "volume": 3e-6, "volume_cm3": 3.0, "relative_change": 0.0, "shape": [2, 2, 2],
     "valid": True, "volume_low_cm3": 2.5, "volume_high_cm3": 3.5,
     "volume_valid_fraction": 1.0},
    {"Fe": 2.0, "volume": 2e-6, "volume_cm3": 2.0, "relative_change": -1 / 3,
     "shape": [2, 2, 2], "valid": True, "volume_low_cm3": 1.0, "volume_high_cm3": 2.25,
     "volume_valid_fraction": 0.75},
]


def test_the_volume_figure_draws_the_band_from_its_low_to_its_high_end() -> None:
    ax = workspace3d.volume_figure(LOADS).axes[0]
    (bars,) = [c for c in ax.containers if isinstance(c, ErrorbarContainer)]
    ends = sorted(tuple(np.round(seg[:, 1], 9)) for seg in bars.lines[2][0].get_segments())
    assert ends == [(1.0, 2.25), (2.5, 3.5)]


def test_the_volume_figure_has_no_bars_without_a_band() -> None:
    plain = [{k: v for k, v in load.items() if not k.endswith(("_low_cm3", "_high_cm3",
                                                                 "_fraction"))}
             for load in LOADS]
    assert not workspace3d.volume_figure(plain).axes[0].containers


def test_the_3d_page_lists_each_load_s_volume_band(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(workspace3d, "render_workspace3d", lambda layers, path: "no render")
    f = [0.0, 1.0]
    shape = (2, 2, 2, 2)
    dims = ("Fe", "Fc1", "Fc2", "Fc3")
    ws = xr.Dataset({k: (dims, np.zeros(shape)) for k in ("x", "y", "z", "ux")}
                    | {"stable": (dims, np.ones(shape, dtype=np.int8))},
                    coords={"Fe": [0.0, 2.0], "Fc1": f, "Fc2": f, "Fc3": f})
    ws.to_netcdf(tmp_path / "workspace.nc")
    reach = {"chambers": ["Fc1", "Fc2", "Fc3"], "boundary": "faces", "loads": LOADS,
             "volume_band_level": 0.95}
    (tmp_path / "reach3d.json").write_text(json.dumps(reach))
    text = _text(workspace3d.build_workspace3d_page(tmp_path, tmp_path / "report"))
    assert "<th>95 % band [cm³]</th>" in text
    assert "<td>2</td><td>2</td><td>1 – 2.25</td> <td>75 %</td>" in text  # Fe, volume, band


def test_the_inverse_column_is_each_sources_x_part_over_the_tips_sensitivity_to_fc(
        banded: Path, tmp_path: Path) -> None:
    # ux = 2 mm/N * Fc exactly, so dux/dFc = 2 mm/N at every case (central differences are
    # exact on a line): the parameters' widest x half width 2.5 mm moves the force a target x
    # needs by 1.25 N at (4.5, 4) N, the model form's largest converged |diff_x| 1.2 mm by
    # 0.6 N at (3, 6) N, the surrogate's 0.3 mm by 0.15 N anywhere
    run = tmp_path / "linear"
    shutil.copytree(banded, run)
    with xr.open_dataset(run / "workspace.nc") as ds:
        ws = ds.load()
    ws["ux"] = 2e-3 * ws["Fc"] * xr.ones_like(ws["ux"])
    ws.to_netcdf(run / "workspace.nc")
    inverse = uncertainty.section(load_run(run))["inverse"]
    assert inverse["parameters"]["force"] == pytest.approx(1.25, rel=1e-12)
    assert inverse["parameters"]["where"] == "Fe = 4.5 N, Fc = 4 N"
    assert inverse["model_form"]["force"] == pytest.approx(0.6, rel=1e-9)
    assert inverse["model_form"]["where"] == "Fe = 3 N, Fc = 6 N"
    assert inverse["surrogate"]["force"] == pytest.approx(0.15, rel=1e-12)


def test_the_card_names_the_largest_source_of_the_inverse(banded_page: str) -> None:
    assert "For the inverse (the chamber force a target x needs): largest parameters" in (
        banded_page)
