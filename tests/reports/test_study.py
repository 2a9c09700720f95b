"""The study side by side: fit.json's ``study`` block (pipelines.fit.tables) and its place on
the page.

Expectations come from the study's Tables 1-2 written out as monomials here, never from the
evaluator under test.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from pipelines.fit.tables import study_block
from reports.data import load_run
from reports.figures import workspace_lines
from reports.grids import study_difference

from .conftest import LENGTH, TABLE_1, TABLE_2, quick_report

FE = np.arange(0.0, 6.5, 0.5)
FC = np.arange(0.0, 10.5, 0.5)


def _cubic(c: list[float], fe: np.ndarray, fc: np.ndarray) -> np.ndarray:
    """Eq. (14) written out."""
    return (
        c[0] + c[1] * fe + c[2] * fc + c[3] * fe**2 + c[4] * fe * fc + c[5] * fc**2
        + c[6] * fe**3 + c[7] * fe**2 * fc + c[8] * fe * fc**2 + c[9] * fc**3
    )  # fmt: skip


def _workspace(x, uz, fe=FE, fc=FC) -> xr.Dataset:
    e, c = np.meshgrid(fe, fc, indexing="ij")
    dims = ("Fe", "Fc")
    return xr.Dataset(
        {"x": (dims, x(e, c)), "ux": (dims, x(e, c)), "uz": (dims, uz(e, c))},
        coords={"Fe": fe, "Fc": fc},
    )


def test_data_made_from_the_tables_without_c0_are_off_by_c0_and_give_back_the_tables() -> None:
    # The rod at rest at the origin: the study's polynomial is then off by exactly its c0
    # everywhere, and our own cubic through the same data is the table with c0 = 0.
    x = lambda e, c: _cubic(TABLE_1, e, c) - TABLE_1[0]  # noqa: E731
    z = lambda e, c: _cubic(TABLE_2, e, c) - TABLE_2[0]  # noqa: E731
    block = study_block(_workspace(x, z))
    out_x, out_z = block["outputs"]["x"], block["outputs"]["z"]
    assert out_x["rmse"] == pytest.approx(TABLE_1[0], rel=1e-9)
    assert out_z["max_abs_error"] == pytest.approx(abs(TABLE_2[0]), rel=1e-9)
    assert out_x["error_at_origin"] == pytest.approx(TABLE_1[0], rel=1e-9)
    np.testing.assert_allclose(out_x["ours"]["coefficients"], [0.0, *TABLE_1[1:]], atol=1e-12)
    np.testing.assert_allclose(out_z["ours"]["coefficients"], [0.0, *TABLE_2[1:]], atol=1e-12)
    assert out_x["ours"]["rmse"] < 1e-12
    assert out_x["coefficients"] == TABLE_1 and out_z["coefficients"] == TABLE_2
    assert block["interval"] == {"Fe": [0.0, 6.0], "Fc": [0.0, 10.0]}
    assert block["cases"] == {"used": FE.size * FC.size, "inside_interval": FE.size * FC.size}


def test_cases_outside_the_studys_interval_are_not_compared() -> None:
    # Data equal to the study's polynomial inside [0, 6] x [0, 10] N and far off beyond it.
    fe = np.arange(0.0, 8.5, 0.5)

    def x(e, c):
        return np.where(e <= 6.0, _cubic(TABLE_1, e, c), 1.0)

    block = study_block(_workspace(x, lambda e, c: _cubic(TABLE_2, e, c), fe=fe))
    assert block["cases"] == {"used": fe.size * FC.size, "inside_interval": FE.size * FC.size}
    assert block["outputs"]["x"]["max_abs_error"] < 1e-15
    assert block["outputs"]["z"]["rmse"] < 1e-15


def test_the_worst_case_is_where_the_data_differ_most() -> None:
    def x(e, c):
        return _cubic(TABLE_1, e, c) + np.where((e == 2.0) & (c == 7.5), 1e-3, 0.0)

    worst = study_block(_workspace(x, lambda e, c: _cubic(TABLE_2, e, c)))["outputs"]["x"]
    assert worst["worst"] == {"Fe": 2.0, "Fc": 7.5, "error": pytest.approx(-1e-3, rel=1e-9)}


def test_without_tip_x_table_1_is_compared_with_ux() -> None:
    ws = _workspace(lambda e, c: 0 * e, lambda e, c: 0 * e).drop_vars("x")
    assert study_block(ws)["outputs"]["x"]["compared_with"] == "ux"


#: Our cubic of the rod as the study_page fixture states it in fit.json: each coefficient twice
#: the study's (distinct from the tables, and read without a rounding tie at four digits).
OURS_X = [0.00106, -0.002478, 0.00862, 0.0010118, -0.001765,
          -2.698e-5, -1.0732e-4, 1.332e-4, 9.038e-6, -1.0164e-6]  # fmt: skip
OURS_Z = [-0.0006928, -0.0015086, 0.0004346, 0.0003786, -0.0004614,
          1.8648e-4, -5.57e-5, 7.602e-5, -3.08e-5, -6.342e-8]  # fmt: skip


@pytest.fixture(scope="module")
def study_page(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    from .conftest import make_run, write_surrogates

    run = make_run(tmp_path_factory.mktemp("study") / "run", validation=False)
    fit = json.loads((run / "fit.json").read_text())
    for name, ours in (("x", OURS_X), ("z", OURS_Z)):
        fit["study"]["outputs"][name]["ours"]["coefficients"] = ours
    (run / "fit.json").write_text(json.dumps(fit, indent=1))
    write_surrogates(run)
    html = " ".join(quick_report(run).read_text(encoding="utf-8").split())
    start = html.index('<h2 id="study">')
    return run, html[start : html.index("<h2 ", start + 1)]


def test_tables_1_and_2_stand_beside_our_coefficients(study_page: tuple[Path, str]) -> None:
    # Each row: Table 1, our x, Table 2, our z, to four significant digits, plain from 1e-4 on
    # and m·10^e below, negative with the minus sign U+2212
    _, section = study_page
    rows = re.findall(r"<tr><td class=\"l\">c<sub>(\d)</sub></td>(.*?)</tr>", section)
    assert [int(k) for k, _ in rows] == list(range(10))
    expected = [
        ["0.00053", "0.00106", "−0.0003464", "−0.0006928"],
        ["−0.001239", "−0.002478", "−0.0007543", "−0.001509"],
        ["0.00431", "0.00862", "0.0002173", "0.0004346"],
        ["0.0005059", "0.001012", "0.0001893", "0.0003786"],
        ["−0.0008825", "−0.001765", "−0.0002307", "−0.0004614"],
        ["−1.349·10<sup>−5</sup>", "−2.698·10<sup>−5</sup>", "9.324·10<sup>−5</sup>",
         "0.0001865"],
        ["−5.366·10<sup>−5</sup>", "−0.0001073", "−2.785·10<sup>−5</sup>",
         "−5.57·10<sup>−5</sup>"],
        ["6.66·10<sup>−5</sup>", "0.0001332", "3.801·10<sup>−5</sup>", "7.602·10<sup>−5</sup>"],
        ["4.519·10<sup>−6</sup>", "9.038·10<sup>−6</sup>", "−1.54·10<sup>−5</sup>",
         "−3.08·10<sup>−5</sup>"],
        ["−5.082·10<sup>−7</sup>", "−1.016·10<sup>−6</sup>", "−3.171·10<sup>−8</sup>",
         "−6.342·10<sup>−8</sup>"],
    ]  # fmt: skip
    assert [re.findall(r"<td>(.*?)</td>", cells) for _, cells in rows] == expected


def test_the_page_gives_the_rms_and_max_of_the_study_minus_our_rod(
    study_page: tuple[Path, str],
) -> None:
    run, section = study_page
    with xr.open_dataset(run / "workspace.nc") as ds:
        ws = ds.load()
    ok = ws["converged"].values == 1
    e, c = np.meshgrid(ws["Fe"].values, ws["Fc"].values, indexing="ij")
    for table, name in ((TABLE_1, "x"), (TABLE_2, "uz")):
        err = (_cubic(table, e, c) - ws[name].values)[ok]
        assert f"{np.sqrt(np.mean(err**2)) * 1e3:.3g} mm RMS" in section
        assert f"{np.max(np.abs(err)) * 1e3:.3g} mm max" in section
    assert '<img src="study_difference.png"' in section
    assert section.count("<li>") >= 4, "a sentence per difference"


def test_the_difference_map_is_the_study_minus_the_rod_case_by_case(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory(validation=False)
    data = load_run(run)
    e, c = np.meshgrid(data.workspace["Fe"].values, data.workspace["Fc"].values, indexing="ij")
    expected = _cubic(TABLE_1, e, c) - data.workspace["x"].values
    got = study_difference(data, "x")
    ok = data.workspace["converged"].values == 1
    np.testing.assert_allclose(got[ok], expected[ok], rtol=0, atol=1e-15)
    assert np.isnan(got[~ok]).all()


def test_the_study_s_dashed_lines_of_fig_4b_are_the_tables_at_grid_tip_loads(
    run_factory: Callable[..., Path],
) -> None:
    data = load_run(run_factory(validation=False))
    dashed = [ln for ln in workspace_lines(data).axes[0].get_lines() if ln.get_linestyle() == "--"]
    assert dashed
    fc = np.linspace(0.0, 10.0, 60)  # the study's interval, within the synthetic grid
    for line in dashed:
        x, z = line.get_xdata() / 1e3, line.get_ydata() / 1e3  # mm to m
        # Table 2 is a displacement: drawn at the rest height of the tip, z = -L
        assert any(
            np.allclose(x, _cubic(TABLE_1, fe, fc), rtol=0, atol=1e-15)
            and np.allclose(z, _cubic(TABLE_2, fe, fc) - LENGTH, rtol=0, atol=1e-15)
            for fe in data.workspace["Fe"].values
        )


def test_without_a_study_block_the_page_says_how_to_get_one(variant_report: Path) -> None:
    html = " ".join(variant_report.read_text(encoding="utf-8").split())
    assert "fit.json has no <code>study</code> block" in html
    assert "study_difference.png" not in html


def test_quick_reports_write_png_only(study_page: tuple[Path, str]) -> None:
    run, _ = study_page
    report = run / "report"
    assert list(report.glob("*.png"))
    assert not list(report.glob("*.svg")) and not list(report.glob("*.pdf"))
