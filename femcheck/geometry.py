"""Geometries the FEM can mesh: the three-chamber module and two closed-form test bodies.

Conventions (all SI, metres): the body axis is the z axis, the clamped base face lies in the
plane z = 0 and the body hangs along -z to z = -length, exactly like the rod; the tip face centre
is (0, 0, -length). femcheck does not place the chambers itself: a module is given the lab
(x, y) centre of every chamber, chamber k (1-based) being the k-th centre and the boundary
``chamber_k`` of the mesh. The geometries are plain frozen dataclasses with no knowledge of any
configuration file and no default sizes; ``validate()`` raises
:class:`~femcheck.errors.GeometryError` before anything is meshed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from femcheck.errors import GeometryError

SlabKind = Literal["base_cap", "link", "end_cap"]


def _require_positive(field: str, value: float) -> None:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise GeometryError(field, value, "must be a finite number > 0 (m)")


@dataclass(frozen=True)
class Slab:
    """A solid plate normal to the axis: a cap or a linking element.

    Attributes
    ----------
    kind : {"base_cap", "link", "end_cap"}
        What the plate is.
    z_top, z_bottom : float
        Heights of its upper and lower faces [m], ``z_top > z_bottom``.
    """

    kind: SlabKind
    z_top: float
    z_bottom: float

    @property
    def thickness(self) -> float:
        """Plate thickness [m]."""
        return self.z_top - self.z_bottom


@dataclass(frozen=True, kw_only=True)
class ChamberBore:
    """The exact cylinder of one chamber (its bore), for curving straight-sided facets.

    Attributes
    ----------
    name : str
        Boundary name of the chamber's wetted surface, ``chamber_k``.
    centre_x, centre_y : float
        Position of the bore axis [m] (parallel to z).
    radius : float
        Bore radius [m].
    z_top, z_bottom : float
        Heights of the flat faces closing the bore at the base and at the free end [m].
    """

    name: str
    centre_x: float
    centre_y: float
    radius: float
    z_top: float
    z_bottom: float

    def radial_distance(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance of points from the bore axis.

        Parameters
        ----------
        points : ndarray, shape (3, n)
            Coordinates [m].

        Returns
        -------
        ndarray, shape (n,)
            Distance from the axis [m].
        """
        return np.hypot(points[0] - self.centre_x, points[1] - self.centre_y)

    def project(self, points: NDArray[np.float64]) -> NDArray[np.float64]:
        """Move points radially (at constant z) onto the bore cylinder.

        Parameters
        ----------
        points : ndarray, shape (3, n)
            Coordinates [m] of points near the lateral bore surface (not on its axis).

        Returns
        -------
        ndarray, shape (3, n)
            The projected points [m]; the inputs are not modified.
        """
        projected = np.array(points, dtype=np.float64, copy=True)
        scale = self.radius / self.radial_distance(points)
        projected[0] = self.centre_x + (points[0] - self.centre_x) * scale
        projected[1] = self.centre_y + (points[1] - self.centre_y) * scale
        return projected

    @property
    def wetted_area(self) -> float:
        """Exact area of the whole bore surface: lateral wall plus both flat ends [m^2]."""
        return 2.0 * math.pi * self.radius * (self.z_top - self.z_bottom) + 2.0 * math.pi * (
            self.radius**2
        )


