"""Specification of the identified rod (pipelines.validate.identify) and of the actuation gains.

The identification inverts beam theory of a uniform clamped-free rod and then corrects for
what the rod's own small-load response adds (discretisation, the probes' second-order effects,
gravity) by a fixed point on the rod itself. So a rod's own responses must give its parameters
back to the fixed point's tolerance.
"""

from __future__ import annotations

import numpy as np
import pytest

from pipelines.config import default_config, parse_config
from pipelines.model import build_rod
from pipelines.validate.identify import (
    GainLaw,
    IdentificationError,
    Probes,
    Responses,
    RodParameters,
    beam_parameters,
    fit_gains,
    geometric_parameters,
    identify,
    rod_config,
    rod_responses,
)
from pipelines.validate.probes import gain_law, in_plane, law_tips, with_gains
from pipelines.validate.rods import solved_rod_tips
from rodsim import Loads, SolverSettings, solve

PROBES = Probes(axial=0.06, lateral=0.06, chamber=0.1)
DISCRETE = SolverSettings(method="discrete")


def test_a_rod_s_own_small_load_responses_identify_it_exactly():
    config = default_config()
    known = RodParameters(axial=150.0, bending=0.012, shear=40.0, bending_gain=0.8,
                          axial_gain=0.6)
    found = identify(config, rod_responses(rod_config(config, known), PROBES), PROBES)
    np.testing.assert_allclose(found.parameters.as_array(), known.as_array(), rtol=1e-9)
    assert found.response_mismatch < 1e-9


def test_gravity_s_prestress_is_taken_out_by_the_fixed_point():
    # a hanging rod's own weight stiffens it in bending (tension up to rho A g L ~ 0.5 N,
    # P L^2 / EI ~ 0.4): beam theory alone is off by percent, the fixed point is not
    config = parse_config({"robot": {"gravity": [0.0, 0.0, -9.81]}})
    known = geometric_parameters(config)
    measured = rod_responses(rod_config(config, known), PROBES)
    beam = beam_parameters(measured, PROBES, config.robot.length, config.robot.chambers.offset)
    assert abs(beam.bending / known.bending - 1.0) > 1e-3
    found = identify(config, measured, PROBES)
    np.testing.assert_allclose(found.parameters.as_array(), known.as_array(), rtol=1e-8)


def test_a_moment_only_rod_has_axial_gain_zero():
    config = default_config()
    found = identify(config, rod_responses(config, PROBES), PROBES).parameters
    assert found.bending_gain == pytest.approx(1.0, rel=1e-9)
    assert abs(found.axial_gain) < 1e-9


def test_a_deflection_with_no_room_for_shear_admits_no_rod():
    L, EI = 0.1, 0.015
    rotation = 0.1 * L**2 / (2 * EI)
    bending_only = 0.1 * L**3 / (3 * EI)
    responses = Responses(1e-5, 0.99 * bending_only, rotation, 1e-4, 1e-5, 0.0)
    with pytest.raises(IdentificationError, match="no shear"):
        beam_parameters(responses, Probes(0.1, 0.1, 0.1), L, 0.01)


def test_unit_gains_change_nothing():
    config = default_config()
    rod = build_rod(config)
    assert (rod.modules[0].section.bending_gain, rod.modules[0].section.axial_gain) == (1, 1)


def test_a_bending_gain_bends_like_a_longer_moment_arm():
    gain = 1.3
    # the same stiffness given in both (a derived one would follow the offset)
    stiffness = {"bending": 0.015, "axial": 180.0, "shear": 40.0, "torsion": 0.01}
    with_gain = build_rod(parse_config({"robot": {"bending_gain": gain, "stiffness": stiffness}}))
    longer_arm = build_rod(parse_config({"robot": {"chambers": {"offset": 0.0113 * gain},
                                                   "stiffness": stiffness}}))
    loads = Loads(chamber_forces=([2.0, 0.0, 0.0],))
    np.testing.assert_allclose(solve(with_gain, loads, settings=DISCRETE).tip,
                               solve(longer_arm, loads, settings=DISCRETE).tip, atol=1e-12)


