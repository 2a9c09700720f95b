"""The stability section: counts, margin range and critical loads of the stability variables
of ``workspace.nc``; its card at the top of the page is
:func:`reports.page.findings.stability_finding`."""

from __future__ import annotations

from typing import Any

import numpy as np

from reports.data import RunData
from reports.grids import flag_names, output_on_grid, stability_grids, stability_missing


def section(data: RunData) -> dict[str, Any]:
    """Counts, margin range, deciding tests and critical loads of the stability variables of
    ``workspace.nc``.

    Every number is the file's: the cases are counted by its ``stable`` and ``status`` (or
    ``converged``) flags and by its ``stability_test``, the margin range is that of the margin
    :func:`reports.grids.stability_grids` picks (``conjugate_margin`` or ``stability_margin``)
    and the critical loads are its finite ``critical_Fe`` entries.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict
        ``available`` False with the ``missing`` variables when the file has no stability;
        else the counts (``total``, ``stable``, ``unstable``, ``failed`` and ``by_status``),
        ``decided_by`` (:attr:`reports.grids.StabilityGrids.decided_by`), the margin shown
        (``margin_variable``, ``margin_name``, ``margin_scale`` and ``margin_meaning``, the
        variable's ``long_name``), its ``min`` and ``max`` (in its scale: EI/L² or det T) with
        their loads [N], ``protocol``, ``has_critical``, ``n_fc`` and ``critical``
        (:attr:`reports.grids.StabilityGrids.critical`).
    """
    ws = data.workspace
    grids = stability_grids(data)
    if grids is None:
        return {"available": False, "missing": stability_missing(data)}
    fe, fc = ws["Fe"].values.astype(float), ws["Fc"].values.astype(float)
    finite = np.isfinite(grids.margin)
    extremes = {}
    for key, pick in (("min", np.nanargmin), ("max", np.nanargmax)):
        if finite.any():
            i, j = np.unravel_index(pick(grids.margin), grids.margin.shape)
            extremes[key] = {"value": float(grids.margin[i, j]), "Fe": fe[i], "Fc": fc[j]}
        else:
            extremes[key] = None
    by_status = []
    if "status" in ws and grids.failed.any():
        names = flag_names(dict(ws["status"].attrs))
        codes = output_on_grid(data, "status")[grids.failed].astype(int)
        for code, count in zip(*np.unique(codes, return_counts=True), strict=True):
            by_status.append(
                {"code": int(code), "name": names.get(int(code), ""), "count": int(count)}
            )
    protocol = ws.attrs.get("loading_protocol")
    source = grids.margin_source
    return {
        "available": True,
        "protocol": str(protocol).strip().rstrip(".") if protocol is not None else None,
        "total": int(grids.margin.size),
        "stable": int(grids.stable.sum()),
        "unstable": int(grids.unstable.sum()),
        "failed": int(grids.failed.sum()),
        "by_status": by_status,
        "decided_by": grids.decided_by,
        "margin_variable": source.variable,
        "margin_name": source.name,
        "margin_scale": source.scale,
        "margin_meaning": str(ws[source.variable].attrs.get("long_name", "")),
        "min": extremes["min"],
        "max": extremes["max"],
        "has_critical": "critical_Fe" in ws,
        "n_fc": int(fc.size),
        "critical": grids.critical,
    }