@dataclass(frozen=True, kw_only=True)
class ModuleGeometry:
    """The three-chamber pneumatic module (any chamber count), in metres.

    The solid is made of: a base cap (solid disc) from z = 0 to ``-base_cap_thickness`` whose top
    face is the clamp; ``chamber_count`` tubes (annuli) running between the plates; linking
    elements (discs pierced by the bores) centred at ``link_position_fractions * length`` below
    the clamp; an end cap (solid disc) closing the chambers whose bottom face z = -length is the
    tip face; and reinforcement rings (annuli of their own material on the outer tube walls),
    ``rings_per_gap`` of them on every tube in every free span between two plates, evenly spaced.
    Every plate is a disc of radius ``offset + outer_radius + cap_rim_width`` (the rim keeps the
    disc's edge off the tubes' outer walls, which a tangent disc would touch along a line).

    All fields are keyword-only and required (the study's values live in the configuration).

    Attributes
    ----------
    length : float
        Module length, clamp face to tip face [m].
    inner_radius, outer_radius : float
        Tube bore and outer radius [m].
    chamber_centres : tuple of (float, float)
        Lab (x, y) position of each tube axis [m], chamber 1 first. femcheck trusts them: that
        the tubes do not overlap is checked where the centres are made.
    base_cap_thickness, end_cap_thickness : float
        Thickness of the clamp-side and free-end caps [m].
    cap_rim_width : float
        Radial margin of the plates beyond the tubes' outer walls [m].
    link_position_fractions : tuple of float
        Centre of each linking element below the clamp, as a fraction of ``length``, increasing.
    link_thickness : float
        Thickness of each linking element [m].
    rings_per_gap : int
        Reinforcement rings on each tube in each free span between two plates (0: none).
    ring_width : float
        Axial width of a ring [m].
    ring_thickness : float
        Radial thickness of a ring [m] (its bore is the tube's outer wall).
    ring_youngs_modulus : float
        Small-strain Young's modulus of the ring material [Pa].
    ring_poissons_ratio : float
        Small-strain Poisson's ratio of the ring material [-].
    wall_through_links : bool
        Mesh the tube walls inside the link plates as pieces of their own (the plates cut at
        the tubes' outer radius), so that the outer-wall cylinder runs through the plates as a
        mesh surface: needed by a winding (:class:`~femcheck.winding.FibreWinding`), which
        continues through the plates. A meshing layout, not a physical size; off, the plates
        are discs pierced by the bores.
    """

    length: float
    inner_radius: float
    outer_radius: float
    chamber_centres: tuple[tuple[float, float], ...]
    base_cap_thickness: float
    end_cap_thickness: float
    cap_rim_width: float
    link_position_fractions: tuple[float, ...]
    link_thickness: float
    rings_per_gap: int
    ring_width: float
    ring_thickness: float
    ring_youngs_modulus: float
    ring_poissons_ratio: float
    wall_through_links: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "link_position_fractions", tuple(float(f) for f in self.link_position_fractions)
        )
        object.__setattr__(
            self, "chamber_centres",
            tuple((float(x), float(y)) for x, y in np.asarray(self.chamber_centres,
                                                              dtype=float).reshape(-1, 2)),
        )

    # -- derived quantities -------------------------------------------------------------------
    @property
    def chamber_count(self) -> int:
        """Number of tubes/chambers [-]."""
        return len(self.chamber_centres)

    @property
    def offset(self) -> float:
        """Largest distance of a tube axis from the module axis [m].

        Rounded to 1e-12 m, so that round-off in centres computed from angles does not change
        the plates (and the mesh).
        """
        return round(max((math.hypot(x, y) for x, y in self.chamber_centres), default=0.0), 12)

    @property
    def cap_radius(self) -> float:
        """Radius of the caps and linking discs, ``offset + outer_radius + cap_rim_width`` [m]."""
        return self.offset + self.outer_radius + self.cap_rim_width

    @property
    def chamber_length(self) -> float:
        """Length of each chamber between the caps [m]."""
        return self.length - self.base_cap_thickness - self.end_cap_thickness

    @property
    def tube_wall_area(self) -> float:
        """Cross-section of all tube walls together, N pi (r_o^2 - r_i^2) [m^2]."""
        return self.chamber_count * math.pi * (self.outer_radius**2 - self.inner_radius**2)

    @property
    def tip_centre(self) -> tuple[float, float, float]:
        """Centre of the tip face [m]."""
        return (0.0, 0.0, -self.length)

    def slabs(self) -> tuple[Slab, ...]:
        """The plates from the clamp downward: base cap, linking elements, end cap."""
        plates = [Slab("base_cap", 0.0, -self.base_cap_thickness)]
        for fraction in self.link_position_fractions:
            z_centre = -fraction * self.length
            half = 0.5 * self.link_thickness
            plates.append(Slab("link", z_centre + half, z_centre - half))
        plates.append(Slab("end_cap", -self.length + self.end_cap_thickness, -self.length))
        return tuple(plates)

    def gaps(self) -> tuple[tuple[float, float], ...]:
        """Free tube spans (z_top, z_bottom) between consecutive plates [m]."""
        plates = self.slabs()
        return tuple((a.z_bottom, b.z_top) for a, b in zip(plates[:-1], plates[1:], strict=True))

    def ring_spans(self) -> tuple[tuple[float, float], ...]:
        """Axial extent (z_top, z_bottom) of every ring on one tube [m]; the same on all tubes."""
        spans = []
        for z_top, z_bottom in self.gaps():
            pitch = (z_top - z_bottom) / max(self.rings_per_gap, 1)
            for k in range(self.rings_per_gap):
                z_centre = z_top - (k + 0.5) * pitch
                spans.append((z_centre + 0.5 * self.ring_width, z_centre - 0.5 * self.ring_width))
        return tuple(spans)

    def chamber_bores(self) -> tuple[ChamberBore, ...]:
        """The exact bore cylinder of every chamber, chamber 1 first."""
        z_top, z_bottom = -self.base_cap_thickness, -self.length + self.end_cap_thickness
        return tuple(
            ChamberBore(name=f"chamber_{k + 1}", centre_x=float(x), centre_y=float(y),
                        radius=self.inner_radius, z_top=z_top, z_bottom=z_bottom)
            for k, (x, y) in enumerate(self.chamber_centres)
        )

    def volumes(self) -> dict[str, float]:
        """Exact volume of each material group of the full model [m^3].

        Returns
        -------
        dict
            ``silicone`` (caps and tube walls), ``links`` and ``rings``; the groups a mesh of this
            geometry carries under the same names.
        """
        disc = math.pi * self.cap_radius**2
        bores = self.chamber_count * math.pi * self.inner_radius**2
        spans = sum(top - bottom for top, bottom in self.gaps())
        ring_section = math.pi * ((self.outer_radius + self.ring_thickness) ** 2
                                  - self.outer_radius**2)
        ring_total = self.chamber_count * len(self.ring_spans())
        return {
            "silicone": disc * (self.base_cap_thickness + self.end_cap_thickness)
            + self.tube_wall_area * spans,
            "links": (disc - bores) * self.link_thickness * len(self.link_position_fractions),
            "rings": ring_section * self.ring_width * ring_total,
        }

    # -- validation ---------------------------------------------------------------------------
    def validate(self) -> ModuleGeometry:
        """Check that the module can be built; return it unchanged.

        Raises
        ------
        GeometryError
            Non-positive sizes, no chamber, inner radius not below the outer one, rings of
            neighbouring tubes that overlap, plates that overlap or leave the length, rings that
            do not fit their span. That the tubes themselves do not overlap is not checked here.
        """
        for name in ("length", "inner_radius", "outer_radius", "base_cap_thickness",
                     "end_cap_thickness", "cap_rim_width"):
            _require_positive(name, getattr(self, name))
        if self.chamber_count < 1 or not np.all(np.isfinite(self.chamber_centres)):
            raise GeometryError("chamber_centres", self.chamber_centres,
                                "at least one finite (x, y) centre (m)")
        if self.inner_radius >= self.outer_radius:
            raise GeometryError("inner_radius", self.inner_radius,
                                f"must be < outer_radius = {self.outer_radius} m")
        if self.chamber_length <= 0:
            raise GeometryError(
                "end_cap_thickness", self.end_cap_thickness,
                f"base_cap_thickness + end_cap_thickness must be < length = {self.length} m",
            )
        self._validate_links()
        self._validate_rings()
        return self

    def _validate_links(self) -> None:
        fractions = self.link_position_fractions
        if not fractions:
            return
        _require_positive("link_thickness", self.link_thickness)
        if any(not (0.0 < f < 1.0) for f in fractions):
            raise GeometryError("link_position_fractions", fractions,
                                "each must lie strictly between 0 (clamp) and 1 (tip)")
        if any(b <= a for a, b in zip(fractions[:-1], fractions[1:], strict=True)):
            raise GeometryError("link_position_fractions", fractions, "must increase strictly")
        for z_top, z_bottom in self.gaps():
            if z_top <= z_bottom:
                raise GeometryError(
                    "link_position_fractions", fractions,
                    f"links of thickness {self.link_thickness} m must clear each other and the "
                    f"caps (chambers run from z = {-self.base_cap_thickness} to "
                    f"{-self.length + self.end_cap_thickness} m)",
                )

    def _validate_rings(self) -> None:
        if not (isinstance(self.rings_per_gap, int | np.integer) and self.rings_per_gap >= 0):
            raise GeometryError("rings_per_gap", self.rings_per_gap, "must be an integer >= 0")
        if self.rings_per_gap == 0:
            return
        for name in ("ring_width", "ring_thickness", "ring_youngs_modulus"):
            _require_positive(name, getattr(self, name))
        if not (-1.0 < self.ring_poissons_ratio < 0.5):
            raise GeometryError("ring_poissons_ratio", self.ring_poissons_ratio,
                                "must lie in (-1, 0.5)")
        shortest = min(top - bottom for top, bottom in self.gaps())
        if self.rings_per_gap * self.ring_width >= shortest:
            raise GeometryError(
                "ring_width", self.ring_width,
                f"rings_per_gap = {self.rings_per_gap} rings must fit the shortest gap between "
                f"links/caps ({shortest:.6g} m): ring_width < "
                f"{shortest / self.rings_per_gap:.6g} m",
            )
        if self.chamber_count >= 2:
            centres = np.asarray(self.chamber_centres)
            gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2)
            spacing = float(gaps[~np.eye(self.chamber_count, dtype=bool)].min())
            ring_outer = self.outer_radius + self.ring_thickness
            if spacing <= 2.0 * ring_outer:
                raise GeometryError(
                    "ring_thickness", self.ring_thickness,
                    f"rings of neighbouring tubes overlap: must be < "
                    f"{spacing / 2 - self.outer_radius:.6g} m",
                )


