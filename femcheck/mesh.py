"""First-order tetrahedral meshes of the femcheck geometries (gmsh/OpenCASCADE -> meshio -> skfem).

Every mesh carries named groups, the same for all geometries where they exist:

- boundaries ``clamp`` (plane z = 0), ``tip`` (plane z = -length), ``chamber_k`` (the whole wetted
  surface of chamber k: its bore wall and the inner faces of both caps that close it) and, for a
  half model, ``symmetry`` (plane y = 0, outward normal +y);
- subdomains ``silicone`` (caps and tube walls), ``links`` and ``rings`` (absent when the
  geometry has none). The groups do not overlap.

A half model keeps the side y <= 0 of the symmetry plane y = 0, which holds the module's axis
and chamber 1; for three chambers it keeps half of chamber 1 and all of chamber 2. It is exact
when every load acts in the x-z plane (chamber 1 and an x-z tip load).

A node always sits exactly at the tip-face centre (0, 0, -length). The mesh is built in memory
and returned; this module reads and writes no file (caching meshes is the caller's business).
gmsh keeps one global model per process: mesh from one thread at a time.
"""

from __future__ import annotations

import math
import signal
import threading
from collections.abc import Callable

import gmsh
import meshio
import numpy as np
import skfem
from numpy.typing import NDArray
from skfem.io.meshio import from_meshio

from femcheck.errors import GeometryError, MeshError
from femcheck.geometry import (
    ClosedTube,
    Geometry,
    ModuleGeometry,
    SolidCylinder,
)

_GMSH_TET, _GMSH_TRIANGLE = 4, 2


def build_mesh(
    geometry: Geometry, h: float, *, half: bool = False, chamber_h: float | None = None,
    corner_h: float | None = None,
) -> skfem.MeshTet:
    """Mesh a geometry with first-order tetrahedra, in memory (gmsh, no file).

    Parameters
    ----------
    geometry : ModuleGeometry or SolidCylinder or ClosedTube
        What to mesh; validated before gmsh runs.
    h : float
        Target element size [m].
    half : bool
        Mesh only the half y <= 0 of the symmetry plane y = 0 and add the boundary ``symmetry``.
    chamber_h : float, optional
        Smaller element size on the chamber walls [m], growing to ``h`` one wall thickness away.
        Sizes near the bore radius need it: curving a chord onto the bore (P2) moves its
        mid-edge node by the sagitta and changes det J by about 4 sagitta / element height, so
        at h = 4 mm on a 4 mm bore some elements would invert, keep straight chords, and the
        chamber's end face loses a few per cent of its area (and of the pressure's push).
    corner_h : float, optional
        Smaller element size along the re-entrant edges of a module [m], growing linearly to
        ``h`` at the distance ``h - corner_h``: the circles where a bore meets a cap's inner
        face or a tube's outer wall meets the face of a cap, a link plate or a ring. At such a
        270-degree edge the stress is singular, so uniform refinement converges only at a low
        order there; ignored for other geometries.

    Returns
    -------
    skfem.MeshTet
        The mesh, with ``boundaries`` and ``subdomains`` named as in the module docstring.

    Raises
    ------
    GeometryError
        The geometry or a size is invalid (raised before gmsh runs).
    MeshError
        gmsh failed on a valid geometry.

    Examples
    --------
    >>> mesh = build_mesh(SolidCylinder(radius=0.01, length=0.02), 0.01)
    >>> sorted(mesh.boundaries), sorted(mesh.subdomains)
    (['clamp', 'tip'], ['silicone'])
    """
    geometry.validate()
    if not (np.isfinite(h) and h > 0):
        raise GeometryError("h", h, "the mesh size must be a finite number > 0 (m)")
    if chamber_h is not None and not (np.isfinite(chamber_h) and 0 < chamber_h <= h):
        raise GeometryError("chamber_h", chamber_h, f"must be > 0 and <= h = {h} m")
    if corner_h is not None and not (np.isfinite(corner_h) and 0 < corner_h <= h):
        raise GeometryError("corner_h", corner_h, f"must be > 0 and <= h = {h} m")
    mesh = from_meshio(_generate(geometry, h, half, chamber_h, corner_h))
    subdomains = {k: v for k, v in (mesh.subdomains or {}).items() if not k.startswith("gmsh:")}
    boundaries = {k: v for k, v in (mesh.boundaries or {}).items() if not k.startswith("gmsh:")}
    return skfem.MeshTet(mesh.p, mesh.t, _boundaries=boundaries, _subdomains=subdomains)


