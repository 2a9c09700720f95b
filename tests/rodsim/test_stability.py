"""Stability of every state: margins, critical loads, the branch a loaded rod really takes."""

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from rodsim import (
    LoadFamily,
    Loads,
    Module,
    Rod,
    Section,
    frame_from_direction,
    solve_path,
    tube_bundle,
)

from .conftest import DEFAULT_MODULE, PLANAR_SECTION, TANGENT

UP = frame_from_direction(np.array([0.0, 0.0, 1.0]))
TIP_DOWN = Loads(tip_force=[0.0, 0.0, -1.0])  # per newton, along -z
CHAMBER_ONE = Loads(chamber_forces=([1.0],))  # per newton in chamber 1


def standing(section: Section, elements: int = 50, length: float = 0.108) -> Rod:
    """A column standing on its clamp (along +z), so a downward tip load compresses it."""
    return Rod((Module(length, elements, section),), base_directors=UP)


def critical_of(path) -> float:
    """First located critical tip load along a path in Fe, N."""
    return float(np.nanmin(path.critical_values[:, 0]))


def shear_stretch_critical_load(bending, shear, axial, length) -> float:
    """Root of P (1 + P/GA - P/EA) = pi^2 EI / (4 L^2): a clamped-free column with shear and
    stretch (FIELD-NOTES; the Euler load when GA, EA are infinite)."""
    euler = np.pi**2 * bending / (4 * length**2)
    return brentq(lambda p: p * (1 + p / shear - p / axial) - euler, 0.0, euler)


def elastica_column_tip(ratio: float) -> tuple[float, float]:
    """Post-buckled inextensible clamped-free column under P = ratio * pi^2 EI / (4 L^2):
    sqrt(P/EI) L = K(k) with k = sin(alpha/2), lateral tip offset 2k / sqrt(P/EI) and tip
    height (2E(k) - K(k)) / sqrt(P/EI), per L (Timoshenko & Gere, the elastica)."""
    root_load = np.pi / 2 * np.sqrt(ratio)  # sqrt(P/EI) L
    m = brentq(lambda m: ellipk(m) - root_load, 0.0, 1.0 - 1e-15)
    return 2 * np.sqrt(m) / root_load, (2 * ellipe(m) - ellipk(m)) / root_load


def test_an_unloaded_cantilever_has_the_bending_margin_pi2_over_4():
    # continuum: E2 = int EI theta'^2 over int theta^2 with theta(0) = 0, theta'(L) = 0 gives
    # EI (pi / 2L)^2; torsion is made stiffer so that bending is the lowest mode
    section = Section.isotropic(bending=1.0, torsion=3.0, axial=1e9, shear=1e9, linear_density=1.0)
    rod = Rod((Module(1.0, 100, section),))
    path = solve_path(rod, LoadFamily((TIP_DOWN,)), np.zeros((1, 1)), settings=TANGENT)
    # second-order discretisation: (pi/2)^2 (1 - (pi / 2n)^2 / 12 ...) -> 2e-5 relative here
    assert path.stability_margin[0] == pytest.approx(np.pi**2 / 4, rel=1e-4)
    assert path.stable[0]


def test_axial_compression_lowers_the_margin_one_for_one():
    # the straight column under compression P: E2 = int EI theta'^2 - P theta^2
    section = Section.isotropic(bending=1.0, torsion=3.0, axial=1e9, shear=1e9, linear_density=1.0)
    rod = standing(section, elements=100, length=1.0)
    loads = np.array([[0.0], [0.5], [1.5]])  # N, with EI / L^2 = 1 N
    path = solve_path(rod, LoadFamily((TIP_DOWN,)), loads, settings=TANGENT)
    expected = np.pi**2 / 4 - loads[:, 0]
    assert np.allclose(path.stability_margin, expected, rtol=1e-4)


def test_standing_column_buckles_at_the_shear_and_stretch_corrected_euler_load():
    section = tube_bundle(**DEFAULT_MODULE)
    bending, shear, axial = (
        section.bend_twist[0],
        section.shear_stretch[0],
        section.shear_stretch[2],
    )
    expected = shear_stretch_critical_load(bending, shear, axial, 0.108)
    path = solve_path(
        standing(section), LoadFamily((TIP_DOWN,)), np.arange(0.0, 4.01, 0.25)[:, None]
    )
    assert critical_of(path) == pytest.approx(expected, rel=5e-3)
    assert path.critical_kind[path.critical_kind > 0].tolist() == [1]  # a bifurcation


