"""Cross-section properties of a designed pneumatic module: a disc, a central bore, chambers.

The solid is the disc of the outer radius minus the bore minus the chambers. Each piece's
moments (the integrals of 1, y1, y2, y1^2, y1 y2, y2^2 over it, with (y1, y2) along (d1, d2))
are exact: the bore and round chambers by closed forms (parallel-axis theorem), sector
chambers by Green's theorem along their boundary of two arcs and two straight half-walls, each
piece integrated in closed form. The solid's moments are the disc's minus the holes'.
"""

from __future__ import annotations

from typing import Literal, get_args

import numpy as np

from rodsim.section import Section, chamber_angles, cowper_shear_factor

#: The shape of the chambers (:func:`chambered_section`).
ChamberKind = Literal["round", "sector"]
#: The arguments each chamber kind needs (and the other kind refuses).
_KIND_ARGUMENTS: dict[str, tuple[str, ...]] = {
    "round": ("chamber_radius", "chamber_offset"),
    "sector": ("outer_wall", "inner_wall", "septum"),
}
#: Degrees of the monomials 1, y1, y2, y1^2, y1 y2, y2^2 whose integrals are a region's moments.
_DEGREES = np.array([0, 1, 1, 2, 2, 2])
#: Relative first moment or product of inertia taken as round-off of a symmetric layout.
_SYMMETRY_TOLERANCE = 1e-9


def chambered_section(
    *,
    outer_radius: float,
    count: int,
    chamber: ChamberKind,
    youngs_modulus: float,
    poisson_ratio: float,
    density: float,
    angles: np.ndarray | None = None,
    bore_radius: float = 0.0,
    chamber_radius: float | None = None,
    chamber_offset: float | None = None,
    outer_wall: float | None = None,
    inner_wall: float | None = None,
    septum: float | None = None,
) -> Section:
    """Effective section of a solid disc with a central bore and ``count`` equal chambers.

    Parameters
    ----------
    outer_radius : float
        Radius of the disc, m.
    count : int
        Number of chambers, at least 2.
    chamber : {"round", "sector"}
        Round bores, or sectors of an annulus separated by straight septa.
    youngs_modulus, poisson_ratio, density : float
        Pa, dimensionless, kg/m^3.
    angles : array (count,), optional
        Direction of each chamber about d3 from d1 toward d2, rad. Default: those of
        :func:`~rodsim.section.chamber_angles` (chamber 1 at pi, the others equally spaced
        anticlockwise).
    bore_radius : float
        Radius of the central bore, m; 0 (the default) for none.
    chamber_radius, chamber_offset : float
        Round chambers: radius of each, and distance of its centre from the axis, m.
    outer_wall, inner_wall : float
        Sector chambers: walls between a chamber and the outside and between it and the bore
        (or the axis), m: the chambers span ``bore_radius + inner_wall < r < outer_radius -
        outer_wall``.
    septum : float
        Sector chambers: thickness of the straight wall between neighbouring chambers, m, its
        centre line radial and midway between their angles. Where the septum's half-walls meet
        beyond ``bore_radius + inner_wall`` (at ``r = septum / (2 sin(pi / count))``), the
        chamber ends in that corner and the wall to the bore is thicker than ``inner_wall``.

    Returns
    -------
    Section
        ``EA = E A``, ``EI_1 = E I_11``, ``EI_2 = E I_22`` (``I_11`` the integral of y2^2,
        ``I_22`` of y1^2 over the solid, about its centroid, exact), ``GJ = G (I_11 + I_22)``
        (the polar moment: exact for the disc and the tube, an upper bound with off-axis holes;
        Saint-Venant's warping is not solved), ``kGA = k G A`` with the Cowper coefficient
        ``k`` of the tube (``bore_radius``, ``outer_radius``; an approximation for chambered
        sections), ``linear_density = density A``; each chamber's area centroid in
        ``chamber_positions`` and one chamber's area in ``chamber_area``.

    Raises
    ------
    ValueError
        For what is not a valid design: fewer than two chambers; arguments missing for the
        chamber kind, or given of the other kind; chambers that overlap each other or the
        bore, or break through the outer wall; sector walls or a septum that leave no chamber;
        sector chambers of unequal openings; a layout whose centroid is off the axis or whose
        d1, d2 are not principal axes.

    Examples
    --------
    The default module's three tubes (:func:`~rodsim.section.tube_bundle`) cast as one solid
    disc that encloses them: the same bores, and with the filling between the tubes the
    section is 2.5 times as stiff axially and 2.8 times in bending and twist.

    >>> from rodsim.section import tube_bundle
    >>> material = dict(youngs_modulus=4.75e5, poisson_ratio=0.49, density=1100.0)
    >>> tubes = tube_bundle(count=3, inner_radius=0.004, outer_radius=0.0075, offset=0.0113,
    ...                     **material)
    >>> disc = chambered_section(outer_radius=0.0188, count=3, chamber="round",
    ...                          chamber_radius=0.004, chamber_offset=0.0113, **material)
    >>> np.allclose(disc.chamber_positions, tubes.chamber_positions)
    True
    >>> round(float(disc.shear_stretch[2] / tubes.shear_stretch[2]), 2)
    2.53
    >>> np.round(disc.bend_twist / tubes.bend_twist, 2).tolist()
    [2.83, 2.83, 2.83]
    """
    given = dict(chamber_radius=chamber_radius, chamber_offset=chamber_offset,
                 outer_wall=outer_wall, inner_wall=inner_wall, septum=septum)
    _check_design(count, chamber, given, bore_radius)
    directions = _chamber_angles(count, angles)
    if chamber == "round":
        holes = _round_chambers(
            outer_radius, bore_radius, chamber_radius, chamber_offset, directions
        )
    else:
        holes = _sector_chambers(
            outer_radius, bore_radius, outer_wall, inner_wall, septum, directions
        )
    return _solid_section(holes, outer_radius, bore_radius, youngs_modulus, poisson_ratio,
                          density)


