"""Prediction intervals of a polynomial surrogate against the rod: split conformal on check
cases drawn in the box, else the jackknife+ of its least-squares fit.

Split conformal (Vovk, Gammerman and Shafer 2005; Lei, G'Sell, Rinaldo, Tibshirani and
Wasserman, JASA 113, 2018): with the ``n`` check cases of a sweep (drawn independently and
uniformly in the box, :mod:`pipelines.sweep.check`) and their residuals ``r_i`` against the
surrogate fitted on the grid, the interval at x is ``mu(x) +- q``, ``q`` the ``ceil(level
(n + 1))``-th smallest ``|r_i|``; a new case drawn in the box falls inside with probability
between ``level`` and ``level + 1 / (n + 1)``, whatever the surrogate. Its coverage is
measured on held-out check cases: the ``q`` of one half of them against the other half, both
ways (a two-fold cross check).

Without check cases (a measured workspace, a study over more axes) the cases of the grid are
all there is. Jackknife+ (Barber, Candes, Ramdas and Tibshirani, Ann. Statist. 49, 2021):
with ``mu_-i`` the fit without case i and ``R_i`` its residual there, the interval at x is
from the ``floor(alpha (n + 1))``-th smallest of ``mu_-i(x) - |R_i|`` to the ``ceil((1 -
alpha) (n + 1))``-th smallest of ``mu_-i(x) + |R_i|``, ``alpha = 1 - level``; for
exchangeable cases it covers a new one with probability at least ``1 - 2 alpha``, and about
``1 - alpha`` in practice (more for a smooth model's residuals, which are largest at the
box's edges: 98 % at 95 % on the default study). For least squares the leave-one-out fits are
exact updates of the full one, ``beta_-i = beta - (X^T X)^-1 x_i R_i`` with ``R_i = r_i / (1 -
h_ii)``, so no refit is needed: ``mu_-i(x) =
mu(x) - phi(x)^T pinv(X)[:, i] R_i``.

The cases of a grid stand for unequal shares of the box (an edge case for half a cell, a
corner for a quarter) and a surrogate is used anywhere in it: the quantiles are weighted by
those shares (the trapezoid rule's weights; weighted conformal prediction, Tibshirani, Foygel
Barber, Candes and Ramdas, NeurIPS 2019, the new case weighted as the mean), so that the
coverage is that of a case drawn uniformly in the box. Scattered cases weigh the same.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from pipelines.fit.surrogate import Scaling, design_matrix, fit_polynomial, n_terms

__all__ = ["LEVEL", "box_weights", "conformal_summary", "jackknife_plus", "split_conformal"]


def box_weights(fe: NDArray[np.float64], fc: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each case's share of the box: the product of the trapezoid weights of its Fe and Fc
    when the cases are a full grid, else equal (flat arrays, summing to 1).

    Examples
    --------
    >>> E, C = (a.ravel() for a in np.meshgrid([0.0, 1.0, 2.0], [0.0, 1.0], indexing="ij"))
    >>> (box_weights(E, C) * 8).tolist()   # edge and corner cases: half and a quarter
    [1.0, 1.0, 2.0, 2.0, 1.0, 1.0]
    """
    values_e, values_c = np.unique(fe), np.unique(fc)
    if values_e.size * values_c.size != fe.size or min(values_e.size, values_c.size) < 2:
        return np.full(fe.size, 1.0 / fe.size)

    def trapezoid(values: NDArray[np.float64]) -> NDArray[np.float64]:
        gaps = np.diff(values)
        return np.concatenate([[0.0], gaps]) / 2 + np.concatenate([gaps, [0.0]]) / 2

    share_e = dict(zip(values_e, trapezoid(values_e), strict=True))
    share_c = dict(zip(values_c, trapezoid(values_c), strict=True))
    weights = np.array([share_e[a] * share_c[b] for a, b in zip(fe, fc, strict=True)])
    return weights / weights.sum()


def _weighted_quantile(values: NDArray[np.float64], weights: NDArray[np.float64],
                       level: float) -> NDArray[np.float64]:
    """Per row of ``values`` (m, n), the smallest value whose weight share (with one more
    case of the mean weight, as conformal prediction counts the new one) reaches ``level``;
    the largest value where none does."""
    order = np.argsort(values, axis=1)
    ranked = np.take_along_axis(values, order, axis=1)
    share = np.cumsum(weights[order], axis=1) / (weights.sum() + weights.mean())
    first = np.argmax(share >= level, axis=1)
    first = np.where(share[:, -1] >= level, first, values.shape[1] - 1)
    return ranked[np.arange(len(ranked)), first]


