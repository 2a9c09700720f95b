"""Specification of femcheck.mesh on coarse meshes, against the closed-form sizes of the geometry.

Straight-sided tetrahedra replace every circle of radius r by an inscribed polygon with chords of
length at most c: c <= h on the circles themselves (gmsh splits a curve into ceil(length / h)
pieces) and c <= 1.5 h across a surface triangle (``MAX_EDGE_OVER_H``, a specification of the
mesher checked below). Such a polygon's area falls short of pi r^2 by pi r^2 (1 - sin(theta)/theta)
with theta = 2 asin(c / 2r): that bounds every volume. A triangle spanning a cylinder is tilted
from it by at most theta / 2, so a triangulated cylinder's area is within the fraction
1 / cos(theta / 2) - 1 of the exact one, either way (a Schwarz lantern can exceed it).
"""

from __future__ import annotations

import math
import subprocess
import sys
import time

import numpy as np
import pytest
import skfem

import femcheck.mesh
from femcheck.assembly import Discretization, curve_to_cylinders
from femcheck.errors import GeometryError
from femcheck.mesh import build_mesh, tip_centre_node
from femcheck.point import surface_cylinders
from femcheck.pressure import FacetSet
from pipelines.config import parse_config
from pipelines.files.meshcache import cached_mesh, mesh_cache_key, study_mesh

from .study import OFFSET, bar, module, short_module, tube

H = 0.004  # coarse on purpose: the defects scale with (h / r)^2 and are bounded exactly
MAX_EDGE_OVER_H = 1.5
CHAMBER_H = H / 2  # the chamber-wall size of the convergence study (chamber_h = h / 2)
GEOMETRY = module()


def chord_angle(radius: float, chord: float = MAX_EDGE_OVER_H * H) -> float:
    return 2.0 * math.asin(min(1.0, chord / (2.0 * radius)))


def disc_deficit(radius: float, chord: float = MAX_EDGE_OVER_H * H) -> float:
    """Largest area lost by an inscribed polygon with chords up to ``chord`` [m^2]."""
    theta = chord_angle(radius, chord)
    return math.pi * radius**2 * (1.0 - math.sin(theta) / theta)


def lateral_area_fraction(radius: float) -> float:
    """Largest relative error of a triangulated cylinder's area [-]."""
    return 1.0 / math.cos(chord_angle(radius) / 2.0) - 1.0


def tet_volumes(mesh: skfem.MeshTet, elements=None) -> np.ndarray:
    t = mesh.t if elements is None else mesh.t[:, elements]
    a, b, c, d = (mesh.p[:, t[i]] for i in range(4))
    return np.abs(np.einsum("ij,ij->j", np.cross(b - a, c - a, axis=0), d - a)) / 6.0


def facet_areas(mesh: skfem.MeshTet, facets) -> np.ndarray:
    x = mesh.p[:, mesh.facets[:, facets]]
    return np.linalg.norm(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0], axis=0), axis=0) / 2


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("meshes")


@pytest.fixture(scope="module")
def module_mesh():
    return build_mesh(GEOMETRY, H)


@pytest.fixture(scope="module")
def half_mesh():
    return build_mesh(GEOMETRY, H, half=True)


@pytest.fixture(scope="module")
def refined_half_mesh():
    """The half module with its chamber walls meshed at ``CHAMBER_H``."""
    return build_mesh(GEOMETRY, H, half=True, chamber_h=CHAMBER_H)


@pytest.fixture(scope="module")
def curved(module_mesh):
    """The P2 discretisation of the module with its mid-edge nodes curved onto the cylinders."""
    disc = Discretization(module_mesh, {"clamp": (0, 1, 2)}, 1.0)
    straight = disc.X.copy()
    moved = curve_to_cylinders(disc, surface_cylinders(GEOMETRY))
    return disc, straight, moved


def test_module_mesh_carries_the_named_groups(module_mesh):
    assert set(module_mesh.boundaries) == {"clamp", "tip", "chamber_1", "chamber_2", "chamber_3"}
    assert set(module_mesh.subdomains) == {"silicone", "links", "rings"}


