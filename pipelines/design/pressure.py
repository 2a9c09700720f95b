"""The chamber pressure a target needs, as a design result: its root and its exact gradient.

``pressureK@Fe=V,ux=T`` (:mod:`pipelines.design.spec`) is the pressure [Pa] of chamber K
that puts the tip's target coordinate ``q`` (x, y or z, or ux, uy or uz: the tip's move from
the straight tip) at ``T`` [m] under the tip load Fe, the other chambers unpressurised (the
config's fixed ``[load]`` chamber forces, none by default, stay): each
state by the study's protocol from the straight rod (chamber K's force raised at Fe = 0, then
the tip load), by the config's solver, as every design result (:mod:`pipelines.design.
evaluate`).

The root
--------
``q(F)`` is the target coordinate at chamber-K force ``F`` [N] (1 N on chamber K of every
actuated module, :func:`pipelines.model.load_family`). The force sought is the lowest ``F``
in ``[0, F_max]`` with ``q(F) = T``, ``F_max`` the chamber range the study allows
(:func:`force_bound`). ``q`` is sampled at :data:`SCAN` + 1 equally spaced forces along the
protocol (pressurised through them at Fe = 0, each then loaded:
:func:`pipelines.model.pressurise`, :func:`pipelines.model.load_paths`); the first sign
change of ``q - T`` brackets the root, which ``brentq`` refines to :data:`ROOT_XTOL` of
``F_max``, each ``q`` there by the protocol from the straight rod
(:func:`pipelines.design.evaluation.protocol_state`, as every design result's case). No sign
change before the range ends or a state fails to converge: the target is unreachable, the
value NaN and not converged, so the optimiser takes it as infeasible. (Two crossings within
one sampling step, a target grazing a turning point of ``q``, would be missed: the root then
is the next one.)
The pressure is ``chamber_pressure(F, A)`` (:func:`pipelines.model.chamber_pressure`, the
one conversion), ``A`` chamber K's bore area, one for every actuated module
(:func:`bore_area`).

The gradient
------------
On the root, ``q(F(d), d) = T``; the implicit function theorem gives ``dF/dd = -(dq/dd) /
(dq/dF)``, both from one :func:`rodsim.sensitivities` call in the parameters ``(d, F)`` (a
displacement's ``dq/dd`` less the straight tip's move,
:func:`pipelines.design.evaluation.rest_tip_slope`). Then, by the chain rule, ``dP/dd =
chamber_pressure(dF/dd, A) + d chamber_pressure(F, A(d)) / dd``, the area's change (a bore
radius) by central differences of the robots at ``d +- h`` (the sensitivities' steps; the
area is a smooth function of the keys, so to ``(h / d)^2 ~ 1e-12``).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np
from scipy.optimize import brentq

from pipelines.config import Config
from pipelines.config.axes import axes_of
from pipelines.design.evaluation import (
    Evaluation,
    case_robots,
    coordinate,
    protocol_state,
    rest_tip_slope,
)
from pipelines.design.spec import Result
from pipelines.errors import UserError
from pipelines.model import (
    build_rod,
    chamber_pressure,
    load_family,
    load_paths,
    pressurise,
    solver_settings,
)
from rodsim import LoadFamily, Rod, Solution, SolverSettings, sensitivities

__all__ = ["ROOT_XTOL", "SCAN", "bore_area", "check_pressure", "force_bound",
           "pressure_evaluation"]

#: Equal steps over ``[0, F_max]`` at which ``q`` is sampled to bracket the lowest root.
SCAN = 16
#: The root's tolerance in the chamber force, relative to ``F_max``. Central differences of
#: whole re-solves at a step ``h`` see it as ``ROOT_XTOL F_max / h`` in ``dF/dd``: against
#: ``dF/dd ~ F / L``, ``1e-8 F_max / F`` relative at h = 1e-4 L
#: (:data:`pipelines.design.optimise.CHECK_STEP`).
ROOT_XTOL = 1e-12


def chamber_of(result: Result) -> int:
    """The chamber (1-based) of a ``pressureK`` result."""
    return int(result.quantity.removeprefix("pressure"))


def chamber_family(config: Config, rod: Rod, chamber: int, option: str = "--maximize",
                   text: str = "") -> LoadFamily:
    """The loads ``(Fe, F)``: the tip load and ``F`` [N] on chamber ``chamber`` of every
    actuated module (:func:`pipelines.model.load_family`), else UserError under ``option``
    (a chamber the config's modules do not have)."""
    try:
        return load_family(config, rod, chambers=((chamber, "force"),))
    except UserError as error:
        raise UserError(option, text, f"a chamber the config's modules have "
                        f"({error.allowed})") from None


def bore_area(rod: Rod, family: LoadFamily, chamber: int, option: str = "--maximize",
              text: str = "") -> float:
    """Chamber ``chamber``'s bore area [m^2], the same in every actuated piece of ``rod``
    (those ``family``'s chamber force acts on), else UserError: a pressure acts on each
    module's own area, so differing areas take differing forces, not the one ``F``."""
    areas = [module.section.chamber_area for module, unit in zip(
        rod.modules, family.units[1].chamber_forces, strict=True)
        if len(unit) >= chamber and unit[chamber - 1] != 0.0]
    if not areas or np.ptp(areas) > 1e-12 * max(areas):
        raise UserError(option, text, f"one bore area of chamber {chamber} in every actuated "
                        f"module (they have {sorted(set(areas))} m^2)")
    return float(areas[0])


def force_bound(config: Config, chamber: int, area: float) -> float | None:
    """``F_max`` [N]: the largest value the config's ``[sweep]`` gives chamber ``chamber``
    (a force axis ``FcK`` as it is, a pressure axis ``pressureK`` as the force it puts on
    ``area`` [m^2], by :func:`pipelines.model.chamber_pressure`), or where it sweeps that
    chamber not, the largest any of its chamber axes gives: the chamber range the study
    allows. None when it sweeps no chamber.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> force_bound(default_config(), 2, 5e-5)   # the default study: Fc = 0..10 N
    10.0
    """
    axes = [a for a in axes_of(config, "chamber") if a.chamber is not None]
    own = [a for a in axes if a.chamber[0] == chamber] or axes
    if not own:
        return None
    per_newton = float(chamber_pressure(1.0, area))  # Pa per N on this bore
    return max(float(np.max(a.values)) / (1.0 if a.chamber[1] == "force" else per_newton)
               for a in own)


def check_pressure(config: Config, option: str, result: Result) -> None:
    """UserError under ``option`` unless ``config`` can give ``result``'s pressure: its
    chamber in every actuated module, one bore area and a swept chamber range."""
    chamber = chamber_of(result)
    rod = build_rod(config)
    area = bore_area(rod, chamber_family(config, rod, chamber, option, result.text), chamber,
                     option, result.text)
    if force_bound(config, chamber, area) is None:
        raise UserError(option, result.text, "a config sweeping a chamber force or pressure "
                        "(Fc, FcK or pressureK in [sweep]: its largest value bounds the search)")


def find_force(rod: Rod, family: LoadFamily, result: Result, bound: float,
               settings: SolverSettings) -> tuple[float, Solution] | None:
    """The lowest chamber force [N] in ``[0, bound]`` putting the target at its value, and
    the state there (by the protocol from the straight rod); None when out of reach."""
    (name, goal), fe = result.target, result.loads[0]
    forces = np.linspace(0.0, bound, SCAN + 1)
    starts = pressurise(rod, family, forces[:, None], settings=settings)
    paths = load_paths(rod, family, forces[:, None], np.array([fe]), starts,
                       settings=settings, tip_only=True)
    states: dict[float, Solution] = {}

    def miss(force: float) -> float:
        if force not in states:
            states[force] = protocol_state(rod, family, fe, force, settings)
        if not states[force].converged:
            raise ArithmeticError(f"no equilibrium at chamber force {force:g} N")
        return coordinate(name, states[force].tip, rod) - goal

    sampled = [coordinate(name, p.tip[-1], rod) - goal if p[-1].converged else np.nan
               for p in paths]
    for k, value in enumerate(sampled):
        if not np.isfinite(value):
            return None
        if value == 0.0 or (k and np.sign(value) != np.sign(sampled[0])):
            break
    else:
        return None
    try:
        force = 0.0 if k == 0 else brentq(miss, forces[k - 1], forces[k],
                                          xtol=ROOT_XTOL * bound, rtol=4 * np.finfo(float).eps)
        miss(force)
    except (ArithmeticError, ValueError):  # the end values' signs differ from the scan's
        return None
    return float(force), states[float(force)]


def pressure_evaluation(config: Config, keys: Sequence[str], values: np.ndarray,
                        result: Result, *, gradient: bool = True) -> Evaluation:
    """The pressure [Pa] chamber K needs for ``result``'s target at the design ``values`` of
    ``keys``, with its gradient [Pa per unit of each key] by the implicit function theorem;
    NaN and not converged where the target is out of reach."""
    p = np.asarray(values, dtype=float)
    chamber, fe = chamber_of(result), result.loads[0]
    robots = case_robots(config, keys, result)

    @functools.lru_cache(maxsize=32)
    def robot(at: tuple[float, ...]) -> tuple[Rod, LoadFamily, float]:
        case, rod = robots(at)
        family = chamber_family(case, rod, chamber, "--vary", result.text)
        return rod, family, bore_area(rod, family, chamber, "--vary", result.text)

    rod, family, area = robot(tuple(map(float, p)))
    case = robots(tuple(map(float, p)))[0]
    settings = solver_settings(case)
    bound = force_bound(case, chamber, area)
    found = None if bound is None else find_force(rod, family, result, bound, settings)
    if found is None:
        return Evaluation(float("nan"), None, False, False)
    force, end = found
    value = float(chamber_pressure(force, area))
    if not gradient:
        return Evaluation(value, None, True, bool(end.stable))

    def build(q: np.ndarray):
        r, f, _ = robot(tuple(map(float, q[:-1])))
        return r, f.at((fe, q[-1]))

    slopes = sensitivities(build, np.append(p, force), end, tip_only=True, settings=settings)
    steps = slopes.steps[:-1]
    name = result.target[0]
    axis = "xyz".index(name[-1])
    d_target = slopes.d_tip[axis].copy()  # (dq/dd..., dq/dF)
    if name.startswith("u"):  # the straight tip moves with the design too
        d_target[:-1] -= rest_tip_slope(robots, p, steps, axis)
    if d_target[-1] == 0.0:  # a turning point of q: the root has no derivative
        return Evaluation(float("nan"), None, False, False)
    d_force = -d_target[:-1] / d_target[-1]
    d_area = np.array([(chamber_pressure(force, robot(tuple(map(float, p + s)))[2])
                        - chamber_pressure(force, robot(tuple(map(float, p - s)))[2])) / (2 * h)
                       for h, s in zip(steps, np.diag(steps), strict=True)])
    return Evaluation(value, chamber_pressure(d_force, area) + d_area, True, bool(end.stable))
