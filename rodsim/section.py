"""Cross-sections: the stiffness a rod element carries, and where its chambers sit."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class Section:
    """Effective section of a rod (constant along a module).

    Parameters
    ----------
    bend_twist : array (3,)
        Diagonal of the bending/twist stiffness ``B = diag(EI_1, EI_2, GJ)`` in the material
        frame (d1, d2, d3), N m^2. ``EI_1`` resists curvature about d1.
    shear_stretch : array (3,)
        Diagonal of the shear/stretch stiffness ``K = diag(kGA_1, kGA_2, EA)``, N.
    linear_density : float
        Mass per unit reference length, kg/m (used by gravity).
    chamber_positions : array (k, 2)
        Centre of each pressure chamber in the section, (d1, d2) components, m. A chamber
        force ``F`` acts along d3 at that point: a moment ``F (r x d3)`` and, with axial
        actuation, a stretching force ``F``.
    chamber_area : float
        Bore area of one chamber, m^2 (turns chamber force into pressure).
    bending_gain, axial_gain : float
        Actuation gains, dimensionless: the chamber moment is ``bending_gain F (r x d3)`` and,
        with axial actuation, the stretching force ``axial_gain F``. 1 (the default) is the
        ideal chamber; other values are effective gains, e.g. identified from a 3D model.

    Examples
    --------
    >>> s = Section.isotropic(bending=0.0148, torsion=0.01, axial=180.0, shear=48.0,
    ...                       linear_density=0.42)
    >>> s.bend_twist.tolist()
    [0.0148, 0.0148, 0.01]
    """

    bend_twist: np.ndarray
    shear_stretch: np.ndarray
    linear_density: float
    chamber_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    chamber_area: float = 0.0
    bending_gain: float = 1.0
    axial_gain: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "bend_twist", np.asarray(self.bend_twist, dtype=float))
        object.__setattr__(self, "shear_stretch", np.asarray(self.shear_stretch, dtype=float))
        positions = np.asarray(self.chamber_positions, dtype=float).reshape(-1, 2)
        object.__setattr__(self, "chamber_positions", positions)
        if self.bend_twist.shape != (3,) or self.shear_stretch.shape != (3,):
            raise ValueError("bend_twist and shear_stretch must each have three entries")
        if np.any(self.bend_twist <= 0) or np.any(self.shear_stretch <= 0):
            raise ValueError("all stiffnesses must be positive")
        if not (np.isfinite(self.bending_gain) and np.isfinite(self.axial_gain)):
            raise ValueError("the actuation gains must be finite")

    @classmethod
    def isotropic(
        cls,
        *,
        bending: float,
        torsion: float,
        axial: float,
        shear: float,
        linear_density: float,
        chamber_positions: np.ndarray | None = None,
        chamber_area: float = 0.0,
        bending_gain: float = 1.0,
        axial_gain: float = 1.0,
    ) -> Section:
        """Section with equal stiffness about both bending axes (EI, GJ in N m^2; EA, kGA in N)."""
        return cls(
            bend_twist=np.array([bending, bending, torsion]),
            shear_stretch=np.array([shear, shear, axial]),
            linear_density=linear_density,
            chamber_positions=np.zeros((0, 2)) if chamber_positions is None else chamber_positions,
            chamber_area=chamber_area,
            bending_gain=bending_gain,
            axial_gain=axial_gain,
        )

    @property
    def chamber_count(self) -> int:
        """Number of chambers in the section."""
        return self.chamber_positions.shape[0]

    def actuation(self, forces: np.ndarray) -> tuple[np.ndarray, float]:
        """Active moment (3,) N m in the material frame and axial force N of chamber forces
        ``forces`` (the first ``forces.size`` chambers), N.

        The moment is ``bending_gain sum F_i (r_i x d3)`` with ``r_i = (r1, r2, 0)``, i.e.
        ``(F r2, -F r1, 0)``; the axial force ``axial_gain sum F_i`` (used by axial actuation).

        Examples
        --------
        >>> s = Section.isotropic(bending=1.0, torsion=1.0, axial=1.0, shear=1.0,
        ...                       linear_density=0.0, chamber_positions=[[-0.01, 0.0]],
        ...                       bending_gain=0.5, axial_gain=2.0)
        >>> moment, axial = s.actuation(np.array([2.0]))
        >>> np.round(moment, 6).tolist(), axial
        ([0.0, 0.01, 0.0], 4.0)
        """
        r = self.chamber_positions[: forces.size]
        moment = self.bending_gain * np.array([forces @ r[:, 1], -(forces @ r[:, 0]), 0.0])
        return moment, self.axial_gain * float(forces.sum())


def chamber_angles(count: int) -> np.ndarray:
    """Directions of ``count`` equally spaced chambers about d3, rad from d1 toward d2:
    chamber 1 on the -d1 side (at pi), so that its pressure bends the rod toward +d1.

    Examples
    --------
    >>> np.round(np.degrees(chamber_angles(3)), 9).tolist()
    [180.0, 300.0, 420.0]
    """
    return np.pi + 2.0 * np.pi * np.arange(count) / count


def chamber_layout(count: int, offset: float) -> np.ndarray:
    """Chamber centres (d1, d2), m: ``count`` chambers at :func:`chamber_angles`, radius
    ``offset``.

    Examples
    --------
    >>> np.round(chamber_layout(3, 0.01) * 1e3, 3).tolist()
    [[-10.0, 0.0], [5.0, -8.66], [5.0, 8.66]]
    """
    angles = chamber_angles(count)
    return offset * np.column_stack([np.cos(angles), np.sin(angles)])


def min_chamber_offset(count: int, outer_radius: float) -> float:
    """Smallest chamber offset at which ``count`` equally spaced tubes do not overlap, m.

    Neighbouring tube axes are ``2 a sin(pi / count)`` apart; they must be more than two
    outer radii apart.

    Examples
    --------
    >>> round(min_chamber_offset(3, 0.0075), 6)   # 2 ro / sqrt(3)
    0.00866
    """
    return outer_radius / float(np.sin(np.pi / count))


def cowper_shear_factor(inner_radius: float, outer_radius: float, poisson_ratio: float) -> float:
    """Timoshenko shear coefficient of a hollow circular section (Cowper 1966), dimensionless.

    Examples
    --------
    >>> round(cowper_shear_factor(0.0, 1.0, 0.3), 4)   # solid circle: 6(1+nu)/(7+6nu)
    0.8864
    """
    m2 = (inner_radius / outer_radius) ** 2
    nu = poisson_ratio
    q = (1.0 + m2) ** 2
    return 6.0 * (1.0 + nu) * q / ((7.0 + 6.0 * nu) * q + (20.0 + 12.0 * nu) * m2)


def tube_bundle(
    *,
    count: int,
    inner_radius: float,
    outer_radius: float,
    offset: float,
    youngs_modulus: float,
    poisson_ratio: float,
    density: float,
) -> Section:
    """Section of ``count`` equal tubes tied into one cross-section (the pneumatic module).

    The linking elements keep the tubes' axes parallel and at ``offset`` from the robot axis,
    so the section bends about the bundle centroid (parallel-axis theorem) and twists as one
    body. Each tube shears with its own Cowper coefficient.

    Parameters
    ----------
    count : int
        Number of chambers (tubes), at least 2 so that the centroid is on the robot axis.
    inner_radius, outer_radius : float
        Bore and outer radius of a tube, m.
    offset : float
        Distance from the robot axis to each tube axis (the study's ``a``), m.
    youngs_modulus, poisson_ratio, density : float
        Pa, dimensionless, kg/m^3.

    Returns
    -------
    Section
        With ``EI_i = E sum(I_tube + A_tube y_i^2)``, ``GJ = G sum(J_tube + A_tube a^2)``,
        ``EA = E count A_tube``, ``kGA = k_Cowper G count A_tube``, chambers from
        :func:`chamber_layout`, ``chamber_area = pi ri^2``.

    Examples
    --------
    >>> s = tube_bundle(count=3, inner_radius=0.004, outer_radius=0.0075, offset=0.0113,
    ...                 youngs_modulus=4.75e5, poisson_ratio=0.49, density=1100.0)
    >>> round(float(s.shear_stretch[2]), 1), round(float(s.bend_twist[0]), 5)
    (180.2, 0.01476)
    """
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    tube_area = np.pi * (outer_radius**2 - inner_radius**2)
    tube_inertia = 0.25 * np.pi * (outer_radius**4 - inner_radius**4)
    positions = chamber_layout(count, offset)
    inertia_1 = count * tube_inertia + tube_area * np.sum(positions[:, 1] ** 2)
    inertia_2 = count * tube_inertia + tube_area * np.sum(positions[:, 0] ** 2)
    polar = count * (2.0 * tube_inertia + tube_area * offset**2)
    area = count * tube_area
    shear = cowper_shear_factor(inner_radius, outer_radius, poisson_ratio) * shear_modulus * area
    return Section(
        bend_twist=np.array(
            [youngs_modulus * inertia_1, youngs_modulus * inertia_2, shear_modulus * polar]
        ),
        shear_stretch=np.array([shear, shear, youngs_modulus * area]),
        linear_density=density * area,
        chamber_positions=positions,
        chamber_area=np.pi * inner_radius**2,
    )
