"""The page of a calibration on a robot's own rows: does the calibrated rod beat a data fit?

``softreach calibrate DATA.csv CONFIG --holdout COLUMN=LO:HI --out DIR`` writes
``calibration.json`` (``"kind": "rows"``) and ``rows.csv`` (schemas in docs/CONTRACTS.md,
section "calibration on rows"). :func:`build_rows_page` turns them into ``out/index.html``: a
finding at the top (on the held-out rows, is the calibrated rod's error at each marker below
that of the linear map of the inputs fitted to the same rows?), the data and the fit, the
parameters, the errors per marker, the per-marker RMS recomputed from ``rows.csv`` beside
calibration.json's, and three figures. Nothing is solved: every number is read from, or
computed from, these two files; without ``rows.csv`` the page shows calibration.json alone.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from reports.compare import staged
from reports.errors import ReportError, is_number, require
from reports.figures.style import FONT, FORMATS, MM, PALETTE, new_figure, save
from reports.files import CALIBRATION, CALIBRATION_ROWS, REPORT_INDEX
from reports.html import environment, mm, num

MODELS = ("calibrated", "uncalibrated", "linear_map")
"""The models of rows.csv and of calibration.json's ``holdout``, in their order."""

MODEL_NAMES = {
    "calibrated": "calibrated rod",
    "uncalibrated": "uncalibrated rod",
    "linear_map": "linear map",
}
"""Each model in words."""

COLOURS = {
    "calibrated": PALETTE["blue"],
    "uncalibrated": PALETTE["purple"],
    "linear_map": PALETTE["orange"],
}
"""Each model's colour (Okabe-Ito); bars differ in hatching and lines in markers as well."""

HATCHES = {"calibrated": "", "uncalibrated": "//", "linear_map": ".."}
"""Each model's hatching in the bar chart."""
LINE_MARKERS = {"calibrated": "o", "linear_map": "s"}
"""Marker shape of the two models drawn per row."""
COORDINATE_MARKERS = ("o", "^", "s")
"""Marker shape of the x, y and z coordinates in the scatter (the colour is the model's)."""
AXES = ("x", "y", "z")
"""The coordinates of a marker, as the columns ``<marker>_x`` and so on name them."""

SETS = {"fitted": True, "held_out": False}
"""The ``set`` cells of rows.csv: whether the row was fitted."""

AGREE_RTOL = 1e-6
"""Relative difference allowed between a per-marker RMS of calibration.json and the same
recomputed from rows.csv. Both come from the same numbers (rows.csv holds them with 17
significant digits), so only rounding and the order of summation differ, far below this; an
edited or stale file moves an RMS by more."""

FIGURES = {"errors": "rows_errors", "tip": "rows_tip_distance", "scatter": "rows_scatter"}
"""The stems of the page's figures."""

REQUIRED = (
    "data", "rows_fitted", "robot_length", "markers", "parameters", "residuals", "holdout",
    "converged",
)
"""Keys of calibration.json the page cannot do without."""


@dataclass(frozen=True)
class RowsTable:
    """``rows.csv`` read: every row's measured markers and each model's.

    Attributes
    ----------
    measured : numpy.ndarray
        (rows, markers, 3) measured positions [m]; NaN where the data have no such column.
    columns : numpy.ndarray
        (markers, 3) bool: the coordinates the data measure.
    models : dict of str to numpy.ndarray
        Each of :data:`MODELS`: (rows, markers, 3) predicted positions [m]; NaN where the
        model gave no value or the coordinate is not measured.
    fitted : numpy.ndarray
        (rows,) bool: the row was fitted (else held out).
    converged, stable : numpy.ndarray
        (rows,) bool: the calibrated rod converged at the row, and its state is stable.
    """

    measured: np.ndarray
    columns: np.ndarray
    models: dict[str, np.ndarray]
    fitted: np.ndarray
    converged: np.ndarray
    stable: np.ndarray


