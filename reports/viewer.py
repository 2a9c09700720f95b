"""The report's interactive 3D view, ``report/viewer.html``: the deformed FEM modules and the
rod's workspace, to rotate in a browser.

The main page has no script; this page is its one exception, kept apart. It is a single file
that works offline from ``file://``: the scene is inline as JSON and drawn by a small WebGL
viewer written in the template (``templates/viewer.html``), no library, no network.

Here the scene is gathered from the run folder's files (the FEM meshes listed in
``validation.nc``, read and told apart by :mod:`reports.fem_meshes`; the tips and centrelines
of ``workspace.nc``) into a dict of plain lists, in millimetres rounded to 0.01 mm.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from jinja2.utils import htmlsafe_json_dumps

from reports import offscreen
from reports.data import RunData
from reports.fem_meshes import (
    displacement_field,
    is_half_model,
    mirrored,
    read_mesh,
    reference_and_deformed,
)
from reports.figures import COLOUR_MAPS
from reports.html import environment
from reports.render3d import rod_at

VIEWER = "viewer.html"
"""The page's file name in the report folder."""

MM = 1e3
"""Metres to millimetres: the scene's unit."""

DIGITS = 2
"""Decimals of a coordinate in millimetres (0.01 mm)."""

MAX_JSON_BYTES = 5_000_000
"""Above this size of the scene's JSON the FEM surfaces are decimated to fit [bytes]."""

COLOUR_STOPS = 9
"""Samples of the displacement colour map sent to the page (linearly interpolated there)."""


def _flat(values: np.ndarray, digits: int = DIGITS) -> list[float]:
    """``values`` flattened (C order) and rounded to ``digits`` decimals, as plain floats."""
    return [float(v) for v in np.round(np.asarray(values, dtype=float).ravel(), digits)]


def _loads(data: RunData, point: int | None) -> tuple[float, float] | None:
    """(Fe, Fc) [N] of validation point ``point``, or None when unknown."""
    if point is None or data.validation is None:
        return None
    return float(data.validation["Fe"].values[point]), float(data.validation["Fc"].values[point])


def _surface(vtu: Path, run_dir: Path) -> tuple[Any, Any, str, np.ndarray]:
    """PyVista, the triangulated outer surface of the mesh ``vtu`` (inside ``run_dir``), its
    displacement field's name and the whole mesh's points; ValueError without a displacement
    field or outside the run folder."""
    pv = offscreen.pyvista_offscreen()
    mesh = read_mesh(vtu, run_dir=run_dir)
    name = displacement_field(mesh)
    if name is None:
        raise ValueError(f"{vtu.name} has no displacement point field")
    surface = mesh.extract_surface(algorithm=None).triangulate()
    return pv, surface, name, np.asarray(mesh.points, dtype=float)


