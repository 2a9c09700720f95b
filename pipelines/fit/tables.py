"""The study's own polynomials (Tables 1-2) and their errors against a workspace.

The study fits third-order polynomials in the tip load ``Fe`` and the chamber force ``Fc``
(Eq. (14)) over its interval Fe in [0, 6] N, Fc in [0, 10] N, and prints their monomial
coefficients in Tables 1 (tip x) and 2 (tip z). Here they become
:class:`pipelines.fit.surrogate.PolynomialSurrogate` objects on that interval (the one evaluator of
polynomials in the project).

Public API (stable)
-------------------
``STUDY_COEFFICIENTS: dict[str, tuple[float, ...]]``
    Tables 1 (``"x"``) and 2 (``"z"``) in Eq. (14) order [m N^-(i+j)].
``study_surrogate(name) -> PolynomialSurrogate``
    The study's polynomial ``"x"`` or ``"z"``.
``compare_with_study(dataset) -> dict``
    Errors (polynomial - data) of both against a workspace [m].
``study_block(dataset) -> dict``
    The ``"study"`` block of ``fit.json``: Tables 1-2, our own order-3 coefficients on the
    same interval, and the study's errors against the workspace (schema in CONTRACTS.md).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import xarray as xr

from pipelines.errors import UserError
from pipelines.files.workspace import open_workspace, workspace_points
from pipelines.fit.checks import error_summary
from pipelines.fit.surrogate import (
    PolynomialSurrogate,
    Scaling,
    fit_polynomial,
    n_terms,
    term_names,
)

__all__ = [
    "STUDY_COEFFICIENTS",
    "STUDY_SCALING_FC",
    "STUDY_SCALING_FE",
    "compare_with_study",
    "study_block",
    "study_surrogate",
]

#: The study's polynomial order (Eq. (14)).
STUDY_ORDER = 3
#: Tolerance on the interval bounds when deciding that a case lies inside the study's
#: interval [N] (grid values such as 0.1 * 60 may land a few ulp outside).
INTERVAL_TOLERANCE = 1e-9

#: The study's third-order polynomials, Tables 1 and 2, in Eq. (14) order [m N^-(i+j)]:
#: ``x`` is the tip's horizontal coordinate, ``z`` the tip's vertical displacement (``uz``).
STUDY_COEFFICIENTS: dict[str, tuple[float, ...]] = {
    "x": (
        0.00053,
        -0.001239,
        0.00431,
        0.0005059,
        -0.0008825,
        -1.349e-5,
        -5.366e-5,
        6.66e-5,
        4.519e-6,
        -5.082e-7,
    ),
    "z": (
        -0.0003464,
        -0.0007543,
        0.0002173,
        0.0001893,
        -0.0002307,
        9.324e-5,
        -2.785e-5,
        3.801e-5,
        -1.54e-5,
        -3.171e-8,
    ),
}


#: The study's interval of tip loads, Fe in [0, 6] N, as a scaling of the Legendre form.
STUDY_SCALING_FE = Scaling(center=3.0, half_range=3.0)
#: The study's interval of chamber forces, Fc in [0, 10] N.
STUDY_SCALING_FC = Scaling(center=5.0, half_range=5.0)


def study_surrogate(name: str) -> PolynomialSurrogate:
    """The study's third-order polynomial of the tip ``"x"`` (Table 1) or ``"z"`` (Table 2).

    Parameters
    ----------
    name : str
        ``"x"`` or ``"z"``.

    Returns
    -------
    PolynomialSurrogate
        Evaluates in metres at ``Fe, Fc`` in newtons (scaled on the study's interval).

    Raises
    ------
    UserError
        If ``name`` is neither ``"x"`` nor ``"z"``.

    Examples
    --------
    >>> round(float(study_surrogate("x")(0.0, 0.0)), 8)      # c0 of Table 1 [m]
    0.00053
    >>> round(float(study_surrogate("z")(1.0, 0.0)), 10)     # c0 + c1 + c3 + c6 of Table 2
    -0.00093925
    """
    if name not in STUDY_COEFFICIENTS:
        raise UserError("study polynomial", name, f"one of {sorted(STUDY_COEFFICIENTS)}")
    return PolynomialSurrogate.from_monomial(
        STUDY_COEFFICIENTS[name], STUDY_SCALING_FE, STUDY_SCALING_FC
    )


def compare_with_study(dataset: xr.Dataset | str | os.PathLike[str]) -> dict[str, Any]:
    """Errors (polynomial - data) of the study's Tables 1-2 polynomials on a workspace [m].

    Table 1 is compared with the tip's horizontal coordinate ``x`` (``ux`` if the file has no
    ``x``), Table 2 with ``uz``.

    Parameters
    ----------
    dataset : xarray.Dataset or path
        Workspace in the ``workspace.nc`` schema (its converged, finite cases are used).

    Returns
    -------
    dict
        ``{"x": {...}, "z": {...}}``, each with ``rmse`` and ``max_abs_error`` [m] and
        ``error_at_origin``: the polynomial at ``Fe = Fc = 0`` minus the data there [m] (None
        when the workspace has no such case).

    Examples
    --------
    >>> import xarray as xr
    >>> ds = xr.Dataset({"ux": ("Fe", [0.0]), "uz": ("Fe", [0.0]), "Fc": ("Fe", [0.0])},
    ...                 coords={"Fe": [0.0]})
    >>> round(compare_with_study(ds)["x"]["error_at_origin"], 8)
    0.00053
    """
    points = workspace_points(dataset)
    origin = np.flatnonzero((points.Fe == 0.0) & (points.Fc == 0.0))
    out = {}
    for name, values in (("x", points.tip_x), ("z", points.outputs["uz"])):
        error = study_surrogate(name)(points.Fe, points.Fc) - values
        out[name] = {
            **error_summary(error),
            "error_at_origin": float(error[origin[0]]) if origin.size else None,
        }
    return out


def _inside_interval(fe: np.ndarray, fc: np.ndarray) -> np.ndarray:
    """True for the cases inside the study's interval Fe in [0, 6] N, Fc in [0, 10] N."""
    inside = np.ones(fe.shape, dtype=bool)
    for values, scaling in ((fe, STUDY_SCALING_FE), (fc, STUDY_SCALING_FC)):
        lo, hi = scaling.bounds
        inside &= (values >= lo - INTERVAL_TOLERANCE) & (values <= hi + INTERVAL_TOLERANCE)
    return inside


