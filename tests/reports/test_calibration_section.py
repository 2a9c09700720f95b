"""The calibration on the report: a real ``softreach calibrate`` run, its numbers on the page.

The run is small (the study's Tables 1-2 on a 4 x 5 grid, two parameters) and real: the CLI
calibrates, sweeps and builds the report. The section's data are read from the files the
calibration wrote (calibration.json, residuals.csv); the page's numbers are checked on a copy
of the run whose files state chosen numbers (:func:`stated`), as literal strings.
"""

from __future__ import annotations

import csv
import json
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from pipelines.cli import main
from reports import calibration, figures
from reports.build import build_report
from reports.data import load_run

from .conftest import PNG_ONLY

CONFIG = """
[sweep]
Fe = { values = [0.0, 2.0, 4.0, 6.0] }
Fc = { values = [0.0, 2.5, 5.0, 7.5, 10.0] }
"""
PARAMETERS = ("bending", "actuation_gain")


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run folder with a calibration to the study's tables, its sweep and its report."""
    folder = tmp_path_factory.mktemp("calibrated")
    config = folder / "small.toml"
    config.write_text(CONFIG)
    out = folder / "run"
    params = ",".join(PARAMETERS)
    assert main(["calibrate", "study", str(config), "--params", params, "--out", str(out)]) == 0
    assert main(["sweep", str(config), "--out", str(out)]) == 0
    build_report(out, render_3d=False, formats=PNG_ONLY)  # the vector formats: below
    return out


@pytest.fixture(scope="module")
def written(run: Path) -> dict:
    return json.loads((run / "calibration.json").read_text())


def _calibration_section(page: str) -> str:
    start = page.index('<h2 id="calibration">')
    return page[start : page.index("<h2 ", start + 1)]


@pytest.fixture(scope="module")
def page_section(run: Path) -> str:
    """The HTML of the calibration section."""
    return _calibration_section((run / "report" / "index.html").read_text())


#: The values and 95 % intervals the copy of the run states (:func:`stated`).
STATED = {
    "bending": (0.0171234567, [0.01654321, 0.01777777]),
    "actuation_gain": (1.23456789, [1.1987654, 1.2712345]),
}
#: The magnitude of every residual of each quantity in the copy, m: its RMS and maximum; of
#: the 20 + 20 rows together the RMS is sqrt((0.1^2 + 0.7^2) / 2) mm = 0.5 mm, the max 0.7 mm.
STATED_RESIDUAL = {"x": 1e-4, "uz": 7e-4}