def _solid_section(holes: np.ndarray, outer_radius: float, bore_radius: float,
                   youngs_modulus: float, poisson_ratio: float, density: float) -> Section:
    """The section of the disc minus the bore minus the chambers of moments ``holes``."""
    axis = np.zeros((1, 2))
    disc, bore = _disc_moments(outer_radius, axis)[0], _disc_moments(bore_radius, axis)[0]
    solid = disc - bore - holes.sum(axis=0)
    area = solid[0]
    inertia_11, inertia_22 = _principal_inertia(solid, outer_radius)
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    shear = cowper_shear_factor(bore_radius, outer_radius, poisson_ratio) * shear_modulus * area
    return Section(
        bend_twist=np.array(
            [
                youngs_modulus * inertia_11,
                youngs_modulus * inertia_22,
                shear_modulus * (inertia_11 + inertia_22),
            ]
        ),
        shear_stretch=np.array([shear, shear, youngs_modulus * area]),
        linear_density=float(density * area),
        chamber_positions=holes[:, 1:3] / holes[:, :1],
        chamber_area=float(holes[0, 0]),
    )


def _check_design(
    count: int, chamber: str, given: dict[str, float | None], bore_radius: float
) -> None:
    """Refuse a chamber count, kind or argument set that is no design (before any geometry)."""
    if count < 2:
        raise ValueError(f"count must be at least 2 (the centroid on the axis), got {count}")
    if chamber not in get_args(ChamberKind):
        raise ValueError(f"unknown chamber kind {chamber!r}: 'round' or 'sector'")
    missing = [name for name in _KIND_ARGUMENTS[chamber] if given[name] is None]
    if missing:
        raise ValueError(f"{chamber} chambers need {', '.join(missing)}")
    foreign = [
        name
        for kind, names in _KIND_ARGUMENTS.items()
        if kind != chamber
        for name in names
        if given[name] is not None
    ]
    if foreign:
        raise ValueError(f"{chamber} chambers take no {', '.join(foreign)}")
    if not bore_radius >= 0:
        raise ValueError(f"bore_radius must be >= 0, got {bore_radius}")


