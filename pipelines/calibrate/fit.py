"""``softreach calibrate``: the rod's parameters fitted to tip data, with their uncertainty.

The model is the sweep's: the config's rod (:func:`pipelines.model.build_rod`), loaded by the
study's protocol (pressurised at Fe = 0 through the data's chamber forces in increasing order,
then, per chamber force, a warm-started path in Fe through the data's tip loads;
:func:`rodsim.solve_paths`), so that the calibrated rod is exactly the one ``softreach sweep``
solves with the calibrated config. The fitted parameters (:data:`PARAMETERS`) are effective
section values (``[robot.stiffness]``), the length, and a gain on the chamber moment arm.

Least squares in the logarithms of the parameters (positive, scale-free): Levenberg-Marquardt
on the tip residuals (model - data) [m], with the Jacobian by central differences of the
warm-started sweep (2 sweeps per parameter; the stability check is skipped in those when the
state itself is stable everywhere, which does not change the states). Each step lies in the
span of the Jacobian's significant singular directions, so parameters the data cannot see are
never moved (no arbitrary values).

Uncertainty: the covariance ``s^2 (J^T J)^-1`` of the log-parameters from the Jacobian and the
residual variance ``s^2 = |r|^2 / (n - rank)`` gives the correlations and the Wald intervals
``value * exp(+-t se)`` (Student's t, ``n - rank`` degrees of freedom). The reported 95 %
intervals are the profile-likelihood ones: where the sum of squares, minimised over the other
parameters, rises by ``t^2 s^2`` (each side starts at the Wald bound, which it equals for a
model linear in the parameters; the stretch ``P L / EA`` nearly is). They differ where the
model is not: the shear stiffness of a robot 1.5 times as stiff in shear as the default,
under 0.1 mm noise on the study's grid, is bounded well from below and loosely, sometimes not
at all, from above; its Wald interval covered the truth in 12 of 20 seeds, the profile one in
20 (``benchmarks/calibrate_speed.py --shear 1.5``). Both assume independent,
equal errors of every tip value; for a polynomial (the study) the residual is the model's
misfit, not noise, and the intervals say how well the data pin the parameters down.

Identifiability (reported, never silently papered over):

- a parameter whose column of the column-scaled Jacobian is below :data:`UNSEEN_RTOL` of the
  largest does not affect the tips (e.g. the torsion of a planar robot);
- a direction whose singular value is below :data:`RANK_RTOL` of the largest cannot be seen
  (e.g. the bending stiffness against the actuation gain from tips at one load: only their
  ratio counts); parameters with a component above :data:`ENTANGLED` on it are not separated;
- both stay at their start values along what the data do not see, and get no interval;
- a parameter the fit drives to where the tips stop depending on it (e.g. a shear stiffness
  growing without bound) ran off: the data bound it on one side only; its value stands for
  "beyond any bound" and its interval is one-sided;
- a determined parameter whose 95 % interval spans more than a factor :data:`WEAK_FACTOR`
  either way is weakly determined; pairs correlated beyond :data:`CORRELATED` are named.

The two thresholds lie above the noise floor of the finite differences (solver tolerance /
step, ~1e-5 of the largest column for the ``pyelastica`` law, ~1e-7 for ``linear``) and far
below any direction a real data set determines (>= 1e-2 on the study's grid).

Public API (stable)
-------------------
``PARAMETERS``, ``DEFAULT_PARAMETERS``, ``LAWS``, ``parse_parameters(text)``,
``start_values(config)``, ``check_calibration(config, data, names)``,
``calibrate(data, config, names, *, laws=None) -> Calibration``; the files are written by
:mod:`pipelines.calibrate.files`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pydantic import ValidationError
from scipy import stats

from pipelines.calibrate.data import TipData
from pipelines.config import Config, overlay, parse_config
from pipelines.errors import UserError
from pipelines.model import build_rod, load_family, solver_settings
from rodsim import min_chamber_offset, solve_path, solve_paths

__all__ = [
    "DEFAULT_PARAMETERS",
    "LAWS",
    "PARAMETERS",
    "Calibration",
    "Parameter",
    "calibrate",
    "check_calibration",
    "parse_parameters",
    "rms",
    "start_values",
]


@dataclass(frozen=True)
class Parameter:
    """A calibratable rod parameter: its units, the config key it sets, what it is."""

    units: str
    key: str
    description: str


#: The parameters ``--params`` may name. ``actuation_gain`` multiplies the chamber moment arm
#: ``[robot.chambers] offset`` (the study's ``a`` in ``M = Fc a``; the calibrated config
#: carries the effective arm, which cannot be smaller than the tubes allow, 2 ro / sqrt(3) for
#: three); with ``actuation = "moment+axial"`` the stretch ``Fc / EA`` is not scaled by it.
PARAMETERS: dict[str, Parameter] = {
    "bending": Parameter("N m^2", "robot.stiffness.bending", "bending stiffness EI"),
    "axial": Parameter("N", "robot.stiffness.axial", "axial stiffness EA"),
    "shear": Parameter("N", "robot.stiffness.shear", "shear stiffness kGA"),
    "torsion": Parameter("N m^2", "robot.stiffness.torsion", "torsional stiffness GJ"),
    "length": Parameter("m", "robot.length", "rod length L"),
    "actuation_gain": Parameter(
        "1", "robot.chambers.offset", "factor on the chamber moment arm a (M = Fc a)"
    ),
}
#: ``--params`` when none are given.
DEFAULT_PARAMETERS = ("bending", "axial", "shear", "actuation_gain")
#: The (constitutive, actuation) laws ``--compare-laws`` fits.
LAWS = (
    ("linear", "moment"),
    ("linear", "moment+axial"),
    ("pyelastica", "moment"),
    ("pyelastica", "moment+axial"),
)
#: Central-difference step in the log-parameters (truncation ~1e-7, solver noise ~1e-7).
FD_STEP = 1e-3
#: Columns of the Jacobian below this fraction of the largest: the tips do not depend on it.
UNSEEN_RTOL = 1e-4
#: Singular values of the column-scaled Jacobian below this fraction of the largest: a
#: direction of parameters that does not change the tips.
RANK_RTOL = 1e-4
#: A parameter with this much of its axis in an unseen direction is not separated.
ENTANGLED = 1e-2
#: A 95 % interval wider than this factor either way: weakly determined.
WEAK_FACTOR = 2.0
#: Correlations beyond this (in absolute value) are named.
CORRELATED = 0.99
#: A moment arm within this fraction of the smallest the tubes allow is at that limit.
ARM_MARGIN = 0.01
#: Confidence level of the intervals.
LEVEL = 0.95
#: A fit that moved this far (log) along a direction the data no longer see ran off.
RUNAWAY = 1e-3
#: A residual standard deviation below this [m] is the solver's own noise (exact data, e.g. a
#: rod's own output): intervals are then the Wald ones (no profile at that scale).
EXACT_SIGMA = 1e-8
#: Profile-likelihood bounds: Gauss-Newton steps per profile point (each halved at most
#: PROFILE_HALVINGS - 1 times), points per bound, the tolerance on sqrt(increase of the sum of
#: squares) relative to its target, and how far (in the log-parameter) a bound is looked for
#: before the side counts as unbounded (a factor e^6.9 = 1000).
PROFILE_STEPS = 4
PROFILE_HALVINGS = 3
PROFILE_POINTS = 10
PROFILE_RTOL = 0.03
PROFILE_REACH = math.log(1e3)
#: Largest change of a log-parameter in one step (a factor e).
MAX_STEP = 1.0
#: Stop when a step moves every parameter by less than this fraction of its standard error,
#: lowers the sum of squares by less than COST_RTOL of it, or moves every log-parameter by
#: less than STEP_TOL (exact data).
SE_FRACTION = 1e-3
COST_RTOL = 1e-12
STEP_TOL = 1e-9
MAX_ITERATIONS = 60
#: Significant digits of the calibrated values written into the config (1e-7 relative moves
#: a tip by ~1e-9 m, far below any interval).
DIGITS = 7


def parse_parameters(text: str) -> tuple[str, ...]:
    """``--params`` as a tuple of parameter names.

    Examples
    --------
    >>> parse_parameters("bending, actuation_gain")
    ('bending', 'actuation_gain')
    >>> parse_parameters("bending,stifness")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: --params = 'stifness': comma-separated names from ['bending', ...
    """
    names = tuple(part.strip() for part in text.split(","))
    allowed = f"comma-separated names from {list(PARAMETERS)}, each once"
    if not text.strip() or len(set(names)) != len(names):
        raise UserError("--params", text, allowed)
    for name in names:
        if name not in PARAMETERS:
            raise UserError("--params", name, allowed)
    return names


def start_values(config: Config) -> dict[str, float]:
    """Every parameter of :data:`PARAMETERS` at ``config`` (SI; ``actuation_gain`` 1), and
    the section's ``linear_density`` [kg/m] (kept as it is).

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> {k: round(v, 6) for k, v in start_values(default_config()).items()}["bending"]
    0.014759
    """
    section = build_rod(config).modules[0].section
    return {
        "bending": float(section.bend_twist[0]),
        "axial": float(section.shear_stretch[2]),
        "shear": float(section.shear_stretch[0]),
        "torsion": float(section.bend_twist[2]),
        "length": float(config.robot.length),
        "actuation_gain": 1.0,
        "linear_density": float(section.linear_density),
    }


def check_calibration(config: Config, data: TipData, names: Sequence[str]) -> None:
    """Everything about a calibration that can be checked before solving anything.

    Raises
    ------
    UserError
        A robot of several modules; a non-isotropic section when a stiffness is fitted; fewer
        data points than parameters, or no more tip values than parameters.
    """
    if config.robot.modules:
        raise UserError(
            "CONFIG", "[[robot.modules]]", "a single-module robot (calibrate fits one section)"
        )
    section = build_rod(config).modules[0].section
    stiffness = {"bending", "axial", "shear", "torsion"} & set(names)
    isotropic = np.allclose(section.bend_twist[0], section.bend_twist[1], rtol=1e-9) and (
        np.allclose(section.shear_stretch[0], section.shear_stretch[1], rtol=1e-9)
    )
    if stiffness and not isotropic:
        raise UserError(
            "--params",
            ",".join(names),
            "no stiffness of a section that differs about its two bending axes ([robot."
            "stiffness] is isotropic; give it, or leave the stiffnesses out)",
        )
    p = len(names)
    if data.points < p or data.observations <= p:
        raise UserError(
            "DATA",
            f"{data.points} points ({data.observations} tip values)",
            f"at least {p} points and more than {p} tip values to fit {p} parameters "
            f"({', '.join(names)})",
        )


def _rounded(value: float) -> float:
    return float(f"{value:.{DIGITS}g}")


def calibrated_overlay(
    config: Config,
    law: tuple[str, str],
    values: dict[str, float],
    names: Sequence[str],
    *,
    start: dict[str, float] | None = None,
) -> dict[str, Any]:
    """The config keys a calibration sets: the laws, ``[robot.stiffness]`` whole (the fitted
    values and the config's own for the rest), the length and the chamber offset if fitted.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> config = default_config()
    >>> keys = calibrated_overlay(config, ("linear", "moment"), {"actuation_gain": 2.0},
    ...                           ["actuation_gain"])
    >>> keys["robot"]["chambers"], keys["robot"]["stiffness"]["bending"]
    ({'offset': 0.0226}, 0.01475891)
    """
    every = {**(start or start_values(config)), **values}
    robot: dict[str, Any] = {"constitutive": law[0], "actuation": law[1]}
    if "length" in names:
        robot["length"] = _rounded(every["length"])
    robot["stiffness"] = {
        name: _rounded(every[name]) for name in ("bending", "axial", "shear", "torsion")
    } | {"linear_density": every["linear_density"]}
    if "actuation_gain" in names:
        offset = every["actuation_gain"] * config.robot.chambers.offset
        robot["chambers"] = {"offset": _rounded(offset)}
    return {"robot": robot}


class _NotSolved(Exception):
    """The rod solver did not converge at a data point for some trial parameters."""


class _TipModel:
    """The config's rod with some parameters set, solved at the data's cases by the sweep's
    loading protocol; residuals (model - data) [m] stacked quantity by quantity."""

    def __init__(self, config: Config, data: TipData, names: Sequence[str]) -> None:
        self.config = config
        self.base = json.loads(config.to_json())
        self.names = tuple(names)
        self.start = start_values(config)
        self.levels, group = np.unique(data.Fc, return_inverse=True)
        self.paths = []
        for j in range(len(self.levels)):
            index = np.flatnonzero(group == j)
            loads, inverse = np.unique(data.Fe[index], return_inverse=True)
            self.paths.append((loads, index, inverse))
        self.quantities = list(data.observed)
        self.observed = np.concatenate([data.observed[q] for q in self.quantities])
        self.points = data.points
        self.evaluations = 0

    def values(self, theta: np.ndarray) -> dict[str, float]:
        return {n: self.start[n] * math.exp(t) for n, t in zip(self.names, theta, strict=True)}

    def config_at(self, theta: np.ndarray, law: tuple[str, str]) -> Config:
        """The config at ``theta`` (the base is resolved already: validated, not re-resolved);
        values no config accepts (a moment arm the tubes cannot have) fail like a solve."""
        calibrated = calibrated_overlay(
            self.config, law, self.values(theta), self.names, start=self.start
        )
        try:
            return Config.model_validate(overlay(self.base, calibrated))
        except (ValidationError, UserError) as error:
            raise _NotSolved(f"no valid config ({str(error).splitlines()[0]})") from None

    def model(self, theta: np.ndarray, law: tuple[str, str], *, check: bool) -> tuple:
        """``(model values (n_obs,), clean)``: clean when every state is stable and no path
        crosses a critical point (then the stability check may be skipped nearby)."""
        self.evaluations += 1
        config = self.config_at(theta, law)
        rod = build_rod(config)
        family = load_family(config, rod)
        settings = solver_settings(config)
        if not check:
            settings = dataclasses.replace(settings, check_stability=False)
        pressurised = solve_path(
            rod, family, np.column_stack([np.zeros(len(self.levels)), self.levels]),
            settings=settings,
        )
        usable = pressurised.stable if check else pressurised.converged
        paths = solve_paths(
            rod,
            family,
            [np.column_stack([fe, np.full(len(fe), fc)]) for (fe, _, _), fc in zip(
                self.paths, self.levels, strict=True)],
            settings=settings,
            starts=[pressurised[j] if usable[j] else None for j in range(len(self.levels))],
        )
        tips = np.empty((self.points, 3))
        clean = True
        for (fe, index, inverse), fc, path in zip(self.paths, self.levels, paths, strict=True):
            if not np.all(path.converged):
                bad = int(np.flatnonzero(~path.converged)[0])
                raise _NotSolved(f"Fe = {fe[bad]:g} N, Fc = {fc:g} N")
            tips[index] = path.tip[inverse]
            clean &= bool(np.all(path.stable)) and not np.any(path.critical_kind > 0)
        rest = rod.reference_positions[-1]
        columns = []
        for quantity in self.quantities:
            axis = "xyz".index(quantity[-1])
            columns.append(tips[:, axis] - (rest[axis] if quantity.startswith("u") else 0.0))
        return np.concatenate(columns), clean

    def residual(self, theta, law, *, check: bool = True) -> tuple[np.ndarray, bool]:
        model, clean = self.model(theta, law, check=check)
        return model - self.observed, clean

    def jacobian(self, theta: np.ndarray, law, *, clean: bool) -> np.ndarray:
        """d residual / d log-parameter by central differences (one-sided where a side fails)."""
        columns = []
        for k in range(len(theta)):
            step = np.zeros(len(theta))
            step[k] = FD_STEP
            sides = []
            for sign in (1.0, -1.0):
                try:
                    side = self.residual(theta + sign * step, law, check=not clean)[0]
                except _NotSolved:
                    continue
                sides.append((sign, side))
            if len(sides) == 2:
                columns.append((sides[0][1] - sides[1][1]) / (2.0 * FD_STEP))
            elif sides:
                sign, side = sides[0]
                columns.append(sign * (side - self.residual(theta, law)[0]) / FD_STEP)
            else:
                raise _NotSolved(f"{self.names[k]} changed by a factor {math.exp(FD_STEP):.4f}")
        return np.column_stack(columns)


@dataclass(frozen=True)
class _Fit:
    theta: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    start_residual: np.ndarray
    iterations: int
    converged: bool
    message: str
    clean: bool


def _least_squares(model: _TipModel, law: tuple[str, str]) -> _Fit:
    """Levenberg-Marquardt in the log-parameters (Nielsen's damping update), each step in the
    span of the significant singular directions of the column-scaled Jacobian.

    The Jacobian is computed by finite differences, then updated by Broyden's rank-one rule
    after each accepted step (one sweep per iteration instead of ``2 p + 1``); it is computed
    afresh when a step with the updated one fails, and before the fit stops. It stops when a
    step moves every parameter by less than :data:`SE_FRACTION` of its standard error (the
    fresh Jacobian of that iterate is kept: it is that close to the minimum), when the sum of
    squares stalls, or when no step lowers it.
    """
    theta = np.zeros(len(model.names))
    try:
        r, clean = model.residual(theta, law)
    except _NotSolved as failure:
        raise UserError(
            "CONFIG", f"{law[0]}/{law[1]} rod", f"a rod the solver solves at the data (it does "
            f"not converge at {failure} with the start parameters)"
        ) from None
    start_residual = r
    if not len(theta):
        return _Fit(theta, r, np.zeros((len(r), 0)), r, 0, True, "no parameter to fit", clean)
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
            except _NotSolved:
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
    return _Fit(theta, r, J, start_residual, iterations, converged, message, clean)


def _refit_others(
    model: _TipModel,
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
            except _NotSolved:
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


def _profile_bounds(
    model: _TipModel,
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
                except _NotSolved:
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


@dataclass(frozen=True)
class Calibration:
    """A fitted rod: parameters, their uncertainty and identifiability, the residuals.

    Attributes
    ----------
    names : tuple of str
        Fitted parameters (:data:`PARAMETERS`).
    start, values : dict[str, float]
        Their values at the config and fitted (SI; ``actuation_gain`` relative to the
        config's chamber offset).
    log_covariance : ndarray (p, p)
        Covariance of the natural logarithms of the values; NaN in the rows and columns of
        parameters the data do not determine.
    determined : tuple of bool
        Whether the data determine each parameter.
    t_quantile : float
        Student's t at :data:`LEVEL` with ``dof`` degrees of freedom.
    singular_values : tuple of float
        Of the column-scaled Jacobian, largest first (the parameters the tips depend on).
    not_separated : tuple of dict
        Each direction the data do not see: ``{parameter: exponent}`` (largest 1).
    collinearity_index : float or None
        ``1 / smallest singular value`` of the column-scaled Jacobian of the determined
        parameters (Brun et al. 2001; above ~15 they are hard to tell apart).
    data : TipData
    quantities : ndarray (n_obs,) of str
        The tip quantity of each residual.
    model, residual, start_residual : ndarray (n_obs,)
        Calibrated model, model - data, and model - data at the start [m].
    sigma : float
        Residual standard deviation ``sqrt(|r|^2 / dof)`` [m].
    dof : int
        Tip values minus the rank of the Jacobian.
    law : tuple of str
        ``(constitutive, actuation)``.
    config : Config
        The calibrated config (the start config with :attr:`overlay` laid over it).
    overlay : dict
        The config keys the calibration sets.
    iterations, evaluations : int
        Levenberg-Marquardt iterations; sweeps solved (all laws).
    wall_time : float
        Seconds (all laws).
    converged : bool
    message : str
    warnings : tuple of str
        Identifiability problems, in words (one line each).
    ran_off : tuple of str
        Parameters the fit drove to where the tips no longer depend on them (the data bound
        them on one side only; their fitted value stands for "beyond any bound").
    profile : dict[str, tuple[float, float]]
        :data:`LEVEL` profile-likelihood intervals of the determined parameters (0 or inf on
        a side the data do not bound).
    laws : tuple of dict
        With ``--compare-laws``: each law's residual and parameters, best first.
    """

    names: tuple[str, ...]
    start: dict[str, float]
    values: dict[str, float]
    log_covariance: NDArray[np.float64]
    determined: tuple[bool, ...]
    t_quantile: float
    singular_values: tuple[float, ...]
    not_separated: tuple[dict[str, float], ...]
    collinearity_index: float | None
    data: TipData
    quantities: NDArray[np.str_]
    model: NDArray[np.float64]
    residual: NDArray[np.float64]
    start_residual: NDArray[np.float64]
    sigma: float
    dof: int
    law: tuple[str, str]
    config: Config
    overlay: dict[str, Any]
    iterations: int
    evaluations: int
    wall_time: float
    converged: bool
    message: str
    warnings: tuple[str, ...]
    ran_off: tuple[str, ...] = ()
    profile: dict[str, tuple[float, float]] = dataclasses.field(default_factory=dict)
    laws: tuple[dict[str, Any], ...] = ()

    def interval(self, name: str) -> tuple[float, float] | None:
        """The :data:`LEVEL` profile-likelihood interval of parameter ``name`` (0 or inf on a
        side the data do not bound), or None if the data do not determine it."""
        return self.profile.get(name)

    def wald_interval(self, name: str) -> tuple[float, float] | None:
        """The :data:`LEVEL` Wald interval ``value exp(+-t se)`` from the Jacobian and the
        residual variance, or None if the data do not determine the parameter."""
        k = self.names.index(name)
        if not self.determined[k]:
            return None
        half = self.t_quantile * math.sqrt(self.log_covariance[k, k])
        value = self.values[name]
        return value * math.exp(-half), value * math.exp(half)

    def weakly_determined(self) -> list[str]:
        """Determined parameters whose interval spans more than :data:`WEAK_FACTOR` either
        way of the value (or is open on one side)."""
        out = []
        for name in self.names:
            interval = self.interval(name)
            if name not in self.ran_off and interval is not None and (
                interval[0] * WEAK_FACTOR < self.values[name]
                or interval[1] > WEAK_FACTOR * self.values[name]
            ):
                out.append(name)
        return out

    def correlation(self) -> NDArray[np.float64]:
        """Correlation matrix of the log-parameters (NaN for undetermined parameters)."""
        sd = np.sqrt(np.diag(self.log_covariance))
        with np.errstate(invalid="ignore", divide="ignore"):
            out = self.log_covariance / np.outer(sd, sd)
        np.fill_diagonal(out, np.where(np.isfinite(sd), 1.0, np.nan))
        return out

    def tip_distance(self) -> NDArray[np.float64]:
        """Per load case, the norm of its residuals over the observed quantities [m]."""
        per_case = self.residual.reshape(len(self.data.observed), self.data.points)
        return np.sqrt((per_case**2).sum(axis=0))


def _identifiability(J: np.ndarray, names: Sequence[str]) -> dict[str, Any]:
    """What the Jacobian ``J`` (n, p) of the log-parameters tells about them: the rank, the
    unseen ``directions`` in log-parameters, which are determined, ``inverse`` (the
    pseudo-inverse of ``J^T J`` on the determined ones), the singular values of the
    column-scaled ``J``, the unseen directions by name, and the collinearity index."""
    p = len(names)
    norms = np.linalg.norm(J, axis=0)
    seen = norms > UNSEEN_RTOL * norms.max() if p and norms.max() > 0 else norms > 0
    directions: list[np.ndarray] = []
    entangled = np.zeros(p)
    inverse = np.zeros((p, p))
    singular: np.ndarray = np.zeros(0)
    rank = 0
    if seen.any():
        U, singular, Vt = np.linalg.svd(J[:, seen] / norms[seen], full_matrices=False)
        keep = singular > RANK_RTOL * singular[0]
        rank = int(keep.sum())
        for v in Vt[~keep]:
            d = np.zeros(p)
            d[seen] = v / norms[seen]
            directions.append(d / np.abs(d).max())
        if (~keep).any():
            entangled[seen] = np.linalg.norm(Vt[~keep], axis=0)
        scaled = (Vt[keep].T / singular[keep] ** 2) @ Vt[keep]
        inverse[np.ix_(seen, seen)] = scaled / np.outer(norms[seen], norms[seen])
    for k in np.flatnonzero(~seen):
        d = np.zeros(p)
        d[k] = 1.0
        directions.append(d)
    determined = seen & (entangled < ENTANGLED)
    gamma = None
    if determined.any():
        sub = J[:, determined] / norms[determined]
        smallest = np.linalg.svd(sub, compute_uv=False).min()
        gamma = float(1.0 / smallest) if smallest > 0 else math.inf
    separated = [
        {names[k]: round(float(d[k]), 4) for k in range(p) if abs(d[k]) > 0.05}
        for d in directions
    ]
    return {
        "rank": rank,
        "directions": directions,
        "determined": determined,
        "inverse": inverse,
        "singular": tuple(float(s) for s in singular),
        "not_separated": tuple(separated),
        "gamma": gamma,
    }


def _warnings(result: Calibration) -> tuple[str, ...]:
    out = []
    for name in result.ran_off:
        units = PARAMETERS[name].units
        value = result.values[name]
        larger = value > result.start[name]
        low, high = result.interval(name)
        bound = low if larger else high
        known = 0.0 < bound < math.inf
        out.append(
            f"{name} ran off to {value:.4g} {units}, where the tips no longer depend on it: the "
            f"data want it {'larger' if larger else 'smaller'} without bound and bound it on "
            "one side only"
            + (f" ({'>=' if larger else '<='} {bound:.4g} {units}, 95 %)" if known else "")
            + f"; the calibrated config keeps {value:.4g} "
            f"{units} (as good as {'infinite' if larger else 'zero'}); leave it out of "
            "--params, or add data that load it"
        )
    for direction in result.not_separated:
        if len(direction) == 1:
            (name,) = direction
            out.append(
                f"the tips do not depend on {name} in these data: it stays at its start value "
                f"{result.start[name]:.6g} {PARAMETERS[name].units}, with no interval"
            )
            continue
        ratio = " : ".join(f"{e:+.2f}" for e in direction.values())
        out.append(
            f"{', '.join(direction)} cannot be separated by these data: changing their "
            f"logarithms in the ratio {ratio} leaves every tip unchanged; they stay at their "
            "start values along that direction, with no interval"
        )
    for name in result.weakly_determined():
        low, high = result.interval(name)
        out.append(
            f"{name} is weakly determined: its 95 % interval [{low:.4g}, {high:.4g}] "
            f"{PARAMETERS[name].units} spans more than a factor {WEAK_FACTOR:g} either way"
            + (" (the data bound it on one side only)" if low == 0.0 or high == math.inf else "")
        )
    if "actuation_gain" in result.names:
        chambers = result.config.robot.chambers
        least = min_chamber_offset(chambers.count, chambers.outer_radius)
        if chambers.offset < (1.0 + ARM_MARGIN) * least:
            out.append(
                f"actuation_gain = {result.values['actuation_gain']:.4g} puts the moment arm "
                f"([robot.chambers] offset = {chambers.offset:.4g} m) at the smallest the tubes "
                f"allow ({least:.4g} m, outer radius {chambers.outer_radius:g} m): the fit and "
                "its interval stop there"
            )
    correlation = result.correlation()
    for i, a in enumerate(result.names):
        for j in range(i + 1, len(result.names)):
            if abs(correlation[i, j]) > CORRELATED:
                out.append(
                    f"{a} and {result.names[j]} are strongly correlated "
                    f"(r = {correlation[i, j]:+.4f}): the data determine mainly a combination"
                )
    return tuple(out)


def _runaway(theta: np.ndarray, directions: list[np.ndarray]) -> list[int]:
    """Parameters the fit drove along a direction the data no longer see at the end, by more
    than :data:`RUNAWAY` (to where the tips no longer depend on them, e.g. a shear stiffness
    growing without bound): the one that dominates each such direction."""
    out = []
    for d in directions:
        if abs(float(theta @ d) / float(np.linalg.norm(d))) > RUNAWAY:
            out.append(int(np.argmax(np.abs(d))))
    return sorted(set(out))


def _fit_law(
    data: TipData, config: Config, names: Sequence[str], law: tuple[str, str]
) -> tuple[Calibration, int]:
    law_config = parse_config(
        overlay(json.loads(config.to_json()), {"robot": {"constitutive": law[0],
                                                          "actuation": law[1]}})
    )
    model = _TipModel(law_config, data, names)
    fit = _least_squares(model, law)
    info = _identifiability(fit.jacobian, names)
    runaway = _runaway(fit.theta, info["directions"])
    n = len(fit.residual)
    dof = n - info["rank"]
    cost = float(fit.residual @ fit.residual)
    sigma = math.sqrt(cost / dof) if dof > 0 else math.nan
    t = float(stats.t.ppf(0.5 + LEVEL / 2.0, dof)) if dof > 0 else math.nan
    determined = info["determined"]
    covariance = sigma**2 * info["inverse"]
    covariance[~determined, :] = np.nan
    covariance[:, ~determined] = np.nan
    values = model.values(fit.theta)
    profile = {}
    for k, name in enumerate(names):
        if not (determined[k] or k in runaway):
            continue
        wald = t * math.sqrt(covariance[k, k]) if determined[k] else 1.0
        if not sigma > EXACT_SIGMA:  # exact data: the residual is the solver's noise
            spread = math.exp(wald) if determined[k] else math.inf
            profile[name] = (values[name] / spread, values[name] * spread)
            continue
        back = -1.0 if fit.theta[k] > 0.0 else 1.0  # the side of the start
        lower, upper = _profile_bounds(
            model, law, fit.theta, cost, fit.jacobian, np.nan_to_num(covariance), k,
            threshold=(t * sigma) ** 2, wald=wald, clean=fit.clean,
            sides=(-1.0, 1.0) if determined[k] else (back,),
        )
        profile[name] = (
            0.0 if lower is None else values[name] * math.exp(lower),
            math.inf if upper is None else values[name] * math.exp(upper),
        )
    calibrated = calibrated_overlay(law_config, law, values, names)
    result = Calibration(
        names=tuple(names),
        start={name: model.start[name] for name in names},
        values=values,
        log_covariance=covariance,
        determined=tuple(bool(d) for d in determined),
        t_quantile=t,
        singular_values=info["singular"],
        not_separated=tuple(
            d for d, v in zip(info["not_separated"], info["directions"], strict=True)
            if not any(abs(v[k]) == np.abs(v).max() for k in runaway)
        ),
        collinearity_index=info["gamma"],
        data=data,
        quantities=np.repeat(np.array(model.quantities), data.points),
        model=fit.residual + model.observed,
        residual=fit.residual,
        start_residual=fit.start_residual,
        sigma=sigma,
        dof=dof,
        law=law,
        config=parse_config(overlay(json.loads(config.to_json()), calibrated)),
        overlay=calibrated,
        iterations=fit.iterations,
        evaluations=model.evaluations,
        wall_time=0.0,
        converged=fit.converged,
        message=fit.message,
        warnings=(),
        ran_off=tuple(names[k] for k in runaway),
        profile=profile,
    )
    return dataclasses.replace(result, warnings=_warnings(result)), model.evaluations


def rms(values: np.ndarray) -> float:
    """Root mean square of ``values`` (in their units).

    Examples
    --------
    >>> rms(np.array([3.0, -3.0]))
    3.0
    """
    return float(np.sqrt(np.mean(values**2)))


def calibrate(
    data: TipData,
    config: Config,
    names: Sequence[str] = DEFAULT_PARAMETERS,
    *,
    laws: Sequence[tuple[str, str]] | None = None,
) -> Calibration:
    """Fit the parameters ``names`` of the config's rod to ``data``.

    Parameters
    ----------
    data : TipData
        Observed tips (:func:`pipelines.calibrate.data.read_tip_data`).
    config : Config
        The rod to start from (and everything not fitted: laws, elements, solver, loads).
    names : sequence of str
        Parameters of :data:`PARAMETERS` to fit.
    laws : sequence of (constitutive, actuation), optional
        Fit each of these laws instead of the config's, and keep the one with the smallest
        residual (all are listed in :attr:`Calibration.laws`).

    Returns
    -------
    Calibration

    Raises
    ------
    UserError
        See :func:`check_calibration`; or the rod does not converge at the start parameters.

    Examples
    --------
    >>> from pipelines.calibrate.data import TipData
    >>> from pipelines.config import parse_config
    >>> from pipelines.sweep.solve import run_sweep
    >>> grid = {"Fe": {"values": [0.0, 2.0, 4.0]}, "Fc": {"values": [0.0, 5.0]}}
    >>> config = parse_config({"sweep": grid})
    >>> start = start_values(config)
    >>> stiffness = {k: start[k] for k in ("axial", "shear", "torsion")} | {"bending": 0.02}
    >>> truth = parse_config({"robot": {"stiffness": stiffness}, "sweep": grid})
    >>> ws = run_sweep(truth, show_progress=False).stack(case=("Fe", "Fc"))
    >>> data = TipData(ws.Fe.values, ws.Fc.values, {"ux": ws.ux.values, "uz": ws.uz.values},
    ...                "demo", "workspace")
    >>> result = calibrate(data, config, ["bending"])
    >>> round(result.values["bending"], 6), result.warnings
    (0.02, ())
    """
    check_calibration(config, data, names)
    start = time.perf_counter()
    candidates = []
    evaluations = 0
    for law in laws or [(config.robot.constitutive, config.robot.actuation)]:
        result, count = _fit_law(data, config, names, law)
        candidates.append(result)
        evaluations += count
    candidates.sort(key=lambda c: float(c.residual @ c.residual))
    best = candidates[0]
    table = tuple(
        {
            "constitutive": c.law[0],
            "actuation": c.law[1],
            "rms": rms(c.residual),
            "max_abs": float(np.abs(c.residual).max()),
            "tip_distance_rms": rms(c.tip_distance()),
            "tip_distance_max": float(c.tip_distance().max()),
            "parameters": dict(c.values),
            "converged": c.converged,
        }
        for c in candidates
    ) if laws else ()
    return dataclasses.replace(
        best, evaluations=evaluations, wall_time=time.perf_counter() - start, laws=table
    )
