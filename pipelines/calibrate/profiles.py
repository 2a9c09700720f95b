"""Profile-likelihood bounds: where the sum of squares, minimised over the other parameters,
rises by ``t^2 s^2`` above its minimum."""

from __future__ import annotations

import math

import numpy as np

from pipelines.calibrate.least_squares import MAX_STEP, RANK_RTOL
from pipelines.calibrate.model import NotSolved, TipModel

#: Profile-likelihood bounds: Gauss-Newton steps per profile point (each halved at most
#: PROFILE_HALVINGS - 1 times), points per bound, the tolerance on sqrt(increase of the sum of
#: squares) relative to its target, and how far (in the log-parameter) a bound is looked for
#: before the side counts as unbounded (a factor e^6.9 = 1000).
PROFILE_STEPS = 4
PROFILE_HALVINGS = 3
PROFILE_POINTS = 10
PROFILE_RTOL = 0.03
PROFILE_REACH = math.log(1e3)


def _refit_others(
    model: TipModel,
    law: tuple[str, str],
    theta: np.ndarray,
    k: int,
    jacobian: np.ndarray,
    *,
    clean: bool,
    tolerance: float,
) -> tuple[float, np.ndarray, np.ndarray]:
    """The sum of squares minimised over every parameter but ``k`` (held at ``theta[k]``),
    from ``theta``: Gauss-Newton steps in the significant singular span with Broyden updates
    of ``jacobian`` (one sweep each), until a step gains less than ``tolerance`` [m^2].
    Returns ``(cost, theta, jacobian)``."""
    others = [i for i in range(len(theta)) if i != k]
    r = model.residual(theta, law, check=not clean)[0]
    cost = float(r @ r)
    A = jacobian[:, others].copy()
    for _ in range(PROFILE_STEPS if others else 0):
        norms = np.linalg.norm(A, axis=0)
        norms[norms == 0.0] = 1.0
        direction = -np.linalg.lstsq(A / norms, r, rcond=RANK_RTOL)[0] / norms
        direction *= min(1.0, MAX_STEP / max(float(np.abs(direction).max()), 1e-300))
        for halving in range(PROFILE_HALVINGS):
            trial = theta.copy()
            trial[others] += direction / 2.0**halving
            try:
                trial_r = model.residual(trial, law, check=not clean)[0]
            except NotSolved:
                continue
            trial_cost = float(trial_r @ trial_r)
            if trial_cost < cost:
                break
        else:
            break
        step = trial[others] - theta[others]
        A += np.outer(trial_r - r - A @ step, step) / float(step @ step)
        gain = cost - trial_cost
        theta, r, cost = trial, trial_r, trial_cost
        if gain < tolerance:
            break
    jacobian = jacobian.copy()
    jacobian[:, others] = A
    return cost, theta, jacobian


def _between(inside: tuple[float, float], outside: tuple[float, float], target: float) -> float:
    """The next offset between one inside (g < 0) and one outside (g > 0): regula falsi, or
    the midpoint when the outside one lies far out (g > ``target``, e.g. a refit that did
    not reach the valley, or a failed solve), where a secant would creep."""
    (u_in, g_in), (u_out, g_out) = inside, outside
    if not g_out <= target:
        return 0.5 * (u_in + u_out)
    return u_in + (u_out - u_in) * (-g_in) / (g_out - g_in)


def profile_bounds(
    model: TipModel,
    law: tuple[str, str],
    theta: np.ndarray,
    cost: float,
    jacobian: np.ndarray,
    covariance: np.ndarray,
    k: int,
    *,
    threshold: float,
    wald: float,
    clean: bool,
    sides: tuple[float, ...] = (-1.0, 1.0),
) -> tuple[float | None, float | None]:
    """Profile-likelihood bounds of log-parameter ``k`` about the fit ``theta`` (sum of
    squares ``cost``): where the sum of squares minimised over the other parameters exceeds
    ``cost`` by ``threshold`` (``t^2 s^2``; for a linear model exactly the Wald bounds
    ``+-wald``).

    Each side starts at the Wald bound, the others predicted by their regression on ``k``
    (``covariance``), and is refined by secant steps on ``g = sqrt(increase) -
    sqrt(threshold)`` (linear in the offset for a quadratic sum of squares) until ``|g|`` is
    below :data:`PROFILE_RTOL` of ``sqrt(threshold)``. Returns the offsets of the two bounds
    from ``theta[k]``; None for a side where the increase stays below ``threshold`` out to
    :data:`PROFILE_REACH` (the data set no bound there), and for a side not in ``sides``.
    A profile point where the config is invalid or the rod does not solve lies outside.
    """
    target = math.sqrt(threshold)
    slope = covariance[:, k] / covariance[k, k] if covariance[k, k] > 0 else 0.0 * theta
    bounds: list[float | None] = []
    for side in (-1.0, 1.0):
        if side not in sides:
            bounds.append(None)
            continue
        inside = (0.0, -target, theta, jacobian)  # offset, g, point, Jacobian there
        outside: tuple[float, float] | None = None
        u, bound = side * wald, None
        for _ in range(PROFILE_POINTS):
            u_in, g_in, point_in, jacobian_in = inside
            predicted = point_in + slope * (u - u_in)
            unpredicted = point_in.copy()
            profile_cost, point, point_jacobian = math.inf, predicted, jacobian_in
            for start in (predicted, unpredicted):  # the others as predicted, else as they were
                start[k] = theta[k] + u
                try:
                    profile_cost, point, point_jacobian = _refit_others(
                        model, law, start, k, jacobian_in, clean=clean,
                        tolerance=1e-2 * threshold,
                    )
                    break
                except NotSolved:
                    continue
            g = math.sqrt(max(profile_cost - cost, 0.0)) - target
            if abs(g) <= PROFILE_RTOL * target:
                bound = u
                break
            if g > 0.0:
                outside = (u, g)
            else:
                inside = (u, g, point, point_jacobian)
            if outside is not None:
                u = _between(inside[:2], outside, target)
                continue
            if abs(u) >= PROFILE_REACH:
                break
            rising = g - g_in
            reach = abs(u) * 4.0 if rising <= 0.0 else abs(u + (u - u_in) * (-g) / rising)
            u = side * min(max(reach, 1.1 * abs(u)), 4.0 * abs(u), PROFILE_REACH)
        if bound is None and outside is not None:  # unresolved: the nearest point outside
            bound = outside[0]
        bounds.append(bound)
    return bounds[0], bounds[1]
