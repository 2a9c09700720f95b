"""A fibre winding on the tubes' outer walls: two helical fibre families as a membrane.

Fibre-reinforced pneumatic chambers are wound with a thread (Kevlar, polyester) in a double
helix at ±``angle`` to the tube axis; near 90° the winding acts like dense rings, at the
neutral angle ``arctan(sqrt 2) = 54.7°`` a pressurised tube neither lengthens nor shortens.
The thread is a membrane on the wall's outer surface: for each family the fibres cross a
generator (a line along the tube) every ``pitch``, so there are ``1 / (pitch sin(angle))``
fibres per metre measured across them and the family's stiffness per unit width is

    k = E_f A_f / (pitch sin(angle))    [N/m],   A_f = pi d_f^2 / 4.

With the fibre's Green strain ``E = (I4 - 1) / 2``, ``I4 = |F_s a|^2`` (``a``: the reference
unit fibre direction in the surface, ``F_s`` the surface deformation), the energy per unit
reference area is ``k phi(E)`` with a tension-only law whose stress ``phi'`` is C1:

    phi'(E) = 0                (E <= 0, the thread is slack),
            = E^2 / (2 e_t)    (0 < E < e_t, the toe of the thread's stress-strain curve),
            = E - e_t / 2      (E >= e_t, linear at modulus E_f).

The toe strain ``e_t`` keeps the tangent continuous where fibres go slack, so Newton's method
keeps its quadratic rate when fibres switch on and off; ``e_t = 0`` is the bare kink.

On a P2 triangle with node positions ``x_a`` the fibre vector is ``f = sum_a c_a x_a`` with
``c_a = c^s N_a,s + c^t N_a,t`` (the reference fibre direction in the facet's parameters), so
``dE/dx_a = c_a f``: residual ``R_a = k phi' c_a f`` and the symmetric tangent
``K_ab = k c_a c_b (phi'' f f^T + phi' I)``, integrated over the reference area. At the
exactly unstretched state (|E| < 1e-12, the unloaded reference) the tangent takes the taut
branch phi'' = 1: the residual is unchanged, and the first Newton step from zero load sees the
fibres (on the test tube 9 instead of 15 iterations at toe 1e-3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from femcheck.assembly import TRI_QP, TRI_QW, Cylinder, Discretization, p2_tri_shape, scatter

__all__ = ["FibreWinding", "WindingMembrane", "fibre_stress"]


@dataclass(frozen=True, kw_only=True)
class FibreWinding:
    """A double-helix fibre winding on the outer wall of every tube.

    Parameters
    ----------
    angle : float
        Helix angle to the tube axis [rad], in (0, pi/2]; the two families lie at ±angle
        (pi/2: hoop turns).
    pitch : float
        Axial distance between neighbouring fibres of one family along a generator [m]
        (a single-start winding's lead, 1 / turns per metre).
    fibre_diameter : float
        Thread diameter [m].
    fibre_modulus : float
        Thread Young's modulus [Pa].
    toe_strain : float
        Green strain over which the thread's stiffness ramps up from zero [-] (see the module
        docstring); 0 gives the kinked tension-only law.
    centres : tuple of (float, float)
        Tube axes (x, y) [m], parallel to z.
    radius : float
        Winding radius: the tubes' outer radius [m].
    """

    angle: float
    pitch: float
    fibre_diameter: float
    fibre_modulus: float
    toe_strain: float
    centres: tuple[tuple[float, float], ...]
    radius: float

    def __post_init__(self) -> None:
        if not 0.0 < self.angle <= 0.5 * math.pi:
            raise ValueError(f"winding angle must lie in (0, pi/2] rad, got {self.angle}")
        for name in ("pitch", "fibre_diameter", "fibre_modulus", "radius"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"winding {name} must be positive, got {getattr(self, name)}")
        if not self.toe_strain >= 0.0:
            raise ValueError(f"winding toe_strain must be >= 0, got {self.toe_strain}")

    @property
    def stiffness_per_width(self) -> float:
        """Membrane stiffness of one family across its fibres, ``E_f A_f / (pitch sin)`` [N/m].

        Examples
        --------
        >>> w = FibreWinding(angle=math.pi / 2, pitch=1e-3, fibre_diameter=2e-4,
        ...                  fibre_modulus=1e10, toe_strain=0.0, centres=((0.0, 0.0),),
        ...                  radius=0.01)
        >>> round(w.stiffness_per_width)   # 1e10 Pa * pi (0.1 mm)^2 / 1 mm
        314159
        """
        area = 0.25 * math.pi * self.fibre_diameter**2
        return self.fibre_modulus * area / (self.pitch * math.sin(self.angle))

    def cylinders(self) -> list[Cylinder]:
        """The wound surfaces, one per tube."""
        return [Cylinder(float(cx), float(cy), self.radius) for cx, cy in self.centres]


def fibre_stress(strain: np.ndarray, toe_strain: float) -> tuple[np.ndarray, np.ndarray]:
    """The tension-only law ``phi'(E)`` and its slope ``phi''(E)`` [-] (module docstring).

    Parameters
    ----------
    strain : numpy.ndarray
        Fibre Green strain E [-].
    toe_strain : float
        e_t [-].

    Returns
    -------
    tuple of numpy.ndarray
        ``phi'`` and ``phi''``; the fibre's second Piola stress is ``E_f phi'``.

    Examples
    --------
    >>> s, ds = fibre_stress(np.array([-0.1, 0.0005, 0.01]), 0.001)
    >>> s.tolist(), ds.tolist()
    ([0.0, 0.000125, 0.0095], [0.0, 0.5, 1.0])
    """
    e = np.asarray(strain, dtype=float)
    out = np.empty((2, *e.shape))
    for idx in np.ndindex(e.shape):
        out[0][idx], out[1][idx] = _law(float(e[idx]), toe_strain)
    return out[0], out[1]


@nb.njit(cache=True, inline="always")
def _law(e, toe):
    if e <= 0.0:
        return 0.0, 0.0
    if e < toe:
        return 0.5 * e * e / toe, e / toe
    return e - 0.5 * toe, 1.0


class WindingMembrane:
    """The winding's facets, fibre coefficients and weights on one discretisation.

    Parameters
    ----------
    disc : Discretization
        Reference geometry (curved P2 nodes) and free dof numbering.
    winding : FibreWinding
        The winding.
    facets : numpy.ndarray
        Boundary facet indices on the wound cylinders (see
        :func:`femcheck.assembly.facets_on_cylinder`).

    Attributes
    ----------
    nodes : numpy.ndarray
        (n, 6) P2 node indices.
    coefficients : numpy.ndarray
        (n, 2 nq, 6) ``c_a`` per facet, family and quadrature point [1/m of x].
    weights : numpy.ndarray
        (n, 2 nq) ``k dA`` [N m].
    reference_area : float
        Wound reference area [m^2].
    """

    def __init__(self, disc: Discretization, winding: FibreWinding, facets: np.ndarray) -> None:
        self.disc, self.winding = disc, winding
        self.nodes = disc.facet_nodes(np.asarray(facets))
        n = self.nodes.shape[0]
        self.dofs = disc.free_index[(3 * self.nodes[:, :, None] + np.arange(3)).reshape(n, 18)]
        N, dN = p2_tri_shape(TRI_QP)
        X = disc.X[self.nodes]  # (n, 6, 3)
        xq = np.einsum("qa,fai->fqi", N, X)
        G = np.stack([np.einsum("qa,fai->fqi", dN[:, :, k], X) for k in range(2)], axis=-1)
        area = np.linalg.norm(np.cross(G[..., 0], G[..., 1]), axis=-1)  # (n, q)
        centres = np.asarray(winding.centres, dtype=float)
        # the tube each facet lies on: the nearest axis to its first quadrature point
        nearest = np.argmin(np.linalg.norm(xq[:, :1, None, :2] - centres[None, None], axis=-1),
                            axis=-1)[:, 0]
        radial = xq[..., :2] - centres[nearest][:, None, :]
        radial /= np.linalg.norm(radial, axis=-1, keepdims=True)
        hoop = np.stack([-radial[..., 1], radial[..., 0], np.zeros(radial.shape[:2])], axis=-1)
        axial = np.zeros_like(hoop)
        axial[..., 2] = 1.0
        coef, weight = [], []
        for sign in (1.0, -1.0):
            a = math.cos(winding.angle) * axial + sign * math.sin(winding.angle) * hoop
            # the direction in the facet's parameters (least squares: the tangent-plane part)
            c = np.linalg.solve(np.einsum("fqik,fqil->fqkl", G, G),
                                np.einsum("fqik,fqi->fqk", G, a)[..., None])[..., 0]
            c /= np.linalg.norm(np.einsum("fqik,fqk->fqi", G, c), axis=-1, keepdims=True)
            coef.append(np.einsum("fqk,qak->fqa", c, dN))
            weight.append(winding.stiffness_per_width * TRI_QW[None, :] * area)
        self.coefficients = np.ascontiguousarray(np.concatenate(coef, axis=1))
        self.weights = np.ascontiguousarray(np.concatenate(weight, axis=1))
        self.reference_area = float((TRI_QW[None, :] * area).sum())

    def assemble(self, u: np.ndarray, K, R: np.ndarray, *, want_tangent: bool = True) -> None:
        """Add the membrane's residual and tangent.

        Parameters
        ----------
        u : numpy.ndarray
            Nodal displacement (n_nodes, 3) [m].
        K : scipy.sparse.csr_matrix
            Fixed-pattern matrix whose data is added to.
        R : numpy.ndarray
            Free residual [N]; added to.
        want_tangent : bool
            Skip the tangent when False.
        """
        if self.nodes.shape[0] == 0:
            return
        _membrane_kernel(self.disc.X + u, self.nodes, self.dofs, self.coefficients,
                         self.weights, self.winding.toe_strain, self.disc.indptr,
                         self.disc.indices, K.data, R, want_tangent)

    def strain(self, u: np.ndarray) -> np.ndarray:
        """Fibre Green strain ``(I4 - 1) / 2`` per facet, family and quadrature point [-].

        Parameters
        ----------
        u : numpy.ndarray
            Nodal displacement (n_nodes, 3) [m].

        Returns
        -------
        numpy.ndarray
            (n, 2 nq); the first nq columns are the +angle family.
        """
        f = np.einsum("fga,fai->fgi", self.coefficients, (self.disc.X + u)[self.nodes])
        return 0.5 * (np.einsum("fgi,fgi->fg", f, f) - 1.0)


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def _membrane_kernel(x, fnodes, fdofs, coef, weight, toe, indptr, indices, data, res, want):
    nf = fnodes.shape[0]
    ng = weight.shape[1]
    Ke = np.empty((18, 18))
    Re = np.empty(18)
    f = np.empty(3)
    for e in range(nf):
        Ke[:, :] = 0.0
        Re[:] = 0.0
        for g in range(ng):
            for i in range(3):
                f[i] = 0.0
                for a in range(6):
                    f[i] += coef[e, g, a] * x[fnodes[e, a], i]
            strain = 0.5 * (f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - 1.0)
            s, ds = _law(strain, toe)
            if abs(strain) < 1e-12:  # unstretched: the taut tangent (module docstring)
                ds = 1.0
            if s == 0.0 and ds == 0.0:
                continue
            w = weight[e, g]
            for a in range(6):
                ca = w * coef[e, g, a]
                for i in range(3):
                    Re[3 * a + i] += ca * s * f[i]
                if not want:
                    continue
                for b in range(6):
                    cab = ca * coef[e, g, b]
                    for i in range(3):
                        for j in range(3):
                            v = cab * ds * f[i] * f[j]
                            if i == j:
                                v += cab * s
                            Ke[3 * a + i, 3 * b + j] += v
        scatter(fdofs[e], Re, Ke, want, res, data, indptr, indices)
