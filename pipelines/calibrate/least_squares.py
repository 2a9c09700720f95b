"""Levenberg-Marquardt in the log-parameters, each step in the span of the significant
singular directions of the column-scaled Jacobian (parameters the data cannot see are never
moved), the model's exact Jacobian with Broyden updates in between."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipelines.calibrate.model import NotSolved, TipModel
from pipelines.errors import UserError

#: Columns of the Jacobian below this fraction of the largest: the tips do not depend on it.
UNSEEN_RTOL = 1e-4
#: Singular values of the column-scaled Jacobian below this fraction of the largest: a
#: direction of parameters that does not change the tips.
RANK_RTOL = 1e-4
#: Largest change of a log-parameter in one step (a factor e).
MAX_STEP = 1.0
#: Stop when a step moves every parameter by less than this fraction of its standard error,
#: lowers the sum of squares by less than COST_RTOL of it, or moves every log-parameter by
#: less than STEP_TOL (exact data).
SE_FRACTION = 1e-3
COST_RTOL = 1e-12
STEP_TOL = 1e-9
MAX_ITERATIONS = 60


@dataclass(frozen=True)
class LeastSquaresFit:
    """Where Levenberg-Marquardt stopped: the log-parameters, the residuals and the Jacobian there
    (fresh), the start's residuals, and how it ended."""

    theta: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    start_residual: np.ndarray
    iterations: int
    converged: bool
    message: str
    clean: bool


def least_squares(model: TipModel, law: tuple[str, str]) -> LeastSquaresFit:
    """Levenberg-Marquardt in the log-parameters (Nielsen's damping update), each step in the
    span of the significant singular directions of the column-scaled Jacobian.

    The Jacobian is the model's (exact: :meth:`TipModel.jacobian`), updated by Broyden's
    rank-one rule after each accepted step (one sweep per iteration); it is computed
    afresh when a step with the updated one fails, and before the fit stops. It stops when a
    step moves every parameter by less than :data:`SE_FRACTION` of its standard error (the
    fresh Jacobian of that iterate is kept: it is that close to the minimum), when the sum of
    squares stalls, or when no step lowers it.
    """
    theta = np.zeros(len(model.names))
    try:
        r, clean = model.residual(theta, law)
    except NotSolved as failure:
        raise UserError(
            "CONFIG", f"{law[0]}/{law[1]} rod", f"a rod the solver solves at the data (it does "
            f"not converge at {failure} with the start parameters)"
        ) from None
    start_residual = r
    if not len(theta):
        return LeastSquaresFit(theta, r, np.zeros((len(r), 0)), r, 0, True,
                               "no parameter to fit", clean)
    cost = float(r @ r)
    damping, growth = 1e-3, 2.0
    message = f"stopped after {MAX_ITERATIONS} iterations"
    converged = False
    iterations = 0
    J, fresh = None, False
    while iterations < MAX_ITERATIONS:
        iterations += 1
        if cost == 0.0:
            converged, message = True, "the model matches the data exactly"
            break
        if J is None:
            J, fresh = model.jacobian(theta, law, clean=clean), True
        norms = np.linalg.norm(J, axis=0)
        seen = norms > UNSEEN_RTOL * norms.max() if norms.max() > 0 else norms > 0
        if not seen.any():
            converged, message = True, "the tips do not depend on any fitted parameter"
            break
        U, s, Vt = np.linalg.svd(J[:, seen] / norms[seen], full_matrices=False)
        keep = s > RANK_RTOL * s[0]
        s, U, Vt = s[keep], U[:, keep], Vt[keep]
        gradient = U.T @ r
        dof = max(len(r) - int(keep.sum()), 1)
        standard_error = np.full(len(theta), np.inf)
        standard_error[seen] = math.sqrt(cost / dof) * np.sqrt(
            ((Vt / s[:, None]) ** 2).sum(axis=0)
        ) / norms[seen]
        accepted = False
        while True:
            shrink = s * gradient / (s**2 + damping)
            step = np.zeros(len(theta))
            step[seen] = -(Vt.T @ shrink) / norms[seen]
            largest = float(np.abs(step).max())
            if largest > MAX_STEP:
                step *= MAX_STEP / largest
                shrink *= MAX_STEP / largest
            predicted = float(2.0 * shrink @ (s * gradient) - (s * shrink) @ (s * shrink))
            try:
                trial, trial_clean = model.residual(theta + step, law)
                trial_cost = float(trial @ trial)
            except NotSolved:
                trial_cost = math.inf
            if trial_cost < cost:
                gain = (cost - trial_cost) / predicted if predicted > 0 else 1.0
                damping *= max(1.0 / 3.0, 1.0 - (2.0 * min(gain, 1.0) - 1.0) ** 3)
                growth, accepted = 2.0, True
                break
            if not fresh:
                break  # the updated Jacobian misled: compute it afresh, same damping
            damping *= growth
            growth *= 2.0
            if damping > 1e12:
                break
        if not accepted:
            if not fresh:
                J = None
                continue
            converged, message = True, "no step lowers the residual (a minimum)"
            break
        small = bool(np.all(np.abs(step) <= SE_FRACTION * standard_error))
        if small and fresh:
            theta, r, clean, cost = theta + step, trial, trial_clean, trial_cost
            converged, message = True, f"the last step was below {SE_FRACTION:g} standard errors"
            break
        stalled = cost - trial_cost <= COST_RTOL * cost or np.abs(step).max() < STEP_TOL
        J = J + np.outer(trial - r - J @ step, step) / float(step @ step)
        theta, r, clean, cost = theta + step, trial, trial_clean, trial_cost
        fresh = False
        if small:
            J = None  # confirm with a fresh Jacobian
        elif stalled:
            converged, message = True, "the residual no longer decreases"
            J = None
            break
    if J is None or not fresh:
        J = model.jacobian(theta, law, clean=clean)
    return LeastSquaresFit(theta, r, J, start_residual, iterations, converged, message, clean)
