"""The robots ``[uncertainty]`` stands for: quasi-random draws of its inputs, each a config.

A calibration (``from``) gives a normal distribution of its fitted quantities where the fit
determined them: for a calibration on tip data, of the logarithms of its parameters (their
standard errors and correlations in calibration.json), for one on data rows, of its theta
(:mod:`pipelines.predict.parameters`: log factors, offsets; its covariance). Each given key
has its own distribution. The draws are scrambled Sobol points of all the inputs at once
(``seed``), through the normal's inverse CDF and a Cholesky factor for the correlated ones.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats
from scipy.stats import qmc

from pipelines.config import Config
from pipelines.config.schema import dotted, set_dotted, validated
from pipelines.config.uncertainty import Distribution
from pipelines.errors import UserError
from pipelines.files.keys import stage_key
from pipelines.predict.parameters import RobotParameters

__all__ = ["Draw", "draw"]

#: Relative difference allowed between the config's value of a calibrated key and the
#: calibration's (calibrated.toml writes 7 or 10 significant digits).
SAME_VALUE = 1e-6


@dataclass(frozen=True)
class Draw:
    """The drawn robots.

    Attributes
    ----------
    labels : list of str
        What each column of ``values`` is: a dotted config key, or a rows calibration's
        parameter (``theta`` component).
    values : ndarray (samples, inputs)
        The drawn values (for a rows calibration's theta: log factors, m, rad).
    configs : list of Config
        Each sample's robot, its tips alone kept (``[sweep] centerline = false``).
    fixed : list of str
        A calibration's parameters it did not determine: kept at their values.
    """

    labels: list[str]
    values: np.ndarray
    configs: list[Config]
    fixed: list[str]


def _calibration(path: str) -> dict[str, Any]:
    try:
        content = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise UserError("uncertainty.from", path,
                        f"a readable calibration.json ({error})") from None
    if not isinstance(content, dict) or "parameters" not in content:
        raise UserError("uncertainty.from", path, "a calibration.json of softreach calibrate")
    return content


def _tip_calibration(config: Config, content: dict[str, Any], path: str
                     ) -> tuple[list[str], np.ndarray, np.ndarray, list[str]]:
    """Keys, mean and covariance of ln(values) of a calibration on tip data, and the keys it
    did not determine; refused unless ``config`` holds its values (its calibrated.toml)."""
    data = config.model_dump()
    names = content["correlation"]["parameters"]
    matrix = content["correlation"]["matrix"]
    keys, means, errors, rows, fixed = [], [], [], [], []
    for i, name in enumerate(names):
        entry = content["parameters"][name]
        key, value = entry["config_key"], float(entry["config_value"])
        here = dotted(data, key)
        if not isinstance(here, int | float) or not math.isclose(float(here), value,
                                                                 rel_tol=SAME_VALUE):
            raise UserError("uncertainty.from", path, f"the config of that calibration (its "
                            f"calibrated.toml): {key} is {here} here, {value} there")
        if entry.get("log_standard_error") is None:
            fixed.append(key)
            continue
        keys.append(key)
        means.append(math.log(value))
        errors.append(float(entry["log_standard_error"]))
        rows.append(i)
    correlation = np.array([[matrix[i][j] for j in rows] for i in rows], dtype=float)
    errors = np.array(errors)
    return keys, np.array(means), correlation * np.outer(errors, errors), fixed


def _factor(covariance: np.ndarray) -> np.ndarray:
    """A factor ``L`` with ``L L^T = covariance`` (symmetric square root: the covariance of a
    calibration is positive semi-definite, its null directions drawn as zero)."""
    values, vectors = np.linalg.eigh(0.5 * (covariance + covariance.T))
    return vectors * np.sqrt(np.clip(values, 0.0, None))


def _ppf(distribution: Distribution, u: np.ndarray) -> np.ndarray:
    """The values at quantiles ``u`` of a given distribution."""
    if distribution.normal is not None:
        mean, sd = distribution.normal
        return mean + sd * stats.norm.ppf(u)
    if distribution.uniform is not None:
        low, high = distribution.uniform
        return low + (high - low) * u
    median, factor = distribution.lognormal
    return median * factor ** stats.norm.ppf(u)


def draw(config: Config) -> Draw:
    """The ``[uncertainty]`` samples of ``config`` (see the module notes).

    Raises
    ------
    UserError
        An unreadable calibration, a config that is not the calibration's, a drawn value
        that gives no valid config (e.g. a normal distribution of a positive quantity).
    """
    spec = config.uncertainty
    given = spec.inputs()
    rows_kind, keys, mean, covariance, fixed, parameters = False, [], np.zeros(0), None, [], None
    if spec.source is not None:
        content = _calibration(spec.source)
        if content.get("kind") == "rows":
            prediction = content.get("prediction") or {}
            if prediction.get("config_key") != stage_key("predict", config):
                raise UserError("uncertainty.from", spec.source, "the config of that "
                                "calibration (its calibrated.toml, unedited)")
            rows_kind = True
            parameters = RobotParameters(config, prediction["params"])
            keys = [f"{p.name}[{k}]" if p.size > 1 else p.name
                    for p in parameters.parameters for k in range(p.size)]
            mean, covariance = parameters.start(), np.array(prediction["covariance"], dtype=float)
        else:
            keys, mean, covariance, fixed = _tip_calibration(config, content, spec.source)
    calibrated = len(keys)
    points = qmc.Sobol(calibrated + len(given), scramble=True, seed=spec.seed).random(spec.samples)
    columns = []
    if calibrated:
        columns.append(mean + stats.norm.ppf(points[:, :calibrated]) @ _factor(covariance).T)
    columns += [_ppf(d, points[:, calibrated + k])[:, None] for k, d in enumerate(given.values())]
    values = np.hstack(columns)
    configs = []
    for sample in values:
        base = parameters.config_at(sample[:calibrated]) if rows_kind else config
        data = json.loads(base.to_json())
        data["uncertainty"] = None
        data["sweep"]["centerline"] = False
        if not rows_kind:
            for key, value in zip(keys, sample[:calibrated], strict=True):
                set_dotted(data, key, math.exp(float(value)))
        for key, value in zip(given, sample[calibrated:], strict=True):
            set_dotted(data, key, float(value))
        try:
            configs.append(validated(data))
        except UserError as error:
            raise UserError("uncertainty", f"a drawn robot ({error})",
                            "distributions whose draws give valid configs (lognormal for a "
                            "positive quantity)") from None
    return Draw([*keys, *given], values, configs, fixed)
