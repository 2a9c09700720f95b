"""The calibration on the report: what ``softreach calibrate`` fitted, how well, and where.

Read from ``calibration.json`` and ``residuals.csv`` when the run folder holds them (schemas in
docs/CONTRACTS.md, section "calibration"): the parameters with their identified values and
95 % intervals, the data they were fitted to, the residual RMS and maximum (recomputed from
``residuals.csv`` beside the file's own numbers), a map of the residuals over (Fe, Fc), and one
card for the findings at the top of the page.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from reports.data import RunData
from reports.errors import ReportError
from reports.figures.axes import load_axes, signed_map
from reports.figures.style import COLOUR_MAPS, FONT, MM, new_figure
from reports.files import CALIBRATION, RESIDUALS
from reports.html import mm, num
from reports.page.findings import Finding

FIGURE = "calibration_residuals"
"""Name (and file stem) of the residual figure."""

AGREE_RTOL = 1e-9
"""Relative difference allowed between a residual statistic of calibration.json and the same
statistic recomputed from residuals.csv: the CSV holds every value with 17 digits (``repr``),
so only the order of summation differs."""

RESIDUAL_COLUMNS = ("Fe", "Fc", "quantity", "data", "model", "residual")
"""Header of residuals.csv."""

SYMBOLS = {"x": "x", "y": "y", "z": "z", "ux": "u_x", "uy": "u_y", "uz": "u_z"}
"""Axis symbol (TeX) of each tip quantity: positions x y z, displacements ux uy uz."""


@dataclass(frozen=True)
class Residuals:
    """The rows of ``residuals.csv``: one tip value each (N, N, -, m, m, m)."""

    Fe: np.ndarray
    Fc: np.ndarray
    quantity: np.ndarray
    data: np.ndarray
    model: np.ndarray
    residual: np.ndarray


def _json(run_dir: Path) -> dict[str, Any] | None:
    """``calibration.json`` of ``run_dir``, None when absent; ReportError when unreadable."""
    path = Path(run_dir) / CALIBRATION
    if not path.is_file():
        return None
    try:
        content = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReportError(str(path), "unreadable", f"a JSON file ({exc})") from exc
    if isinstance(content, dict) and content.get("kind") == "rows":
        return None  # a calibration on a robot's own rows: not a section of this page yet
    missing = [k for k in ("data", "model", "parameters", "residuals") if k not in content]
    if missing:
        raise ReportError(f"{path.name} keys", missing, f"the {CALIBRATION} schema")
    return content


def read_residuals(path: Path) -> Residuals:
    """Read ``residuals.csv``.

    Parameters
    ----------
    path : Path
        The file (columns :data:`RESIDUAL_COLUMNS`).

    Returns
    -------
    Residuals

    Raises
    ------
    ReportError
        If the file is unreadable or its columns are not those of the schema.
    """
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
        if not rows or tuple(rows[0]) != RESIDUAL_COLUMNS:
            raise ValueError(f"header {rows[0] if rows else []}")
        body = rows[1:]
        columns = list(zip(*body, strict=True)) if body else [()] * len(RESIDUAL_COLUMNS)

        def numbers(k: int) -> np.ndarray:
            return np.array([float(v) for v in columns[k]], dtype=float)

        return Residuals(
            numbers(0), numbers(1), np.array(columns[2], dtype=str), numbers(3), numbers(4),
            numbers(5),
        )
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ReportError(
            str(path), "unreadable", "a CSV with columns " + ", ".join(RESIDUAL_COLUMNS)
            + f" ({exc})"
        ) from exc


def _residual_path(run_dir: Path, content: dict[str, Any]) -> Path | None:
    """The residual file named in ``calibration.json`` (inside the run folder; ``residuals.csv``
    when it names none), if it exists."""
    name = str(content["residuals"].get("file") or RESIDUALS)
    path = Path(run_dir) / Path(name).name  # a bare file name: never outside the folder
    return path if path.is_file() else None


def has_residuals(data: RunData) -> bool:
    """Whether the run holds a calibration with residual rows to draw (:func:`residual_figure`).
    """
    content = _json(data.run_dir)
    path = None if content is None else _residual_path(data.run_dir, content)
    return path is not None and read_residuals(path).residual.size > 0


FIGURE_CAPTION = (
    "Residuals of the calibration (residuals.csv: the calibrated rod's tip minus the data, "
    "model − data) over (Fe, Fc) in mm, one map per tip quantity; contours labelled in mm, the "
    "bold one is zero; dots mark the data (coloured points where they are not a full grid)."
)
"""Caption of the residual figure on the page."""


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def _agrees(recomputed: float, stated: Any) -> bool:
    if not isinstance(stated, int | float) or not math.isfinite(recomputed):
        return False
    return math.isclose(recomputed, float(stated), rel_tol=AGREE_RTOL, abs_tol=0.0)


def _interval(bounds: Any) -> dict[str, float | None] | None:
    """``[lo|null, hi|null]`` as ``{"low", "high"}`` (None: that side is unbounded)."""
    if not isinstance(bounds, list) or len(bounds) != 2:
        return None
    return {"low": bounds[0], "high": bounds[1]}


def _units_text(units: str) -> str:
    """Units as the page writes them: ``N m^2`` as ``N m²``, the dimensionless ``1`` as ``—``."""
    return "—" if units in ("", "1") else units.replace("^2", "²").replace("^3", "³")


def _source_text(source: dict[str, Any]) -> str:
    """Where the data came from, in words."""
    if source.get("kind") == "study":
        return "the study's polynomials (Tables 1–2) on the [sweep] grid"
    return f"{source.get('source', '?')} ({source.get('kind', '?')} data)"


def _parameters(content: dict[str, Any]) -> list[dict[str, Any]]:
    rows = []
    for name, p in content["parameters"].items():
        se = p.get("log_standard_error")
        rows.append(
            {
                "name": name,
                "description": p.get("description", ""),
                "value": p.get("value"),
                "units": p.get("units", ""),
                "units_text": _units_text(str(p.get("units", ""))),
                "start": p.get("start"),
                "ci95": _interval(p.get("ci95")),
                "ci95_wald": _interval(p.get("ci95_wald")),
                # se of ln(value): the relative standard error of the value, to first order
                "relative_se": None if se is None else float(se),
                "determined": bool(p.get("determined")),
                "ran_off": bool(p.get("ran_off")),
                "config_key": p.get("config_key", ""),
                "config_value": p.get("config_value"),
            }
        )
    return rows


def section(data: RunData) -> dict[str, Any] | None:
    """Everything the calibration section shows, None when the run has no calibration.json.

    Parameters
    ----------
    data : RunData
        The loaded run (only its folder is used).

    Returns
    -------
    dict or None
        Template variables of ``calibration.html``: the data source, the model, the
        parameters (value, 95 % intervals, relative standard error), the residual statistics
        of calibration.json with the same recomputed from residuals.csv, identifiability,
        the laws compared, the polynomial comparison and the fit's own report.

    Raises
    ------
    ReportError
        If calibration.json or residuals.csv exists but cannot be read.
    """
    content = _json(data.run_dir)
    if content is None:
        return None
    res = content["residuals"]
    source = content["data"]
    path = _residual_path(data.run_dir, content)
    table = read_residuals(path) if path is not None else None
    per_quantity = _per_quantity(res, table)
    recomputed = None if path is None or table is None else _recomputed(res, path, table)
    ident = content.get("identifiability") or {}
    comparison = content.get("polynomial_comparison")
    model = content["model"]
    return {
        "command": content.get("command", ""),
        "version": content.get("softreach_version", ""),
        "source": source.get("source", ""),
        "kind": source.get("kind", ""),
        "source_text": _source_text(source),
        "points": source.get("points"),
        "observations": source.get("observations"),
        "quantities": list(source.get("quantities") or []),
        "skipped": source.get("skipped", 0),
        "Fe_range": source.get("Fe_range"),
        "Fc_range": source.get("Fc_range"),
        "law": f"{model.get('constitutive', '?')} / {model.get('actuation', '?')}",
        "elements": model.get("elements"),
        "solver_method": model.get("solver_method", ""),
        "config_file": model.get("config_file", ""),
        "parameters": _parameters(content),
        "residuals": {
            "rms": res.get("rms"),
            "max_abs": res.get("max_abs"),
            "sigma": res.get("sigma"),
            "dof": res.get("dof"),
            "start_rms": res.get("start_rms"),
            "start_max_abs": res.get("start_max_abs"),
            "tip_distance": res.get("tip_distance") or {},
            "per_quantity": per_quantity,
        },
        "recomputed": recomputed,
        "identifiability": {
            "all_determined": bool(ident.get("all_determined", True)),
            "weakly_determined": list(ident.get("weakly_determined") or []),
            "ran_off": list(ident.get("ran_off") or []),
            "not_separated": list(ident.get("not_separated") or []),
            "correlated_pairs": list(ident.get("correlated_pairs") or []),
            "warnings": list(ident.get("warnings") or []),
        },
        "laws": list(content.get("laws") or []),
        "polynomial": None if not comparison else {
            "order": comparison.get("order"),
            "outputs": [
                {"quantity": q, **o} for q, o in (comparison.get("outputs") or {}).items()
            ],
        },
        "fit": content.get("fit") or {},
        "figure": FIGURE if has_residuals(data) else None,
    }


def _per_quantity(res: dict[str, Any], table: Residuals | None) -> list[dict[str, Any]]:
    """The residual RMS and maximum of each tip quantity as calibration.json states them
    (``res``), with the same recomputed from the residual ``table`` when there is one."""
    rows = []
    for quantity, stats in (res.get("per_quantity") or {}).items():
        row = {"quantity": quantity, "rms": stats.get("rms"), "max_abs": stats.get("max_abs")}
        if table is not None:
            mine = table.residual[table.quantity == quantity]
            row["recomputed_rms"] = _rms(mine)
            row["recomputed_max_abs"] = float(np.abs(mine).max()) if mine.size else math.nan
            row["agrees"] = _agrees(row["recomputed_rms"], row["rms"]) and _agrees(
                row["recomputed_max_abs"], row["max_abs"]
            )
        rows.append(row)
    return rows


def _recomputed(res: dict[str, Any], path: Path, table: Residuals) -> dict[str, Any]:
    """The residual RMS and maximum of every row of ``table`` (read from ``path``), and whether
    they agree with calibration.json's (``res``)."""
    rms = _rms(table.residual)
    peak = float(np.abs(table.residual).max()) if table.residual.size else math.nan
    return {
        "file": path.name,
        "rows": int(table.residual.size),
        "rms": rms,
        "max_abs": peak,
        "agrees": _agrees(rms, res.get("rms")) and _agrees(peak, res.get("max_abs")),
    }


