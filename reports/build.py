"""Build ``DIR/report/index.html`` and its figures from the result files of a run folder.

The report never runs a solver: every number on the page is read from, or computed from, the
files in the run folder (``workspace.nc``, ``fit.json``, ``validation.nc``, ``fem/*.vtu``,
``trajectory.nc``). The page opens with the findings; the configuration, solver settings,
timings and versions are in its appendix. Every figure is written as PNG (for the page), SVG
and PDF (for papers); the FEM meshes are copied with their points in the reference
configuration so that ParaView's Warp By Vector deforms them once.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import struct
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from reports import calibration, figures, findings, render3d
from reports.data import TRAJECTORY, RunData, finite_or_none, load_run
from reports.environment import current_environment, file_dates
from reports.fem_meshes import write_reference_vtu
from reports.grids import (
    STABILITY_VARS,
    converged_grid,
    flag_names,
    output_on_grid,
    stability_grids,
    surrogate_on_grid,
    tip_xz,
)
from reports.html import render_page, term_label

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

RESULT_FILES = ("workspace.nc", "validation.nc", "fit.json", "coefficients.csv", TRAJECTORY)
"""Result files whose versions and modification times the appendix lists."""

VALIDATION_COLUMNS = frozenset(
    {
        "Fe",
        "Fc",
        "pressure",
        "tip_error",
        "tip_error_percent_length",
        "dofs",
        "newton_iterations",
        "load_steps",
        "wall_time",
        "converged",
        "load_fraction",
        "reason",
        "vtu_file",
        "max_principal_stretch",
    }
    | {f"{side}_{q}" for side in ("fem", "rod") for q in ("x", "y", "z", "ux", "uy", "uz")}
    | {f"diff_{a}" for a in "xyz"}
)
"""Per-point variables of ``validation.nc`` with a place of their own on the page; any other
per-point variable is shown in an extra table (files written by later versions)."""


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
    formats : tuple of str
        Other formats written beside the PNG with the same stem (``svg``, ``pdf``).
    width : int or None
        Width to show it at [CSS px] (its size as designed), None for the PNG's own.
    """

    file: str
    title: str
    caption: str
    formats: tuple[str, ...] = figures.VECTOR_FORMATS
    width: int | None = None

    @property
    def others(self) -> list[tuple[str, str]]:
        """``(format, file name)`` of the other formats, e.g. ``("svg", "cv.svg")``."""
        stem = Path(self.file).stem
        return [(fmt, f"{stem}.{fmt}") for fmt in self.formats]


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
    if data.trajectory is not None:
        rows += _attr_rows(data.trajectory.attrs, "version", TRAJECTORY)
    return rows


def _environment(data: RunData) -> dict[str, Any]:
    """Software, commit, date and machine of this report build, and when each file was written.

    The stages record only their softreach version (``versions``); a stage version that
    differs from the installed softreach is flagged, since the packages listed are those of
    the report build.
    """
    env = current_environment()
    installed = env.packages[0][1] if env.packages else ""
    stages = _versions(data)
    mismatch = sorted(
        {str(r["value"]) for r in stages if r["name"] == "softreach_version"} - {installed}
    )
    return {
        "packages": env.packages,
        "python": env.python,
        "commit": env.commit,
        "date": env.date,
        "machine": env.machine,
        "stages": stages,
        "mismatch": mismatch,
        "written": file_dates(data.run_dir, RESULT_FILES),
    }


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
            {"index": k, "term": term_label(t), "value": c}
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
                "reason": findings.order_reason(data, name),
            }
        )
    scaling = [
        {"name": k, "center": v.get("center"), "half_range": v.get("half_range")}
        for k, v in (data.fit.get("scaling") or {}).items()
        if isinstance(v, dict)
    ]
    cases = data.fit.get("cases") if isinstance(data.fit.get("cases"), dict) else {}
    known = {"softreach_version", "source", "inputs", "scaling", "outputs", "cases", "study"}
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


IDENTIFIED_ATTRS = ("identified_rod", "geometric_rod", "identification_probes",
                    "identification_responses", "gain_law")
"""validation.nc attributes (JSON) shown in tables of their own."""


def _json_attr(val: Any, name: str) -> dict[str, Any]:
    try:
        return dict(json.loads(str(val.attrs.get(name, "{}"))))
    except (ValueError, TypeError):
        return {}