def test_material_groups_partition_the_elements(module_mesh):
    labels = np.concatenate([np.asarray(v) for v in module_mesh.subdomains.values()])
    np.testing.assert_array_equal(np.sort(labels), np.arange(module_mesh.t.shape[1]))


def test_clamp_is_the_plane_z_0_and_tip_the_plane_z_minus_length(module_mesh):
    clamp = module_mesh.p[2, module_mesh.facets[:, module_mesh.boundaries["clamp"]]]
    tip = module_mesh.p[2, module_mesh.facets[:, module_mesh.boundaries["tip"]]]
    np.testing.assert_allclose(clamp, 0.0, atol=1e-12)
    np.testing.assert_allclose(tip, -GEOMETRY.length, atol=1e-12)


def test_clamp_and_tip_cover_the_whole_cap_disc(module_mesh):
    disc = math.pi * GEOMETRY.cap_radius**2
    for name in ("clamp", "tip"):
        area = facet_areas(module_mesh, module_mesh.boundaries[name]).sum()
        assert 0.0 < disc - area <= disc_deficit(GEOMETRY.cap_radius, chord=H)


def test_each_chamber_surface_lies_on_its_bore_or_its_closing_caps(module_mesh):
    for bore in GEOMETRY.chamber_bores():
        x = module_mesh.p[:, module_mesh.facets[:, module_mesh.boundaries[bore.name]]]
        x = x.reshape(3, -1)
        on_wall = np.abs(bore.radial_distance(x) - bore.radius) < 1e-9
        on_caps = (np.isclose(x[2], bore.z_top) | np.isclose(x[2], bore.z_bottom)) & (
            bore.radial_distance(x) <= bore.radius + 1e-9)
        assert np.all(on_wall | on_caps)


def test_chamber_wetted_area_is_bore_wall_plus_caps_within_the_polygon_bound(module_mesh):
    for bore in GEOMETRY.chamber_bores():
        area = facet_areas(module_mesh, module_mesh.boundaries[bore.name]).sum()
        wall = 2 * math.pi * bore.radius * (bore.z_top - bore.z_bottom)
        bound = wall * lateral_area_fraction(bore.radius) + 2 * disc_deficit(bore.radius, H)
        assert abs(bore.wetted_area - area) <= bound


def volume_bounds() -> dict[str, float]:
    """Largest volume error of each group of the full module [m^3] (polygon deficits x heights)."""
    n, caps = GEOMETRY.chamber_count, GEOMETRY.base_cap_thickness + GEOMETRY.end_cap_thickness
    spans = sum(top - bottom for top, bottom in GEOMETRY.gaps())
    links = GEOMETRY.link_thickness * len(GEOMETRY.link_position_fractions)
    ring_length = GEOMETRY.ring_width * len(GEOMETRY.ring_spans())
    ring_outer = GEOMETRY.outer_radius + GEOMETRY.ring_thickness
    rim, ro, ri = GEOMETRY.cap_radius, GEOMETRY.outer_radius, GEOMETRY.inner_radius
    return {
        "silicone": disc_deficit(rim) * caps + n * spans * (disc_deficit(ro) + disc_deficit(ri)),
        "links": (disc_deficit(rim) + n * disc_deficit(ri)) * links,
        "rings": n * ring_length * (disc_deficit(ring_outer) + disc_deficit(ro)),
    }


def test_group_volumes_match_the_closed_form_within_the_polygon_bound(module_mesh):
    exact, bounds = GEOMETRY.volumes(), volume_bounds()
    for name, elements in module_mesh.subdomains.items():
        volume = tet_volumes(module_mesh, elements).sum()
        assert abs(volume - exact[name]) <= bounds[name], name


