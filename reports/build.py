"""Build ``DIR/report/index.html`` and its PNG figures from the result files of a run folder.

The report never runs a solver: every number on the page is read from, or computed from, the
files in the run folder (``workspace.nc``, ``fit.json``, ``validation.nc``, ``fem/*.vtu``).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from reports import figures, render3d
from reports.data import (
    STABILITY_VARS,
    RunData,
    converged_grid,
    finite_or_none,
    flag_names,
    load_run,
    output_on_grid,
    stability_grids,
    surrogate_on_grid,
    tip_xz,
)
from reports.html import render_page

MAX_FEM_RENDERS = 3
"""At most this many FEM meshes are rendered: converged points first, the most loaded first."""

MAX_FAILED_ROWS = 60
"""Rows of the table of non-converged rod cases shown before it is cut."""

ROBOT_ATTRS = (
    ("length", "length", "m"),
    ("bending_stiffness", "bending stiffness EI", "N m²"),
    ("axial_stiffness", "axial stiffness EA", "N"),
    ("shear_stiffness", "shear stiffness", "N"),
    ("chamber_area", "chamber area", "m²"),
    ("chamber_offset", "chamber offset a", "m"),
    ("torsion_stiffness", "torsion stiffness GJ", "N m²"),
    ("linear_density", "linear density", "kg/m"),
)
"""Global attributes of ``workspace.nc`` shown as the robot's properties."""

SOLVER_ATTRS = ("elements", "constitutive", "actuation")
"""Global attributes of ``workspace.nc`` shown as solver settings."""

SOLVER_SECTIONS = ("solver", "numerics")
"""Top-level config sections shown again under solver settings when present."""


@dataclass
class FigureEntry:
    """One picture of the page.

    Attributes
    ----------
    file : str
        PNG file name, relative to the report folder.
    title : str
        Heading shown above the picture.
    caption : str
        What the picture shows.
    """

    file: str
    title: str
    caption: str


def _flatten(value: Any, prefix: str = "") -> list[tuple[str, str]]:
    """Dotted keys and JSON-encoded leaf values of a nested config."""
    if isinstance(value, dict) and value:
        rows: list[tuple[str, str]] = []
        for key, item in value.items():
            rows += _flatten(item, f"{prefix}.{key}" if prefix else str(key))
        return rows
    text = value if isinstance(value, str) else json.dumps(value)
    return [(prefix, text)]


def _config_sections(config: dict[str, Any]) -> list[dict[str, Any]]:
    """The config as a list of top-level sections, each with its flattened rows."""
    sections = []
    loose = [(k, v) for k, v in config.items() if not isinstance(v, dict)]
    if loose:
        sections.append({"name": "(top level)", "rows": _flatten(dict(loose))})
    for key, value in config.items():
        if isinstance(value, dict):
            sections.append({"name": str(key), "rows": _flatten(value, str(key))})
    return sections


def _attr_rows(attrs: dict[str, Any], word: str, source: str) -> list[dict[str, Any]]:
    """Rows (source, name, value) of the attributes whose name contains ``word``."""
    return [
        {"source": source, "name": k, "value": v}
        for k, v in attrs.items()
        if word in k.lower() and k != "config"
    ]


def _versions(data: RunData) -> list[dict[str, Any]]:
    """Versions recorded by each stage."""
    rows = _attr_rows(data.workspace.attrs, "version", "workspace.nc")
    if data.fit is not None:
        rows += _attr_rows(data.fit, "version", "fit.json")
    if data.validation is not None:
        rows += _attr_rows(data.validation.attrs, "version", "validation.nc")
    return rows