def fem_module(
    data: RunData, vtu: Path, point: int | None, keep: float = 1.0
) -> dict[str, Any]:
    """The scene of one FEM module: its deformed surface coloured by |u|, and the rod inside.

    Parameters
    ----------
    data : RunData
        The loaded run (``vtu`` must lie inside its folder).
    vtu : Path
        FEM result mesh with a displacement point field (reference or deformed points, told
        apart by :func:`reports.fem_meshes.reference_and_deformed`).
    point : int or None
        Index of its validation point (for the loads and the rod), or None.
    keep : float, optional
        Fraction of the surface's triangles to keep (1: all; less decimates the surface).

    Returns
    -------
    dict
        ``name`` (the report's copy, ``fem_<stem>.vtu``), ``loads`` (text), ``points``
        (deformed surface points, flat x, y, z, ... [mm], 0.01 mm), ``triangles`` (flat point
        indices, three per triangle), ``u`` (|u| at each point [mm], 0.001 mm), ``u_max``
        [mm], ``half`` (the FEM solved the half model y <= 0, mirrored here), ``converged``
        (bool or None), ``rod`` (rod centreline at the same loads, flat [mm], or None) and
        ``notes`` (list of str).

    Raises
    ------
    ValueError
        If ``vtu`` lies outside the run folder or has no displacement field.
    """
    pv, surface, name, mesh_points = _surface(vtu, data.run_dir)
    notes: list[str] = []
    if keep < 1.0:
        before = surface.n_cells
        surface = surface.decimate_pro(1.0 - keep, preserve_topology=True)
        notes.append(f"surface decimated from {before} to {surface.n_cells} triangles "
                     f"to keep this page under {MAX_JSON_BYTES / 1e6:g} MB")
    points = np.asarray(surface.points, dtype=float)
    u = np.asarray(surface.point_data[name], dtype=float)
    reference, _, _ = reference_and_deformed(points, u)
    surface.points = reference
    half = is_half_model(data, mesh_points)
    if half:
        surface = mirrored(pv, surface, (name,))
        notes.append("the FEM solved the half model y ≤ 0 (symmetry plane y = 0), mirrored "
                     "here to the full module")
    u = np.asarray(surface.point_data[name], dtype=float)
    deformed = np.asarray(surface.points, dtype=float) + u
    faces = np.asarray(surface.faces).reshape(-1, 4)[:, 1:]
    magnitude = np.linalg.norm(u, axis=1) * MM
    loads = _loads(data, point)
    rod = None
    if loads is not None:
        line, interpolated = rod_at(data, *loads)
        if line is None:
            notes.append("no rod centreline (loads outside the sweep, not finite, or no "
                         "centerline in workspace.nc)")
        else:
            rod = _flat(line * MM)
            if interpolated:
                notes.append("rod centreline interpolated linearly between the sweep's cases")
    converged = None
    if point is not None and data.validation is not None:
        converged = int(data.validation["converged"].values[point]) == 1
        if not converged:
            notes.append("this FEM point did NOT converge")
    return {
        "name": f"fem_{vtu.stem}.vtu",
        "loads": "" if loads is None else f"Fe = {loads[0]:.3g} N, Fc = {loads[1]:.3g} N",
        "points": _flat(deformed * MM),
        "triangles": [int(i) for i in faces.ravel()],
        "u": _flat(magnitude, 3),
        "u_max": float(np.round(magnitude.max(), 3)) if magnitude.size else 0.0,
        "half": half,
        "converged": converged,
        "rod": rod,
        "notes": notes,
    }


def workspace(data: RunData) -> dict[str, Any]:
    """The scene of the rod's workspace: the tips of every grid case and a few centrelines.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict
        ``what`` (``"tip position"``, or ``"tip displacement"`` when workspace.nc has no
        ``x, z``), ``tips`` (flat x, y, z over the (Fe, Fc) grid in C order, cases that are
        not finite left out [mm], 0.01 mm), ``converged`` (one bool per tip), ``left_out``
        (count of cases not finite), ``centrelines`` (list of ``label`` and flat ``points``
        [mm]: the corners of the (Fe, Fc) box) and ``notes``.
    """
    ws = data.workspace.transpose("Fe", "Fc", ...)
    if "x" in ws and "z" in ws:
        what, names = "tip position", ("x", "y", "z")
    else:
        what, names = "tip displacement", ("ux", "uy", "uz")
    shape = (ws["Fe"].size, ws["Fc"].size)
    tips = np.stack(  # a planar run may have no y: its tips lie in y = 0
        [ws[n].values if n in ws else np.zeros(shape) for n in names], axis=-1
    ).reshape(-1, 3).astype(float)
    converged = (ws["converged"].values.ravel() == 1 if "converged" in ws
                 else np.ones(len(tips), dtype=bool))
    finite = np.isfinite(tips).all(axis=1)
    notes: list[str] = []
    lines: list[dict[str, Any]] = []
    if "centerline" in ws:
        line = ws["centerline"].transpose("Fe", "Fc", "node", "xyz")
        n_fe, n_fc = ws["Fe"].size, ws["Fc"].size
        corners = sorted({(i, j) for i in (0, n_fe - 1) for j in (0, n_fc - 1)})
        for i, j in corners:
            values = line.values[i, j].astype(float)
            if np.isfinite(values).all():
                lines.append({
                    "label": f"Fe = {float(ws['Fe'].values[i]):.3g} N, "
                             f"Fc = {float(ws['Fc'].values[j]):.3g} N",
                    "points": _flat(values * MM),
                })
    else:
        notes.append("workspace.nc has no centerline: no rod centrelines drawn")
    if what == "tip displacement":
        notes.append("workspace.nc has no tip positions: the points are the tip displacements")
    return {
        "what": what,
        "tips": _flat(tips[finite] * MM),
        "converged": [bool(c) for c in converged[finite]],
        "left_out": int((~finite).sum()),
        "centrelines": lines,
        "notes": notes,
    }


