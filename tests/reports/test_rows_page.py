"""The page of a calibration on a robot's own rows: the verdict, the numbers, the check, the files.

The run folders are written here by hand: two markers (``mid`` measured in x, y, z, ``tip`` in
x and z only), six rows, the first four fitted and the last two held out. Each model's marker
is the measured one plus an offset chosen so that every distance is whole (3-4-5 and 2-3-6-7
triangles) and every RMS is known by hand:

- calibrated, fitted rows: mid 1, 1, 1, 1 mm (RMS 1 mm); tip 1, 1, 7, 7 mm (RMS 5 mm);
- calibrated, held out: mid 1, 7 mm (RMS 5 mm); tip 10, 10 mm (RMS 10 mm);
- uncalibrated, held out: mid 20, 20 mm; tip 50, 50 mm;
- linear map, held out: mid 8, 8 mm; tip 12, 12 mm (the rod wins) or 4, 4 mm (the map wins at
  the tip).

The robot is 200 mm long, so 5 mm is 2.5 % of its length.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import pytest

from reports import ReportError, build_rows_page
from reports import rows as rows_page

from .conftest import PNG_ONLY

MARKERS = ("mid", "tip")
MEASURED = {"mid": ("x", "y", "z"), "tip": ("x", "z")}
"""The coordinates the data measure: the tip has no y column."""
LENGTH = 0.2
MODELS = ("calibrated", "uncalibrated", "linear_map")

CALIBRATED = {
    "mid": [(1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, -1), (0, 0, 1), (2, 3, 6)],
    "tip": [(0.6, 0.8), (-0.8, 0.6), (0, 7), (7, 0), (6, 8), (8, -6)],
}
UNCALIBRATED = {
    "mid": [(0, 0, 20)] * 5 + [(0, 20, 0)],
    "tip": [(30, 40)] * 5 + [(0, 50)],
}
MAP_LOSES = {
    "mid": [(0, 0, 2)] * 4 + [(0, 0, 8), (8, 0, 0)],
    "tip": [(2, 0)] * 4 + [(0, 12), (12, 0)],
}
MAP_WINS = {"mid": MAP_LOSES["mid"], "tip": [(2, 0)] * 4 + [(0, 4), (4, 0)]}
"""Offsets [mm] of each model's marker from the measured one, per row."""


def _errors(mid: tuple[float, float], tip: tuple[float, float]) -> dict[str, Any]:
    """calibration.json's errors of the two markers, each (RMS m, per cent of length)."""
    return {name: {"rms": rms, "percent_of_length": percent, "missing": 0}
            for name, (rms, percent) in (("mid", mid), ("tip", tip))}


HOLDOUT_ROD_WINS = {
    "rows": 2,
    "calibrated": _errors((0.005, 2.5), (0.010, 5.0)),
    "uncalibrated": _errors((0.020, 10.0), (0.050, 25.0)),
    "linear_map": _errors((0.008, 4.0), (0.012, 6.0)),
}
HOLDOUT_MAP_WINS = {**HOLDOUT_ROD_WINS, "linear_map": _errors((0.008, 4.0), (0.004, 2.0))}


def _measured(row: int) -> dict[str, tuple[float, ...]]:
    """The measured markers [m] of row ``row`` (0-based)."""
    k = row + 1
    return {"mid": (0.010 * k, 0.001 * k, -0.050), "tip": (0.020 * k, -0.100)}


def write_rows(folder: Path, linear: dict[str, list], *, fitted: int = 4,
               edit: tuple[str, int, float] | None = None) -> Path:
    """Write ``folder/rows.csv``: the first ``fitted`` rows fitted; ``edit`` (column, row,
    added m) changes one cell after the fact."""
    offsets = {"calibrated": CALIBRATED, "uncalibrated": UNCALIBRATED, "linear_map": linear}
    predicted = [f"{m}_{c}_{model}" for m in MARKERS for c in MEASURED[m] for model in MODELS]
    header = ["hold", "p1", "Fe", *(f"{m}_{c}" for m in MARKERS for c in MEASURED[m]), "set",
              *predicted, "converged", "stable"]
    lines = [header]
    for row in range(6):
        measured = _measured(row)
        cells = {}
        for m in MARKERS:
            for a, c in enumerate(MEASURED[m]):
                cells[f"{m}_{c}"] = measured[m][a]
                for model in MODELS:
                    cells[f"{m}_{c}_{model}"] = measured[m][a] + offsets[model][m][row][a] / 1e3
        if edit is not None and edit[1] == row:
            cells[edit[0]] += edit[2]
        lines.append([str(row + 1), str(100 * (row + 1)), "0.5",
                      *(repr(cells[f"{m}_{c}"]) for m in MARKERS for c in MEASURED[m]),
                      "fitted" if row < fitted else "held_out",
                      *(f"{cells[name]:.17g}" for name in predicted),
                      "1", "0" if row == 5 else "1"])
    path = folder / "rows.csv"
    with path.open("w", newline="") as handle:
        csv.writer(handle, lineterminator="\n").writerows(lines)
    return path


