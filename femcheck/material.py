"""Hyperelastic materials for the femcheck solver.

The strain energy is the decoupled, nearly incompressible form

    W(F) = W_iso(Ī1) + U(J),   Ī1 = J^(-2/3) tr(FᵀF),

with a Yeoh isochoric part ``W_iso = C10 (Ī1-3) + C20 (Ī1-3)^2 + C30 (Ī1-3)^3`` (Neo-Hookean is
``C20 = C30 = 0``) and a volumetric part enforced through the mixed pressure field
``p = U'(J) = K (J - 1)``. In the small-strain limit the shear modulus is ``mu = 2 C10`` and
the bulk modulus is ``K``, so that ``E = 9 K mu / (3 K + mu)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from femcheck.winding import FibreWinding

__all__ = ["HoopReinforcement", "Material", "MaterialSet", "neo_hookean", "yeoh"]


@dataclass(frozen=True)
class Material:
    """Constants of a Yeoh / Neo-Hookean solid.

    Parameters
    ----------
    C10, C20, C30 : float
        Yeoh coefficients [Pa]. Neo-Hookean when ``C20 = C30 = 0``.
    bulk_modulus : float
        Bulk modulus K [Pa]; ``math.inf`` gives the fully incompressible limit.
    density : float
        Mass density [kg/m^3], used only when gravity is switched on.
    name : str
        Label used in reports.
    """

    C10: float
    C20: float = 0.0
    C30: float = 0.0
    bulk_modulus: float = math.inf
    density: float = 0.0
    name: str = "material"

    def __post_init__(self) -> None:
        if not self.C10 > 0.0:
            raise ValueError(f"C10 must be positive, got {self.C10} Pa")
        if not self.bulk_modulus > 0.0:
            raise ValueError(f"bulk modulus must be positive, got {self.bulk_modulus} Pa")
        if self.density < 0.0:
            raise ValueError(f"density must be non-negative, got {self.density} kg/m^3")

    @property
    def shear_modulus(self) -> float:
        """Small-strain shear modulus ``mu = 2 C10`` [Pa]."""
        return 2.0 * self.C10

    @property
    def youngs_modulus(self) -> float:
        """Small-strain Young's modulus ``9 K mu / (3 K + mu)`` [Pa]."""
        mu = self.shear_modulus
        if math.isinf(self.bulk_modulus):
            return 3.0 * mu
        return 9.0 * self.bulk_modulus * mu / (3.0 * self.bulk_modulus + mu)

    @property
    def poisson_ratio(self) -> float:
        """Small-strain Poisson ratio ``(3K - 2mu) / (2 (3K + mu))`` [-]."""
        mu = self.shear_modulus
        if math.isinf(self.bulk_modulus):
            return 0.5
        k = self.bulk_modulus
        return (3.0 * k - 2.0 * mu) / (2.0 * (3.0 * k + mu))

    @property
    def inverse_bulk(self) -> float:
        """``1 / K`` [1/Pa] (0 when incompressible)."""
        return 0.0 if math.isinf(self.bulk_modulus) else 1.0 / self.bulk_modulus


def _bulk_from(mu: float, nu: float) -> float:
    if not -1.0 < nu <= 0.5:
        raise ValueError(f"Poisson ratio must lie in (-1, 0.5], got {nu}")
    if nu == 0.5:
        return math.inf
    return 2.0 * mu * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))


def neo_hookean(
    youngs_modulus: float, poisson_ratio: float, *, density: float = 0.0,
    name: str = "neo-hookean",
) -> Material:
    """Neo-Hookean material from small-strain constants.

    Parameters
    ----------
    youngs_modulus : float
        E [Pa].
    poisson_ratio : float
        ν [-]; ``mu = E / (2 (1 + ν))``, ``K = E / (3 (1 - 2ν))``, ``C10 = mu / 2``.
    density : float
        [kg/m^3].
    name : str
        Label.

    Returns
    -------
    Material

    Examples
    --------
    >>> silicone = neo_hookean(1.0e6, 0.25)
    >>> round(silicone.C10), round(silicone.bulk_modulus)   # mu = 400 kPa, K = E / 1.5
    (200000, 666667)
    """
    if not youngs_modulus > 0.0:
        raise ValueError(f"Young's modulus must be positive, got {youngs_modulus} Pa")
    mu = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    return Material(
        C10=0.5 * mu, bulk_modulus=_bulk_from(mu, poisson_ratio), density=density, name=name
    )


def yeoh(
    C10: float,
    C20: float,
    C30: float,
    *,
    poisson_ratio: float,
    density: float = 0.0,
    name: str = "yeoh",
) -> Material:
    """Yeoh material; the bulk modulus follows from ``mu = 2 C10`` and ν.

    Parameters
    ----------
    C10, C20, C30 : float
        Yeoh coefficients [Pa].
    poisson_ratio : float
        Small-strain ν [-] giving ``K = 2 mu (1 + ν) / (3 (1 - 2ν))``.
    density : float
        [kg/m^3].
    name : str
        Label.

    Returns
    -------
    Material

    Examples
    --------
    >>> round(yeoh(1.0e5, 2.0e4, 0.0, poisson_ratio=0.25).youngs_modulus)   # 2 mu (1 + nu)
    500000
    """
    return Material(
        C10=C10,
        C20=C20,
        C30=C30,
        bulk_modulus=_bulk_from(2.0 * C10, poisson_ratio),
        density=density,
        name=name,
    )