def test_surface_edges_stay_within_one_and_a_half_mesh_sizes(module_mesh):
    edges = np.unique(module_mesh.f2e[:, module_mesh.boundary_facets()])
    x = module_mesh.p[:, module_mesh.edges[:, edges]]
    assert np.linalg.norm(x[:, 0] - x[:, 1], axis=0).max() <= MAX_EDGE_OVER_H * H


def test_volumes_share_nodes_at_their_interfaces(module_mesh):
    rounded = np.round(module_mesh.p / 1e-9).astype(np.int64)
    assert np.unique(rounded, axis=1).shape[1] == module_mesh.p.shape[1]


def test_rings_are_bonded_to_the_tube_walls_over_their_whole_bore(module_mesh):
    ring = np.zeros(module_mesh.t.shape[1], dtype=bool)
    ring[module_mesh.subdomains["rings"]] = True
    interior = np.nonzero(module_mesh.f2t[1] >= 0)[0]
    left, right = module_mesh.f2t[:, interior]
    contact = facet_areas(module_mesh, interior[ring[left] != ring[right]]).sum()
    ro, w = GEOMETRY.outer_radius, GEOMETRY.ring_width
    count = GEOMETRY.chamber_count * len(GEOMETRY.ring_spans())
    bore = 2 * math.pi * ro * w * count
    assert abs(bore - contact) <= bore * lateral_area_fraction(ro)


def test_chamber_refinement_meshes_the_chamber_walls_at_the_finer_size(refined_half_mesh):
    edges = np.unique(refined_half_mesh.f2e[:, refined_half_mesh.boundaries["chamber_1"]])
    x = refined_half_mesh.p[:, refined_half_mesh.edges[:, edges]]
    assert np.linalg.norm(x[:, 0] - x[:, 1], axis=0).max() <= MAX_EDGE_OVER_H * CHAMBER_H


# The same module with its chambers placed counterclockwise from chamber 1: in the last bits
# another layout, and gmsh's 4 mm triangulation of it has flat elements by chamber 1's bore
FLAT_BY_THE_BORE = module(chamber_centres=tuple(
    (OFFSET * math.cos(angle), OFFSET * math.sin(angle))
    for angle in (math.pi + k * 2 * math.pi / 3 for k in range(3))))


def end_face_push_error(mesh: skfem.MeshTet, geometry) -> tuple[float, float]:
    """How far the curved end face of the half model's chamber 1 is from pushing p pi ri^2 (as
    an area, m^2), and the bound of the P2 interpolation of its longest rim chord."""
    disc = Discretization(mesh, {"clamp": (0, 1, 2), "symmetry": (1,)}, 1.0)
    curve_to_cylinders(disc, surface_cylinders(geometry))
    bore = geometry.chamber_bores()[0]  # chamber 1, cut in half by the plane y = 0
    facets = np.asarray(mesh.boundaries[bore.name])
    heights = mesh.p[2, mesh.facets[:, facets]]
    end = facets[np.all(np.isclose(heights, bore.z_bottom), axis=0)]
    half_area = FacetSet(disc, end).area_vectors().sum(axis=(0, 1))[2]
    x = mesh.p[:, mesh.facets[:, end]]
    on_rim = np.isclose(bore.radial_distance(x.reshape(3, -1)), bore.radius).reshape(3, -1)
    chords = [np.linalg.norm(x[:, i, both] - x[:, j, both], axis=0)
              for i, j in ((0, 1), (1, 2), (0, 2)) for both in [on_rim[i] & on_rim[j]]]
    theta = chord_angle(bore.radius, chord=np.concatenate(chords).max())
    bound = 2 * math.pi * bore.radius**2 * theta**3 / (72 * math.sqrt(3))
    return abs(2 * half_area - math.pi * bore.radius**2), bound


def test_refined_chamber_walls_curve_so_the_pressure_pushes_the_end_face_with_p_pi_ri2(
        refined_half_mesh):
    # walls at h / 2: no element by the bore is too flat to curve
    error, bound = end_face_push_error(refined_half_mesh, GEOMETRY)
    assert error <= bound