def _timings(data: RunData) -> list[dict[str, Any]]:
    """Timings recorded by each stage, with per-case averages where the count is known."""
    rows = []
    n_cases = int(np.prod([data.workspace.sizes[d] for d in ("Fe", "Fc")]))
    for k, v in data.workspace.attrs.items():
        if "time" in k.lower() and finite_or_none(v) is not None:
            rows.append(
                {
                    "source": "workspace.nc",
                    "name": k,
                    "value": float(v),
                    "note": f"{n_cases} rod cases: {float(v) / n_cases * 1e3:.3g} ms of wall time "
                    "per case",
                }
            )
    if data.fit is not None:
        for k, v in data.fit.items():
            if "time" in k.lower() and finite_or_none(v) is not None:
                rows.append({"source": "fit.json", "name": k, "value": float(v), "note": ""})
    if data.validation is not None:
        val = data.validation
        for k, v in val.attrs.items():
            if "time" in k.lower() and finite_or_none(v) is not None:
                rows.append({"source": "validation.nc", "name": k, "value": float(v), "note": ""})
        if "wall_time" in val:
            wall = val["wall_time"].values.astype(float)
            rows.append(
                {
                    "source": "validation.nc",
                    "name": "sum of wall_time",
                    "value": float(np.nansum(wall)),
                    "note": f"FEM points: {wall.size}, slowest {np.nanmax(wall):.3g} s",
                }
            )
    return rows


def _robot(data: RunData) -> list[dict[str, Any]]:
    """The robot's properties from the global attributes of ``workspace.nc``."""
    attrs = data.workspace.attrs
    return [
        {"name": label, "value": attrs[key], "unit": unit, "key": key}
        for key, label, unit in ROBOT_ATTRS
        if key in attrs
    ]


def _solver(data: RunData) -> dict[str, Any]:
    """Solver settings, and iteration and residual statistics of the converged cases."""
    ws = data.workspace
    rows = [{"name": k, "value": ws.attrs[k]} for k in SOLVER_ATTRS if k in ws.attrs]
    for section in SOLVER_SECTIONS:
        if isinstance(data.config.get(section), dict):
            rows += [{"name": k, "value": v} for k, v in _flatten(data.config[section], section)]
    ok = converged_grid(data)
    stats = []
    for name in ("iterations", "residual"):
        if name in ws and ok.any():
            values = ws[name].transpose("Fe", "Fc").values.astype(float)[ok]
            stats.append(
                {
                    "name": name,
                    "units": ws[name].attrs.get("units", ""),
                    "min": float(np.nanmin(values)),
                    "median": float(np.nanmedian(values)),
                    "max": float(np.nanmax(values)),
                }
            )
    return {"rows": rows, "stats": stats}


def _convergence(data: RunData) -> dict[str, Any]:
    """Counts of converged cases and the list of those that did not converge."""
    ws = data.workspace
    ok = converged_grid(data)
    fe, fc = ws["Fe"].values, ws["Fc"].values
    failed = []
    for i, j in zip(*np.nonzero(~ok), strict=True):
        failed.append(
            {
                "Fe": float(fe[i]),
                "Fc": float(fc[j]),
                "iterations": ws["iterations"].values[i, j] if "iterations" in ws else None,
                "residual": ws["residual"].values[i, j] if "residual" in ws else None,
            }
        )
    return {
        "total": int(ok.size),
        "converged": int(ok.sum()),
        "has_flag": "converged" in ws,
        "failed": failed[:MAX_FAILED_ROWS],
        "failed_cut": max(len(failed) - MAX_FAILED_ROWS, 0),
    }


def _grid(data: RunData) -> list[dict[str, Any]]:
    """The swept axes: name, units, range and count."""
    rows = []
    for dim in ("Fe", "Fc"):
        values = data.workspace[dim].values.astype(float)
        rows.append(
            {
                "name": dim,
                "units": data.workspace[dim].attrs.get("units", ""),
                "long_name": data.workspace[dim].attrs.get("long_name", ""),
                "min": float(values.min()),
                "max": float(values.max()),
                "n": values.size,
            }
        )
    return rows


def _cases(data: RunData) -> list[dict[str, Any]]:
    """Every rod case: loads, tip position and displacement, solver outcome."""
    ws = data.workspace
    fe, fc = ws["Fe"].values, ws["Fc"].values
    arrays = {
        k: output_on_grid(data, k)
        for k in ("x", "z", "ux", "uz", "iterations", "residual", "stability_margin")
        if k in ws
    }
    ok = converged_grid(data)
    # The pressure of each Fc as the sweep wrote it (workspace.nc chamber_pressure [Pa]); the
    # report does not convert forces to pressures itself.
    pressure = (
        ws["chamber_pressure"].values.astype(float)
        if "chamber_pressure" in ws and ws["chamber_pressure"].dims == ("Fc",)
        else None
    )
    rows = []
    for i in range(fe.size):
        for j in range(fc.size):
            row = {k: v[i, j] for k, v in arrays.items()}
            row.update(Fe=float(fe[i]), Fc=float(fc[j]), converged=bool(ok[i, j]))
            if "stable" in ws:
                row["stable"] = bool(ws["stable"].values[i, j] == 1)
            if pressure is not None:
                row["pressure"] = float(pressure[j])
            rows.append(row)
    return rows


