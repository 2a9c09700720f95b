"""The FEM side of the identified rod: four small-load FEM solves and their tip responses.

``run_identification(config, problem, points, fem_tips, converged)`` solves the probes of
:mod:`pipelines.validate.identify` on the validation's FEM problem (same mesh, materials and linear
solver), identifies the rod and solves it at the validation points, none of which is used for
the identification. The probes start from the gravity-only state (zero when there is no
gravity). Not checkpointed: a resumed validation solves them again (each a few Newton
iterations).

It then gives the identified rod a :class:`~pipelines.validate.identify.GainLaw`: a node at every
converged validation point with a chamber force and no tip load (Fe = 0, Fc > 0), whose FEM
tip the rod reaches with the node's gains; the small-load gains at Fc = 0. The rod with those
gains is solved at every point; at the points with a tip load it is a check that no node saw.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

import femcheck.point
from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.validate.identify import (
    GainLaw,
    IdentificationError,
    Identified,
    Probes,
    Responses,
    RodParameters,
    fit_gains,
    identify,
    rod_config,
)
from pipelines.validate.points import chamber_pressures_at
from pipelines.validate.rods import solved_rod_tips

#: Lab directions of the rod's d1 and d3 at the clamp in the validated orientation
#: (hanging along -z, chamber 1 on -x; pipelines.validate.stage refuses any other).
D1 = np.array([1.0, 0.0, 0.0])
D3 = np.array([0.0, 0.0, -1.0])

#: Failures of the identification or of the gain law that validate records instead of raising.
RECORDED = (IdentificationError, UserError, ValueError, RuntimeError, ArithmeticError)


def in_plane(displacement: np.ndarray) -> np.ndarray:
    """A tip displacement's components along d1 and d3 [m], shape (2,)."""
    return np.array([displacement @ D1, displacement @ D3])


def probe_loads(config: Config) -> Probes:
    """The probe loads [N]: ``[fem.identify] load_fraction`` of the sweep's largest |Fe| (axial
    and lateral tip force) and |Fc| (chamber 1); of 1 N for an axis that stays at zero."""
    fraction = config.fem.identify.load_fraction
    fe = float(np.abs(config.sweep.Fe.grid()).max()) or 1.0
    fc = float(np.abs(config.sweep.Fc.grid()).max()) or 1.0
    return Probes(axial=fraction * fe, lateral=fraction * fe, chamber=fraction * fc)


def tip_rotation(problem, state: np.ndarray) -> float:
    """Rotation of the FEM tip face toward +x [rad]: ``arcsin`` of the slope ``d u_z / d x`` of
    the plane fitted to its displaced nodes by least squares with the face's area weights
    (a rigid rotation by theta about y moves a face point at x by ``u_z = x sin theta``)."""
    u, _ = problem.disc.split(state)
    weights = np.asarray(problem.tip_weights, dtype=float)
    on = weights > 0.0
    X = problem.disc.X[on]
    root = np.sqrt(weights[on])[:, None]
    design = np.column_stack([np.ones(X.shape[0]), X[:, 0], X[:, 1]]) * root
    coefficients = np.linalg.lstsq(design, u[on, 2] * root[:, 0], rcond=None)[0]
    return float(np.arcsin(np.clip(coefficients[1], -1.0, 1.0)))


def fem_responses(config: Config, problem, probes: Probes) -> tuple[Responses, int, float]:
    """The FEM's :class:`Responses` to ``probes``, its Newton iterations and wall time [s].

    Raises
    ------
    IdentificationError
        A probe did not converge.
    """
    begin = time.perf_counter()
    gravity = config.robot.gravity

    def named(pressures: list[float]) -> dict[str, float]:
        return {f"chamber_{i + 1}": p for i, p in enumerate(pressures) if p}

    # the state the probes start from: gravity and the [load] fixed chamber forces
    fixed = named(chamber_pressures_at(config, 0.0))
    base = None
    if any(gravity) or fixed:
        base = femcheck.point.solve_point(problem=problem, gravity=gravity,
                                          chamber_pressures=fixed)
        if not base.converged:
            raise IdentificationError(f"the FEM state without probes: {base.reason}")
    base_tip = np.zeros(3) if base is None else base.tip_displacement
    base_angle = 0.0 if base is None else tip_rotation(problem, base.state)
    cases = {
        "axial": (probes.axial * D3, fixed),
        "lateral": (probes.lateral * D1, fixed),
        "chamber": (np.zeros(3), named(chamber_pressures_at(config, probes.chamber))),
    }
    moved, angle, iterations = {}, {}, 0 if base is None else base.newton_iterations
    for name, (force, pressures) in cases.items():
        result = femcheck.point.solve_point(problem=problem, tip_force=force, gravity=gravity,
                                            chamber_pressures=pressures, previous=base)
        iterations += result.newton_iterations
        if not result.converged:
            raise IdentificationError(f"the FEM {name} probe: {result.reason}")
        moved[name] = result.tip_displacement - base_tip
        angle[name] = tip_rotation(problem, result.state) - base_angle
    responses = Responses(
        axial_stretch=float(moved["axial"] @ D3),
        lateral_deflection=float(moved["lateral"] @ D1),
        lateral_rotation=angle["lateral"],
        chamber_deflection=float(moved["chamber"] @ D1),
        chamber_stretch=float(moved["chamber"] @ D3),
        chamber_rotation=angle["chamber"],
    )
    return responses, iterations, time.perf_counter() - begin


