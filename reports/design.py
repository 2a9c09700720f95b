"""The page of a ``softreach design`` folder: what the optimiser found, and which key matters.

``softreach design CONFIG --maximize RESULT --subject-to "RESULT <= V" --vary KEY=LO:HI
--out DIR`` writes ``design.json`` (docs/CONTRACTS.md, section "design.json, design.toml"),
``design.toml`` and the workspaces of the start's and the optimum's robots over the config's
(Fe, Fc) grid, ``workspace_start.nc`` and ``workspace_optimum.nc`` (workspace.nc's schema).
:func:`build_design_page` turns them into ``out/index.html``: a verdict first (the objective at
the start and at the optimum, each limit against its bound, the keys, the gradient check, the
cost), the two workspaces overlaid with the rods at the objective's load case, the
sensitivities at the optimum (per unit of each key and over its whole range), every start's
end, and links to the files. Nothing is solved: every number is read from these files.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from reports.compare import staged
from reports.errors import ReportError, is_number, require
from reports.figures.style import FAILED, FONT, FORMATS, MM, PALETTE, new_figure, save
from reports.files import DESIGN, DESIGN_OPTIMUM, DESIGN_START, DESIGNED, REPORT_INDEX
from reports.html import environment

REQUIRED = (
    "sense", "bounds", "optimum", "start", "objective", "constraints", "stable",
    "gradient_check", "starts", "evaluations", "wall_time",
)
"""Keys of design.json the page cannot do without."""

RESULT_KEYS = ("result", "quantity", "units", "value", "start_value", "sensitivities")
"""Keys of design.json's objective and of each of its constraints."""

KEY_UNITS = {
    "length": "m", "offset": "m", "inner_radius": "m", "outer_radius": "m",
    "youngs_modulus": "Pa", "poisson_ratio": "1", "density": "kg m-3", "bending": "N m2",
    "axial": "N", "shear": "N", "torsion": "N m2", "linear_density": "kg m-1",
    "angle": "deg", "magnitude": "N",
}
"""The config's units of a varied key, by the last part of its name (the config is SI but for
``load.angle`` in degrees). A key not listed is shown "per unit of the key"."""

SHOWN = {"m": (MM, "mm"), "EI/L^2": (1.0, "EI/L²"), "deg": (1.0, "°"), "1": (1.0, "")}
"""Units as the page shows them: the factor from the file's units and the unit's name."""

RESULT_SHOWN = {"Pa": (1e-3, "kPa")}
"""A result's units as the page shows them where they differ from :data:`SHOWN`'s: a
pressure result (``pressureK``) in kPa; a key in Pa (a Young's modulus) stays in Pa."""

TARGETS = ("x", "y", "z", "ux", "uy", "uz")
"""The keys of a pressure result's case that name its target, a tip coordinate in m (shown
in mm)."""

ACTIVE_RTOL = 1e-4
"""A met limit within this of its bound (relative, absolute where the bound is 0) is active:
the optimiser pressed on it. SLSQP ends on an active bound within about 1e-9; an inactive
limit is, by far, not this close."""

AT_BOUND_RTOL = 1e-9
"""A key within this of a bound (relative to the bound's width) is at that bound."""

ON_GRID_RTOL = 1e-9
"""A load case is a grid case when its Fe and Fc are within this (relative, absolute 1e-12 N)
of one of the workspaces' values."""

FIGURE = "design_workspaces"
"""The stem of the page's figure."""

COLOURS = {"start": PALETTE["blue"], "optimum": PALETTE["orange"]}
"""The colour of the start's robot and of the optimum's."""

STYLES = {"start": "-", "optimum": "--"}
"""Their line styles, so the two read apart without colour."""


def _check_result(path: Path, name: str, result: Any, keys: list[str]) -> None:
    """Refuse an objective or constraint of design.json that lacks what the page shows."""
    require(isinstance(result, dict) and all(k in result for k in RESULT_KEYS), path, name,
             result, "an object with " + ", ".join(RESULT_KEYS))
    sensitivities = result["sensitivities"]
    require(isinstance(sensitivities, dict) and all(
        is_number(sensitivities.get(k)) for k in keys), path, f"{name}.sensitivities",
        sensitivities, "a number for each key of bounds")
    require(is_number(result["value"]), path, f"{name}.value", result["value"], "a number")
    require(result["start_value"] is None or is_number(result["start_value"]), path,
            f"{name}.start_value", result["start_value"], "a number, or null where the "
            "start's case failed")