@pytest.fixture(scope="module")
def stated(run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the run whose calibration.json states :data:`STATED` and whose residuals.csv
    has residuals of :data:`STATED_RESIDUAL` (sign kept, model = data + residual), with the
    statistics of calibration.json set to match, and its report."""
    copy = tmp_path_factory.mktemp("stated") / "run"
    shutil.copytree(run, copy, ignore=shutil.ignore_patterns("report", ".cache"))
    rows = _residual_rows(copy)
    for row in rows:
        residual = math.copysign(STATED_RESIDUAL[row["quantity"]], float(row["residual"]))
        row["residual"] = repr(residual)
        row["model"] = repr(float(row["data"]) + residual)
    assert sorted({r["quantity"] for r in rows}) == ["uz", "x"] and len(rows) == 40
    with (copy / "residuals.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    content = json.loads((copy / "calibration.json").read_text())
    for name, (value, ci95) in STATED.items():
        content["parameters"][name].update(value=value, ci95=ci95)
    content["residuals"].update(rms=5e-4, max_abs=7e-4)
    content["residuals"]["per_quantity"] = {
        q: {"rms": r, "max_abs": r} for q, r in STATED_RESIDUAL.items()
    }
    (copy / "calibration.json").write_text(json.dumps(content, indent=1))
    build_report(copy, render_3d=False, formats=PNG_ONLY)
    return copy


def _residual_rows(run: Path) -> list[dict[str, str]]:
    with (run / "residuals.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def test_the_parameters_are_those_of_calibration_json_with_their_intervals(run, written):
    section = calibration.section(load_run(run))
    assert [p["name"] for p in section["parameters"]] == list(PARAMETERS)
    for row in section["parameters"]:
        stored = written["parameters"][row["name"]]
        assert row["value"] == stored["value"]
        assert [row["ci95"]["low"], row["ci95"]["high"]] == stored["ci95"]
        assert [row["ci95_wald"]["low"], row["ci95_wald"]["high"]] == stored["ci95_wald"]
        assert row["relative_se"] == stored["log_standard_error"]
        assert row["config_value"] == stored["config_value"]


def test_the_page_shows_each_value_and_interval(stated):
    # the value to six significant digits, the profile interval's ends to four
    section = _calibration_section((stated / "report" / "index.html").read_text())
    for name in STATED:
        assert f"<code>{name}</code>" in section
    assert "<td>0.0171235</td><td class=\"l\">N m²</td>\n<td>[0.01654, 0.01778]</td>" in section
    assert "<td>1.23457</td><td class=\"l\">—</td>\n<td>[1.199, 1.271]</td>" in section


def test_the_data_source_is_named(run, written, page_section):
    section = calibration.section(load_run(run))
    assert section["source"] == written["data"]["source"] == "study"
    assert "Tables 1–2" in page_section
    assert f"{written['data']['points']} cases" in page_section


def test_the_fit_quality_is_the_file_s_and_is_recomputed_from_residuals_csv(run, written):
    section = calibration.section(load_run(run))
    stored = written["residuals"]
    assert section["residuals"]["rms"] == stored["rms"]
    assert section["residuals"]["max_abs"] == stored["max_abs"]
    residual = np.array([float(r["residual"]) for r in _residual_rows(run)])
    # residuals.csv holds every residual to 17 digits: only the summation order differs
    assert math.isclose(section["recomputed"]["rms"], math.sqrt(np.mean(residual**2)),
                        rel_tol=1e-12)
    assert section["recomputed"]["max_abs"] == float(np.abs(residual).max())
    assert section["recomputed"]["agrees"]
    assert all(q["agrees"] for q in section["residuals"]["per_quantity"])


def test_the_page_shows_the_residual_rms_and_max(stated):
    # in mm: all rows 0.5 and 0.7, x 0.1 and 0.1, uz 0.7 and 0.7
    section = _calibration_section((stated / "report" / "index.html").read_text())
    assert "<td>0.5</td><td>0.7</td>" in section
    assert '<td class="l">x</td><td>0.1</td><td>0.1</td>' in section
    assert '<td class="l">uz</td><td>0.7</td><td>0.7</td>' in section


def test_the_residual_figure_is_on_the_page(run, page_section):
    assert (run / "report" / f"{calibration.FIGURE}.png").stat().st_size > 1000
    assert f'src="{calibration.FIGURE}.png"' in page_section


def test_the_residual_figure_is_written_for_papers_as_svg_and_pdf(run, tmp_path):
    figures.save(calibration.residual_figure(load_run(run)), tmp_path / "r.png",
                 figures.VECTOR_FORMATS)
    for fmt in figures.VECTOR_FORMATS:
        assert (tmp_path / f"r.{fmt}").stat().st_size > 1000, fmt


def test_the_residual_map_is_drawn_from_every_row_of_residuals_csv(run):
    figure = calibration.residual_figure(load_run(run))
    quantities = {r["quantity"] for r in _residual_rows(run)}
    assert len(figure.axes) == 2 * len(quantities)  # a map and its colour bar per quantity
    titles = " ".join(ax.get_title() for ax in figure.axes)
    for quantity in quantities:
        residual = np.array([float(r["residual"]) for r in _residual_rows(run)
                             if r["quantity"] == quantity])
        assert f"{quantity}: RMS {math.sqrt(np.mean(residual**2)) * 1e3:.3g} mm" in titles


def test_the_findings_summary_links_to_the_section(stated):
    page = (stated / "report" / "index.html").read_text()
    start = page.index('<section id="findings">')
    summary = page[start : page.index("</section>", start)]
    # each card from its opening tag to the end of its paragraph (one match per card)
    cards = re.findall(r'<div class="card( warn)?">(.*?)</p>\s*</div>', summary, re.S)
    (warn, card), = [c for c in cards if 'href="#calibration"' in c[1]]
    assert "residual RMS 0.5 mm, max 0.7 mm" in card
    assert not warn  # every parameter determined, the fit converged, the files agree
    assert 'id="calibration"' in page


def test_a_residual_file_that_disagrees_with_calibration_json_is_flagged(run, tmp_path):
    copy = tmp_path / "run"
    shutil.copytree(run, copy, ignore=shutil.ignore_patterns("report", ".cache"))
    rows = _residual_rows(copy)
    rows[0]["residual"] = repr(float(rows[0]["residual"]) + 1e-3)  # 1 mm more in one value
    with (copy / "residuals.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    section = calibration.section(load_run(copy))
    assert not section["recomputed"]["agrees"]
    assert calibration.finding(section).bad


def test_a_run_without_calibration_has_no_section_and_no_card(run, tmp_path):
    copy = tmp_path / "run"
    copy.mkdir()
    shutil.copyfile(run / "workspace.nc", copy / "workspace.nc")
    data = load_run(copy)
    assert calibration.section(data) is None
    assert calibration.finding(None) is None
    assert not calibration.has_residuals(data)