def _identified_rows(val: Any) -> list[dict[str, Any]]:
    """The identified rod's values beside the geometry-derived ones ([] when absent)."""
    identified, geometric = _json_attr(val, "identified_rod"), _json_attr(val, "geometric_rod")
    return [{"name": name, "units": entry.get("units", ""), "identified": entry.get("value"),
             "geometric": geometric.get(name, {}).get("value")}
            for name, entry in identified.items()]


def _gain_law_rows(val: Any) -> list[dict[str, Any]]:
    """The gain law's nodes: chamber force [N] and the two gains ([] when absent)."""
    law = _json_attr(val, "gain_law")
    if not law:
        return []
    return [{"Fc": fc, "bending": b, "axial": a} for fc, b, a in zip(
        law["chamber_force"]["value"], law["bending_gain"]["value"], law["axial_gain"]["value"],
        strict=True)]


def _band_rows(val: Any) -> list[dict[str, Any]]:
    """Per point, each rod's tip error [% of L] and its spread over the bands' variants."""
    rows = []
    for rod, name in figures.ROD_ERRORS.items():
        if f"{name}_low" not in val:
            continue
        for p in range(val.sizes["point"]):
            rows.append({"rod": rod,
                         "Fe": float(val["Fe"].values[p]), "Fc": float(val["Fc"].values[p]),
                         "value": float(val[name].values[p]),
                         "low": float(val[f"{name}_low"].values[p]),
                         "high": float(val[f"{name}_high"].values[p])})
    return rows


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
    extra = [
        {
            "name": k,
            "units": str(val[k].attrs.get("units", "")),
            "long_name": str(val[k].attrs.get("long_name", "")),
        }
        for k in keys
        if k not in VALIDATION_COLUMNS
        and k in val.data_vars
        and np.issubdtype(val[k].dtype, np.number)
    ]
    return {
        "rows": rows,
        "extra": extra,
        "attrs": [
            {"name": k, "value": v}
            for k, v in val.attrs.items()
            if k not in ("config", "vtu_files", "fem_geometry", *IDENTIFIED_ATTRS)
        ],
        "identified": _identified_rows(val),
        "gain_law": _gain_law_rows(val),
        "bands": _band_rows(val),
        "half_model": bool(int(val.attrs.get("half_model", 0))),
        "cause": findings.fem_cause(data),
        "n": len(rows),
        "converged": int(ok.sum()),
        "max_error": float(err[good].max()) if good.any() else None,
        "mean_error": float(err[good].mean()) if good.any() else None,
        "max_percent": float(np.nanmax(pct[good])) if good.any() else None,
        "mesh_size": val.attrs.get("mesh_size"),
        # files from before these attrs: the refinements were the mesh size there
        "chamber_mesh_size": val.attrs.get("chamber_mesh_size", val.attrs.get("mesh_size")),
        "corner_mesh_size": val.attrs.get("corner_mesh_size", val.attrs.get("mesh_size")),
        "missing_vtu": data.missing_vtu,
    }


