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
from pipelines.predict.solve import marker_table, predict_rows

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
    """The result: fitted values with intervals, residuals, held-out errors, and what a
    prediction interval needs (``params``, ``covariance`` of theta, ``sigma`` the residual
    scatter of one coordinate, m, ``dof``)."""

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
        found = predict_rows(self.parameters.config_at(theta), self.rows)
        if not found.converged.all():
            return np.full(self.observed.size, 1.0)  # far from any data: the step is refused
        return found.positions[self.measured] - self.observed


def _errors(difference: np.ndarray, measured: np.ndarray, names: list[str],
            length: float) -> dict[str, Any]:
    """Per marker: RMS over the rows of the distance between prediction and measurement
    (``difference`` (rows, markers, 3) over the ``measured`` coordinates; NaN where a row's
    prediction is), m and per cent of the robot's length."""
    squared = np.sum(np.where(measured, difference, 0.0) ** 2, axis=2)
    out = {}
    for j, name in enumerate(names):
        rms = float(np.sqrt(np.mean(squared[:, j])))
        out[name] = {"rms": rms, "percent_of_length": 100.0 * rms / length}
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
        # steps scaled to 10 % of a factor and 1 mm of offset: the first trust region is
        # that (a Jacobian-scaled one jumps the factors of the tentacle example to a far
        # minimum of 18 times the cost)
        scale = np.concatenate([np.full(p.size, 0.1 if p.logarithmic else 1e-3)
                                for p in parameters.parameters])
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
        if p_.logarithmic:
            values[p_.name] = float(math.exp(theta[0]))
            intervals[p_.name] = [float(math.exp(theta[0] - half[0])),
                                  float(math.exp(theta[0] + half[0]))]
        else:
            values[p_.name] = [float(v) for v in theta]
            intervals[p_.name] = [[float(v - h), float(v + h)] for v, h in zip(theta, half,
                                                                                strict=True)]
    names, _, _ = marker_table(config)
    length = config.robot.total_length()
    # the fitted rows' differences are the fit's last residuals, not another solve
    fitted = np.zeros(model.measured.shape)
    fitted[model.measured] = fit.fun
    per_marker = _errors(fitted, model.measured, names, length)
    holdout = None
    if not data.fitted.all():
        held = ~data.fitted
        rows, observed = data.subset(held), data.observed[held]
        measured = np.isfinite(observed)

        def errors(predicted: np.ndarray) -> dict[str, Any]:
            return _errors(predicted - observed, measured, names, length)

        holdout = {
            "rows": int(held.sum()),
            "calibrated": errors(predict_rows(calibrated, rows).positions),
            "uncalibrated": errors(predict_rows(config, rows).positions),
            "linear_map": errors(_linear_map(data)[held]),
        }
    return RowCalibration(
        params=text, covariance=covariance, sigma=math.sqrt(sigma2), dof=dof,
        values=values, intervals=intervals, overlay=parameters.overlay_at(fit.x, digits=DIGITS),
        residual_rms=float(np.sqrt(np.mean(fit.fun**2))), per_marker_rms=per_marker,
        holdout=holdout, rows=int(data.fitted.sum()), evaluations=model.evaluations,
        converged=bool(fit.success), message=str(fit.message),
        wall_time=time.perf_counter() - started,
    )
