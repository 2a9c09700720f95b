"""Specification of the 3D inverse (pipelines.inverse.tip_3d): three chamber forces for a tip
X, Y, Z."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pipelines.config import parse_config
from pipelines.errors import UserError
from pipelines.inverse.tip_3d import ChamberForward, chamber_box, invert_tip_3d
from pipelines.model import build_rod, load_family, solver_settings
from pipelines.sweep.reach3d import solve_chamber_grid
from rodsim import solve_path

FMAX = 10.0  # N
LOWER, UPPER = np.zeros(3), np.full(3, FMAX)
THREE = ((1, "force"), (2, "force"), (3, "force"))
AXIS = {"start": 0.0, "stop": FMAX, "step": 2.5}


def setup(actuation: str):
    config = parse_config({"robot": {"actuation": actuation, "elements": 10}})
    rod = build_rod(config)
    return rod, load_family(config, rod, chambers=THREE), solver_settings(config)


@pytest.fixture(scope="module")
def axial():
    return setup("moment+axial")


def rod_tip(rod, family, settings, Fe: float, forces) -> np.ndarray:
    """The rod's tip, solved directly (not through the code under test)."""
    values = np.array([[Fe, *forces]], dtype=float)
    case = solve_path(rod, family, values, settings=settings)[0]
    assert case.converged
    return case.tip


def inverse(rod, family, settings, Fe, target, grid=None):
    forward = ChamberForward(rod, family, Fe=Fe, settings=settings)
    area = rod.modules[0].section.chamber_area
    return invert_tip_3d(
        target, forward=forward, lower=LOWER, upper=UPPER, chamber_area=area, grid=grid
    )


def test_twenty_random_reachable_targets_are_reached_within_a_micrometre(axial):
    rod, family, settings = axial
    rng = np.random.default_rng(2024)
    area = math.pi * 0.004**2  # the default bore, m^2
    for Fe in (0.0, 3.0):
        grid, _ = solve_chamber_grid(
            rod, family, Fe=Fe, forces=(np.linspace(0, FMAX, 5),) * 3, settings=settings
        )
        for forces in rng.uniform(0.0, FMAX, (10, 3)):
            target = rod_tip(rod, family, settings, Fe, forces)
            result = inverse(rod, family, settings, Fe, target, grid=grid)
            assert result.status == "ok"
            assert np.linalg.norm(result.tip - target) <= 1e-6
            assert result.residual <= 1e-9
            # moment+axial: the map is injective on the box, one solution, the given forces
            assert result.solutions == 1
            assert result.forces == pytest.approx(forces, abs=1e-6)
            assert [result.pressure1, result.pressure2, result.pressure3] == pytest.approx(
                result.forces / area, rel=1e-12
            )


def test_a_target_below_the_fully_stretched_rod_gets_the_straight_stretched_tip(axial):
    rod, family, settings = axial
    Fe = 2.0
    EA = rod.modules[0].section.shear_stretch[2]
    # Straight, the rod is stretched by the rest strain sum(F)/EA and the tension Fe/EA; the
    # lowest reachable point is the straight rod at full force in every chamber.
    lowest = -rod.length * (1.0 + (3 * FMAX + Fe) / EA)
    target = np.array([0.0, 0.0, -0.2])
    result = inverse(rod, family, settings, Fe, target)
    assert result.status == "unreachable" and result.solutions == 0
    assert result.forces == pytest.approx([FMAX] * 3, abs=1e-9)
    assert result.tip == pytest.approx([0.0, 0.0, lowest], abs=1e-9)
    assert result.residual == pytest.approx(lowest - target[2], abs=1e-9)


def test_a_target_just_outside_a_face_gets_the_foot_of_its_normal(axial):
    rod, family, settings = axial
    Fe = 1.0
    foot_forces = np.array([FMAX, 3.0, 6.0])  # inside the face F1 = Fmax
    foot = rod_tip(rod, family, settings, Fe, foot_forces)
    h = 1e-3  # N; central differences, normal good to ~1e-7
    tangent = []
    for k in range(3):
        step = np.zeros(3)
        step[k] = h
        plus = rod_tip(rod, family, settings, Fe, foot_forces + step)
        minus = rod_tip(rod, family, settings, Fe, foot_forces - step)
        tangent.append((plus - minus) / (2 * h))
    normal = np.cross(tangent[1], tangent[2])
    normal *= np.sign(normal @ tangent[0]) / np.linalg.norm(normal)  # outward: raising F1
    distance = 1e-3  # m, far below the boundary's radius of curvature (~L)
    result = inverse(rod, family, settings, Fe, foot + distance * normal)
    assert result.status == "unreachable"
    assert result.residual == pytest.approx(distance, abs=1e-9)
    assert result.tip == pytest.approx(foot, abs=1e-7)
    assert result.forces == pytest.approx(foot_forces, abs=1e-4)


def test_with_the_moment_law_the_least_total_force_drops_the_common_mode():
    # equal forces give no moment (the chamber positions sum to zero) and, with the moment
    # law, no stretch: F + t (1, 1, 1) reach the same tip, the least total force has min F = 0
    rod, family, settings = setup("moment")
    Fe = 1.5
    for forces in ([6.0, 3.0, 5.0], [2.0, 9.0, 8.5]):
        target = rod_tip(rod, family, settings, Fe, forces)
        result = inverse(rod, family, settings, Fe, target)
        assert result.status == "ok" and result.residual <= 1e-9
        assert result.forces == pytest.approx(np.array(forces) - min(forces), abs=1e-6)


def test_the_result_prints_as_one_json_object(axial):
    rod, family, settings = axial
    result = inverse(rod, family, settings, 0.0, (0.0, 0.0, -0.112))
    data = json.loads(json.dumps(result.to_dict()))
    assert data["status"] == "ok" and data["target"] == [0.0, 0.0, -0.112]
    assert {"Fc1", "Fc2", "Fc3", "pressure1", "x", "y", "z", "residual", "rod_solves"} <= set(data)
    assert data["rod_solves"] > 0


def test_chamber_box_follows_the_sweep_axes_in_force_or_pressure():
    config = parse_config(
        {
            "robot": {"actuation": "moment+axial"},
            "sweep": {
                "Fe": {"values": [0.0]},
                "Fc1": AXIS,
                "pressure2": {"values": [1e4, 5e4]},
                "Fc3": {"values": [1.0, 4.0]},
            },
        }
    )
    rod = build_rod(config)
    lower, upper = chamber_box(config, rod)
    area = math.pi * 0.004**2
    assert lower == pytest.approx([0.0, 1e4 * area, 1.0])
    assert upper == pytest.approx([FMAX, 5e4 * area, 4.0])
    with pytest.raises(UserError, match="chambers 1, 2 and 3"):
        chamber_box(parse_config({}), rod)


def test_a_target_that_is_not_three_finite_numbers_is_a_user_error(axial):
    rod, family, settings = axial
    for target in ((0.0, 0.0), (0.0, math.nan, -0.1)):
        with pytest.raises(UserError, match="--target"):
            inverse(rod, family, settings, 0.0, target)