def _errors_valid(errors: Any, markers: list[str]) -> bool:
    """Whether ``errors`` gives each marker an RMS (m, or null: no row had a value) and, if
    any, a count of the rows without value."""
    return isinstance(errors, dict) and all(
        isinstance(errors.get(m), dict)
        and (errors[m].get("rms") is None or is_number(errors[m].get("rms")))
        and isinstance(errors[m].get("missing", 0), int)
        for m in markers
    )


def _parameter_rows(name: str, parameter: Any) -> list[dict[str, Any]]:
    """A parameter of calibration.json as table rows (``value``, ``low``, ``high`` in SI, ``mm``
    whether to show them in mm): a factor as one, frame_offset as one per coordinate; none
    when it is neither."""
    if not isinstance(parameter, dict):
        return []
    value, interval = parameter.get("value"), parameter.get("interval_95")

    def pair(bounds: Any) -> bool:
        return isinstance(bounds, list) and len(bounds) == 2 and all(map(is_number, bounds))

    if is_number(value) and pair(interval):
        return [{"name": name, "units": "factor", "value": value, "low": interval[0],
                 "high": interval[1], "mm": False}]
    if (
        isinstance(value, list) and len(value) == 3 and all(map(is_number, value))
        and isinstance(interval, list) and len(interval) == 3 and all(map(pair, interval))
    ):
        return [
            {"name": f"{name} {axis}", "units": "mm", "value": v, "low": lo, "high": hi,
             "mm": True}
            for axis, v, (lo, hi) in zip(AXES, value, interval, strict=True)
        ]
    return []


def read_calibration(run_dir: Path) -> dict[str, Any]:
    """``calibration.json`` of a calibration on rows, checked against its schema.

    Parameters
    ----------
    run_dir : Path
        The folder ``softreach calibrate`` wrote.

    Returns
    -------
    dict
        The file's content (docs/CONTRACTS.md, section "calibration on rows").

    Raises
    ------
    ReportError
        The file is missing or unreadable, is not of ``"kind": "rows"``, or lacks what the
        page shows (named in the message).
    """
    path = Path(run_dir) / CALIBRATION
    try:
        content = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReportError(str(path), "unreadable", f"a JSON file ({exc})") from None
    require(isinstance(content, dict), path, "content", type(content).__name__, "an object")
    require(content.get("kind") == "rows", path, "kind", content.get("kind"),
             '"rows": a calibration on a robot\'s own rows')
    missing = [key for key in REQUIRED if key not in content]
    require(not missing, path, "keys", missing, "the rows schema: " + ", ".join(REQUIRED))
    markers = content["markers"]
    require(isinstance(markers, list) and bool(markers) and all(
        isinstance(m, str) for m in markers), path, "markers", markers, "a list of marker names")
    require(is_number(content["robot_length"]) and content["robot_length"] > 0, path,
             "robot_length", content["robot_length"], "a positive length in m")
    require(isinstance(content["data"], str), path, "data", content["data"], "the data's path")
    require(isinstance(content["rows_fitted"], int), path, "rows_fitted",
             content["rows_fitted"], "a number of rows")
    residuals = content["residuals"]
    per_marker = residuals.get("per_marker") if isinstance(residuals, dict) else None
    require(_errors_valid(per_marker, markers), path, "residuals.per_marker", per_marker,
             "an RMS (m or null) for each marker of markers")
    holdout = content["holdout"]
    if holdout is not None:
        require(isinstance(holdout, dict) and isinstance(holdout.get("rows"), int), path,
                 "holdout", holdout, "null or the held-out rows and each model's errors")
        for model in MODELS:
            require(_errors_valid(holdout.get(model), markers), path, f"holdout.{model}",
                     holdout.get(model), "an RMS (m or null) for each marker of markers")
    parameters = content["parameters"]
    require(isinstance(parameters, dict), path, "parameters", parameters, "an object")
    for name, parameter in parameters.items():
        require(bool(_parameter_rows(name, parameter)), path, f"parameters.{name}",
                 parameter, "a factor with [lo, hi], or [x, y, z] m with [[lo, hi] x 3]")
    return content


