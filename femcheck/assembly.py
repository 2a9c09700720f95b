"""Taylor–Hood P2/P1 discretisation and the compiled volume kernel.

Unknowns: quadratic displacement ``u`` on the 10-node tetrahedron (vertices then the edges
(0,1), (1,2), (0,2), (0,3), (1,3), (2,3)) and a linear pressure ``p`` on the vertices. Geometry is
isoparametric: the mid-edge nodes may be moved onto true cylinders (:func:`curve_to_cylinders`),
which is how the polygonal chamber bore of a straight-sided mesh is corrected.

The pressure unknown is stored scaled, ``p = s q`` with ``s = mu_ref / ell`` (``ell`` = mean edge
length), and its rows are multiplied by ``s``: every block of the Jacobian then has units of N/m and
the residual units of N, so one residual norm measures both equilibrium and incompressibility.

Residual and tangent are assembled by one numba kernel into a CSR pattern that is built once and
never changes (explicit zeros kept), so that a sparse direct solver may reuse its ordering.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba as nb
import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

__all__ = [
    "TET_EDGES",
    "Cylinder",
    "Discretization",
    "curve_to_cylinders",
    "facets_on_cylinder",
    "p2_tet_shape",
    "p2_tri_shape",
]

TET_EDGES = np.array([[0, 1], [1, 2], [0, 2], [0, 3], [1, 3], [2, 3]])
TRI_EDGES = np.array([[0, 1], [1, 2], [0, 2]])

# 4-point degree-2 rule on the unit tetrahedron (volume 1/6).
_A, _B = 0.5854101966249685, 0.1381966011250105
TET_QP = np.array([[_B, _B, _B], [_A, _B, _B], [_B, _A, _B], [_B, _B, _A]])
TET_QW = np.full(4, 1.0 / 24.0)

# 6-point degree-4 rule on the unit triangle (area 1/2).
_T1, _T2 = 0.445948490915965, 0.091576213509771
TRI_QP = np.array(
    [[_T1, _T1], [1 - 2 * _T1, _T1], [_T1, 1 - 2 * _T1], [_T2, _T2], [1 - 2 * _T2, _T2],
     [_T2, 1 - 2 * _T2]]
)
TRI_QW = 0.5 * np.array([0.223381589678011] * 3 + [0.109951743655322] * 3)


def p2_tet_shape(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quadratic tetrahedron shape functions at reference points.

    Parameters
    ----------
    xi : numpy.ndarray
        Reference coordinates, shape (nq, 3).

    Returns
    -------
    N : numpy.ndarray
        Values, shape (nq, 10).
    dN : numpy.ndarray
        Reference gradients, shape (nq, 10, 3).
    L : numpy.ndarray
        Barycentric coordinates (= P1 shape functions), shape (nq, 4).
    """
    xi = np.atleast_2d(xi)
    L = np.column_stack([1.0 - xi.sum(axis=1), xi[:, 0], xi[:, 1], xi[:, 2]])
    dL = np.array([[-1.0, -1.0, -1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    nq = xi.shape[0]
    N = np.empty((nq, 10))
    dN = np.empty((nq, 10, 3))
    for a in range(4):
        N[:, a] = L[:, a] * (2.0 * L[:, a] - 1.0)
        dN[:, a] = (4.0 * L[:, a] - 1.0)[:, None] * dL[a]
    for k, (i, j) in enumerate(TET_EDGES):
        N[:, 4 + k] = 4.0 * L[:, i] * L[:, j]
        dN[:, 4 + k] = 4.0 * (L[:, i, None] * dL[j] + L[:, j, None] * dL[i])
    return N, dN, L


def p2_tri_shape(st: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Quadratic triangle shape functions (vertices, then edges (0,1), (1,2), (0,2)).

    Parameters
    ----------
    st : numpy.ndarray
        Reference coordinates, shape (nq, 2).

    Returns
    -------
    N : numpy.ndarray
        Values, shape (nq, 6).
    dN : numpy.ndarray
        Reference gradients, shape (nq, 6, 2).
    """
    st = np.atleast_2d(st)
    L = np.column_stack([1.0 - st.sum(axis=1), st[:, 0], st[:, 1]])
    dL = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    nq = st.shape[0]
    N = np.empty((nq, 6))
    dN = np.empty((nq, 6, 2))
    for a in range(3):
        N[:, a] = L[:, a] * (2.0 * L[:, a] - 1.0)
        dN[:, a] = (4.0 * L[:, a] - 1.0)[:, None] * dL[a]
    for k, (i, j) in enumerate(TRI_EDGES):
        N[:, 3 + k] = 4.0 * L[:, i] * L[:, j]
        dN[:, 3 + k] = 4.0 * (L[:, i, None] * dL[j] + L[:, j, None] * dL[i])
    return N, dN


@dataclass(frozen=True)
class Cylinder:
    """An infinite circular cylinder parallel to z, used to curve boundary mid-edge nodes.

    Parameters
    ----------
    cx, cy : float
        Axis position [m].
    radius : float
        Radius [m].
    """

    cx: float
    cy: float
    radius: float


def _edge_keys(a: np.ndarray, b: np.ndarray, nv: int) -> np.ndarray:
    lo = np.minimum(a, b).astype(np.int64)
    hi = np.maximum(a, b).astype(np.int64)
    return lo * nv + hi


def facets_on_cylinder(mesh, cylinder: Cylinder, *, rel_tol: float = 1e-4,
                       interior: bool = False) -> np.ndarray:
    """Boundary facets (and with ``interior`` the interior ones too) lying on a cylinder: their
    three vertices within ``rel_tol * radius`` of it and their normal nearly perpendicular to z
    (planar faces whose vertices happen to sit on the rim are not on it).

    Parameters
    ----------
    mesh : skfem.MeshTet
        First-order mesh [m].
    cylinder : Cylinder
        The surface.
    rel_tol : float
        Relative distance tolerance [-].
    interior : bool
        Include interior facets (interfaces, e.g. a tube's outer wall inside a plate).

    Returns
    -------
    numpy.ndarray
        Facet indices into ``mesh.facets``.
    """
    candidates = np.arange(mesh.facets.shape[1]) if interior else mesh.boundary_facets()
    facets = mesh.facets[:, candidates]
    xv = mesh.p.T
    x0, x1, x2 = xv[facets[0]], xv[facets[1]], xv[facets[2]]
    normal = np.cross(x1 - x0, x2 - x0)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    on = np.abs(normal[:, 2]) < 0.7
    centre = np.array([cylinder.cx, cylinder.cy])
    for k in range(3):
        rho = np.linalg.norm(xv[facets[k], :2] - centre, axis=1)
        on &= np.abs(rho - cylinder.radius) < rel_tol * cylinder.radius
    return candidates[on]


def curve_to_cylinders(
    disc: Discretization,
    cylinders: Sequence[Cylinder],
    *,
    rel_tol: float = 1e-4,
    min_jacobian_ratio: float = 0.1,
) -> int:
    """Move the mid-edge nodes of boundary facets lying on a cylinder onto that cylinder.

    Which boundary facets lie on it: :func:`facets_on_cylinder` (interfaces stay straight:
    their mid-edge nodes move only where they are shared with a boundary facet). The nodes move
    radially; z is kept.
    Where the curved Jacobian of an element (at its quadrature points and nodes) falls below
    ``min_jacobian_ratio`` times the straight one (a flat element under a chord whose sagitta
    bulges into it), the interior mid-edge nodes around it follow the boundary: their
    displacements from the straight positions are the discrete harmonic extension of the
    curved nodes' over that patch (vertices and the nodes of every boundary or material
    interface fixed). Only an element still below the ratio after that has its moves undone,
    so that every element stays valid.

    Parameters
    ----------
    disc : Discretization
        Modified in place (reference node coordinates and element geometry).
    cylinders : sequence of Cylinder
        Surfaces to restore.
    rel_tol : float
        Relative distance tolerance [-].
    min_jacobian_ratio : float
        Smallest accepted ratio of curved to straight det J [-].

    Returns
    -------
    int
        Number of mid-edge nodes left on a cylinder.
    """
    mesh = disc.mesh
    straight = disc.X.copy()
    on_cylinder = np.zeros(disc.n_nodes, dtype=bool)
    for cyl in cylinders:
        centre = np.array([cyl.cx, cyl.cy])
        sel = mesh.facets[:, facets_on_cylinder(mesh, cyl, rel_tol=rel_tol)]
        for i, j in TRI_EDGES:
            if sel.size == 0:
                break
            nodes = np.unique(disc.edge_node(sel[i], sel[j]))
            xy = disc.X[nodes, :2] - centre
            disc.X[nodes, :2] = centre + cyl.radius * xy / np.linalg.norm(xy, axis=1,
                                                                          keepdims=True)
            on_cylinder[nodes] = True
    ref = np.vstack([TET_QP, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
                     [[0.5, 0, 0], [0.5, 0.5, 0], [0, 0.5, 0], [0, 0, 0.5], [0.5, 0, 0.5],
                      [0, 0.5, 0.5]]])
    _, dN, _ = p2_tet_shape(ref)
    det_straight = np.linalg.det(np.einsum("eai,qaj->eqij", straight[disc.element_nodes], dN))

    def too_flat() -> np.ndarray:
        det = np.linalg.det(np.einsum("eai,qaj->eqij", disc.X[disc.element_nodes], dN))
        return np.any(det / det_straight < min_jacobian_ratio, axis=1)

    bad = too_flat()
    if bad.any():
        _follow_boundary(disc, straight, bad)
        bad = too_flat()
    for _ in range(10):
        if not bad.any():
            break
        nodes = disc.element_nodes[bad, 4:].ravel()
        disc.X[nodes] = straight[nodes]
        bad = too_flat()
    disc.update_geometry()
    return int(np.count_nonzero(on_cylinder & np.any(disc.X != straight, axis=1)))


def _follow_boundary(disc: Discretization, straight: np.ndarray, bad: np.ndarray) -> None:
    """Move the interior mid-edge nodes of the elements around ``bad`` (those sharing a vertex
    with one) by the discrete harmonic extension of the displacement ``disc.X - straight``.

    Fixed: vertices, and the mid-edge nodes of every boundary facet and of every facet between
    two material groups (a face stays the surface it was meshed as). Graph Laplacian: every pair
    of nodes of a patch element is joined, with weight one per element holding both.
    """
    mesh = disc.mesh
    group = np.zeros(mesh.t.shape[1], dtype=np.int64)
    for k, elements in enumerate((mesh.subdomains or {}).values()):
        group[np.asarray(elements)] = k + 1
    f2t = mesh.f2t
    surface = (f2t[1] < 0) | (group[f2t[0]] != group[np.maximum(f2t[1], 0)])
    fixed = np.zeros(disc.n_nodes, dtype=bool)
    fixed[: disc.n_vertices] = True
    fixed[disc.facet_nodes(np.nonzero(surface)[0]).ravel()] = True
    near = np.isin(mesh.t, np.unique(mesh.t[:, bad])).any(axis=0)
    patch = disc.element_nodes[near]
    inside = np.unique(patch)
    free, known = inside[~fixed[inside]], inside[fixed[inside]]
    if free.size == 0:
        return
    rows = np.repeat(patch, 10, axis=1).ravel()
    cols = np.tile(patch, (1, 10)).ravel()
    offdiag = rows != cols
    adjacency = sp.csr_matrix((np.ones(offdiag.sum()), (rows[offdiag], cols[offdiag])),
                              shape=(disc.n_nodes, disc.n_nodes))
    laplacian = (sp.diags(np.asarray(adjacency.sum(axis=1)).ravel()) - adjacency).tocsr()
    rhs = -(laplacian[free][:, known] @ (disc.X[known] - straight[known]))
    disc.X[free] = straight[free] + splu(laplacian[free][:, free].tocsc()).solve(rhs)


class Discretization:
    """P2/P1 Taylor–Hood unknowns, fixed CSR pattern and reference geometry of a tet mesh.

    Parameters
    ----------
    mesh : skfem.MeshTet
        First-order tetrahedral mesh [m] with optional ``boundaries`` / ``subdomains``.
    fixed_components : dict[str, Sequence[int]]
        Boundary name to the displacement components (0 = x, 1 = y, 2 = z) held at zero on all of
        its P2 nodes, e.g. ``{"clamp": (0, 1, 2), "symmetry": (1,)}``.
    pressure_scale_modulus : float
        Reference shear modulus mu_ref [Pa] for the pressure scaling.

    Attributes
    ----------
    X : numpy.ndarray
        Reference coordinates of the P2 nodes, shape (n_nodes, 3) [m]; vertices come first.
    element_nodes : numpy.ndarray
        P2 node indices per element, shape (n_elements, 10).
    n_free : int
        Number of free unknowns (the system size).
    pressure_scale : float
        ``s`` in ``p = s q`` [Pa/m].
    """

    def __init__(
        self,
        mesh,
        fixed_components: dict[str, Sequence[int]],
        pressure_scale_modulus: float,
    ) -> None:
        self.mesh = mesh
        t = np.asarray(mesh.t, dtype=np.int64)
        nv = mesh.p.shape[1]
        ne = t.shape[1]
        keys = np.concatenate([_edge_keys(t[i], t[j], nv) for i, j in TET_EDGES])
        self._edge_keys, inverse = np.unique(keys, return_inverse=True)
        n_edges = self._edge_keys.size
        self.n_vertices = nv
        self.n_nodes = nv + n_edges
        self.element_nodes = np.empty((ne, 10), dtype=np.int64)
        self.element_nodes[:, :4] = t.T
        self.element_nodes[:, 4:] = nv + inverse.reshape(6, ne).T
        lo, hi = self._edge_keys // nv, self._edge_keys % nv
        self.X = np.empty((self.n_nodes, 3))
        self.X[:nv] = mesh.p.T
        self.X[nv:] = 0.5 * (mesh.p.T[lo] + mesh.p.T[hi])
        edge_len = np.linalg.norm(mesh.p.T[lo] - mesh.p.T[hi], axis=1)
        self.mean_edge_length = float(edge_len.mean())
        self.pressure_scale = pressure_scale_modulus / self.mean_edge_length

        self.n_dofs = 3 * self.n_nodes + nv
        fixed = np.zeros(self.n_dofs, dtype=bool)
        boundaries = mesh.boundaries or {}
        for name, comps in fixed_components.items():
            if name not in boundaries:
                raise KeyError(f"boundary {name!r} not in mesh (has {sorted(boundaries)})")
            nodes = np.unique(self.facet_nodes(np.asarray(boundaries[name])))
            for c in comps:
                fixed[3 * nodes + c] = True
        used = np.zeros(self.n_nodes, dtype=bool)
        used[self.element_nodes.ravel()] = True
        fixed[: 3 * self.n_nodes] |= np.repeat(~used, 3)
        fixed[3 * self.n_nodes :] |= ~used[:nv]
        self.fixed = fixed
        self.free_index = np.full(self.n_dofs, -1, dtype=np.int64)
        self.free_index[~fixed] = np.arange(int((~fixed).sum()))
        self.n_free = int((~fixed).sum())
        dofs = np.empty((ne, 34), dtype=np.int64)
        dofs[:, :30] = (3 * self.element_nodes[:, :, None] + np.arange(3)).reshape(ne, 30)
        dofs[:, 30:] = 3 * self.n_nodes + t.T
        self.element_dofs = self.free_index[dofs]
        self.indptr, self.indices = _csr_pattern(self.element_dofs, self.n_free)
        # where each element matrix entry lands in the CSR data, found once: the volume
        # assembly's binary searches took two thirds of a tangent assembly
        self._positions = _entry_positions(self.element_dofs, self.indptr, self.indices)
        self._q = _qp_tables()
        self.update_geometry()

    # ------------------------------------------------------------------ topology helpers
    def edge_node(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """P2 node index of the edges (a, b) (vertex indices).

        Parameters
        ----------
        a, b : numpy.ndarray
            Vertex indices.

        Returns
        -------
        numpy.ndarray
            Node indices.
        """
        keys = _edge_keys(np.asarray(a), np.asarray(b), self.n_vertices)
        pos = np.searchsorted(self._edge_keys, keys)
        if np.any(pos >= self._edge_keys.size) or np.any(self._edge_keys[pos] != keys):
            raise ValueError("edge not in mesh")
        return self.n_vertices + pos

    def facet_nodes(self, facets: np.ndarray) -> np.ndarray:
        """The six P2 nodes of mesh facets (vertices then edges (0,1), (1,2), (0,2)).

        Parameters
        ----------
        facets : numpy.ndarray
            Facet indices into ``mesh.facets``.

        Returns
        -------
        numpy.ndarray
            Shape (n, 6).
        """
        f = np.asarray(self.mesh.facets[:, facets], dtype=np.int64)
        out = np.empty((f.shape[1], 6), dtype=np.int64)
        out[:, :3] = f.T
        for k, (i, j) in enumerate(TRI_EDGES):
            out[:, 3 + k] = self.edge_node(f[i], f[j])
        return out

    def oriented_facet_nodes(self, facets: np.ndarray) -> np.ndarray:
        """Facet P2 nodes ordered so that ``(X1 - X0) x (X2 - X0)`` points out of the solid.

        Parameters
        ----------
        facets : numpy.ndarray
            Boundary facet indices.

        Returns
        -------
        numpy.ndarray
            Shape (n, 6).
        """
        facets = np.asarray(facets)
        nodes = self.facet_nodes(facets)
        elem = self.mesh.f2t[0, facets]
        t = self.mesh.t[:, elem]
        fv = self.mesh.facets[:, facets]
        opposite = t.sum(axis=0, dtype=np.int64) - fv.sum(axis=0, dtype=np.int64)
        x = self.X
        n = np.cross(x[nodes[:, 1]] - x[nodes[:, 0]], x[nodes[:, 2]] - x[nodes[:, 0]])
        inward = np.einsum("ij,ij->i", n, x[opposite] - x[nodes[:, 0]]) > 0
        flip = nodes[inward].copy()
        # swap vertices 1 and 2; edges (0,1) and (0,2) swap, (1,2) stays
        nodes[inward, 1], nodes[inward, 2] = flip[:, 2], flip[:, 1]
        nodes[inward, 3], nodes[inward, 5] = flip[:, 5], flip[:, 3]
        return nodes

    # ------------------------------------------------------------------ geometry
    def update_geometry(self) -> None:
        """Recompute reference gradients and weights after the node coordinates changed.

        Raises
        ------
        ValueError
            If an element is inverted or degenerate in its isoparametric map.
        """
        self.dNdX, self.wdet = _reference_geometry(self.X, self.element_nodes, self._q["dN"],
                                                   self._q["w"])
        if not np.all(self.wdet > 0.0):
            raise ValueError("isoparametric element map is not positive at every quadrature point")

    def volumes(self) -> np.ndarray:
        """Reference element volumes [m^3], shape (n_elements,)."""
        return self.wdet.sum(axis=1)

    def body_force_vector(self, density: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Consistent nodal forces of a body force ``density * g`` (all dofs, unscaled).

        Parameters
        ----------
        density : numpy.ndarray
            Per element [kg/m^3].
        g : numpy.ndarray
            Acceleration (3,) [m/s^2].

        Returns
        -------
        numpy.ndarray
            Shape (n_dofs,) [N].
        """
        w = (self.wdet * density[:, None]) @ self._q["N"]  # (ne, 10)
        f = np.zeros(self.n_dofs)
        for c in range(3):
            np.add.at(f, 3 * self.element_nodes.ravel() + c, (w * g[c]).ravel())
        return f

    def new_matrix(self) -> sp.csr_matrix:
        """A zero CSR matrix with the fixed pattern (data owned by the matrix)."""
        data = np.zeros(self.indices.size)
        return sp.csr_matrix((data, self.indices, self.indptr), shape=(self.n_free,) * 2,
                             copy=False)

    def assemble(self, u: np.ndarray, q: np.ndarray, constants: np.ndarray, K, R: np.ndarray,
                 *, want_tangent: bool = True) -> float:
        """Add the volume residual and tangent of the mixed hyperelastic form.

        Parameters
        ----------
        u : numpy.ndarray
            Nodal displacement, shape (n_nodes, 3) [m].
        q : numpy.ndarray
            Scaled vertex pressure, shape (n_vertices,) [m].
        constants : numpy.ndarray
            Per element ``(C10, C20, C30, 1/K, density, k_f, a_x, a_y, a_z)``.
        K : scipy.sparse.csr_matrix
            Matrix from :meth:`new_matrix`; its data is added to.
        R : numpy.ndarray
            Residual over free dofs [N]; added to.
        want_tangent : bool
            Skip the tangent when False.

        Returns
        -------
        float
            Smallest det F over the quadrature points.
        """
        return _volume_kernel(u, q, self.element_nodes, self.dNdX, self.wdet, self._q["L"],
                              constants, self.pressure_scale, self.element_dofs,
                              self._positions, K.data, R, want_tangent)

    def element_fields(self, u: np.ndarray, q: np.ndarray, constants: np.ndarray) -> dict:
        """Per-element post-processing averaged over the quadrature points.

        Parameters
        ----------
        u : numpy.ndarray
            (n_nodes, 3) [m].
        q : numpy.ndarray
            Scaled pressure (n_vertices,).
        constants : numpy.ndarray
            Per-element material constants.

        Returns
        -------
        dict
            ``principal_stretch`` (ne, 3) sorted descending [-], ``cauchy_stress`` (ne, 3, 3)
            [Pa], ``von_mises`` (ne,) [Pa], ``J`` (ne,) [-].
        """
        ne = self.element_nodes.shape[0]
        C = np.empty((ne, 3, 3))
        sig = np.empty((ne, 3, 3))
        J = np.empty(ne)
        _post_kernel(u, q, self.element_nodes, self.dNdX, self.wdet, self._q["L"], constants,
                     self.pressure_scale, C, sig, J)
        stretch = np.sqrt(np.clip(np.linalg.eigvalsh(C)[:, ::-1], 0.0, None))
        dev = sig - np.trace(sig, axis1=1, axis2=2)[:, None, None] / 3.0 * np.eye(3)
        vm = np.sqrt(1.5 * np.einsum("eij,eij->e", dev, dev))
        return {"principal_stretch": stretch, "cauchy_stress": sig, "von_mises": vm, "J": J}

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Full nodal displacement (n_nodes, 3) [m] and scaled pressure from the free vector.

        Parameters
        ----------
        x : numpy.ndarray
            Free unknowns.

        Returns
        -------
        tuple of numpy.ndarray
            ``(u, q)``: displacement (n_nodes, 3) [m] with zeros where fixed, and the scaled
            pressure unknowns (p = (mu_ref / l) q).
        """
        full = np.zeros(self.n_dofs)
        full[~self.fixed] = x
        return full[: 3 * self.n_nodes].reshape(-1, 3), full[3 * self.n_nodes :]


def _qp_tables() -> dict:
    N, dN, L = p2_tet_shape(TET_QP)
    return {"N": N, "dN": dN, "L": L, "w": TET_QW}


def _reference_geometry(X, enodes, dN, w):
    """Reference gradients dN/dX (ne, nq, 10, 3) and weights w|det| (ne, nq).

    Elements whose isoparametric Jacobian changes sign get negative weights (flagged invalid).
    """
    xe = X[enodes]
    jac = np.einsum("eai,qaj->eqij", xe, dN)
    det = np.linalg.det(jac)
    inv = np.linalg.inv(jac)
    dNdX = np.einsum("qaj,eqji->eqai", dN, inv)
    consistent = np.all(det > 0, axis=1) | np.all(det < 0, axis=1)
    sign = np.where(consistent, 1.0, -1.0)[:, None]
    return np.ascontiguousarray(dNdX), sign * np.abs(det) * w[None, :]


def _csr_pattern(edofs: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Sorted CSR pattern (indptr, indices) of all free-free couplings of the elements."""
    e32 = edofs.astype(np.int32)
    rows = np.repeat(e32, 34, axis=1).ravel()
    cols = np.tile(e32, (1, 34)).ravel()
    keep = (rows >= 0) & (cols >= 0)
    rows, cols = rows[keep], cols[keep]
    m = sp.csr_matrix((np.ones(rows.size, dtype=bool), (rows, cols)), shape=(n, n))
    del rows, cols, keep
    m.sum_duplicates()
    m.sort_indices()
    return m.indptr.astype(np.int64), m.indices.astype(np.int64)


@nb.njit(cache=True, inline="always")
def _find(indices, lo, hi, col):
    while lo < hi:
        mid = (lo + hi) >> 1
        if indices[mid] < col:
            lo = mid + 1
        else:
            hi = mid
    return lo


@nb.njit(cache=True)
def _entry_positions(edofs, indptr, indices):
    """Index into the CSR data of every element matrix entry, shape (elements, n, n) int32;
    -1 where the row or the column is constrained."""
    ne, n = edofs.shape
    out = np.full((ne, n, n), -1, dtype=np.int32)
    for e in range(ne):
        for r in range(n):
            fr = edofs[e, r]
            if fr < 0:
                continue
            for c in range(n):
                fc = edofs[e, c]
                if fc >= 0:
                    out[e, r, c] = _find(indices, indptr[fr], indptr[fr + 1], fc)
    return out


@nb.njit(cache=True, inline="always")
def scatter(dofs, Re, Ke, want, res, data, indptr, indices):
    """Add one element's residual ``Re`` (and tangent ``Ke`` when ``want``) into the global
    residual and the fixed CSR pattern; negative ``dofs`` are constrained and skipped."""
    n = dofs.shape[0]
    for r in range(n):
        fr = dofs[r]
        if fr < 0:
            continue
        res[fr] += Re[r]
        if want:
            lo = indptr[fr]
            hi = indptr[fr + 1]
            for c in range(n):
                fc = dofs[c]
                if fc >= 0:
                    data[_find(indices, lo, hi, fc)] += Ke[r, c]


@nb.njit(cache=True, inline="always")
def scatter_at(dofs, positions, Re, Ke, want, res, data):
    """:func:`scatter` with the entries' places in the CSR data given (``positions``, one
    element's slice of :func:`_entry_positions`)."""
    n = dofs.shape[0]
    for r in range(n):
        fr = dofs[r]
        if fr < 0:
            continue
        res[fr] += Re[r]
        if want:
            for c in range(n):
                at = positions[r, c]
                if at >= 0:
                    data[at] += Ke[r, c]


@nb.njit(cache=True, inline="always", error_model="numpy")
def _stress_tangent(F, pg, c10, c20, c30, want, P, A):
    """First Piola stress P and dP/dF (A[i,J,k,L]) of the mixed Yeoh form; returns (J, FinvT)."""
    J = (F[0, 0] * (F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1])
         - F[0, 1] * (F[1, 0] * F[2, 2] - F[1, 2] * F[2, 0])
         + F[0, 2] * (F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0]))
    FiT = np.zeros((3, 3))
    if J <= 0.0:
        return J, FiT
    FiT[0, 0] = (F[1, 1] * F[2, 2] - F[1, 2] * F[2, 1]) / J
    FiT[0, 1] = -(F[1, 0] * F[2, 2] - F[1, 2] * F[2, 0]) / J
    FiT[0, 2] = (F[1, 0] * F[2, 1] - F[1, 1] * F[2, 0]) / J
    FiT[1, 0] = -(F[0, 1] * F[2, 2] - F[0, 2] * F[2, 1]) / J
    FiT[1, 1] = (F[0, 0] * F[2, 2] - F[0, 2] * F[2, 0]) / J
    FiT[1, 2] = -(F[0, 0] * F[2, 1] - F[0, 1] * F[2, 0]) / J
    FiT[2, 0] = (F[0, 1] * F[1, 2] - F[0, 2] * F[1, 1]) / J
    FiT[2, 1] = -(F[0, 0] * F[1, 2] - F[0, 2] * F[1, 0]) / J
    FiT[2, 2] = (F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]) / J
    I1 = 0.0
    for i in range(3):
        for j in range(3):
            I1 += F[i, j] * F[i, j]
    a = J ** (-2.0 / 3.0)
    e = a * I1 - 3.0
    W1 = c10 + 2.0 * c20 * e + 3.0 * c30 * e * e
    W2 = 2.0 * c20 + 6.0 * c30 * e
    G = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            G[i, j] = 2.0 * F[i, j] - (2.0 / 3.0) * I1 * FiT[i, j]
            P[i, j] = W1 * a * G[i, j] + pg * J * FiT[i, j]
    if want:
        for i in range(3):
            for jj in range(3):
                for k in range(3):
                    for ll in range(3):
                        h = (-(2.0 / 3.0) * FiT[k, ll] * G[i, jj]
                             - (4.0 / 3.0) * F[k, ll] * FiT[i, jj]
                             + (2.0 / 3.0) * I1 * FiT[i, ll] * FiT[k, jj])
                        if i == k and jj == ll:
                            h += 2.0
                        A[i, jj, k, ll] = (W2 * a * a * G[i, jj] * G[k, ll] + W1 * a * h
                                           + pg * J * (FiT[k, ll] * FiT[i, jj]
                                                       - FiT[i, ll] * FiT[k, jj]))
    return J, FiT


@nb.njit(cache=True, inline="always")
def _add_fibre(F, kf, a, want, P, A):
    """Add a tension-only fibre W_f = kf/4 (I4 - 1)², I4 = |F a|², to P and dP/dF.

    At I4 = 1 exactly (an unstretched fibre, e.g. the reference state) the stress is zero on
    both branches and the tension branch's tangent is taken: a pressurised chamber's first
    Newton step then sees its fibres (from zero load, 14 instead of 23 iterations at
    (Fe, Fc) = (6, 10) N, h = 5 mm; converged states are unchanged)."""
    fa = np.empty(3)
    for i in range(3):
        fa[i] = F[i, 0] * a[0] + F[i, 1] * a[1] + F[i, 2] * a[2]
    i4 = fa[0] * fa[0] + fa[1] * fa[1] + fa[2] * fa[2]
    if i4 < 1.0:
        return
    s1 = kf * (i4 - 1.0)
    for i in range(3):
        for jj in range(3):
            P[i, jj] += s1 * fa[i] * a[jj]
    if want:
        for i in range(3):
            for jj in range(3):
                for k in range(3):
                    for ll in range(3):
                        v = 2.0 * kf * fa[i] * a[jj] * fa[k] * a[ll]
                        if i == k:
                            v += s1 * a[jj] * a[ll]
                        A[i, jj, k, ll] += v


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def _volume_kernel(u, q, enodes, dNdX, wdet, Lq, mat, s, edofs, positions, data, res, want):
    ne = enodes.shape[0]
    nq = wdet.shape[1]
    minJ = np.inf
    Ke = np.empty((34, 34))
    Re = np.empty(34)
    ue = np.empty((10, 3))
    F = np.empty((3, 3))
    P = np.empty((3, 3))
    A = np.empty((3, 3, 3, 3))
    T = np.empty((10, 3, 3, 3))
    for e in range(ne):
        c10, c20, c30, invK = mat[e, 0], mat[e, 1], mat[e, 2], mat[e, 3]
        kf = mat[e, 5]
        fib = mat[e, 6:9]
        for a in range(10):
            for i in range(3):
                ue[a, i] = u[enodes[e, a], i]
        Ke[:, :] = 0.0
        Re[:] = 0.0
        for g in range(nq):
            dN = dNdX[e, g]
            w = wdet[e, g]
            for i in range(3):
                for j in range(3):
                    F[i, j] = 1.0 if i == j else 0.0
                    for a in range(10):
                        F[i, j] += ue[a, i] * dN[a, j]
            qg = 0.0
            for k in range(4):
                qg += Lq[g, k] * q[enodes[e, k]]
            pg = s * qg
            J, FiT = _stress_tangent(F, pg, c10, c20, c30, want, P, A)
            if kf > 0.0 and J > 0.0:
                _add_fibre(F, kf, fib, want, P, A)
            if J < minJ:
                minJ = J
            if J <= 0.0:
                continue
            for a in range(10):
                for i in range(3):
                    acc = 0.0
                    for j in range(3):
                        acc += P[i, j] * dN[a, j]
                    Re[3 * a + i] += w * acc
            vol = J - 1.0 - pg * invK
            for k in range(4):
                Re[30 + k] += w * s * vol * Lq[g, k]
            if not want:
                continue
            for a in range(10):
                for i in range(3):
                    for k in range(3):
                        for ll in range(3):
                            acc = 0.0
                            for j in range(3):
                                acc += dN[a, j] * A[i, j, k, ll]
                            T[a, i, k, ll] = acc
            for a in range(10):
                for i in range(3):
                    r = 3 * a + i
                    for b in range(a, 10):
                        for k in range(3):
                            acc = 0.0
                            for ll in range(3):
                                acc += T[a, i, k, ll] * dN[b, ll]
                            Ke[r, 3 * b + k] += w * acc
                    gi = 0.0
                    for j in range(3):
                        gi += FiT[i, j] * dN[a, j]
                    gi *= w * s * J
                    for m in range(4):
                        Ke[r, 30 + m] += gi * Lq[g, m]
                        Ke[30 + m, r] += gi * Lq[g, m]
            for k in range(4):
                for m in range(4):
                    Ke[30 + k, 30 + m] -= w * s * s * invK * Lq[g, k] * Lq[g, m]
        if want:  # dP/dF has major symmetry: only blocks b >= a were integrated
            for r in range(30):
                for c in range(3 * (r // 3 + 1), 30):
                    Ke[c, r] = Ke[r, c]
        scatter_at(edofs[e], positions[e], Re, Ke, want, res, data)
    return minJ


@nb.njit(cache=True, error_model="numpy")
def _post_kernel(u, q, enodes, dNdX, wdet, Lq, mat, s, Cout, Sout, Jout):
    ne = enodes.shape[0]
    nq = wdet.shape[1]
    F = np.empty((3, 3))
    P = np.empty((3, 3))
    A = np.empty((3, 3, 3, 3))
    for e in range(ne):
        Cout[e] = 0.0
        Sout[e] = 0.0
        Jout[e] = 0.0
        vol = 0.0
        for g in range(nq):
            dN = dNdX[e, g]
            w = wdet[e, g]
            for i in range(3):
                for j in range(3):
                    F[i, j] = 1.0 if i == j else 0.0
                    for a in range(10):
                        F[i, j] += u[enodes[e, a], i] * dN[a, j]
            pg = 0.0
            for k in range(4):
                pg += s * Lq[g, k] * q[enodes[e, k]]
            J, _ = _stress_tangent(F, pg, mat[e, 0], mat[e, 1], mat[e, 2], False, P, A)
            if mat[e, 5] > 0.0 and J > 0.0:
                _add_fibre(F, mat[e, 5], mat[e, 6:9], False, P, A)
            vol += w
            Jout[e] += w * J
            for i in range(3):
                for j in range(3):
                    c = 0.0
                    sg = 0.0
                    for k in range(3):
                        c += F[k, i] * F[k, j]
                        sg += P[i, k] * F[j, k]
                    Cout[e, i, j] += w * c
                    Sout[e, i, j] += w * sg / J
        Cout[e] /= vol
        Sout[e] /= vol
        Jout[e] /= vol
