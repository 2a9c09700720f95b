"""Specifications of the report's stability section: everything it shows is the file's."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from matplotlib.image import imread
from matplotlib.lines import Line2D

from reports import figures
from reports.data import load_run
from reports.html import num

from .conftest import PROTOCOL, add_stability, make_run, quick_report


def _section(index: Path) -> str:
    """The Stability section of the page, whitespace collapsed."""
    html = " ".join(index.read_text(encoding="utf-8").split())
    start = html.index('<h2 id="stability">')
    return html[start : html.index("<h2 ", start + 1)]


def _table(section: str, caption: str) -> list[list[str]]:
    """Cell texts of the body rows of the table with ``caption``."""
    start = section.index(f"<caption>{caption}")
    table = section[start : section.index("</table>", start)]
    rows = re.findall(r"<tr[^>]*>(.*?)</tr>", table)
    return [re.findall(r"<td[^>]*>(.*?)</td>", row) for row in rows if "<td" in row]


@pytest.fixture(scope="module")
def stability_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, xr.Dataset]:
    """A run folder whose workspace carries stability variables, and its report."""
    run = make_run(tmp_path_factory.mktemp("stability") / "run", fit=False, validation=False)
    ws = add_stability(run)
    quick_report(run)
    return run, ws


def test_stability_section_and_map_are_shown(stability_run: tuple[Path, xr.Dataset]) -> None:
    run, _ = stability_run
    index = run / "report" / "index.html"
    section = _section(index)
    assert '<img src="stability.png"' in section
    assert 'href="#stability"' in index.read_text(encoding="utf-8")
    assert f"{PROTOCOL}." in section  # the loading_protocol attribute, as a sentence
    png = index.parent / "stability.png"
    assert png.stat().st_size > 1000
    img = imread(png)[..., :3]
    assert np.any(np.abs(img - img[0, 0]) > 0.05, axis=-1).mean() > 0.05, "map is blank"


def test_stability_counts_match_the_file(stability_run: tuple[Path, xr.Dataset]) -> None:
    run, ws = stability_run
    section = _section(run / "report" / "index.html")
    counts = {row[0]: row[1] for row in _table(section, "Rod cases by stability")}
    converged = ws["status"].values == 0
    stable = ws["stable"].values == 1
    assert counts["stable"] == str(int(stable.sum()))
    assert counts["unstable (converged, stable = 0)"] == str(int((converged & ~stable).sum()))
    assert counts["not converged"] == str(int((~converged).sum()))
    assert counts["total"] == str(ws["stable"].size)
    assert counts["&nbsp;&nbsp;status 3 (singular)"] == str(int((~converged).sum()))
    assert (converged & ~stable).sum() == 2 and (~converged).sum() == 1  # the fixture's design
    margins = {row[0]: row[1:] for row in _table(section, "Stability margin")}
    values = ws["stability_margin"].values
    assert margins["min"][0] == num(np.nanmin(values))
    assert margins["max"][0] == num(np.nanmax(values))
    i, j = np.unravel_index(np.nanargmin(values), values.shape)
    assert margins["min"][1:] == [num(ws["Fe"].values[i]), num(ws["Fc"].values[j])]


def test_critical_table_lists_exactly_the_finite_critical_loads(
    stability_run: tuple[Path, xr.Dataset],
) -> None:
    run, ws = stability_run
    rows = _table(_section(run / "report" / "index.html"), "Critical loads")
    crit = ws["critical_Fe"].values
    names = {0: "none", 1: "bifurcation", 2: "limit point"}
    expected = [
        [num(ws["Fc"].values[j]), num(crit[j]), names[int(ws["critical_kind"].values[j])]]
        for j in np.flatnonzero(np.isfinite(crit))
    ]
    assert len(expected) == 2
    assert rows == expected


def test_without_critical_loads_the_table_is_replaced_by_a_sentence(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory(fit=False, validation=False)
    add_stability(run, critical=False)
    index = quick_report(run)
    section = _section(index)
    assert "Critical loads" not in section
    assert "No critical load" in section
    assert (index.parent / "stability.png").is_file()


def test_old_workspace_without_stability_still_renders(run_factory: Callable[..., Path]) -> None:
    index = quick_report(run_factory(fit=False, validation=False))
    section = _section(index)
    assert "Stability not available" in section
    assert "stability_margin" in section
    assert "<img" not in section
    assert not (index.parent / "stability.png").exists()


def _critical_marks(run: Path) -> dict[str, tuple[list[float], list[float], str]]:
    """Marker of each critical kind on the stability map: its (Fc, Fe) points and its label."""
    ax = figures.stability_map(load_run(run)).axes[0]
    labels = {h.get_marker(): h.get_label() for h in _line_handles(ax)}
    return {
        mark: (list(line.get_xdata()), list(line.get_ydata()), labels[mark])
        for line in ax.get_lines()
        if (mark := line.get_marker()) in ("D", "^", "s")
    }


def _line_handles(ax: object) -> list[Line2D]:
    """The legend's line entries (the grey patch of missing margins left out)."""
    return [h for h in ax.get_legend().legend_handles if isinstance(h, Line2D)]


@pytest.mark.parametrize(
    "attrs, marks",
    [
        # the solver's numbering: 1 bifurcation, 2 limit point
        ({}, {"D": (-2, "bifurcation"), "^": (-1, "limit point")}),
        # the same codes named the other way round: the markers follow the names
        (
            {"flag_values": [0, 1, 2], "flag_meanings": "none limit_point bifurcation"},
            {"^": (-2, "limit point"), "D": (-1, "bifurcation")},
        ),
    ],
)
def test_critical_markers_follow_the_files_flag_meanings(
    run_factory: Callable[..., Path], attrs: dict, marks: dict
) -> None:
    run = run_factory(fit=False, validation=False)
    ws = add_stability(run)
    ws["critical_kind"].attrs.update(attrs)
    ws.to_netcdf(run / "workspace.nc")
    fc, crit = ws["Fc"].values, ws["critical_Fe"].values
    expected = {
        mark: ([fc[j]], [crit[j]], f"critical $F_e$: {name}") for mark, (j, name) in marks.items()
    }
    assert _critical_marks(run) == expected


def test_critical_kinds_the_file_does_not_name_get_squares(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory(fit=False, validation=False)
    ws = add_stability(run)
    del ws["critical_kind"].attrs["flag_values"], ws["critical_kind"].attrs["flag_meanings"]
    ws.to_netcdf(run / "workspace.nc")
    ax = figures.stability_map(load_run(run)).axes[0]
    squares = [line for line in ax.get_lines() if line.get_marker() == "s"]
    assert len(squares) == 2  # codes 1 and 2, each its own entry
    labels = [h.get_label() for h in _line_handles(ax) if h.get_marker() == "s"]
    assert labels == ["critical $F_e$: code 1", "critical $F_e$: code 2"]