def _interval_text(interval: dict[str, float | None] | None) -> str:
    if interval is None:
        return "not determined"
    low = "0" if interval["low"] is None else num(interval["low"])
    high = "∞" if interval["high"] is None else num(interval["high"])
    return f"95 % [{low}, {high}]"


def finding(calibration: dict[str, Any] | None) -> Finding | None:
    """The calibration in one card at the top of the page, when the run has one.

    Parameters
    ----------
    calibration : dict or None
        :func:`section` of the run.

    Returns
    -------
    Finding or None
        Highlighted when a parameter is not determined, the fit did not converge or the
        residual file disagrees with calibration.json.
    """
    if calibration is None:
        return None
    res = calibration["residuals"]
    headline = f"residual RMS {mm(res['rms'])} mm, max {mm(res['max_abs'])} mm"
    values = []
    for p in calibration["parameters"]:
        units = "" if p["units"] in ("", "1") else f" {p['units_text']}"
        values.append(f"{p['name']} = {num(p['value'])}{units} ({_interval_text(p['ci95'])})")
    quantities = ", ".join(calibration["quantities"])
    meaning = (
        f"The rod ({calibration['law']} law) fitted to {calibration['points']} cases "
        f"({quantities}) of {calibration['source_text']}: " + "; ".join(values)
        + f". Before the fit: RMS {mm(res['start_rms'])} mm."
    )
    ident = calibration["identifiability"]
    trouble = []
    if not ident["all_determined"]:
        trouble.append("not every parameter is determined by these data")
    if calibration["fit"].get("converged") is False:
        trouble.append("the fit did not converge")
    recomputed = calibration["recomputed"]
    if recomputed is not None and not recomputed["agrees"]:
        trouble.append(f"{recomputed['file']} disagrees with {CALIBRATION}")
    if trouble:
        meaning += " Caution: " + "; ".join(trouble) + "."
    return Finding("Calibration", headline, meaning, "#calibration", bad=bool(trouble))