def _stability(data: RunData) -> dict[str, Any]:
    """Counts, margin range and critical loads of the stability variables of ``workspace.nc``.

    Every number is the file's: the cases are counted by its ``stable`` and ``status`` (or
    ``converged``) flags, the margin range is that of its ``stability_margin`` and the critical
    loads are its finite ``critical_Fe`` entries.
    """
    ws = data.workspace
    grids = stability_grids(data)
    if grids is None:
        return {"available": False, "missing": [v for v in STABILITY_VARS if v not in ws]}
    fe, fc = ws["Fe"].values.astype(float), ws["Fc"].values.astype(float)
    finite = np.isfinite(grids.margin)
    extremes = {}
    for key, pick in (("min", np.nanargmin), ("max", np.nanargmax)):
        if finite.any():
            i, j = np.unravel_index(pick(grids.margin), grids.margin.shape)
            extremes[key] = {"value": float(grids.margin[i, j]), "Fe": fe[i], "Fc": fc[j]}
        else:
            extremes[key] = None
    by_status = []
    if "status" in ws and grids.failed.any():
        names = flag_names(dict(ws["status"].attrs))
        codes = output_on_grid(data, "status")[grids.failed].astype(int)
        for code, count in zip(*np.unique(codes, return_counts=True), strict=True):
            by_status.append(
                {"code": int(code), "name": names.get(int(code), ""), "count": int(count)}
            )
    protocol = ws.attrs.get("loading_protocol")
    return {
        "available": True,
        "protocol": str(protocol).strip().rstrip(".") if protocol is not None else None,
        "total": int(grids.margin.size),
        "stable": int(grids.stable.sum()),
        "unstable": int(grids.unstable.sum()),
        "failed": int(grids.failed.sum()),
        "by_status": by_status,
        "margin_meaning": str(ws["stability_margin"].attrs.get("long_name", "")),
        "min": extremes["min"],
        "max": extremes["max"],
        "has_critical": "critical_Fe" in ws,
        "n_fc": int(fc.size),
        "critical": grids.critical,
    }


def _term_label(term: str) -> str:
    """Readable monomial label: ``Fe^2*Fc`` becomes ``Fe²·Fc``."""
    superscripts = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")
    parts = []
    for factor in term.split("*"):
        base, _, power = factor.partition("^")
        parts.append(base.strip() + power.strip().translate(superscripts))
    return "·".join(parts)