def jackknife_plus(
    fe: NDArray[np.float64],
    fc: NDArray[np.float64],
    values: NDArray[np.float64],
    order: int,
    at: tuple[NDArray[np.float64], NDArray[np.float64]],
    *,
    level: float,
    scaling_Fe: Scaling,
    scaling_Fc: Scaling,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The ``level`` jackknife+ interval (low, high) of the order-``order`` fit of ``values``
    at ``(fe, fc)`` [N], at the points ``at`` = (Fe, Fc) [N] (flat arrays; values in m),
    weighted by :func:`box_weights`.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> E, C = (a.ravel() for a in np.meshgrid(np.linspace(0, 6, 13), np.linspace(0, 10, 21)))
    >>> y = 1e-3 * C + 1e-4 * rng.standard_normal(C.size)   # a plane plus noise of 0.1 mm
    >>> sc_e, sc_c = Scaling.from_values(E), Scaling.from_values(C)
    >>> low, high = jackknife_plus(E, C, y, 1, (np.array([3.0]), np.array([5.0])), level=0.95,
    ...                            scaling_Fe=sc_e, scaling_Fc=sc_c)
    >>> half = float(high[0] - low[0]) / 2
    >>> 1.7e-4 < half < 2.3e-4   # about 1.96 sd of the noise
    True
    """
    fit = fit_polynomial(fe, fc, values, order, scaling_Fe=scaling_Fe, scaling_Fc=scaling_Fc)
    design = design_matrix(order, np.asarray(scaling_Fe.scale(fe)),
                           np.asarray(scaling_Fc.scale(fc)))
    query = design_matrix(order, np.asarray(scaling_Fe.scale(at[0])),
                          np.asarray(scaling_Fc.scale(at[1])))
    loo = fit.loo_residuals
    centre = fit.surrogate(at[0], at[1])
    shifted = centre[:, None] - (query @ np.linalg.pinv(design)) * loo[None, :]
    weights = box_weights(fe, fc)
    upper = _weighted_quantile(shifted + np.abs(loo)[None, :], weights, level)
    lower = -_weighted_quantile(-(shifted - np.abs(loo)[None, :]), weights, level)
    return lower, upper


def split_conformal(residuals: NDArray[np.float64], level: float) -> float:
    """The split-conformal half width of calibration ``residuals`` (m): the ``ceil(level
    (n + 1))``-th smallest of their absolute values; infinite when ``n`` is too small for one.

    Examples
    --------
    >>> split_conformal(np.arange(1.0, 20.0), 0.95)   # n = 19: the 19th smallest
    19.0
    >>> split_conformal(np.arange(1.0, 19.0), 0.95)   # n = 18: no finite interval
    inf
    """
    rank = math.ceil(level * (residuals.size + 1))
    if rank > residuals.size:
        return math.inf
    return float(np.sort(np.abs(residuals))[rank - 1])


#: Level of the surrogates' prediction intervals.
LEVEL = 0.95

#: What each method of fit.json's ``conformal`` block is, in words.
METHODS = {
    "split": "split conformal on the sweep's check cases, drawn uniformly in the box "
             "(workspace.nc check_*): the surrogate +- the ceil(level (n + 1))-th smallest "
             "|rod - surrogate| there",
    "jackknife+": "jackknife+ (Barber et al. 2021) of the least-squares fit, its leave-one-out "
                  "fits exact updates of the full one, quantiles weighted by each case's share "
                  "of the box (the grid's cases alone: conservative where the misfit is "
                  "largest at the box's edges)",
}


def _split_summary(check_residuals: NDArray[np.float64]) -> dict[str, object] | None:
    """The split-conformal block from the check cases' residuals [m]; None when they are too
    few for a finite interval of each half (fewer than ``2 (1 / (1 - level) - 1)``)."""
    halves = check_residuals[0::2], check_residuals[1::2]
    widths = [split_conformal(h, LEVEL) for h in halves]
    half = split_conformal(check_residuals, LEVEL)
    if not all(map(math.isfinite, widths)):
        return None
    inside = [np.abs(other) <= width for other, width in zip(halves[::-1], widths, strict=True)]
    return {
        "method": "split", "description": METHODS["split"], "level": LEVEL,
        "half_width": half, "half_width_mean": half, "half_width_max": half,
        "held_out": {"cases": int(check_residuals.size),
                     "coverage": float(np.concatenate(inside).mean()),
                     "how": "each half of the check cases against the interval of the other"},
    }


def conformal_summary(
    fe: NDArray[np.float64],
    fc: NDArray[np.float64],
    values: NDArray[np.float64],
    order: int,
    *,
    held_out: NDArray[np.bool_],
    scaling_Fe: Scaling,
    scaling_Fc: Scaling,
    check_residuals: NDArray[np.float64] | None = None,
) -> dict[str, object]:
    """fit.json's ``conformal`` block of one output.

    With the residuals of the fit of all ``values`` at check cases (rod minus surrogate [m])
    enough for it, their split-conformal interval and its two-fold coverage; else the
    :data:`LEVEL` jackknife+ interval's half width at the fit's cases (mean and largest, m)
    and its coverage of the ``held_out`` cases by the jackknife+ of the fit without them.
    """
    scalings = dict(scaling_Fe=scaling_Fe, scaling_Fc=scaling_Fc)
    if check_residuals is not None:
        split = _split_summary(check_residuals)
        if split is not None:
            return split
    low, high = jackknife_plus(fe, fc, values, order, (fe, fc), level=LEVEL, **scalings)
    half = 0.5 * (high - low)
    out: dict[str, object] = {
        "method": "jackknife+", "description": METHODS["jackknife+"],
        "level": LEVEL, "half_width_mean": float(half.mean()), "half_width_max": float(half.max()),
        "held_out": {"cases": 0, "coverage": None},
    }
    train = ~held_out
    if held_out.any() and train.sum() > 2 * n_terms(order):
        low, high = jackknife_plus(fe[train], fc[train], values[train], order,
                                   (fe[held_out], fc[held_out]), level=LEVEL, **scalings)
        inside = (low <= values[held_out]) & (values[held_out] <= high)
        out["held_out"] = {"cases": int(held_out.sum()), "coverage": float(inside.mean())}
    return out