@pytest.mark.parametrize("stiffer", [10.0, 1000.0])
def test_critical_load_tends_to_euler_as_shear_and_stretch_stiffen(stiffer):
    base = tube_bundle(**DEFAULT_MODULE)
    section = Section(
        bend_twist=base.bend_twist,
        shear_stretch=base.shear_stretch * stiffer,
        linear_density=base.linear_density,
    )
    euler = np.pi**2 * base.bend_twist[0] / (4 * 0.108**2)
    expected = shear_stretch_critical_load(
        base.bend_twist[0], section.shear_stretch[0], section.shear_stretch[2], 0.108
    )
    path = solve_path(standing(section), LoadFamily((TIP_DOWN,)), np.linspace(0, 4, 17)[:, None])
    assert critical_of(path) == pytest.approx(expected, rel=5e-3)
    assert abs(critical_of(path) / euler - 1) < 0.07 / stiffer + 5e-3


def test_a_column_past_its_critical_load_stands_buckled_as_the_elastica():
    section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e9, shear=1e9, linear_density=1.0)
    critical = np.pi**2 / 4
    path = solve_path(
        standing(section, elements=50, length=1.0),
        LoadFamily((TIP_DOWN,)),
        np.linspace(0.0, 1.5 * critical, 13)[:, None],
    )
    lateral, height = elastica_column_tip(1.5)
    tip = path.tip[-1]
    assert path.stable.all()
    assert abs(np.hypot(tip[0], tip[1]) - lateral) < 1e-3
    assert abs(tip[2] - height) < 1e-3
    # the straight column would still balance there, but is unstable: it is not what is reported
    assert np.hypot(tip[0], tip[1]) > 0.5


@pytest.mark.parametrize("settings", [None, TANGENT], ids=["conjugate", "tangent"])
def test_an_over_curled_robot_carrying_a_load_escapes_out_of_plane(settings):
    # the default robot, pressurised far past the study's range, lifts its load over the top;
    # the planar state then loses stability to a sideways (out-of-plane) mode (either
    # certificate: the conjugate-point test hands the case to the tangent there)
    rod = Rod((Module(0.108, 50, tube_bundle(**DEFAULT_MODULE)),))
    chamber_forces = np.arange(40.0, 56.0, 2.0)
    values = np.column_stack([np.full_like(chamber_forces, 5.0), chamber_forces])
    path = solve_path(rod, LoadFamily((TIP_DOWN, CHAMBER_ONE)), values, settings=settings)
    crossed = np.flatnonzero(path.critical_kind == 1)
    assert crossed.size == 1
    assert 46.0 < path.critical_values[crossed[0], 1] < 52.0
    before, after = path.tip[: crossed[0]], path.tip[crossed[0] :]
    assert np.abs(before[:, 1]).max() < 1e-12  # planar while stable
    assert np.abs(after[:, 1]).min() > 1e-3  # out of the plane after
    assert path.stable.all()


@pytest.mark.parametrize("settings", [None, TANGENT], ids=["conjugate", "tangent"])
def test_a_fold_is_located_and_the_rod_snaps_to_the_stable_branch(settings):
    # out-of-plane modes made stiff: the planar over-curled state folds back (a limit point)
    # and the rod snaps through to the curled branch
    rod = Rod((Module(0.108, 50, PLANAR_SECTION),))
    chamber_forces = np.arange(50.0, 60.5, 1.0)
    values = np.column_stack([np.full_like(chamber_forces, 5.0), chamber_forces])
    path = solve_path(rod, LoadFamily((TIP_DOWN, CHAMBER_ONE)), values, settings=settings)
    folds = np.flatnonzero(path.critical_kind == 2)
    assert folds.size == 1
    fold = path.critical_values[folds[0], 1]
    assert chamber_forces[folds[0] - 1] < fold < chamber_forces[folds[0]]
    # approaching the fold the margin falls towards zero
    margin = path.stability_margin if settings is TANGENT else path.conjugate_margin
    assert margin[folds[0] - 1] < 0.5 * margin[0]
    # after the snap the tip has jumped (curled: it rises to the clamp's height) and is stable
    assert path.tip[folds[0], 2] - path.tip[folds[0] - 1, 2] > 0.02
    assert path.stable.all()