@dataclass(frozen=True, kw_only=True)
class HoopReinforcement:
    """Smeared circumferential fibres in the tube walls: a simplification of the reinforcement
    (the as-built one is :class:`~femcheck.winding.FibreWinding`).

    Every element whose centroid lies at a distance in ``[inner_radius, outer_radius]`` from one
    of the chamber axes gets the tension-only fibre energy ``W_f = k/4 (I4 - 1)²``,
    ``I4 = |F a|²``, with ``a`` the hoop direction about that axis; its small-strain hoop
    modulus is ``2 k``.

    Parameters
    ----------
    modulus : float
        Added small-strain hoop modulus ``2 k`` [Pa] (e.g. ring modulus × ring volume fraction
        of the wall).
    centres : tuple of (float, float)
        Chamber axes (x, y) [m], parallel to z.
    inner_radius, outer_radius : float
        Radial extent of the reinforced wall [m].
    """

    modulus: float
    centres: tuple[tuple[float, float], ...]
    inner_radius: float
    outer_radius: float

    def __post_init__(self) -> None:
        if not self.modulus > 0.0:
            raise ValueError(f"hoop modulus must be positive, got {self.modulus} Pa")
        if not 0.0 <= self.inner_radius < self.outer_radius:
            raise ValueError("need 0 <= inner_radius < outer_radius for the reinforced wall")

    def element_fibres(self, centroids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fibre stiffness k [Pa] and hoop unit vector per element.

        Parameters
        ----------
        centroids : numpy.ndarray
            Element centroids (n, 3) [m].

        Returns
        -------
        k : numpy.ndarray
            (n,) [Pa], zero outside the walls.
        a : numpy.ndarray
            (n, 3) unit hoop directions (zero outside the walls).
        """
        n = centroids.shape[0]
        k = np.zeros(n)
        a = np.zeros((n, 3))
        for cx, cy in self.centres:
            dx, dy = centroids[:, 0] - cx, centroids[:, 1] - cy
            rho = np.hypot(dx, dy)
            inside = (rho >= self.inner_radius) & (rho <= self.outer_radius) & (k == 0.0)
            k[inside] = 0.5 * self.modulus
            a[inside, 0] = -dy[inside] / rho[inside]
            a[inside, 1] = dx[inside] / rho[inside]
        return k, a


@dataclass(frozen=True)
class MaterialSet:
    """Materials per mesh subdomain.

    Parameters
    ----------
    default : Material
        Material of every element not in a listed subdomain.
    by_subdomain : Mapping[str, Material]
        Subdomain name (``mesh.subdomains`` key, e.g. ``"rings"``) to material. Later entries win
        where subdomains overlap.
    reinforcement : HoopReinforcement, optional
        Smeared hoop fibres added on top of the elements' own law (a simplification).
    winding : FibreWinding, optional
        A fibre winding on the tubes' outer walls (a membrane on the facets of those cylinders,
        interfaces under rings and inside plates included).
    """

    default: Material
    by_subdomain: Mapping[str, Material] = field(default_factory=dict)
    reinforcement: HoopReinforcement | None = None
    winding: FibreWinding | None = None

    def element_constants(self, mesh) -> np.ndarray:
        """Per-element constants ``(C10, C20, C30, 1/K, density, k_f, a_x, a_y, a_z)``.

        Parameters
        ----------
        mesh : skfem.MeshTet
            Mesh with optional ``subdomains`` (name to element indices).

        Returns
        -------
        numpy.ndarray
            SI constants, shape (n_elements, 9); ``k_f`` [Pa] and the unit fibre direction
            ``a`` are zero without reinforcement.

        Raises
        ------
        KeyError
            If a subdomain named here is missing from the mesh.
        """
        subdomains = mesh.subdomains or {}
        out = np.zeros((mesh.t.shape[1], 9))
        out[:, :5] = _row(self.default)
        for name, mat in self.by_subdomain.items():
            if name not in subdomains:
                raise KeyError(
                    f"material given for subdomain {name!r}, mesh has {sorted(subdomains)}"
                )
            out[np.asarray(subdomains[name]), :5] = _row(mat)
        if self.reinforcement is not None:
            centroids = mesh.p[:, mesh.t].mean(axis=1).T
            k, a = self.reinforcement.element_fibres(centroids)
            out[:, 5] = k
            out[:, 6:9] = a
        return out

    @property
    def reference_shear_modulus(self) -> float:
        """Shear modulus of the default material [Pa], used to scale the pressure unknowns."""
        return self.default.shear_modulus


def _row(mat: Material) -> np.ndarray:
    return np.array([mat.C10, mat.C20, mat.C30, mat.inverse_bulk, mat.density])


def as_material_set(material: Material | MaterialSet) -> MaterialSet:
    """Wrap a single material into a :class:`MaterialSet`.

    Parameters
    ----------
    material : Material or MaterialSet

    Returns
    -------
    MaterialSet
    """
    if isinstance(material, MaterialSet):
        return material
    if isinstance(material, Material):
        return MaterialSet(default=material)
    raise TypeError(f"expected Material or MaterialSet, got {type(material).__name__}")
