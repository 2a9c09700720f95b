"""A rod identified from small-load responses (of the 3D FEM, or of any model of the module).

Four probes, each one load small enough for the linear regime: a tip force ``P`` along the
rod's axis d3 (stretch), a tip force ``Q`` along d1 (bending and shear), and chamber 1 at a
force ``Fc`` (the actuation). Their tip responses, measured from the state without the probe
(gravity only), are the :class:`Responses`. Beam theory of a uniform clamped-free rod
(Timoshenko; the Cosserat rod linearised) gives the rod that has them:

- stretch under ``P``: ``s = P L / EA``;
- deflection and section rotation under ``Q``: ``d = Q L^3 / (3 EI) + Q L / kGA``,
  ``theta = Q L^2 / (2 EI)``;
- under ``Fc`` (moment ``g_b Fc a``, stretch force ``g_a Fc``): deflection
  ``g_b Fc a L^2 / (2 EI)`` and stretch ``g_a Fc L / EA``.

:func:`beam_parameters` inverts these. The rod's own small-load response differs from them by
its discretisation and by what the probes' own size and gravity add (second order in the load);
:func:`identify` removes that by a fixed-point iteration on the rod itself
(``p <- p * beam(measured) / beam(rod(p))`` for the stiffnesses, ``g <- g + beam(measured) -
beam(rod(g))`` for the gains), so that the identified rod reproduces the measured
responses to the solver's tolerance, and a rod's own responses give its parameters back.
The chamber rotation is measured but not fitted (a uniform rod has ``theta = 2 d / L``): it is
a check of the uniform-curvature picture.

A chamber that balloons pushes harder per unit Fc than at small load (a wider bore, a longer
moment arm), so constant gains cannot follow it. A :class:`GainLaw` gives the gains as a
function of Fc instead: at each of its nodes, the gains with which the identified rod reaches
the measured tip under that chamber force alone (:func:`fit_gains`), linear in Fc between
nodes and the small-load gains at Fc = 0. Points with a tip load are then a check of the rod's
kinematics under combined load that no node has seen.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from pipelines.config import Config, config_from_json
from pipelines.model import build_rod, solver_settings
from rodsim import Loads, solve

#: Relative change of every parameter below which the fixed point is reached.
FIXED_POINT_TOLERANCE = 1e-10
FIXED_POINT_ITERATIONS = 30
#: Which :class:`RodParameters` the fixed point scales (stiffnesses) rather than shifts (gains).
SCALED = np.array([True, True, True, False, False])


class IdentificationError(ValueError):
    """The responses admit no rod (e.g. a deflection below the bending part: no shear)."""


@dataclass(frozen=True)
class Probes:
    """The probe loads [N]: tip force along d3 (``axial``) and d1 (``lateral``), chamber 1."""

    axial: float
    lateral: float
    chamber: float


@dataclass(frozen=True)
class Responses:
    """Tip responses to the :class:`Probes`, from the state without them.

    Attributes
    ----------
    axial_stretch : float
        Tip displacement along d3 under the axial probe [m].
    lateral_deflection, lateral_rotation : float
        Tip displacement along d1 [m] and rotation of the tip section toward d1 [rad] under
        the lateral probe.
    chamber_deflection, chamber_stretch, chamber_rotation : float
        Tip displacement along d1 and d3 [m] and rotation [rad] under the chamber probe.
    """

    axial_stretch: float
    lateral_deflection: float
    lateral_rotation: float
    chamber_deflection: float
    chamber_stretch: float
    chamber_rotation: float


@dataclass(frozen=True)
class RodParameters:
    """Effective rod: ``axial`` EA [N], ``bending`` EI [N m^2], ``shear`` kGA [N] and the
    actuation gains ``bending_gain``, ``axial_gain`` [-]."""

    axial: float
    bending: float
    shear: float
    bending_gain: float
    axial_gain: float

    UNITS = {"axial": "N", "bending": "N m^2", "shear": "N", "bending_gain": "1",
             "axial_gain": "1"}

    def as_array(self) -> np.ndarray:
        return np.array([getattr(self, f.name) for f in dataclasses.fields(self)])

    @classmethod
    def from_array(cls, values: np.ndarray) -> RodParameters:
        return cls(*map(float, values))

    def with_units(self) -> dict[str, dict[str, float | str]]:
        """``{name: {"value": v, "units": u}}`` (the validation.nc attribute)."""
        return {f.name: {"value": getattr(self, f.name), "units": self.UNITS[f.name]}
                for f in dataclasses.fields(self)}


def beam_parameters(responses: Responses, probes: Probes, length: float,
                    offset: float) -> RodParameters:
    """The uniform Timoshenko rod with these small-load responses (module docstring).

    Parameters
    ----------
    responses : Responses
        Measured tip responses [m, rad].
    probes : Probes
        The probe loads [N].
    length : float
        Rod length L [m].
    offset : float
        Chamber axis to rod axis, a [m].

    Returns
    -------
    RodParameters

    Raises
    ------
    IdentificationError
        A stretch, deflection or rotation that is not positive, or a deflection that leaves
        nothing (or less than nothing) for shear.

    Examples
    --------
    >>> L, EA, EI, GA = 0.1, 200.0, 0.015, 50.0
    >>> r = Responses(0.1 * L / EA, 0.1 * (L**3 / (3 * EI) + L / GA), 0.1 * L**2 / (2 * EI),
    ...               0.8 * 0.2 * 0.01 * L**2 / (2 * EI), 0.5 * 0.2 * L / EA, 0.0)
    >>> p = beam_parameters(r, Probes(0.1, 0.1, 0.2), L, 0.01)
    >>> [round(float(v), 9) for v in p.as_array()]
    [200.0, 0.015, 50.0, 0.8, 0.5]
    """
    r = responses
    for name in ("axial_stretch", "lateral_deflection", "lateral_rotation",
                 "chamber_deflection"):
        if not getattr(r, name) > 0.0:
            raise IdentificationError(f"{name} = {getattr(r, name):.3g}: must be positive")
    axial = probes.axial * length / r.axial_stretch
    bending = probes.lateral * length**2 / (2.0 * r.lateral_rotation)
    shear_part = r.lateral_deflection - 2.0 * r.lateral_rotation * length / 3.0
    if not shear_part > 0.0:
        raise IdentificationError(
            f"lateral deflection {r.lateral_deflection:.4g} m is not above its bending part "
            f"2 theta L / 3 = {r.lateral_deflection - shear_part:.4g} m: no shear stiffness")
    shear = probes.lateral * length / shear_part
    bending_gain = 2.0 * r.chamber_deflection * bending / (probes.chamber * offset * length**2)
    axial_gain = r.chamber_stretch * axial / (probes.chamber * length)
    return RodParameters(axial, bending, shear, bending_gain, axial_gain)


def geometric_parameters(config: Config) -> RodParameters:
    """The parameters of ``config``'s own rod (derived or ``[robot.stiffness]``; gains as set)."""
    section = build_rod(config).modules[0].section
    return RodParameters(float(section.shear_stretch[2]), float(section.bend_twist[1]),
                         float(section.shear_stretch[1]), section.bending_gain,
                         section.axial_gain)


