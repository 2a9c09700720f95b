"""rodsim: geometrically exact static Cosserat rods, solved directly (no time stepping).

Pure numerics: no files, no configuration, no plots; nothing else of softreach is imported.

Public API
----------
Section, tube_bundle, chamber_layout, cowper_shear_factor, min_chamber_offset : sections
Module, Rod, frame_from_direction : the rod
Loads, LoadFamily : one load case, and a family of cases linear in k parameters
solve, solve_path, snake_order, SolverSettings : static solves (shooting or discrete)
ShootingSolver : a fast, reusable single solve (fourth order, ``linear`` law)
Solution, Status : the one result type and its status vocabulary
tangent_stiffness : the tangent of the torque balance (stability)
"""

from rodsim.loads import LoadFamily, Loads
from rodsim.rod import Module, Rod, frame_from_direction
from rodsim.section import (
    Section,
    chamber_layout,
    cowper_shear_factor,
    min_chamber_offset,
    tube_bundle,
)
from rodsim.shooting import ShootingSolver
from rodsim.solve import (
    Solution,
    SolverSettings,
    snake_order,
    solve,
    solve_path,
    tangent_stiffness,
)
from rodsim.status import Status

__all__ = [
    "LoadFamily",
    "Loads",
    "Module",
    "Rod",
    "Section",
    "ShootingSolver",
    "Solution",
    "SolverSettings",
    "Status",
    "chamber_layout",
    "cowper_shear_factor",
    "frame_from_direction",
    "min_chamber_offset",
    "snake_order",
    "solve",
    "solve_path",
    "tangent_stiffness",
    "tube_bundle",
]