def _on_grid(fe: np.ndarray, fc: np.ndarray, values: np.ndarray) -> tuple | None:
    """Values at the points of a full (Fe, Fc) grid as a 2-D array on its axes, else None."""
    axis_fe, axis_fc = np.unique(fe), np.unique(fc)
    if axis_fe.size * axis_fc.size != fe.size or axis_fe.size < 2 or axis_fc.size < 2:
        return None
    grid = np.full((axis_fe.size, axis_fc.size), np.nan)
    grid[np.searchsorted(axis_fe, fe), np.searchsorted(axis_fc, fc)] = values
    return (axis_fe, axis_fc, grid) if np.isfinite(grid).all() else None


def residual_figure(data: RunData) -> Figure:
    """The calibration's residuals (model − data, residuals.csv) over (Fe, Fc), one map per
    tip quantity: a map with labelled contours on a full grid, coloured points otherwise.

    Parameters
    ----------
    data : RunData
        The loaded run; its folder must hold calibration.json and the residual file.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    content = _json(data.run_dir)
    path = None if content is None else _residual_path(data.run_dir, content)
    if path is None:
        raise ReportError(str(data.run_dir), "no calibration residuals", RESIDUALS)
    table = read_residuals(path)
    quantities = list(dict.fromkeys(table.quantity.tolist()))
    with matplotlib.rc_context(FONT):
        fig = new_figure(3.9 * len(quantities), 3.5)
        for n, quantity in enumerate(quantities):
            ax = fig.add_subplot(1, len(quantities), n + 1)
            mine = table.quantity == quantity
            fe, fc = table.Fe[mine], table.Fc[mine]
            residual = table.residual[mine] * MM
            label = f"model − data, ${SYMBOLS.get(quantity, quantity)}$ [mm]"
            grid = _on_grid(fe, fc, residual)
            if grid is not None:
                signed_map(fig, ax, *grid, label)
            else:
                points = ax.scatter(
                    fe, fc, c=residual, cmap=COLOUR_MAPS["signed"], s=40,
                    edgecolors="k", linewidths=0.4,
                )
                fig.colorbar(points, ax=ax, label=label)
            ax.plot(fe, fc, ".", color="k", ms=2.5)  # where the data are
            load_axes(ax)
            ax.set_title(
                f"{quantity}: RMS {_rms(residual):.3g} mm, max {np.abs(residual).max():.3g} mm"
            )
    return fig
