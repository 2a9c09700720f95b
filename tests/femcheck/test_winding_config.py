"""``[fem.winding]`` reaches femcheck in SI units, once converted, only when enabled."""

from __future__ import annotations

import dataclasses
import math

import pytest

from pipelines.config import parse_config
from pipelines.errors import UserError
from pipelines.validate.module import fem_geometry, fem_material


def test_an_enabled_winding_is_wound_on_every_tube_with_its_angle_in_radians():
    config = parse_config({"fem": {"winding": {"enabled": True, "angle_deg": 60.0}}})
    geometry = fem_geometry(config)
    winding = fem_material(config, geometry).winding
    assert winding.angle == pytest.approx(math.pi / 3, rel=1e-15)
    assert winding.radius == geometry.outer_radius
    assert winding.centres == geometry.chamber_centres
    given = config.fem.winding
    assert (winding.pitch, winding.fibre_diameter, winding.fibre_modulus, winding.toe_strain) == (
        given.pitch, given.fibre_diameter, given.fibre_modulus, given.toe_strain)


def test_the_default_module_has_no_winding():
    config = parse_config({})
    assert fem_material(config, fem_geometry(config)).winding is None


@pytest.mark.parametrize("angle_deg", [0.0, 95.0])
def test_a_helix_angle_outside_0_to_90_degrees_is_refused(angle_deg):
    with pytest.raises(UserError, match="fem.winding.angle_deg"):
        parse_config({"fem": {"winding": {"angle_deg": angle_deg}}})


def test_a_winding_on_plates_that_do_not_carry_the_wall_is_refused():
    config = parse_config({"fem": {"winding": {"enabled": True}}})
    geometry = dataclasses.replace(fem_geometry(config), wall_through_links=False)
    with pytest.raises(ValueError, match="wall_through_links"):
        fem_material(config, geometry)
