"""rodsim: geometrically exact Cosserat rods: statics solved directly, and dynamics.

Pure numerics: no files, no configuration, no plots; nothing else of softreach is imported.

Public API
----------
Section, tube_bundle, chamber_angles, chamber_layout, cowper_shear_factor, min_chamber_offset :
    sections
chambered_section, tube_section : the section of a designed module (a disc or tube with round
    or sector chambers), of a plain disc or tube (a connector)
Module, Rod, frame_from_direction : the rod
Constitutive, Actuation : the rod's constitutive laws and what chamber forces do (Literal types)
Loads, LoadFamily : one load case, and a family of cases linear in k parameters
solve, solve_path, solve_paths, snake_order, SolverSettings : static solves (shooting or discrete)
SolverMethod, Certificate : the static solvers, and the shooting solver's stability tests
    (Literal types)
ShootingSolver : a fast, reusable single solve (fourth order, ``linear`` law)
Solution, Status, StabilityTest, CriticalKind : the one result type, how a case ended, which
    test certified its stability, which critical point was crossed on the way to it
tangent_stiffness : the tangent of the torque balance (stability)
simulate, LoadHistory, Damping, DynamicsSettings, RodState, Trajectory : dynamics (implicit
    midpoint on SO(3), or PyElastica's position Verlet) on the same discrete rod
integrate, Segment, Checkpoint : an implicit run in segments, each ending on a checkpoint it
    resumes from exactly
natural_frequencies, rod_inertia : small vibrations, and the inertia taken from the section
sensitivities, Sensitivities, SingularTangent : exact derivatives of a static state (tip,
    markers, stability margin) with respect to any parameters of the robot and its loads (by
    the solver's own equilibrium), and the error of a state that has none
"""

from __future__ import annotations

import importlib
from typing import Any

from rodsim.loads import LoadFamily, Loads
from rodsim.rod import Actuation, Constitutive, Module, Rod, frame_from_direction
from rodsim.section import (
    Section,
    chamber_angles,
    chamber_layout,
    cowper_shear_factor,
    min_chamber_offset,
    tube_bundle,
)
from rodsim.settings import Certificate, SolverMethod, SolverSettings
from rodsim.shapes import chambered_section, tube_section
from rodsim.solution import Solution
from rodsim.status import CriticalKind, StabilityTest, Status

#: Names loaded on first use: importing rodsim (a configuration does, for the solver's
#: defaults) loads no compiled code; a static sweep never loads the dynamics.
_LAZY = {
    "rodsim.static": ("snake_order", "solve", "solve_path", "solve_paths"),
    "rodsim.discrete": ("tangent_stiffness",),
    "rodsim.dynamics": (
        "Damping",
        "DynamicsSettings",
        "LoadHistory",
        "RodState",
        "Trajectory",
        "integrate",
        "rod_inertia",
        "simulate",
    ),
    "rodsim.modes": ("natural_frequencies",),
    "rodsim.shooting": ("ShootingSolver",),
    "rodsim.checkpoint": ("Checkpoint", "Segment"),
    "rodsim.sensitivity": ("Sensitivities", "SingularTangent", "sensitivities"),
}
_MODULE_OF = {name: module for module, names in _LAZY.items() for name in names}

__all__ = [
    "Actuation",
    "Certificate",
    "Checkpoint",
    "Constitutive",
    "CriticalKind",
    "Damping",
    "DynamicsSettings",
    "LoadFamily",
    "LoadHistory",
    "Loads",
    "Module",
    "Rod",
    "RodState",
    "Section",
    "Segment",
    "Sensitivities",
    "SingularTangent",
    "ShootingSolver",
    "Solution",
    "SolverMethod",
    "SolverSettings",
    "StabilityTest",
    "Status",
    "Trajectory",
    "chamber_angles",
    "chamber_layout",
    "chambered_section",
    "cowper_shear_factor",
    "frame_from_direction",
    "integrate",
    "min_chamber_offset",
    "natural_frequencies",
    "rod_inertia",
    "sensitivities",
    "simulate",
    "snake_order",
    "solve",
    "solve_path",
    "solve_paths",
    "tangent_stiffness",
    "tube_bundle",
    "tube_section",
]


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'rodsim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
