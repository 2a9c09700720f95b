"""Specifications of the report: what `reports.build_report` must write and show."""

from __future__ import annotations

import doctest
import importlib.util
import json
import re
import shutil
from collections.abc import Callable
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

import reports
import reports.data
import reports.errors
import reports.fem_meshes
import reports.fit_checks
import reports.grids
import reports.html
import reports.render3d
import reports.surrogates
from reports import ReportError, build_report

from .conftest import LENGTH, TABLE_1, TABLE_2, quick_report, write_surrogates

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class _Page(HTMLParser):
    """Collect image sources, script tags and external references of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.scripts = 0
        self.links: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = dict(attrs)
        if tag == "img":
            self.images.append(values.get("src") or "")
        if tag == "script":
            self.scripts += 1
        for key in ("href", "src"):
            if values.get(key):
                self.links.append(str(values[key]))


def _parse(index: Path) -> _Page:
    page = _Page()
    page.feed(index.read_text(encoding="utf-8"))
    return page


def test_report_is_written_where_promised(full_report: Path) -> None:
    assert full_report.name == "index.html"
    assert full_report.parent.name == "report"
    assert not list(full_report.parent.parent.glob(".report-*")), "temporary folders left"


def test_every_image_is_an_existing_nonempty_png_beside_the_page(full_report: Path) -> None:
    page = _parse(full_report)
    assert len(page.images) >= 9
    for src in page.images:
        assert "/" not in src and ":" not in src, f"{src} is not a file beside index.html"
        path = full_report.parent / src
        assert path.is_file(), src
        assert path.stat().st_size > 1000, src
        assert path.read_bytes()[:8] == PNG_SIGNATURE, src


def test_page_is_self_contained(full_report: Path) -> None:
    page = _parse(full_report)
    assert page.scripts == 0
    for link in page.links:
        assert not link.startswith(("http:", "https:", "//", "file:", "/")), link
        if not link.startswith("#"):
            # beside the page, or (the "Files" list) one of the run folder's own files
            inside = link.removeprefix("../")
            assert ".." not in inside, f"{link} is outside the run folder"
            assert (full_report.parent / link).is_file(), link
    assert "coefficients.csv" in page.links


def test_page_shows_the_study_figures_and_tables(full_report: Path) -> None:
    html = full_report.read_text(encoding="utf-8")
    srcs = set(_parse(full_report).images)
    for name in (
        "centerlines.png",
        "workspace.png",
        "surfaces.png",
        "cv.png",
        "error_maps.png",
        "validation_map.png",
        "validation_tips.png",
    ):
        assert name in srcs, name
    assert any(s.startswith("render_fem_") for s in srcs)
    for text in (
        "Fig. 4A",
        "Fig. 4B",
        "Fig. 5",
        "Table 1",
        "Table 2",
        "Cross-validation",
        "Rod vs FEM",
        "Timings",
        "Versions",
        "Resolved configuration",
    ):
        assert text in html, text


def test_3d_renders_are_not_blank(full_report: Path) -> None:
    renders = sorted(full_report.parent.glob("render_*.png"))
    assert len(renders) >= 2
    for path in renders:
        img = imread(path)[..., :3]
        background = img[0, -1]
        differs = np.any(np.abs(img - background) > 0.05, axis=-1)
        assert differs.mean() > 0.02, f"{path.name} is (nearly) blank"


def _cubic(c: list[float], fe: np.ndarray, fc: np.ndarray) -> np.ndarray:
    """Eq. (14) written out."""
    return (
        c[0] + c[1] * fe + c[2] * fc + c[3] * fe**2 + c[4] * fe * fc + c[5] * fc**2
        + c[6] * fe**3 + c[7] * fe**2 * fc + c[8] * fe * fc**2 + c[9] * fc**3
    )  # fmt: skip


def _table_cells(html: str, caption: str) -> list[str]:
    """The texts of the <td> cells of the table with ``caption``, in reading order."""
    start = html.index(f"<caption>{caption}")
    return re.findall(r"<td[^>]*>(.*?)</td>", html[start : html.index("</table>", start)])


@pytest.fixture(scope="module")
def exact_fit_page(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The page of a run whose cubic fit is known in closed form (whitespace collapsed).

    Every case converged, ux and uz are the study's Tables 1 and 2 plus d w(i), w = (1, -4, 6,
    -4, 1) over the five equally spaced Fe: the fourth difference, orthogonal on this grid to
    every Fe^p Fc^q with p <= 3, so the least-squares cubic is the table itself and its
    residual is d w, of RMS d sqrt(70 / 5) = d sqrt(14) and maximum 6 d. d sqrt(14) = 0.1 mm
    for ux, 0.25 mm for uz.
    """
    import xarray as xr

    from .conftest import make_fit, make_run

    run = make_run(tmp_path_factory.mktemp("exact") / "run", fit=False, validation=False)
    with xr.open_dataset(run / "workspace.nc") as ds:
        ws = ds.load()
    fe, fc = np.meshgrid(ws["Fe"].values, ws["Fc"].values, indexing="ij")
    w = np.array([1.0, -4.0, 6.0, -4.0, 1.0])[:, None]
    ws["converged"][:] = 1
    ws["ux"][:] = _cubic(TABLE_1, fe, fc) + 1e-4 / np.sqrt(14.0) * w
    ws["uz"][:] = _cubic(TABLE_2, fe, fc) + 2.5e-4 / np.sqrt(14.0) * w
    ws["x"][:] = ws["ux"].values
    ws["z"][:] = ws["uz"].values - LENGTH
    ws.to_netcdf(run / "workspace.nc")
    make_fit(run / "fit.json", ws)
    return " ".join(quick_report(run).read_text(encoding="utf-8").split())