def _numbers(column: Sequence[str], name: str, *, empty: bool) -> np.ndarray:
    """The cells of column ``name`` as floats; an empty cell as NaN when ``empty`` (a model
    that gave no value), refused otherwise, as is a cell that is no finite number."""
    out = np.full(len(column), np.nan)
    for k, cell in enumerate(column):
        if empty and not cell.strip():
            continue
        try:
            value = float(cell)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise ValueError(f"line {k + 2} column {name}: {cell!r} is no finite number")
        out[k] = value
    return out


def _flags(column: Sequence[str], name: str, allowed: dict[str, bool]) -> np.ndarray:
    """The cells of column ``name`` as bools, by ``allowed`` (cell text to value)."""
    for k, cell in enumerate(column):
        if cell not in allowed:
            raise ValueError(f"line {k + 2} column {name}: {cell!r}, not one of "
                             + ", ".join(allowed))
    return np.array([allowed[cell] for cell in column], dtype=bool)


def _table(lines: list[list[str]], markers: list[str]) -> RowsTable:
    """:class:`RowsTable` of the lines of rows.csv (header first)."""
    if not lines or "set" not in lines[0]:
        raise ValueError("no header with a column set")
    header, body = lines[0], lines[1:]
    for k, cells in enumerate(body):
        if len(cells) != len(header):
            raise ValueError(f"line {k + 2}: {len(cells)} cells, not {len(header)}")
    # the data's own columns come first and may hold a column named set too: ours is the last
    split = len(header) - 1 - header[::-1].index("set")
    data, ours = header[:split], {name: k for k, name in enumerate(header) if k > split}
    columns = np.array([[f"{m}_{c}" in data for c in AXES] for m in markers], dtype=bool)
    named = [(j, a, f"{markers[j]}_{AXES[a]}") for j, a in np.argwhere(columns)]
    wanted = [f"{name}_{model}" for _, _, name in named for model in MODELS]
    wanted += ["converged", "stable"]
    missing = [name for name in wanted if name not in ours]
    if missing:
        raise ValueError("no column " + ", ".join(missing))
    cells = list(zip(*body, strict=True)) if body else [()] * len(header)
    shape = (len(body), len(markers), 3)
    measured = np.full(shape, np.nan)
    models = {model: np.full(shape, np.nan) for model in MODELS}
    for j, a, name in named:
        measured[:, j, a] = _numbers(cells[data.index(name)], name, empty=False)
        for model in MODELS:
            column = f"{name}_{model}"
            models[model][:, j, a] = _numbers(cells[ours[column]], column, empty=True)
    binary = {"1": True, "0": False}
    return RowsTable(
        measured=measured, columns=columns, models=models,
        fitted=_flags(cells[split], "set", SETS),
        converged=_flags(cells[ours["converged"]], "converged", binary),
        stable=_flags(cells[ours["stable"]], "stable", binary),
    )


def read_rows(path: Path, markers: list[str]) -> RowsTable:
    """Read ``rows.csv``.

    Parameters
    ----------
    path : Path
        The file: the data's columns, ``set``, ``<marker>_<c>_<model>`` for each measured
        coordinate and model of :data:`MODELS` [m], ``converged``, ``stable``.
    markers : list of str
        calibration.json's ``markers``.

    Returns
    -------
    RowsTable

    Raises
    ------
    ReportError
        The file is unreadable, lacks a column or holds a cell that is not what its column
        holds (the line and column named).
    """
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            lines = list(csv.reader(handle))
        return _table(lines, markers)
    except (OSError, UnicodeDecodeError, csv.Error, ValueError) as exc:
        raise ReportError(
            str(path), "unreadable", "a CSV with the data's columns, set, "
            "<marker>_<c>_calibrated|uncalibrated|linear_map, converged, stable "
            f"({exc})"
        ) from None


def distances(table: RowsTable, model: str) -> np.ndarray:
    """Per row and marker, the distance between ``model``'s marker and the measured one over
    the measured coordinates.

    Parameters
    ----------
    table : RowsTable
    model : str
        One of :data:`MODELS`.

    Returns
    -------
    numpy.ndarray
        (rows, markers) [m]; NaN where the model gave no value at a measured coordinate, 0 at
        a marker the data do not measure.
    """
    difference = table.models[model] - table.measured
    return np.sqrt(np.sum(np.where(table.columns, difference, 0.0) ** 2, axis=2))


