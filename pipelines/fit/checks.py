"""The error checks of a fit: which points are held out or extrapolated to, and the errors there.

Errors of a polynomial surrogate are measured, besides on the fitting grid,
- by interpolation: a fraction of the *interior* points (strictly inside the Fe and Fc range)
  is held out, the same order is refitted on the rest and evaluated on the held-out points;
- by extrapolation: the same order is fitted on the points of an inner sub-box (each range
  shrunk by a margin of its width on both sides) and evaluated on all others.
A check whose training points cannot determine the order (too few, or rank deficient) reports
``None`` errors (``held_out`` 0 for interpolation).

Public API (stable; used by ``pipelines.fit.workspace`` and to mark the checked points)
-------------------------------------------------------------------------------------
``interpolation_mask(Fe, Fc, *, fraction=0.2, seed=0) -> ndarray[bool]``
``extrapolation_mask(Fe, Fc, margin=0.1) -> ndarray[bool]``
``check_masks(fit, Fe, Fc) -> (held_out, inner)``
    Both masks of a fit, rebuilt from its ``"checks"`` entry.
``error_summary(error) -> {"rmse", "max_abs_error"}``
``interpolation_check(Fe, Fc, values, order, *, held_out, scaling_Fe, scaling_Fc) -> dict``
``extrapolation_check(Fe, Fc, values, order, *, inner) -> dict``
    The ``interpolation`` and ``extrapolation`` entries of ``fit.json``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pipelines.fit.surrogate import Scaling, fit_polynomial, n_terms

__all__ = [
    "check_masks",
    "error_summary",
    "extrapolation_check",
    "extrapolation_mask",
    "interpolation_check",
    "interpolation_mask",
]


def interpolation_mask(
    Fe: ArrayLike, Fc: ArrayLike, *, fraction: float = 0.2, seed: int = 0
) -> NDArray[np.bool_]:
    """Mark a reproducible random ``fraction`` of the interior points as held out.

    Interior: strictly inside both the Fe and the Fc range, so that every held-out point is
    surrounded by training points.

    Parameters
    ----------
    Fe, Fc : array_like
        Tip load and chamber force of the points [N] (same size; flattened).
    fraction : float
        Fraction of the interior points held out [-].
    seed : int
        Seed of the random choice (same seed, same points).

    Returns
    -------
    ndarray of bool
        True at the held-out points, flat.

    Examples
    --------
    >>> import numpy as np
    >>> E, C = np.meshgrid(np.arange(7.0), np.arange(11.0), indexing="ij")
    >>> int(interpolation_mask(E, C, fraction=0.2).sum())  # 20 % of the 5 x 9 interior points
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

    Parameters
    ----------
    Fe, Fc : array_like
        Tip load and chamber force of the points [N] (same size; flattened).
    margin : float
        Fraction of each range's width cut from both of its ends [-].

    Returns
    -------
    ndarray of bool
        True inside the inner box (its edges included, to 1e-12 of the range), flat.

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


