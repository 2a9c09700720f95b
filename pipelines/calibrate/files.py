"""The files of ``softreach calibrate``: ``calibration.json``, ``residuals.csv``,
``calibrated.toml`` and, for a polynomial source, ``coefficients_comparison.csv`` (schemas in
docs/CONTRACTS.md); computed by :mod:`pipelines.calibrate.fit`.

Public API (stable)
-------------------
``calibration_texts(result, *, config_data, command) -> dict[str, str]``,
``calibration_json(result, *, command) -> dict``, ``polynomial_comparison(result)``,
``summary_lines(result) -> list[str]``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import tomllib
from typing import Any

import numpy as np

from pipelines.calibrate.data import tip_data_json
from pipelines.calibrate.identifiability import ENTANGLED
from pipelines.calibrate.least_squares import RANK_RTOL, UNSEEN_RTOL
from pipelines.calibrate.parameters import PARAMETERS
from pipelines.calibrate.result import CORRELATED, LEVEL, WEAK_FACTOR, Calibration, rms
from pipelines.config import overlay, parse_config
from pipelines.files.keys import stage_key
from pipelines.files.names import (
    CALIBRATED,
    CALIBRATION,
    CALIBRATION_ROWS,
    COEFFICIENTS_COMPARISON,
    RESIDUALS,
)
from pipelines.files.toml import toml_text
from pipelines.fit.surrogate import Scaling, fit_polynomial, term_exponents, term_names
from pipelines.version import __version__

__all__ = [
    "COMPARISON_FILE",
    "CONFIG_FILE",
    "RESIDUAL_FILE",
    "RESULT_FILE",
    "calibration_json",
    "calibration_texts",
    "polynomial_comparison",
    "summary_lines",
]

#: File names in the output folder.
RESULT_FILE, RESIDUAL_FILE, CONFIG_FILE = CALIBRATION, RESIDUALS, CALIBRATED
COMPARISON_FILE = COEFFICIENTS_COMPARISON


def _bounds(interval: tuple[float, float] | None) -> list[float | None] | None:
    """An interval for JSON: None for a side the data do not bound (0 or inf)."""
    if interval is None:
        return None
    low, high = interval
    return [low if low > 0.0 else None, high if math.isfinite(high) else None]


def _parameters_json(result: Calibration) -> dict[str, Any]:
    out = {}
    for k, name in enumerate(result.names):
        variance = result.log_covariance[k, k]
        config_value: float = result.values[name]
        if name == "actuation_gain":
            config_value = result.overlay["robot"]["chambers"]["offset"]
        out[name] = {
            "value": result.values[name],
            "units": PARAMETERS[name].units,
            "description": PARAMETERS[name].description,
            "start": result.start[name],
            "determined": result.determined[k],
            "ci95": _bounds(result.interval(name)),
            "ci95_wald": _bounds(result.wald_interval(name)),
            "log_standard_error": None if not np.isfinite(variance) else math.sqrt(variance),
            "ran_off": name in result.ran_off,
            "config_key": PARAMETERS[name].key,
            "config_value": config_value,
        }
    return out


def _matrix(values: np.ndarray) -> list[list[float | None]]:
    return [[float(v) if np.isfinite(v) else None for v in row] for row in values]


def _residual_json(result: Calibration) -> dict[str, Any]:
    per_quantity = {}
    for quantity in result.data.observed:
        part = result.residual[result.quantities == quantity]
        per_quantity[quantity] = {"rms": rms(part), "max_abs": float(np.abs(part).max())}
    distance = result.tip_distance()
    return {
        "units": "m",
        "rms": rms(result.residual),
        "max_abs": float(np.abs(result.residual).max()),
        "sigma": result.sigma if math.isfinite(result.sigma) else None,
        "dof": result.dof,
        "start_rms": rms(result.start_residual),
        "start_max_abs": float(np.abs(result.start_residual).max()),
        "per_quantity": per_quantity,
        "tip_distance": {"rms": rms(distance), "max": float(distance.max())},
        "file": RESIDUAL_FILE,
    }


def calibration_json(result: Calibration, *, command: str) -> dict[str, Any]:
    """The content of ``calibration.json`` (schema in docs/CONTRACTS.md)."""
    pairs = [
        [a, result.names[j], float(r)]
        for i, a in enumerate(result.names)
        for j, r in enumerate(result.correlation()[i])
        if j > i and np.isfinite(r) and abs(r) > CORRELATED
    ]
    return {
        "softreach_version": __version__,
        "command": command,
        "data": tip_data_json(result.data),
        "model": {
            "constitutive": result.law[0],
            "actuation": result.law[1],
            "elements": result.config.robot.elements,
            "solver_method": result.config.solver.method,
            "config_file": CONFIG_FILE,
        },
        "parameters": _parameters_json(result),
        "correlation": {"parameters": list(result.names), "matrix": _matrix(result.correlation())},
        "residuals": _residual_json(result),
        "identifiability": {
            "all_determined": all(result.determined),
            "singular_values": list(result.singular_values),
            "collinearity_index": result.collinearity_index,
            "not_separated": [dict(d) for d in result.not_separated],
            "ran_off": list(result.ran_off),
            "weakly_determined": result.weakly_determined(),
            "correlated_pairs": pairs,
            "thresholds": {
                "unseen_rtol": UNSEEN_RTOL, "rank_rtol": RANK_RTOL, "entangled": ENTANGLED,
                "weak_factor": WEAK_FACTOR, "correlated": CORRELATED,
            },
            "warnings": list(result.warnings),
        },
        "laws": list(result.laws),
        "polynomial_comparison": polynomial_comparison(result),
        "fit": {
            "method": "Levenberg-Marquardt in log-parameters; the exact Jacobian (the tips' "
            "sensitivities at the sweep's states, rodsim.sensitivities) with Broyden updates",
            "intervals": f"{LEVEL:.0%} profile likelihood: where the sum of squares, "
            "minimised over the other parameters, rises by t^2 s^2 (Student t, dof degrees of "
            "freedom); ci95_wald: value exp(+-t se) from the Jacobian and the residual variance",
            "iterations": result.iterations,
            "sweeps": result.evaluations,
            "wall_time": result.wall_time,
            "converged": result.converged,
            "message": result.message,
        },
    }


def _config_header(result: Calibration, command: str) -> str:
    lines = [
        f"# Calibrated by softreach {__version__}:",
        f"#   {command}",
        f"# Data: {result.data.source} ({result.data.points} cases; "
        f"{', '.join(result.data.observed)}). Law: {result.law[0]} / {result.law[1]}.",
        f"# Residual rms {rms(result.residual) * 1e3:.4g} mm, max "
        f"{np.abs(result.residual).max() * 1e3:.4g} mm; tip distance rms "
        f"{rms(result.tip_distance()) * 1e3:.4g} mm, max {result.tip_distance().max() * 1e3:.4g}"
        " mm.",
    ]
    for name in result.names:
        interval = result.interval(name)
        where = "not determined" if interval is None else (
            f"95 % [{interval[0]:.5g}, {interval[1]:.5g}]"
        )
        units = "" if PARAMETERS[name].units == "1" else f" {PARAMETERS[name].units}"
        lines.append(f"#   {name} = {result.values[name]:.6g}{units} ({where})")
    if "actuation_gain" in result.names:
        lines.append("#   (actuation_gain scales [robot.chambers] offset, the moment arm)")
    lines.append("# Laid over the default config like any config file.")
    return "\n".join(lines) + "\n\n"


def polynomial_comparison(result: Calibration) -> dict[str, Any] | None:
    """For a polynomial source: the calibrated rod's own least-squares polynomial of the same
    order on the same grid, beside the source's coefficients (Eq. (14) order), and the rms and
    largest difference of the two polynomials over the grid [m]; None otherwise (or when the
    grid does not determine that order)."""
    polynomials = result.data.polynomials
    if not polynomials:
        return None
    order = next(k for k in range(13) if len(term_names(k)) == max(map(len, polynomials.values())))
    fe, fc = result.data.Fe, result.data.Fc
    if result.data.points <= len(term_names(order)):
        return None
    out: dict[str, Any] = {"order": order, "terms": term_names(order), "outputs": {}}
    for quantity, coefficients in polynomials.items():
        mine = result.quantities == quantity
        fit = fit_polynomial(
            fe, fc, result.model[mine], order,
            scaling_Fe=Scaling.from_values(fe), scaling_Fc=Scaling.from_values(fc),
        )
        difference = fit.surrogate(fe, fc) - (result.model[mine] - result.residual[mine])
        out["outputs"][quantity] = {
            "data": [float(c) for c in coefficients],
            "rod": [float(c) for c in fit.surrogate.monomial_coefficients()],
            "difference_rms": rms(difference),
            "difference_max_abs": float(np.abs(difference).max()),
        }
    return out


def _comparison_rows(comparison: dict[str, Any]) -> list[list[str]]:
    """:func:`polynomial_comparison` laid out like Tables 1-2: data and rod columns."""
    order = comparison["order"]
    header = ["coefficient", "term", "units"]
    columns = []
    for quantity, entry in comparison["outputs"].items():
        header += [f"data_{quantity}", f"rod_{quantity}"]
        columns += [entry["data"], entry["rod"]]
    rows = [header]
    for k, ((i, j), term) in enumerate(
        zip(term_exponents(order), term_names(order), strict=True)
    ):
        degree = i + j
        units = "m" if degree == 0 else "m/N" if degree == 1 else f"m/N^{degree}"
        rows.append(
            [f"c{k}", term, units] + [repr(float(c[k])) if k < len(c) else "" for c in columns]
        )
    return rows


def calibration_texts(
    result: Calibration, *, config_data: dict[str, Any], command: str
) -> dict[str, str]:
    """The files of a calibration by name, in the order they are written: ``calibrated.toml``,
    ``residuals.csv``, for a polynomial source ``coefficients_comparison.csv``, and
    ``calibration.json`` (``pipelines.stages`` writes them).

    ``config_data`` is the user's config mapping as written
    (:func:`pipelines.config.user_mapping`); the calibrated config is it with the calibrated
    keys laid over it, and is checked to give exactly :attr:`Calibration.config`.
    """
    text = _config_header(result, command) + toml_text(overlay(config_data, result.overlay))
    if parse_config(tomllib.loads(text)).to_json() != result.config.to_json():
        raise RuntimeError("the calibrated config file does not reproduce the calibrated rod")
    texts = {CONFIG_FILE: text, RESIDUAL_FILE: _residual_csv(result)}
    comparison = polynomial_comparison(result)
    if comparison is not None:
        table = io.StringIO()
        csv.writer(table, lineterminator="\n").writerows(_comparison_rows(comparison))
        texts[COMPARISON_FILE] = table.getvalue()
    content = calibration_json(result, command=command)
    texts[RESULT_FILE] = json.dumps(content, indent=2, allow_nan=False) + "\n"
    return texts


def _residual_csv(result: Calibration) -> str:
    """``residuals.csv``: one row per tip value (the residual map)."""
    table = io.StringIO()
    writer = csv.writer(table, lineterminator="\n")
    writer.writerow(["Fe", "Fc", "quantity", "data", "model", "residual"])
    points = result.data.points
    for k, quantity in enumerate(result.quantities):
        writer.writerow([
            repr(float(result.data.Fe[k % points])),
            repr(float(result.data.Fc[k % points])),
            quantity,
            repr(float(result.model[k] - result.residual[k])),
            repr(float(result.model[k])),
            repr(float(result.residual[k])),
        ])
    return table.getvalue()


def summary_lines(result: Calibration) -> list[str]:
    """What ``softreach calibrate`` prints: parameters, intervals, residuals, laws."""
    data = result.data
    lines = [
        f"calibrated {', '.join(result.names)} of the {result.law[0]}/{result.law[1]} rod to "
        f"{data.observations} tip values ({data.points} cases; {', '.join(data.observed)}) "
        f"from {data.source}: {result.iterations} iterations ({result.message}); "
        + (f"{len(result.laws)} laws: " if result.laws else "")
        + f"{result.evaluations} sweeps, {result.wall_time:.2f} s"
    ]
    for name in result.names:
        interval = result.interval(name)
        where = "not determined" if interval is None else (
            f"95 % [{interval[0]:.5g}, {interval[1]:.5g}]"
        )
        units = "" if PARAMETERS[name].units == "1" else PARAMETERS[name].units
        lines.append(
            f"  {name:15s} = {result.values[name]:<11.6g} {units:6s} {where}"
            f"  (start {result.start[name]:.6g})"
        )
    distance = result.tip_distance()
    lines.append(
        f"residual rms {rms(result.residual) * 1e3:.4g} mm, max "
        f"{np.abs(result.residual).max() * 1e3:.4g} mm (start rms "
        f"{rms(result.start_residual) * 1e3:.4g} mm); tip distance rms "
        f"{rms(distance) * 1e3:.4g} mm, max {distance.max() * 1e3:.4g} mm"
    )
    for row in result.laws:
        lines.append(
            f"  law {row['constitutive']}/{row['actuation']}: rms {row['rms'] * 1e3:.4g} mm, "
            f"tip distance rms {row['tip_distance_rms'] * 1e3:.4g} mm, max "
            f"{row['tip_distance_max'] * 1e3:.4g} mm"
        )
    return lines


def _without_none(value: Any) -> Any:
    """A mapping as TOML can hold it: keys whose value is None left out."""
    if isinstance(value, dict):
        return {k: _without_none(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [_without_none(v) for v in value]
    return value


def _rows_csv(result: Any, data: Any) -> str:
    """``rows.csv`` of a calibration on rows: each data row's cells as written, its ``set``,
    each model's markers where the data measure them (17 significant digits; empty: no value)
    and the calibrated rod's ``converged`` and ``stable``."""
    header = data.rows.header
    measured = [(j, a, f"{name}_{axis}") for j, name in enumerate(result.prediction.names)
                for a, axis in enumerate("xyz") if f"{name}_{axis}" in header]
    models = list(result.models)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([*header, "set", *(f"{c}_{m}" for _, _, c in measured for m in models),
                     "converged", "stable"])
    for k, cells in enumerate(data.rows.cells):
        values = [result.models[m][k, j, a] for j, a, _ in measured for m in models]
        writer.writerow([*cells, "fitted" if result.fitted[k] else "held_out",
                         *(f"{v:.17g}" if math.isfinite(v) else "" for v in values),
                         int(result.prediction.converged[k]), int(result.prediction.stable[k])])
    return buffer.getvalue()