def marker_rms(table: RowsTable, model: str, rows: np.ndarray) -> list[float | None]:
    """Per marker, the RMS over ``rows`` of :func:`distances` [m], as calibrate states it:
    over the rows the model gave a value at, None when it gave none.

    Examples
    --------
    >>> t = RowsTable(np.zeros((2, 1, 3)), np.ones((1, 3), bool),
    ...               {"calibrated": np.array([[[0.0, 0.6, 0.8]], [[0.0, 0.0, 7.0]]])},
    ...               np.ones(2, bool), np.ones(2, bool), np.ones(2, bool))
    >>> [round(r, 12) for r in marker_rms(t, "calibrated", t.fitted)]  # of 1 and 7
    [5.0]
    """
    mine = distances(table, model)[rows]
    out: list[float | None] = []
    for column in mine.T:
        valued = column[np.isfinite(column)]
        out.append(float(np.sqrt(np.mean(valued**2))) if valued.size else None)
    return out


def _agrees(recomputed: float | None, stated: float | None) -> bool:
    """Whether two RMS agree (:data:`AGREE_RTOL`); two absent ones do."""
    if recomputed is None or stated is None:
        return recomputed is None and stated is None
    return math.isclose(recomputed, stated, rel_tol=AGREE_RTOL, abs_tol=0.0)


def consistency(content: dict[str, Any], table: RowsTable) -> dict[str, Any]:
    """calibration.json's per-marker RMS beside the same recomputed from rows.csv.

    Parameters
    ----------
    content : dict
        calibration.json (:func:`read_calibration`).
    table : RowsTable
        rows.csv.

    Returns
    -------
    dict
        ``counts``: the fitted and held-out rows stated and counted; ``rms``: per marker the
        fitted rows' calibrated RMS and, with a holdout, each model's held-out RMS [m],
        stated and recomputed; each with ``agrees``, and ``agrees`` for all of them.
    """
    holdout = content["holdout"]
    counts = [
        {"set": "fitted", "stated": content["rows_fitted"], "counted": int(table.fitted.sum())},
        {"set": "held out", "stated": 0 if holdout is None else holdout["rows"],
         "counted": int((~table.fitted).sum())},
    ]
    for count in counts:
        count["agrees"] = count["stated"] == count["counted"]
    checked = [("fitted", "calibrated", table.fitted, content["residuals"]["per_marker"])]
    if holdout is not None:
        checked += [("held out", model, ~table.fitted, holdout[model]) for model in MODELS]
    rms = []
    for set_name, model, rows, stated in checked:
        for marker, recomputed in zip(content["markers"], marker_rms(table, model, rows),
                                      strict=True):
            value = stated[marker]["rms"]
            rms.append({"marker": marker, "set": set_name, "model": MODEL_NAMES[model],
                        "stated": value, "recomputed": recomputed,
                        "agrees": _agrees(recomputed, value)})
    return {"counts": counts, "rms": rms, "agrees": all(r["agrees"] for r in counts + rms)}


def _errors(entry: dict[str, Any]) -> dict[str, Any]:
    """A marker's errors of calibration.json: RMS [m], per cent of length, rows without value."""
    return {"rms": entry["rms"], "percent": entry.get("percent_of_length"),
            "missing": entry.get("missing", 0)}


def marker_rows(content: dict[str, Any], table: RowsTable | None) -> list[dict[str, Any]]:
    """Per marker, its errors as calibration.json states them.

    Parameters
    ----------
    content : dict
        calibration.json.
    table : RowsTable or None
        rows.csv, which tells the markers the data measure; without it every marker counts
        as measured.

    Returns
    -------
    list of dict
        ``name``, ``measured``, ``fitted`` (the fitted rows' residual), ``held`` (each model's
        held-out errors, None without a holdout) and ``best`` (the model of the lowest
        held-out RMS, or None).
    """
    holdout = content["holdout"]
    rows = []
    for j, marker in enumerate(content["markers"]):
        held = None if holdout is None else {m: _errors(holdout[m][marker]) for m in MODELS}
        valued = [] if held is None else [m for m in MODELS if held[m]["rms"] is not None]
        rows.append({
            "name": marker,
            "measured": table is None or bool(table.columns[j].any()),
            "fitted": _errors(content["residuals"]["per_marker"][marker]),
            "held": held,
            "best": min(valued, key=lambda m: held[m]["rms"]) if valued else None,
        })
    return rows