def write_calibration(folder: Path, holdout: dict[str, Any] | None, *,
                      fitted: dict[str, Any] | None = None, rows_fitted: int = 4) -> Path:
    """Write ``folder/calibration.json`` of kind rows with ``holdout`` and the fitted rows'
    per-marker errors ``fitted`` (those of the first four rows by default)."""
    content = {
        "kind": "rows",
        "command": "softreach calibrate arm.csv arm.toml --holdout hold=5:6 --out DIR",
        "softreach_version": "9.8.7",
        "data": "measurements/arm.csv",
        "rows_fitted": rows_fitted,
        "robot_length": LENGTH,
        "markers": list(MARKERS),
        "rows_file": "rows.csv",
        "parameters": {
            "bending": {"value": 1.25, "interval_95": [1.125, 1.375]},
            "frame_offset": {"value": [0.001, -0.002, 0.0005],
                             "interval_95": [[0.0005, 0.0015], [-0.0025, -0.0015],
                                             [0.0, 0.001]]},
        },
        "residuals": {"rms": 0.0022804,
                      "per_marker": fitted or _errors((0.001, 0.5), (0.005, 2.5))},
        "holdout": holdout,
        "evaluations": 42,
        "converged": True,
        "message": "`ftol` termination condition is satisfied.",
        "wall_time": 3.25,
        "prediction": {"params": "bending,frame_offset", "covariance": [[1e-4]], "sigma": 0.002,
                       "dof": 16, "config_key": "abc"},
    }
    path = folder / "calibration.json"
    path.write_text(json.dumps(content, indent=1))
    return path


def _folder(tmp: Path, holdout: dict[str, Any] | None, linear: dict[str, list],
            **rows: Any) -> Path:
    write_calibration(tmp, holdout)
    write_rows(tmp, linear, **rows)
    return tmp


def _page(folder: Path, **options: Any) -> str:
    return build_rows_page(folder, folder / "report", **options).read_text(encoding="utf-8")


def _findings(page: str) -> str:
    return page[page.index('id="findings"') : page.index("</section>")]


