"""Surface loads on P2 triangles: follower chamber pressure and dead tip traction.

Follower pressure p on a deformed surface with outward normal n (pointing out of the solid, into
the chamber) exerts the traction ``-p n da``; in the reference configuration this is Nanson's
``-p J F^-T N dA``. On a P2 triangle parametrised by (s, t) the deformed area vector is
``x_s × x_t ds dt`` with ``x = X + u``, so the residual contribution of node a is

    R_a = + p ∫ N_a (x_s × x_t) ds dt,

and its (non-symmetric) derivative with respect to the displacement of node b is

    dR_a/du_b = p ∫ N_a (N_b,t [x_s]_× - N_b,s [x_t]_×) ds dt,

where ``[v]_×`` is the cross-product matrix. Loads are pressures [Pa]; the axial force a chamber
really carries in a deformed state is measured by :meth:`FacetSet.resultant` (p times the
deformed bore area), not assumed.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from femcheck.assembly import TRI_QP, TRI_QW, Discretization, p2_tri_shape, scatter

__all__ = ["FacetSet"]


class FacetSet:
    """Oriented P2 boundary triangles of one named boundary.

    Parameters
    ----------
    disc : Discretization
        Discretisation (reference geometry, free dof numbering).
    facets : numpy.ndarray
        Boundary facet indices into ``mesh.facets``.

    Attributes
    ----------
    nodes : numpy.ndarray
        (n, 6) P2 node indices, ordered so that the normal points out of the solid.
    dofs : numpy.ndarray
        (n, 18) free dof indices (-1 where fixed).
    """

    def __init__(self, disc: Discretization, facets: np.ndarray) -> None:
        self.disc = disc
        self.nodes = disc.oriented_facet_nodes(np.asarray(facets))
        n = self.nodes.shape[0]
        self.dofs = disc.free_index[(3 * self.nodes[:, :, None] + np.arange(3)).reshape(n, 18)]
        self.N, self.dN = p2_tri_shape(TRI_QP)
        self.w = TRI_QW

    def area_vectors(self, u: np.ndarray | None = None) -> np.ndarray:
        """Integrated ``∫ N_a n da`` per facet node, shape (n, 6, 3) [m^2].

        Parameters
        ----------
        u : numpy.ndarray, optional
            Nodal displacement (n_nodes, 3) [m]; reference configuration when omitted.

        Returns
        -------
        numpy.ndarray
        """
        x = self.disc.X if u is None else self.disc.X + u
        xe = x[self.nodes]  # (n, 6, 3)
        xs = np.einsum("fai,qa->fqi", xe, self.dN[:, :, 0])
        xt = np.einsum("fai,qa->fqi", xe, self.dN[:, :, 1])
        nda = np.cross(xs, xt)
        return np.einsum("q,qa,fqi->fai", self.w, self.N, nda)

    def reference_area(self) -> float:
        """Reference area of the surface [m^2]."""
        x = self.disc.X[self.nodes]
        xs = np.einsum("fai,qa->fqi", x, self.dN[:, :, 0])
        xt = np.einsum("fai,qa->fqi", x, self.dN[:, :, 1])
        return float(np.einsum("q,fq->", self.w, np.linalg.norm(np.cross(xs, xt), axis=2)))

    def area_weights(self) -> np.ndarray:
        """Consistent nodal weights ``∫ N_a dA`` (reference), shape (n_nodes,) [m^2]."""
        x = self.disc.X[self.nodes]
        xs = np.einsum("fai,qa->fqi", x, self.dN[:, :, 0])
        xt = np.einsum("fai,qa->fqi", x, self.dN[:, :, 1])
        da = np.linalg.norm(np.cross(xs, xt), axis=2)  # (n, q)
        wa = np.einsum("q,qa,fq->fa", self.w, self.N, da)
        out = np.zeros(self.disc.n_nodes)
        np.add.at(out, self.nodes.ravel(), wa.ravel())
        return out

    def resultant(self, pressure: float, u: np.ndarray | None = None) -> np.ndarray:
        """Resultant force of the pressure on the solid, ``-p ∫ n da`` [N], shape (3,).

        Parameters
        ----------
        pressure : float
            p [Pa].
        u : numpy.ndarray, optional
            Nodal displacement (n_nodes, 3) [m]; reference configuration when omitted.

        Returns
        -------
        numpy.ndarray
            The force [N] (zero for a closed cavity; p times the deformed area for one face).
        """
        return -pressure * self.area_vectors(u).sum(axis=(0, 1))

    def assemble_follower(self, u: np.ndarray, pressure: float, K, R: np.ndarray, *,
                          want_tangent: bool = True) -> None:
        """Add the follower-pressure residual and tangent.

        Parameters
        ----------
        u : numpy.ndarray
            Nodal displacement (n_nodes, 3) [m].
        pressure : float
            p [Pa] (positive inflates).
        K : scipy.sparse.csr_matrix
            Fixed-pattern matrix whose data is added to.
        R : numpy.ndarray
            Free residual [N]; added to.
        want_tangent : bool
            Skip the tangent when False.
        """
        if pressure == 0.0 or self.nodes.shape[0] == 0:
            return
        x = self.disc.X + u
        _follower_kernel(x, self.nodes, self.dofs, self.N, self.dN, self.w, pressure,
                         self.disc.indptr, self.disc.indices, K.data, R, want_tangent)


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def _follower_kernel(x, fnodes, fdofs, N, dN, w, p, indptr, indices, data, res, want):
    nf = fnodes.shape[0]
    nq = w.shape[0]
    xs = np.empty(3)
    xt = np.empty(3)
    Ke = np.empty((18, 18))
    Re = np.empty(18)
    for f in range(nf):
        Ke[:, :] = 0.0
        Re[:] = 0.0
        for g in range(nq):
            for i in range(3):
                xs[i] = 0.0
                xt[i] = 0.0
                for a in range(6):
                    xs[i] += x[fnodes[f, a], i] * dN[g, a, 0]
                    xt[i] += x[fnodes[f, a], i] * dN[g, a, 1]
            n0 = xs[1] * xt[2] - xs[2] * xt[1]
            n1 = xs[2] * xt[0] - xs[0] * xt[2]
            n2 = xs[0] * xt[1] - xs[1] * xt[0]
            pw = p * w[g]
            for a in range(6):
                c = pw * N[g, a]
                Re[3 * a] += c * n0
                Re[3 * a + 1] += c * n1
                Re[3 * a + 2] += c * n2
                if not want:
                    continue
                for b in range(6):
                    bt = dN[g, b, 1]
                    bs = dN[g, b, 0]
                    # v = bt * xs - bs * xt ; block = c * [v]_x
                    v0 = bt * xs[0] - bs * xt[0]
                    v1 = bt * xs[1] - bs * xt[1]
                    v2 = bt * xs[2] - bs * xt[2]
                    r = 3 * a
                    s = 3 * b
                    Ke[r, s + 1] -= c * v2
                    Ke[r, s + 2] += c * v1
                    Ke[r + 1, s] += c * v2
                    Ke[r + 1, s + 2] -= c * v0
                    Ke[r + 2, s] -= c * v1
                    Ke[r + 2, s + 1] += c * v0
        scatter(fdofs[f], Re, Ke, want, res, data, indptr, indices)