def _names(markers: list[dict[str, Any]]) -> str:
    """``marker a`` or ``markers a, b``."""
    return ("marker " if len(markers) == 1 else "markers ") + ", ".join(
        m["name"] for m in markers
    )


def _pairs(markers: list[dict[str, Any]]) -> str:
    """Each marker's held-out RMS of the rod and of the map, in mm."""
    return "; ".join(
        f"{m['name']}: rod {mm(m['held']['calibrated']['rms'])} mm, map "
        f"{mm(m['held']['linear_map']['rms'])} mm" for m in markers
    )


def verdict(markers: list[dict[str, Any]], fitted_rows: int, held_rows: int | None
            ) -> dict[str, Any]:
    """The answer in one sentence: on the held-out rows, does the calibrated rod beat the
    linear data map at every measured marker?

    Parameters
    ----------
    markers : list of dict
        :func:`marker_rows`.
    fitted_rows : int
        Rows fitted.
    held_rows : int or None
        Rows held out, None without a holdout.

    Returns
    -------
    dict
        ``headline``, ``sentence`` and ``bad``: False only when the rod beats the map at every
        measured marker.
    """
    shown = [m for m in markers if m["measured"]]
    if held_rows is None:
        fitted = "; ".join(
            f"{m['name']} {mm(m['fitted']['rms'])} mm ({num(m['fitted']['percent'], 3)} % of "
            "the length)" for m in shown
        )
        return {
            "headline": "No rows held out: no comparison with a data fit",
            "sentence": "No rows were held out (calibrate with --holdout COLUMN=LO:HI), so this "
            "page cannot say whether the calibrated rod beats a data fit. On the "
            f"{fitted_rows} rows it was fitted to, its RMS error per marker is {fitted}.",
            "bad": True,
        }
    compared = [m for m in shown if m["held"]["calibrated"]["rms"] is not None
                and m["held"]["linear_map"]["rms"] is not None]
    rod = [m for m in compared
           if m["held"]["calibrated"]["rms"] < m["held"]["linear_map"]["rms"]]
    data_map = [m for m in compared if m not in rod]
    if data_map:
        where = "every marker" if len(data_map) == len(shown) else _names(data_map)
        headline = f"A linear map of the inputs beats the calibrated rod at {where}"
        sentence = (
            f"A linear map of the inputs predicts the {held_rows} held-out rows at least as "
            f"well as the calibrated rod at {_names(data_map)} ({_pairs(data_map)}): the "
            "physical model does not beat a data fit here."
        )
        if rod:
            sentence += f" The rod is better at {_names(rod)} ({_pairs(rod)})."
    elif rod:
        headline = "The calibrated rod beats a linear map of the inputs"
        where = "every marker" if len(rod) == len(shown) else _names(rod)
        sentence = (
            f"On the {held_rows} held-out rows the calibrated rod predicts {where} better than "
            f"a linear map of the inputs fitted to the same {fitted_rows} rows "
            f"({_pairs(rod)}): the physical model beats a data fit here."
        )
    else:
        headline, sentence = "No comparison on the held-out rows", ""
    unknown = [m for m in shown if m not in compared]
    if unknown:
        sentence += (f" At {_names(unknown)} the rod or the map gave no value at any held-out "
                     "row: no comparison there.")
    return {"headline": headline, "sentence": sentence.strip(),
            "bad": len(rod) < len(shown) or not shown}


