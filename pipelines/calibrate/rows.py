"""Calibration on a robot's own data: rows of actuator values and measured markers.

The model is :func:`pipelines.predict.solve.predict_rows` (each row from the unloaded robot by
the loading protocol) on the config with the fitted parameters laid over it
(:mod:`pipelines.predict.parameters`: stiffness factors of every module or of one, the weight,
the chamber moment's gain, the clamp's place in the data's frame).

Least squares (trust-region reflective, ``scipy.optimize.least_squares``) in the logarithms of
the factors and in the offset, from the config's values; the Jacobian by forward differences
(each a solve of every row). The 95 % intervals are Wald's, ``t(0.975, n - p)`` standard
errors from ``sigma^2 (J^T J)^-1`` with ``sigma^2`` the residual variance, in the logarithm for
a factor. ``--holdout COLUMN=LO:HI`` leaves out the rows whose COLUMN lies in LO..HI; they are
predicted by the calibrated rod, by the uncalibrated one and by an affine least-squares map
from the inputs (Fe and the actuators, SI) to the measured coordinates fitted on the same rows.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import optimize, stats

from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.execution.executor import check_stop, graceful_interrupts
from pipelines.execution.progress import ProgressLine
from pipelines.files.table import table_number
from pipelines.predict.parameters import RobotParameters
from pipelines.predict.rows import Rows
from pipelines.predict.solve import Prediction, marker_table, predict_rows

__all__ = ["RowCalibration", "RowData", "calibrate_rows", "parse_holdout", "row_data"]

#: Confidence of the intervals.
LEVEL = 0.95
#: Forward-difference step of the Jacobian, relative (of a log factor or an offset in m, at
#: least this absolute): the markers move ~1e-7 m, far above the rows' convergence.
DIFF_STEP = 1e-6
#: Significant digits of the calibrated values written into the config (1e-10 relative
#: moves a marker by ~1e-11 m).
DIGITS = 10


@dataclass(frozen=True)
class RowData:
    """Rows with measured marker coordinates, split into the fitted and the held-out ones.

    Attributes
    ----------
    rows : Rows
        All rows (inputs in SI).
    observed : ndarray (m, markers, 3)
        Measured coordinates, m; NaN where the data have no column for one.
    fitted : ndarray (m,) of bool
        The rows the calibration uses; the others are held out.
    """

    rows: Rows
    observed: np.ndarray
    fitted: np.ndarray

    def subset(self, mask: np.ndarray) -> Rows:
        """The rows where ``mask`` holds."""
        index = np.flatnonzero(mask)
        return Rows(self.rows.values[index], self.rows.header,
                    [self.rows.cells[k] for k in index], self.rows.source)


def parse_holdout(text: str | None) -> tuple[str, float, float] | None:
    """``--holdout COLUMN=LO:HI`` as ``(column, lo, hi)``.

    Examples
    --------
    >>> parse_holdout("hold=9:22")
    ('hold', 9.0, 22.0)
    """
    if text is None:
        return None
    name, _, bounds = text.partition("=")
    lo, _, hi = bounds.partition(":")
    try:
        low, high = float(lo), float(hi)
    except ValueError:
        low = high = math.nan
    if not name.strip() or not (math.isfinite(low) and math.isfinite(high) and low <= high):
        raise UserError("--holdout", text, "COLUMN=LO:HI, a numeric column and LO <= HI")
    return name.strip(), low, high


def row_data(rows: Rows, config: Config, holdout: tuple[str, float, float] | None) -> RowData:
    """The measured markers of ``rows`` (columns ``<marker>_x/_y/_z``) and the split.

    Raises
    ------
    UserError
        No measured marker column, a cell of one that is not a finite number, a holdout
        column that the data do not have or that is not numeric, no row left to fit.
    """
    names, _, _ = marker_table(config)
    header = rows.header
    observed = np.full((len(rows.cells), len(names), 3), np.nan)
    found = 0
    for j, name in enumerate(names):
        for a, axis in enumerate("xyz"):
            column = f"{name}_{axis}"
            if column not in header:
                continue
            found += 1
            for k, cells in enumerate(rows.cells):
                observed[k, j, a] = table_number(rows.source, k + 2, column,
                                                 cells[header.index(column)])
    if not found:
        wanted = ", ".join(f"{n}_x" for n in names)
        raise UserError("DATA", f"columns {header}", f"measured markers ({wanted}, ... in m)")
    fitted = np.ones(len(rows.cells), dtype=bool)
    if holdout is not None:
        column, low, high = holdout
        if column not in header:
            raise UserError("--holdout", column, f"a column of the data ({', '.join(header)})")
        values = np.array([table_number(rows.source, k + 2, column, c[header.index(column)])
                           for k, c in enumerate(rows.cells)])
        fitted = ~((values >= low) & (values <= high))
    if not fitted.any():
        raise UserError("--holdout", holdout, "a range that leaves rows to calibrate on")
    return RowData(rows, observed, fitted)


@dataclass(frozen=True)
class RowCalibration:
    """The result: fitted values with intervals, residuals, held-out errors, each model's
    markers at every row (``models``: ``calibrated``, ``uncalibrated``, ``linear_map``, each
    (rows, markers, 3) m, NaN where a row did not converge), the ``fitted`` rows, and what a
    prediction interval needs (``params``, ``covariance`` of theta, ``sigma`` the residual
    scatter of one coordinate, m, ``dof``); ``prediction``: the calibrated rod's
    :class:`pipelines.predict.solve.Prediction` at every row."""

    params: str
    covariance: np.ndarray
    sigma: float
    dof: int
    values: dict[str, Any]
    intervals: dict[str, Any]
    overlay: dict[str, Any]
    residual_rms: float
    per_marker_rms: dict[str, float]
    holdout: dict[str, Any] | None
    models: dict[str, np.ndarray]
    fitted: np.ndarray
    prediction: Prediction
    rows: int
    evaluations: int
    converged: bool
    message: str
    wall_time: float


class _RowModel:
    """The robot with the parameters of theta laid over it (:class:`RobotParameters`), at
    the fitted rows: the residuals (m) of the measured coordinates."""

    def __init__(self, data: RowData, parameters: RobotParameters, line: ProgressLine) -> None:
        self.parameters, self.line = parameters, line
        self.rows = data.subset(data.fitted)
        observed = data.observed[data.fitted]
        self.measured = np.isfinite(observed)
        self.observed = observed[self.measured]
        self.evaluations = 0

    def residual(self, theta: np.ndarray) -> np.ndarray:
        check_stop()  # Ctrl-C or SIGTERM stops between two solves of the rows
        self.evaluations += 1
        self.line.update(self.evaluations, f"solve {self.evaluations} of the rows")
        try:
            found = predict_rows(self.parameters.config_at(theta), self.rows)
        except UserError:  # a step to parameters no robot has (a marker beyond its end)
            return np.full(self.observed.size, 1.0)
        if not found.converged.all():
            return np.full(self.observed.size, 1.0)  # far from any data: the step is refused
        return found.positions[self.measured] - self.observed


def _errors(difference: np.ndarray, measured: np.ndarray, names: list[str],
            length: float) -> dict[str, Any]:
    """Per marker: RMS over the rows of the distance between prediction and measurement
    (``difference`` (rows, markers, 3) over the ``measured`` coordinates), m and per cent of
    the robot's length, over the rows the model gave a value at (not NaN); ``missing`` counts
    the others, and the RMS is None when there is none."""
    squared = np.sum(np.where(measured, difference, 0.0) ** 2, axis=2)
    out = {}
    for j, name in enumerate(names):
        valued = squared[np.isfinite(squared[:, j]), j]
        rms = float(np.sqrt(np.mean(valued))) if valued.size else None
        out[name] = {"rms": rms, "percent_of_length": None if rms is None else 100.0 * rms / length,
                     "missing": int(squared.shape[0] - valued.size)}
    return out


def _linear_map(data: RowData) -> np.ndarray:
    """An affine least-squares map from the inputs (Fe, actuators; SI) to the measured
    coordinates, fitted on the fitted rows; its predictions at every row (m, markers, 3)."""
    inputs = np.column_stack([np.ones(len(data.rows.values)), data.rows.values])
    flat = data.observed.reshape(len(inputs), -1)
    predicted = np.full_like(flat, np.nan)
    for column in range(flat.shape[1]):
        if np.isfinite(flat[:, column]).all():
            coefficients, *_ = np.linalg.lstsq(inputs[data.fitted], flat[data.fitted, column],
                                               rcond=None)
            predicted[:, column] = inputs @ coefficients
    return predicted.reshape(data.observed.shape)


def calibrate_rows(config: Config, data: RowData, text: str) -> RowCalibration:
    """Fit the parameters ``text`` (``--params``) of the robot of ``config`` to ``data``.

    Raises
    ------
    UserError
        Bad parameters, fewer measured values than parameters, a start at which a row does
        not converge.
    KeyboardInterrupt
        Ctrl-C or SIGTERM, between two solves of the rows (nothing of the fit is kept: it
        takes seconds to a minute).
    """
    parameters = RobotParameters(config, text)
    size = parameters.size
    started = time.perf_counter()
    with graceful_interrupts(), ProgressLine("calibrate") as line:
        model = _RowModel(data, parameters, line)
        if model.observed.size <= size:
            raise UserError("DATA", f"{model.observed.size} measured values",
                            f"more than the {size} fitted values ({text})")
        theta0 = parameters.start()
        if np.all(model.residual(theta0) == 1.0):
            raise UserError("CONFIG", "the start", "a robot that converges at every row")
        # steps scaled to each parameter's scale (10 % of a factor, 1 mm of offset, a
        # degree): the first trust region is that (a Jacobian-scaled one jumps the factors
        # of the tentacle example to a far minimum of 18 times the cost)
        scale = np.concatenate([np.full(p.size, p.scale) for p in parameters.parameters])
        fit = optimize.least_squares(model.residual, theta0, method="trf", x_scale=scale,
                                     diff_step=DIFF_STEP, xtol=1e-10, ftol=1e-12, gtol=1e-12,
                                     max_nfev=200)
    calibrated = parameters.config_at(fit.x)
    n, p = fit.fun.size, size
    dof = n - p
    sigma2 = float(fit.fun @ fit.fun) / dof
    covariance = sigma2 * np.linalg.pinv(fit.jac.T @ fit.jac)
    t = float(stats.t.ppf(0.5 + LEVEL / 2.0, dof))
    spread = t * np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    values, intervals = {}, {}
    for p_, index in zip(parameters.parameters, parameters.indices(), strict=True):
        theta, half = fit.x[index], spread[index]
        values[p_.name] = parameters.value(p_, theta)
        bounds = [parameters.value(p_, theta - half), parameters.value(p_, theta + half)]
        intervals[p_.name] = (bounds if p_.size == 1 else
                              [list(pair) for pair in zip(*bounds, strict=True)])
    names, _, _ = marker_table(config)
    length = config.robot.total_length()
    measured = np.isfinite(data.observed)
    prediction = predict_rows(calibrated, data.rows)
    models = {"calibrated": prediction.positions,
              "uncalibrated": predict_rows(config, data.rows).positions,
              "linear_map": _linear_map(data)}

    def errors(model: str, mask: np.ndarray) -> dict[str, Any]:
        return _errors(models[model][mask] - data.observed[mask], measured[mask], names, length)

    holdout = None
    if not data.fitted.all():
        holdout = {"rows": int((~data.fitted).sum()),
                   **{model: errors(model, ~data.fitted) for model in models}}
    return RowCalibration(
        params=text, covariance=covariance, sigma=math.sqrt(sigma2), dof=dof,
        values=values, intervals=intervals, overlay=parameters.overlay_at(fit.x, digits=DIGITS),
        residual_rms=float(np.sqrt(np.mean(fit.fun**2))),
        per_marker_rms=errors("calibrated", data.fitted), models=models, fitted=data.fitted,
        prediction=prediction,
        holdout=holdout, rows=int(data.fitted.sum()), evaluations=model.evaluations,
        converged=bool(fit.success), message=str(fit.message),
        wall_time=time.perf_counter() - started,
    )