def row_calibration_texts(result: Any, rows: Any, *, data: str, config_data: dict[str, Any],
                          command: str, robot_length: float) -> dict[str, str]:
    """``calibration.json``, ``calibrated.toml`` and ``rows.csv`` of a calibration on rows
    (:class:`pipelines.calibrate.rows.RowCalibration` of the
    :class:`pipelines.calibrate.rows.RowData` ``rows``; schemas in docs/CONTRACTS.md)."""
    content = {
        "kind": "rows",
        "command": command,
        "softreach_version": __version__,
        "data": data,
        "rows_fitted": result.rows,
        "robot_length": robot_length,
        "markers": list(result.prediction.names),
        "rows_file": CALIBRATION_ROWS,
        "parameters": {
            name: {"value": result.values[name], "interval_95": result.intervals[name]}
            for name in result.values
        },
        "residuals": {"rms": result.residual_rms, "per_marker": result.per_marker_rms},
        "holdout": result.holdout,
        "evaluations": result.evaluations,
        "converged": result.converged,
        "message": result.message,
        "wall_time": result.wall_time,
        "prediction": {"params": result.params, "covariance": _matrix(result.covariance),
                       "sigma": result.sigma, "dof": result.dof},
    }
    written = overlay(config_data, _without_none(result.overlay))  # modules: lists replace
    lines = [f"# Calibrated by softreach {__version__}:", f"#   {command}",
             f"# {result.rows} rows of {data}; residual rms {result.residual_rms * 1e3:.4g} mm."]
    for name, value in result.values.items():
        lines.append(f"#   {name} = {value} (95 % {result.intervals[name]})")
    header = "\n".join(lines) + "\n# Laid over the default config like any config file.\n\n"
    text = header + toml_text(written)
    # the robot these intervals are of, as the written file gives it (predict checks it)
    content["prediction"]["config_key"] = stage_key("predict", parse_config(tomllib.loads(text)))
    return {
        RESULT_FILE: json.dumps(content, indent=1, allow_nan=False) + "\n",
        CONFIG_FILE: text,
        CALIBRATION_ROWS: _rows_csv(result, rows),
    }