@dataclass(frozen=True)
class SolidCylinder:
    """A solid circular cylinder clamped at z = 0 hanging to z = -length (Timoshenko check).

    Attributes
    ----------
    radius : float
        Cylinder radius [m].
    length : float
        Cylinder length [m].
    """

    radius: float
    length: float

    @property
    def tip_centre(self) -> tuple[float, float, float]:
        """Centre of the tip face [m]."""
        return (0.0, 0.0, -self.length)

    def chamber_bores(self) -> tuple[ChamberBore, ...]:
        """No chambers: an empty tuple."""
        return ()

    def volumes(self) -> dict[str, float]:
        """Exact volume of the single group ``silicone`` [m^3]."""
        return {"silicone": math.pi * self.radius**2 * self.length}

    def validate(self) -> SolidCylinder:
        """Check that both sizes are positive; return the geometry unchanged."""
        _require_positive("radius", self.radius)
        _require_positive("length", self.length)
        return self


@dataclass(frozen=True, kw_only=True)
class ClosedTube:
    """A thick-walled tube on the z axis closed by a solid cap at each end (Lamé check).

    The base cap occupies 0 >= z >= -cap_thickness (its top face is the clamp), the end cap
    -length + cap_thickness >= z >= -length (its bottom face is the tip); the bore between them
    is the single chamber ``chamber_1``.

    Attributes
    ----------
    inner_radius, outer_radius : float
        Bore and outer radius [m].
    length : float
        Overall length including both caps [m].
    cap_thickness : float
        Thickness of each end cap [m].
    """

    inner_radius: float
    outer_radius: float
    length: float
    cap_thickness: float

    @property
    def tip_centre(self) -> tuple[float, float, float]:
        """Centre of the tip face [m]."""
        return (0.0, 0.0, -self.length)

    def chamber_bores(self) -> tuple[ChamberBore, ...]:
        """The single bore, ``chamber_1``."""
        return (ChamberBore(name="chamber_1", centre_x=0.0, centre_y=0.0,
                            radius=self.inner_radius, z_top=-self.cap_thickness,
                            z_bottom=-self.length + self.cap_thickness),)

    def volumes(self) -> dict[str, float]:
        """Exact volume of the single group ``silicone`` [m^3]."""
        outer = math.pi * self.outer_radius**2 * self.length
        bore = math.pi * self.inner_radius**2 * (self.length - 2.0 * self.cap_thickness)
        return {"silicone": outer - bore}

    def validate(self) -> ClosedTube:
        """Check sizes and radii; return the geometry unchanged."""
        for name in ("inner_radius", "outer_radius", "length", "cap_thickness"):
            _require_positive(name, getattr(self, name))
        if self.inner_radius >= self.outer_radius:
            raise GeometryError("inner_radius", self.inner_radius,
                                f"must be < outer_radius = {self.outer_radius} m")
        if 2.0 * self.cap_thickness >= self.length:
            raise GeometryError("cap_thickness", self.cap_thickness,
                                f"two caps must be shorter than length = {self.length} m")
        return self


Geometry = ModuleGeometry | SolidCylinder | ClosedTube


def _plain(value: object) -> object:
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def geometry_fields(geometry: Geometry) -> dict[str, object]:
    """All fields of a geometry plus its kind, as plain JSON-ready values (for hashing/attrs).

    Parameters
    ----------
    geometry : ModuleGeometry or SolidCylinder or ClosedTube
        Any femcheck geometry.

    Returns
    -------
    dict
        ``kind`` (the class name) and every field; tuples become lists. Lengths in m.

    Examples
    --------
    >>> geometry_fields(SolidCylinder(radius=0.01, length=0.1))
    {'kind': 'SolidCylinder', 'radius': 0.01, 'length': 0.1}
    """
    fields = {k: _plain(v) for k, v in dataclasses.asdict(geometry).items()}
    return {"kind": type(geometry).__name__, **fields}