@dataclass
class IdentifiedRun:
    """What the identification gives validate: the probes, the FEM's responses, the identified
    rod and its tips at the points (``tips`` empty and ``failure`` set when it failed), and the
    same rod with the FEM's :class:`GainLaw` (``law_tips``; ``law_nodes`` marks the points that
    set a node; ``law_failure`` says why there is none)."""

    probes: Probes
    responses: Responses | None = None
    identified: Identified | None = None
    tips: list = field(default_factory=list)
    newton_iterations: int = 0
    wall_time: float = 0.0
    failure: str = ""
    law: GainLaw | None = None
    law_tips: list = field(default_factory=list)
    law_nodes: np.ndarray | None = None
    law_failure: str = ""


def with_gains(parameters: RodParameters, gains: tuple[float, float]) -> RodParameters:
    """``parameters`` with ``(bending_gain, axial_gain)`` replaced."""
    return dataclasses.replace(parameters, bending_gain=gains[0], axial_gain=gains[1])


def gain_law(config: Config, parameters: RodParameters, points: np.ndarray,
             fem_tips: np.ndarray, converged: np.ndarray) -> tuple[GainLaw, np.ndarray]:
    """The FEM's gain law for the rod ``parameters`` (module docstring) and the node mask.

    Parameters
    ----------
    config : Config
        The study (the rod's solver, length, loads).
    parameters : RodParameters
        The identified rod; its gains are the law's at Fc = 0.
    points : numpy.ndarray
        (n, 2) validation points (Fe, Fc) [N].
    fem_tips : numpy.ndarray
        (n, 3) FEM tip displacements [m].
    converged : numpy.ndarray
        (n,) whether each FEM point reached full load.

    Returns
    -------
    tuple
        ``(GainLaw, nodes)``: ``nodes[k]`` is True where point k set a node.

    Raises
    ------
    IdentificationError
        The rod cannot reach a node's FEM tip.
    """
    nodes = (points[:, 0] == 0.0) & (points[:, 1] > 0.0) & np.asarray(converged, dtype=bool)
    forces, bending, axial = [0.0], [parameters.bending_gain], [parameters.axial_gain]
    used = np.zeros(len(points), dtype=bool)
    for k in sorted(np.flatnonzero(nodes), key=lambda k: points[k, 1]):
        force = float(points[k, 1])
        if force == forces[-1]:
            continue  # the same load twice: the first one sets the node

        def displacement(bending_gain: float, axial_gain: float, force: float = force):
            rod = rod_config(config, with_gains(parameters, (bending_gain, axial_gain)))
            tip = solved_rod_tips(rod, np.array([[0.0, force]]))[0]
            if not tip.converged:
                raise IdentificationError(f"the rod at Fc = {force:g} N did not converge")
            return in_plane(tip.displacement)

        gains = fit_gains(displacement, in_plane(fem_tips[k]), (bending[-1], axial[-1]),
                          config.robot.length)
        forces.append(force)
        bending.append(gains[0])
        axial.append(gains[1])
        used[k] = True
    return GainLaw(tuple(forces), tuple(bending), tuple(axial)), used


def law_tips(config: Config, parameters: RodParameters, law: GainLaw,
             points: np.ndarray) -> list:
    """The rod ``parameters`` at each point, with the law's gains at that point's Fc."""
    return [solved_rod_tips(rod_config(config, with_gains(parameters, law.at(float(fc)))),
                            np.array([[fe, fc]]))[0] for fe, fc in points]


def run_identification(config: Config, problem, points: np.ndarray, fem_tips: np.ndarray,
                       converged: np.ndarray) -> IdentifiedRun:
    """Probe the FEM, identify the rod, solve it at ``points`` (N, shape (n, 2)); then fit the
    gain law to the FEM tips ``fem_tips`` (n, 3) [m] where ``converged`` and solve that rod.

    A probe that fails or responses that admit no rod are recorded in ``failure``, a law that
    cannot be fitted in ``law_failure``; neither is raised.
    """
    run = IdentifiedRun(probe_loads(config))
    try:
        run.responses, run.newton_iterations, run.wall_time = fem_responses(config, problem,
                                                                             run.probes)
        run.identified = identify(config, run.responses, run.probes)
        run.tips = solved_rod_tips(rod_config(config, run.identified.parameters), points)
    except RECORDED as error:
        run.failure = f"{type(error).__name__}: {error}"
        print(f"validate: rod identification failed: {run.failure}")
        return run
    values = run.identified.parameters
    print(f"validate: identified rod EA {values.axial:.4g} N, EI {values.bending:.4g} N m^2, "
          f"kGA {values.shear:.4g} N, gains {values.bending_gain:.4g} (bending) "
          f"{values.axial_gain:.4g} (axial); {run.newton_iterations} FEM iterations, "
          f"{run.wall_time:.1f} s", flush=True)
    try:
        run.law, run.law_nodes = gain_law(config, values, points, fem_tips, converged)
        run.law_tips = law_tips(config, values, run.law, points)
    except RECORDED as error:
        run.law, run.law_failure = None, f"{type(error).__name__}: {error}"
        print(f"validate: the gain law failed: {run.law_failure}")
        return run
    law = run.law
    print("validate: gain law " + ", ".join(
        f"Fc {f:g} N: {b:.4g} / {a:.4g}" for f, b, a in
        zip(law.chamber_force, law.bending_gain, law.axial_gain, strict=True))
        + " (bending / axial)", flush=True)
    return run