def colour_stops(count: int = COLOUR_STOPS) -> list[list[float]]:
    """RGB samples (0-1) of the displacement colour map (:data:`reports.figures.COLOUR_MAPS`,
    as the PyVista renders), from |u| = 0 to the largest |u|.

    Parameters
    ----------
    count : int, optional
        Number of samples.

    Returns
    -------
    list of [r, g, b]
    """
    cmap = matplotlib.colormaps[COLOUR_MAPS["displacement"]]
    return [[round(float(c), 4) for c in cmap(t)[:3]] for t in np.linspace(0.0, 1.0, count)]


def scene(data: RunData, keep: float = 1.0) -> dict[str, Any]:
    """Everything the viewer draws, from the run folder's files.

    Parameters
    ----------
    data : RunData
        The loaded run.
    keep : float, optional
        Fraction of each FEM surface's triangles to keep (see :func:`fem_module`).

    Returns
    -------
    dict
        ``title``, ``colours`` (:func:`colour_stops`), ``modules`` (:func:`fem_module` of each
        FEM mesh that could be read), ``workspace`` (:func:`workspace`) and ``errors`` (the
        meshes that could not be read, with why).
    """
    modules: list[dict[str, Any]] = []
    errors: list[str] = []
    for vtu, point in zip(data.vtu_files, data.vtu_points, strict=True):
        try:
            modules.append(fem_module(data, vtu, point, keep))
        except (RuntimeError, OSError, ImportError, ValueError) as exc:
            errors.append(f"{vtu.name} not shown: {exc}")
    return {
        "title": str(data.workspace.attrs.get("title", "") or "softreach run"),
        "colours": colour_stops(),
        "modules": modules,
        "workspace": workspace(data),
        "errors": errors,
    }


def _json(value: dict[str, Any]) -> str:
    """Compact JSON of ``value`` (not-a-number refused)."""
    return json.dumps(value, separators=(",", ":"), allow_nan=False)


def write_viewer(data: RunData, folder: Path) -> Path:
    """Write ``folder/viewer.html``: the interactive 3D view of the run, one offline file.

    The FEM surfaces are kept whole unless the scene's JSON would exceed
    :data:`MAX_JSON_BYTES`; then they are decimated in proportion (the page says so).

    Parameters
    ----------
    data : RunData
        The loaded run.
    folder : Path
        The report folder (or any folder; the page links nothing).

    Returns
    -------
    Path
        The written page.
    """
    content, keep = scene(data), 1.0
    for _ in range(4):  # decimation reaches its target only roughly: a few tries
        size = len(_json(content))
        if size <= MAX_JSON_BYTES or not content["modules"]:
            break
        keep *= 0.9 * MAX_JSON_BYTES / size
        content = scene(data, keep)
    html = environment().get_template(VIEWER).render(
        title=content["title"],
        run_name=data.run_dir.resolve().name,
        notes=content["workspace"]["notes"] + content["errors"],
        scene_json=htmlsafe_json_dumps(content, dumps=json.dumps,
                                       separators=(",", ":"), allow_nan=False),
    )
    path = Path(folder) / VIEWER
    path.write_text(html, encoding="utf-8")
    return path
