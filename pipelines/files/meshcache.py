"""On-disk cache of femcheck meshes: key, file name, atomic write and read.

femcheck builds its meshes in memory (gmsh) and does no file I/O; this module keeps them between
runs. A mesh is stored as ``<cache dir>/<key>.npz`` (vertices, tetrahedra and every named
boundary and subdomain, plain numpy arrays, no pickle), where the key is a SHA-256 of the
geometry, the mesh sizes, the half-model flag, the gmsh and scikit-fem versions and
:data:`MESH_FORMAT_VERSION`. The cache directory is ``[fem] cache_dir`` when given, else
``<run dir>/.cache/meshes``; a given one must lie inside the run folder or inside the user cache
dir (:func:`user_cache_dir`), never elsewhere (:func:`mesh_cache_dir` refuses it). Writes go
through :func:`pipelines.files.atomic.atomic_path`, so a cached file is either whole or absent.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import numpy as np

from pipelines.errors import UserError
from pipelines.files.atomic import atomic_path
from pipelines.files.names import CACHE_DIR

MESH_FORMAT_VERSION = 2
"""Bumped whenever what is stored for the same inputs changes (2: npz written by pipelines)."""

#: Geometry fields that do not change the mesh (material constants of the rings).
MATERIAL_FIELDS = ("ring_youngs_modulus", "ring_poissons_ratio")

_BOUNDARY, _SUBDOMAIN = "boundary:", "subdomain:"


def user_cache_dir() -> Path:
    """The user's softreach cache: ``$XDG_CACHE_HOME/softreach``, else ``~/.cache/softreach``.

    An empty or relative ``XDG_CACHE_HOME`` is ignored, as the XDG spec says.
    """
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "softreach"


def mesh_cache_dir(cache_dir: str | os.PathLike[str] | None, run_dir: str | os.PathLike[str]
                   ) -> Path:
    """Directory of the mesh cache: ``cache_dir`` if given, else ``<run_dir>/.cache/meshes``.

    A given ``cache_dir`` (``[fem] cache_dir``; relative paths are taken from the working
    directory) must resolve, symbolic links followed, inside ``run_dir`` or inside
    :func:`user_cache_dir`.

    Raises
    ------
    UserError
        ``fem.cache_dir`` outside both folders.

    Examples
    --------
    >>> mesh_cache_dir(None, "runs/a").as_posix()
    'runs/a/.cache/meshes'
    >>> mesh_cache_dir("runs/a/meshes", "runs/a").name
    'meshes'
    >>> mesh_cache_dir("/etc/m", "runs/a")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    pipelines.errors.UserError: fem.cache_dir = '/etc/m': a folder inside the run folder ...
    """
    if cache_dir is None:
        return Path(run_dir) / CACHE_DIR / "meshes"
    path = Path(cache_dir).expanduser().resolve()
    allowed = (Path(run_dir).resolve(), user_cache_dir().expanduser().resolve())
    if not any(path.is_relative_to(base) for base in allowed):
        raise UserError("fem.cache_dir", str(cache_dir),
                        f"a folder inside the run folder ({allowed[0]}) or the user cache dir "
                        f"({allowed[1]}), or omit it for <run folder>/.cache/meshes")
    return path


def mesh_cache_key(geometry, h: float, *, half: bool, chamber_h: float | None,
                   corner_h: float | None = None) -> str:
    """SHA-256 (hex) identifying a mesh of ``geometry`` at sizes ``h``, ``chamber_h``,
    ``corner_h`` [m].

    Material constants stored on the geometry (ring modulus and Poisson's ratio) do not change
    the mesh and are left out; the gmsh and scikit-fem versions are in.
    """
    # gmsh, scikit-fem and femcheck load only when a mesh is asked for (a second together)
    import gmsh
    import skfem

    from femcheck import geometry_fields

    fields = {k: v for k, v in geometry_fields(geometry).items() if k not in MATERIAL_FIELDS}
    payload = {
        "geometry": fields,
        "h": float(h),
        "chamber_h": None if chamber_h is None else float(chamber_h),
        "corner_h": None if corner_h is None else float(corner_h),
        "half": bool(half),
        "gmsh": gmsh.__version__,
        "skfem": skfem.__version__,
        "format": MESH_FORMAT_VERSION,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def write_mesh(mesh, path: str | os.PathLike[str]) -> Path:
    """Write a ``skfem.MeshTet`` with its named groups to ``path`` (``.npz``), atomically."""
    arrays = {"p": np.asarray(mesh.p), "t": np.asarray(mesh.t)}
    arrays.update({_BOUNDARY + k: np.asarray(v) for k, v in (mesh.boundaries or {}).items()})
    arrays.update({_SUBDOMAIN + k: np.asarray(v) for k, v in (mesh.subdomains or {}).items()})
    target = Path(path)
    with atomic_path(target) as tmp, open(tmp, "wb") as stream:
        np.savez(stream, **arrays)
    return target


def read_mesh(path: str | os.PathLike[str]):
    """Read a mesh written by :func:`write_mesh` back into a ``skfem.MeshTet``."""
    import skfem

    with np.load(path, allow_pickle=False) as data:
        boundaries = {k[len(_BOUNDARY):]: data[k] for k in data.files if k.startswith(_BOUNDARY)}
        subdomains = {k[len(_SUBDOMAIN):]: data[k] for k in data.files
                      if k.startswith(_SUBDOMAIN)}
        return skfem.MeshTet(data["p"], data["t"], _boundaries=boundaries or None,
                             _subdomains=subdomains or None)


def cached_mesh(geometry, h: float, *, half: bool, chamber_h: float | None,
                cache_dir: str | os.PathLike[str], corner_h: float | None = None):
    """The mesh of :func:`femcheck.build_mesh` for these inputs, from the cache when present.

    Parameters
    ----------
    geometry : femcheck.ModuleGeometry or femcheck.SolidCylinder or femcheck.ClosedTube
        What to mesh.
    h, chamber_h, corner_h : float
        Mesh sizes [m] (``chamber_h`` and ``corner_h`` optional), as for
        :func:`femcheck.build_mesh`.
    half : bool
        Half model (y <= 0).
    cache_dir : path-like
        Cache directory (see :func:`mesh_cache_dir`); created on a miss.

    Returns
    -------
    skfem.MeshTet
        A cache hit does not call gmsh; the geometry is validated either way.
    """
    from femcheck import build_mesh

    geometry.validate()
    key = mesh_cache_key(geometry, h, half=half, chamber_h=chamber_h, corner_h=corner_h)
    path = Path(cache_dir) / f"{key}.npz"
    if path.exists():
        return read_mesh(path)
    mesh = build_mesh(geometry, h, half=half, chamber_h=chamber_h, corner_h=corner_h)
    write_mesh(mesh, path)
    return mesh


def study_mesh(fem, geometry, *, half: bool, out_dir: str | os.PathLike[str]):
    """The mesh a study's ``[fem]`` asks for (``mesh_size``, ``chamber_mesh_size``,
    ``corner_mesh_size``, ``cache_dir``), through :func:`cached_mesh`.

    Parameters
    ----------
    fem : pipelines.config.FemConfig
        The study's ``[fem]``.
    geometry : femcheck.ModuleGeometry
        What to mesh.
    half : bool
        Half model (y <= 0).
    out_dir : path-like
        The run folder (the default cache lies inside it).
    """
    return cached_mesh(geometry, fem.mesh_size, half=half, chamber_h=fem.chamber_mesh_size,
                       corner_h=fem.corner_mesh_size,
                       cache_dir=mesh_cache_dir(fem.cache_dir, out_dir))