def read_design(run_dir: Path) -> dict[str, Any]:
    """``design.json`` checked against its schema.

    Parameters
    ----------
    run_dir : Path
        The folder ``softreach design`` wrote.

    Returns
    -------
    dict
        The file's content (docs/CONTRACTS.md, section "design.json, design.toml").

    Raises
    ------
    ReportError
        The file is missing or unreadable, or lacks what the page shows (named).
    """
    path = Path(run_dir) / DESIGN
    try:
        content = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReportError(str(path), "unreadable", f"a JSON file ({exc})") from None
    require(isinstance(content, dict), path, "content", type(content).__name__, "an object")
    missing = [key for key in REQUIRED if key not in content]
    require(not missing, path, "keys", missing, "the design schema: " + ", ".join(REQUIRED))
    bounds = content["bounds"]
    require(isinstance(bounds, dict) and bool(bounds) and all(
        isinstance(b, list) and len(b) == 2 and all(map(is_number, b)) and b[0] < b[1]
        for b in bounds.values()), path, "bounds", bounds, "{key: [low, high]}, low < high")
    keys = list(bounds)
    for name in ("optimum", "start"):
        point = content[name]
        require(isinstance(point, dict) and all(is_number(point.get(k)) for k in keys),
                 path, name, point, "a number for each key of bounds")
    _check_result(path, "objective", content["objective"], keys)
    require(isinstance(content["constraints"], list), path, "constraints",
             content["constraints"], "a list")
    for k, limit in enumerate(content["constraints"]):
        _check_result(path, f"constraints[{k}]", limit, keys)
        require(limit.get("sense") in ("<=", ">=") and is_number(limit.get("bound")), path,
                 f"constraints[{k}]", limit, 'a "sense" of <= or >= and a numeric "bound"')
    require(isinstance(content["starts"], list) and all(
        isinstance(s, dict) and isinstance(s.get("values"), list) for s in content["starts"]),
        path, "starts", content["starts"], "a list of each start's end, with its values")
    return content


def shown_units(units: str) -> tuple[float, str]:
    """The factor from ``units`` to the page's units, and their name (mm for m).

    Examples
    --------
    >>> shown_units("m")
    (1000.0, 'mm')
    >>> shown_units("N")
    (1.0, 'N')
    """
    return SHOWN.get(units, (1.0, units))


def result_units(units: str) -> tuple[float, str]:
    """The factor from a result's ``units`` to the page's, and their name (kPa for Pa).

    Examples
    --------
    >>> result_units("Pa"), result_units("m")
    ((0.001, 'kPa'), (1000.0, 'mm'))
    """
    return RESULT_SHOWN.get(units) or shown_units(units)


def key_units(key: str) -> tuple[float, str]:
    """The page's factor and units of a varied config key (:data:`KEY_UNITS`, mm for m).

    Examples
    --------
    >>> key_units("robot.chambers.offset")
    (1000.0, 'mm')
    >>> key_units("robot.mystery")
    (1.0, 'unit of the key')
    """
    units = KEY_UNITS.get(key.rsplit(".", 1)[-1])
    return (1.0, "unit of the key") if units is None else shown_units(units)


def per_units(result: str, key: str) -> str:
    """``result`` per ``key`` in words: ``mm/mm``, ``mm/Pa``, ``mm`` when the key has none.

    Examples
    --------
    >>> per_units("mm", "mm"), per_units("EI/L²", ""), per_units("", "deg")
    ('mm/mm', 'EI/L²', '1/deg')
    """
    mine = result or "1"
    if key == "unit of the key":
        return f"{mine} per unit of the key"
    return f"{mine}/{key}" if key else mine


def parse_case(result: str) -> dict[str, float]:
    """The load case of a design's result ``QUANTITY@KEY=V,...``: Fe and Fc (0 when left out)
    and every other key set for that case.

    Examples
    --------
    >>> parse_case("ux@Fe=1,load.angle=90")
    {'Fe': 1.0, 'Fc': 0.0, 'load.angle': 90.0}
    >>> parse_case("pressure1@Fe=1,ux=0.02")   # a pressure's case: Fc is what it solves for
    {'Fe': 1.0, 'ux': 0.02}
    """
    quantity, _, keys = result.partition("@")
    case = {"Fe": 0.0} if quantity.startswith("pressure") else {"Fe": 0.0, "Fc": 0.0}
    for item in filter(None, (part.strip() for part in keys.split(","))):
        name, _, value = item.partition("=")
        case[name.strip()] = float(value)
    return case