def test_where_curving_would_flatten_an_element_its_interior_nodes_follow_the_wall():
    # Curving a chord moves its mid-edge node by the sagitta s and changes det J at the chord's
    # ends by about 4 s / (element height): at h = 4 mm some elements by the 4 mm bore would be
    # inverted. Their interior mid-edge nodes follow the curved wall instead. Had their curving
    # been undone, the end face would stay a polygon there and the half model's loaded chamber
    # would push 2.5 % short, as it did before; now the push is p pi ri^2 up to the P2
    # interpolation of the arc, as on the refined walls.
    error, bound = end_face_push_error(build_mesh(FLAT_BY_THE_BORE, H, half=True),
                                       FLAT_BY_THE_BORE)
    assert error <= bound


def test_corner_refinement_meshes_the_re_entrant_edges_at_the_finer_size():
    # the bore's rims at the caps and the tube walls' junctions with the plates and the rings
    corner_h = H / 2
    mesh = build_mesh(GEOMETRY, H, half=True, corner_h=corner_h)
    bore = GEOMETRY.chamber_bores()[0]
    link = GEOMETRY.slabs()[1]
    ring_top, ring_bottom = GEOMETRY.ring_spans()[0]
    a, b = mesh.p[:, mesh.edges[0]], mesh.p[:, mesh.edges[1]]
    for radius, z in ((bore.radius, bore.z_top), (bore.radius, bore.z_bottom),
                      (GEOMETRY.outer_radius, link.z_top), (GEOMETRY.outer_radius, link.z_bottom),
                      (GEOMETRY.outer_radius, ring_top), (GEOMETRY.outer_radius, ring_bottom)):
        on = np.ones(a.shape[1], dtype=bool)
        for x in (a, b):
            on &= np.isclose(x[2], z) & np.isclose(bore.radial_distance(x), radius)
        assert on.any()
        assert np.linalg.norm(a[:, on] - b[:, on], axis=0).max() <= MAX_EDGE_OVER_H * corner_h


def test_a_vertex_sits_at_the_tip_face_centre(module_mesh, half_mesh):
    for mesh in (module_mesh, half_mesh):
        node = tip_centre_node(mesh, GEOMETRY)
        np.testing.assert_allclose(mesh.p[:, node], GEOMETRY.tip_centre, atol=1e-12)


def test_half_model_keeps_y_at_most_0_with_chamber_1_and_the_chamber_on_minus_y(half_mesh):
    # rod numbering: chamber 2 is on +y, chamber 3 on -y
    assert half_mesh.p[1].max() <= 1e-12
    assert set(half_mesh.boundaries) == {"clamp", "tip", "chamber_1", "chamber_3", "symmetry"}


def test_half_model_symmetry_face_is_the_plane_y_0(half_mesh):
    y = half_mesh.p[1, half_mesh.facets[:, half_mesh.boundaries["symmetry"]]]
    np.testing.assert_allclose(y, 0.0, atol=1e-12)


def test_half_model_holds_half_of_the_closed_form_volume(half_mesh):
    exact = sum(GEOMETRY.volumes().values())
    half = tet_volumes(half_mesh).sum()
    assert abs(2 * half - exact) <= sum(volume_bounds().values())


def test_circles_are_split_into_chords_no_longer_than_h(module_mesh):
    bore = GEOMETRY.chamber_bores()[0]
    edges = module_mesh.edges
    a, b = module_mesh.p[:, edges[0]], module_mesh.p[:, edges[1]]
    rim = (np.isclose(a[2], bore.z_top) & np.isclose(b[2], bore.z_top)
           & np.isclose(bore.radial_distance(a), bore.radius)
           & np.isclose(bore.radial_distance(b), bore.radius))
    assert rim.sum() >= 2 * math.pi * bore.radius / H
    assert np.linalg.norm(a[:, rim] - b[:, rim], axis=0).max() <= H


