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
from reports.grids import stability_grids

from .conftest import (
    CONJUGATE_UNSTABLE,
    PROTOCOL,
    TEST_FLAGS,
    add_conjugate_stability,
    add_stability,
    make_run,
    quick_report,
)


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


@pytest.fixture(scope="module")
def conjugate_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, xr.Dataset]:
    """A run folder whose stability the conjugate-point test decided
    (:func:`add_conjugate_stability`), and its report."""
    run = make_run(tmp_path_factory.mktemp("conjugate") / "run", fit=False, validation=False)
    ws = add_conjugate_stability(run)
    quick_report(run)
    return run, ws


def _cases_table(index: Path) -> tuple[list[str], dict[tuple[str, str], list[str]]]:
    """Header cells of the table of all rod cases, and its rows by (Fe, Fc) as shown."""
    html = " ".join(index.read_text(encoding="utf-8").split())
    start = html.index('<details id="cases">')
    table = html[start : html.index("</table>", start)]
    header = re.findall(r"<th[^>]*>(.*?)</th>", table)
    cells = (re.findall(r"<td[^>]*>(.*?)</td>", tr) for tr in re.findall(r"<tr.*?</tr>", table))
    return header, {(row[0], row[1]): row for row in cells if row}


def _colour_bar_label(run: Path) -> tuple[str, str]:
    """Title of the stability map and label of its colour bar."""
    fig = figures.stability_map(load_run(run))
    return fig.axes[0].get_title(), fig.axes[1].get_ylabel()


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
    # the fixture's design: 30 cases, 2 converged unstable, 1 failed (status 3), 27 stable
    assert (converged & ~stable).sum() == 2 and (~converged).sum() == 1 and stable.sum() == 27
    assert counts["stable"] == "27"
    assert counts["unstable (converged, stable = 0)"] == "2"
    assert counts["not converged"] == "1"
    assert counts["total"] == "30"
    assert counts["&nbsp;&nbsp;status 3 (singular)"] == "1"
    # the fixture's margin 2 - 0.3 i + 0.05 j on Fe = 0, 1.5 .. 6 N, Fc = 0, 2 .. 10 N: the
    # largest 2.25 at (i, j) = (0, 5); the unstable cases -0.4 - 0.1 i at (3, 5) and (4, 4),
    # the lowest -0.8 at Fe = 6 N, Fc = 8 N
    assert ws["Fe"].values.tolist() == [0.0, 1.5, 3.0, 4.5, 6.0]
    assert ws["Fc"].values.tolist() == [0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    margins = {row[0]: row[1:] for row in _table(section, "Stability margin")}
    assert margins["min"] == ["-0.8", "6", "8"]
    assert margins["max"][0] == "2.25"


def test_critical_table_lists_exactly_the_finite_critical_loads(
    stability_run: tuple[Path, xr.Dataset],
) -> None:
    run, ws = stability_run
    rows = _table(_section(run / "report" / "index.html"), "Critical loads")
    # the fixture's: a bifurcation at Fe = 4.125 N on Fc = 8 N, a limit point at 3.875 N on
    # Fc = 10 N, no critical load on the other chamber forces
    assert int(np.isfinite(ws["critical_Fe"].values).sum()) == 2
    assert rows == [["8", "4.125", "bifurcation"], ["10", "3.875", "limit point"]]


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
    """Marker of each critical kind on the stability map: its (Fe, Fc) points and its label."""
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
        mark: ([crit[j]], [fc[j]], f"critical $F_e$: {name}") for mark, (j, name) in marks.items()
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


MARGIN_SCALE = "det T; 1 unloaded, 0 critical"


def test_conjugate_margin_range_is_shown_under_its_own_name(
    conjugate_run: tuple[Path, xr.Dataset],
) -> None:
    run, ws = conjugate_run
    index = run / "report" / "index.html"
    section = _section(index)
    # the fixture's design: 1 at Fe = Fc = 0, its second unstable value, -0.5, at the last Fe
    # (6 N) and the second-to-last Fc (8 N)
    assert CONJUGATE_UNSTABLE[1] == -0.5
    assert (ws["Fe"].values[-1], ws["Fc"].values[-2]) == (6.0, 8.0)
    low, high = ["-0.5", "6", "8"], ["1", "0", "0"]
    caption = f"Conjugate-point margin [{MARGIN_SCALE}] of the converged cases"
    margins = {row[0]: row[1:] for row in _table(section, caption)}
    assert margins == {"min": low, "max": high}
    assert "(workspace.nc conjugate_margin)" in section
    assert "conjugate_margin: least det T of the Jacobi fields from the free tip." in section
    assert "EI/L²" not in section and "Stability margin" not in section
    card = f"Lowest conjugate-point margin -0.5 ({MARGIN_SCALE}) at Fe = 6 N, Fc = 8 N."
    assert card in " ".join(index.read_text(encoding="utf-8").split())
    header, rows = _cases_table(index)
    column = header.index(f"conjugate-point margin [{MARGIN_SCALE}]")
    assert rows[("0", "0")][column] == "1"
    assert rows[("6", "8")][column] == "-0.5"


def test_conjugate_margin_map_names_its_variable(conjugate_run: tuple[Path, xr.Dataset]) -> None:
    run, _ = conjugate_run
    assert (run / "report" / "stability.png").stat().st_size > 1000
    title, label = _colour_bar_label(run)
    assert "conjugate_margin" in title
    # the file's long_name and units ("1": dimensionless)
    assert label == (
        "least det T of the Jacobi fields from the free\ntip [dimensionless]\n(< 0 unstable)"
    )


def test_the_tests_that_decided_are_counted_over_converged_cases(
    conjugate_run: tuple[Path, xr.Dataset],
) -> None:
    run, ws = conjugate_run
    section = _section(run / "report" / "index.html")
    # stability_test is 1 on all 30 cases; one of them did not converge
    assert ws["stability_test"].size == 30 and int((ws["status"].values != 0).sum()) == 1
    sentence = (
        "Stability decided by (workspace.nc <code>stability_test</code>, converged cases): "
        "conjugate points 29."
    )
    assert sentence in section


def test_an_old_file_keeps_its_margin_in_ei_per_l2(
    stability_run: tuple[Path, xr.Dataset],
) -> None:
    run, _ = stability_run
    index = run / "report" / "index.html"
    section = _section(index)
    assert "Stability margin [EI/L²] of the converged cases (workspace.nc stability_margin)" in (
        section
    )
    assert "stability_margin: lowest eigenvalue, EI/L^2 units." in section
    assert "Stability decided by" not in section
    assert "conjugate" not in section
    header, _ = _cases_table(index)
    assert "stability margin [EI/L²]" in header
    title, label = _colour_bar_label(run)
    assert title.endswith("(workspace.nc stability_margin)")
    assert label == "lowest eigenvalue, EI/L^2 units [dimensionless]\n(< 0 unstable)"


def test_a_mixed_file_shows_the_conjugate_margin_and_counts_both_tests(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory(fit=False, validation=False)
    ws = add_conjugate_stability(run)
    tangent = [(0, 1), (1, 2), (2, 3)]  # three cases the discrete tangent decided
    conjugate = ws["conjugate_margin"].values.copy()
    tangent_margin = np.full_like(conjugate, np.nan)
    for i, j in tangent:
        conjugate[i, j], tangent_margin[i, j] = np.nan, 2.0
        ws["stability_test"].values[i, j] = 2
    ws["conjugate_margin"].values = conjugate
    ws["stability_margin"].values = tangent_margin
    ws.to_netcdf(run / "workspace.nc")
    grids = stability_grids(load_run(run))
    assert grids is not None
    assert grids.margin_source.variable == "conjugate_margin"
    np.testing.assert_array_equal(grids.margin, conjugate)
    assert grids.decided_by == {"conjugate points": 26, "discrete tangent": 3}


def test_a_tangent_file_with_an_empty_conjugate_margin_shows_the_tangents(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory(fit=False, validation=False)
    ws = add_stability(run)
    shape = ws["stability_margin"].shape
    ws["conjugate_margin"] = (("Fe", "Fc"), np.full(shape, np.nan), {"units": "1"})
    ws["stability_test"] = (("Fe", "Fc"), np.full(shape, 2, dtype=np.int8), dict(TEST_FLAGS))
    ws.to_netcdf(run / "workspace.nc")
    grids = stability_grids(load_run(run))
    assert grids is not None
    assert (grids.margin_source.name, grids.margin_source.scale) == ("stability margin", "EI/L²")
    np.testing.assert_array_equal(grids.margin, ws["stability_margin"].values)
    assert grids.decided_by == {"discrete tangent": 29}


def test_margins_equal_to_round_off_are_one_colour_from_zero(
    run_factory: Callable[..., Path],
) -> None:
    # a hanging rod in tension: every conjugate margin is 1 to within RK4's 1e-9; the colours
    # run from 0 (critical) to the largest margin, not over the last digits
    run = run_factory(fit=False, validation=False)
    ws = add_conjugate_stability(run)
    ws["conjugate_margin"] = ws["conjugate_margin"] * 0.0 + 1.0 - 1e-9 * np.isfinite(
        ws["conjugate_margin"]
    )
    ws.to_netcdf(run / "workspace.nc")
    mesh = figures.stability_map(load_run(run)).axes[0].collections[0]
    assert mesh.norm.vmin == 0.0 and mesh.norm.vmax == 1.0


def _variant(run: Path, *, unstable: bool, failed: bool, critical: bool) -> None:
    """Edit the stability of :func:`add_stability` in place: without ``unstable``, every
    converged case is stable (margins made positive); without ``failed``, every case
    converged; without ``critical``, ``critical_Fe`` is NaN throughout."""
    ws = add_stability(run, critical=critical)
    if not unstable:
        ws["stable"].values[ws["status"].values == 0] = 1
        ws["unstable_modes"].values[ws["status"].values == 0] = 0
        ws["stability_margin"].values = np.abs(ws["stability_margin"].values) + 0.1
    if not failed:
        ws["status"].values[:] = 0
        ws["converged"].values[:] = 1
        ws["stability_margin"].values = np.nan_to_num(ws["stability_margin"].values, nan=1.0)
        ws["stable"].values[:] = ws["stability_margin"].values > 0
    ws.to_netcdf(run / "workspace.nc")


def _drawn(fig: object) -> dict[str, bool]:
    """Which layers the stability map's axes hold, read from its artists."""
    ax = fig.axes[0]
    lines = ax.get_lines()
    return {
        "contour": any(c.get_linestyle()[0][1] is not None for c in ax.collections[1:]),
        "circles": any(line.get_marker() == "o" and len(line.get_xdata()) for line in lines),
        "crosses": any(line.get_marker() == "x" and len(line.get_xdata()) for line in lines),
        "critical": any(line.get_marker() in ("D", "^", "s") for line in lines),
    }


CLAIMS = {
    "contour": "dashed line",
    "circles": "Open circles",
    "crosses": "Crosses",
    "critical": "critical_Fe, the first tip load",
}
"""What the caption says of each layer the map may draw."""


@pytest.mark.parametrize(
    "unstable, failed, critical",
    [(False, False, False), (False, True, False), (True, True, True), (True, False, False)],
)
def test_the_stability_caption_claims_exactly_what_the_map_draws(
    run_factory: Callable[..., Path], unstable: bool, failed: bool, critical: bool
) -> None:
    run = run_factory(fit=False, validation=False)
    _variant(run, unstable=unstable, failed=failed, critical=critical)
    data = load_run(run)
    drawn = _drawn(figures.stability_map(data))
    caption = figures.stability_caption(data)
    # the fixture's unstable cases have negative margins next to positive ones: a contour
    expected = {"contour": unstable, "circles": unstable, "crosses": failed, "critical": critical}
    assert drawn == expected
    for layer, claim in CLAIMS.items():
        assert (claim in caption) is drawn[layer], (layer, caption)
    assert ("Every converged case is stable" in caption) is not unstable
    assert ("No critical load" in caption) is not critical


def test_the_stability_map_puts_fe_on_x_like_the_other_maps(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory(fit=False, validation=False)
    ws = add_stability(run)
    ax = figures.stability_map(load_run(run)).axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("$F_e$ [N]", "$F_c$ [N]")
    circles = next(line for line in ax.get_lines() if line.get_marker() == "o")
    unstable = (ws["status"].values == 0) & (ws["stable"].values == 0)
    fe, fc = np.meshgrid(ws["Fe"].values, ws["Fc"].values, indexing="ij")
    assert sorted(zip(circles.get_xdata(), circles.get_ydata(), strict=True)) == sorted(
        zip(fe[unstable], fc[unstable], strict=True)
    )
