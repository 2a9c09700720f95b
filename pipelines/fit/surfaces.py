"""What the report draws of a fit: its polynomials evaluated, ``surrogates.nc``'s content.

The report reads result files only, so the fit stage evaluates its polynomials where the
report shows them (schema in docs/CONTRACTS.md): every fitted output on the workspace's grid
and on a fine grid over the same box (:data:`FINE_POINTS` values per input); with the study's
Tables 1-2 in the fit (``fit.json``'s ``study`` block), those polynomials and our own cubic of
the same cases on the grid, the study's on the fine grid and on lines of constant Fe that are
fine in Fc (:data:`LINE_POINTS` values over the study's interval), and each at Fe = Fc = 0.
Every value comes from the polynomial as ``fit.json`` stores it
(:func:`pipelines.fit.surrogate.surrogate_from_fit`), so a reader of the two files sees one
polynomial.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

from pipelines.fit.surrogate import PolynomialSurrogate, Scaling, surrogate_from_fit
from pipelines.version import __version__

#: Values per input of the fine grid (the report's surfaces).
FINE_POINTS = 30
#: Values in Fc of the study's lines of constant Fe (the report's workspace figure).
LINE_POINTS = 60
#: The study's polynomials in the ``study`` block: Table 1 is x, Table 2 z.
STUDY_OUTPUTS = ("x", "z")


def surrogate_surfaces(fit: dict[str, Any], workspace: xr.Dataset, *,
                       fit_sha256: str = "") -> xr.Dataset | None:
    """``surrogates.nc``'s content for a fit of one robot over two inputs; None for a fit of
    several groups (its page draws their coefficients, not their surfaces).

    Parameters
    ----------
    fit : dict
        ``fit.json``'s content (:func:`pipelines.fit.groups.fit_study`, with its ``study``
        block when it has one).
    workspace : xarray.Dataset
        The fitted workspace (its input axes give the grid).
    fit_sha256 : str
        The SHA-256 (hex) of the ``fit.json`` text these polynomials are of (attribute
        ``fit_sha256``): a reader tells a ``surrogates.nc`` of another fit by it.

    Returns
    -------
    xarray.Dataset or None

    Examples
    --------
    >>> from pipelines.fit.groups import fit_study
    >>> fe, fc = np.arange(0.0, 4.0), np.arange(0.0, 5.0)
    >>> E, C = np.meshgrid(fe, fc, indexing="ij")
    >>> ws = xr.Dataset({"ux": (("Fe", "Fc"), 1e-3 * C), "uz": (("Fe", "Fc"), -1e-3 * E)},
    ...                 coords={"Fe": fe, "Fc": fc})
    >>> surfaces = surrogate_surfaces(fit_study(ws, order=1), ws)
    >>> float(surfaces.ux.sel(Fe=2.0, Fc=3.0)), surfaces.ux_fine.shape
    (0.003, (30, 30))
    """
    if "outputs" not in fit:
        return None
    first, second = fit["inputs"]
    a = workspace[first].values.astype(float)
    b = workspace[second].values.astype(float)
    fine_a = np.linspace(a.min(), a.max(), FINE_POINTS)
    fine_b = np.linspace(b.min(), b.max(), FINE_POINTS)
    grid = (a[:, None], b[None, :])
    fine = np.meshgrid(fine_a, fine_b, indexing="ij")
    on_grid, on_fine = (first, second), (f"{first}_fine", f"{second}_fine")
    data: dict[str, Any] = {}
    for name, out in fit["outputs"].items():
        surrogate = surrogate_from_fit(fit, name)
        units = out.get("units", "m")
        data[name] = (on_grid, surrogate(*grid), {
            "long_name": f"the fitted polynomial of {name} on the workspace's grid",
            "units": units})
        data[f"{name}_fine"] = (on_fine, surrogate(*fine), {
            "long_name": f"the fitted polynomial of {name} on the fine grid", "units": units})
    coords = {
        first: (first, a, dict(workspace[first].attrs)),
        second: (second, b, dict(workspace[second].attrs)),
        f"{first}_fine": (f"{first}_fine", fine_a, {
            "long_name": f"{first} of the fine grid", "units": workspace[first].attrs.get(
                "units", "N")}),
        f"{second}_fine": (f"{second}_fine", fine_b, {
            "long_name": f"{second} of the fine grid", "units": workspace[second].attrs.get(
                "units", "N")}),
    }
    if isinstance(fit.get("study"), dict):
        line = _study_variables(fit["study"], grid, fine, a, b, data)
        coords["Fc_line"] = ("Fc_line", line, {
            "long_name": "Fc of the study's lines of constant Fe", "units": "N"})
    attrs = {
        "title": "The fit's polynomials evaluated where the report draws them",
        "softreach_version": __version__,
        "source": fit.get("source", ""),
        "fit_sha256": fit_sha256,
        "units_note": "SI units: m, N",
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _study_variables(block: dict[str, Any], grid: tuple, fine: list, fe: np.ndarray,
                     fc: np.ndarray, data: dict[str, Any]) -> np.ndarray:
    """Add the study's and our cubic's values to ``data``; returns the Fc values of the
    study's lines [N]."""
    interval = block["interval"]
    scalings = [Scaling(0.5 * (lo + hi), 0.5 * (hi - lo)) for lo, hi in
                (interval["Fe"], interval["Fc"])]
    (fc_lo, fc_hi) = interval["Fc"]
    line = np.linspace(max(fc_lo, fc.min()), min(fc_hi, fc.max()), LINE_POINTS)
    lines = (fe[:, None], line[None, :])
    for name in STUDY_OUTPUTS:
        table = 1 if name == "x" else 2
        out = block["outputs"][name]
        study = PolynomialSurrogate.from_monomial(out["coefficients"], *scalings)
        described = f"the study's Table {table} ({name})"
        data[f"study_{name}"] = (("Fe", "Fc"), study(*grid), {
            "long_name": f"{described} on the workspace's grid", "units": "m"})
        data[f"study_{name}_fine"] = (("Fe_fine", "Fc_fine"), study(*fine), {
            "long_name": f"{described} on the fine grid", "units": "m"})
        data[f"study_{name}_lines"] = (("Fe", "Fc_line"), study(*lines), {
            "long_name": f"{described} on lines of constant Fe", "units": "m"})
        data[f"study_{name}_origin"] = ((), float(study(0.0, 0.0)), {
            "long_name": f"{described} at Fe = Fc = 0", "units": "m"})
        ours = out.get("ours")
        if isinstance(ours, dict):
            cubic = PolynomialSurrogate.from_monomial(ours["coefficients"], *scalings)
            data[f"ours_{name}"] = (("Fe", "Fc"), cubic(*grid), {
                "long_name": f"our cubic of the same cases as {described}, on the grid",
                "units": "m"})
            data[f"ours_{name}_origin"] = ((), float(cubic(0.0, 0.0)), {
                "long_name": f"our cubic of the same cases as {described}, at Fe = Fc = 0",
                "units": "m"})
    return line