def case_words(case: dict[str, float]) -> str:
    """A load case in words, a pressure's target in mm.

    Examples
    --------
    >>> case_words({"Fe": 3.0, "Fc": 10.0, "load.angle": 90.0})
    'Fe = 3 N, Fc = 10 N, load.angle = 90°'
    >>> case_words({"Fe": 1.0, "ux": 0.02})
    'Fe = 1 N, ux = 20 mm'
    """
    units = {"Fe": " N", "Fc": " N", "load.angle": "°"}
    return ", ".join(f"{k} = {v * MM:g} mm" if k in TARGETS else f"{k} = {v:g}{units.get(k, '')}"
                     for k, v in case.items())


def grid_index(case: dict[str, float], workspace: xr.Dataset) -> tuple[int, int] | None:
    """Where ``case`` is on the workspace's (Fe, Fc) grid; None when it sets another key
    (the workspaces are of the config's load) or its Fe or Fc is no grid value."""
    if set(case) != {"Fe", "Fc"}:
        return None
    index = []
    for axis in ("Fe", "Fc"):
        values = np.asarray(workspace[axis].values, dtype=float)
        near = np.flatnonzero(np.isclose(values, case[axis], rtol=ON_GRID_RTOL, atol=1e-12))
        if near.size == 0:
            return None
        index.append(int(near[0]))
    return index[0], index[1]


def limit_status(limit: dict[str, Any], value: float, met: bool) -> str:
    """``violated`` when not ``met``, ``active`` when met within :data:`ACTIVE_RTOL` of the
    bound, else ``met``.

    Examples
    --------
    >>> limit_status({"bound": 0.02}, 0.0200000001, True)
    'active'
    >>> limit_status({"bound": 0.02}, 0.01, True)
    'met'
    """
    if not met:
        return "violated"
    bound = float(limit["bound"])
    close = abs(value - bound) <= ACTIVE_RTOL * (abs(bound) or 1.0)
    return "active" if close else "met"


def _start_met(limit: dict[str, Any]) -> bool:
    """Whether the start met ``limit`` (design.json states it of the optimum alone), by the
    design's own rule: past the bound by at most 1e-6 of it (not where its case failed)."""
    if limit["start_value"] is None:
        return False
    over = limit["start_value"] - limit["bound"]
    if limit["sense"] == ">=":
        over = -over
    return max(over, 0.0) / (abs(limit["bound"]) or 1.0) <= 1e-6


def _shown(result: dict[str, Any]) -> dict[str, Any]:
    """A result's values in the page's units (the start None where its case failed), its
    case and units."""
    factor, units = result_units(str(result["units"]))
    start = None if result["start_value"] is None else result["start_value"] * factor
    return {"result": result["result"], "quantity": result["quantity"], "units": units,
            "case": case_words({k: v for k, v in parse_case(str(result["result"])).items()
                                if not (result["quantity"] == "volume" and k == "Fc")}),
            "start": start, "optimum": result["value"] * factor,
            "change": None if start is None else result["value"] * factor - start}


def key_rows(content: dict[str, Any]) -> list[dict[str, Any]]:
    """Each varied key: its bounds, start and optimum in the page's units, and whether the
    optimum is at a bound."""
    rows = []
    for key, (low, high) in content["bounds"].items():
        factor, units = key_units(key)
        value = content["optimum"][key]
        at = ("low" if abs(value - low) <= AT_BOUND_RTOL * (high - low)
              else "high" if abs(value - high) <= AT_BOUND_RTOL * (high - low) else "")
        rows.append({"key": key, "units": units, "low": low * factor, "high": high * factor,
                     "start": content["start"][key] * factor, "optimum": value * factor,
                     "at": at})
    return rows


