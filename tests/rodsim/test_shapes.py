"""Sections of designed modules (rodsim.shapes) against closed forms of the disc, the tube, the
annular sector and the half-disc, and against a fine polygon of a sector chamber with septa."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rodsim import chambered_section, cowper_shear_factor, tube_section

E, NU, RHO = 4.75e5, 0.49, 1100.0  # Pa, -, kg/m^3
G = E / (2 * (1 + NU))
MATERIAL = dict(youngs_modulus=E, poisson_ratio=NU, density=RHO)
ROUND_OFF = 1e-12  # relative: sums of a few terms of similar size


def test_a_disc_with_three_round_chambers_is_the_disc_minus_three_shifted_holes():
    # parallel-axis theorem: each hole removes pi r^4 / 4 + pi r^2 y2^2 from I_11, and over
    # three equally spaced holes sum y2^2 = sum y1^2 = 3 e^2 / 2, so I_11 = I_22
    radius, hole, offset = 0.0188, 0.004, 0.0113
    s = chambered_section(
        outer_radius=radius, count=3, chamber="round", chamber_radius=hole,
        chamber_offset=offset, **MATERIAL,
    )
    area = np.pi * (radius**2 - 3 * hole**2)
    inertia = np.pi * radius**4 / 4 - 3 * np.pi * hole**4 / 4 - np.pi * hole**2 * 1.5 * offset**2
    solid_disc_shear = 6 * (1 + NU) / (7 + 6 * NU)  # Cowper's coefficient of the solid disc
    assert s.bend_twist == pytest.approx([E * inertia, E * inertia, G * 2 * inertia], ROUND_OFF)
    assert s.shear_stretch == pytest.approx(
        [solid_disc_shear * G * area, solid_disc_shear * G * area, E * area], ROUND_OFF
    )
    assert s.linear_density == pytest.approx(RHO * area, ROUND_OFF)
    assert s.chamber_area == pytest.approx(np.pi * hole**2, ROUND_OFF)
    half, height = offset / 2, offset * np.sqrt(3) / 2
    expected = [[-offset, 0.0], [half, -height], [half, height]]
    assert np.allclose(s.chamber_positions, expected, rtol=0, atol=ROUND_OFF * offset)


def test_a_tube_with_four_round_chambers_is_the_tube_minus_four_shifted_holes():
    # chambers on -d1, -d2, +d1, +d2: sum y2^2 = sum y1^2 = 2 e^2; the bore is concentric
    radius, bore, hole, offset = 0.02, 0.003, 0.003, 0.011
    s = chambered_section(
        outer_radius=radius, count=4, chamber="round", bore_radius=bore, chamber_radius=hole,
        chamber_offset=offset, **MATERIAL,
    )
    area = np.pi * (radius**2 - bore**2 - 4 * hole**2)
    inertia = np.pi * (radius**4 - bore**4) / 4 - np.pi * hole**4 - np.pi * hole**2 * 2 * offset**2
    tube_shear = cowper_shear_factor(bore, radius, NU)
    assert s.bend_twist == pytest.approx([E * inertia, E * inertia, G * 2 * inertia], ROUND_OFF)
    assert s.shear_stretch == pytest.approx(
        [tube_shear * G * area, tube_shear * G * area, E * area], ROUND_OFF
    )


def test_chambers_symmetric_about_d1_and_d2_but_unequally_spaced_bend_unequally():
    # chambers at +-alpha and pi +- alpha: the centroid stays on the axis and I_12 = 0, but
    # the holes remove pi r^2 4 e^2 sin^2(alpha) from I_11 and 4 e^2 cos^2(alpha) from I_22
    radius, hole, offset, alpha = 0.02, 0.003, 0.011, np.pi / 6
    angles = np.array([np.pi - alpha, np.pi + alpha, -alpha, alpha])
    s = chambered_section(
        outer_radius=radius, count=4, chamber="round", chamber_radius=hole,
        chamber_offset=offset, angles=angles, **MATERIAL,
    )
    own = np.pi * radius**4 / 4 - np.pi * hole**4
    shifted = np.pi * hole**2 * 4 * offset**2
    inertia_11 = own - shifted * np.sin(alpha) ** 2
    inertia_22 = own - shifted * np.cos(alpha) ** 2
    assert s.bend_twist == pytest.approx(
        [E * inertia_11, E * inertia_22, G * (inertia_11 + inertia_22)], ROUND_OFF
    )


@pytest.mark.parametrize("count", [2, 3, 5])
def test_sector_chambers_without_septa_are_annular_sectors(count):
    # an annular sector a < r < b of opening phi: area (b^2 - a^2) phi / 2, centroid on its
    # bisector at (2/3) (b^3 - a^3) sin(phi/2) / ((b^2 - a^2) phi / 2); together the chambers
    # are the whole annulus, so the solid is two concentric rings, I = pi (R^4 - b^4 + a^4 -
    # bore^4) / 4 about either axis
    radius, bore, inner_wall, outer_wall = 0.02, 0.002, 0.002, 0.003
    a, b = bore + inner_wall, radius - outer_wall
    s = chambered_section(
        outer_radius=radius, count=count, chamber="sector", bore_radius=bore,
        inner_wall=inner_wall, outer_wall=outer_wall, septum=0.0, **MATERIAL,
    )
    phi = 2 * np.pi / count
    sector_area = (b**2 - a**2) * phi / 2
    centroid = (2 / 3) * (b**3 - a**3) * np.sin(phi / 2) / sector_area
    angles = np.pi + phi * np.arange(count)
    expected = centroid * np.column_stack([np.cos(angles), np.sin(angles)])
    area = np.pi * (radius**2 - b**2 + a**2 - bore**2)
    inertia = np.pi * (radius**4 - b**4 + a**4 - bore**4) / 4
    assert s.chamber_area == pytest.approx(sector_area, ROUND_OFF)
    assert np.allclose(s.chamber_positions, expected, rtol=0, atol=ROUND_OFF * radius)
    assert s.shear_stretch[2] == pytest.approx(E * area, ROUND_OFF)
    assert s.bend_twist == pytest.approx([E * inertia, E * inertia, G * 2 * inertia], ROUND_OFF)


def polygon_moments(vertices: np.ndarray) -> np.ndarray:
    """Integrals of 1, x, y, x^2, xy, y^2 over the polygon ``vertices`` (n, 2), anticlockwise
    (the shoelace formulas: Green's theorem on each straight edge)."""
    x, y = vertices[:, 0], vertices[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    return np.array([
        cross.sum() / 2,
        ((x + xn) * cross).sum() / 6,
        ((y + yn) * cross).sum() / 6,
        ((x * x + x * xn + xn * xn) * cross).sum() / 12,
        ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * cross).sum() / 24,
        ((y * y + y * yn + yn * yn) * cross).sum() / 12,
    ])


def unit(angle) -> np.ndarray:
    return np.array([np.cos(angle), np.sin(angle)])


def chamber_polygon(inner, outer, half_wall, start, end, chords) -> tuple[np.ndarray, float]:
    """Vertices of the chamber between the septa at angles ``start`` < ``end`` (their centre
    lines), inscribed in its arcs by ``chords`` chords each, and the largest arc's span, rad.

    A half-wall is the line ``p . n = half_wall`` with n the septum's normal into the chamber:
    it meets the circle of radius c at ``sqrt(c^2 - h^2) u + h n``; the two half-walls meet on
    the bisector at ``h / sin(opening / 2)`` from the axis.
    """
    normal_start, normal_end = unit(start + np.pi / 2), unit(end - np.pi / 2)

    def arc(c, reverse):
        first = np.sqrt(c**2 - half_wall**2) * unit(start) + half_wall * normal_start
        last = np.sqrt(c**2 - half_wall**2) * unit(end) + half_wall * normal_end
        t0, t1 = np.arctan2(first[1], first[0]), np.arctan2(last[1], last[0])
        t1 = t0 + np.mod(t1 - t0, 2 * np.pi)
        t = np.linspace(t0, t1, chords + 1)[:: -1 if reverse else 1]
        return c * np.column_stack([np.cos(t), np.sin(t)]), t1 - t0

    outer_arc, span = arc(outer, reverse=False)
    corner = half_wall / np.sin((end - start) / 2)
    if inner > corner:
        inner_arc, _ = arc(inner, reverse=True)
    else:
        inner_arc = corner * unit((start + end) / 2)[None]
    return np.vstack([outer_arc, inner_arc]), span


SEPTA = {  # count, bore, inner_wall, outer_wall, septum (m); R = 0.02 m
    "3, arcs": (3, 0.002, 0.002, 0.002, 0.0015),
    "4, arcs": (4, 0.003, 0.0015, 0.0025, 0.002),
    "3, corner": (3, 0.0, 0.0005, 0.002, 0.002),  # half-walls meet at 1.15 mm > 0.5 mm
    "2, corner": (2, 0.0, 0.001, 0.002, 0.003),  # parallel half-walls: a straight inner side
}


@pytest.mark.parametrize("design", SEPTA.values(), ids=SEPTA.keys())
def test_sector_chambers_with_septa_agree_with_a_fine_inscribed_polygon(design):
    # each chord of an arc of radius c cutting an angle delta misses a circular segment of
    # area c^2 (delta - sin delta) / 2 < c^2 delta^3 / 12, at most c from the axis: over an arc
    # of span theta the polygon's integral of a monomial of degree k is off by less than
    # c^(2+k) theta delta^2 / 12, on each of the two arcs
    count, bore, inner_wall, outer_wall, septum = design
    radius = 0.02
    s = chambered_section(
        outer_radius=radius, count=count, chamber="sector", bore_radius=bore,
        inner_wall=inner_wall, outer_wall=outer_wall, septum=septum, **MATERIAL,
    )
    a, b = bore + inner_wall, radius - outer_wall
    angles = np.pi + 2 * np.pi * np.arange(count) / count
    half = np.pi / count
    chords = 400
    chambers = []
    for angle in angles:
        vertices, span = chamber_polygon(a, b, septum / 2, angle - half, angle + half, chords)
        chambers.append(polygon_moments(vertices))
    chambers = np.array(chambers)
    degree = np.array([0, 1, 1, 2, 2, 2])
    bound = 2 * b ** (2 + degree) * span * (span / chords) ** 2 / 12
    assert s.chamber_area == pytest.approx(chambers[0, 0], abs=bound[0])
    centroids = chambers[:, 1:3] / chambers[:, :1]
    # centroid = first / area: a relative error of bound[1] / first plus bound[0] / area
    centroid_bound = np.linalg.norm(centroids[0]) * (
        bound[1] / np.linalg.norm(chambers[0, 1:3]) + bound[0] / chambers[0, 0]
    )
    assert np.abs(s.chamber_positions - centroids).max() <= centroid_bound
    inertia_11 = np.pi * (radius**4 - bore**4) / 4 - chambers[:, 5].sum()
    inertia_22 = np.pi * (radius**4 - bore**4) / 4 - chambers[:, 3].sum()
    assert s.bend_twist[0] == pytest.approx(E * inertia_11, abs=E * count * bound[5])
    assert s.bend_twist[1] == pytest.approx(E * inertia_22, abs=E * count * bound[3])


def test_the_inscribed_polygon_of_a_chamber_with_septa_converges_at_second_order():
    # the reference of the test above: its error against the exact section falls as the
    # chord angle squared, so the two agree in the limit, not by a tolerance that hides a gap
    radius, count, bore, inner_wall, outer_wall, septum = 0.02, 3, 0.002, 0.002, 0.002, 0.0015
    s = chambered_section(
        outer_radius=radius, count=count, chamber="sector", bore_radius=bore,
        inner_wall=inner_wall, outer_wall=outer_wall, septum=septum, **MATERIAL,
    )
    a, b, half = bore + inner_wall, radius - outer_wall, np.pi / count
    chords = np.array([25, 50, 100, 200])
    errors = []
    for n in chords:
        vertices, _ = chamber_polygon(a, b, septum / 2, np.pi - half, np.pi + half, int(n))
        errors.append(abs(polygon_moments(vertices)[0] - s.chamber_area))
    order = -np.polyfit(np.log(chords), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.05)


def test_pressure_in_a_half_disc_chamber_bends_with_the_half_disc_centroid():
    # two sector chambers without septum, bore or (in the limit) inner wall: chamber 1 is the
    # half-disc y1 < 0 of radius b, centroid 4 b / (3 pi) on -d1; its pressure p makes the
    # force p pi b^2 / 2 there, the moment (0, p (2/3) b^3, 0); an inner wall eps changes the
    # area by eps^2 / b^2 relative, 1e-14 here
    radius, outer_wall = 0.02, 0.002
    b = radius - outer_wall
    s = chambered_section(
        outer_radius=radius, count=2, chamber="sector", inner_wall=1e-7 * b,
        outer_wall=outer_wall, septum=0.0, **MATERIAL,
    )
    pressure = 5e4  # Pa
    moment, axial = s.actuation(np.array([pressure * s.chamber_area]))
    assert s.chamber_positions[0] == pytest.approx([-4 * b / (3 * np.pi), 0.0], abs=1e-12 * b)
    bending = pressure * 2 / 3 * b**3
    assert moment == pytest.approx([0.0, bending, 0.0], rel=0, abs=1e-12 * bending)
    assert axial == pytest.approx(pressure * np.pi * b**2 / 2, rel=1e-12)


ROUND = dict(outer_radius=0.02, chamber="round", **MATERIAL)
SECTOR = dict(outer_radius=0.02, chamber="sector", **MATERIAL)
REFUSED = {
    "one chamber": (
        dict(ROUND, count=1, chamber_radius=0.003, chamber_offset=0.01), "count must be at least"
    ),
    "overlapping": (
        dict(ROUND, count=6, chamber_radius=0.006, chamber_offset=0.01),
        "chambers 1 and 2 overlap",
    ),
    "through the outer wall": (
        dict(ROUND, count=3, chamber_radius=0.004, chamber_offset=0.016),
        "must be below outer_radius",
    ),
    "into the bore": (
        dict(ROUND, count=3, bore_radius=0.005, chamber_radius=0.004, chamber_offset=0.008),
        "must exceed bore_radius",
    ),
    "centroid off the axis": (
        dict(ROUND, count=3, chamber_radius=0.003, chamber_offset=0.01,
             angles=np.array([np.pi, 0.0, np.pi / 2])),
        "centroid off the axis",
    ),
    "rotated principal axes": (
        dict(ROUND, count=2, chamber_radius=0.003, chamber_offset=0.01,
             angles=np.array([np.pi + 0.3, 0.3])),
        "principal axes",
    ),
    "round with a septum": (
        dict(ROUND, count=3, chamber_radius=0.003, chamber_offset=0.01, septum=0.001),
        "round chambers take no septum",
    ),
    "sector without a septum": (
        dict(SECTOR, count=3, inner_wall=0.002, outer_wall=0.002),
        "sector chambers need septum",
    ),
    "sector with a chamber radius": (
        dict(SECTOR, count=3, inner_wall=0.002, outer_wall=0.002, septum=0.001,
             chamber_radius=0.003),
        "sector chambers take no chamber_radius",
    ),
    "walls leaving no room": (
        dict(SECTOR, count=3, inner_wall=0.01, outer_wall=0.01, septum=0.001), "no room"
    ),
    "septum leaving no chamber": (
        dict(SECTOR, count=3, inner_wall=0.002, outer_wall=0.002, septum=0.032),
        "the septum leaves no chamber",
    ),
    "unequal openings": (
        dict(SECTOR, count=3, inner_wall=0.002, outer_wall=0.002, septum=0.001,
             angles=np.array([np.pi, 0.0, np.pi / 2])),
        "must each open",
    ),
}


@pytest.mark.parametrize("arguments, match", REFUSED.values(), ids=REFUSED.keys())
def test_a_design_that_is_not_a_valid_section_is_refused(arguments, match):
    with pytest.raises(ValueError, match=match):
        chambered_section(**arguments)


@st.composite
def designs(draw) -> dict:
    """Valid equally spaced designs of either kind, rotated freely for 3 or more chambers (an
    isotropic section) and by a multiple of pi/2 for two."""
    radius = draw(st.floats(0.005, 0.05))
    count = draw(st.integers(2, 8))
    bore = radius * draw(st.one_of(st.just(0.0), st.floats(0.05, 0.3)))
    quarter_turns = st.sampled_from([0.0, np.pi / 2])
    rotation = draw(quarter_turns if count == 2 else st.floats(0.0, 2 * np.pi))
    design = dict(
        outer_radius=radius, count=count, bore_radius=bore,
        angles=rotation + np.pi + 2 * np.pi * np.arange(count) / count, **MATERIAL,
    )
    if draw(st.booleans()):
        offset = bore + (radius - bore) * draw(st.floats(0.2, 0.8))
        largest = min(radius - offset, offset - bore, offset * np.sin(np.pi / count))
        hole = largest * draw(st.floats(0.05, 0.95))
        return design | dict(chamber="round", chamber_radius=hole, chamber_offset=offset)
    inner_wall = (radius - bore) * draw(st.floats(0.02, 0.3))
    outer_wall = (radius - bore) * draw(st.floats(0.02, 0.3))
    widest = 2 * (radius - outer_wall) * np.sin(np.pi / count)  # half-walls meet at r = R - w
    septum = widest * draw(st.one_of(st.just(0.0), st.floats(0.0, 0.95)))
    return design | dict(
        chamber="sector", inner_wall=inner_wall, outer_wall=outer_wall, septum=septum
    )


@settings(max_examples=200, deadline=None)
@given(designs())
def test_solid_and_holes_fill_the_disc_and_three_or_more_chambers_bend_alike(design):
    s = chambered_section(**design)
    radius, count = design["outer_radius"], design["count"]
    solid = s.shear_stretch[2] / E
    holes = count * s.chamber_area + np.pi * design["bore_radius"] ** 2
    assert math.isclose(solid + holes, np.pi * radius**2, rel_tol=ROUND_OFF)
    if count >= 3:
        # round-off on the disc's pi R^4 / 4, from which the holes are taken
        assert math.isclose(
            s.bend_twist[0], s.bend_twist[1], rel_tol=0, abs_tol=ROUND_OFF * E * radius**4
        )


def test_a_plain_tube_is_the_chambered_tube_whose_chambers_shrink_to_nothing():
    # three round chambers of radius eps at 6 mm take eps^2-small area and inertia: the
    # chambered tube's values tend to the plain tube's as eps^2 (here eps = 1e-6 m: 1e-8)
    material = dict(youngs_modulus=1e6, poisson_ratio=0.3, density=1000.0)
    plain = tube_section(outer_radius=0.01, bore_radius=0.002, **material)
    holed = chambered_section(outer_radius=0.01, bore_radius=0.002, count=3, chamber="round",
                              chamber_radius=1e-6, chamber_offset=0.006, **material)
    assert plain.bend_twist == pytest.approx(holed.bend_twist, rel=1e-7)
    assert plain.shear_stretch == pytest.approx(holed.shear_stretch, rel=1e-7)
    assert plain.chamber_count == 0