def test_numbers_on_the_page_come_from_the_files(exact_fit_page: str) -> None:
    html = exact_fit_page
    assert ">1.25<" in html  # solve_time attribute of workspace.nc
    # RMSE d sqrt(14) and max 6 d in mm: ux 0.1 and 0.6 / sqrt(14) = 0.1604, uz 0.25 and
    # 1.5 / sqrt(14) = 0.4009 (order 3, 10 terms)
    assert '<tr><td class="l">ux</td><td>3</td><td>10</td><td>0.1</td> <td>0.1604</td>' in html
    assert '<tr><td class="l">uz</td><td>3</td><td>10</td><td>0.25</td> <td>0.4009</td>' in html
    # conftest's fit.json states the extrapolation RMSE and max as 8 and 10 times the fit's
    assert "<td>0.8</td><td>1.604</td></tr>" in html
    assert "<td>2</td><td>4.009</td></tr>" in html
    # our order-3 coefficients, beside the study's in its Tables 1-2 table, are the tables
    # themselves, to four digits (m·10^e below 1e-4, minus U+2212); columns: c_k, term,
    # units, study x, ours x, study z, ours z
    cells = _table_cells(html, "Tables 1–2 beside our order-3 coefficients")
    assert cells[4::7] == [
        "0.00053", "−0.001239", "0.00431", "0.0005059", "−0.0008825",
        "−1.349·10<sup>−5</sup>", "−5.366·10<sup>−5</sup>", "6.66·10<sup>−5</sup>",
        "4.519·10<sup>−6</sup>", "−5.082·10<sup>−7</sup>",
    ]  # fmt: skip
    assert cells[6::7] == [
        "−0.0003464", "−0.0007543", "0.0002173", "0.0001893", "−0.0002307",
        "9.324·10<sup>−5</sup>", "−2.785·10<sup>−5</sup>", "3.801·10<sup>−5</sup>",
        "−1.54·10<sup>−5</sup>", "−3.171·10<sup>−8</sup>",
    ]  # fmt: skip
    assert "(differs from fit.json)" not in html, "coefficients do not reproduce the stored RMSE"


def test_non_converged_cases_are_shown_as_such(full_report: Path) -> None:
    html = " ".join(full_report.read_text(encoding="utf-8").split())
    assert "1 of 30 rod cases did not converge" in html
    assert html.count("NOT converged</td>") == 1
    assert "newton diverged" in html  # the FEM point that failed, with its reason
    assert "did NOT converge" in html


