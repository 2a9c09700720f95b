"""The page of a ``softreach design`` folder: the verdict, the workspaces, the sensitivities.

The design folders are written here by hand (docs/CONTRACTS.md, section "design.json,
design.toml"): three keys (a length and an offset in m, a Young's modulus in Pa), an objective
``ux@Fe=3,Fc=10`` (a case of the synthetic workspaces' grid, Fe 0-6 N in 5 x Fc 0-10 N in 6),
and three limits, the first active at the optimum, the second met far from its bound, the third
violated. The optimum's workspace is the start's (tests/reports/conftest.py:make_workspace)
moved by :data:`SHIFT`, so every tip and centreline of the figure is known. The page shows
numbers to 4 significant digits, lengths in mm.
"""

from __future__ import annotations

import copy
import html
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import xarray as xr

from reports import ReportError, build_design_page
from reports import design as design_page

from .conftest import PNG_ONLY, make_workspace

SHIFT = np.array([0.004, 0.0, 0.012])
"""How far the optimum's workspace is moved from the start's [m] (x, y, z)."""

BOUNDS = {"robot.length": [0.06, 0.2], "robot.chambers.offset": [0.009, 0.014],
          "robot.material.youngs_modulus": [1.0e5, 5.0e6]}


def _result(result: str, value: float, start: float, sensitivities: list[float]) -> dict:
    """An objective or constraint of design.json, a length in m."""
    return {"result": result, "quantity": result.partition("@")[0], "units": "m",
            "value": value, "start_value": start,
            "sensitivities": dict(zip(BOUNDS, sensitivities, strict=True))}


def _limit(result: str, value: float, start: float, bound: float, met: bool,
           sensitivities: list[float]) -> dict:
    return {**_result(result, value, start, sensitivities), "sense": "<=", "bound": bound,
            "met": met}


DESIGN = {
    "softreach_version": "0.1.0",
    "sense": "maximize",
    "model": "the discrete rod; SLSQP from 3 starts",
    "bounds": BOUNDS,
    "optimum": {"robot.length": 0.1039158, "robot.chambers.offset": 0.014,
                "robot.material.youngs_modulus": 2.5e6},
    "start": {"robot.length": 0.13, "robot.chambers.offset": 0.0115,
              "robot.material.youngs_modulus": 2.55e6},
    "objective": _result("ux@Fe=3,Fc=10", 0.02082056, 0.02549136, [0.2468, -0.06369, -1.0e-9]),
    "constraints": [
        _limit("ux@Fe=1,Fc=0,load.angle=90", 0.020000000018, 0.04565, 0.02, True,
               [0.503, -1.947, 2.0e-10]),
        _limit("uz@Fe=6,Fc=0", 0.0031, 0.0042, 0.01, True, [0.01, 0.0, 3.0e-11]),
        _limit("ux@Fe=0,Fc=5", 0.0375, 0.0300, 0.035, False, [0.1, 0.2, 0.0]),
    ],
    "stable": True,
    "gradient_check": {"max_relative_error": 1.2549e-09, "method": "central differences"},
    "starts": [
        {"objective": 0.020820557, "violation": 5.2e-16, "stable": True, "feasible": True,
         "message": "Optimization terminated successfully", "values": [0.1039, 0.014, 2.5e6]},
        {"objective": 0.0191, "violation": 0.25, "stable": True, "feasible": False,
         "message": "Iteration limit reached", "values": [0.08, 0.0101, 4.0e6]},
    ],
    "evaluations": 86,
    "wall_time": 61.4537,
}


