"""Specifications of the data a reader takes away from the report: ``report/tips.csv`` and the
page's "Files" list."""

from __future__ import annotations

import csv
import json
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from .conftest import add_stability, quick_report

TIP_COLUMNS = ["Fe", "Fc", "x", "y", "z", "ux", "uy", "uz", "converged", "stable"]


def _rows(path: Path) -> tuple[list[str], list[list[str]]]:
    with path.open(newline="", encoding="utf-8") as handle:
        header, *rows = list(csv.reader(handle))
    return header, rows


def test_tips_csv_is_workspace_nc_to_the_last_digit(run_factory: Callable[..., Path]) -> None:
    run = run_factory(validation=False)
    add_stability(run)
    header, rows = _rows(quick_report(run).parent / "tips.csv")
    assert header == TIP_COLUMNS
    with xr.open_dataset(run / "workspace.nc") as ws:
        cases = ws.stack(case=("Fe", "Fc"))
        assert len(rows) == cases.sizes["case"]
        for k, name in enumerate(TIP_COLUMNS):
            written = [row[k] for row in rows]
            values = cases[name].values
            if name in ("converged", "stable"):
                assert written == [str(int(v)) for v in values], name
                continue
            # Read back, each float is the very double stored in workspace.nc.
            np.testing.assert_array_equal(np.array(written, dtype=float), values, err_msg=name)
            digits = [re.sub(r"\D", "", w.split("e")[0]).lstrip("0") for w in written]
            assert max(len(d) for d in digits) <= 17, name


@pytest.mark.slow  # a report of its own (the fast suite is near its 5 minutes)
def test_tips_csv_leaves_out_columns_the_workspace_lacks(
    run_factory: Callable[..., Path],
) -> None:
    header, _ = _rows(quick_report(run_factory(validation=False)).parent / "tips.csv")
    assert header == [c for c in TIP_COLUMNS if c != "stable"]


def _file_links(html: str) -> list[str]:
    section = html.split('id="files"', 1)[1].split("</section>", 1)[0]
    return re.findall(r'href="([^"#]+)"', section)


def test_files_list_links_the_run_files_that_exist(run_factory: Callable[..., Path]) -> None:
    run = run_factory()
    index = quick_report(run)
    links = _file_links(index.read_text(encoding="utf-8"))
    with xr.open_dataset(run / "validation.nc") as val:
        vtu = json.loads(val.attrs["vtu_files"])
    expected = ["../workspace.nc", "../validation.nc", "../fit.json", "../coefficients.csv",
                "tips.csv", *(f"../{v}" for v in vtu)]
    assert [link for link in links if link in expected] == expected
    for link in expected:
        assert (index.parent / link).is_file(), link


@pytest.mark.slow  # a report of its own
def test_files_list_leaves_out_what_the_run_did_not_write(
    run_factory: Callable[..., Path],
) -> None:
    links = _file_links(quick_report(run_factory(fit=False, validation=False)).read_text())
    assert "../workspace.nc" in links and "tips.csv" in links
    assert not {"../validation.nc", "../fit.json", "../coefficients.csv"} & set(links)
    assert not [link for link in links if link.endswith(".vtu")]