@pytest.fixture(scope="module")
def rod_wins(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The rod beats the map at both markers; the page with every figure format."""
    folder = _folder(tmp_path_factory.mktemp("rod_wins"), HOLDOUT_ROD_WINS, MAP_LOSES)
    _page(folder)
    return folder


@pytest.fixture(scope="module")
def rod_wins_page(rod_wins: Path) -> str:
    return (rod_wins / "report" / "index.html").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def map_wins_page(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The map beats the rod at the tip, the rod the map at mid."""
    return _page(_folder(tmp_path_factory.mktemp("map_wins"), HOLDOUT_MAP_WINS, MAP_WINS),
                 formats=PNG_ONLY)


def test_the_findings_come_first(rod_wins_page):
    assert rod_wins_page.index('id="findings"') < rod_wins_page.index('id="data"')


def test_a_rod_better_at_every_marker_is_said_to_beat_the_data_fit(rod_wins_page):
    findings = _findings(rod_wins_page)
    assert ("On the 2 held-out rows the calibrated rod predicts every marker better than a "
            "linear map of the inputs fitted to the same 4 rows (mid: rod 5 mm, map 8 mm; "
            "tip: rod 10 mm, map 12 mm): the physical model beats a data fit here.") in findings
    assert '<section class="card" id="findings">' in rod_wins_page  # not highlighted


def test_a_map_better_at_a_marker_is_said_plainly_and_named(map_wins_page):
    findings = _findings(map_wins_page)
    assert "A linear map of the inputs beats the calibrated rod at marker tip" in findings
    assert ("A linear map of the inputs predicts the 2 held-out rows at least as well as the "
            "calibrated rod at marker tip (tip: rod 10 mm, map 4 mm): the physical model does "
            "not beat a data fit here.") in findings
    assert "The rod is better at marker mid (mid: rod 5 mm, map 8 mm)." in findings
    assert '<section class="card warn" id="findings">' in map_wins_page  # highlighted


def test_without_held_out_rows_the_page_says_it_cannot_tell_and_shows_the_fit(tmp_path):
    # all six rows fitted: mid 1, 1, 1, 1, 1, 7 mm is RMS 3 mm; tip 1, 1, 7, 7, 10, 10 mm is
    # RMS sqrt(300 / 6) = 7.071 mm, 3.536 % of 200 mm
    write_calibration(tmp_path, None, rows_fitted=6,
                      fitted=_errors((0.003, 1.5), (math.sqrt(5e-5), 3.5355339)))
    write_rows(tmp_path, MAP_LOSES, fitted=6)
    page = _page(tmp_path, formats=PNG_ONLY)
    findings = _findings(page)
    assert "No rows were held out" in findings
    assert "cannot say whether the calibrated rod beats a data fit" in findings
    assert "mid 3 mm (1.5 % of the length); tip 7.071 mm (3.54 % of the length)" in findings
    assert "held out, linear map" not in page
    assert "agree with calibration.json" in page


def test_the_data_and_the_fit_are_named(rod_wins_page):
    data = rod_wins_page[rod_wins_page.index('id="data"') : rod_wins_page.index('id="parameters"')]
    assert "<code>measurements/arm.csv</code>" in data
    assert "--holdout hold=5:6" in data
    assert "4 fitted, 2 held out" in data
    assert "converged</span> (`ftol` termination condition is satisfied.)" in data
    assert "42 solves of the rows, 3.25 s" in data
    assert "converged at 6 of 6 rows, stable at 5" in data
    assert "9.8.7" in data


def test_parameters_show_factors_as_numbers_and_the_offset_in_mm(rod_wins_page):
    assert "<td>1.25</td><td>[1.125, 1.375]</td>" in rod_wins_page
    assert "<code>frame_offset x</code></td><td class=\"l\">mm</td>" in rod_wins_page
    assert "<td>1</td><td>[0.5, 1.5]</td>" in rod_wins_page
    assert "<td>-2</td><td>[-2.5, -1.5]</td>" in rod_wins_page
    assert "<td>0.5</td><td>[0, 1]</td>" in rod_wins_page


def test_the_errors_table_has_each_model_in_mm_and_percent_with_the_best_marked(
        rod_wins_page, map_wins_page):
    errors = rod_wins_page[rod_wins_page.index('id="errors"') : rod_wins_page.index('id="check"')]
    # mid: fitted 1 mm; held out rod 5 (best), uncalibrated 20, map 8
    assert ('<td>1 (0.5 %)</td>\n<td class="best">5 (2.5 %)</td>\n<td>20 (10 %)</td>\n'
            "<td>8 (4 %)</td>") in errors
    assert '<td class="best">4 (2 %)</td>' in map_wins_page


def test_the_rms_recomputed_from_rows_csv_are_those_known_by_hand(rod_wins):
    table = rows_page.read_rows(rod_wins / "rows.csv", list(MARKERS))
    fitted = rows_page.marker_rms(table, "calibrated", table.fitted)
    held = {m: rows_page.marker_rms(table, m, ~table.fitted) for m in MODELS}
    expected = {"calibrated": [0.005, 0.010], "uncalibrated": [0.020, 0.050],
                "linear_map": [0.008, 0.012]}
    assert fitted == pytest.approx([0.001, 0.005], rel=1e-12)
    for model, rms in expected.items():
        assert held[model] == pytest.approx(rms, rel=1e-12), model


def test_a_row_a_model_gave_no_value_at_is_left_out_of_its_rms(tmp_path):
    path = write_rows(tmp_path, MAP_LOSES)
    lines = list(csv.reader(path.open()))
    for k, name in enumerate(lines[0]):
        if name.endswith("_calibrated"):
            lines[6][k] = ""  # row 6: the rod did not converge
    with path.open("w", newline="") as handle:
        csv.writer(handle, lineterminator="\n").writerows(lines)
    table = rows_page.read_rows(path, list(MARKERS))
    # row 5 alone: mid 1 mm, tip 10 mm
    assert rows_page.marker_rms(table, "calibrated", ~table.fitted) == pytest.approx(
        [0.001, 0.010], rel=1e-12)


def test_files_that_agree_are_said_to(rod_wins_page):
    check = rod_wins_page[rod_wins_page.index('id="check"') : rod_wins_page.index('id="figures"')]
    assert "agree with calibration.json" in check
    assert "Warning" not in check and 'class="bad"' not in check


def test_a_tampered_rows_csv_gives_a_warning_naming_what_disagrees(tmp_path):
    # tip x of the rod 1 mm further at row 6: that held-out RMS is no longer 10 mm
    folder = _folder(tmp_path, HOLDOUT_ROD_WINS, MAP_LOSES, edit=("tip_x_calibrated", 5, 1e-3))
    page = _page(folder, formats=PNG_ONLY)
    check = page[page.index('id="check"') : page.index('id="figures"')]
    start = check.index("<b>Warning:</b>")
    warning = check[start : check.index("</p>", start)]
    assert "rows.csv disagrees with calibration.json" in warning
    assert "tip, held out, calibrated rod;" in warning
    assert "mid," not in warning and "uncalibrated" not in warning  # the rest agree
    assert "rows.csv disagrees with calibration.json" in _findings(page)


def test_a_missing_rows_csv_still_gives_the_page_with_a_note(tmp_path):
    write_calibration(tmp_path, HOLDOUT_ROD_WINS)
    page = _page(tmp_path, formats=PNG_ONLY)
    assert "rows.csv is missing from the folder" in page
    assert "the physical model beats a data fit here" in _findings(page)
    assert (tmp_path / "report" / "rows_errors.png").is_file()
    assert not (tmp_path / "report" / "rows_tip_distance.png").exists()


def test_a_broken_calibration_json_is_one_line_naming_the_file(tmp_path):
    (tmp_path / "calibration.json").write_text("{ not json")
    with pytest.raises(ReportError) as error:
        build_rows_page(tmp_path, tmp_path / "report")
    assert "calibration.json" in str(error.value) and "a JSON file" in str(error.value)
    assert "\n" not in str(error.value)
    assert not (tmp_path / "report" / "index.html").exists()


def test_a_calibration_json_without_markers_names_the_key(tmp_path):
    path = write_calibration(tmp_path, HOLDOUT_ROD_WINS)
    content = json.loads(path.read_text())
    del content["markers"]
    path.write_text(json.dumps(content))
    with pytest.raises(ReportError, match=r"calibration\.json keys = \['markers'\]"):
        build_rows_page(tmp_path, tmp_path / "report")


def test_a_broken_rows_csv_names_the_file_line_and_column(tmp_path):
    write_calibration(tmp_path, HOLDOUT_ROD_WINS)
    path = write_rows(tmp_path, MAP_LOSES)
    path.write_text(path.read_text().replace("\n3,300,0.5,", "\n3,300,0.5,abc,", 1)
                    .replace(",abc,0.03", ",abc", 1))
    with pytest.raises(ReportError) as error:
        build_rows_page(tmp_path, tmp_path / "report")
    assert "rows.csv" in str(error.value)
    assert "line 4 column mid_x: 'abc'" in str(error.value)


@pytest.mark.parametrize("stem", ["rows_errors", "rows_tip_distance", "rows_scatter"])
def test_each_figure_is_written_as_png_svg_and_pdf_and_shown(rod_wins, rod_wins_page, stem):
    for fmt in ("png", "svg", "pdf"):
        assert (rod_wins / "report" / f"{stem}.{fmt}").stat().st_size > 1000, fmt
    assert f'src="{stem}.png"' in rod_wins_page
    assert f'href="{stem}.svg"' in rod_wins_page and f'href="{stem}.pdf"' in rod_wins_page


def test_the_page_has_no_script_and_no_network_link(rod_wins_page):
    assert "<script" not in rod_wins_page.lower()
    assert "http" not in rod_wins_page.lower()
