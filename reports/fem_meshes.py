"""The FEM's result meshes (``.vtu``): their displacement field, which configuration their
points are in, the half model's mirror image, and the report's reference-configuration copy
(for ParaView's *Warp By Vector*)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from reports import offscreen
from reports.data import RunData, inside_run

DISPLACEMENT_NAMES = ("displacement", "Displacement", "u", "U", "disp")
"""Point-data names searched, in order, for the FEM displacement field."""


def read_mesh(vtu: Path, *, run_dir: Path | None = None) -> Any:
    """Read a FEM mesh with PyVista, its blocks combined into one.

    Parameters
    ----------
    vtu : Path
        A mesh file.
    run_dir : Path, optional
        The run folder it must lie inside (it is not opened otherwise); None when the caller
        has checked that.

    Returns
    -------
    pyvista.DataSet

    Raises
    ------
    ValueError
        ``vtu`` lies outside ``run_dir``.
    """
    if run_dir is not None and inside_run(run_dir, Path(vtu).resolve()) is None:
        raise ValueError(f"{vtu} lies outside the run folder {run_dir}: not opened")
    pv = offscreen.pyvista_offscreen()
    mesh = pv.read(str(vtu))
    if isinstance(mesh, pv.MultiBlock):
        mesh = mesh.combine()
    return mesh


def displacement_field(mesh: Any) -> str | None:
    """Name of the 3-component point array holding the displacement, if any.

    Parameters
    ----------
    mesh : pyvista.DataSet
        A FEM mesh.

    Returns
    -------
    str or None
        The first of :data:`DISPLACEMENT_NAMES` the mesh holds as a vector, None for none.
    """
    for name in DISPLACEMENT_NAMES:
        if name in mesh.point_data and np.asarray(mesh.point_data[name]).shape[-1:] == (3,):
            return name
    return None


def _straightness(points: np.ndarray) -> float:
    """Horizontal offset between the centroids of the top and bottom slabs of a point cloud.

    The undeformed module is straight along z, so this is about zero for its reference
    configuration and about the tip displacement for a deformed one.
    """
    z = points[:, 2]
    band = 0.03 * max(float(np.ptp(z)), 1e-12)
    top = points[z >= z.max() - band, :2].mean(axis=0)
    bottom = points[z <= z.min() + band, :2].mean(axis=0)
    return float(np.linalg.norm(top - bottom))


def reference_and_deformed(
    points: np.ndarray, displacement: np.ndarray
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Tell whether mesh points are the reference or the deformed configuration.

    The contract does not fix it (femcheck writes deformed points plus ``displacement``), so
    the straighter of ``points`` and ``points − displacement`` is taken as the reference.

    Parameters
    ----------
    points : numpy.ndarray
        Mesh points, shape (n, 3).
    displacement : numpy.ndarray
        Displacement at the points, shape (n, 3), same units.

    Returns
    -------
    reference, deformed : numpy.ndarray
        Points of the undeformed and the deformed configuration.
    stored_deformed : bool
        True when the file stores the deformed configuration.

    Examples
    --------
    >>> ref = np.array([[0, 0, 0], [1, 0, 0], [0, 0, -10], [1, 0, -10]], float)
    >>> u = np.array([[0, 0, 0], [0, 0, 0], [3, 0, 0], [3, 0, 0]], float)
    >>> reference_and_deformed(ref + u, u)[2], reference_and_deformed(ref, u)[2]
    (True, False)
    """
    if _straightness(points - displacement) < _straightness(points):
        return points - displacement, points, True
    return points, points + displacement, False


MIRROR_Y = np.array([1.0, -1.0, 1.0])
"""Reflection across the plane y = 0 (the symmetry plane of a half model)."""


def is_half_model(data: RunData, points: np.ndarray) -> bool:
    """Whether a FEM mesh is the half model cut along y = 0.

    ``validation.nc`` says so in its ``half_model`` attribute; without it, a mesh lying on
    one side of y = 0 (to 1e-6 of its length) is taken as a half model.

    Parameters
    ----------
    data : RunData
        The loaded run.
    points : numpy.ndarray
        Mesh points [m], shape (n, 3).

    Returns
    -------
    bool
    """
    if data.validation is not None and "half_model" in data.validation.attrs:
        return bool(int(data.validation.attrs["half_model"]))
    tol = 1e-6 * float(np.ptp(points[:, 2]))
    return bool(points[:, 1].max() <= tol or points[:, 1].min() >= -tol)


def mirrored(pv: Any, mesh: Any, vectors: tuple[str, ...]) -> Any:
    """``mesh`` merged with its reflection across y = 0: the full module of a half model.

    Parameters
    ----------
    pv : module
        PyVista.
    mesh : pyvista.DataSet
        A surface or volume mesh on one side of y = 0.
    vectors : tuple of str
        Point arrays that are vectors: their y component changes sign in the reflection.

    Returns
    -------
    pyvista.DataSet
        Both halves, point data carried over.
    """
    other = mesh.copy()
    other.points = np.asarray(mesh.points) * MIRROR_Y
    for name in vectors:
        if name in other.point_data:
            other.point_data[name] = np.asarray(mesh.point_data[name]) * MIRROR_Y
    return pv.merge([mesh, other])




def vtu_configuration(vtu: Path) -> dict[str, Any]:
    """What a FEM ``.vtu`` file stores: its displacement field and which configuration its
    points are in.

    Parameters
    ----------
    vtu : Path
        A FEM result mesh.

    Returns
    -------
    dict
        ``field`` (name of the displacement point array, or None) and ``stored`` (``"deformed"``,
        ``"reference"`` or ``"unknown"`` without a displacement field).
    """
    mesh = read_mesh(vtu)
    name = displacement_field(mesh)
    if name is None:
        return {"field": None, "stored": "unknown"}
    points = np.asarray(mesh.points, dtype=float)
    _, _, deformed = reference_and_deformed(points, np.asarray(mesh.point_data[name], float))
    return {"field": name, "stored": "deformed" if deformed else "reference"}


def write_reference_vtu(data: RunData, vtu: Path, target: Path) -> dict[str, Any]:
    """Write ``vtu`` with its points in the reference (undeformed) configuration.

    ParaView's *Warp By Vector* adds the displacement to the points: on this file it gives
    the deformed module once (on a file that already stores deformed points it would deform
    twice). Every point and cell array of the source is kept.

    Parameters
    ----------
    data : RunData
        The loaded run (``vtu`` must lie inside its folder).
    vtu : Path
        Source mesh with a displacement point field.
    target : Path
        File to write (VTK XML unstructured grid, binary).

    Returns
    -------
    dict
        ``field`` (displacement array name) and ``stored`` (what the source held:
        ``"deformed"`` or ``"reference"``).

    Raises
    ------
    ValueError
        If ``vtu`` lies outside the run folder or has no displacement field.
    """
    mesh = read_mesh(vtu, run_dir=data.run_dir)
    name = displacement_field(mesh)
    if name is None:
        raise ValueError(f"{vtu.name} has no displacement point field")
    points = np.asarray(mesh.points, dtype=float)
    u = np.asarray(mesh.point_data[name], dtype=float)
    reference, _, deformed = reference_and_deformed(points, u)
    mesh.points = reference
    mesh.save(str(target), binary=True)
    return {"field": name, "stored": "deformed" if deformed else "reference"}