def verdict(content: dict[str, Any]) -> dict[str, Any]:
    """The verdict of the page: the objective, each limit with its status at the start and
    at the optimum, the keys, the gradient check and the cost, all from design.json.

    Parameters
    ----------
    content : dict
        design.json (:func:`read_design`).

    Returns
    -------
    dict
        ``objective`` (``start``, ``optimum`` in the page's units, ``units``, ``case``...),
        ``limits`` (the same with ``bound``, ``sense``, ``status``, ``start_status``),
        ``key_rows`` (:func:`key_rows`), ``violated``, ``start_violated`` (counts),
        ``headline``, ``bad``, ``stable``, ``gradient_error``, ``gradient_method``,
        ``evaluations``, ``wall_time`` [s], ``sense``.
    """
    limits = []
    for limit in content["constraints"]:
        row = _shown(limit)
        factor, _ = result_units(str(limit["units"]))
        row.update(sense="≤" if limit["sense"] == "<=" else "≥",
                   bound=limit["bound"] * factor,
                   status=limit_status(limit, limit["value"], bool(limit.get("met"))),
                   start_status="met" if _start_met(limit) else
                   "no value" if limit["start_value"] is None else "violated")
        limits.append(row)
    violated = sum(row["status"] == "violated" for row in limits)
    start_violated = sum(row["start_status"] != "met" for row in limits)
    stable = content["stable"] is True
    if violated:
        headline = f"The optimum violates {violated} of its {len(limits)} limits"
    elif not stable:
        headline = "The optimum meets its limits but is not certified stable at every case"
    else:
        headline = ("The optimum meets every limit and is stable at every case" if limits
                    else "The optimum is stable at every case (no limits)")
    return {
        "sense": content["sense"], "objective": _shown(content["objective"]), "limits": limits,
        "start_violated": start_violated, "key_rows": key_rows(content), "violated": violated,
        "stable": stable,
        "headline": headline, "bad": bool(violated) or not stable,
        "gradient_error": content["gradient_check"].get("max_relative_error"),
        "gradient_method": content["gradient_check"].get("method", ""),
        "evaluations": content["evaluations"], "wall_time": content["wall_time"],
    }


def sensitivity_rows(content: dict[str, Any]) -> list[dict[str, Any]]:
    """The sensitivities at the optimum, one row per result (objective first) and key.

    Each row holds ``per_unit``, d(result)/d(key) in the page's units of both (mm per mm for
    a length against a length), and ``over_range``, the same times the key's bound width,
    ``sensitivity x (high - low)`` in the result's page units: the change over the key's whole
    range, to first order. ``largest`` marks the key with the largest ``|over_range|`` of its
    result.

    Parameters
    ----------
    content : dict
        design.json (:func:`read_design`).

    Returns
    -------
    list of dict
    """
    results = [("objective", content["objective"])]
    results += [("limit", limit) for limit in content["constraints"]]
    rows = []
    for role, result in results:
        factor, units = result_units(str(result["units"]))
        mine = []
        for key, (low, high) in content["bounds"].items():
            key_factor, key_unit = key_units(key)
            sensitivity = result["sensitivities"][key]
            mine.append({
                "role": role, "result": result["result"], "key": key,
                "per_unit": sensitivity * factor / key_factor,
                "per_unit_units": per_units(units, key_unit),
                "over_range": sensitivity * (high - low) * factor, "units": units,
                "width": (high - low) * key_factor, "key_units": key_unit,
            })
        largest = max(mine, key=lambda r: abs(r["over_range"]))
        for row in mine:
            row["largest"] = row is largest and len(mine) > 1
        rows += mine
    return rows


def start_rows(content: dict[str, Any]) -> list[dict[str, Any]]:
    """Every start's end: its keys' values (page units), objective, violation and flags."""
    keys = list(content["bounds"])
    factor, _ = result_units(str(content["objective"]["units"]))
    rows = []
    for number, start in enumerate(content["starts"], 1):
        values = start.get("values", [])
        shown = [v * key_units(k)[0] if is_number(v) else None
                 for k, v in zip(keys, values, strict=False)]
        objective = start.get("objective")
        rows.append({
            "number": number, "point": shown,
            "objective": objective * factor if is_number(objective) else None,
            "violation": start.get("violation"), "feasible": start.get("feasible") is True,
            "stable": start.get("stable") is True, "message": str(start.get("message", "")),
        })
    return rows


