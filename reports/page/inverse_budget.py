"""The inverse's column of the uncertainty budget: how far each source moves the chamber force
a target needs.

``softreach inverse --Fe FE --x X`` finds the chamber force Fc that puts the tip at x. An
uncertainty ``h`` in the tip's x at a case moves that force by ``h / (dux/dFc)`` to first
order, with ``dux/dFc`` the rod's sensitivity there (workspace.nc's ``ux`` by central
differences along Fc, one-sided at the ends). Each source's x part gives its column:

- parameters: half of ``ux_high - ux_low`` at every case;
- model form: ``|diff_x|`` (validation.nc) at every converged FEM point, the sensitivity
  interpolated there;
- surrogate: the ux interval's largest half width (fit.json ``conformal``) at every case;

each the largest over its cases, in N, with where. The FEM's mesh and band have no x part in
the files (they are norms of the tip difference) and get none. Nothing is solved: arithmetic on
the run's files.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from reports.data import RunData
from reports.grids import converged_grid, output_on_grid
from reports.html import num

__all__ = ["chamber_force_spread", "sensitivity"]


def sensitivity(data: RunData) -> np.ndarray | None:
    """The rod's ``dux/dFc`` on the (Fe, Fc) grid [m/N]; None without a grid over Fe and Fc
    of at least two Fc values."""
    ws = data.workspace
    if "ux" not in ws or set(ws["ux"].dims) != {"Fe", "Fc"} or ws.sizes["Fc"] < 2:
        return None
    ux = np.where(converged_grid(data), output_on_grid(data, "ux"), np.nan)
    return np.gradient(ux, ws["Fc"].values.astype(float), axis=1)


def _largest(spread: np.ndarray, fe: np.ndarray, fc: np.ndarray) -> dict[str, Any] | None:
    """The largest finite force spread [N] and its case, or None."""
    spread = np.where(np.isfinite(spread), spread, -np.inf).ravel()
    if not np.isfinite(spread).any():
        return None
    k = int(np.argmax(spread))
    return {"force": float(spread[k]),
            "where": f"Fe = {num(float(fe.ravel()[k]))} N, Fc = {num(float(fc.ravel()[k]))} N"}


def chamber_force_spread(data: RunData, surrogate_half_width: float | None
                         ) -> dict[str, dict[str, Any] | None]:
    """Each source's first-order spread of the chamber force a target x needs [N].

    Parameters
    ----------
    data : RunData
        The loaded run.
    surrogate_half_width : float or None
        The surrogate's largest ux half width [m] (fit.json ``conformal``), None without one.

    Returns
    -------
    dict
        By source key (``parameters``, ``model_form``, ``surrogate``): ``{"force" [N],
        "where"}`` at its largest, or None where the run does not assess it or has no
        sensitivity (an empty dict without an (Fe, Fc) grid).
    """
    slope = sensitivity(data)
    if slope is None:
        return {}
    ws = data.workspace
    fe, fc = np.meshgrid(ws["Fe"].values.astype(float), ws["Fc"].values.astype(float),
                         indexing="ij")
    steep = np.where(np.abs(slope) > 0, np.abs(slope), np.nan)
    out: dict[str, dict[str, Any] | None] = {"parameters": None, "model_form": None,
                                              "surrogate": None}
    if "ux_low" in ws and "ux_high" in ws:
        half = 0.5 * (output_on_grid(data, "ux_high") - output_on_grid(data, "ux_low"))
        out["parameters"] = _largest(half / steep, fe, fc)
    if surrogate_half_width is not None:
        out["surrogate"] = _largest(surrogate_half_width / steep, fe, fc)
    val = data.validation
    if val is not None and "diff_x" in val:
        grid = xr.DataArray(steep, coords={"Fe": fe[:, 0], "Fc": fc[0]}, dims=("Fe", "Fc"))
        pe, pc = val["Fe"].values.astype(float), val["Fc"].values.astype(float)
        at = grid.interp(Fe=xr.DataArray(pe, dims="p"), Fc=xr.DataArray(pc, dims="p")).values
        ok = val["converged"].values.astype(int) == 1 if "converged" in val else True
        spread = np.where(ok, np.abs(val["diff_x"].values.astype(float)) / at, np.nan)
        out["model_form"] = _largest(spread, pe, pc)
    return out
