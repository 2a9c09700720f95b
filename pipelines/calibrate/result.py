"""A calibration's result: the fitted rod, its uncertainty and identifiability, the residuals,
and its warnings in words."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pipelines.calibrate.data import TipData
from pipelines.calibrate.parameters import PARAMETERS
from pipelines.config import Config
from rodsim import min_chamber_offset

#: A 95 % interval wider than this factor either way: weakly determined.
WEAK_FACTOR = 2.0
#: Correlations beyond this (in absolute value) are named.
CORRELATED = 0.99
#: A moment arm within this fraction of the smallest the tubes allow is at that limit.
ARM_MARGIN = 0.01
#: Confidence level of the intervals.
LEVEL = 0.95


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


def warnings_of(result: Calibration) -> tuple[str, ...]:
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


def rms(values: np.ndarray) -> float:
    """Root mean square of ``values`` (in their units).

    Examples
    --------
    >>> rms(np.array([3.0, -3.0]))
    3.0
    """
    return float(np.sqrt(np.mean(values**2)))