def rod_config(config: Config, parameters: RodParameters) -> Config:
    """``config`` with its rod replaced by ``parameters``: ``[robot.stiffness]`` (torsion and
    linear density kept from ``config``'s rod), ``actuation = "moment+axial"`` and the gains;
    the rod solver is ``config``'s."""
    section = build_rod(config).modules[0].section
    data = json.loads(config.to_json())
    data["robot"].update({
        "stiffness": {"bending": parameters.bending, "axial": parameters.axial,
                      "shear": parameters.shear, "torsion": float(section.bend_twist[2]),
                      "linear_density": float(section.linear_density)},
        "actuation": "moment+axial",
        "bending_gain": parameters.bending_gain,
        "axial_gain": parameters.axial_gain,
    })
    return config_from_json(json.dumps(data))


def rod_responses(config: Config, probes: Probes) -> Responses:
    """The small-load :class:`Responses` of ``config``'s rod (its own solver), from the state
    under gravity and the ``[load]`` fixed chamber forces.

    The tip rotation is the last two elements' rotations toward d1 extrapolated to the tip
    (elements carry their rotation at mid-length).

    Raises
    ------
    IdentificationError
        A probe case of the rod did not converge.
    """
    rod = build_rod(config)
    d1, _, d3 = rod.base_directors
    gravity = np.asarray(config.robot.gravity, dtype=float)
    fixed = np.zeros(rod.modules[0].section.chamber_count)
    if config.load.chamber_forces is not None:
        given = np.asarray(config.load.chamber_forces[0], dtype=float)
        fixed[: given.size] = given
    probe = fixed.copy()
    probe[0] += probes.chamber
    cases = {
        "base": Loads(gravity=gravity, chamber_forces=(fixed,)),
        "axial": Loads(gravity=gravity, chamber_forces=(fixed,), tip_force=probes.axial * d3),
        "lateral": Loads(gravity=gravity, chamber_forces=(fixed,),
                         tip_force=probes.lateral * d1),
        "chamber": Loads(gravity=gravity, chamber_forces=(probe,)),
    }
    settings = solver_settings(config)
    tips, angles = {}, {}
    for name, loads in cases.items():
        solution = solve(rod, loads, settings=settings)
        if not solution.converged:
            raise IdentificationError(f"the rod's {name} probe did not converge")
        tips[name] = solution.tip
        tilt = np.arctan2(solution.directors[-2:, 2] @ d1, solution.directors[-2:, 2] @ d3)
        angles[name] = 1.5 * tilt[1] - 0.5 * tilt[0]

    def moved(name: str, axis: np.ndarray) -> float:
        return float((tips[name] - tips["base"]) @ axis)

    return Responses(
        axial_stretch=moved("axial", d3),
        lateral_deflection=moved("lateral", d1),
        lateral_rotation=float(angles["lateral"] - angles["base"]),
        chamber_deflection=moved("chamber", d1),
        chamber_stretch=moved("chamber", d3),
        chamber_rotation=float(angles["chamber"] - angles["base"]),
    )