@dataclass(frozen=True)
class Robots:
    """The start's and the optimum's workspaces, read.

    Attributes
    ----------
    start, optimum : xarray.Dataset
        The two files (workspace.nc's schema), over (Fe, Fc).
    """

    start: xr.Dataset
    optimum: xr.Dataset

    def items(self) -> list[tuple[str, xr.Dataset]]:
        """The two workspaces by name, start first."""
        return [("start", self.start), ("optimum", self.optimum)]


def read_workspaces(run_dir: Path) -> Robots | str | None:
    """The two workspaces of a design folder, None when either file is missing, and why they
    are not drawn when they are not over (Fe, Fc) alone (a study of three chambers: its 3D
    page is that of ``softreach run design.toml``).

    Raises
    ------
    ReportError
        A file is there but unreadable or without tips x and z.
    """
    paths = [Path(run_dir) / name for name in (DESIGN_START, DESIGN_OPTIMUM)]
    if not all(p.is_file() for p in paths):
        return None
    read = []
    for path in paths:
        try:
            with xr.open_dataset(path) as dataset:
                read.append(dataset.load())
        except (OSError, ValueError) as exc:
            raise ReportError(str(path), "unreadable", f"a workspace.nc ({exc})") from None
        dims = read[-1]["x"].dims if "x" in read[-1] and "z" in read[-1] else None
        require(dims is not None and "Fe" in dims, path, "x, z", dims, "tips over Fe, ...")
        if dims != ("Fe", "Fc"):
            return (f"The workspaces are over {', '.join(dims)}: this page draws (Fe, Fc) "
                    f"studies only; `softreach run {DESIGNED}` gives the optimum's own page.")
    return Robots(*read)


def _converged(workspace: xr.Dataset) -> np.ndarray:
    """(Fe, Fc) bool: the case converged (all when the file does not say)."""
    if "converged" not in workspace:
        return np.ones(workspace["x"].shape, dtype=bool)
    return np.asarray(workspace["converged"].values) == 1


def _legend_below(ax: Axes) -> None:
    """The legend under the axes: inside, it would hide a workspace wherever it lies."""
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)


def tips_panel(ax: Axes, robots: Robots, index: tuple[int, int] | None) -> None:
    """Tip x-z of every grid case of both robots, a line per Fe through the Fc values (the
    cases that did not converge left out and crossed), the objective's case starred."""
    for name, ws in robots.items():
        converged = _converged(ws)
        x = np.where(converged, ws["x"].values, np.nan) * MM
        z = np.where(converged, ws["z"].values, np.nan) * MM
        for k in range(x.shape[0]):
            ax.plot(x[k], z[k], STYLES[name], color=COLOURS[name], lw=1.1, marker=".", ms=3,
                    gid=name, label=f"{name}, a line per Fe" if k == 0 else "_nolegend_")
        failed = ~converged
        if failed.any():
            ax.plot(ws["x"].values[failed] * MM, ws["z"].values[failed] * MM, ls="none",
                    **FAILED, label=f"{name}, not converged")
        if index is not None:
            ax.plot(ws["x"].values[index] * MM, ws["z"].values[index] * MM, "*", ms=13,
                    color=COLOURS[name], mec="k", mew=0.8, gid=f"{name} case",
                    label=f"{name} at the objective's case")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("tip x [mm]")
    ax.set_ylabel("tip z [mm]")
    ax.set_title("Workspaces over the grid")
    _legend_below(ax)


def rods_panel(ax: Axes, robots: Robots, index: tuple[int, int]) -> None:
    """The centrelines of both robots at the objective's load case, clamp at the origin."""
    for name, ws in robots.items():
        line = ws["centerline"].values[index] * MM
        ax.plot(line[:, 0], line[:, 2], STYLES[name], color=COLOURS[name], lw=2, gid=name,
                label=name)
        ax.plot(line[-1, 0], line[-1, 2], "*", ms=13, color=COLOURS[name], mec="k", mew=0.8)
    ax.plot([0.0], [0.0], "ks", ms=5, label="clamp")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title("Rods at the objective's case")
    _legend_below(ax)