def test_user_strings_are_escaped(run_factory: Callable[..., Path]) -> None:
    evil = "<script>alert('x')</script>"
    run = run_factory(title=evil, fit=False, validation=False, extra={"note": evil, evil: 1})
    html = quick_report(run).read_text(encoding="utf-8")
    assert "<script" not in html.lower()
    assert "&lt;script&gt;" in html


def test_without_validation_the_page_says_no_fem_validation(
    run_factory: Callable[..., Path],
) -> None:
    index = quick_report(run_factory(fit=False, validation=False))
    html = " ".join(index.read_text(encoding="utf-8").split())
    assert "No FEM validation was run" in html
    assert not (index.parent / "validation_map.png").exists()


def test_without_fit_the_page_says_so(run_factory: Callable[..., Path]) -> None:
    index = quick_report(run_factory(fit=False, validation=False))
    html = index.read_text(encoding="utf-8")
    assert "No fit.json" in html
    assert "surfaces.png" not in html
    assert "centerlines.png" in html


def test_without_held_out_points_only_the_box_is_marked(run_factory: Callable[..., Path]) -> None:
    run = run_factory(validation=False)
    fit = json.loads((run / "fit.json").read_text())
    for out in fit["outputs"].values():
        del out["interpolation"]["points"]
    (run / "fit.json").write_text(json.dumps(fit))
    write_surrogates(run)  # of the edited fit.json, as `softreach fit` writes them together
    html = " ".join(quick_report(run).read_text(encoding="utf-8").split())
    assert "does not list the held-out points" in html


def test_missing_workspace_is_a_report_error(tmp_path: Path) -> None:
    with pytest.raises(ReportError) as err:
        build_report(tmp_path)
    assert err.value.key == "run_dir"
    assert "workspace.nc" in err.value.allowed
    assert not (tmp_path / "report").exists()


def test_workspace_missing_a_variable_is_a_report_error(run_factory: Callable[..., Path]) -> None:
    import xarray as xr

    run = run_factory(fit=False, validation=False)
    with xr.open_dataset(run / "workspace.nc") as ds:
        reduced = ds.drop_vars("uz").load()
    reduced.to_netcdf(run / "workspace.nc")
    with pytest.raises(ReportError, match="uz"):
        build_report(run)


def test_rebuild_replaces_the_old_report(run_factory: Callable[..., Path]) -> None:
    run = run_factory(fit=False, validation=False)
    first = quick_report(run)
    (first.parent / "stale.png").write_bytes(b"old")
    second = quick_report(run)
    assert second == first
    assert not (second.parent / "stale.png").exists()
    assert not list(run.glob(".report-*"))


def test_bad_terms_in_fit_json_are_a_report_error(run_factory: Callable[..., Path]) -> None:
    run = run_factory(validation=False)
    fit = json.loads((run / "fit.json").read_text())
    fit["outputs"]["ux"]["terms"][7] = "Fe^2*P"
    (run / "fit.json").write_text(json.dumps(fit))
    with pytest.raises(ReportError, match="terms"):
        quick_report(run)


def test_cli_prints_a_report_error_as_one_line_and_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from pipelines.cli import main

    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"softreach report: error: run_dir = {str(tmp_path)!r}: " + err[0].split(": ")[-1]
    ]
    assert "workspace.nc" in err[0]