@dataclass(frozen=True)
class Identified:
    """The outcome of :func:`identify`: the parameters, the fixed point's iterations and the
    largest relative mismatch of the identified rod's responses to the measured ones."""

    parameters: RodParameters
    iterations: int
    response_mismatch: float


def identify(config: Config, measured: Responses, probes: Probes) -> Identified:
    """The rod (``config``'s, with its stiffness and gains replaced) whose small-load responses
    are ``measured``: beam theory first, then the fixed point of the module docstring.

    Parameters
    ----------
    config : Config
        The study; gives the length, chamber offset, torsion, density, gravity, elements.
    measured : Responses
        Responses to ``probes`` [m, rad] (e.g. of the FEM).
    probes : Probes
        The probe loads [N].

    Returns
    -------
    Identified

    Raises
    ------
    IdentificationError
        No rod has these responses, or the fixed point does not converge.
    """
    length, offset = config.robot.length, config.robot.chambers.offset
    target = beam_parameters(measured, probes, length, offset).as_array()
    values = target.copy()
    for iteration in range(1, FIXED_POINT_ITERATIONS + 1):
        own = rod_responses(rod_config(config, RodParameters.from_array(values)), probes)
        seen = beam_parameters(own, probes, length, offset).as_array()
        # stiffnesses scale (they stay positive); gains shift (a gain may be near zero)
        update = np.where(SCALED, values * target / seen, values + target - seen)
        change = np.max(np.abs(update - values) / np.where(SCALED, values, 1.0))
        values = update
        if change < FIXED_POINT_TOLERANCE:
            return _identified(config, RodParameters.from_array(values), iteration, measured,
                               probes)
    raise IdentificationError(
        f"the fixed point did not converge in {FIXED_POINT_ITERATIONS} iterations")


