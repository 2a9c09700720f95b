"""Specification of the bands' design of experiments (pipelines.validate.bands)."""

from __future__ import annotations

import pytest

from pipelines.config import parse_config
from pipelines.errors import UserError
from pipelines.validate.bands import Variant, variant_config, variants

TWO = {"fem.hoop_modulus": [1e7, 5e7], "robot.material.poisson_ratio": [0.45, 0.499]}


def bands(**given):
    return parse_config({"fem": {"bands": {"inputs": TWO, **given}}})


def test_one_at_a_time_sets_each_input_to_each_level_with_the_rest_nominal():
    chosen = variants(bands(design="one-at-a-time"))
    assert [v.values for v in chosen] == [
        {"fem.hoop_modulus": 1e7}, {"fem.hoop_modulus": 5e7},
        {"robot.material.poisson_ratio": 0.45}, {"robot.material.poisson_ratio": 0.499}]


def test_two_level_takes_every_combination_of_the_levels():
    chosen = variants(bands(design="two-level"))
    assert len(chosen) == 2 ** 2
    assert {tuple(v.values.values()) for v in chosen} == {
        (1e7, 0.45), (1e7, 0.499), (5e7, 0.45), (5e7, 0.499)}


def test_each_mesh_size_is_one_more_variant():
    assert variants(bands(mesh_sizes=[0.004, 0.006]))[-2:] == [
        Variant("fem.mesh_size=0.004", {"fem.mesh_size": 0.004}),
        Variant("fem.mesh_size=0.006", {"fem.mesh_size": 0.006})]


def test_a_variant_s_config_has_its_values_and_no_bands_of_its_own():
    config = variant_config(bands(enabled=True), Variant("x", {"fem.hoop_modulus": 5e7}))
    assert config.fem.hoop_modulus == 5e7 and not config.fem.bands.enabled


def test_an_input_that_is_no_number_of_the_config_is_refused():
    with pytest.raises(UserError, match="fem.bands.inputs"):
        variant_config(bands(), Variant("x", {"fem.hoop_modulu": 5e7}))


def test_an_input_level_the_config_refuses_is_refused_under_bands():
    with pytest.raises(UserError, match="fem.bands.inputs"):
        variant_config(bands(), Variant("nu", {"robot.material.poisson_ratio": 0.6}))


def test_the_user_s_inputs_replace_the_default_list_whole():
    config = parse_config({"fem": {"bands": {"inputs": {"fem.rings.youngs_modulus": [1e8, 1e10]}}}})
    assert list(config.fem.bands.inputs) == ["fem.rings.youngs_modulus"]
