"""The `fit` stage: polynomial surrogates of a workspace with their errors measured three ways.

Public API (stable; called by ``pipelines.cli`` and the report)
---------------------------------------------------------------
``fit_workspace(dataset, order="auto", max_order=6, *, holdout_fraction=0.2,
extrapolation_margin=0.1, seed=0, source="") -> dict``
    The content of ``fit.json`` (schema in ``docs/CONTRACTS.md``) plus top-level ``"cases"``
    (cases used and skipped) and ``"checks"`` (settings of the two error checks). ``dataset``
    is an ``xarray.Dataset`` in the ``workspace.nc`` schema, or a path to one.
``write_fit(result, out_dir) -> tuple[Path, Path]``
    Writes ``out_dir/fit.json`` and ``out_dir/coefficients.csv`` atomically.
``workspace_points(dataset) -> WorkspacePoints``
    The usable cases (converged, finite) as flat arrays.
``interpolation_mask(Fe, Fc, fraction, seed) -> ndarray[bool]``
    The held-out interior points of the interpolation check.
``extrapolation_mask(Fe, Fc, margin) -> ndarray[bool]``
    The points inside the inner sub-box of the extrapolation check.
``check_masks(fit, Fe, Fc) -> (held_out, inner)``
    Both masks of a fit, rebuilt from its ``"checks"`` entry.
``surrogate_from_fit(fit, output) -> PolynomialSurrogate``
    Rebuild a surrogate from a ``fit.json`` dict.
``compare_with_study(dataset) -> dict``
    Errors of the study's own Tables 1-2 polynomials against a workspace.

Errors are measured
- on the fitting grid (``rmse``, ``max_abs_error``, ``r2``);
- by interpolation: a fraction of the *interior* points (strictly inside the Fe and Fc range)
  is held out, the same order is refitted on the rest and evaluated on the held-out points;
- by extrapolation: the same order is fitted on the points of an inner sub-box (each range
  shrunk by ``extrapolation_margin`` of its width on both sides) and evaluated on all others.
A check whose training points cannot determine the order (too few, or rank deficient) reports
``null`` errors (``held_out`` 0 for interpolation).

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

import csv
import importlib.metadata
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import ArrayLike, NDArray

from pipelines.atomic import atomic_path
from pipelines.errors import UserError
from pipelines.surrogate import (
    PolynomialSurrogate,
    Scaling,
    evaluate_monomial,
    fit_polynomial,
    n_terms,
    term_exponents,
    term_names,
)

__all__ = [
    "STUDY_COEFFICIENTS",
    "WorkspacePoints",
    "check_masks",
    "compare_with_study",
    "extrapolation_mask",
    "fit_workspace",
    "interpolation_mask",
    "surrogate_from_fit",
    "workspace_points",
    "write_fit",
]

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

REQUIRED_VARIABLES = ("Fe", "Fc", "ux", "uz")
#: Relative spread of ``uy`` (against ux, uz) below which ``uy`` counts as not varying.
UY_VARIES_RTOL = 1e-9
#: Round-off floor of the CV RMSE, in units of max |data|: orders whose CV RMSE is within this
#: of the best one are equally good, and ``auto`` takes the lowest of them. A least-squares
#: fit in the scaled Legendre basis (cond < 1e3 up to order ~10 on a grid) has residuals at
#: about cond * eps * max|data|, which this bounds.
CV_ROUNDOFF_FLOOR = 1e3 * np.finfo(float).eps


@dataclass(frozen=True)
class WorkspacePoints:
    """The usable cases of a workspace, flattened.

    Attributes
    ----------
    Fe, Fc : ndarray
        Tip load and chamber force of each used case [N].
    outputs : dict[str, ndarray]
        Fitted tip displacements by name (``ux``, ``uz`` and ``uy`` if it varies) [m].
    units : dict[str, str]
        Units of each output.
    tip_x : ndarray
        Tip's horizontal coordinate ``x`` of each used case [m] (``ux`` if the file has no x).
    total, skipped_nonconverged, skipped_nonfinite : int
        Number of cases in the file, and of those left out.
    """

    Fe: NDArray[np.float64]
    Fc: NDArray[np.float64]
    outputs: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    tip_x: NDArray[np.float64]
    total: int
    skipped_nonconverged: int
    skipped_nonfinite: int


def _open(dataset: xr.Dataset | str | os.PathLike[str]) -> xr.Dataset:
    if isinstance(dataset, xr.Dataset):
        return dataset
    path = Path(dataset)
    if not path.is_file():
        raise UserError("workspace", str(path), "an existing workspace.nc file")
    try:
        return xr.load_dataset(path)
    except (OSError, ValueError) as exc:
        raise UserError("workspace", str(path), f"a readable netCDF file ({exc})") from exc


def workspace_points(dataset: xr.Dataset | str | os.PathLike[str]) -> WorkspacePoints:
    """Extract the converged, finite cases of a ``workspace.nc`` dataset as flat arrays.

    ``Fe`` and ``Fc`` may be grid coordinates (the sweep's layout) or per-point variables
    (a user's scattered measurements); they are broadcast against ``ux``.

    Raises
    ------
    UserError
        If one of ``Fe, Fc, ux, uz`` is missing, or no case is usable.

    Examples
    --------
    >>> import xarray as xr
    >>> ds = xr.Dataset({"ux": ("Fe", [0.0, 1e-3]), "uz": ("Fe", [0.0, -1e-3]),
    ...                  "Fc": ("Fe", [0.0, 1.0])}, coords={"Fe": [0.0, 1.0]})
    >>> workspace_points(ds).Fc.tolist()
    [0.0, 1.0]
    """
    ds = _open(dataset)
    for name in REQUIRED_VARIABLES:
        if name not in ds.variables:
            raise UserError(
                "workspace", f"missing variable {name!r}", "a file with Fe, Fc, ux and uz"
            )
    swept = set(ds["Fe"].dims) | set(ds["Fc"].dims)
    if not set(ds["ux"].dims) <= swept:
        raise UserError(
            "workspace",
            f"ux dims {tuple(ds['ux'].dims)}",
            "ux over the Fe and Fc dims only (select one value of the other swept quantities)",
        )
    names = ["ux", "uz"] + (["uy"] if "uy" in ds.variables else [])
    extra = ["x"] if "x" in ds.variables else []
    arrays = xr.broadcast(*(ds[n] for n in ["ux", "Fe", "Fc", *names[1:], *extra]))
    template = arrays[0]
    flat = {
        n: np.asarray(a.transpose(*template.dims).values, dtype=float).ravel()
        for n, a in zip(["ux", "Fe", "Fc", *names[1:], *extra], arrays, strict=True)
    }
    total = flat["ux"].size
    converged = np.ones(total, dtype=bool)
    if "converged" in ds.variables:
        conv = xr.broadcast(ds["converged"], template)[0].transpose(*template.dims)
        converged = np.asarray(conv.values).ravel() == 1
    finite = np.logical_and.reduce([np.isfinite(flat[n]) for n in flat])
    use = converged & finite
    if not np.any(use):
        raise UserError("workspace", f"{total} cases", "at least one converged, finite case")
    outputs = {n: flat[n][use] for n in names}
    if "uy" in outputs:
        scale = max(np.ptp(outputs["ux"]), np.ptp(outputs["uz"]), np.finfo(float).tiny)
        if np.ptp(outputs["uy"]) <= UY_VARIES_RTOL * scale:
            del outputs["uy"]
    units = {n: str(ds[n].attrs.get("units", "m")) for n in outputs}
    return WorkspacePoints(
        Fe=flat["Fe"][use],
        Fc=flat["Fc"][use],
        outputs=outputs,
        units=units,
        tip_x=flat.get("x", flat["ux"])[use],
        total=total,
        skipped_nonconverged=int(np.sum(~converged)),
        skipped_nonfinite=int(np.sum(converged & ~finite)),
    )


def interpolation_mask(
    Fe: ArrayLike, Fc: ArrayLike, fraction: float = 0.2, seed: int = 0
) -> NDArray[np.bool_]:
    """Mark a reproducible random ``fraction`` of the interior points as held out.

    Interior: strictly inside both the Fe and the Fc range, so that every held-out point is
    surrounded by training points.

    Examples
    --------
    >>> import numpy as np
    >>> E, C = np.meshgrid(np.arange(7.0), np.arange(11.0), indexing="ij")
    >>> int(interpolation_mask(E, C, 0.2).sum())  # 20 % of the 5 x 9 interior points
    9
    """
    fe, fc = np.asarray(Fe, dtype=float).ravel(), np.asarray(Fc, dtype=float).ravel()
    interior = np.flatnonzero((fe > fe.min()) & (fe < fe.max()) & (fc > fc.min()) & (fc < fc.max()))
    chosen = np.random.default_rng(seed).choice(
        interior, size=int(round(fraction * interior.size)), replace=False
    )
    mask = np.zeros(fe.size, dtype=bool)
    mask[chosen] = True
    return mask


def extrapolation_mask(Fe: ArrayLike, Fc: ArrayLike, margin: float = 0.1) -> NDArray[np.bool_]:
    """Mark the points inside the inner sub-box (each range shrunk by ``margin`` per side).

    Examples
    --------
    >>> import numpy as np
    >>> E, C = np.meshgrid(np.arange(11.0), np.arange(11.0), indexing="ij")
    >>> int(extrapolation_mask(E, C, 0.1).sum())  # Fe, Fc in [1, 9]
    81
    """
    fe, fc = np.asarray(Fe, dtype=float).ravel(), np.asarray(Fc, dtype=float).ravel()
    inside = np.ones(fe.size, dtype=bool)
    for v in (fe, fc):
        lo, hi = v.min(), v.max()
        width = hi - lo
        tol = 1e-12 * max(width, 1.0)
        inside &= (v >= lo + margin * width - tol) & (v <= hi - margin * width + tol)
    return inside


def _finite_or_none(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _errors(error: NDArray[np.float64]) -> dict[str, float | None]:
    if error.size == 0:
        return {"rmse": None, "max_abs_error": None}
    return {
        "rmse": float(np.sqrt(np.mean(error**2))),
        "max_abs_error": float(np.max(np.abs(error))),
    }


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


def _select_order(orders: list[int], cv_rmse: list[float], scale: float) -> int:
    """Lowest order whose CV RMSE is within the round-off floor of the best one."""
    finite = [(o, r) for o, r in zip(orders, cv_rmse, strict=True) if math.isfinite(r)]
    if not finite:
        raise UserError(
            "--order", "auto", "at least 4 cases not all on one line (order 1 has 3 terms)"
        )
    best = min(r for _, r in finite)
    return min(o for o, r in finite if r <= best + CV_ROUNDOFF_FLOOR * scale)


def _fit_output(
    fe: NDArray[np.float64],
    fc: NDArray[np.float64],
    values: NDArray[np.float64],
    units: str,
    order: int | None,
    max_order: int,
    held_out: NDArray[np.bool_],
    inner: NDArray[np.bool_],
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

    interpolation: dict[str, Any] = {"held_out": 0, "rmse": None, "max_abs_error": None}
    if held_out.any() and np.sum(~held_out) >= n_terms(order):
        refit = fit_polynomial(
            fe[~held_out],
            fc[~held_out],
            values[~held_out],
            order,
            scaling_Fe=scaling_Fe,
            scaling_Fc=scaling_Fc,
        )
        if refit.rank == n_terms(order):
            error = refit.surrogate(fe[held_out], fc[held_out]) - values[held_out]
            interpolation = {
                "held_out": int(held_out.sum()),
                **_errors(error),
                "points": np.column_stack([fe[held_out], fc[held_out]]).tolist(),
            }

    box = {
        "Fe": [float(fe[inner].min()), float(fe[inner].max())] if inner.any() else None,
        "Fc": [float(fc[inner].min()), float(fc[inner].max())] if inner.any() else None,
    }
    extrapolation: dict[str, Any] = {"inner_box": box, "rmse": None, "max_abs_error": None}
    if np.sum(inner) >= n_terms(order) and (~inner).any():
        inner_fit = fit_polynomial(fe[inner], fc[inner], values[inner], order)
        if inner_fit.rank == n_terms(order):  # else the inner box cannot fix this order
            error = inner_fit.surrogate(fe[~inner], fc[~inner]) - values[~inner]
            extrapolation.update(_errors(error))

    return {
        "order": order,
        "units": units,
        "terms": term_names(order),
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
    }


def fit_workspace(
    dataset: xr.Dataset | str | os.PathLike[str],
    order: int | str = "auto",
    max_order: int = 6,
    *,
    holdout_fraction: float = 0.2,
    extrapolation_margin: float = 0.1,
    seed: int = 0,
    source: str = "",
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
        Fraction of the interior points held out for the interpolation check.
    extrapolation_margin : float
        Fraction of each input range cut from both sides to form the inner sub-box of the
        extrapolation check.
    seed : int
        Seed of the hold-out selection (the result is reproducible).
    source : str
        Recorded as ``"source"``; default: the file the dataset was read from.

    Returns
    -------
    dict
        ``fit.json`` content (see ``docs/CONTRACTS.md``) plus ``"cases": {"total", "used",
        "skipped_nonconverged", "skipped_nonfinite"}`` and ``"checks": {"holdout_fraction",
        "seed", "extrapolation_margin"}`` (enough to rebuild the masks, see
        :func:`check_masks`). Non-finite numbers are ``None``.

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
    requested = _parse_order(order)
    if isinstance(max_order, bool) or not isinstance(max_order, int) or max_order < 1:
        raise UserError("--max-order", max_order, "an integer >= 1")
    ds = _open(dataset)
    points = workspace_points(ds)
    used = points.Fe.size
    if requested is not None and n_terms(requested) > used:
        raise UserError(
            "--order",
            requested,
            f"an order with at most {used} terms ({used} usable cases); "
            f"order {requested} has {n_terms(requested)}",
        )
    held_out = interpolation_mask(points.Fe, points.Fc, holdout_fraction, seed)
    inner = extrapolation_mask(points.Fe, points.Fc, extrapolation_margin)
    outputs = {
        name: _fit_output(
            points.Fe,
            points.Fc,
            values,
            points.units[name],
            requested,
            max_order,
            held_out,
            inner,
        )
        for name, values in points.outputs.items()
    }
    scalings = {"Fe": Scaling.from_values(points.Fe), "Fc": Scaling.from_values(points.Fc)}
    scaling = {k: {"center": s.center, "half_range": s.half_range} for k, s in scalings.items()}
    return {
        "softreach_version": importlib.metadata.version("softreach"),
        "source": source or str(ds.encoding.get("source", "")),
        "inputs": ["Fe", "Fc"],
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


def check_masks(
    fit: dict[str, Any], Fe: ArrayLike, Fc: ArrayLike
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """The (held-out, inner-box) masks a fit used, for the used cases ``Fe, Fc`` [N].

    Pass the arrays of :func:`workspace_points` of the fitted file; e.g. to mark the
    interpolation points and the extrapolation region on an error map.

    Examples
    --------
    >>> import numpy as np
    >>> E, C = np.meshgrid(np.arange(11.0), np.arange(11.0), indexing="ij")
    >>> checks = {"holdout_fraction": 0.2, "seed": 0, "extrapolation_margin": 0.1}
    >>> held, inner = check_masks({"checks": checks}, E, C)
    >>> int(held.sum()), int(inner.sum())
    (16, 81)
    """
    checks = fit["checks"]
    return (
        interpolation_mask(Fe, Fc, checks["holdout_fraction"], checks["seed"]),
        extrapolation_mask(Fe, Fc, checks["extrapolation_margin"]),
    )


def surrogate_from_fit(fit: dict[str, Any], output: str = "ux") -> PolynomialSurrogate:
    """Rebuild the surrogate of one output from a ``fit.json`` dict.

    Examples
    --------
    >>> fit = {"scaling": {"Fe": {"center": 3.0, "half_range": 3.0},
    ...                    "Fc": {"center": 5.0, "half_range": 5.0}},
    ...        "outputs": {"ux": {"coefficients": [0.0, 0.0, 4e-3]}}}
    >>> float(surrogate_from_fit(fit)(1.0, 2.5))
    0.01
    """
    if output not in fit["outputs"]:
        raise UserError("output", output, f"one of {sorted(fit['outputs'])}")
    sc = fit["scaling"]
    return PolynomialSurrogate.from_monomial(
        fit["outputs"][output]["coefficients"],
        Scaling(sc["Fe"]["center"], sc["Fe"]["half_range"]),
        Scaling(sc["Fc"]["center"], sc["Fc"]["half_range"]),
    )


def compare_with_study(dataset: xr.Dataset | str | os.PathLike[str]) -> dict[str, Any]:
    """Errors (polynomial - data) of the study's Tables 1-2 polynomials on a workspace [m].

    Table 1 is compared with the tip's horizontal coordinate ``x`` (``ux`` if the file has no
    ``x``), Table 2 with ``uz``. ``error_at_origin`` is the polynomial at ``Fe = Fc = 0``
    minus the data there (when the workspace has that case).

    Examples
    --------
    >>> import xarray as xr
    >>> ds = xr.Dataset({"ux": ("Fe", [0.0]), "uz": ("Fe", [0.0]), "Fc": ("Fe", [0.0])},
    ...                 coords={"Fe": [0.0]})
    >>> round(compare_with_study(ds)["x"]["error_at_origin"], 5)
    0.00053
    """
    points = workspace_points(dataset)
    origin = np.flatnonzero((points.Fe == 0.0) & (points.Fc == 0.0))
    out = {}
    for name, values in (("x", points.tip_x), ("z", points.outputs["uz"])):
        error = evaluate_monomial(STUDY_COEFFICIENTS[name], points.Fe, points.Fc) - values
        out[name] = {
            **_errors(error),
            "error_at_origin": float(error[origin[0]]) if origin.size else None,
        }
    return out


def _coefficient_units(units: str, degree: int) -> str:
    return units if degree == 0 else f"{units}/N" if degree == 1 else f"{units}/N^{degree}"


def write_fit(result: dict[str, Any], out_dir: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Write ``fit.json`` and ``coefficients.csv`` into ``out_dir``, each atomically.

    ``coefficients.csv`` is laid out like the study's Tables 1-2, one column per output:
    ``coefficient, term, units, ux, uz[, uy]`` with rows ``c0, c1, ...`` in Eq. (14) order
    (cells are empty past an output's own order). Units are those of ``ux`` (m) per N^degree.

    Returns
    -------
    tuple of Path
        Paths of ``fit.json`` and ``coefficients.csv``.

    Examples
    --------
    >>> import tempfile
    >>> fit = {"outputs": {"ux": {"order": 1, "units": "m", "coefficients": [0.0, 1e-3, 2e-3]}}}
    >>> json_path, csv_path = write_fit(fit, tempfile.mkdtemp())
    >>> csv_path.read_text().splitlines()[2]
    'c1,Fe,m/N,0.001'
    """
    out = Path(out_dir)
    json_path, csv_path = out / "fit.json", out / "coefficients.csv"
    with atomic_path(json_path) as tmp:
        tmp.write_text(json.dumps(result, indent=2, allow_nan=False) + "\n")
    outputs = result["outputs"]
    top = max(o["order"] for o in outputs.values())
    units = next(iter(outputs.values()))["units"]
    with atomic_path(csv_path) as tmp, tmp.open("w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(["coefficient", "term", "units", *outputs])
        for k, ((i, j), term) in enumerate(zip(term_exponents(top), term_names(top), strict=True)):
            row = [f"c{k}", term, _coefficient_units(units, i + j)]
            for o in outputs.values():
                row.append(repr(o["coefficients"][k]) if k < len(o["coefficients"]) else "")
            writer.writerow(row)
    return json_path, csv_path