def tip_centre_node(mesh: skfem.MeshTet, geometry: Geometry) -> int:
    """Index of the vertex at the tip-face centre (0, 0, -length).

    Parameters
    ----------
    mesh : skfem.MeshTet
        A mesh from :func:`build_mesh` of ``geometry``.
    geometry : ModuleGeometry or SolidCylinder or ClosedTube
        The geometry it was built from.

    Returns
    -------
    int
        Vertex index.

    Raises
    ------
    MeshError
        No vertex lies there (the mesh was not built by this module).
    """
    target = np.asarray(geometry.tip_centre)[:, None]
    distance = np.linalg.norm(mesh.p - target, axis=0)
    node = int(np.argmin(distance))
    if distance[node] > 1e-9 * geometry.length:
        raise MeshError(f"no vertex at the tip-face centre {geometry.tip_centre}")
    return node


# -- gmsh -------------------------------------------------------------------------------------
def _signal_handlers() -> Callable[[], None]:
    """A function that puts back this process's handlers of SIGINT and SIGTERM as they are now
    (only the main thread may set them; elsewhere it does nothing)."""
    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def restore() -> None:
        for sig, handler in handlers.items():
            if handler is not None:
                signal.signal(sig, handler)

    return restore


def _generate(geometry: Geometry, h: float, half: bool, chamber_h: float | None,
              corner_h: float | None) -> meshio.Mesh:
    kept = _signal_handlers()
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    kept()  # gmsh installs C handlers that end the process on SIGTERM: the caller's again
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("femcheck")
        pieces = _build_solids(geometry)
        if half:
            pieces = _halve(pieces)
        tip_point = gmsh.model.occ.addPoint(*geometry.tip_centre)
        volumes = _fragment(pieces, tip_point)
        gmsh.model.occ.synchronize()
        named = _add_physical_groups(geometry, volumes, half)
        chamber_surfaces = [t for name, tags in named.items() if name.startswith("chamber_")
                            for t in tags]
        wall = getattr(geometry, "outer_radius", h) - getattr(geometry, "inner_radius", 0.0)
        # the chamber walls grade to h over one wall thickness; the corners at a slope of 1
        _set_sizes(h, [(chamber_h, wall, "SurfacesList", chamber_surfaces),
                       (corner_h, h - (corner_h or 0.0), "CurvesList", _corner_curves(geometry))])
        gmsh.model.mesh.generate(3)
        return _to_meshio()
    except Exception as error:  # gmsh raises bare Exceptions
        raise MeshError(f"gmsh failed on {type(geometry).__name__}: {error}") from error
    finally:
        gmsh.finalize()


def _annulus(x: float, y: float, z_bottom: float, height: float, r_in: float, r_out: float) -> int:
    occ = gmsh.model.occ
    outer = occ.addCylinder(x, y, z_bottom, 0.0, 0.0, height, r_out)
    inner = occ.addCylinder(x, y, z_bottom, 0.0, 0.0, height, r_in)
    result, _ = occ.cut([(3, outer)], [(3, inner)])
    return result[0][1]


def _build_solids(geometry: Geometry) -> list[tuple[str, int]]:
    """OCC volumes tagged by their material group; they touch but never overlap."""
    occ = gmsh.model.occ
    if isinstance(geometry, SolidCylinder):
        return [("silicone", occ.addCylinder(0, 0, -geometry.length, 0, 0, geometry.length,
                                             geometry.radius))]
    if isinstance(geometry, ClosedTube):
        cap, length = geometry.cap_thickness, geometry.length
        return [
            ("silicone", occ.addCylinder(0, 0, -cap, 0, 0, cap, geometry.outer_radius)),
            ("silicone", _annulus(0, 0, -length + cap, length - 2 * cap,
                                  geometry.inner_radius, geometry.outer_radius)),
            ("silicone", occ.addCylinder(0, 0, -length, 0, 0, cap, geometry.outer_radius)),
        ]
    if not isinstance(geometry, ModuleGeometry):
        raise TypeError(f"cannot mesh a {type(geometry).__name__}")
    pieces: list[tuple[str, int]] = []
    centres = _counterclockwise(geometry.chamber_centres)
    for slab in geometry.slabs():
        disc = occ.addCylinder(0, 0, slab.z_bottom, 0, 0, slab.thickness, geometry.cap_radius)
        if slab.kind == "link":
            # with wall_through_links the plate is cut at the tubes' outer radius and the tube
            # walls inside it are pieces of their own (of the plate's group): the outer-wall
            # cylinder then runs through the plate as a mesh surface, on which a winding goes on
            cut = geometry.outer_radius if geometry.wall_through_links else geometry.inner_radius
            holes = [(3, occ.addCylinder(x, y, slab.z_bottom, 0, 0, slab.thickness, cut))
                     for x, y in centres]
            result, _ = occ.cut([(3, disc)], holes)
            pieces.append(("links", result[0][1]))
            if geometry.wall_through_links:
                pieces.extend(("links", _annulus(x, y, slab.z_bottom, slab.thickness,
                                                 geometry.inner_radius, geometry.outer_radius))
                              for x, y in centres)
        else:
            pieces.append(("silicone", disc))
    for x, y in centres:
        for z_top, z_bottom in geometry.gaps():
            pieces.append(("silicone", _annulus(x, y, z_bottom, z_top - z_bottom,
                                                geometry.inner_radius, geometry.outer_radius)))
        for z_top, z_bottom in geometry.ring_spans():
            pieces.append(("rings", _annulus(x, y, z_bottom, z_top - z_bottom,
                                             geometry.outer_radius,
                                             geometry.outer_radius + geometry.ring_thickness)))
    return pieces


