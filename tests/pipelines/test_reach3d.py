"""Specification of the three-chamber 3D workspace (pipelines.sweep.reach3d): boundary and
volume."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipelines.config import parse_config
from pipelines.model import build_rod, load_family, solver_settings
from pipelines.sweep.reach3d import (
    ChamberGrid,
    boundary_triangles,
    check_boundary,
    kuhn_tetrahedra,
    monte_carlo_volume,
    reach_summary,
    reachable_volume,
    solve_chamber_grid,
    tetrahedron_jacobians,
)
from rodsim import snake_order

FMAX = 10.0  # N, the study's chamber force range
THREE = ((1, "force"), (2, "force"), (3, "force"))


def box_grid(n: int, upper: float = FMAX) -> tuple[np.ndarray, ...]:
    return (np.linspace(0.0, upper, n),) * 3


def mesh(forces) -> np.ndarray:
    return np.stack(np.meshgrid(*forces, indexing="ij"), axis=-1)


def robot(actuation: str):
    config = parse_config({"robot": {"actuation": actuation, "elements": 10}})
    rod = build_rod(config)
    return rod, load_family(config, rod, chambers=THREE), solver_settings(config)


def arc_tips(rod, forces_grid: np.ndarray) -> np.ndarray:
    """Closed form without tip load: the chamber forces F give the rest curvature
    u = B^-1 sum_k F_k (r_k x d3) and the stretch nu = 1 + sum F / EA, so the rod is a
    circular arc: tip = nu D^T [(w x e3)(1 - cos kL) / k + e3 sin(kL) / k], u = k w."""
    section = rod.modules[0].section
    r = section.chamber_positions[:3]
    F = forces_grid.reshape(-1, 3)
    moment = np.column_stack([F @ r[:, 1], -(F @ r[:, 0]), np.zeros(len(F))])
    u = moment / section.bend_twist
    kappa = np.linalg.norm(u, axis=1)
    nu = 1.0 + F.sum(axis=1) / section.shear_stretch[2]
    length = rod.length
    safe = np.where(kappa > 0, kappa, 1.0)
    w = u / safe[:, None]
    e3 = np.array([0.0, 0.0, 1.0])
    side = np.where(kappa > 0, (1 - np.cos(kappa * length)) / safe, 0.0)
    along = np.where(kappa > 0, np.sin(kappa * length) / safe, length)
    material = side[:, None] * np.cross(w, e3) + along[:, None] * e3
    tips = nu[:, None] * material @ rod.base_directors  # D^T v: rows of D are d1, d2, d3
    return tips.reshape(forces_grid.shape)


def gauss_jacobian_volume(rod, points: int) -> float:
    """Integral of |det d tip / dF| over the box by Gauss-Legendre (the map is injective)."""
    nodes, weights = np.polynomial.legendre.leggauss(points)
    f = 0.5 * FMAX * (nodes + 1.0)
    w = 0.5 * FMAX * weights
    F = mesh((f, f, f)).reshape(-1, 3)
    h = 1e-4  # N; central differences of the closed form, error ~1e-9 relative
    columns = []
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        columns.append((arc_tips(rod, F + step) - arc_tips(rod, F - step)) / (2 * h))
    det = np.abs(np.linalg.det(np.stack(columns, axis=-1)))
    return float((det * np.einsum("i,j,k->ijk", w, w, w).ravel()).sum())


def test_snake_path_visits_every_point_once_stepping_to_a_neighbour():
    order = snake_order((3, 4, 5))
    assert sorted(order.tolist()) == list(range(60))
    steps = np.abs(np.diff(np.array(np.unravel_index(order, (3, 4, 5))).T, axis=0)).sum(axis=1)
    assert (steps == 1).all()


def test_face_image_of_an_affine_map_encloses_its_determinant_times_the_box():
    forces = (np.array([0.0, 1.0, 4.0]), np.array([0.0, 2.0, 3.0, 5.0]), np.array([1.0, 2.0]))
    A = np.array([[1.0, 0.2, -0.3], [0.4, 2.0, 0.1], [0.0, -0.5, 0.7]])
    tips = mesh(forces) @ A.T
    box = 4.0 * 5.0 * 1.0
    assert reachable_volume(tips) == pytest.approx(abs(np.linalg.det(A)) * box, rel=1e-13)
    assert np.allclose(tetrahedron_jacobians(tips, forces), np.linalg.det(A), rtol=1e-12)


def test_kuhn_tetrahedra_fill_the_box_and_match_its_faces():
    shape = (3, 4, 2)
    points = mesh(tuple(np.arange(n, dtype=float) for n in shape)).reshape(-1, 3)
    tets = kuhn_tetrahedra(shape)
    p = points[tets]
    volumes = np.einsum(
        "ij,ij->i", p[:, 1] - p[:, 0], np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 0])
    )
    assert (volumes > 0).all() and volumes.sum() / 6 == pytest.approx(2 * 3 * 1)
    # the faces of the tetrahedra that no other tetrahedron shares are the boundary triangles
    faces = np.sort(
        np.concatenate(
            [tets[:, [0, 1, 2]], tets[:, [0, 1, 3]], tets[:, [0, 2, 3]], tets[:, [1, 2, 3]]]
        ),
        axis=1,
    )
    unique, counts = np.unique(faces, axis=0, return_counts=True)
    outer = {tuple(f) for f in unique[counts == 1]}
    assert outer == {tuple(f) for f in np.sort(boundary_triangles(shape), axis=1)}


def test_a_fold_is_reported_where_the_jacobian_changes_sign():
    # (u, v, w) -> (u, v, w^2): det J = 2 w < 0 on the cells below w = 0 (one third of them)
    forces = (np.linspace(0, 1, 3), np.linspace(0, 1, 4), np.linspace(-1.0, 2.0, 7))
    grid = mesh(forces)
    tips = grid.copy()
    tips[..., 2] = grid[..., 2] ** 2
    check = check_boundary(tips, forces)
    assert check.orientation == 1 and not check.valid
    assert check.folded == 6 * 2 * 3 * 2  # 6 tetrahedra per cell, 2 x 3 x 2 cells with w < 0


def test_face_volume_of_the_arc_family_converges_at_second_order_to_the_jacobian_integral():
    rod, _, _ = robot("moment+axial")
    exact = gauss_jacobian_volume(rod, 16)
    assert gauss_jacobian_volume(rod, 12) == pytest.approx(exact, rel=1e-9)  # converged
    errors = [abs(reachable_volume(arc_tips(rod, mesh(box_grid(n)))) - exact) for n in (5, 9, 17)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders == pytest.approx([2.0, 2.0], abs=0.15)  # piecewise-linear faces: O(h^2)
    assert errors[-1] / exact < 0.01


def test_monte_carlo_membership_agrees_with_the_enclosed_volume():
    rod, _, _ = robot("moment+axial")
    tips = arc_tips(rod, mesh(box_grid(9)))
    volume, error, other = monte_carlo_volume(tips, samples=4000, rng=np.random.default_rng(7))
    assert other == 0  # no point is wound about twice: the face image is embedded
    assert abs(volume - reachable_volume(tips)) < 4.0 * error


def test_rod_workspace_without_load_is_the_arc_family_with_a_valid_face_boundary():
    rod, family, settings = robot("moment+axial")
    forces = box_grid(5)
    grid, _ = solve_chamber_grid(rod, family, Fe=0.0, forces=forces, settings=settings)
    assert grid.converged.all() and grid.stable.all()
    expected = arc_tips(rod, mesh(forces))
    assert np.abs(grid.tips - expected).max() < 1e-7 * rod.length  # RK4 with 20 steps
    check = check_boundary(grid.tips, forces)
    assert check.valid and check.orientation != 0 and check.det_min > 0
    assert reachable_volume(grid.tips) == pytest.approx(reachable_volume(expected), rel=1e-6)


def test_with_the_moment_law_the_common_mode_is_idle_and_the_set_is_a_surface():
    # sum of the chamber positions is zero, so equal forces give no moment, and no stretch
    rod, family, settings = robot("moment")
    forces = box_grid(4)
    grid, _ = solve_chamber_grid(rod, family, Fe=1.0, forces=forces, settings=settings)
    assert np.abs(grid.tips[1:, 1:, 1:] - grid.tips[:-1, :-1, :-1]).max() < 1e-9 * rod.length
    check = check_boundary(grid.tips, forces)
    assert check.degenerate and not check.valid
    assert reach_summary([grid])["loads"][0]["volume"] is None


def test_chamber_forces_rotated_one_place_rotate_the_tip_by_120_degrees_about_the_axis():
    rod, family, settings = robot("moment+axial")
    # Where the chambers sit in the lab: chamber k at D^T (r_k1, r_k2, 0).
    layout = rod.modules[0].section.chamber_positions[:3]
    lab = np.column_stack([layout, np.zeros(3)]) @ rod.base_directors
    angles = np.degrees(np.arctan2(lab[:, 1], lab[:, 0]))
    # chamber 2 is chamber 1 turned by -120 deg about +z (+120 deg about the robot axis -z),
    # chamber 3 is chamber 2 turned the same way
    assert (angles[1] - angles[0]) % 360 == pytest.approx(240.0)
    assert (angles[2] - angles[1]) % 360 == pytest.approx(240.0)
    # So forces (c, a, b) are forces (a, b, c) with every chamber's force moved one chamber
    # on: the same loading turned by -120 deg about +z; the tip load acts along -z, the axis.
    turn = math.radians(-120.0)
    R = np.array(
        [[math.cos(turn), -math.sin(turn), 0.0], [math.sin(turn), math.cos(turn), 0.0], [0, 0, 1]]
    )
    forces = (np.array([0.0, 1.5, 4.0, 7.0, 10.0]),) * 3
    for Fe in (0.0, 3.0):
        grid, _ = solve_chamber_grid(rod, family, Fe=Fe, forces=forces, settings=settings)
        tips = grid.tips  # tips[i, j, k] is the tip for (a, b, c) = (f_i, f_j, f_k)
        rotated = np.einsum("kij...->ijk...", tips)  # rotated[i, j, k] = tips[k, i, j]: (c, a, b)
        assert np.abs(rotated - tips @ R.T).max() < 1e-9 * rod.length


def test_summary_reports_each_load_with_its_volume_in_cubic_centimetres():
    # Tips an affine map of the forces, tip = A F + b: the image of the 10 N force cube is a
    # parallelepiped of volume |det A| (10 N)^3. A is triangular, det A = 2 * 3 * 0.5 mm^3/N^3
    # = 3e-9 m^3/N^3: 3e-6 m^3 = 3 cm^3 at the first load; at the second the map is shrunk by
    # 0.9 (and moved), 0.9^3 = 0.729 of the volume: 2.187 cm^3, a change of -27.1 %.
    forces = box_grid(4)
    A = 1e-3 * np.array([[2.0, 1.0, -0.5], [0.0, 3.0, 0.25], [0.0, 0.0, 0.5]])  # m/N
    shape = (4, 4, 4)
    grids = [
        ChamberGrid(Fe=Fe, forces=forces, tips=mesh(forces) @ (scale * A).T + shift,
                    converged=np.ones(shape, bool), stable=np.ones(shape, bool))
        for Fe, scale, shift in ((0.0, 1.0, 0.0), (2.0, 0.9, np.array([0.0, 0.0, -0.01])))
    ]
    first, second = reach_summary(grids)["loads"]
    assert first["valid"] and second["valid"]
    assert (first["Fe"], second["Fe"]) == (0.0, 2.0)
    assert first["volume"] == pytest.approx(3e-6, rel=1e-12)
    assert first["volume_cm3"] == pytest.approx(3.0, rel=1e-12)
    assert second["volume_cm3"] == pytest.approx(2.187, rel=1e-12)
    assert second["relative_change"] == pytest.approx(-0.271, rel=1e-12)