def _chamber_angles(count: int, angles: np.ndarray | None) -> np.ndarray:
    """Each chamber's direction about d3 (count,), rad; by default
    :func:`~rodsim.section.chamber_angles`."""
    if angles is None:
        return chamber_angles(count)
    angles = np.asarray(angles, dtype=float)
    if angles.shape != (count,) or not np.isfinite(angles).all():
        raise ValueError(f"angles must be {count} finite angles (one per chamber), got {angles}")
    return angles


def _round_chambers(
    outer_radius: float,
    bore_radius: float,
    radius: float,
    offset: float,
    angles: np.ndarray,
) -> np.ndarray:
    """Moments (count, 6) of round chambers of ``radius`` at ``offset`` m, refused where they
    break through the outer wall, cut into the bore (or the axis) or overlap each other."""
    if not radius > 0:
        raise ValueError(f"chamber_radius must be positive, got {radius}")
    if not offset + radius < outer_radius:
        raise ValueError(
            f"chamber_offset + chamber_radius = {offset + radius:.6g} m must be below "
            f"outer_radius = {outer_radius:.6g} m (the chamber breaks through the outer wall)"
        )
    if not offset - radius > bore_radius:
        raise ValueError(
            f"chamber_offset - chamber_radius = {offset - radius:.6g} m must exceed "
            f"bore_radius = {bore_radius:.6g} m (the chamber cuts into the bore or the axis)"
        )
    centres = offset * np.column_stack([np.cos(angles), np.sin(angles)])
    distance = np.linalg.norm(centres[:, None] - centres[None], axis=-1)
    first, second = np.nonzero(np.triu(distance <= 2.0 * radius, k=1))
    if first.size:
        raise ValueError(
            f"chambers {first[0] + 1} and {second[0] + 1} overlap: their centres are "
            f"{distance[first[0], second[0]]:.6g} m apart, not more than 2 chamber_radius = "
            f"{2.0 * radius:.6g} m"
        )
    return _disc_moments(radius, centres)


def _sector_chambers(
    outer_radius: float,
    bore_radius: float,
    outer_wall: float,
    inner_wall: float,
    septum: float,
    angles: np.ndarray,
) -> np.ndarray:
    """Moments (count, 6) of sector chambers, refused where the walls leave no chamber or the
    openings differ (one ``chamber_area`` for all)."""
    if not (outer_wall > 0 and inner_wall > 0 and septum >= 0):
        raise ValueError(
            f"outer_wall and inner_wall must be positive and septum >= 0, got {outer_wall}, "
            f"{inner_wall}, {septum}"
        )
    inner, outer = bore_radius + inner_wall, outer_radius - outer_wall
    if not inner < outer:
        raise ValueError(
            f"no room for the chambers: bore_radius + inner_wall = {inner:.6g} m must be below "
            f"outer_radius - outer_wall = {outer:.6g} m"
        )
    start, end = _sector_spans(angles)
    opening = 2.0 * np.pi / angles.size
    if not np.allclose(end - start, opening, rtol=0.0, atol=_SYMMETRY_TOLERANCE):
        raise ValueError(
            f"sector chambers must each open 2 pi / count = {opening:.6g} rad (septa equally "
            f"spaced, midway between neighbouring angles) to share one chamber_area; got "
            f"openings {np.round(end - start, 6).tolist()} rad"
        )
    # the half-walls of a chamber's two septa, at distance septum / 2 from the centre lines
    # that enclose the angle 2 pi / count, meet at r = (septum / 2) / sin(pi / count)
    corner = 0.5 * septum / np.sin(np.pi / angles.size)
    if not corner < outer:
        raise ValueError(
            f"the septum leaves no chamber: its half-walls meet at r = septum / (2 sin(pi / "
            f"count)) = {corner:.6g} m, not below outer_radius - outer_wall = {outer:.6g} m"
        )
    return _sector_moments(max(inner, corner), outer, 0.5 * septum, start, end)


