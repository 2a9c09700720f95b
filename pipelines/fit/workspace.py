"""The fit itself: polynomial surrogates of a workspace's tip displacements and their errors.

Public API (stable; called by ``pipelines.stages``, ``pipelines.cli`` and the inverse problem)
---------------------------------------------------------------------------------------------
``fit_workspace(dataset, *, order="auto", max_order=6, holdout_fraction=0.2,
extrapolation_margin=0.1, seed=0, source="") -> dict``
    The content of ``fit.json`` (schema in ``docs/CONTRACTS.md``) plus top-level ``"cases"``
    (cases used and skipped) and ``"checks"`` (settings of the two error checks). ``dataset``
    is an ``xarray.Dataset`` in the ``workspace.nc`` schema, or a path to one.

The jobs around it live in their own modules: reading the workspace
(``pipelines.files.workspace``), the interpolation/extrapolation checks
(``pipelines.fit.checks``), the study's Tables 1-2 (``pipelines.fit.tables``), the files
``fit.json``/``coefficients.csv`` (``pipelines.fit.files``) and the polynomial itself
(``pipelines.fit.surrogate``, also ``surrogate_from_fit``).

Errors are measured on the fitting grid (``rmse``, ``max_abs_error``, ``r2``), by
interpolation and by extrapolation (see ``pipelines.fit.checks``).

Examples
--------
>>> import numpy as np, xarray as xr
>>> Fe, Fc = np.arange(0.0, 6.5, 0.5), np.arange(0.0, 10.5, 0.5)
>>> E, C = np.meshgrid(Fe, Fc, indexing="ij")
>>> ds = xr.Dataset({"ux": (("Fe", "Fc"), 4e-3 * C - 5e-5 * E**2 * C),
...                  "uz": (("Fe", "Fc"), -7e-4 * E + 9e-5 * C**2)},
...                 coords={"Fe": Fe, "Fc": Fc})
>>> result = fit_workspace(ds, order="auto", max_order=5)
>>> result["outputs"]["ux"]["order"], result["outputs"]["uz"]["order"]
(3, 2)
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from pipelines.errors import UserError
from pipelines.files.workspace import open_workspace, workspace_points
from pipelines.fit.checks import (
    extrapolation_check,
    extrapolation_mask,
    interpolation_check,
    interpolation_mask,
)
from pipelines.fit.conformal import conformal_summary
from pipelines.fit.surrogate import Scaling, fit_polynomial, n_terms, term_names
from pipelines.version import __version__

__all__ = ["CV_ROUNDOFF_FLOOR", "fit_workspace"]

#: Round-off floor of the CV RMSE, in units of max |data|: orders whose CV RMSE is within this
#: of the best one are equally good, and ``auto`` takes the lowest of them. A least-squares
#: fit in the scaled Legendre basis (cond < 1e3 up to order ~10 on a grid) has residuals at
#: about cond * eps * max|data|, which this bounds.
CV_ROUNDOFF_FLOOR = 1e3 * np.finfo(float).eps


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _parse_order(order: int | str) -> int | None:
    """``None`` for ``"auto"``, else a validated integer order."""
    if isinstance(order, str):
        if order.strip().lower() == "auto":
            return None
        if not order.strip().isdigit():
            raise UserError("--order", order, "a non-negative integer or 'auto'")
        order = int(order)
    if isinstance(order, bool) or not isinstance(order, int | np.integer) or order < 0:
        raise UserError("--order", order, "a non-negative integer or 'auto'")
    return int(order)


def _checked_order(order: int | str, max_order: int) -> int | None:
    """The requested order (None for ``"auto"``), once it and ``max_order`` are valid."""
    requested = _parse_order(order)
    if isinstance(max_order, bool) or not isinstance(max_order, int) or max_order < 1:
        raise UserError("--max-order", max_order, "an integer >= 1")
    return requested


def _check_terms(requested: int | None, used: int) -> None:
    """UserError when the ``used`` cases cannot determine an order ``requested``."""
    if requested is not None and n_terms(requested) > used:
        raise UserError(
            "--order",
            requested,
            f"an order with at most {used} terms ({used} usable cases); "
            f"order {requested} has {n_terms(requested)}",
        )


def _select_order(orders: list[int], cv_rmse: list[float], scale: float) -> int:
    """Lowest order whose CV RMSE is within the round-off floor of the best one."""
    finite = [(o, r) for o, r in zip(orders, cv_rmse, strict=True) if math.isfinite(r)]
    if not finite:
        raise UserError(
            "--order", "auto", "at least 4 cases not all on one line (order 1 has 3 terms)"
        )
    best = min(r for _, r in finite)
    return min(o for o, r in finite if r <= best + CV_ROUNDOFF_FLOOR * scale)


def check_cases(
    ds: xr.Dataset,
) -> tuple[NDArray[np.float64], NDArray[np.float64], dict[str, NDArray[np.float64]]] | None:
    """The workspace's converged check cases (:mod:`pipelines.sweep.check`): Fe, Fc [N] and
    each tip displacement [m]; None without them."""
    names = ("check_Fe", "check_Fc", "check_ux", "check_uy", "check_uz")
    if any(name not in ds.variables for name in names):
        return None
    kept = np.asarray(ds["check_converged"].values, dtype=bool) if "check_converged" in ds \
        else np.ones(ds.sizes[ds["check_Fe"].dims[0]], dtype=bool)
    values = {name[6:]: np.asarray(ds[name].values, dtype=float)[kept] for name in names}
    return values.pop("Fe"), values.pop("Fc"), values


def _fit_output(
    fe: NDArray[np.float64],
    fc: NDArray[np.float64],
    values: NDArray[np.float64],
    *,
    units: str,
    order: int | None,
    max_order: int,
    held_out: NDArray[np.bool_],
    inner: NDArray[np.bool_],
    inputs: tuple[str, str],
    check: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None,
) -> dict[str, Any]:
    scaling_Fe, scaling_Fc = Scaling.from_values(fe), Scaling.from_values(fc)
    top = max(max_order, order or 0)
    # Orders the data determine: more points than terms and a full-rank design matrix.
    cv_orders, cv_rmse = [], []
    for k in range(1, top + 1):
        if n_terms(k) < values.size:
            trial = fit_polynomial(fe, fc, values, k, scaling_Fe=scaling_Fe, scaling_Fc=scaling_Fc)
            if trial.rank == n_terms(k):
                cv_orders.append(k)
                cv_rmse.append(trial.loo_rmse)
    if order is None:
        order = _select_order(cv_orders, cv_rmse, float(np.max(np.abs(values))))
    fit = fit_polynomial(fe, fc, values, order, scaling_Fe=scaling_Fe, scaling_Fc=scaling_Fc)
    if fit.rank < n_terms(order):
        raise UserError(
            "--order",
            order,
            f"an order the data determine: rank {fit.rank} < {n_terms(order)} terms with "
            f"{np.unique(fe).size} distinct Fe and {np.unique(fc).size} distinct Fc values",
        )

    interpolation = interpolation_check(
        fe, fc, values, order, held_out=held_out, scaling_Fe=scaling_Fe, scaling_Fc=scaling_Fc
    )
    misses = None if check is None else check[2] - fit.surrogate(check[0], check[1])
    conformal = conformal_summary(fe, fc, values, order, held_out=held_out,
                                  scaling_Fe=scaling_Fe, scaling_Fc=scaling_Fc,
                                  check_residuals=misses)
    extrapolation = extrapolation_check(fe, fc, values, order, inner=inner)

    return {
        "order": order,
        "units": units,
        "terms": term_names(order, inputs),
        "coefficients": [float(c) for c in fit.surrogate.monomial_coefficients()],
        "rmse": fit.rmse,
        "max_abs_error": fit.max_abs_error,
        "r2": fit.r2,
        "cond": _finite_or_none(fit.cond),
        "rank": fit.rank,
        "cv": {
            "method": "loo",
            "orders": cv_orders,
            "rmse": [_finite_or_none(r) for r in cv_rmse],
        },
        "interpolation": interpolation,
        "extrapolation": extrapolation,
        "conformal": conformal,
        "linear_share": _finite_or_none(fit.surrogate.linear_share()),
    }


def fit_workspace(
    dataset: xr.Dataset | str | os.PathLike[str],
    *,
    order: int | str = "auto",
    max_order: int = 6,
    holdout_fraction: float = 0.2,
    extrapolation_margin: float = 0.1,
    seed: int = 0,
    source: str = "",
    inputs: tuple[str, str] = ("Fe", "Fc"),
) -> dict[str, Any]:
    """Fit polynomial surrogates of the tip displacements of a workspace.

    Parameters
    ----------
    dataset : xarray.Dataset or path
        Workspace in the ``workspace.nc`` schema (needs ``Fe, Fc, ux, uz``; ``uy`` and
        ``converged`` are used when present). Non-converged and non-finite cases are skipped.
    order : int or "auto"
        Total order of the polynomials; ``"auto"`` picks, per output, the lowest order whose
        leave-one-out RMSE is within round-off of the best among ``1..max_order``.
    max_order : int
        Highest order tried in the cross-validation table (also with a fixed ``order``).
    holdout_fraction : float
        Fraction of the interior points held out for the interpolation check [-].
    extrapolation_margin : float
        Fraction of each input range cut from both sides to form the inner sub-box of the
        extrapolation check [-].
    seed : int
        Seed of the hold-out selection (the result is reproducible).
    source : str
        Recorded as ``"source"``; default: the file the dataset was read from.
    inputs : (str, str)
        The names the dataset's ``Fe`` and ``Fc`` stand for (``"inputs"``, the scaling keys
        and the term names of fit.json); see :func:`pipelines.fit.groups.fit_study` for a
        study over other or more axes.

    Returns
    -------
    dict
        ``fit.json`` content (see ``docs/CONTRACTS.md``; coefficients in SI, m N^-(i+j),
        errors in m) plus ``"cases": {"total", "used",
        "skipped_nonconverged", "skipped_nonfinite"}`` and ``"checks": {"holdout_fraction",
        "seed", "extrapolation_margin"}`` (enough to rebuild the masks, see
        :func:`pipelines.fit.checks.check_masks`). Non-finite numbers are ``None``.

    Raises
    ------
    UserError
        Missing variable, unknown order string, an order with more terms than usable points
        or one the points do not determine (rank-deficient design), ``max_order < 1``.

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> E, C = np.meshgrid(np.arange(4.0), np.arange(5.0), indexing="ij")
    >>> ds = xr.Dataset({"ux": (("Fe", "Fc"), 1e-3 * C), "uz": (("Fe", "Fc"), -1e-3 * E)},
    ...                 coords={"Fe": np.arange(4.0), "Fc": np.arange(5.0)})
    >>> [round(c, 15) for c in fit_workspace(ds, order=1)["outputs"]["ux"]["coefficients"]]
    [0.0, 0.0, 0.001]
    """
    requested = _checked_order(order, max_order)
    ds = open_workspace(dataset)
    points = workspace_points(ds)
    used = points.Fe.size
    _check_terms(requested, used)
    held_out = interpolation_mask(points.Fe, points.Fc, fraction=holdout_fraction, seed=seed)
    inner = extrapolation_mask(points.Fe, points.Fc, extrapolation_margin)
    checks = check_cases(ds)
    outputs = {
        name: _fit_output(points.Fe, points.Fc, values, units=points.units[name],
                          order=requested, max_order=max_order, held_out=held_out, inner=inner,
                          inputs=inputs,
                          check=None if checks is None else (*checks[:2], checks[2][name]))
        for name, values in points.outputs.items()
    }
    scaling = {
        name: {"center": s.center, "half_range": s.half_range}
        for name, s in zip(inputs, map(Scaling.from_values, (points.Fe, points.Fc)), strict=True)
    }
    return {
        "softreach_version": __version__,
        "source": source or str(ds.encoding.get("source", "")),
        "inputs": list(inputs),
        "scaling": scaling,
        "outputs": outputs,
        "cases": {
            "total": points.total,
            "used": used,
            "skipped_nonconverged": points.skipped_nonconverged,
            "skipped_nonfinite": points.skipped_nonfinite,
        },
        "checks": {
            "holdout_fraction": holdout_fraction,
            "seed": seed,
            "extrapolation_margin": extrapolation_margin,
        },
    }