def _fit(data: RunData) -> dict[str, Any] | None:
    """Fit summaries, coefficient tables and a recomputed RMSE for each output."""
    if data.fit is None:
        return None
    ok = converged_grid(data)
    outputs = []
    for name, out in data.fit["outputs"].items():
        recomputed = None
        if name in data.workspace:
            err = surrogate_on_grid(data, name) - output_on_grid(data, name)
            err = err[ok & np.isfinite(err)]
            recomputed = float(np.sqrt(np.mean(err**2))) if err.size else None
        stored = finite_or_none(out.get("rmse"))
        agrees = (
            recomputed is not None
            and stored is not None
            and abs(recomputed - stored) <= 0.02 * stored + 1e-12
        )
        coefs = [
            {"index": k, "term": _term_label(t), "value": c}
            for k, (t, c) in enumerate(zip(out["terms"], out["coefficients"], strict=True))
        ]
        cv = out.get("cv") or {}
        interp = out.get("interpolation") or {}
        extrap = out.get("extrapolation") or {}
        box = extrap.get("inner_box") or {}
        outputs.append(
            {
                "name": name,
                "order": out.get("order"),
                "units": out.get("units", ""),
                "rmse": stored,
                "max_abs_error": out.get("max_abs_error"),
                "r2": out.get("r2"),
                "cond": out.get("cond"),
                "rank": out.get("rank"),
                "n_terms": len(coefs),
                "recomputed_rmse": recomputed,
                "agrees": agrees,
                "coef_rows": [coefs[k : k + 5] for k in range(0, len(coefs), 5)],
                "cv_method": cv.get("method", ""),
                "cv": [
                    {"order": o, "rmse": r}
                    for o, r in zip(cv.get("orders", []), cv.get("rmse", []), strict=False)
                ],
                "interp": {k: interp.get(k) for k in ("held_out", "rmse", "max_abs_error")},
                "extrap": {k: extrap.get(k) for k in ("rmse", "max_abs_error")},
                "box": box if box.get("Fe") and box.get("Fc") else None,
                "has_points": bool(interp.get("points")),
            }
        )
    scaling = [
        {"name": k, "center": v.get("center"), "half_range": v.get("half_range")}
        for k, v in (data.fit.get("scaling") or {}).items()
        if isinstance(v, dict)
    ]
    cases = data.fit.get("cases") if isinstance(data.fit.get("cases"), dict) else {}
    known = {"softreach_version", "source", "inputs", "scaling", "outputs", "cases"}
    extra = {k: v for k, v in data.fit.items() if k not in known}
    return {
        "source": data.fit.get("source", ""),
        "inputs": data.fit.get("inputs", []),
        "scaling": scaling,
        "outputs": outputs,
        "cases": [{"name": k, "value": v} for k, v in cases.items()],
        "extra": _flatten(extra) if extra else [],
        "csv": (data.run_dir / "coefficients.csv").is_file(),
    }


def _validation(data: RunData) -> dict[str, Any] | None:
    """Rod-vs-FEM rows and summary."""
    val = data.validation
    if val is None:
        return None
    keys = [str(k) for k in val.variables if val[k].dims == ("point",)]
    rows = []
    for p in range(val.sizes["point"]):
        row = {k: val[k].values[p] for k in keys}
        row["converged"] = int(row["converged"]) == 1
        row["reason"] = str(row.get("reason", ""))
        rows.append(row)
    ok = np.array([r["converged"] for r in rows], dtype=bool)
    err = val["tip_error"].values.astype(float)
    pct = (
        val["tip_error_percent_length"].values.astype(float)
        if ("tip_error_percent_length" in val)
        else np.full(err.shape, np.nan)
    )
    good = ok & np.isfinite(err)
    return {
        "rows": rows,
        "n": len(rows),
        "converged": int(ok.sum()),
        "max_error": float(err[good].max()) if good.any() else None,
        "mean_error": float(err[good].mean()) if good.any() else None,
        "max_percent": float(np.nanmax(pct[good])) if good.any() else None,
        "mesh_size": val.attrs.get("mesh_size"),
        "missing_vtu": data.missing_vtu,
    }


def _renders(data: RunData, out: Path, fe_index: int) -> tuple[list[FigureEntry], list[str]]:
    """PyVista renders; a failing render is reported on the page instead of the picture."""
    entries: list[FigureEntry] = []
    errors: list[str] = []
    fe = float(data.workspace["Fe"].values[fe_index])
    if "centerline" not in data.workspace:
        errors.append("No rod render: workspace.nc has no centerline.")
    else:
        try:
            render3d.rod_family(data, out / "render_rods.png", fe_index)
            entries.append(
                FigureEntry(
                    "render_rods.png",
                    "Deformed rods (3D render)",
                    f"Centrelines of workspace.nc at Fe = {fe:.3g} N drawn as tubes coloured by "
                    "Fc (tube radius for visibility, not to scale); grey spheres are the tips of "
                    "every case; red tubes did not converge.",
                )
            )
        except (RuntimeError, OSError, ImportError, ValueError) as exc:
            errors.append(f"rod render failed: {exc}")
    order = sorted(
        range(len(data.vtu_files)),
        key=lambda k: (not _point_converged(data, k), -_point_load(data, k)),
    )
    for k in order[:MAX_FEM_RENDERS]:
        vtu, point = data.vtu_files[k], data.vtu_points[k]
        name = f"render_fem_{k}.png"
        try:
            caption = render3d.fem_module(data, vtu, out / name, point)
        except (RuntimeError, OSError, ImportError, ValueError) as exc:
            errors.append(f"FEM render of {vtu.name} failed: {exc}")
            continue
        status = "" if _point_converged(data, k) else " This FEM point did NOT converge."
        entries.append(
            FigureEntry(name, f"FEM module {vtu.name} (3D render)", f"{caption}.{status}")
        )
    return entries, errors