def _sector_spans(angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles (count,) rad of the septum centre lines before and after each chamber
    (anticlockwise), midway between the chamber's angle and its neighbours'."""
    order = np.argsort(np.mod(angles, 2.0 * np.pi))
    ordered = np.mod(angles, 2.0 * np.pi)[order]
    after = 0.5 * (ordered + np.append(ordered[1:], ordered[0] + 2.0 * np.pi))
    before = np.roll(after, 1)
    before[0] -= 2.0 * np.pi
    start, end = np.empty_like(angles), np.empty_like(angles)
    start[order], end[order] = before, after
    return start, end


def _sector_moments(
    inner: float, outer: float, half_wall: float, start: np.ndarray, end: np.ndarray
) -> np.ndarray:
    """Moments (k, 6) of the regions ``inner < r < outer`` between the half-walls of the septa
    at angles ``start`` and ``end`` (k,) rad, each half-wall at ``half_wall`` m from its
    septum's centre line on the chamber's side.

    Green's theorem: a monomial f of degree n has div(f y) = (n + 2) f (Euler), so its integral
    over the region is the boundary integral of f (y1 dy2 - y2 dy1), divided by n + 2. A point
    at radius r and angle t is at r sin|t - beta| from the centre line at angle beta: the
    half-walls cut the circle of radius r at ``start + asin(half_wall / r)`` and ``end -
    asin(half_wall / r)``. The boundary, anticlockwise: the outer arc, the ``end`` half-wall
    inward, the inner arc backward, the ``start`` half-wall outward. ``inner`` at the
    half-walls' meeting point makes the inner arc a point (the chamber's corner).
    """
    shift_in, shift_out = np.arcsin(half_wall / inner), np.arcsin(half_wall / outer)
    outer_start, outer_end = start + shift_out, end - shift_out
    inner_start, inner_end = start + shift_in, end - shift_in
    boundary = (
        _arc_integrals(outer, outer_start, outer_end)
        + _segment_integrals(_polar(outer, outer_end), _polar(inner, inner_end))
        + _arc_integrals(inner, inner_end, inner_start)
        + _segment_integrals(_polar(inner, inner_start), _polar(outer, outer_start))
    )
    return boundary / (_DEGREES + 2)


def _polar(radius: float, angle: np.ndarray) -> np.ndarray:
    """Points (k, 2) m at ``radius`` m and ``angle`` (k,) rad."""
    return radius * np.column_stack([np.cos(angle), np.sin(angle)])


def _arc_integrals(radius: float, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Integrals (k, 6) of f (y1 dy2 - y2 dy1) for the six monomials f along the arcs of
    ``radius`` m about the axis from angle ``start`` to ``end`` (k,) rad.

    On y = c (cos t, sin t), y1 dy2 - y2 dy1 = c^2 dt; the primitives of c^2 f in t are
    c^2 (t, c sin t, -c cos t, c^2 (t/2 + sin 2t / 4), c^2 sin^2 t / 2, c^2 (t/2 - sin 2t / 4)).
    """
    return _arc_primitive(radius, end) - _arc_primitive(radius, start)


def _arc_primitive(radius: float, t: np.ndarray) -> np.ndarray:
    """The primitives of :func:`_arc_integrals` at angles ``t`` (k,) rad: (k, 6)."""
    c = radius
    sin, cos, sin_2t = np.sin(t), np.cos(t), np.sin(2.0 * t)
    terms = [t, c * sin, -c * cos, c**2 * (t / 2 + sin_2t / 4), c**2 * sin**2 / 2]
    return c**2 * np.column_stack([*terms, c**2 * (t / 2 - sin_2t / 4)])