def test_surrogate_on_grid_is_the_cubic_written_out(run_factory: Callable[..., Path]) -> None:
    # Table 1 of the study as a fit.json output: the report must draw Eq. (14) exactly, as
    # the fit stage writes it into surrogates.nc.
    table_1 = [0.00053, -0.001239, 0.00431, 0.0005059, -0.0008825,
               -1.349e-5, -5.366e-5, 6.66e-5, 4.519e-6, -5.082e-7]  # fmt: skip
    run = run_factory(validation=False)
    fit = json.loads((run / "fit.json").read_text())
    fit["outputs"]["ux"]["coefficients"] = table_1
    (run / "fit.json").write_text(json.dumps(fit))
    write_surrogates(run)
    data = reports.data.load_run(run)
    fe, fc = np.meshgrid(data.workspace["Fe"].values, data.workspace["Fc"].values, indexing="ij")
    c = table_1
    expected = (
        c[0] + c[1] * fe + c[2] * fc + c[3] * fe**2 + c[4] * fe * fc + c[5] * fc**2
        + c[6] * fe**3 + c[7] * fe**2 * fc + c[8] * fe * fc**2 + c[9] * fc**3
    )  # fmt: skip
    got = reports.grids.surrogate_on_grid(data, "ux")
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-15)


def test_report_recomputes_the_stored_rmse_from_the_coefficients(full_report: Path) -> None:
    # conftest fits with plain monomial least squares; the report's evaluation must give the
    # same residuals (to round-off), independent of how it evaluates the polynomial.
    run = full_report.parent.parent
    data = reports.data.load_run(run)
    fit = json.loads((run / "fit.json").read_text())
    ok = reports.grids.converged_grid(data)
    for name, out in fit["outputs"].items():
        err = reports.grids.surrogate_on_grid(data, name) - reports.grids.output_on_grid(data, name)
        rmse = float(np.sqrt(np.mean(err[ok] ** 2)))
        assert rmse == pytest.approx(out["rmse"], rel=1e-6)


def test_pressure_column_comes_from_the_workspace_file(run_factory: Callable[..., Path]) -> None:
    import xarray as xr

    run = run_factory(fit=False, validation=False)
    with xr.open_dataset(run / "workspace.nc") as ds:
        ws = ds.load()
    # Deliberately not Fc / chamber_area: the report must show the file's numbers.
    ws["chamber_pressure"] = ("Fc", 1000.0 * np.arange(1.0, ws.sizes["Fc"] + 1) + 370.0)
    ws.to_netcdf(run / "workspace.nc")
    html = quick_report(run).read_text(encoding="utf-8")
    assert html.count("<td>1.37</td>") == ws.sizes["Fe"]  # kPa, one row per tip load
    assert html.count("<td>6.37</td>") == ws.sizes["Fe"]


def test_chamber_layout_is_drawn_only_from_the_file(run_factory: Callable[..., Path]) -> None:
    import xarray as xr

    chambers = {"count": 3, "inner_radius": 0.004, "outer_radius": 0.006, "offset": 0.01}
    robot = {"length": 0.112, "chambers": chambers}
    run = run_factory(fit=False, validation=False, robot=robot)
    index = quick_report(run)
    assert "robot.png" not in _parse(index).images  # no chamber_positions: no drawing
    with xr.open_dataset(run / "workspace.nc") as ds:
        ws = ds.load()
    ws.attrs["chamber_positions"] = [-0.01, 0.0, 0.005, 0.00866, 0.005, -0.00866]
    ws.to_netcdf(run / "workspace.nc")
    index = quick_report(run)
    assert "robot.png" in _parse(index).images
    assert (index.parent / "robot.png").stat().st_size > 1000


def test_the_public_names_of_reports_are_those_the_pipelines_import() -> None:
    # each name once in __all__, defined where the pipelines import it from
    defined_in = {
        "ReportError": "reports.errors",
        "build_comparison": "reports.compare",
        "build_design_page": "reports.design",
        "build_report": "reports.build",
        "build_rows_page": "reports.rows",
        "build_workspace3d_page": "reports.workspace3d",
        "load_members": "reports.compare",
        "plot_tip_history": "reports.trajectory",
    }
    assert reports.__all__ == sorted(defined_in)
    for name, module in defined_in.items():
        assert getattr(reports, name) is getattr(importlib.import_module(module), name)


@pytest.mark.parametrize(
    "module",
    [
        reports.data,
        reports.errors,
        reports.fem_meshes,
        reports.fit_checks,
        reports.grids,
        reports.html,
        reports.render3d,
        reports.surrogates,
    ],
)
def test_docstring_examples(module: object) -> None:
    assert doctest.testmod(module).failed == 0  # type: ignore[arg-type]