def _counterclockwise(centres: tuple[tuple[float, float], ...]) -> list[tuple[float, float]]:
    """The centres counterclockwise about the axis from the first: gmsh then meshes the same
    module the same way however its chambers are numbered."""
    first = math.atan2(centres[0][1], centres[0][0])
    return sorted(centres, key=lambda c: (math.atan2(c[1], c[0]) - first) % (2.0 * math.pi))


def _halve(pieces: list[tuple[str, int]]) -> list[tuple[str, int]]:
    """Keep the part y <= 0 of every piece."""
    occ = gmsh.model.occ
    big = 1.0e3
    kept = []
    for group, tag in pieces:
        box = occ.addBox(-big / 2, -big, -big / 2, big, big, big)
        result, _ = occ.intersect([(3, tag)], [(3, box)])
        kept.extend((group, t) for d, t in result if d == 3)
    return kept


def _fragment(pieces: list[tuple[str, int]], tip_point: int) -> dict[str, list[int]]:
    """Make all pieces conformal (shared faces, embedded tip point); volume tags per group."""
    objects = [(3, tag) for _, tag in pieces]
    _, children = gmsh.model.occ.fragment(objects, [(0, tip_point)])
    volumes: dict[str, list[int]] = {}
    for (group, _), out in zip(pieces, children[: len(pieces)], strict=True):
        volumes.setdefault(group, []).extend(t for d, t in out if d == 3)
    return volumes


def _surfaces_in_box(surfaces: set[int], lo: NDArray, hi: NDArray) -> list[int]:
    tol = 1.0e-6
    inside = gmsh.model.getEntitiesInBoundingBox(*(lo - tol), *(hi + tol), dim=2)
    return sorted(t for _, t in inside if t in surfaces)


def _add_physical_groups(
    geometry: Geometry, volumes: dict[str, list[int]], half: bool
) -> dict[str, list[int]]:
    """Name the boundary surfaces and the volumes; return the surface tags of each boundary."""
    model = gmsh.model
    all_volumes = [(3, t) for tags in volumes.values() for t in tags]
    exterior = {t for _, t in model.getBoundary(all_volumes, combined=True, oriented=False)}
    big = 1.0e3
    length = geometry.length
    named = {
        "clamp": _surfaces_in_box(exterior, np.array([-big, -big, 0.0]), np.array([big, big, 0.0])),
        "tip": _surfaces_in_box(exterior, np.array([-big, -big, -length]),
                                np.array([big, big, -length])),
    }
    for bore in geometry.chamber_bores():
        lo = np.array([bore.centre_x - bore.radius, bore.centre_y - bore.radius, bore.z_bottom])
        hi = np.array([bore.centre_x + bore.radius, bore.centre_y + bore.radius, bore.z_top])
        if half:
            hi[1] = min(hi[1], 0.0)
            if lo[1] > 0.0:
                continue
        named[bore.name] = _surfaces_in_box(exterior, lo, hi)
    if half:
        named["symmetry"] = _surfaces_in_box(exterior, np.array([-big, 0.0, -big]),
                                             np.array([big, 0.0, big]))
    for name, tags in named.items():
        if not tags:
            raise MeshError(f"boundary {name!r} found no surface")
        model.addPhysicalGroup(2, tags, name=name)
    for name, tags in volumes.items():
        if tags:
            model.addPhysicalGroup(3, tags, name=name)
    return named


