"""Markers on a solved rod: where the centreline and the section frames put them."""

import numpy as np
import pytest

from rodsim import Loads, Module, Rod, Section, solve
from rodsim.markers import marker_positions

SECTION = Section.isotropic(bending=1.0, torsion=1.0, axial=1e6, shear=1e6, linear_density=1.0)


def bent() -> tuple[Rod, object]:
    rod = Rod((Module(1.0, 12, SECTION),))
    return rod, solve(rod, Loads(tip_force=np.array([0.3, 0.0, 0.0])))


def test_a_marker_on_a_node_without_offset_is_that_node():
    rod, state = bent()
    found = marker_positions(rod, state, np.array([0.0, 0.5, 1.0]), np.zeros((3, 3)))
    assert found == pytest.approx(state.positions[[0, 6, 12]], abs=1e-15)


def test_an_offset_keeps_its_length_and_is_normal_to_the_centreline():
    # d1 and d2 span the cross-section: an offset in them is normal to the tangent d3
    rod, state = bent()
    s = np.array([0.25, 0.5, 0.75])
    centre = marker_positions(rod, state, s, np.zeros((3, 3)))
    moved = marker_positions(rod, state, s, np.tile([0.0, 0.02, 0.0], (3, 1)))
    offset = moved - centre
    assert np.linalg.norm(offset, axis=1) == pytest.approx(0.02, rel=1e-12)
    ahead = marker_positions(rod, state, s + 1e-6, np.zeros((3, 3)))
    tangent = (ahead - centre) / np.linalg.norm(ahead - centre, axis=1)[:, None]
    # the chord's tangent is its element's; the frame at a node is half-way to the next
    # element's, kappa h / 2 away (kappa at most F L / EI = 0.3 / m, h = 1/12 m)
    assert np.abs(np.sum(offset / 0.02 * tangent, axis=1)).max() <= 0.3 / 12 / 2


def test_a_marker_beyond_the_rod_or_on_a_tip_only_solution_is_refused():
    rod, state = bent()
    with pytest.raises(ValueError, match=r"in \[0, 1\] m"):
        marker_positions(rod, state, np.array([1.5]), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="not tip_only"):
        marker_positions(rod, state.tips_only(), np.array([0.5]), np.zeros((1, 3)))