def _chromium_checker() -> object:
    script = Path(__file__).parents[2] / "benchmarks" / "report_in_chromium.py"
    spec = importlib.util.spec_from_file_location("report_in_chromium", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")
def test_report_loads_in_headless_chromium(full_report: Path, tmp_path: Path) -> None:
    checker = _chromium_checker()
    result = checker.check_report(full_report.parent.parent, width=1400)  # type: ignore[attr-defined]
    assert result["images"] == len(_parse(full_report).images)
    assert result["failed"] == []
    assert result["summary_bottom"] is not None and result["summary_bottom"] <= 900, (
        "the findings fill the 1400 x 900 top screen"
    )
    assert result["overflow"] == 0, "the page scrolls sideways at 1400 px"
    narrow = checker.check_report(full_report.parent.parent, width=900)  # type: ignore[attr-defined]
    assert narrow["overflow"] == 0, "the page scrolls sideways at 900 px"
    broken = tmp_path / "broken"
    shutil.copytree(full_report.parent, broken / "report")
    (broken / "report" / "cv.png").unlink()
    result = checker.check_report(broken)  # type: ignore[attr-defined]
    assert result["failed"] == ["cv.png"]


def test_extra_swept_dimension_is_sliced_and_said(run_factory: Callable[..., Path]) -> None:
    import xarray as xr

    run = run_factory(fit=False, validation=False)
    with xr.open_dataset(run / "workspace.nc") as ds:
        wider = ds.load().expand_dims(modules=[1, 2])
    wider.to_netcdf(run / "workspace.nc")
    html = " ".join(quick_report(run).read_text(encoding="utf-8").split())
    assert "this report shows the slice at modules = 1" in html


def test_the_check_cases_are_no_swept_dimension(run_factory: Callable[..., Path]) -> None:
    import xarray as xr

    run = run_factory(fit=False, validation=False)
    with xr.open_dataset(run / "workspace.nc") as ds:
        ws = ds.load()
    ws["check_Fe"] = ("check", np.linspace(0.0, 6.0, 7), {"units": "N"})
    ws.to_netcdf(run / "workspace.nc")
    html = " ".join(quick_report(run).read_text(encoding="utf-8").split())
    assert "this report shows the slice" not in html


def test_measured_data_with_only_fe_fc_ux_uz_is_reported(run_factory: Callable[..., Path]) -> None:
    import xarray as xr

    run = run_factory(validation=False)
    with xr.open_dataset(run / "workspace.nc") as ds:
        measured = ds[["ux", "uz"]].load()
    measured.attrs = {}
    measured.to_netcdf(run / "workspace.nc")
    index = quick_report(run)
    html = " ".join(index.read_text(encoding="utf-8").split())
    assert "workspace.nc has no centerline" in html
    assert "has no converged flag" in html
    assert "surfaces.png" in html
    for src in _parse(index).images:
        assert (index.parent / src).stat().st_size > 1000


def test_the_validation_names_its_mesh_sizes_and_that_they_are_not_converged(
        run_factory: Callable[..., Path]) -> None:
    import xarray as xr

    run = run_factory(fit=False)
    path = run / "validation.nc"
    with xr.open_dataset(path) as stored:
        validation = stored.load()
    validation.attrs.update(chamber_mesh_size=0.001, corner_mesh_size=0.0005)
    validation.to_netcdf(path)
    html = " ".join(quick_report(run).read_text(encoding="utf-8").split())
    assert "Mesh size 2 mm (chamber walls 1 mm, re-entrant edges 0.5 mm)" in html
    assert "tip is 2.2 % of |u| from the converged one" in html  # stated, in the budget


def test_a_validation_file_from_before_the_refinement_attrs_names_the_mesh_size_for_them(
        run_factory: Callable[..., Path]) -> None:
    import reports.page.validation

    shown = reports.page.validation.section(reports.data.load_run(run_factory(fit=False)))
    assert shown["chamber_mesh_size"] == shown["corner_mesh_size"] == shown["mesh_size"] == 0.002
