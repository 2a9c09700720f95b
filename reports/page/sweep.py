"""The rod sweep's tables: the robot's properties, the swept grid, the solver settings with
their iteration and residual statistics, the convergence counts and every rod case, all from
``workspace.nc``."""

from __future__ import annotations

from typing import Any

import numpy as np

from reports.data import RunData
from reports.grids import converged_grid, output_on_grid, stability_grids
from reports.page.provenance import flatten

MAX_FAILED_ROWS = 60
"""Rows of the table of non-converged rod cases shown before it is cut."""

ROBOT_ATTRS = (
    ("length", "length", "m"),
    ("bending_stiffness", "bending stiffness EI", "N m²"),
    ("axial_stiffness", "axial stiffness EA", "N"),
    ("shear_stiffness", "shear stiffness", "N"),
    ("chamber_area", "chamber area", "m²"),
    ("chamber_offset", "chamber offset a", "m"),
    ("torsion_stiffness", "torsion stiffness GJ", "N m²"),
    ("linear_density", "linear density", "kg/m"),
)
"""Global attributes of ``workspace.nc`` shown as the robot's properties."""

SOLVER_ATTRS = ("elements", "constitutive", "actuation")
"""Global attributes of ``workspace.nc`` shown as solver settings."""

SOLVER_SECTIONS = ("solver", "numerics")
"""Top-level config sections shown again under solver settings when present."""

def robot(data: RunData) -> list[dict[str, Any]]:
    """The robot's properties from the global attributes of ``workspace.nc``.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    list of dict
        ``name``, ``value``, ``unit`` and ``key`` (the attribute) of each of
        :data:`ROBOT_ATTRS` the file holds.
    """
    attrs = data.workspace.attrs
    return [
        {"name": label, "value": attrs[key], "unit": unit, "key": key}
        for key, label, unit in ROBOT_ATTRS
        if key in attrs
    ]


def solver(data: RunData) -> dict[str, Any]:
    """Solver settings, and iteration and residual statistics of the converged cases.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict
        ``rows`` (``name``, ``value``) and ``stats`` (``name``, ``units``, ``min``,
        ``median``, ``max`` of ``iterations`` and of ``residual`` [N m]).
    """
    ws = data.workspace
    rows = [{"name": k, "value": ws.attrs[k]} for k in SOLVER_ATTRS if k in ws.attrs]
    for section in SOLVER_SECTIONS:
        if isinstance(data.config.get(section), dict):
            rows += [{"name": k, "value": v} for k, v in flatten(data.config[section], section)]
    ok = converged_grid(data)
    stats = []
    for name in ("iterations", "residual"):
        if name in ws and ok.any():
            values = ws[name].transpose("Fe", "Fc").values.astype(float)[ok]
            stats.append(
                {
                    "name": name,
                    "units": ws[name].attrs.get("units", ""),
                    "min": float(np.nanmin(values)),
                    "median": float(np.nanmedian(values)),
                    "max": float(np.nanmax(values)),
                }
            )
    return {"rows": rows, "stats": stats}


def convergence(data: RunData) -> dict[str, Any]:
    """Counts of converged cases and the list of those that did not converge.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict
        ``total``, ``converged``, ``has_flag`` (the file has ``converged``), ``failed`` (the
        first :data:`MAX_FAILED_ROWS` cases that did not converge) and ``failed_cut`` (how
        many more there are).
    """
    ws = data.workspace
    ok = converged_grid(data)
    fe, fc = ws["Fe"].values, ws["Fc"].values
    failed = []
    for i, j in zip(*np.nonzero(~ok), strict=True):
        failed.append(
            {
                "Fe": float(fe[i]),
                "Fc": float(fc[j]),
                "iterations": ws["iterations"].values[i, j] if "iterations" in ws else None,
                "residual": ws["residual"].values[i, j] if "residual" in ws else None,
            }
        )
    return {
        "total": int(ok.size),
        "converged": int(ok.sum()),
        "has_flag": "converged" in ws,
        "failed": failed[:MAX_FAILED_ROWS],
        "failed_cut": max(len(failed) - MAX_FAILED_ROWS, 0),
    }


def grid(data: RunData) -> list[dict[str, Any]]:
    """The swept axes: name, units, range and count.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    list of dict
        ``name``, ``units``, ``long_name``, ``min``, ``max`` and ``n`` of Fe and of Fc.
    """
    rows = []
    for dim in ("Fe", "Fc"):
        values = data.workspace[dim].values.astype(float)
        rows.append(
            {
                "name": dim,
                "units": data.workspace[dim].attrs.get("units", ""),
                "long_name": data.workspace[dim].attrs.get("long_name", ""),
                "min": float(values.min()),
                "max": float(values.max()),
                "n": values.size,
            }
        )
    return rows


def cases(data: RunData) -> list[dict[str, Any]]:
    """Every rod case: loads, tip position and displacement, solver outcome.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    list of dict
        One row per (Fe, Fc) [N], Fe outer: the workspace's values there (``x``, ``z``,
        ``ux``, ``uz`` [m], ``iterations``, ``residual``, those present), ``converged``,
        ``stable`` and ``pressure`` [Pa] when the file has them, and ``margin`` (in its
        scale: EI/L² or det T) when it has stability: the margin the stability section shows
        (:attr:`reports.grids.StabilityGrids.margin_source`).
    """
    ws = data.workspace
    fe, fc = ws["Fe"].values, ws["Fc"].values
    arrays = {
        k: output_on_grid(data, k)
        for k in ("x", "z", "ux", "uz", "iterations", "residual")
        if k in ws
    }
    grids = stability_grids(data)
    if grids is not None:
        arrays["margin"] = grids.margin
    ok = converged_grid(data)
    # The pressure of each Fc as the sweep wrote it (workspace.nc chamber_pressure [Pa]); the
    # report does not convert forces to pressures itself.
    pressure = (
        ws["chamber_pressure"].values.astype(float)
        if "chamber_pressure" in ws and ws["chamber_pressure"].dims == ("Fc",)
        else None
    )
    rows = []
    for i in range(fe.size):
        for j in range(fc.size):
            row = {k: v[i, j] for k, v in arrays.items()}
            row.update(Fe=float(fe[i]), Fc=float(fc[j]), converged=bool(ok[i, j]))
            if "stable" in ws:
                row["stable"] = bool(ws["stable"].values[i, j] == 1)
            if pressure is not None:
                row["pressure"] = float(pressure[j])
            rows.append(row)
    return rows