def _corner_curves(geometry: Geometry) -> list[int]:
    """Re-entrant edges of a module: circles (or arcs) about a chamber axis where a bore meets
    a cap's inner face (radius inner_radius) or a tube's outer wall meets the face of a cap, of
    a link plate or of a ring bonded to it (radius outer_radius). The bore runs straight
    through the link plates."""
    if not isinstance(geometry, ModuleGeometry):
        return []
    faces = {z for slab in geometry.slabs() for z in (slab.z_top, slab.z_bottom)}
    faces -= {0.0, -geometry.length}  # clamp and tip faces: no tube ends there
    faces |= {z for span in geometry.ring_spans() for z in span}
    bore = geometry.chamber_bores()[0]
    edges = [(geometry.inner_radius, {bore.z_top, bore.z_bottom}),
             (geometry.outer_radius, faces)]
    tol = 1.0e-7
    out = []
    for _, tag in gmsh.model.getEntities(1):
        lo, hi = gmsh.model.getParametrizationBounds(1, tag)
        x = np.reshape(gmsh.model.getValue(1, tag, np.linspace(lo[0], hi[0], 5)), (-1, 3))
        if np.ptp(x[:, 2]) > tol:
            continue
        rho = np.array([np.hypot(x[:, 0] - cx, x[:, 1] - cy) for cx, cy in
                        geometry.chamber_centres])
        if any(np.any(np.all(np.abs(rho - r) < tol, axis=1))
               and any(abs(x[0, 2] - z) < tol for z in heights) for r, heights in edges):
            out.append(tag)
    return out


def _set_sizes(h: float, refinements: list[tuple[float | None, float, str, list[int]]]) -> None:
    """Size h everywhere, and each ``(size, distance, entity kind, tags)`` of ``refinements`` on
    those entities, growing linearly to h at that distance [m]."""
    gmsh.option.setNumber("Mesh.MeshSizeMax", h)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.ElementOrder", 1)
    field = gmsh.model.mesh.field
    thresholds = []
    for size, dist_max, kind, tags in refinements:
        if size is None or size >= h or not tags:
            continue
        distance = field.add("Distance")
        field.setNumbers(distance, kind, tags)
        threshold = field.add("Threshold")
        field.setNumber(threshold, "InField", distance)
        field.setNumber(threshold, "SizeMin", size)
        field.setNumber(threshold, "SizeMax", h)
        field.setNumber(threshold, "DistMin", 0.0)
        field.setNumber(threshold, "DistMax", dist_max)
        thresholds.append(threshold)
    if not thresholds:
        return
    smallest = field.add("Min")
    field.setNumbers(smallest, "FieldsList", thresholds)
    field.setAsBackgroundMesh(smallest)


def _to_meshio() -> meshio.Mesh:
    """Collect gmsh's nodes and the elements of every physical group into a meshio mesh."""
    node_tags, coords, _ = gmsh.model.mesh.getNodes()
    order = np.argsort(node_tags)
    node_tags = node_tags[order]
    points = coords.reshape(-1, 3)[order]
    blocks: dict[str, list[NDArray]] = {"tetra": [], "triangle": []}
    physical: dict[str, list[NDArray]] = {"tetra": [], "triangle": []}
    field_data = {}
    for dim, tag in gmsh.model.getPhysicalGroups():
        name = gmsh.model.getPhysicalName(dim, tag)
        field_data[name] = np.array([tag, dim])
        cell_type, gmsh_type = ("tetra", _GMSH_TET) if dim == 3 else ("triangle", _GMSH_TRIANGLE)
        for entity in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
            types, _, element_nodes = gmsh.model.mesh.getElements(dim, entity)
            for element_type, nodes in zip(types, element_nodes, strict=True):
                if element_type != gmsh_type:
                    continue
                cells = np.searchsorted(node_tags, nodes).reshape(-1, 3 if dim == 2 else 4)
                blocks[cell_type].append(cells)
                physical[cell_type].append(np.full(len(cells), tag))
    cells = [(k, np.concatenate(v)) for k, v in blocks.items() if v]
    tags = [np.concatenate(physical[k]) for k, v in blocks.items() if v]
    used = np.unique(np.concatenate([c.ravel() for _, c in cells]))
    renumber = np.full(len(points), -1)
    renumber[used] = np.arange(len(used))
    cells = [(k, renumber[c]) for k, c in cells]
    return meshio.Mesh(
        points[used],
        cells,
        cell_data={"gmsh:physical": tags, "gmsh:geometrical": tags},
        field_data=field_data,
    )
