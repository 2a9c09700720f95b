"""Property-based tests: the rod solver never calls a wrong answer converged, and a config
with random edits is either valid or refused as the user's mistake.

1. Random valid robots and loads: a case reported converged has a torque residual (recomputed
   here from the loads and the directors) below the tolerance, and its stability flag and
   count of unstable modes agree with the eigenvalues of the symmetric tangent stiffness; a
   case not converged is reported as such (no positions, no margin).
2. Random numeric edits of the default config: ``parse_config`` returns a Config or raises
   ``UserError`` (never another exception).
"""

from __future__ import annotations

import copy
import math
import tomllib

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from pipelines.config import default_toml, parse_config
from pipelines.errors import UserError
from rodsim import (
    Loads,
    Module,
    Rod,
    Section,
    SolverSettings,
    Status,
    chamber_layout,
    frame_from_direction,
    kernels,
    solve,
    tangent_stiffness,
)
from rodsim.stability import NEUTRAL

OFFSET = 0.0113  # chamber axis to robot axis, m (the default module's)
SETTINGS = SolverSettings(method="discrete")  # the discrete torque balance is checked


def log_uniform(low: float, high: float) -> st.SearchStrategy[float]:
    return st.floats(math.log10(low), math.log10(high)).map(lambda e: 10.0**e)


@st.composite
def robots_and_loads(draw):
    length = draw(st.floats(0.05, 0.3))
    elements = draw(st.integers(4, 40))
    bending = draw(log_uniform(1e-5, 1e-1))  # EI, N m^2
    section = Section.isotropic(
        bending=bending,
        torsion=bending * draw(st.floats(0.3, 1.5)),  # GJ
        axial=draw(log_uniform(1.0, 1e6)),  # EA, N
        shear=draw(log_uniform(1.0, 1e6)),  # GA, N
        linear_density=0.1,
        chamber_positions=chamber_layout(3, OFFSET),
        chamber_area=5e-5,
    )
    constitutive = draw(st.sampled_from(["linear", "pyelastica"]))
    # hanging, standing (a compressive tip load beyond pi^2/4 EI/L^2 buckles it) or sideways
    base = np.array(draw(st.sampled_from([(0.0, 0.0, -1.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)])))
    frame = frame_from_direction(base)
    rod = Rod((Module(length, elements, section),), base_directors=frame, constitutive=constitutive)
    # chamber force up to a bend of F a L / EI = 6 rad; tip load up to 4 P L^2 / EI
    chamber = draw(st.floats(0.0, 6.0)) * bending / (OFFSET * length)
    direction = np.array(draw(st.one_of(
        st.just((0.0, 0.0, -1.0)),  # along the standing column: buckling
        st.tuples(*[st.floats(-1.0, 1.0)] * 3),
    )))
    assume(np.linalg.norm(direction) > 0.1)
    tip = draw(st.floats(0.0, 4.0)) * bending / length**2 * direction / np.linalg.norm(direction)
    loads = Loads(tip_force=tip, chamber_forces=(np.array([chamber, 0.0, 0.0]),))
    return rod, loads


def torque_residual_and_scale(rod: Rod, loads: Loads, directors: np.ndarray):
    """Max-norm of the torque balance at ``directors`` [N m], and the solver's torque scale
    (bending stiffness / length + the moments the loads can apply) for this single case."""
    node_forces, moment, kappa0, sigma0 = loads.arrays(rod)
    load_data = (kappa0, sigma0, kernels.internal_forces(node_forces), moment)
    residual = np.empty((rod.free_elements, 3))
    w = np.empty((rod.elements, 3))
    directors = np.ascontiguousarray(directors)
    kernels.torque_residual(rod.kernel_data, load_data, directors, w, residual)
    load_moment = (
        np.abs(node_forces).sum(axis=0).max() * rod.length
        + np.abs(moment).max()
        + np.abs(kappa0 * rod.bend_twist).max()
    )
    return float(np.abs(residual).max()), float(rod.bend_twist.max() / rod.length + load_moment)


def tangent_eigenvalues(rod: Rod, loads: Loads, solution) -> np.ndarray:
    """Eigenvalues of ``K v = lambda M v``: K the symmetric part of the dense tangent, M the
    free elements' lengths (as rodsim.stability weighs the modes), ascending, N m / (rad m)."""
    k = tangent_stiffness(rod, loads, solution)
    k = 0.5 * (k + k.T)
    lengths = rod.rest_lengths[rod.elements - rod.free_elements :]
    scale = 1.0 / np.sqrt(np.repeat(lengths, 3))
    return np.linalg.eigvalsh(scale[:, None] * k * scale[None, :])


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robots_and_loads())
def test_a_converged_case_is_an_equilibrium_with_the_right_stability_flag(case):
    rod, loads = case
    solution = solve(rod, loads, settings=SETTINGS)
    event("stable" if solution.stable else "converged, unstable" if solution.converged else
          "not converged")
    if not solution.converged:
        assert solution.status != Status.CONVERGED
        assert not solution.stable
        assert np.isnan(solution.positions).all()
        assert np.isnan(solution.stability_margin)
        return
    residual, scale = torque_residual_and_scale(rod, loads, solution.directors)
    assert residual <= SETTINGS.relative_tolerance * scale
    reported = float(solution.residual)
    assert math.isclose(
        residual, reported, rel_tol=1e-6, abs_tol=1e-3 * SETTINGS.relative_tolerance * scale
    )
    eigenvalues = tangent_eigenvalues(rod, loads, solution)
    unit = rod.bending_scale  # EI / L^2
    threshold = -NEUTRAL * unit
    # an eigenvalue on the edge of the neutral band may fall either side of it
    assume(np.abs(eigenvalues - threshold).min() > 0.5 * NEUTRAL * unit)
    negative = int(np.sum(eigenvalues < threshold))
    assert int(solution.unstable_modes) == negative
    assert solution.stable == (negative == 0)
    # the margin is the lowest eigenvalue in units of EI/L^2: inverse (or block) iteration on
    # the Newton tangent stops at an eigen-residual of 1e-3, which leaves ~1e-6 relative; the
    # tangent may be Newton's last, at most 1e-5 rad from the solution (1e-5 relative)
    margin = float(solution.stability_margin)
    lowest = eigenvalues[0] / unit
    assert margin == pytest.approx(lowest, rel=5e-5, abs=5e-5)


def _numeric_paths(node, where=()):
    """Dotted paths (tuples) of every number in the default config, lists included."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _numeric_paths(value, (*where, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield from _numeric_paths(value, (*where, index))
    elif isinstance(node, int | float) and not isinstance(node, bool):
        yield where


DEFAULT = tomllib.loads(default_toml())
NUMERIC_PATHS = sorted(_numeric_paths(DEFAULT), key=str)

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-1e3, 1e3),
    st.integers(-(10**6), 10**6),
    st.integers(-(10**400), 10**400),
    st.sampled_from([0, 1, 2, -1, 0.0, 1e-12, 1e12, 1e308]),
    st.booleans(),
    st.sampled_from(["3", "yes", "", "1e9"]),
)


@pytest.mark.filterwarnings("error")  # a warning would be a second line on stderr
@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(NUMERIC_PATHS), numbers), min_size=1, max_size=4))
def test_a_config_with_random_numeric_edits_is_valid_or_a_user_error(edits):
    data = copy.deepcopy(DEFAULT)
    for path, value in edits:
        node = data
        for part in path[:-1]:
            node = node[part]
        node[path[-1]] = value
    try:
        parse_config(data)
    except UserError as error:
        assert "\n" not in str(error)
