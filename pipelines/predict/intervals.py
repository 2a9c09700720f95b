"""95 % prediction intervals of a new measurement of each marker coordinate, for a robot
calibrated on rows (:mod:`pipelines.calibrate.rows`).

The variance of a new measurement of a coordinate is the calibration's parameter uncertainty
carried to it, ``g^T C g`` (``C`` the covariance of theta, ``g`` the coordinate's gradient in
theta by forward differences, one solve of the rows per parameter), plus the residual scatter
``sigma^2`` the calibration measured; the interval is ``+- t(0.975, dof)`` of its root (the
calibration's degrees of freedom). It holds for the calibrated robot only: the config must be
the ``calibrated.toml`` the calibration wrote (checked by its key).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.files.keys import stage_key
from pipelines.predict.parameters import RobotParameters
from pipelines.predict.rows import Rows
from pipelines.predict.solve import predict_rows

__all__ = ["CALIBRATION", "calibration_beside", "prediction_bands"]

#: The calibration file a calibrated.toml is written beside.
CALIBRATION = "calibration.json"
#: Forward-difference step of the gradient in theta (a log factor, or metres of offset): a
#: marker moves ~1e-9 m, 1000 times its convergence.
STEP = 1e-6
#: Confidence of the intervals.
LEVEL = 0.95


def calibration_beside(config_path: Path, config: Config) -> dict[str, Any] | None:
    """The prediction part of the ``calibration.json`` beside ``config_path`` when that file
    is a calibration on rows of exactly this robot; else None.

    Raises
    ------
    UserError
        A calibration.json beside it of rows whose robot is another (the config was edited).
    """
    path = Path(config_path).parent / CALIBRATION
    try:
        content = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(content, dict) or content.get("kind") != "rows":
        return None
    prediction = content.get("prediction") or {}
    if prediction.get("config_key") != stage_key("predict", config):
        raise UserError("CONFIG", str(config_path), f"the robot {path} was calibrated to (its "
                        "robot, load or solver differ): no prediction interval would hold")
    return prediction


def prediction_bands(config: Config, rows: Rows, prediction: dict[str, Any],
                     centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(low, high)`` (rows, markers, 3), m: the 95 % interval of a new measurement around
    the prediction ``centre`` of ``rows`` on the calibrated robot ``config``."""
    parameters = RobotParameters(config, prediction["params"])
    theta = parameters.start()
    gradient = np.empty((*centre.shape, parameters.size))
    for k in range(parameters.size):
        moved = theta.copy()
        moved[k] += STEP
        gradient[..., k] = (predict_rows(parameters.config_at(moved), rows).positions
                            - centre) / STEP
    covariance = np.array(prediction["covariance"], dtype=float)
    spread = np.einsum("...i,ij,...j->...", gradient, covariance, gradient)
    half = float(stats.t.ppf(0.5 + LEVEL / 2.0, prediction["dof"])) * np.sqrt(
        spread + prediction["sigma"] ** 2)
    return centre - half, centre + half