def test_curved_bores_restore_the_cap_area_that_sets_the_chamber_force(module_mesh, curved):
    # P2 interpolation of an arc of angle theta errs by at most r theta^3 / (72 sqrt 3) radially
    disc, _, moved = curved
    assert moved > 0
    bore = GEOMETRY.chamber_bores()[0]
    facets = np.asarray(module_mesh.boundaries[bore.name])
    heights = module_mesh.p[2, module_mesh.facets[:, facets]]
    cap = facets[np.all(np.isclose(heights, bore.z_top), axis=0)]
    area = FacetSet(disc, cap).reference_area()
    theta = chord_angle(bore.radius, chord=H)
    bound = 2 * math.pi * bore.radius**2 * theta**3 / (72 * math.sqrt(3))
    straight = facet_areas(module_mesh, cap).sum()
    assert abs(area - math.pi * bore.radius**2) <= bound < math.pi * bore.radius**2 - straight


def test_moved_mid_edge_nodes_lie_on_a_cylinder_or_inside_and_every_element_keeps_its_volume(
        module_mesh, curved):
    disc, straight, on_cylinder = curved
    moved = np.any(disc.X != straight, axis=1)
    on_any = np.zeros(moved.sum(), dtype=bool)
    for cyl in surface_cylinders(GEOMETRY):
        rho = np.hypot(disc.X[moved, 0] - cyl.cx, disc.X[moved, 1] - cyl.cy)
        on_any |= np.abs(rho - cyl.radius) < 1e-12
    assert on_any.sum() == on_cylinder
    on_boundary = np.zeros(disc.n_nodes, dtype=bool)
    on_boundary[disc.facet_nodes(module_mesh.boundary_facets()).ravel()] = True
    followers = np.nonzero(moved)[0][~on_any]
    assert followers.size > 0  # the coarse mesh has flat elements by the bores
    assert not on_boundary[followers].any()  # those that followed the wall are interior
    np.testing.assert_array_equal(disc.X[moved & on_boundary, 2],
                                  straight[moved & on_boundary, 2])  # z is kept on the wall
    assert disc.volumes().min() > 0


def test_solid_cylinder_mesh_has_clamp_tip_and_its_volume():
    cylinder = bar(radius=0.01, length=0.1)
    mesh = build_mesh(cylinder, 0.005)
    assert set(mesh.boundaries) == {"clamp", "tip"} and set(mesh.subdomains) == {"silicone"}
    theta = 2.0 * math.asin(MAX_EDGE_OVER_H * 0.005 / 0.02)
    deficit = math.pi * 0.01**2 * (1 - math.sin(theta) / theta) * 0.1
    assert 0.0 < cylinder.volumes()["silicone"] - tet_volumes(mesh).sum() <= deficit


def test_closed_tube_mesh_has_one_closed_chamber():
    closed = tube()
    mesh = build_mesh(closed, 0.004, half=True)
    assert set(mesh.boundaries) == {"clamp", "tip", "chamber_1", "symmetry"}
    (bore,) = closed.chamber_bores()
    x = mesh.p[:, mesh.facets[:, mesh.boundaries["chamber_1"]]].reshape(3, -1)
    assert np.all(bore.radial_distance(x) <= bore.radius + 1e-9)


def test_a_cache_hit_returns_the_same_mesh_without_calling_gmsh(cache_dir, monkeypatch):
    geometry = short_module()
    start = time.perf_counter()
    first = cached_mesh(geometry, 0.005, half=False, chamber_h=None, cache_dir=cache_dir)
    miss = time.perf_counter() - start

    def no_gmsh(*args, **kwargs):
        raise AssertionError("gmsh called on a cache hit")

    monkeypatch.setattr(femcheck.mesh.gmsh, "initialize", no_gmsh)
    start = time.perf_counter()
    second = cached_mesh(geometry, 0.005, half=False, chamber_h=None, cache_dir=cache_dir)
    hit = time.perf_counter() - start
    assert [p.suffix for p in cache_dir.iterdir()] == [".npz"]
    assert hit < miss
    np.testing.assert_array_equal(first.p, second.p)
    np.testing.assert_array_equal(first.t, second.t)
    for name, facets in first.boundaries.items():
        np.testing.assert_array_equal(facets, second.boundaries[name])
    for name, elements in first.subdomains.items():
        np.testing.assert_array_equal(elements, second.subdomains[name])