def write_design(folder: Path, content: dict[str, Any] | None = None, *,
                 workspaces: bool = True) -> Path:
    """Write a design folder: design.json, design.toml and, when ``workspaces``, the start's
    workspace and the optimum's, the start's moved by :data:`SHIFT`."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "design.json").write_text(json.dumps(content or DESIGN, indent=1))
    (folder / "design.toml").write_text("[robot]\nlength = 0.1039158\n")
    if workspaces:
        start = make_workspace(folder / "workspace_start.nc")
        optimum = start.copy(deep=True)
        for n, axis in enumerate("xyz"):
            optimum[axis] = optimum[axis] + SHIFT[n]
        optimum["centerline"] = optimum["centerline"] + xr.DataArray(SHIFT, dims="xyz")
        optimum.to_netcdf(folder / "workspace_optimum.nc")
    return folder


def build(folder: Path) -> str:
    """Build the page of ``folder`` into ``folder/report``; its HTML."""
    page = build_design_page(folder, folder / "report", formats=PNG_ONLY)
    return page.read_text(encoding="utf-8")


def text(fragment: str) -> str:
    """The words of an HTML fragment: tags out, entities decoded, spaces collapsed."""
    fragment = re.sub(r"</?sup>", "", fragment)  # 2·10<sup>−9</sup> reads 2·10−9
    return " ".join(html.unescape(re.sub(r"<[^>]+>", " ", fragment)).split())


def element(page: str, tag: str, ident: str) -> str:
    """The HTML of the element ``<tag id="ident">`` of ``page``."""
    found = re.search(rf'<{tag}[^>]*id="{ident}"[^>]*>(.*?)</{tag}>', page, re.S)
    assert found, f"no <{tag} id={ident}>"
    return found.group(1)


def rows(table: str) -> list[list[str]]:
    """The cells of each row of a table, as words."""
    return [[text(c) for c in re.findall(r"<t[dh][^>]*>(.*?)</t[dh]>", row, re.S)]
            for row in re.findall(r"<tr>(.*?)</tr>", table, re.S)]


def number(cell: str) -> float:
    """A number as the page prints it: ``−4.67``, ``2.5·10−9`` (the exponent superscript)."""
    cell = cell.replace("−", "-").split()[0]
    mantissa, _, exponent = cell.partition("·10")
    return float(mantissa) * 10.0 ** int(exponent or 0)


def g4(value: float) -> str:
    """``value`` to 4 significant digits, as the page prints it."""
    return f"{value:.4g}"


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    return write_design(tmp_path_factory.mktemp("design") / "run")


@pytest.fixture(scope="module")
def page(folder) -> str:
    return build(folder)


def test_the_verdict_states_the_objective_at_the_start_and_the_optimum_in_mm(page):
    verdict = text(element(page, "section", "verdict"))
    objective = DESIGN["objective"]
    assert f"{g4(objective['start_value'] * 1e3)} mm at the start" in verdict
    assert f"{g4(objective['value'] * 1e3)} mm at the optimum" in verdict
    assert "ux at Fe = 3 N, Fc = 10 N" in verdict


def test_the_verdict_states_each_limit_against_its_bound_with_its_status(page):
    table = rows(element(page, "table", "limits"))
    assert len(table) == 1 + len(DESIGN["constraints"])
    statuses = ["active", "met", "violated"]  # as the limits were written: see the docstring
    for row, limit, status in zip(table[1:], DESIGN["constraints"], statuses, strict=True):
        assert row[0] == limit["result"]
        assert row[1] == f"≤ {g4(limit['bound'] * 1e3)} mm"
        assert row[2].startswith(f"{g4(limit['start_value'] * 1e3)} mm")
        assert row[3] == f"{g4(limit['value'] * 1e3)} mm"
        assert row[4] == status


def test_a_violated_limit_is_flagged_in_the_headline_and_in_its_row(page):
    verdict = element(page, "section", "verdict")
    assert 'class="card warn"' in page
    assert "violates 1 of its 3 limits" in text(verdict)
    assert re.search(r'<td class="l bad">violated</td>', verdict)


def test_a_design_that_meets_every_limit_says_so_without_a_warning(tmp_path):
    content = copy.deepcopy(DESIGN)
    content["constraints"] = content["constraints"][:2]
    page = build(write_design(tmp_path / "run", content, workspaces=False))
    assert "meets every limit" in text(element(page, "section", "verdict"))
    assert 'class="card warn"' not in page


def test_the_verdict_puts_the_optimum_keys_beside_the_start_and_the_bounds(page):
    table = rows(element(page, "table", "keys"))
    for row, key in zip(table[1:], BOUNDS, strict=True):
        factor = 1e3 if key != "robot.material.youngs_modulus" else 1.0
        low, high = BOUNDS[key]
        assert row[:2] == [key, "mm" if factor == 1e3 else "Pa"]
        assert [number(c) for c in row[2:5]] == pytest.approx(
            [low * factor, high * factor, DESIGN["start"][key] * factor], rel=5e-4)
        assert number(row[5]) == pytest.approx(DESIGN["optimum"][key] * factor, rel=5e-4)
    assert "at its high bound" in table[2][5], "the offset's optimum is its upper bound"


def test_the_verdict_states_the_gradient_check_the_evaluations_and_the_wall_time(page):
    checks = text(element(page, "p", "checks"))
    found = re.search(r"max relative error (\S+)", checks)
    assert found and number(found.group(1)) == pytest.approx(  # shown to 2 digits
        DESIGN["gradient_check"]["max_relative_error"], rel=0.05)
    assert f"{DESIGN['evaluations']} evaluations" in checks
    assert f"wall time {DESIGN['wall_time']:.3g} s" in checks


def _tips(ws: xr.Dataset) -> tuple[np.ndarray, np.ndarray]:
    """The converged tips (x, z) of a workspace file [mm], NaN elsewhere."""
    ok = ws["converged"].values == 1
    return (np.where(ok, ws["x"].values, np.nan) * 1e3,
            np.where(ok, ws["z"].values, np.nan) * 1e3)


def test_the_figure_overlays_two_workspace_series_whose_data_are_the_files_tips(folder):
    robots = design_page.read_workspaces(folder)
    index = design_page.grid_index({"Fe": 3.0, "Fc": 10.0}, robots.start)
    fig = design_page.workspace_figure(robots, index)
    tips, rods = fig.axes
    colours = set()
    for name in ("start", "optimum"):
        with xr.open_dataset(folder / f"workspace_{name}.nc") as ws:
            x, z = _tips(ws)
            case = (ws["x"].sel(Fe=3.0, Fc=10.0).item() * 1e3,
                    ws["z"].sel(Fe=3.0, Fc=10.0).item() * 1e3)
            line = ws["centerline"].sel(Fe=3.0, Fc=10.0).values * 1e3
        series = [ln for ln in tips.lines if ln.get_gid() == name]
        assert len(series) == x.shape[0], "a line per Fe"
        np.testing.assert_array_equal(np.stack([ln.get_xdata() for ln in series]), x)
        np.testing.assert_array_equal(np.stack([ln.get_ydata() for ln in series]), z)
        colours |= {ln.get_color() for ln in series}
        (star,) = [ln for ln in tips.lines if ln.get_gid() == f"{name} case"]
        assert (star.get_xdata()[0], star.get_ydata()[0]) == pytest.approx(case)
        (rod,) = [ln for ln in rods.lines if ln.get_gid() == name]
        np.testing.assert_allclose(rod.get_xdata(), line[:, 0])
        np.testing.assert_allclose(rod.get_ydata(), line[:, 2])
    assert len(colours) == 2, "the start in one colour, the optimum in another"
    assert tips.get_aspect() == 1.0 and rods.get_aspect() == 1.0


def test_the_optimum_series_is_the_start_moved_by_the_known_shift(folder):
    robots = design_page.read_workspaces(folder)
    fig = design_page.workspace_figure(robots, None)
    (tips,) = fig.axes
    start, optimum = ([ln for ln in tips.lines if ln.get_gid() == name]
                      for name in ("start", "optimum"))
    for a, b in zip(start, optimum, strict=True):
        # the case make_workspace leaves unconverged is out of both series (NaN)
        dx, dz = b.get_xdata() - a.get_xdata(), b.get_ydata() - a.get_ydata()
        np.testing.assert_allclose(dx[np.isfinite(dx)], SHIFT[0] * 1e3)
        np.testing.assert_allclose(dz[np.isfinite(dz)], SHIFT[2] * 1e3)
    assert sum(int(np.isnan(ln.get_xdata()).sum()) for ln in start) == 1


def test_the_page_shows_the_figure_with_the_objective_case_on_the_grid(folder, page):
    assert (folder / "report" / "design_workspaces.png").is_file()
    assert '<img src="design_workspaces.png"' in page
    assert "is starred on both" in text(page)


def test_an_objective_off_the_grid_is_said_so_and_no_rod_is_drawn(tmp_path):
    content = copy.deepcopy(DESIGN)
    content["objective"]["result"] = "ux@Fe=3,Fc=10,load.angle=90"
    folder = write_design(tmp_path / "run", content)
    page = build(folder)
    assert "is not on the grid" in text(page)
    robots = design_page.read_workspaces(folder)
    index = design_page.grid_index(design_page.parse_case(content["objective"]["result"]),
                                   robots.start)
    assert index is None
    assert len(design_page.workspace_figure(robots, index).axes) == 1
    assert design_page.grid_index({"Fe": 2.0, "Fc": 10.0}, robots.start) is None, \
        "Fe = 2 N is between the grid's 1.5 and 3 N"


def _sensitivity_rows(page: str) -> list[list[str]]:
    table = re.search(r'<h2 id="sensitivities">.*?<table>(.*?)</table>', page, re.S)
    assert table
    return rows(table.group(1))[1:]


def test_each_sensitivity_row_scaled_value_is_the_sensitivity_times_the_bound_width(page):
    results = [DESIGN["objective"], *DESIGN["constraints"]]
    table = _sensitivity_rows(page)
    assert len(table) == len(results) * len(BOUNDS)
    expected = [(r["result"], key, r["sensitivities"][key], high - low)
                for r in results for key, (low, high) in BOUNDS.items()]
    for row, (result, key, sensitivity, width) in zip(table, expected, strict=True):
        assert result in row[0] and row[1] == key
        assert row[4].endswith(" mm")
        assert number(row[4]) == pytest.approx(sensitivity * width * 1e3, rel=5e-4, abs=1e-12)


def test_the_sensitivities_carry_units_per_unit_of_the_key(page):
    table = _sensitivity_rows(page)
    length, offset, modulus = table[:3]  # the objective's rows, in BOUNDS' order
    sensitivities = DESIGN["objective"]["sensitivities"]
    assert length[3] == "mm/mm" and offset[3] == "mm/mm" and modulus[3] == "mm/Pa"
    assert number(length[2]) == pytest.approx(sensitivities["robot.length"], rel=5e-4)
    assert number(modulus[2]) == pytest.approx(
        sensitivities["robot.material.youngs_modulus"] * 1e3, rel=5e-4)


def test_the_key_that_moves_each_result_most_is_marked(page):
    marked = re.findall(r'<td class="over largest">', page)
    assert len(marked) == 1 + len(DESIGN["constraints"])
    # the objective: |0.2468 x 0.14| = 0.0346 > |-1e-9 x 4.9e6| = 0.0049 > |-0.06369 x 0.005|
    rows_html = re.findall(r"<tr>(.*?)</tr>", page.split('id="sensitivities"')[1], re.S)
    first = next(r for r in rows_html if "largest" in r)
    assert "robot.length" in first


def test_every_start_end_is_in_a_collapsed_details(page):
    details = re.search(r"<details([^>]*)>(.*?)</details>", page, re.S)
    assert details and "open" not in details.group(1)
    table = rows(details.group(2))[1:]
    assert len(table) == len(DESIGN["starts"])
    for row, start in zip(table, DESIGN["starts"], strict=True):
        assert number(row[1]) == pytest.approx(start["values"][0] * 1e3, rel=1e-5)
        assert number(row[4]) == pytest.approx(start["objective"] * 1e3, rel=1e-5)
        assert row[6] == ("yes" if start["feasible"] else "no")
        assert row[8] == start["message"]


def test_the_page_links_the_design_files_and_has_no_script_and_no_external_url(folder, page):
    assert "<script" not in page.lower()
    assert not re.search(r"(?:https?:)?//", " ".join(re.findall(r'(?:href|src)="([^"]*)"',
                                                                   page)))
    links = re.findall(r'href="([^"]*)"', page)
    for name in ("design.json", "design.toml", "workspace_start.nc", "workspace_optimum.nc"):
        assert f"../{name}" in links
        assert (folder / "report" / f"../{name}").resolve().is_file()


def test_without_the_workspaces_the_page_says_so_and_draws_nothing(tmp_path):
    page = build(write_design(tmp_path / "run", workspaces=False))
    assert "<img" not in page
    assert "workspace_start.nc or workspace_optimum.nc is missing" in text(page)
    assert "workspace_start.nc (missing)" in text(page)


@pytest.mark.parametrize("edit", [
    lambda c: c.pop("objective"),
    lambda c: c["bounds"].update({"robot.length": [0.2, 0.06]}),
    lambda c: c["objective"]["sensitivities"].pop("robot.length"),
    lambda c: c["constraints"][0].update({"sense": "<"}),
])
def test_a_design_json_outside_the_schema_is_refused(tmp_path, edit):
    content = copy.deepcopy(DESIGN)
    edit(content)
    folder = write_design(tmp_path / "run", content, workspaces=False)
    with pytest.raises(ReportError, match="design.json"):
        build(folder)


def test_softreach_report_builds_the_design_page_of_a_real_design(tmp_path):
    from pipelines.cli import main

    config = tmp_path / "small.toml"
    config.write_text("[robot]\nelements = 10\n[sweep]\n"
                      "Fe = { start = 0.0, stop = 6.0, step = 3.0 }\n"
                      "Fc = { start = 0.0, stop = 10.0, step = 5.0 }\n")
    out = tmp_path / "out"
    assert main(["design", str(config), "--maximize", "ux@Fe=3,Fc=10", "--subject-to",
                 "ux@Fe=1,Fc=0,load.angle=90 <= 0.02", "--vary", "robot.length=0.06:0.20",
                 "--out", str(out)]) == 0
    assert main(["report", str(out)]) == 0
    page = (out / "report" / "index.html").read_text(encoding="utf-8")
    found = json.loads((out / "design.json").read_text())
    verdict = text(element(page, "section", "verdict"))
    assert f"{g4(found['objective']['value'] * 1e3)} mm at the optimum" in verdict
    assert (out / "report" / "design_workspaces.png").is_file()
    assert "is starred on both" in text(page), "Fe = 3 N, Fc = 10 N is a case of the grid"


def test_workspaces_over_three_chambers_are_said_not_drawn(tmp_path):
    # a volume design's workspaces are over (Fe, pressure1, pressure2, pressure3): the page
    # has no (Fe, Fc) figure of them and says where their page is
    folder = write_design(tmp_path / "run")
    for name in ("workspace_start.nc", "workspace_optimum.nc"):
        with xr.open_dataset(folder / name) as ds:
            wider = ds.load().rename({"Fc": "pressure1"}).expand_dims(
                pressure2=[0.0, 1.0], pressure3=[0.0, 1.0])
        wider.to_netcdf(folder / name)
    page = build(folder)
    assert "this page draws (Fe, Fc) studies only" in text(page)
    assert "<img" not in page


def test_a_pressure_objective_reads_in_kpa_with_its_target_in_mm(tmp_path):
    # pressure1@Fe=1,ux=0.02 in Pa (docs/CONTRACTS.md), its start's case failed (the target
    # out of reach there: null), a limit on a pressure; the page shows kPa, kPa/mm, and
    # the case as Fe and the target in mm, without an Fc it does not have
    content = copy.deepcopy(DESIGN)
    content["objective"] = {**_result("pressure1@Fe=1,ux=0.02", 84271.3, 0.0,
                                      [-779744.5, 2.0e6, -1.0e-3]),
                            "units": "Pa", "start_value": None}
    content["constraints"] = [{**_limit("pressure2@Fe=0,uy=-0.01", 9.0e4, 0.0, 1.0e5, True,
                                        [1.0, 2.0, 3.0]), "units": "Pa", "start_value": None}]
    content["starts"][0]["objective"] = None
    page = build(write_design(tmp_path / "run", content, workspaces=False))
    verdict = text(element(page, "section", "verdict"))
    assert "pressure1 at Fe = 1 N, ux = 20 mm" in verdict
    assert "— kPa at the start" in verdict and "84.27 kPa at the optimum" in verdict
    (limit,) = rows(element(page, "table", "limits"))[1:]
    assert limit[1] == "≤ 100 kPa" and limit[2].startswith("— kPa (no value)")
    assert "The start violates 1 of the 1 limits" in verdict
    length = _sensitivity_rows(page)[0]
    assert length[3] == "kPa/mm" and number(length[2]) == pytest.approx(-0.7797445, rel=5e-4)