def cautions(content: dict[str, Any], markers: list[dict[str, Any]],
             check: dict[str, Any] | None) -> list[str]:
    """What limits the verdict: the fit not converged, a model without value at held-out rows,
    rows.csv missing or disagreeing with calibration.json (``check``: :func:`consistency`)."""
    out = []
    if not content["converged"]:
        out.append(f"the fit did not converge ({content.get('message', '')})")
    for model in MODELS:
        missing = max((m["held"][model]["missing"] for m in markers
                       if m["measured"] and m["held"] is not None), default=0)
        if missing:
            out.append(f"the {MODEL_NAMES[model]} gave no value at up to {missing} held-out "
                       "rows of a marker (its RMS is over the others)")
    if check is None:
        out.append(f"{CALIBRATION_ROWS} is missing: the numbers are {CALIBRATION}'s, unchecked")
    elif not check["agrees"]:
        out.append(f"{CALIBRATION_ROWS} disagrees with {CALIBRATION} (see the check)")
    return out


def parameter_rows(content: dict[str, Any]) -> list[dict[str, Any]]:
    """The parameters of calibration.json as table rows (:func:`_parameter_rows`)."""
    return [row for name, p in content["parameters"].items()
            for row in _parameter_rows(name, p)]


def _percent_axis(ax: Any, length: float) -> None:
    """A right-hand axis of the left one's millimetres as per cent of the robot's ``length``
    [m], so a bar reads both ways."""
    per_mm = 100.0 / (length * MM)
    ax.secondary_yaxis("right", functions=(lambda v: v * per_mm, lambda v: v / per_mm)
                       ).set_ylabel("per cent of the robot's length")


def errors_figure(markers: list[dict[str, Any]], held: bool, length: float) -> Figure:
    """Grouped bars of the held-out RMS per marker of each model, or of the fitted rows'
    residual RMS without a holdout.

    Parameters
    ----------
    markers : list of dict
        :func:`marker_rows` (the measured ones are drawn).
    held : bool
        Whether rows were held out.
    length : float
        The robot's length [m], for the per-cent axis.

    Returns
    -------
    matplotlib.figure.Figure
    """
    shown = [m for m in markers if m["measured"]]
    bars = MODELS if held else ("calibrated",)
    width = 0.8 / len(bars)
    with matplotlib.rc_context(FONT):
        fig = new_figure(max(4.2, 1.1 * len(shown) + 2.4), 3.2)
        ax = fig.add_subplot()
        for k, model in enumerate(bars):
            values = [m["held"][model]["rms"] if held else m["fitted"]["rms"] for m in shown]
            ax.bar(np.arange(len(shown)) + (k - (len(bars) - 1) / 2) * width,
                   [math.nan if v is None else v * MM for v in values], width,
                   color=COLOURS[model], hatch=HATCHES[model], edgecolor="k", linewidth=0.5,
                   label=MODEL_NAMES[model])
        ax.set_xticks(np.arange(len(shown)), [m["name"] for m in shown])
        ax.set_xlabel("marker")
        ax.set_ylabel("RMS distance to the measurement [mm]")
        ax.set_title("held-out rows" if held else "fitted rows (none held out)")
        _percent_axis(ax, length)
        ax.legend(loc="upper left")
    return fig


def _blocks(mask: np.ndarray) -> list[tuple[int, int]]:
    """The runs of True in ``mask`` as (first, last) indices.

    Examples
    --------
    >>> _blocks(np.array([True, False, True, True]))
    [(0, 0), (2, 3)]
    """
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def tip_figure(table: RowsTable, marker: int, name: str) -> Figure:
    """Per row, the distance between the calibrated rod's and the linear map's marker and the
    measured one, against the row number; the held-out rows shaded.

    Parameters
    ----------
    table : RowsTable
    marker : int
        Index of the marker drawn (the tip-most measured one).
    name : str
        Its name.

    Returns
    -------
    matplotlib.figure.Figure
    """
    number = np.arange(1, table.fitted.size + 1)
    with matplotlib.rc_context(FONT):
        fig = new_figure(6.0, 3.2)
        ax = fig.add_subplot()
        for first, last in _blocks(~table.fitted):
            ax.axvspan(number[first] - 0.5, number[last] + 0.5, color="0.88", lw=0)
        for model in ("calibrated", "linear_map"):
            ax.plot(number, distances(table, model)[:, marker] * MM, color=COLOURS[model],
                    marker=LINE_MARKERS[model], ms=4, label=MODEL_NAMES[model])
        handles, _ = ax.get_legend_handles_labels()
        ax.legend(handles=[*handles, Patch(color="0.88", label="held-out rows")],
                  loc="upper left")
        ax.set_xlabel("row of the data")
        ax.set_ylabel(f"distance at {name} [mm]")
        ax.set_ylim(bottom=0)
    return fig


