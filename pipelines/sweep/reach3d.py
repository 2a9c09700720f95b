"""The three-chamber reachable workspace in 3D: its boundary, its volume, and whether both hold.

With three chambers the tip position is a map ``f: F -> tip`` from the chamber-force box
``B = [lo1, hi1] x [lo2, hi2] x [lo3, hi3]`` [N] to space [m], one map per tip load ``Fe``. With
``actuation = "moment+axial"`` the chamber forces bend the rod (the differential mode, two
directions) and stretch it (the common mode ``F1 = F2 = F3``), so the reachable set ``f(B)`` is
a solid; with ``"moment"`` the common mode does nothing and the set is a surface (the check
below says so: ``degenerate``).

Which boundary, and why
-----------------------
The boundary used here is **the image of the six faces of the chamber-force box**, triangulated
on the sweep's own grid. If ``f`` is continuous and injective on ``B``, then ``f`` maps ``B``
homeomorphically onto its image and the boundary of ``f(B)`` is exactly ``f(boundary of B)``
(invariance of domain). So the face image is the exact boundary sampled at exact rod tips; the
only error is the piecewise-linear interpolation between grid tips, O(h^2) in the volume; it
has no tuning parameter, and it carries its own certificate (:func:`check_boundary`): the
piecewise-linear map on the Kuhn tetrahedra of the grid keeps the sign of its Jacobian
determinant in every tetrahedron (no fold) and the face image does not cross itself. Both
together make the piecewise-linear map injective (its degree is 1 inside the embedded face
surface and every point has one preimage), which is what makes the face image the boundary.
When the check fails the face image is *not* the boundary (a fold inside the box puts part of
the boundary on the fold surface ``det J = 0``), and the result says so instead of a volume.

An alpha shape of the tip cloud was not used: it needs a radius tied to the point spacing,
and the cloud is strongly anisotropic (a chamber newton moves the tip sideways by about
``a L^2 / 2EI`` = 4.5 mm but along the axis by ``L / EA`` = 0.6 mm), so one radius either
fills the set's concave side or opens holes in it; its volume converges only when the radius
is re-tuned with the grid, and it certifies nothing.

A convex hull is wrong for this set: the set is a curved shell, a bowl that opens towards the
clamp (bending swings the tip out and up on a cap around the straight tip; the shell's
thickness is the common mode's stretch, 18 mm on the axis at 10 N per chamber), and a hull
fills the bowl's cavity: 1.97 times the reachable volume at Fe = 0 and 1.22 times at
Fe = 3 N for the default robot (``benchmarks/reach3d_volume.py``).

The enclosed volume is the divergence theorem on the oriented face triangles,
``V = sum a . (b x c) / 6`` (:func:`enclosed_volume`); it equals the sum of the signed volumes
of the grid's Kuhn tetrahedra exactly, because the face triangles are the tetrahedra's outer
faces. Independent checks (Gauss-Legendre integral of ``|det J|`` over the box with ``J`` from
the rod, Monte-Carlo membership by winding number) are in ``benchmarks/reach3d_volume.py``.

All functions but :func:`solve_chamber_grid` are pure functions of arrays.

Examples
--------
An affine map ``F -> A F`` sends the box to a parallelepiped of volume ``|det A|`` times the
box's:

>>> forces = (np.linspace(0, 1, 3),) * 3
>>> grid = np.stack(np.meshgrid(*forces, indexing="ij"), axis=-1)
>>> A = np.array([[2.0, 0.5, 0.0], [0.0, 1.0, 0.3], [0.1, 0.0, 3.0]])
>>> round(reachable_volume(grid @ A.T), 12), round(float(np.linalg.det(A)), 12)
(6.015, 6.015)
>>> check_boundary(grid @ A.T, forces).valid
True
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from pipelines.config import chamber_axis
from rodsim import LoadFamily, Rod, Solution, SolverSettings, snake_order, solve_path

__all__ = [
    "BoundaryCheck",
    "ChamberGrid",
    "boundary_triangles",
    "check_boundary",
    "enclosed_volume",
    "kuhn_tetrahedra",
    "monte_carlo_volume",
    "reach_summary",
    "reachable_volume",
    "self_intersections",
    "solve_chamber_grid",
    "tetrahedron_jacobians",
    "volume_gradient",
    "winding_numbers",
]

#: A map whose largest Kuhn tetrahedron is below this share of ``diameter^3 / tetrahedra``
#: has no volume (rank < 3: e.g. ``actuation = "moment"``, where the common mode is idle).
#: Round-off in the tips (~1e-12 of the size) gives ~1e-10 there; a solid gives ~1e-2.
DEGENERATE_SHARE = 1e-7
#: Orientation tests in :func:`self_intersections` treat values below this share of their
#: scale as zero (touching is not crossing; round-off is ~1e-16).
ORIENT_EPS = 1e-12
CM3 = 1e-6
"""One cubic centimetre in m^3."""


@dataclass(frozen=True)
class ChamberGrid:
    """Rod tips on a grid of the three chamber forces at one tip load.

    Attributes
    ----------
    Fe : float
        Tip load along the load direction, N.
    forces : tuple of three 1D arrays
        Chamber forces of chambers 1, 2, 3 on the grid, N, ascending.
    tips : ndarray (n1, n2, n3, 3)
        Tip position at each grid point, m (NaN where the solve failed).
    converged, stable : ndarray (n1, n2, n3) of bool
        Whether each case converged, and to a stable equilibrium.
    """

    Fe: float
    forces: tuple[np.ndarray, np.ndarray, np.ndarray]
    tips: np.ndarray
    converged: np.ndarray
    stable: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        """Grid points per chamber, ``(n1, n2, n3)``."""
        return tuple(len(f) for f in self.forces)  # type: ignore[return-value]


def solve_chamber_grid(
    rod: Rod,
    family: LoadFamily,
    *,
    Fe: float,
    forces: Sequence[np.ndarray],
    settings: SolverSettings | None = None,
    start: Solution | None = None,
) -> tuple[ChamberGrid, Solution]:
    """Solve the rod on a chamber-force grid at tip load ``Fe`` along one snake path.

    Parameters
    ----------
    rod : Rod
    family : LoadFamily
        Parameters ``(Fe, F1, F2, F3)``: 1 N of tip load, then 1 N in each chamber
        (:func:`pipelines.model.load_family` with three force axes).
    Fe : float
        Tip load, N.
    forces : three 1D arrays
        Chamber forces of the grid, N, ascending.
    settings : SolverSettings, optional
    start : Solution, optional
        A converged single case of the same family to start from (default: the unloaded rod,
        continued to the first case).

    Returns
    -------
    ChamberGrid
        The tips in grid layout.
    Solution
        The path in snake order (its last case can start the next tip load's path).
    """
    axes = tuple(np.asarray(f, dtype=float) for f in forces)
    shape = tuple(len(f) for f in axes)
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    order = snake_order(shape)
    values = np.column_stack([np.full(len(order), float(Fe)), grid[order]])
    path = solve_path(rod, family, values, settings=settings, start=start)
    tips = np.empty((len(order), 3))
    tips[order] = path.tip
    converged, stable = np.empty(len(order), bool), np.empty(len(order), bool)
    converged[order], stable[order] = path.converged, path.stable
    result = ChamberGrid(
        Fe=float(Fe),
        forces=axes,  # type: ignore[arg-type]
        tips=tips.reshape(*shape, 3),
        converged=converged.reshape(shape),
        stable=stable.reshape(shape),
    )
    return result, path


def _flat(shape: tuple[int, ...]) -> np.ndarray:
    return np.arange(int(np.prod(shape))).reshape(shape)


def boundary_triangles(shape: tuple[int, int, int]) -> np.ndarray:
    """Triangles of the six faces of a grid box, as flat indices into its points (C order).

    Each face square is cut along its diagonal from its lowest to its highest corner (the Kuhn
    triangulation, so the triangles are the outer faces of :func:`kuhn_tetrahedra`), and every
    triangle is oriented with its normal pointing out of the box in grid (force) space. Under
    an orientation-preserving map the image triangles point out of the image.

    Returns
    -------
    ndarray (t, 3) of int
        ``t = 4 (n1' n2' + n2' n3' + n3' n1')`` with ``n' = n - 1``.

    Examples
    --------
    >>> points = np.stack(np.meshgrid(*(np.arange(3.0),) * 3, indexing="ij"), -1).reshape(-1, 3)
    >>> triangles = boundary_triangles((3, 3, 3))
    >>> len(triangles), enclosed_volume(points, triangles)    # the 2 x 2 x 2 box
    (48, 8.0)
    """
    index = _flat(shape)
    out = []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        for high in (False, True):
            face = np.take(index, shape[a] - 1 if high else 0, axis=a)
            # ``face`` is indexed by the two remaining axes in increasing order; put them in
            # the cyclic order (b, c) so that e_b x e_c = e_a.
            if b > c:
                face = face.T
            p00, p10 = face[:-1, :-1].ravel(), face[1:, :-1].ravel()
            p11, p01 = face[1:, 1:].ravel(), face[:-1, 1:].ravel()
            if high:
                out += [np.column_stack([p00, p10, p11]), np.column_stack([p00, p11, p01])]
            else:
                out += [np.column_stack([p00, p11, p10]), np.column_stack([p00, p01, p11])]
    return np.concatenate(out)


def kuhn_tetrahedra(shape: tuple[int, int, int]) -> np.ndarray:
    """The Kuhn (Freudenthal) triangulation of a grid box, positively oriented in grid space.

    Every cell is cut into six tetrahedra along its main diagonal; vertex ``k + 1`` of a
    tetrahedron is vertex ``k`` plus one step along the ``k``-th axis of a permutation.

    Returns
    -------
    ndarray (6 (n1 - 1)(n2 - 1)(n3 - 1), 4) of int
        Flat indices (C order).

    Examples
    --------
    >>> kuhn_tetrahedra((2, 2, 2)).shape
    (6, 4)
    """
    index = _flat(shape)
    base = np.stack(
        np.meshgrid(*(np.arange(n - 1) for n in shape), indexing="ij"), axis=-1
    ).reshape(-1, 3)
    tets = []
    for perm in itertools.permutations(range(3)):
        corners = [base.copy()]
        for axis in perm:
            step = corners[-1].copy()
            step[:, axis] += 1
            corners.append(step)
        flat = np.column_stack([index[tuple(c.T)] for c in corners])
        inversions = sum(perm[i] > perm[j] for i in range(3) for j in range(i + 1, 3))
        if inversions % 2:  # an odd permutation: swap two vertices for a positive volume
            flat[:, [2, 3]] = flat[:, [3, 2]]
        tets.append(flat)
    return np.concatenate(tets)


def _signed_volumes(points: np.ndarray, tets: np.ndarray) -> np.ndarray:
    p = points[tets]
    return (
        np.einsum("ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]))
        / 6.0
    )


def tetrahedron_jacobians(tips: np.ndarray, forces: Sequence[np.ndarray]) -> np.ndarray:
    """Jacobian determinant ``det(d tip / d F)`` of the piecewise-linear map on each Kuhn
    tetrahedron of the grid, m^3/N^3 (image volume over force-space volume).

    Parameters
    ----------
    tips : ndarray (n1, n2, n3, 3)
        Tip positions on the grid, m.
    forces : three 1D arrays
        The grid's chamber forces, N.

    Examples
    --------
    >>> forces = (np.array([0.0, 1.0, 3.0]),) * 3
    >>> grid = np.stack(np.meshgrid(*forces, indexing="ij"), axis=-1)
    >>> np.allclose(tetrahedron_jacobians(2.0 * grid, forces), 8.0)
    True
    """
    tips = np.asarray(tips, dtype=float)
    shape = tips.shape[:3]
    tets = kuhn_tetrahedra(shape)
    grid = np.stack(np.meshgrid(*[np.asarray(f, float) for f in forces], indexing="ij"), -1)
    return _signed_volumes(tips.reshape(-1, 3), tets) / _signed_volumes(grid.reshape(-1, 3), tets)


def enclosed_volume(points: np.ndarray, triangles: np.ndarray) -> float:
    """Signed volume enclosed by a closed, oriented triangle surface, ``sum a.(b x c) / 6``.

    Positive when the triangles' normals point outwards; units of ``points`` cubed.

    Examples
    --------
    >>> tetra = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    >>> enclosed_volume(tetra, np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]))
    0.16666666666666666
    """
    p = np.asarray(points, dtype=float)[np.asarray(triangles)]
    return float(np.einsum("ij,ij->", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0)


def volume_gradient(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """``d V / d points`` (n, 3) of :func:`enclosed_volume`: each triangle ``(a, b, c)`` adds
    ``b x c / 6`` to a's row, ``c x a / 6`` to b's and ``a x b / 6`` to c's (units of
    ``points`` squared). The surface's topology is the grid's, fixed, so the volume is a
    smooth function of the points and this is its exact derivative.

    Examples
    --------
    The unit cube's volume grows by its face area per unit of outward motion of a face:

    >>> points = np.stack(np.meshgrid(*(np.arange(2.0),) * 3, indexing="ij"), -1).reshape(-1, 3)
    >>> grad = volume_gradient(points, boundary_triangles((2, 2, 2)))
    >>> float(grad[points[:, 0] == 1.0, 0].sum())   # the face x = 1 moved along +x
    1.0
    """
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    out = np.zeros_like(p)
    for corner, (u, v) in enumerate(((b, c), (c, a), (a, b))):
        np.add.at(out, t[:, corner], np.cross(u, v) / 6.0)
    return out


def reachable_volume(tips: np.ndarray) -> float:
    """Volume enclosed by the image of the chamber-force box's faces, m^3 (absolute).

    Meaningful only when :func:`check_boundary` finds the face image a valid boundary.

    Parameters
    ----------
    tips : ndarray (n1, n2, n3, 3)
        Tip positions on the chamber-force grid, m.
    """
    tips = np.asarray(tips, dtype=float)
    return abs(enclosed_volume(tips.reshape(-1, 3), boundary_triangles(tips.shape[:3])))


def _orient(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    return np.einsum("ij,ij->i", b - a, np.cross(c - a, d - a))


def self_intersections(points: np.ndarray, triangles: np.ndarray) -> int:
    """Number of triangles of a triangle surface that take part in a crossing with another
    triangle they share no vertex with (0 for an embedded surface).

    Two triangles that cross each other transversally have an edge of one passing through
    the other. A segment ``pq`` crosses triangle ``abc`` when ``p`` and ``q`` lie strictly on
    opposite sides of its plane and the orientations ``(p, q, a, b)``, ``(p, q, b, c)``,
    ``(p, q, c, a)`` agree (values below :data:`ORIENT_EPS` of their scale count as zero, so
    touching is not crossing; a coplanar overlap is not seen, a non-generic case that the
    winding numbers of :func:`monte_carlo_volume` do see). Candidate pairs come from a k-d
    tree of the triangle centroids.

    Examples
    --------
    >>> flat = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> stick = np.array([[0.2, 0.2, -1.0], [0.2, 0.2, 1.0], [0.3, 0.2, 1.0]])
    >>> self_intersections(np.vstack([flat, stick]), np.array([[0, 1, 2], [3, 4, 5]]))
    2
    >>> self_intersections(np.vstack([flat, stick + 2.0]), np.array([[0, 1, 2], [3, 4, 5]]))
    0
    """
    points = np.asarray(points, dtype=float)
    tri = np.asarray(triangles)
    sides = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    edges, side_edge = np.unique(sides, axis=0, return_inverse=True)
    side_triangle = np.tile(np.arange(len(tri)), 3)
    corners = points[tri]
    centroid = corners.mean(axis=1)
    reach = float(np.linalg.norm(corners - centroid[:, None], axis=2).max())
    p, q = points[edges[:, 0]], points[edges[:, 1]]
    half = 0.5 * np.linalg.norm(q - p, axis=1)
    near = cKDTree(centroid).query_ball_point(0.5 * (p + q), r=half + reach)
    lengths = np.fromiter((len(n) for n in near), dtype=np.int64, count=len(near))
    e = np.repeat(np.arange(len(edges)), lengths)
    t = np.concatenate([np.asarray(n, dtype=np.int64) for n in near])
    shared = (tri[t] == edges[e, 0:1]).any(axis=1) | (tri[t] == edges[e, 1:2]).any(axis=1)
    e, t = e[~shared], t[~shared]
    a, b, c = (points[tri[t, k]] for k in range(3))
    p, q = points[edges[e, 0]], points[edges[e, 1]]
    eps = (
        ORIENT_EPS * np.linalg.norm(q - p, axis=1) * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    )
    o1, o2 = _orient(a, b, c, p), _orient(a, b, c, q)
    opposite = ((o1 > eps) & (o2 < -eps)) | ((o1 < -eps) & (o2 > eps))
    s = np.column_stack([_orient(p, q, a, b), _orient(p, q, b, c), _orient(p, q, c, a)])
    inside = (s > eps[:, None]).all(axis=1) | (s < -eps[:, None]).all(axis=1)
    crossing = opposite & inside
    pierced = set(t[crossing].tolist())
    piercing = np.isin(side_edge.ravel(), e[crossing])
    return len(pierced | set(side_triangle[piercing].tolist()))


@dataclass(frozen=True)
class BoundaryCheck:
    """Whether the face image of a chamber-force grid is the boundary of the reachable set.

    Attributes
    ----------
    orientation : int
        +1 or -1: the sign of ``det(d tip / d F)`` on most of the grid's tetrahedra; 0 when
        degenerate.
    det_min, det_max : float
        Smallest and largest ``orientation * det J`` over the Kuhn tetrahedra, m^3/N^3 (both
        positive for a map without folds).
    folded : int
        Tetrahedra whose ``det J`` has the other sign (or vanishes): folds of the map.
    self_intersections : int
        Crossing (edge, triangle) pairs of the face image (:func:`self_intersections`).
    degenerate : bool
        The map has no volume (rank < 3), e.g. ``actuation = "moment"``: the reachable set
        is a surface and its "volume" is round-off.
    not_converged : int
        Grid cases the rod solver did not converge (their tips are NaN).
    """

    orientation: int
    det_min: float
    det_max: float
    folded: int
    self_intersections: int
    degenerate: bool
    not_converged: int

    @property
    def valid(self) -> bool:
        """The face image is a valid boundary: every case solved, a solid, no fold, no
        self-crossing (then the piecewise-linear map is injective)."""
        return (
            not self.degenerate
            and self.not_converged == 0
            and self.folded == 0
            and self.self_intersections == 0
        )


def check_boundary(tips: np.ndarray, forces: Sequence[np.ndarray]) -> BoundaryCheck:
    """Check that the face image of a chamber-force grid bounds the reachable set.

    Sign of the Jacobian determinant over the interior (on every Kuhn tetrahedron of the
    grid) and self-intersection of the face image; see the module docstring for why the two
    together suffice.

    Parameters
    ----------
    tips : ndarray (n1, n2, n3, 3)
        Tip positions on the chamber-force grid, m.
    forces : three 1D arrays
        The grid's chamber forces, N.

    Examples
    --------
    A map that winds round more than a full turn (rising a little) keeps ``det J > 0`` but
    overlaps itself:

    >>> r, turn, z = np.linspace(1, 2, 3), np.linspace(0, 2.4 * np.pi, 41), np.linspace(0, 1, 3)
    >>> R, T, Z = np.meshgrid(r, turn, z, indexing="ij")
    >>> tips = np.stack([R * np.cos(T), R * np.sin(T), Z + 0.05 * T], axis=-1)
    >>> check = check_boundary(tips, (r, turn, z))
    >>> check.folded, check.self_intersections > 0, check.valid
    (0, True, False)
    """
    tips = np.asarray(tips, dtype=float)
    not_converged = int((~np.isfinite(tips).all(axis=-1)).sum())
    if not_converged:
        return BoundaryCheck(0, np.nan, np.nan, 0, 0, False, not_converged)
    det = tetrahedron_jacobians(tips, forces)
    points = tips.reshape(-1, 3)
    tets = kuhn_tetrahedra(tips.shape[:3])
    volumes = _signed_volumes(points, tets)
    diameter = float(np.linalg.norm(np.ptp(points, axis=0)))
    degenerate = bool(np.abs(volumes).max() <= DEGENERATE_SHARE * diameter**3 / len(tets))
    if degenerate:
        return BoundaryCheck(0, float(np.abs(det).min()), float(np.abs(det).max()), 0, 0, True, 0)
    orientation = 1 if (det > 0).sum() >= (det < 0).sum() else -1
    oriented = orientation * det
    return BoundaryCheck(
        orientation=orientation,
        det_min=float(oriented.min()),
        det_max=float(oriented.max()),
        folded=int((oriented <= 0).sum()),
        self_intersections=self_intersections(points, boundary_triangles(tips.shape[:3])),
        degenerate=False,
        not_converged=0,
    )


def winding_numbers(
    points: np.ndarray, triangles: np.ndarray, queries: np.ndarray, *, chunk: int = 256
) -> np.ndarray:
    """Winding number of a closed, oriented triangle surface about each query point.

    The sum of the triangles' signed solid angles over 4 pi (van Oosterom & Strackee 1983):
    1 inside a surface with outward normals, 0 outside, k where k sheets overlap.

    Examples
    --------
    >>> tetra = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    >>> faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> np.round(winding_numbers(tetra, faces, np.array([[0.1, 0.1, 0.1], [1.0, 1, 1]])), 12)
    array([1., 0.])
    """
    corners = np.asarray(points, dtype=float)[np.asarray(triangles)]
    queries = np.atleast_2d(np.asarray(queries, dtype=float))
    out = np.empty(len(queries))
    for start in range(0, len(queries), chunk):
        q = queries[start : start + chunk, None, :]
        a, b, c = corners[None, :, 0] - q, corners[None, :, 1] - q, corners[None, :, 2] - q
        la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
        numerator = np.einsum("qti,qti->qt", a, np.cross(b, c))
        denominator = (
            la * lb * lc
            + np.einsum("qti,qti->qt", a, b) * lc
            + np.einsum("qti,qti->qt", a, c) * lb
            + np.einsum("qti,qti->qt", b, c) * la
        )
        out[start : start + chunk] = np.arctan2(numerator, denominator).sum(axis=1) / (2 * np.pi)
    return out


def monte_carlo_volume(
    tips: np.ndarray, *, samples: int, rng: np.random.Generator
) -> tuple[float, float, int]:
    """Volume of the reachable set by Monte-Carlo membership, m^3, with its standard error.

    Points drawn uniformly in the bounding box of the tips count as reachable when the face
    image winds once about them (:func:`winding_numbers`, taken with the map's orientation).

    Returns
    -------
    volume, standard_error : float
        m^3.
    other : int
        Samples whose winding number is neither 0 nor 1 (to 1e-6): overlapping sheets, which a
        valid boundary never has.
    """
    tips = np.asarray(tips, dtype=float)
    points = tips.reshape(-1, 3)
    triangles = boundary_triangles(tips.shape[:3])
    lower, upper = points.min(axis=0), points.max(axis=0)
    box = float(np.prod(upper - lower))
    queries = lower + (upper - lower) * rng.random((samples, 3))
    winding = winding_numbers(points, triangles, queries)
    winding *= np.sign(enclosed_volume(points, triangles))
    inside = np.abs(winding - 1.0) < 1e-6
    other = int((~inside & (np.abs(winding) > 1e-6)).sum())
    share = inside.mean()
    return box * share, box * float(np.sqrt(share * (1.0 - share) / samples)), other


def reach_summary(grids: Sequence[ChamberGrid]) -> dict[str, Any]:
    """The reachable volume per tip load and its checks, JSON-ready (SI, plus cm^3).

    Parameters
    ----------
    grids : sequence of ChamberGrid
        One per tip load, ascending in ``Fe``.

    Returns
    -------
    dict
        ``{"boundary": "image of the faces of the chamber-force box", "loads": [...]}`` with,
        per tip load, ``Fe`` [N], ``volume`` [m^3] (None when the boundary is not valid),
        ``volume_cm3``, ``relative_change`` (volume over the first load's, minus one), the
        grid ``shape`` and every field of :class:`BoundaryCheck` plus ``valid``.
    """
    loads = []
    first = None
    for grid in grids:
        check = check_boundary(grid.tips, grid.forces)
        volume = reachable_volume(grid.tips) if check.valid else None
        if first is None:
            first = volume
        change = None if volume is None or not first else volume / first - 1.0
        loads.append(
            {
                "Fe": grid.Fe,
                "volume": volume,
                "volume_cm3": None if volume is None else volume / CM3,
                "relative_change": change,
                "shape": list(grid.shape),
                **{k: getattr(check, k) for k in check.__dataclass_fields__},
                "valid": check.valid,
            }
        )
    return {"boundary": "image of the faces of the chamber-force box", "loads": loads}


def chamber_grids(workspace: Any) -> tuple[list[str], list[ChamberGrid]] | None:
    """The chamber axes' names and one :class:`ChamberGrid` per tip load of a
    ``workspace.nc`` Dataset over ``Fe`` and the forces (or pressures) of chambers 1, 2, 3;
    None for any other study (e.g. one with a robot axis).

    Pressure axes are turned into forces by their ``force<k>`` coordinate (p * bore area).
    """
    dims = [d for d in workspace["x"].dims if d not in ("node", "xyz")]
    chambers = {}
    for name in dims:
        chamber = chamber_axis(name)
        if chamber is not None:
            chambers[chamber[0]] = name
    if sorted(chambers) != [1, 2, 3] or set(dims) != {"Fe", *chambers.values()}:
        return None
    names = [chambers[k] for k in (1, 2, 3)]
    forces = []
    for k, name in zip((1, 2, 3), names, strict=True):
        if chamber_axis(name)[1] == "force":
            forces.append(np.asarray(workspace[name].values, dtype=float))
        elif workspace[f"force{k}"].ndim == 1:
            forces.append(np.asarray(workspace[f"force{k}"].values, dtype=float))
        else:
            return None
    grids = []
    for fe in workspace["Fe"].values:
        case = workspace.sel(Fe=fe).transpose(*names, ...)
        grids.append(
            ChamberGrid(
                Fe=float(fe),
                forces=tuple(forces),  # type: ignore[arg-type]
                tips=np.stack([case[c].values for c in "xyz"], axis=-1).astype(float),
                converged=case["converged"].values == 1,
                stable=case["stable"].values == 1,
            )
        )
    return names, grids


def reach_from_workspace(workspace: Any) -> dict[str, Any] | None:
    """:func:`reach_summary` of a ``workspace.nc`` Dataset over ``Fe`` and chambers 1, 2, 3
    (:func:`chamber_grids`), with the chamber axes' names; None for any other study."""
    found = chamber_grids(workspace)
    if found is None:
        return None
    names, grids = found
    return {"chambers": names, **reach_summary(grids)}
