"""The inverse problem: which chamber force puts the tip at a given x while it carries Fe?

The target is the tip's horizontal coordinate ``x`` [m] (the study's x). The surrogate fits the
displacement ``ux``; the two differ by the tip's rest position ``x_rest`` (``x = x_rest + ux``,
and ``x_rest = 0`` for a robot hanging from the origin, the default). The solve has two stages:

1. surrogate: at the load ``Fe`` the surrogate is a polynomial in ``Fc``; its critical points
   (roots of d ux / dFc, by ``brentq``) cut the workspace's Fc range into monotone pieces, the
   reachable x range is spanned by the piece ends, and the lowest-Fc root is found by ``brentq``
   on the first monotone piece that brackets the target;
2. rod (optional): a callable ``forward(Fe, Fc) -> tip x`` [m] (the rod solver) refines that
   estimate: a Newton step with the surrogate's slope, secant steps until the residual changes
   sign, then ``brentq`` on the bracket; the result carries the rod's residual. Near the edge
   of the workspace the surrogate and the rod can disagree on reachability (by the fit error);
   then the rod decides: it is solved at the ends of the monotone pieces and ``brentq`` runs on
   the first piece whose rod values bracket the target, or the target is unreachable with the
   rod's range.

Public API (stable; called by ``pipelines.cli``)
------------------------------------------------
``invert_tip_x(Fe, x, surrogate, *, forward=None, Fc_range=None, x_rest=0.0,
chamber_area=None, tolerance=1e-9, max_forward_calls=40) -> InverseResult``
    One target; raises :class:`Unreachable` (CLI: exit 1) if ``x`` is outside the reachable
    range at ``Fe``, and ``UserError`` (exit 2) for a NaN target or a load outside the fit.
``invert_tip_x_batch(Fe, x, surrogate, **same) -> list[InverseResult]``
    Many targets (``Fe`` and ``x`` broadcast); unreachable ones get ``status="unreachable"``.
``reachable_x_range(surrogate, Fe, *, Fc_range=None, x_rest=0.0) -> tuple[float, float]``
``pipelines.model.rod_forward(config) -> Forward``
    ``forward(Fe, Fc) -> tip x`` [m] of the rod solver, built as the sweep builds its cases.
``pipelines.model.rest_tip_x(config) -> float``
    Tip x of the straight, unloaded robot [m] (pass it as ``x_rest``).
``pipelines.model.solver_forward(rod, unit_Fe, unit_Fc, *, base=None, settings=None)``
    The same for a rod and unit loads built by hand.
``pipelines.model.chamber_pressure(force, area) -> float``
    ``p = F / A`` [Pa], the one definition; ``invert_tip_x`` uses it for ``pressure``.
``pipelines.inverse.run_files.inverse_for_run(run_dir, tip_load, target_x) -> InverseRunResult``
    The inverse from a finished run folder (its ``fit.json`` and resolved config).

``surrogate`` is a :class:`pipelines.fit.surrogate.PolynomialSurrogate` of ``ux`` or a ``fit.json``
dict (its ``ux`` output is used). ``Fc_range`` defaults to the surrogate's fitted Fc range.

Examples
--------
>>> from pipelines.fit.surrogate import PolynomialSurrogate, Scaling
>>> ux = PolynomialSurrogate.from_monomial([0, 0, 4e-3, 0, -5e-4, 0], Scaling(3, 3), Scaling(5, 5))
>>> result = invert_tip_x(2.0, 0.015, ux)           # ux = (4e-3 - 5e-4 Fe) Fc
>>> round(result.Fc, 12), result.status
(5.0, 'ok')
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import brentq

from pipelines.errors import UserError
from pipelines.fit.surrogate import PolynomialSurrogate, surrogate_from_fit
from pipelines.model import chamber_pressure

__all__ = [
    "InverseResult",
    "Unreachable",
    "invert_tip_x",
    "invert_tip_x_batch",
    "reachable_x_range",
]

Forward = Callable[[float, float], float]

#: Samples per unit of polynomial order when looking for sign changes of d ux / dFc. A
#: polynomial of order k has at most k - 1 critical points; with 32 samples per order two of
#: them would have to be closer than 1/32 of the range / k to be missed, and then the piece
#: between them is too short to matter.
SAMPLES_PER_ORDER = 32


class Unreachable(Exception):
    """The target x is outside what the robot reaches at that load.

    Attributes
    ----------
    Fe : float
        Tip load [N].
    x : float
        Target tip x [m].
    x_range : tuple of float
        Reachable tip x ``(min, max)`` at ``Fe`` over ``Fc_range`` [m].
    Fc_range : tuple of float
        Chamber force range searched [N].
    """

    def __init__(
        self, Fe: float, x: float, x_range: tuple[float, float], Fc_range: tuple[float, float]
    ) -> None:
        self.Fe, self.x, self.x_range, self.Fc_range = Fe, x, x_range, Fc_range
        super().__init__(
            f"unreachable: x = {x:.6g} m at Fe = {Fe:.6g} N; reachable x in "
            f"[{x_range[0]:.6g}, {x_range[1]:.6g}] m for Fc in "
            f"[{Fc_range[0]:.6g}, {Fc_range[1]:.6g}] N"
        )


@dataclass(frozen=True)
class InverseResult:
    """Solution of one inverse problem.

    Attributes
    ----------
    Fe, x : float
        Tip load [N] and target tip x [m].
    status : str
        ``"ok"``; ``"not_converged"`` (the rod refinement ended with ``|residual| >
        tolerance``); ``"unreachable"`` (batch only; ``Fc`` is NaN).
    Fc : float
        Chamber force [N].
    Fc_surrogate : float
        The surrogate's estimate of it [N] (NaN if the surrogate does not reach ``x``).
    residual : float
        ``forward(Fe, Fc) - x`` with the rod when refined, else with the surrogate [m].
    refined : bool
        Whether the rod solver refined the estimate.
    forward_calls : int
        Rod solves used.
    pressure : float or None
        Chamber pressure ``Fc / chamber_area`` [Pa] when the area is known.
    x_range : tuple of float
        Reachable tip x at ``Fe`` over ``Fc_range`` [m]: from the surrogate, or from the rod
        when the rod had to decide reachability.
    Fc_range : tuple of float
        Chamber force range searched [N].
    """

    Fe: float
    x: float
    status: str
    Fc: float
    Fc_surrogate: float
    residual: float
    refined: bool
    forward_calls: int
    pressure: float | None
    x_range: tuple[float, float]
    Fc_range: tuple[float, float]


def _as_surrogate(surrogate: PolynomialSurrogate | Mapping[str, Any]) -> PolynomialSurrogate:
    if isinstance(surrogate, PolynomialSurrogate):
        return surrogate
    return surrogate_from_fit(dict(surrogate), "ux")


def _pieces(
    surrogate: PolynomialSurrogate, Fe: float, Fc_range: tuple[float, float]
) -> list[float]:
    """Fc at the ends of the monotone pieces of ux(Fe, .) on ``Fc_range`` [N], ascending."""
    lo, hi = Fc_range
    grid = np.linspace(lo, hi, SAMPLES_PER_ORDER * max(surrogate.order, 1) + 1)

    def slope(fc: float) -> float:
        return float(surrogate.derivative_Fc(Fe, fc))

    sign = np.sign(surrogate.derivative_Fc(Fe, grid))
    ends = [lo]
    for k in range(grid.size - 1):
        if sign[k] == 0.0 and k > 0:  # a critical point on the sampling grid
            ends.append(float(grid[k]))
        elif sign[k] * sign[k + 1] < 0.0:
            ends.append(brentq(slope, grid[k], grid[k + 1]))
    ends.append(hi)
    return ends


def _check_inputs(
    surrogate: PolynomialSurrogate, Fe: float, Fc_range: tuple[float, float] | None
) -> tuple[float, float]:
    if not math.isfinite(Fe):
        raise UserError("--Fe", Fe, "a finite tip load in N")
    fe_lo, fe_hi = surrogate.scaling_Fe.bounds
    slack = 1e-9 * max(fe_hi - fe_lo, 1.0)
    if not fe_lo - slack <= Fe <= fe_hi + slack:
        raise UserError("--Fe", Fe, f"a load within the fitted range [{fe_lo:g}, {fe_hi:g}] N")
    lo, hi = Fc_range if Fc_range is not None else surrogate.scaling_Fc.bounds
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise UserError("Fc_range", (lo, hi), "finite bounds lo < hi in N")
    return float(lo), float(hi)


def reachable_x_range(
    surrogate: PolynomialSurrogate | Mapping[str, Any],
    Fe: float,
    *,
    Fc_range: tuple[float, float] | None = None,
    x_rest: float = 0.0,
) -> tuple[float, float]:
    """Reachable tip x ``(min, max)`` [m] at load ``Fe`` [N] over ``Fc_range`` [N].

    Examples
    --------
    >>> from pipelines.fit.surrogate import PolynomialSurrogate, Scaling
    >>> ux = PolynomialSurrogate.from_monomial([0, 0, 1e-3], Scaling(3, 3), Scaling(5, 5))
    >>> tuple(round(v, 12) for v in reachable_x_range(ux, 1.0))
    (0.0, 0.01)
    """
    ux = _as_surrogate(surrogate)
    bounds = _check_inputs(ux, float(Fe), Fc_range)
    values = x_rest + ux(Fe, np.array(_pieces(ux, float(Fe), bounds)))
    return float(values.min()), float(values.max())


def _first_piece(ends: list[float], values: list[float], x: float) -> int | None:
    """Index of the first piece ``[ends[k], ends[k+1]]`` whose values enclose ``x``."""
    for k in range(len(ends) - 1):
        if min(values[k], values[k + 1]) <= x <= max(values[k], values[k + 1]):
            return k
    return None


def _root_on_piece(
    f: Callable[[float], float], a: float, b: float, fa: float, fb: float, **options: Any
) -> float:
    """Root of ``f`` on ``[a, b]`` given ``f(a) f(b) <= 0``."""
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    return float(brentq(f, a, b, **options))


class _RodResidual:
    """``forward(Fe, Fc) - x`` [m], remembering every rod solve."""

    def __init__(self, forward: Forward, Fe: float, x: float) -> None:
        self.forward, self.Fe, self.x = forward, Fe, x
        self.memo: dict[float, float] = {}

    def __call__(self, fc: float) -> float:
        fc = float(fc)
        if fc not in self.memo:
            self.memo[fc] = float(self.forward(self.Fe, fc)) - self.x
        return self.memo[fc]

    @property
    def calls(self) -> int:
        return len(self.memo)

    def best(self) -> tuple[float, float]:
        fc = min(self.memo, key=lambda f: abs(self.memo[f]))
        return fc, self.memo[fc]


def _refine(
    residual: _RodResidual,
    Fc0: float,
    slope: float,
    bounds: tuple[float, float],
    tolerance: float,
    xtol: float,
    max_calls: int,
) -> tuple[float, float] | None:
    """Root of the rod residual from the surrogate's estimate ``Fc0`` with slope [m/N].

    A Newton step with the surrogate's slope, secant steps until the residual changes sign,
    then ``brentq`` on that bracket. ``None`` if the steps pin at a bound of the Fc range
    without a sign change (the rod does not reach the target from this piece).
    """
    lo, hi = bounds
    fc_prev, r_prev = Fc0, residual(Fc0)
    if abs(r_prev) <= tolerance or slope == 0.0:
        return fc_prev, r_prev
    fc = min(max(Fc0 - r_prev / slope, lo), hi)
    while residual.calls < max_calls:
        r = residual(fc)
        if abs(r) <= tolerance:
            return fc, r
        if r * r_prev < 0.0:
            a, b = sorted((fc_prev, fc))
            budget = max(max_calls - residual.calls, 1)
            root = brentq(residual, a, b, xtol=xtol, maxiter=budget, disp=False)
            return root, residual(root)
        step = -r * (fc - fc_prev) / (r - r_prev) if r != r_prev else -r / slope
        fc_next = min(max(fc + step, lo), hi)
        if fc_next == fc:
            return None
        fc_prev, r_prev, fc = fc, r, fc_next
    return residual.best()


def _on_the_rod(
    rod: _RodResidual,
    ux: PolynomialSurrogate,
    Fe: float,
    start: float | None,
    ends: list[float],
    bounds: tuple[float, float],
    x_range: tuple[float, float],
    tolerance: float,
    max_calls: int,
) -> tuple[float, float, tuple[float, float]]:
    """The chamber force where the rod's tip x is the target, refined from the surrogate's
    answer ``start`` [N] (None: it found none); when that is off the rod's range, the rod's own
    range is searched piece by piece. Returns ``(Fc, residual, x_range)`` [N, m, m].

    Raises
    ------
    Unreachable
        The target is outside the rod's range at ``Fe``.
    """
    # brentq stops once its Fc bracket maps to well under the tolerance in x.
    grid = np.linspace(*bounds, SAMPLES_PER_ORDER * max(ux.order, 1) + 1)
    max_slope = float(np.max(np.abs(ux.derivative_Fc(Fe, grid))))
    xtol = 0.1 * tolerance / max(max_slope, np.finfo(float).tiny)
    found = None
    if start is not None:
        slope = float(ux.derivative_Fc(Fe, start))
        found = _refine(rod, start, slope, bounds, tolerance, xtol, max_calls)
    if found is None:  # the surrogate's answer is off the rod's range: ask the rod
        x = rod.x
        rod_values = [x + rod(f) for f in ends]
        x_range = (min(rod_values), max(rod_values))
        k = _first_piece(ends, rod_values, x)
        if k is None:
            raise Unreachable(Fe, x, x_range, bounds)
        root = _root_on_piece(
            rod,
            ends[k],
            ends[k + 1],
            rod_values[k] - x,
            rod_values[k + 1] - x,
            xtol=xtol,
            maxiter=max(max_calls - rod.calls, 1),
            disp=False,
        )
        found = root, rod(root)
    return found[0], found[1], x_range


def invert_tip_x(
    Fe: float,
    x: float,
    surrogate: PolynomialSurrogate | Mapping[str, Any],
    *,
    forward: Forward | None = None,
    Fc_range: tuple[float, float] | None = None,
    x_rest: float = 0.0,
    chamber_area: float | None = None,
    tolerance: float = 1e-9,
    max_forward_calls: int = 40,
) -> InverseResult:
    """Chamber force that puts the tip at ``x`` while it carries ``Fe``.

    Parameters
    ----------
    Fe : float
        Tip load [N], within the surrogate's fitted range.
    x : float
        Target tip horizontal coordinate [m].
    surrogate : PolynomialSurrogate or dict
        Surrogate of ``ux`` in (Fe, Fc), or a ``fit.json`` dict.
    forward : callable, optional
        ``forward(Fe, Fc) -> tip x`` [m] of the rod solver; refines the surrogate's estimate.
    Fc_range : tuple of float, optional
        Chamber forces allowed [N]; default: the fitted Fc range.
    x_rest : float
        Tip x of the unloaded, unactuated robot [m] (``x = x_rest + ux``).
    chamber_area : float, optional
        Chamber cross-section [m^2]; gives ``pressure = Fc / chamber_area``.
    tolerance : float
        Target |residual| of the rod refinement [m].
    max_forward_calls : int
        Budget of rod solves.

    Returns
    -------
    InverseResult

    Raises
    ------
    Unreachable
        ``x`` is outside the reachable range at ``Fe`` (the message gives the range).
    UserError
        ``x`` or ``Fe`` is NaN/infinite, or ``Fe`` is outside the fitted load range.

    Examples
    --------
    >>> from pipelines.fit.surrogate import PolynomialSurrogate, Scaling
    >>> ux = PolynomialSurrogate.from_monomial([0, 0, 4e-3], Scaling(3, 3), Scaling(5, 5))
    >>> rod = lambda Fe, Fc: 4e-3 * Fc + 1e-5 * Fc**2     # the "true" model
    >>> r = invert_tip_x(3.0, 0.02, ux, forward=rod)
    >>> abs(rod(3.0, r.Fc) - 0.02) < 1e-9, r.refined
    (True, True)
    """
    Fe, x = float(Fe), float(x)
    if not math.isfinite(x):
        raise UserError("--x", x, "a finite tip x coordinate in m")
    ux = _as_surrogate(surrogate)
    bounds = _check_inputs(ux, Fe, Fc_range)
    ends = _pieces(ux, Fe, bounds)
    values = [x_rest + float(ux(Fe, f)) for f in ends]
    x_range = (min(values), max(values))
    piece = _first_piece(ends, values, x)
    Fc_s = math.nan
    if piece is not None:
        Fc_s = _root_on_piece(
            lambda f: x_rest + float(ux(Fe, f)) - x,
            ends[piece],
            ends[piece + 1],
            values[piece] - x,
            values[piece + 1] - x,
            xtol=1e-15,
        )
    if forward is None:
        if piece is None:
            raise Unreachable(Fe, x, x_range, bounds)
        Fc, residual, calls = Fc_s, x_rest + float(ux(Fe, Fc_s)) - x, 0
    else:
        rod = _RodResidual(forward, Fe, x)
        start = None if piece is None else Fc_s
        Fc, residual, x_range = _on_the_rod(rod, ux, Fe, start, ends, bounds, x_range,
                                            tolerance, max_forward_calls)
        calls = rod.calls
    ok = forward is None or abs(residual) <= tolerance
    return InverseResult(
        Fe=Fe,
        x=x,
        status="ok" if ok else "not_converged",
        Fc=float(Fc),
        Fc_surrogate=float(Fc_s),
        residual=float(residual),
        refined=forward is not None,
        forward_calls=calls,
        pressure=None if chamber_area is None else float(chamber_pressure(float(Fc), chamber_area)),
        x_range=x_range,
        Fc_range=bounds,
    )


def invert_tip_x_batch(
    Fe: ArrayLike,
    x: ArrayLike,
    surrogate: PolynomialSurrogate | Mapping[str, Any],
    **options: Any,
) -> list[InverseResult]:
    """:func:`invert_tip_x` for many targets; ``Fe`` and ``x`` are broadcast together.

    Unreachable targets do not raise: their result has ``status="unreachable"``, ``Fc`` NaN
    and the reachable range. NaN targets raise ``UserError`` before anything is solved.

    Examples
    --------
    >>> from pipelines.fit.surrogate import PolynomialSurrogate, Scaling
    >>> ux = PolynomialSurrogate.from_monomial([0, 0, 4e-3], Scaling(3, 3), Scaling(5, 5))
    >>> [r.status for r in invert_tip_x_batch(1.0, [0.01, 0.05], ux)]
    ['ok', 'unreachable']
    """
    fe, xs = np.broadcast_arrays(np.asarray(Fe, dtype=float), np.asarray(x, dtype=float))
    fe, xs = fe.ravel(), xs.ravel()
    for key, values in (("--Fe", fe), ("--x", xs)):
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise UserError(key, float(values[bad[0]]), f"finite values (entry {bad[0]})")
    ux = _as_surrogate(surrogate)
    results = []
    for fe_k, x_k in zip(fe, xs, strict=True):
        try:
            results.append(invert_tip_x(fe_k, x_k, ux, **options))
        except Unreachable as exc:
            results.append(
                InverseResult(
                    Fe=exc.Fe,
                    x=exc.x,
                    status="unreachable",
                    Fc=math.nan,
                    Fc_surrogate=math.nan,
                    residual=math.nan,
                    refined=False,
                    forward_calls=0,
                    pressure=None,
                    x_range=exc.x_range,
                    Fc_range=exc.Fc_range,
                )
            )
    return results
