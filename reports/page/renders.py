"""The page's 3D renders (PyVista) and its copies of the FEM meshes in the reference
configuration; a render or copy that fails is reported on the page instead."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from reports import render3d
from reports.data import RunData
from reports.fem_meshes import write_reference_vtu
from reports.page.figure_list import FigureEntry

MAX_FEM_RENDERS = 3
"""At most this many FEM meshes are rendered: converged points first, the most loaded first."""

RENDER_WIDTH = 560
"""Width of a 3D render on the page [CSS px] (its PNG is larger, for zooming and print)."""


def write_renders(
    data: RunData, out: Path, formats: tuple[str, ...],
    progress: Callable[[str], None] | None = None,
) -> tuple[list[FigureEntry], list[str]]:
    """PyVista renders; a failing render is reported on the page instead of the picture.

    Parameters
    ----------
    data : RunData
        The loaded run.
    out : Path
        Report folder.
    formats : tuple of str
        Formats of every picture (PNG always; the others hold the PNG).
    progress : callable, optional
        Told each render's name before it is made.

    Returns
    -------
    entries : list of FigureEntry
        At most :data:`MAX_FEM_RENDERS` FEM meshes, converged points first, the most loaded
        first (the rods are drawn by the centrelines figure, not rendered again), coloured on
        one |u| scale (:func:`reports.render3d.displacement_scale` of the meshes rendered).
    errors : list of str
        Messages of the renders that failed or could not be made.
    """
    others = tuple(f for f in formats if f != "png")
    entries: list[FigureEntry] = []
    errors: list[str] = []
    order = sorted(
        range(len(data.vtu_files)),
        key=lambda k: (not _point_converged(data, k), -_point_load(data, k)),
    )
    shown = order[:MAX_FEM_RENDERS]
    # one colour bar for every render, so that equal colours mean equal |u| across them
    scale = render3d.displacement_scale(data, [data.vtu_files[k] for k in shown])
    for k in shown:
        vtu, point = data.vtu_files[k], data.vtu_points[k]
        name = f"render_fem_{k}.png"
        if progress is not None:
            progress(name.removesuffix(".png"))
        try:
            caption = render3d.fem_module(
                data, vtu, out / name, point, scale=scale, formats=others
            )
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


def copy_meshes(data: RunData, out: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """Copies of the FEM meshes with reference points (``fem_point_XX.vtu``) in the report.

    Parameters
    ----------
    data : RunData
        The loaded run; its ``vtu_files`` are copied.
    out : Path
        Report folder.

    Returns
    -------
    rows : list of dict
        The files table: ``source``, ``file`` (the copy), ``stored`` (what the source holds),
        ``field``, ``loads`` and ``size`` [bytes].
    errors : list of str
        Messages of the meshes that could not be copied.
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