def workspace_figure(robots: Robots, index: tuple[int, int] | None) -> Figure:
    """The two workspaces overlaid and, when ``index`` is a grid case with centrelines in
    both files, the two rods at it.

    Parameters
    ----------
    robots : Robots
    index : tuple of int, optional
        (Fe, Fc) index of the objective's load case; None when it is not on the grid.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rods = index is not None and all("centerline" in ws for _, ws in robots.items())
    with matplotlib.rc_context(FONT):
        fig = new_figure(8.0 if rods else 5.0, 4.2)
        tips_panel(fig.add_subplot(1, 2 if rods else 1, 1), robots, index)
        if rods:
            rods_panel(fig.add_subplot(1, 2, 2), robots, index)
    return fig


def figure(robots: Robots | str | None, content: dict[str, Any], stage: Path,
           formats: tuple[str, ...]) -> dict[str, Any]:
    """Draw the page's figure into ``stage``; what the page says of it (``file`` None when
    the workspaces are missing)."""
    case = parse_case(str(content["objective"]["result"]))
    words = case_words(case)
    if robots is None:
        return {"file": None, "note": f"{DESIGN_START} or {DESIGN_OPTIMUM} is missing from "
                "the folder: no workspace is drawn."}
    if isinstance(robots, str):
        return {"file": None, "note": robots}
    index = grid_index(case, robots.start)
    rods = index is not None and all("centerline" in ws for _, ws in robots.items())
    fig = workspace_figure(robots, index)
    save(fig, stage / f"{FIGURE}.png", formats)
    where = (f"The objective's case ({words}) is starred on both." if index is not None else
             f"The objective's case ({words}) is not on the grid: it is not marked and no rod "
             "is drawn.")
    rod = (" Right: the two rods' centrelines at that case, from the workspaces' centerline."
           if rods else "" if index is None else " The workspaces hold no centerline: no rod "
           "is drawn.")
    return {
        "file": f"{FIGURE}.png", "note": None,
        "caption": f"Left: the tip (x, z) of every case of the grid, from {DESIGN_START} "
                   f"(start, blue, solid) and {DESIGN_OPTIMUM} (optimum, orange, dashed), a "
                   f"line per Fe through the Fc values; equal axes. {where}{rod}",
        "others": [(fmt, f"{FIGURE}.{fmt}") for fmt in formats if fmt != "png"],
    }


def build_design_page(run_dir: Path, out: Path, *, formats: tuple[str, ...] = FORMATS
                      ) -> Path:
    """Write ``out/index.html``: the page of a ``softreach design`` folder.

    The page (self-contained: relative links, no scripts, no network) states first the
    objective at the start and at the optimum, each limit against its bound (met, active or
    violated), the keys, the gradient check, the evaluations and the wall time; then the two
    workspaces overlaid with the rods at the objective's case, the sensitivities at the
    optimum, every start's end and links to the files. It is put in place only when complete.

    Parameters
    ----------
    run_dir : Path
        The folder of ``softreach design ... --out DIR``: ``design.json`` and, when present,
        ``design.toml``, ``workspace_start.nc`` and ``workspace_optimum.nc``.
    out : Path
        The page's folder (created).
    formats : tuple of str, optional
        Formats of the figure, some of :data:`reports.figures.FORMATS` with ``png``.

    Returns
    -------
    Path
        ``out/index.html``.

    Raises
    ------
    ReportError
        design.json is missing, unreadable or not of the schema; a workspace is there but
        unreadable.
    """
    content = read_design(Path(run_dir))
    robots = read_workspaces(Path(run_dir))
    present = {name: (Path(run_dir) / name).is_file()
               for name in (DESIGN, DESIGNED, DESIGN_START, DESIGN_OPTIMUM)}
    return staged(Path(out), lambda stage: _page(content, robots, present, stage, formats))


def _page(content: dict[str, Any], robots: Robots | str | None, present: dict[str, bool],
          stage: Path, formats: tuple[str, ...]) -> Path:
    """The page and its figure, written into ``stage``."""
    answer = verdict(content)
    objective = answer["objective"]
    page = environment().get_template("design.html").render(
        title=f"Design: {content['sense']} {objective['result']}",
        verdict=answer,
        figure=figure(robots, content, stage, formats),
        sensitivities=sensitivity_rows(content),
        keys=list(content["bounds"]),
        key_units=[key_units(k)[1] for k in content["bounds"]],
        starts=start_rows(content),
        objective_units=objective["units"],
        model=content.get("model", ""),
        version=content.get("softreach_version", ""),
        files=present,
        design=DESIGN,
    )
    (stage / REPORT_INDEX).write_text(page, encoding="utf-8")
    return stage / REPORT_INDEX