def _renders(
    data: RunData, out: Path, fe_index: int, formats: tuple[str, ...]
) -> tuple[list[FigureEntry], list[str]]:
    """PyVista renders; a failing render is reported on the page instead of the picture."""
    others = tuple(f for f in formats if f != "png")
    entries: list[FigureEntry] = []
    errors: list[str] = []
    fe = float(data.workspace["Fe"].values[fe_index])
    if "centerline" not in data.workspace:
        errors.append("No rod render: workspace.nc has no centerline.")
    else:
        try:
            render3d.rod_family(data, out / "render_rods.png", fe_index, formats=others)
            entries.append(
                FigureEntry(
                    "render_rods.png",
                    "Deformed rods (3D render)",
                    f"Centrelines of workspace.nc at Fe = {fe:.3g} N drawn as tubes coloured by "
                    "Fc (tube radius for visibility, not to scale); grey spheres are the tips of "
                    "every case; red tubes did not converge.",
                    others,
                    RENDER_WIDTH,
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
            caption = render3d.fem_module(data, vtu, out / name, point, formats=others)
        except (RuntimeError, OSError, ImportError, ValueError) as exc:
            errors.append(f"FEM render of {vtu.name} failed: {exc}")
            continue
        status = "" if _point_converged(data, k) else " This FEM point did NOT converge."
        entries.append(
            FigureEntry(
                name,
                f"FEM module {vtu.name} (3D render)",
                f"{caption}.{status}",
                others,
                RENDER_WIDTH,
            )
        )
    return entries, errors


def _vtu_exports(data: RunData, out: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """Copies of the FEM meshes with reference points (``fem_point_XX.vtu``) in the report.

    Returns the rows of the files table (source, copy, what the source stores, field, load)
    and the messages of meshes that could not be copied.
    """
    rows: list[dict[str, Any]] = []
    errors: list[str] = []
    for vtu, point in zip(data.vtu_files, data.vtu_points, strict=True):
        name = f"fem_{vtu.stem}.vtu"
        try:
            info = write_reference_vtu(data, vtu, out / name)
        except (RuntimeError, OSError, ImportError, ValueError) as exc:
            errors.append(f"{vtu.name} not copied: {exc}")
            continue
        loads = ""
        if point is not None and data.validation is not None:
            loads = (
                f"Fe = {float(data.validation['Fe'].values[point]):.3g} N, "
                f"Fc = {float(data.validation['Fc'].values[point]):.3g} N"
            )
        rows.append(
            {
                "source": vtu.relative_to(data.run_dir).as_posix(),
                "file": name,
                "stored": info["stored"],
                "field": info["field"],
                "loads": loads,
                "size": (out / name).stat().st_size,
            }
        )
    return rows, errors


def _dynamics(data: RunData) -> dict[str, Any] | None:
    """Variables and final values of ``trajectory.nc``, when the run has one."""
    traj = data.trajectory
    if traj is None:
        return None
    time = traj["time"].values.astype(float)
    rows = []
    for name, var in traj.data_vars.items():
        final = None
        if var.dims == ("time",) and np.issubdtype(var.dtype, np.number):
            final = float(var.values[-1])
        rows.append(
            {
                "name": str(name),
                "dims": ", ".join(str(d) for d in var.dims),
                "units": str(var.attrs.get("units", "")),
                "long_name": str(var.attrs.get("long_name", "")),
                "final": final,
            }
        )
    return {
        "samples": int(time.size),
        "start": float(time.min()) if time.size else None,
        "end": float(time.max()) if time.size else None,
        "rows": rows,
        "attrs": [{"name": k, "value": v} for k, v in traj.attrs.items() if k != "config"],
    }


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
    draw: Callable[[], Figure],
    formats: tuple[str, ...],
) -> None:
    """Draw one figure, write it in ``formats`` and describe it under its name.

    Parameters
    ----------
    entries : dict of str to FigureEntry
        The figures written so far; ``entries[name]`` is set.
    out : Path
        Report folder; the figure is written to ``out / f"{name}.png"`` (and ``.svg``,
        ``.pdf`` beside it).
    name : str
        Name of the figure, also the stem of its files.
    title : str
        Heading shown above the picture.
    caption : str
        What the picture shows.
    draw : callable
        Returns the figure.
    formats : tuple of str
        Formats written (:data:`reports.figures.FORMATS`; PNG always, for the page).
    """
    file = f"{name}.png"
    figures.save(draw(), out / file, ("png", *(f for f in formats if f != "png")))
    width = round(png_size(out / file)[0] * CSS_PX_PER_INCH / figures.DPI)
    entries[name] = FigureEntry(
        file, title, caption, tuple(f for f in formats if f != "png"), width
    )


CSS_PX_PER_INCH = 120
"""CSS pixels per inch of a figure on the page: 1.25 times its printed size, so that its 9 pt
text reads like the page's own (PNG at 200 dpi stays sharp on high-density screens)."""

RENDER_WIDTH = 560
"""Width of a 3D render on the page [CSS px] (its PNG is larger, for zooming and print)."""


def png_size(path: Path) -> tuple[int, int]:
    """Width and height [pixels] of a PNG, from its IHDR chunk (PNG spec, 11.2.2).

    Parameters
    ----------
    path : Path
        A PNG file.

    Returns
    -------
    tuple of int
    """
    with open(path, "rb") as handle:
        head = handle.read(24)
    width, height = struct.unpack(">II", head[16:24])
    return int(width), int(height)


def _figures(
    data: RunData, out: Path, fe_index: int, formats: tuple[str, ...]
) -> dict[str, FigureEntry]:
    """Write the matplotlib figures in ``formats`` and describe them."""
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
            "frame), bore and tube radii and length from the config; chamber 1 (labelled in "
            "vermillion) carries Fc.",
            partial(figures.robot_sketch, geometry),
            formats,
        )
    what = (
        "positions (workspace.nc x, z)"
        if tip_xz(data)[2]
        else "displacements (workspace.nc ux, uz: the file has no x, z)"
    )
    study = " Dashed black: the study's polynomials (Tables 1–2) on lines of constant Fe."
    plots: list[tuple[bool, str, str, str, Callable[[RunData], Figure]]] = [
        (
            "centerline" in data.workspace,
            "centerlines",
            "Centrelines at one tip load (study Fig. 4A)",
            f"Deformed centrelines (workspace.nc centerline) at Fe = {fe:.3g} N for every Fc, "
            "in the x–z plane; circles mark the tips; dashed grey lines did not converge.",
            partial(figures.centerlines, fe_index=fe_index),
        ),
        (
            True,
            "workspace",
            "Tip workspace (study Fig. 4B)",
            f"Tip {what}. Coloured lines: constant tip load Fe, Fc increasing to the right "
            "(as in the study); grey lines: constant chamber force Fc, labelled in N at the "
            "largest Fe." + (study if data.study else "") + " Crosses: not converged.",
            figures.workspace_lines,
        ),
        (
            bool(data.study),
            "study_difference",
            "The study's polynomials minus our rod",
            "Tables 1 (x) and 2 (z) of the study evaluated on our grid minus our rod "
            "(workspace.nc x and uz), in mm; contours labelled in mm, the bold one is zero.",
            figures.study_differences,
        ),
        (
            stability_grids(data) is not None,
            "stability",
            "Stability map",
            "Colour: stability margin of each case (workspace.nc stability_margin, lowest "
            "eigenvalue of the tangent stiffness in units of EI/L²; below 0 unstable; the "
            "dashed line is margin 0 when the map crosses it). Open circles: converged but "
            "unstable (stable = 0); crosses: not converged. The black line with markers is "
            "critical_Fe, the first tip load along the load path at that Fc where stability "
            "is lost, marked by its critical_kind.",
            figures.stability_map,
        ),
        (
            data.fit is not None,
            "surfaces",
            "Fitted surfaces and rod data (study Fig. 5)",
            "Surfaces: the polynomials of fit.json (pipelines.surrogate.PolynomialSurrogate); "
            "blue points: rod data of workspace.nc"
            + ("; black wireframe: the study's Tables 1–2." if data.study else "."),
            figures.surfaces,
        ),
        (
            data.fit is not None,
            "cv",
            "Cross-validation error against order",
            "Leave-one-out RMSE of each order tried (fit.json cv); the star marks the order used.",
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
            "Tip error |u_FEM − u_rod| in mm at each validation point over (Fe, Fc); "
            "squares with a thick edge did not converge (their error is at a reduced load). "
            "A map run ([fem] points = \"grid\" or a stride) shows it in % of L over the "
            "whole map, for each rod; crosses did not converge.",
            figures.validation_map,
        ),
        (
            data.validation is not None
            and "identified_tip_error_percent_length" in data.validation
            and figures.grid_shape(data.validation) is None,  # a map run has the map
            "validation_rods",
            "Geometry-derived and FEM-identified rod vs FEM",
            "Tip error in % of L of the study's rod (geometry-derived section), of the rod "
            "identified from four small-load FEM solves (none of them a validation point) and "
            "of that rod with the FEM's gain law (gains that grow with Fc, set at the points "
            "with Fe = 0: zero error there by construction), at each point; error bars: the "
            "spread over the uncertain FEM inputs ([fem.bands]) when validation.nc has it.",
            figures.validation_rods,
        ),
        (
            data.validation is not None,
            "validation_tips",
            "Rod and FEM tip positions",
            "Rod (circles) and FEM (triangles) tip positions of validation.nc, over the rod "
            "workspace of workspace.nc.",
            figures.validation_tips,
        ),
        (
            data.trajectory is not None
            and any(n in data.trajectory for n in figures.TRAJECTORY_TIP),
            "trajectory",
            "Tip against time (study Fig. 3)",
            "Tip coordinates of trajectory.nc against time, and its energies when recorded.",
            figures.trajectory_tip,
        ),
        (
            calibration.has_residuals(data),
            calibration.FIGURE,
            "Calibration residuals",
            calibration.FIGURE_CAPTION,
            calibration.residual_figure,
        ),
    ]
    for wanted, name, title, caption, plot in plots:
        if wanted:
            _add_figure(entries, out, name, title, caption, partial(plot, data), formats)
    return entries


def page_context(
    data: RunData,
    figs: dict[str, FigureEntry],
    renders: list[FigureEntry],
    render_errors: list[str],
    vtu: tuple[list[dict[str, Any]], list[str]] = ([], []),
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
    vtu : tuple of (list of dict, list of str), optional
        Rows of the reference-configuration mesh copies and messages of failed copies.

    Returns
    -------
    dict
        Template variables of ``index.html``.
    """
    ws = data.workspace
    stability = _stability(data)
    comparison = findings.study_comparison(data)
    cause = findings.fem_cause(data)
    calibrated = calibration.section(data)
    cards = [
        findings.surrogate_finding(data),
        findings.study_finding(data, comparison),
        findings.fem_finding(data, cause),
        findings.stability_finding(stability),
        findings.dynamics_finding(data),
        calibration.finding(calibrated),
    ]
    environment = _environment(data)
    return {
        "title": str(ws.attrs.get("title", "") or "softreach run"),
        "run_name": data.run_dir.resolve().name,
        "built": environment["date"],
        "sliced": [{"name": k, "value": v} for k, v in data.sliced.items()],
        "summary": {
            "computed": findings.computed(data),
            "findings": [c for c in cards if c is not None],
        },
        "assumptions": findings.assumptions(data),
        "study": comparison,
        "environment": environment,
        "robot": _robot(data),
        "grid": _grid(data),
        "config_sections": _config_sections(data.config),
        "solver": _solver(data),
        "timings": _timings(data),
        "convergence": _convergence(data),
        "cases": _cases(data),
        "stability": stability,
        "figs": figs,
        "fit": _fit(data),
        "validation": _validation(data),
        "dynamics": _dynamics(data),
        "calibration": calibrated,
        "renders": renders,
        "render_errors": render_errors,
        "vtu_rows": vtu[0],
        "vtu_errors": vtu[1],
        "has_config_json": bool(data.config),
        "dpi": figures.DPI,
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


def build_report(
    run_dir: Path, *, render_3d: bool = True, formats: tuple[str, ...] = figures.FORMATS
) -> Path:
    """Write ``run_dir/report/index.html`` with its figures and files beside it.

    The page is self-contained (relative links, no scripts, no network) and is put in place
    only when complete: it is built in a temporary folder that replaces ``report/``. Beside
    it: every figure as PNG, SVG and PDF, ``coefficients.csv``, ``config.json`` and, with
    ``render_3d``, the FEM meshes in the reference configuration (``fem_point_XX.vtu``).

    Parameters
    ----------
    run_dir : Path
        Run folder with ``workspace.nc`` and optionally ``fit.json``, ``validation.nc`` and the
        ``.vtu`` files listed there.
    render_3d : bool, optional
        Make the PyVista renders and the reference-configuration mesh copies (default True).
    formats : tuple of str, optional
        Formats of every figure, some of :data:`reports.figures.FORMATS` (default all); the
        PNG is always written, for the page.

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
    tmp = _new_folder(run_dir, ".report-")
    try:
        fe_index = figures.pick_fe_index(data)
        figs = _figures(data, tmp, fe_index, formats)
        if (run_dir / "coefficients.csv").is_file():
            shutil.copyfile(run_dir / "coefficients.csv", tmp / "coefficients.csv")
        if data.config:
            (tmp / "config.json").write_text(json.dumps(data.config, indent=2) + "\n")
        renders, errors = _renders(data, tmp, fe_index, formats) if render_3d else ([], [])
        vtu = _vtu_exports(data, tmp) if render_3d else ([], [])
        html = render_page(page_context(data, figs, renders, errors, vtu))
        (tmp / "index.html").write_text(html, encoding="utf-8")
        _replace_dir(tmp, run_dir / "report")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return run_dir / "report" / "index.html"


def _new_folder(parent: Path, prefix: str) -> Path:
    """A new, uniquely named folder in ``parent`` with the mode ``mkdir`` gives under the
    umask (0755 under 022: the report is as readable as any folder the user makes), unlike
    ``tempfile.mkdtemp``'s private 0700."""
    while True:
        path = parent / f"{prefix}{os.getpid()}-{secrets.token_hex(4)}"
        try:
            path.mkdir()
        except FileExistsError:
            continue
        return path