def scatter_figure(table: RowsTable, rows: np.ndarray, which: str) -> Figure:
    """Measured against predicted, every measured coordinate of every marker at ``rows``, for
    the calibrated rod and the linear map, with the line y = x.

    Parameters
    ----------
    table : RowsTable
    rows : numpy.ndarray
        (rows,) bool: the rows drawn.
    which : str
        Those rows in words, for the titles.

    Returns
    -------
    matplotlib.figure.Figure
    """
    measured = table.measured[rows] * MM
    every = measured[:, table.columns]
    limits = (float(np.min(every)), float(np.max(every))) if every.size else (0.0, 1.0)
    with matplotlib.rc_context(FONT):
        fig = new_figure(7.0, 3.4)
        first = None
        for k, model in enumerate(("calibrated", "linear_map")):
            # shared axes: the two panels' scatter compares at a glance
            ax = fig.add_subplot(1, 2, k + 1, sharex=first, sharey=first)
            first = first or ax
            ax.plot(limits, limits, color="k", lw=0.8, ls="--", label="y = x")
            predicted = table.models[model][rows] * MM
            for a, (axis, shape) in enumerate(zip(AXES, COORDINATE_MARKERS, strict=True)):
                on = table.columns[:, a]
                if on.any():
                    ax.plot(measured[:, on, a].ravel(), predicted[:, on, a].ravel(), shape,
                            color=COLOURS[model], ms=4.5, ls="none", label=axis)
            ax.set_title(f"{MODEL_NAMES[model]}, {which}")
            ax.set_xlabel("measured [mm]")
            ax.set_ylabel("predicted [mm]")
            ax.legend(loc="upper left")
    return fig


def _figure(fig: Figure, stem: str, stage: Path, formats: tuple[str, ...], title: str,
            caption: str) -> dict[str, Any]:
    """Write ``fig`` into ``stage`` in ``formats``; what the page needs to show it."""
    save(fig, stage / f"{stem}.png", formats)
    return {"file": f"{stem}.png", "title": title, "caption": caption,
            "others": [(fmt, f"{stem}.{fmt}") for fmt in formats if fmt != "png"]}


def figures(markers: list[dict[str, Any]], content: dict[str, Any], table: RowsTable | None,
            stage: Path, formats: tuple[str, ...]) -> list[dict[str, Any]]:
    """Draw the page's figures into ``stage``: the errors per marker always, the distance per
    row and the scatter when rows.csv is there."""
    held = content["holdout"] is not None
    out = [_figure(
        errors_figure(markers, held, content["robot_length"]), FIGURES["errors"], stage, formats,
        "RMS error per marker",
        "Held-out RMS distance between each model's marker and the measured one (calibrated "
        "and uncalibrated rod, linear map of the inputs), from calibration.json."
        if held else "No rows were held out: the fitted rows' residual RMS of the calibrated "
        "rod, from calibration.json.",
    )]
    shown = [j for j, m in enumerate(markers) if m["measured"]]
    if table is None or not shown:
        return out
    tip = shown[-1]  # the markers go from the clamp to the tip: the last is the tip-most
    out.append(_figure(
        tip_figure(table, tip, markers[tip]["name"]), FIGURES["tip"], stage, formats,
        f"Distance at {markers[tip]['name']} per row",
        "Per data row, the distance between the predicted and the measured "
        f"{markers[tip]['name']} (the tip-most marker measured) of the calibrated rod and the "
        "linear map, from "
        f"{CALIBRATION_ROWS}; held-out rows shaded, gaps where a model gave no value.",
    ))
    which = "held-out rows" if held else "fitted rows"
    out.append(_figure(
        scatter_figure(table, ~table.fitted if held else table.fitted, which),
        FIGURES["scatter"], stage, formats, "Measured against predicted",
        f"Every measured coordinate of every marker at the {which}, predicted by the "
        f"calibrated rod (left) and by the linear map (right), against its measurement, from "
        f"{CALIBRATION_ROWS}; on the dashed line y = x a prediction is exact.",
    ))
    return out