def _segment_integrals(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """Integrals (k, 6) of f (y1 dy2 - y2 dy1) for the six monomials f along the straight
    segments from ``start`` to ``end`` (k, 2) m.

    On y = p0 + s (p1 - p0), 0 <= s <= 1, y1 dy2 - y2 dy1 = (p0 x p1) ds, and f is a
    polynomial of degree <= 2 in s, which Simpson's rule integrates exactly.
    """
    cross = start[:, 0] * end[:, 1] - start[:, 1] * end[:, 0]
    middle = 0.5 * (start + end)
    mean = (_monomials(start) + 4.0 * _monomials(middle) + _monomials(end)) / 6.0
    return cross[:, None] * mean


def _disc_moments(radius: float, centres: np.ndarray) -> np.ndarray:
    """Moments (k, 6) of the discs of ``radius`` m centred at ``centres`` (k, 2) m.

    Parallel-axis theorem: a disc's second moment about a diameter is A r^2 / 4 and its
    product zero, so the integral of y_i y_j is A (r^2 / 4 delta_ij + c_i c_j).
    """
    own = np.array([0.0, 0.0, 0.0, 0.25 * radius**2, 0.0, 0.25 * radius**2])
    return np.pi * radius**2 * (_monomials(centres) + own)


def _monomials(points: np.ndarray) -> np.ndarray:
    """1, y1, y2, y1^2, y1 y2, y2^2 at ``points`` (k, 2) m: (k, 6)."""
    y1, y2 = points[:, 0], points[:, 1]
    return np.column_stack([np.ones_like(y1), y1, y2, y1 * y1, y1 * y2, y2 * y2])


def _principal_inertia(moments: np.ndarray, outer_radius: float) -> tuple[float, float]:
    """I_11 and I_22 (integrals of y2^2 and y1^2) m^4 of the solid's ``moments`` (6,) about its
    centroid, refused unless the centroid is on the axis and d1, d2 are principal axes."""
    area = moments[0]
    centroid = moments[1:3] / area
    if np.linalg.norm(centroid) > _SYMMETRY_TOLERANCE * outer_radius:
        raise ValueError(
            f"the chambers put the section's centroid off the axis, at {centroid.tolist()} m: "
            "a rod's section has its centroid on its axis (equally spaced chambers always do)"
        )
    y1, y2 = centroid
    inertia_22 = moments[3] - area * y1**2
    product = moments[4] - area * y1 * y2
    inertia_11 = moments[5] - area * y2**2
    if abs(product) > _SYMMETRY_TOLERANCE * (inertia_11 + inertia_22):
        raise ValueError(
            f"the chambers make the product of inertia I_12 = {product:.6g} m^4 nonzero: d1 and "
            "d2 must be the section's principal axes (equally spaced chambers make them so for "
            "3 or more chambers, for 2 chambers on d1 or d2)"
        )
    return float(inertia_11), float(inertia_22)


def tube_section(
    *,
    outer_radius: float,
    youngs_modulus: float,
    poisson_ratio: float,
    density: float,
    bore_radius: float = 0.0,
) -> Section:
    """Section of a plain disc or concentric tube without chambers (a connector, a passive
    link).

    Parameters
    ----------
    outer_radius, bore_radius : float
        Outer radius and the central bore's (0: a solid disc), m.
    youngs_modulus, poisson_ratio, density : float
        Pa, dimensionless, kg/m^3.

    Returns
    -------
    Section
        ``EI = E pi (R^4 - r^4) / 4`` about d1 and d2, ``GJ = G pi (R^4 - r^4) / 2`` (exact for
        the disc and the tube), ``EA = E pi (R^2 - r^2)``, ``kGA`` with Cowper's coefficient,
        ``linear_density = density A``, no chambers.

    Examples
    --------
    >>> s = tube_section(outer_radius=0.01, youngs_modulus=3.5e9, poisson_ratio=0.36,
    ...                  density=1240.0)
    >>> round(float(s.bend_twist[0]), 3), s.chamber_count
    (27.489, 0)
    """
    if not 0.0 <= bore_radius < outer_radius:
        raise ValueError(f"bore_radius must lie in [0, outer_radius = {outer_radius}), got "
                         f"{bore_radius}")
    area = np.pi * (outer_radius**2 - bore_radius**2)
    inertia = 0.25 * np.pi * (outer_radius**4 - bore_radius**4)
    shear_modulus = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    shear = cowper_shear_factor(bore_radius, outer_radius, poisson_ratio) * shear_modulus * area
    return Section(
        bend_twist=np.array([youngs_modulus * inertia, youngs_modulus * inertia,
                             shear_modulus * 2.0 * inertia]),
        shear_stretch=np.array([shear, shear, youngs_modulus * area]),
        linear_density=float(density * area),
    )