def test_an_axial_gain_stretches_by_gain_fc_l_over_ea():
    gain, force = 0.6, 3.0
    config = parse_config({"robot": {"actuation": "moment+axial", "axial_gain": gain,
                                     "chambers": {"count": 3}}})
    rod = build_rod(config)
    # equal forces in all three chambers: no moment, a pure stretch
    tip = solve(rod, Loads(chamber_forces=([force] * 3,)), settings=DISCRETE).tip
    stretch = gain * 3 * force * config.robot.length / rod.modules[0].section.shear_stretch[2]
    assert -tip[2] - config.robot.length == pytest.approx(stretch, rel=1e-9)


def test_both_rod_solvers_apply_the_gains():
    # the shooting solver (fourth order) and the discrete rod (second order, 50 elements)
    # agree to their discretisation error, ~(1/50)^2 of the tip's 6 mm bend
    rod = build_rod(parse_config({"robot": {"actuation": "moment+axial", "bending_gain": 0.7,
                                            "axial_gain": 0.5}}))
    loads = Loads(chamber_forces=([2.0, 0.0, 0.0],))
    shooting = solve(rod, loads, settings=SolverSettings(method="shooting")).tip
    np.testing.assert_allclose(shooting, solve(rod, loads, settings=DISCRETE).tip, atol=1e-6)
    ideal = build_rod(parse_config({"robot": {"actuation": "moment+axial"}}))
    assert np.linalg.norm(shooting - solve(ideal, loads).tip) > 1e-3


#: An identified rod (values of the default module's, rounded) and a gain law that grows with Fc.
ROD = RodParameters(axial=285.0, bending=0.025, shear=16.0, bending_gain=1.2, axial_gain=1.0)
LAW = GainLaw(chamber_force=(0.0, 10.0), bending_gain=(1.2, 1.6), axial_gain=(1.0, 1.5))


def test_a_gain_law_interpolates_linearly_and_holds_its_end_values():
    assert LAW.at(0.0) == (1.2, 1.0) and LAW.at(10.0) == (1.6, 1.5)
    assert LAW.at(2.5) == pytest.approx((1.3, 1.125), rel=1e-15)
    assert LAW.at(-1.0) == (1.2, 1.0) and LAW.at(12.0) == (1.6, 1.5)


def test_a_rod_s_own_tip_under_a_chamber_force_gives_its_gains_back():
    config = default_config()
    truth = (1.3, 1.1)
    tip = solved_rod_tips(rod_config(config, with_gains(ROD, truth)), np.array([[0.0, 5.0]]))[0]

    def displacement(bending_gain, axial_gain):
        rod = rod_config(config, with_gains(ROD, (bending_gain, axial_gain)))
        return in_plane(solved_rod_tips(rod, np.array([[0.0, 5.0]]))[0].displacement)

    found = fit_gains(displacement, in_plane(tip.displacement), (1.0, 1.0), config.robot.length)
    # the tip is matched to 1e-9 L; d tip / d gain ~ 0.02-0.04 m: the gains to ~1e-8
    assert found == pytest.approx(truth, rel=1e-6)


def test_a_rod_that_follows_a_linear_gain_law_is_reproduced_from_its_pure_pressure_tip():
    # "FEM" tips made by the rod itself with LAW's gains at each point's Fc: the law fitted at
    # the one pure-pressure point (0, 10) N and the small-load gains at 0 is LAW again, so
    # the held-out points with a tip load, (6, 10) and (3, 5) N, come back to the fit's 1e-9 L
    config = default_config()
    points = np.array([[0.0, 0.0], [6.0, 0.0], [0.0, 10.0], [6.0, 10.0], [3.0, 5.0]])
    made = law_tips(config, ROD, LAW, points)
    fem = np.array([t.displacement for t in made])
    law, nodes = gain_law(config, ROD, points, fem, np.ones(len(points), dtype=bool))
    assert nodes.tolist() == [False, False, True, False, False]
    assert law.chamber_force == (0.0, 10.0)
    np.testing.assert_allclose(law.bending_gain, LAW.bending_gain, rtol=1e-6)
    np.testing.assert_allclose(law.axial_gain, LAW.axial_gain, rtol=1e-6)
    again = np.array([t.displacement for t in law_tips(config, ROD, law, points)])
    assert np.abs(again - fem).max() < 1e-8 * config.robot.length


def test_a_point_that_did_not_converge_sets_no_node():
    config = default_config()
    points = np.array([[0.0, 0.0], [0.0, 10.0]])
    law, nodes = gain_law(config, ROD, points, np.zeros((2, 3)), np.array([True, False]))
    assert law == GainLaw((0.0,), (ROD.bending_gain,), (ROD.axial_gain,))
    assert not nodes.any()