def run_facts(content: dict[str, Any], table: RowsTable | None) -> dict[str, Any]:
    """The data and the fit as the page states them: the data's path, the command, the rows,
    the fit's convergence and cost, and the calibrated rod at the rows (from rows.csv)."""
    holdout = content["holdout"]
    return {
        "data": content["data"],
        "command": content.get("command", ""),
        "version": content.get("softreach_version", ""),
        "fitted": content["rows_fitted"],
        "held": 0 if holdout is None else holdout["rows"],
        "length": content["robot_length"],
        "markers": content["markers"],
        "residual_rms": content["residuals"].get("rms"),
        "converged": bool(content["converged"]),
        "message": content.get("message", ""),
        "evaluations": content.get("evaluations"),
        "wall_time": content.get("wall_time"),
        "rod": None if table is None else {"rows": int(table.fitted.size),
                                           "converged": int(table.converged.sum()),
                                           "stable": int(table.stable.sum())},
    }


def build_rows_page(run_dir: Path, out: Path, *, formats: tuple[str, ...] = FORMATS) -> Path:
    """Write ``out/index.html``: the page of a calibration on a robot's own rows.

    The page (self-contained: relative links, no scripts, no network) says first whether the
    calibrated rod predicts the held-out rows better than a linear map of the inputs at each
    marker, then shows the data and the fit, the parameters with their 95 % intervals, the
    errors per marker, the per-marker RMS recomputed from ``rows.csv`` beside
    calibration.json's (a warning where they disagree) and three figures, each as PNG, SVG and
    PDF. It is put in place only when complete.

    Parameters
    ----------
    run_dir : Path
        The folder of ``softreach calibrate DATA.csv CONFIG --out DIR``: ``calibration.json``
        of ``"kind": "rows"`` and, when present, ``rows.csv``.
    out : Path
        The page's folder (created).
    formats : tuple of str, optional
        Formats of the figures, some of :data:`reports.figures.FORMATS` with ``png``.

    Returns
    -------
    Path
        ``out/index.html``.

    Raises
    ------
    ReportError
        calibration.json is missing, unreadable or not of the schema; rows.csv is there but
        unreadable.
    """
    content = read_calibration(Path(run_dir))
    rows_path = Path(run_dir) / Path(str(content.get("rows_file") or CALIBRATION_ROWS)).name
    table = read_rows(rows_path, content["markers"]) if rows_path.is_file() else None
    return staged(Path(out), lambda stage: _page(content, table, stage, formats))


def _page(content: dict[str, Any], table: RowsTable | None, stage: Path,
          formats: tuple[str, ...]) -> Path:
    """The page and its figures, written into ``stage``."""
    markers = marker_rows(content, table)
    check = None if table is None else consistency(content, table)
    holdout = content["holdout"]
    answer = verdict(markers, content["rows_fitted"], None if holdout is None else holdout["rows"])
    caution = cautions(content, markers, check)
    page = environment().get_template("rows.html").render(
        title=f"Calibration on rows: {Path(content['data']).name}",
        verdict=answer,
        cautions=caution,
        bad=answer["bad"] or bool(caution),
        run=run_facts(content, table),
        parameters=parameter_rows(content),
        markers=markers,
        held=holdout is not None,
        models=MODELS,
        model_names=MODEL_NAMES,
        check=check,
        files={"calibration": CALIBRATION, "rows": CALIBRATION_ROWS},
        figures=figures(markers, content, table, stage, formats),
    )
    (stage / REPORT_INDEX).write_text(page, encoding="utf-8")
    return stage / REPORT_INDEX
