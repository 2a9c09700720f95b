"""Specification of femcheck.geometry: the module's layout and its validation (no meshing here)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from femcheck.errors import GeometryError
from femcheck.geometry import ModuleGeometry, geometry_fields

from .study import bar, centres, module, tube


def test_the_chamber_count_and_offset_follow_from_the_given_centres():
    geometry = module()
    assert geometry.chamber_count == 3
    assert geometry.offset == 0.0113
    assert module(count=4, offset=0.012).chamber_count == 4


def test_the_given_centres_are_kept_in_order_as_the_chamber_bores():
    centres = ((-0.0113, 0.0), (0.00565, 0.0097861), (0.00565, -0.0097861))
    geometry = module(chamber_centres=centres)
    assert geometry.chamber_centres == centres
    bores = geometry.chamber_bores()
    assert [b.name for b in bores] == ["chamber_1", "chamber_2", "chamber_3"]
    assert [(b.centre_x, b.centre_y) for b in bores] == list(centres)


def test_plates_reach_the_rim_width_past_the_outermost_tube():
    geometry = module()
    assert geometry.cap_radius == pytest.approx(0.0113 + 0.0075 + 0.001, rel=1e-12)


def test_the_study_module_is_valid():
    assert module().validate() == module()


def test_a_module_needs_the_centre_of_at_least_one_chamber():
    with pytest.raises(GeometryError, match="^chamber_centres"):
        module(chamber_centres=()).validate()


def test_femcheck_trusts_the_centres_it_is_given_tubes_overlapping_is_the_config_s_check():
    # 2 a sin(60 deg) = 14.9 mm < 2 ro = 15 mm: overlapping tubes, no rings to collide
    from pipelines.config import Chambers
    from pipelines.errors import UserError

    geometry = module(offset=0.0086, rings_per_gap=0)
    (x1, y1), (x2, y2) = geometry.chamber_centres[:2]
    assert math.hypot(x2 - x1, y2 - y1) < 2 * geometry.outer_radius  # they do overlap
    assert geometry.validate() is geometry  # accepted, centres as given
    assert geometry.chamber_centres == centres(3, 0.0086)
    with pytest.raises(UserError, match="overlap"):  # the config is where it is refused
        Chambers(count=3, inner_radius=0.004, outer_radius=0.0075, offset=0.0086)


def test_geometry_has_no_default_sizes():
    with pytest.raises(TypeError):
        ModuleGeometry()


def test_tip_face_centre_is_on_the_axis_one_length_below_the_clamp():
    assert module(length=0.2).tip_centre == (0.0, 0.0, -0.2)


def test_plates_and_free_spans_tile_the_length():
    geometry = module()
    plates = sum(slab.thickness for slab in geometry.slabs())
    spans = sum(top - bottom for top, bottom in geometry.gaps())
    assert plates + spans == pytest.approx(geometry.length, rel=1e-12)
    assert geometry.slabs()[0].z_top == 0.0
    assert geometry.slabs()[-1].z_bottom == -geometry.length


def test_links_are_centred_at_their_fraction_of_the_length():
    geometry = module(link_position_fractions=(0.3, 0.6))
    links = [s for s in geometry.slabs() if s.kind == "link"]
    centres = [-(s.z_top + s.z_bottom) / 2 / geometry.length for s in links]
    np.testing.assert_allclose(centres, [0.3, 0.6])


def test_rings_lie_inside_the_free_spans_evenly_spaced():
    geometry = module()
    spans = geometry.ring_spans()
    assert len(spans) == geometry.rings_per_gap * len(geometry.gaps())
    for top, bottom in spans:
        assert top - bottom == pytest.approx(geometry.ring_width)
        assert any(g_top > top and bottom > g_bottom for g_top, g_bottom in geometry.gaps())
    first_gap = spans[: geometry.rings_per_gap]
    pitches = np.diff([(t + b) / 2 for t, b in first_gap])
    np.testing.assert_allclose(pitches, pitches[0])


def test_chamber_wetted_area_is_bore_wall_plus_both_caps():
    geometry = module()
    bore = geometry.chamber_bores()[0]
    r, length = geometry.inner_radius, geometry.chamber_length
    assert bore.wetted_area == pytest.approx(2 * math.pi * r * length + 2 * math.pi * r**2)


def test_radial_distance_is_measured_from_the_bore_axis():
    bore = module().chamber_bores()[1]
    points = np.array([[bore.centre_x + 0.003, bore.centre_x], [bore.centre_y,
                                                                bore.centre_y - 0.004],
                       [-0.02, -0.05]])
    np.testing.assert_allclose(bore.radial_distance(points), [0.003, 0.004])


def test_geometry_error_is_a_one_line_value_error_naming_field_and_value():
    with pytest.raises(ValueError) as caught:
        module(inner_radius=0.008).validate()
    message = str(caught.value)
    assert isinstance(caught.value, GeometryError)
    assert "\n" not in message and message.startswith("inner_radius = 0.008")
    assert caught.value.field == "inner_radius"


def test_inner_radius_must_be_below_outer_radius():
    with pytest.raises(GeometryError, match="^inner_radius"):
        module(inner_radius=0.0075).validate()


@pytest.mark.parametrize(
    "field", ["length", "inner_radius", "outer_radius", "base_cap_thickness",
              "end_cap_thickness", "cap_rim_width", "link_thickness", "ring_width",
              "ring_thickness", "ring_youngs_modulus"])
@pytest.mark.parametrize("value", [0.0, -0.001, math.nan])
def test_sizes_must_be_positive(field, value):
    with pytest.raises(GeometryError, match=f"^{field} = "):
        dataclasses.replace(module(), **{field: value}).validate()


def test_a_ring_wider_than_its_share_of_the_gap_between_links_is_rejected():
    geometry = module()
    shortest = min(top - bottom for top, bottom in geometry.gaps())
    too_wide = shortest / geometry.rings_per_gap
    with pytest.raises(GeometryError, match="^ring_width = .*gap between links"):
        dataclasses.replace(geometry, ring_width=too_wide).validate()


def test_rings_of_neighbouring_tubes_must_not_overlap():
    # spacing 2 a sin(60 deg) = 19.57 mm leaves 2.29 mm outside each 7.5 mm tube
    module(ring_thickness=0.0022).validate()
    with pytest.raises(GeometryError, match="^ring_thickness"):
        module(ring_thickness=0.0023).validate()


@pytest.mark.parametrize("fractions", [(0.5, 1.2), (0.0, 0.5), (0.6, 0.4)])
def test_links_outside_the_length_or_out_of_order_are_rejected(fractions):
    with pytest.raises(GeometryError, match="^link_position_fractions"):
        module(link_position_fractions=fractions).validate()


def test_a_link_overlapping_the_end_cap_is_rejected():
    with pytest.raises(GeometryError, match="^link_position_fractions"):
        module(link_position_fractions=(0.97,)).validate()


def test_caps_longer_than_the_module_are_rejected():
    with pytest.raises(GeometryError, match="^end_cap_thickness"):
        module(base_cap_thickness=0.06, end_cap_thickness=0.05).validate()


def test_a_module_without_links_or_rings_is_valid():
    geometry = module(link_position_fractions=(), rings_per_gap=0)
    assert geometry.validate() is geometry
    # then the tubes run free from cap to cap: one span, 108 - 4 - 4 = 100 mm, and no ring
    assert [s.kind for s in geometry.slabs()] == ["base_cap", "end_cap"]
    assert geometry.gaps() == ((-0.004, pytest.approx(-0.104, rel=1e-12)),)
    assert geometry.ring_spans() == ()


def test_solid_cylinder_sizes_must_be_positive():
    with pytest.raises(GeometryError, match="^radius"):
        bar(radius=-0.01).validate()


def test_closed_tube_bore_must_be_inside_the_wall():
    with pytest.raises(GeometryError, match="^inner_radius"):
        tube(inner_radius=0.01, outer_radius=0.008).validate()


def test_closed_tube_caps_must_leave_a_bore():
    with pytest.raises(GeometryError, match="^cap_thickness"):
        tube(length=0.01, cap_thickness=0.005).validate()


def test_closed_tube_has_one_bore_on_the_axis():
    (bore,) = tube().chamber_bores()
    assert (bore.name, bore.centre_x, bore.centre_y) == ("chamber_1", 0.0, 0.0)


def test_geometry_fields_are_json_ready_and_name_the_kind():
    fields = geometry_fields(module())
    assert fields["kind"] == "ModuleGeometry"
    assert fields["link_position_fractions"] == [0.25, 0.5, 0.75]
    assert fields["chamber_centres"][0] == pytest.approx([-0.0113, 0.0], abs=1e-15)
    assert "offset" not in fields and "chamber_count" not in fields


def test_femcheck_exports_its_api_without_importing_the_rest_of_the_project():
    import subprocess
    import sys

    code = ("import sys, femcheck\n"
            "assert femcheck.ModuleGeometry.__module__ == 'femcheck.geometry'\n"
            "for name in femcheck.__all__: getattr(femcheck, name)\n"
            "assert not {'rodsim', 'pipelines', 'reports'} & set(sys.modules), "
            "sorted(sys.modules)\n")
    subprocess.run([sys.executable, "-c", code], check=True)
