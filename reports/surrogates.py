"""The fit's polynomials as the fit stage evaluated them, ``surrogates.nc``: checked against
``fit.json`` and the workspace, and read where the report draws them.

The report evaluates no polynomial: ``softreach fit`` writes every fitted output (and, with the
study's block in ``fit.json``, the study's Tables 1-2 and our own cubic of the same cases) on
the workspace's grid, on a fine grid, on the study's lines of constant Fe and at Fe = Fc = 0
(schema in docs/CONTRACTS.md, section "surrogates.nc"). Every value here is read from that
file, in metres.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
import xarray as xr

from reports.errors import ReportError
from reports.files import FIT, SURROGATES
from reports.fit_checks import STUDY_OUTPUTS

REFIT = "rerun `softreach fit WORKSPACE --out DIR` to write it again"
"""What a user does about a ``surrogates.nc`` that does not match the run's other files."""


def expected_variables(fit: dict[str, Any]) -> dict[str, tuple[str, ...]]:
    """The variables ``surrogates.nc`` holds for a checked ``fit.json`` dict, with their dims.

    Parameters
    ----------
    fit : dict
        ``fit.json`` content (:func:`reports.fit_checks.check_fit`).

    Returns
    -------
    dict of str to tuple of str
        Name to dimensions: each output on the inputs and on the fine grid; with the study's
        block, the study's polynomials on the grid, the fine grid and its lines and at the
        origin, and our cubic (where the block has one) on the grid and at the origin.

    Examples
    --------
    >>> expected_variables({"inputs": ["Fe", "Fc"], "outputs": {"ux": {}}})
    {'ux': ('Fe', 'Fc'), 'ux_fine': ('Fe_fine', 'Fc_fine')}
    """
    first, second = fit.get("inputs", ["Fe", "Fc"])
    expected: dict[str, tuple[str, ...]] = {}
    for name in fit["outputs"]:
        expected[name] = (first, second)
        expected[f"{name}_fine"] = (f"{first}_fine", f"{second}_fine")
    block = fit.get("study")
    for name in STUDY_OUTPUTS if block is not None else ():
        expected[f"study_{name}"] = ("Fe", "Fc")
        expected[f"study_{name}_fine"] = ("Fe_fine", "Fc_fine")
        expected[f"study_{name}_lines"] = ("Fe", "Fc_line")
        expected[f"study_{name}_origin"] = ()
        if block["outputs"][name].get("ours") is not None:
            expected[f"ours_{name}"] = ("Fe", "Fc")
            expected[f"ours_{name}_origin"] = ()
    return expected


def check_surrogates(surfaces: xr.Dataset, fit: dict[str, Any], workspace: xr.Dataset, *,
                     fit_bytes: bytes | None = None) -> None:
    """Check that ``surrogates.nc`` is of the run's ``fit.json`` and holds what it lists, on
    the workspace's grid.

    Parameters
    ----------
    surfaces : xarray.Dataset
        ``surrogates.nc``'s content.
    fit : dict
        The run's checked ``fit.json`` content.
    workspace : xarray.Dataset
        The run's workspace (its ``Fe`` and ``Fc`` give the grid).
    fit_bytes : bytes, optional
        The ``fit.json`` file as read: the file's ``fit_sha256`` attribute, when it has one,
        must be its SHA-256.

    Raises
    ------
    ReportError
        If the file is of another ``fit.json``, a variable of :func:`expected_variables` is
        missing or not on its dimensions, or the file's Fe or Fc values are not the
        workspace's (a file of another sweep).
    """
    recorded = surfaces.attrs.get("fit_sha256")
    if fit_bytes is not None and recorded and recorded != hashlib.sha256(fit_bytes).hexdigest():
        raise ReportError(f"{SURROGATES} fit_sha256", recorded,
                          f"the SHA-256 of this run's {FIT}: it is of another fit ({REFIT})")
    expected = expected_variables(fit)
    missing = sorted(n for n in expected if n not in surfaces.data_vars)
    if missing:
        raise ReportError(
            f"{SURROGATES} variables", missing, f"every output {FIT} lists ({REFIT})"
        )
    misplaced = sorted(n for n, dims in expected.items() if set(surfaces[n].dims) != set(dims))
    if misplaced:
        raise ReportError(
            f"{SURROGATES} dims",
            {n: surfaces[n].dims for n in misplaced},
            "those of docs/CONTRACTS.md, section surrogates.nc",
        )
    for dim in ("Fe", "Fc"):
        stored = surfaces[dim].values.astype(float) if dim in surfaces.coords else None
        if stored is None or not np.array_equal(stored, workspace[dim].values.astype(float)):
            raise ReportError(f"{SURROGATES} {dim}", stored, f"the workspace's {dim} ({REFIT})")


def on_grid(surfaces: xr.Dataset, name: str) -> np.ndarray:
    """Variable ``name`` of ``surrogates.nc`` on the workspace's grid, shape (nFe, nFc) [m].

    Examples
    --------
    >>> ds = xr.Dataset({"ux": (("Fc", "Fe"), [[1.0, 2.0]])}, coords={"Fe": [0, 1], "Fc": [0]})
    >>> on_grid(ds, "ux").tolist()
    [[1.0], [2.0]]
    """
    return surfaces[name].transpose("Fe", "Fc").values


def on_fine_grid(surfaces: xr.Dataset, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Variable ``name_fine`` of ``surrogates.nc`` with its grid.

    Returns
    -------
    fe, fc, values : numpy.ndarray
        The fine grid's Fe and Fc [N] and the values [m], each of shape (nFe_fine, nFc_fine).
    """
    fine_fe, fine_fc = np.meshgrid(
        surfaces["Fe_fine"].values, surfaces["Fc_fine"].values, indexing="ij"
    )
    return fine_fe, fine_fc, surfaces[f"{name}_fine"].transpose("Fe_fine", "Fc_fine").values


def on_lines(surfaces: xr.Dataset, name: str, fe_index: np.ndarray) -> np.ndarray:
    """The study's polynomial ``name`` on the lines of constant Fe at the grid's ``fe_index``,
    fine in Fc (``Fc_line``): shape (len(fe_index), nFc_line) [m]."""
    return surfaces[f"study_{name}_lines"].transpose("Fe", "Fc_line").values[fe_index]


def at_origin(surfaces: xr.Dataset, name: str) -> float:
    """Scalar ``name_origin`` of ``surrogates.nc``: a polynomial at Fe = Fc = 0 [m]."""
    return float(surfaces[f"{name}_origin"].values)
