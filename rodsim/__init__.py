"""rodsim: geometrically exact static Cosserat rods, solved directly (no time stepping).

Public API
----------
Section, tube_bundle, chamber_layout : cross-sections
Module, Rod, Loads, frame_from_direction : the physical objects
solve, solve_path, snake_order, SolverSettings, Equilibrium, PathResult : static solves
tangent_stiffness : the tangent of the torque balance (stability)
"""

from rodsim.rod import Loads, Module, Rod, frame_from_direction
from rodsim.section import Section, chamber_layout, cowper_shear_factor, tube_bundle
from rodsim.solve import (
    Equilibrium,
    PathResult,
    SolverSettings,
    snake_order,
    solve,
    solve_path,
    tangent_stiffness,
)

__all__ = [
    "Equilibrium",
    "Loads",
    "Module",
    "PathResult",
    "Rod",
    "Section",
    "SolverSettings",
    "chamber_layout",
    "cowper_shear_factor",
    "frame_from_direction",
    "snake_order",
    "solve",
    "solve_path",
    "tangent_stiffness",
    "tube_bundle",
]