def _point_load(data: RunData, k: int) -> float:
    """Fe + Fc of the validation point of the k-th .vtu file (0 if unknown), N."""
    point = data.vtu_points[k]
    if point is None or data.validation is None:
        return 0.0
    return float(data.validation["Fe"].values[point] + data.validation["Fc"].values[point])


def _point_converged(data: RunData, k: int) -> bool:
    """Whether the validation point of the k-th existing .vtu file converged."""
    point = data.vtu_points[k]
    if point is None or data.validation is None:
        return False
    return int(data.validation["converged"].values[point]) == 1


def _add_figure(
    entries: dict[str, FigureEntry],
    out: Path,
    name: str,
    title: str,
    caption: str,
    draw: Callable[[Path], None],
) -> None:
    """Write one figure with ``draw`` and describe it under its name.

    Parameters
    ----------
    entries : dict of str to FigureEntry
        The figures written so far; ``entries[name]`` is set.
    out : Path
        Report folder; the figure is written to ``out / f"{name}.png"``.
    name : str
        Name of the figure, also the stem of its PNG file.
    title : str
        Heading shown above the picture.
    caption : str
        What the picture shows.
    draw : callable
        Writes the figure to the path it is given.
    """
    file = f"{name}.png"
    draw(out / file)
    entries[name] = FigureEntry(file, title, caption)


def _figures(data: RunData, out: Path, fe_index: int) -> dict[str, FigureEntry]:
    """Write the matplotlib figures and describe them."""
    fe = float(data.workspace["Fe"].values[fe_index])
    entries: dict[str, FigureEntry] = {}
    geometry = figures.robot_geometry(data)
    if geometry is not None:
        _add_figure(
            entries,
            out,
            "robot",
            "The module",
            "Drawn to scale: chamber positions from workspace.nc chamber_positions (section "
            "frame), bore and tube radii and length from the config; chamber 1 (red) carries Fc.",
            partial(figures.robot_sketch, geometry),
        )
    what = (
        "positions (workspace.nc x, z)"
        if tip_xz(data)[2]
        else "displacements (workspace.nc ux, uz: the file has no x, z)"
    )
    plots: list[tuple[bool, str, str, str, Callable[[RunData, Path], None]]] = [
        (
            "centerline" in data.workspace,
            "centerlines",
            "Centrelines at one tip load (study Fig. 4A)",
            f"Deformed centrelines (workspace.nc centerline) at Fe = {fe:.3g} N for every Fc, "
            "in the x–z plane; red circles mark the tips; dashed grey lines did not converge.",
            partial(figures.centerlines, fe_index=fe_index),
        ),
        (
            True,
            "workspace",
            "Tip workspace (study Fig. 4B)",
            f"Tip {what}; each line is one tip load Fe, the points along it "
            "are the chamber forces Fc; red crosses did not converge.",
            figures.workspace_lines,
        ),
        (
            stability_grids(data) is not None,
            "stability",
            "Stability map",
            "Colour: stability margin of each case (workspace.nc stability_margin, lowest "
            "eigenvalue of the tangent stiffness in units of EI/L²; below 0 unstable). Black "
            "circles: converged but unstable (stable = 0); red crosses: not converged. The black "
            "line with markers is critical_Fe, the first tip load along the load path at that "
            "Fc where stability is lost, marked by its critical_kind.",
            figures.stability_map,
        ),
        (
            data.fit is not None,
            "surfaces",
            "Fitted surfaces and rod data (study Fig. 5)",
            "Surfaces: the polynomials of fit.json (pipelines.surrogate.PolynomialSurrogate); "
            "blue points: rod data of workspace.nc.",
            figures.surfaces,
        ),
        (
            data.fit is not None,
            "cv",
            "Cross-validation error against order",
            "Cross-validation RMSE of each order tried (fit.json cv); the star marks the order "
            "used.",
            figures.cv_curves,
        ),
        (
            data.fit is not None,
            "error_maps",
            "Surrogate error maps",
            "|surrogate − rod| of the fit on the full grid at every converged case. The dashed "
            "box is the inner box of the extrapolation test (fitted inside, evaluated on the "
            "hatched rest); circles are the held-out points of the interpolation test when "
            "fit.json lists them.",
            figures.error_maps,
        ),
        (
            data.validation is not None,
            "validation_map",
            "Rod vs FEM tip error",
            "Tip error |u_FEM − u_rod| at each validation point over (Fe, Fc); red squares did "
            "not converge (their error is at a reduced load).",
            figures.validation_map,
        ),
        (
            data.validation is not None,
            "validation_tips",
            "Rod and FEM tip positions",
            "Rod (circles) and FEM (triangles) tip positions of validation.nc, over the rod "
            "workspace of workspace.nc.",
            figures.validation_tips,
        ),
    ]
    for wanted, name, title, caption, plot in plots:
        if wanted:
            _add_figure(entries, out, name, title, caption, partial(plot, data))
    return entries