def _our_cubic(fe: np.ndarray, fc: np.ndarray, values: np.ndarray) -> dict[str, Any] | None:
    """Our own order-3 least-squares polynomial of the same cases, in Eq. (14) order [m]."""
    if values.size <= n_terms(STUDY_ORDER):
        return None
    fit = fit_polynomial(
        fe, fc, values, STUDY_ORDER, scaling_Fe=STUDY_SCALING_FE, scaling_Fc=STUDY_SCALING_FC
    )
    if fit.rank < n_terms(STUDY_ORDER):
        return None
    return {
        "coefficients": [float(c) for c in fit.surrogate.monomial_coefficients()],
        "rmse": fit.rmse,
        "max_abs_error": fit.max_abs_error,
    }


def study_block(dataset: xr.Dataset | str | os.PathLike[str]) -> dict[str, Any]:
    """The study's Tables 1-2 beside our own cubic and their errors on a workspace.

    Only the converged, finite cases inside the study's interval (Fe in [0, 6] N, Fc in
    [0, 10] N) are used, so that neither polynomial is extrapolated. Table 1 is compared with
    the tip's horizontal coordinate ``x`` (``ux`` if the file has no ``x``), Table 2 with the
    tip's vertical displacement ``uz``.

    Parameters
    ----------
    dataset : xarray.Dataset or path
        Workspace in the ``workspace.nc`` schema.

    Returns
    -------
    dict
        JSON-ready: ``source``, ``order``, ``terms``, ``interval`` (``{"Fe": [lo, hi], "Fc":
        [lo, hi]}`` [N]), ``cases`` (``used``, ``inside_interval``) and ``outputs``
        ``{"x": ..., "z": ...}``, each with ``table`` (1 or 2), ``compared_with`` (the
        workspace variable), ``units``, ``coefficients`` (the study's, m N^-(i+j)),
        ``ours`` (our order-3 coefficients, ``rmse`` and ``max_abs_error`` of that fit on
        the same cases, or None when they do not determine a cubic), ``rmse``,
        ``max_abs_error`` and ``error_at_origin`` of the study's polynomial minus the data
        [m], and ``worst`` (``Fe``, ``Fc`` [N] and ``error`` [m] of the largest
        difference). Errors are None when no case lies inside the interval.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> fe, fc = np.arange(0.0, 7.0), np.arange(0.0, 11.0, 2.0)
    >>> zero = xr.DataArray(np.zeros((7, 6)), dims=("Fe", "Fc"))
    >>> ds = xr.Dataset({"ux": zero, "uz": zero}, coords={"Fe": fe, "Fc": fc})
    >>> block = study_block(ds)
    >>> block["outputs"]["x"]["error_at_origin"], block["cases"]["inside_interval"]
    (0.00053, 42)
    >>> block["outputs"]["z"]["ours"]["coefficients"] == [0.0] * 10   # data all zero
    True
    """
    ds = open_workspace(dataset)
    points = workspace_points(ds)
    inside = _inside_interval(points.Fe, points.Fc)
    fe, fc = points.Fe[inside], points.Fc[inside]
    origin = np.flatnonzero((fe == 0.0) & (fc == 0.0))
    outputs: dict[str, Any] = {}
    for table, name, data_name, values in (
        (1, "x", "x" if "x" in ds.variables else "ux", points.tip_x[inside]),
        (2, "z", "uz", points.outputs["uz"][inside]),
    ):
        error = study_surrogate(name)(fe, fc) - values
        worst = None
        if error.size:
            k = int(np.argmax(np.abs(error)))
            worst = {"Fe": float(fe[k]), "Fc": float(fc[k]), "error": float(error[k])}
        outputs[name] = {
            "table": table,
            "compared_with": data_name,
            "units": "m",
            "coefficients": list(STUDY_COEFFICIENTS[name]),
            "ours": _our_cubic(fe, fc, values),
            **error_summary(error),
            "error_at_origin": float(error[origin[0]]) if origin.size else None,
            "worst": worst,
        }
    return {
        "source": "the seed study, Tables 1 (x) and 2 (z): third-order polynomials, Eq. (14)",
        "order": STUDY_ORDER,
        "terms": term_names(STUDY_ORDER),
        "interval": {
            "Fe": list(STUDY_SCALING_FE.bounds),
            "Fc": list(STUDY_SCALING_FC.bounds),
        },
        "cases": {"used": int(points.Fe.size), "inside_interval": int(inside.sum())},
        "outputs": outputs,
    }
