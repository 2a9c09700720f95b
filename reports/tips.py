"""``report/tips.csv``: the tip of every rod case of the workspace, as a table to take away.

One row per (Fe, Fc) case, in the order of workspace.nc (Fe outer, Fc inner). Floats are
written with 17 significant digits, enough to give back the very double stored in
workspace.nc, so that a reader of the CSV works on the sweep's numbers, not on a rounding of
them.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import xarray as xr

TIPS = "tips.csv"
"""The table's name in the report folder."""
COLUMNS = ("Fe", "Fc", "x", "y", "z", "ux", "uy", "uz", "converged", "stable")
"""Its columns, in order; a column whose variable the workspace lacks is left out."""
FLAGS = ("converged", "stable")
"""Columns written as integers (0/1 flags)."""


def _cell(name: str, value: float) -> str:
    """One value as text: a flag as an integer, a float to 17 significant digits."""
    if name in FLAGS:
        return str(int(value))
    return f"{value:.17g}"


def _columns(ws: xr.Dataset) -> dict[str, np.ndarray]:
    """The table's columns present in ``ws``, each flattened over (Fe, Fc)."""
    fe, fc = np.meshgrid(ws["Fe"].values, ws["Fc"].values, indexing="ij")
    cols = {"Fe": fe.ravel(), "Fc": fc.ravel()}
    for name in COLUMNS[2:]:
        if name in ws:
            cols[name] = ws[name].transpose("Fe", "Fc").values.ravel()
    return cols


def write_tips(ws: xr.Dataset, folder: Path) -> Path:
    """Write ``folder/tips.csv`` from the workspace's tip variables.

    Parameters
    ----------
    ws : xarray.Dataset
        The workspace over (Fe, Fc) (the report's slice when workspace.nc sweeps more axes).
    folder : Path
        The report folder being built.

    Returns
    -------
    Path
        The written file.
    """
    cols = _columns(ws)
    path = Path(folder) / TIPS
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow(cols)
        for row in zip(*cols.values(), strict=True):
            writer.writerow(_cell(name, v) for name, v in zip(cols, row, strict=True))
    return path