def check_masks(
    fit: Mapping[str, Any], Fe: ArrayLike, Fc: ArrayLike
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """The (held-out, inner-box) masks a fit used, for the used cases ``Fe, Fc`` [N].

    Pass the arrays of :func:`pipelines.files.workspace.workspace_points` of the fitted
    file; e.g. to mark the interpolation points and the extrapolation region on an error map.

    Parameters
    ----------
    fit : mapping
        ``fit.json`` content; only its ``"checks"`` entry is read.
    Fe, Fc : array_like
        Tip load and chamber force of the used cases [N].

    Returns
    -------
    tuple of ndarray of bool
        :func:`interpolation_mask` and :func:`extrapolation_mask` with the fit's settings.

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
        interpolation_mask(Fe, Fc, fraction=checks["holdout_fraction"], seed=checks["seed"]),
        extrapolation_mask(Fe, Fc, checks["extrapolation_margin"]),
    )


def error_summary(error: NDArray[np.float64]) -> dict[str, float | None]:
    """Root-mean-square and largest absolute value of ``error`` [its units]; None if empty.

    Examples
    --------
    >>> import numpy as np
    >>> error_summary(np.array([3.0, -4.0]))
    {'rmse': 3.5355339059327378, 'max_abs_error': 4.0}
    >>> error_summary(np.array([]))
    {'rmse': None, 'max_abs_error': None}
    """
    if error.size == 0:
        return {"rmse": None, "max_abs_error": None}
    return {
        "rmse": float(np.sqrt(np.mean(error**2))),
        "max_abs_error": float(np.max(np.abs(error))),
    }


def interpolation_check(
    Fe: NDArray[np.float64],
    Fc: NDArray[np.float64],
    values: NDArray[np.float64],
    order: int,
    *,
    held_out: NDArray[np.bool_],
    scaling_Fe: Scaling,
    scaling_Fc: Scaling,
) -> dict[str, Any]:
    """Refit ``order`` without the held-out points and measure its error on them.

    Parameters
    ----------
    Fe, Fc : ndarray
        Tip load and chamber force of the used cases [N], flat.
    values : ndarray
        Fitted quantity at those cases [m].
    order : int
        Total order of the polynomial.
    held_out : ndarray of bool
        The held-out points (:func:`interpolation_mask`).
    scaling_Fe, scaling_Fc : Scaling
        Input scalings of the full fit (kept for the refit).

    Returns
    -------
    dict
        ``{"held_out", "rmse", "max_abs_error", "points"}`` (errors polynomial - data [m],
        ``points`` the held-out ``[Fe, Fc]`` [N]); ``held_out`` 0 and errors None when the
        remaining points do not determine the order.

    Examples
    --------
    >>> import numpy as np
    >>> E, C = (a.ravel() for a in np.meshgrid(np.arange(5.0), np.arange(5.0), indexing="ij"))
    >>> held = interpolation_mask(E, C, fraction=0.2)
    >>> sc = Scaling(2.0, 2.0)
    >>> check = interpolation_check(E, C, E * C, 2, held_out=held, scaling_Fe=sc, scaling_Fc=sc)
    >>> check["held_out"], check["max_abs_error"] < 1e-14     # Fe Fc is exactly quadratic
    (2, True)
    """
    if held_out.any() and np.sum(~held_out) >= n_terms(order):
        refit = fit_polynomial(
            Fe[~held_out],
            Fc[~held_out],
            values[~held_out],
            order,
            scaling_Fe=scaling_Fe,
            scaling_Fc=scaling_Fc,
        )
        if refit.rank == n_terms(order):
            error = refit.surrogate(Fe[held_out], Fc[held_out]) - values[held_out]
            return {
                "held_out": int(held_out.sum()),
                **error_summary(error),
                "points": np.column_stack([Fe[held_out], Fc[held_out]]).tolist(),
            }
    return {"held_out": 0, "rmse": None, "max_abs_error": None}


def extrapolation_check(
    Fe: NDArray[np.float64],
    Fc: NDArray[np.float64],
    values: NDArray[np.float64],
    order: int,
    *,
    inner: NDArray[np.bool_],
) -> dict[str, Any]:
    """Fit ``order`` on the inner box only and measure its error on the points outside it.

    Parameters
    ----------
    Fe, Fc : ndarray
        Tip load and chamber force of the used cases [N], flat.
    values : ndarray
        Fitted quantity at those cases [m].
    order : int
        Total order of the polynomial.
    inner : ndarray of bool
        The points of the inner box (:func:`extrapolation_mask`).

    Returns
    -------
    dict
        ``{"inner_box": {"Fe": [lo, hi], "Fc": [lo, hi]}, "rmse", "max_abs_error"}`` (box [N],
        errors polynomial - data [m]); errors None when the box does not determine the order
        or there is no point outside it.

    Examples
    --------
    >>> import numpy as np
    >>> E, C = (a.ravel() for a in np.meshgrid(np.arange(5.0), np.arange(5.0), indexing="ij"))
    >>> check = extrapolation_check(E, C, E * C, 2, inner=extrapolation_mask(E, C, 0.25))
    >>> check["inner_box"], check["max_abs_error"] < 1e-13
    ({'Fe': [1.0, 3.0], 'Fc': [1.0, 3.0]}, True)
    """
    box = {
        "Fe": [float(Fe[inner].min()), float(Fe[inner].max())] if inner.any() else None,
        "Fc": [float(Fc[inner].min()), float(Fc[inner].max())] if inner.any() else None,
    }
    result: dict[str, Any] = {"inner_box": box, "rmse": None, "max_abs_error": None}
    if np.sum(inner) >= n_terms(order) and (~inner).any():
        inner_fit = fit_polynomial(Fe[inner], Fc[inner], values[inner], order)
        if inner_fit.rank == n_terms(order):  # else the inner box cannot fix this order
            error = inner_fit.surrogate(Fe[~inner], Fc[~inner]) - values[~inner]
            result.update(error_summary(error))
    return result