def test_cache_key_follows_shape_sizes_and_half_flag_but_not_ring_material():
    def key(geometry=GEOMETRY, h=H, half=False, chamber_h=None, corner_h=None):
        return mesh_cache_key(geometry, h, half=half, chamber_h=chamber_h, corner_h=corner_h)

    assert key() != key(h=H / 2)
    assert key() != key(half=True)
    assert len({key(), key(chamber_h=H / 2), key(corner_h=H / 2)}) == 3
    assert key() != key(module(ring_width=0.0015))
    assert key() == key(module(ring_youngs_modulus=5e6))


def test_a_study_meshes_with_the_sizes_of_its_fem_table(tmp_path, monkeypatch):
    asked = {}

    def build(geometry, h, **sizes):
        asked.update(h=h, **sizes)
        return build_mesh(bar(), 0.01)

    monkeypatch.setattr(femcheck.mesh, "build_mesh", build)
    monkeypatch.setattr(femcheck, "build_mesh", build)
    fem = parse_config({"fem": {"mesh_size": 0.005, "chamber_mesh_size": 0.004,
                                "corner_mesh_size": 0.0025}}).fem
    study_mesh(fem, short_module(), half=True, out_dir=tmp_path)
    assert asked == {"h": 0.005, "half": True, "chamber_h": 0.004, "corner_h": 0.0025}


@pytest.mark.parametrize(
    ("geometry", "h", "field"),
    [(module(chamber_centres=()), H, "chamber_centres"),
     (module(ring_width=0.01), H, "ring_width"),
     (GEOMETRY, 0.0, "h"),
     (GEOMETRY, math.inf, "h")])
def test_bad_input_is_rejected_before_gmsh_runs(geometry, h, field, tmp_path, monkeypatch):
    def no_gmsh(*args, **kwargs):
        raise AssertionError("gmsh called before validation")

    monkeypatch.setattr(femcheck.mesh.gmsh, "initialize", no_gmsh)
    with pytest.raises(GeometryError, match=f"^{field} = "):
        build_mesh(geometry, h)
    with pytest.raises(GeometryError, match=f"^{field} = "):
        cached_mesh(geometry, h, half=False, chamber_h=None, cache_dir=tmp_path)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("field", ["chamber_h", "corner_h"])
def test_a_refinement_coarser_than_h_is_rejected_before_gmsh_runs(field, monkeypatch):
    def no_gmsh(*args, **kwargs):
        raise AssertionError("gmsh called before validation")

    monkeypatch.setattr(femcheck.mesh.gmsh, "initialize", no_gmsh)
    with pytest.raises(GeometryError, match=f"^{field} = "):
        build_mesh(GEOMETRY, H, **{field: 2 * H})


#: Meshes a bar, then sends itself SIGTERM: the handler set before meshing must get it.
SIGNAL_AFTER_MESHING = """
import os, signal, time
from femcheck.geometry import SolidCylinder
from femcheck.mesh import build_mesh
signal.signal(signal.SIGTERM, lambda signum, frame: print("handled", flush=True))
build_mesh(SolidCylinder(radius=0.01, length=0.1), 0.01)
os.kill(os.getpid(), signal.SIGTERM)
time.sleep(0.1)
"""


def test_meshing_leaves_the_processs_own_signal_handlers():
    # before: gmsh.initialize installed C handlers that ended the process on SIGTERM, so a
    # stopped `softreach run` died in its FEM without saying what it kept
    done = subprocess.run([sys.executable, "-c", SIGNAL_AFTER_MESHING], capture_output=True,
                          text=True, check=False)
    assert done.returncode == 0 and done.stdout == "handled\n", done