def page_context(
    data: RunData,
    figs: dict[str, FigureEntry],
    renders: list[FigureEntry],
    render_errors: list[str],
) -> dict[str, Any]:
    """Gather every value the page shows.

    Parameters
    ----------
    data : RunData
        The loaded run.
    figs : dict of str to FigureEntry
        The matplotlib figures, by name.
    renders : list of FigureEntry
        The 3D renders.
    render_errors : list of str
        Messages of renders that failed.

    Returns
    -------
    dict
        Template variables of ``index.html``.
    """
    ws = data.workspace
    return {
        "title": str(ws.attrs.get("title", "") or "softreach run"),
        "run_name": data.run_dir.resolve().name,
        "sliced": [{"name": k, "value": v} for k, v in data.sliced.items()],
        "versions": _versions(data),
        "robot": _robot(data),
        "robot_config": _flatten(data.config["robot"], "robot")
        if isinstance(data.config.get("robot"), dict)
        else [],
        "grid": _grid(data),
        "config_sections": _config_sections(data.config),
        "config_json": json.dumps(data.config, indent=2, sort_keys=False),
        "solver": _solver(data),
        "timings": _timings(data),
        "convergence": _convergence(data),
        "cases": _cases(data),
        "stability": _stability(data),
        "figs": figs,
        "fit": _fit(data),
        "validation": _validation(data),
        "renders": renders,
        "render_errors": render_errors,
    }


def _replace_dir(new: Path, target: Path) -> None:
    """Put folder ``new`` at ``target``, removing an older ``target`` only after the swap."""
    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=".report-old-", dir=target.parent))
        os.replace(target, old / "report")
    os.replace(new, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def build_report(run_dir: Path, *, render_3d: bool = True) -> Path:
    """Write ``run_dir/report/index.html`` with its PNG figures beside it.

    The page is self-contained (relative image links, no scripts, no network) and is put in
    place only when complete: it is built in a temporary folder that replaces ``report/``.

    Parameters
    ----------
    run_dir : Path
        Run folder with ``workspace.nc`` and optionally ``fit.json``, ``validation.nc`` and the
        ``.vtu`` files listed there.
    render_3d : bool, optional
        Make the PyVista renders (default True).

    Returns
    -------
    Path
        The written ``index.html``.

    Raises
    ------
    reports.ReportError
        If ``workspace.nc`` is missing or unusable, or another result file is unreadable.
    """
    run_dir = Path(run_dir)
    data = load_run(run_dir)
    tmp = Path(tempfile.mkdtemp(prefix=".report-", dir=run_dir))
    tmp.chmod(0o755)
    try:
        fe_index = figures.pick_fe_index(data)
        figs = _figures(data, tmp, fe_index)
        if (run_dir / "coefficients.csv").is_file():
            shutil.copyfile(run_dir / "coefficients.csv", tmp / "coefficients.csv")
        renders, errors = _renders(data, tmp, fe_index) if render_3d else ([], [])
        html = render_page(page_context(data, figs, renders, errors))
        (tmp / "index.html").write_text(html, encoding="utf-8")
        _replace_dir(tmp, run_dir / "report")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return run_dir / "report" / "index.html"
