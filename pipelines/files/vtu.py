"""Deformed FEM meshes as VTU files (ParaView's format), written whole or not at all."""

from __future__ import annotations

from pathlib import Path

import meshio

from pipelines.files.atomic import atomic_path


def write_vtu(mesh: meshio.Mesh, path: Path) -> Path:
    """Write ``mesh`` (points, cells and their data) to ``path`` as VTU, atomically."""
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    return path