def _identified(config: Config, parameters: RodParameters, iterations: int,
                measured: Responses, probes: Probes) -> Identified:
    """The outcome, with the identified rod's largest relative response mismatch."""
    final = rod_responses(rod_config(config, parameters), probes)
    fitted = ("axial_stretch", "lateral_deflection", "lateral_rotation", "chamber_deflection",
              "chamber_stretch")
    mismatch = max(abs(getattr(final, n) - getattr(measured, n))
                   / max(abs(getattr(measured, n)), 1e-300) for n in fitted)
    return Identified(parameters, iterations, float(mismatch))


@dataclass(frozen=True)
class GainLaw:
    """Actuation gains [-] as a function of the chamber force [N]: linear between the nodes,
    held at the first and last node's values outside them.

    Examples
    --------
    >>> law = GainLaw(chamber_force=(0.0, 10.0), bending_gain=(1.2, 1.6), axial_gain=(1.0, 1.5))
    >>> [round(g, 12) for g in law.at(5.0)], [round(g, 12) for g in law.at(12.0)]
    ([1.4, 1.25], [1.6, 1.5])
    """

    chamber_force: tuple[float, ...]  # N, increasing
    bending_gain: tuple[float, ...]
    axial_gain: tuple[float, ...]

    def at(self, chamber_force: float) -> tuple[float, float]:
        """``(bending_gain, axial_gain)`` at ``chamber_force`` [N]."""
        return (float(np.interp(chamber_force, self.chamber_force, self.bending_gain)),
                float(np.interp(chamber_force, self.chamber_force, self.axial_gain)))

    def with_units(self) -> dict[str, dict[str, list[float] | str]]:
        """``{name: {"value": [...], "units": u}}`` (the validation.nc attribute)."""
        return {"chamber_force": {"value": list(self.chamber_force), "units": "N"},
                "bending_gain": {"value": list(self.bending_gain), "units": "1"},
                "axial_gain": {"value": list(self.axial_gain), "units": "1"}}


#: Tip mismatch [m] per metre of rod length below which :func:`fit_gains` has the gains: far
#: below any rod-vs-FEM difference, above the rod solvers' own convergence (~1e-12 L).
GAIN_FIT_TOLERANCE = 1e-9


def fit_gains(displacement, target: np.ndarray, start: tuple[float, float],
              length: float) -> tuple[float, float]:
    """The gains ``g = (bending, axial)`` with ``displacement(g) == target``.

    Parameters
    ----------
    displacement : callable
        ``(bending_gain, axial_gain) -> (2,)``: the rod's tip displacement along d1 and d3 [m]
        under the chamber force, with these gains.
    target : numpy.ndarray
        The measured displacement along d1 and d3 [m].
    start : tuple of float
        Gains to start from (e.g. the small-load ones, or a neighbouring node's).
    length : float
        Rod length L [m]; the match is asked to ``GAIN_FIT_TOLERANCE * L``.

    Returns
    -------
    tuple of float

    Raises
    ------
    IdentificationError
        No gains reach the target (the rod solve fails or the root is not found).

    Examples
    --------
    >>> g = fit_gains(lambda b, a: np.array([0.01 * b, 0.002 * a]), np.array([0.013, 0.001]),
    ...               (1.0, 1.0), 0.1)
    >>> [round(v, 9) for v in g]
    [1.3, 0.5]
    """
    def mismatch(gains: np.ndarray) -> np.ndarray:
        return (np.asarray(displacement(*gains)) - target) / length

    # judged by the mismatch itself: near the root, hybr may stop for lack of progress on a
    # rod solve's last digits although the tip already matches
    found = root(mismatch, np.asarray(start, dtype=float), method="hybr",
                 options={"xtol": 1e-12})
    if not np.all(np.abs(mismatch(found.x)) <= GAIN_FIT_TOLERANCE):
        raise IdentificationError(f"no gains reach the tip {target} m: {found.message}")
    return float(found.x[0]), float(found.x[1])
