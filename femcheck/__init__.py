"""femcheck: a 3D nonlinear FEM of the pneumatic module, to check the rod model at chosen points.

Geometry and meshing (:mod:`femcheck.geometry`, :mod:`femcheck.mesh`: gmsh, in memory) and
physics and solver (:mod:`femcheck.material`, :mod:`femcheck.winding`, :mod:`femcheck.pressure`,
:mod:`femcheck.solver`, :mod:`femcheck.point`). femcheck imports nothing else of the project and
reads or writes no file; chamber loads are pressures [Pa]. See ``docs/femcheck.md``.

Examples
--------
>>> import femcheck
>>> femcheck.Status.CONVERGED.message
'converged'
"""

from __future__ import annotations

from femcheck.errors import GeometryError, MeshError
from femcheck.geometry import ClosedTube, ModuleGeometry, SolidCylinder, geometry_fields
from femcheck.material import HoopReinforcement, Material, MaterialSet, neo_hookean, yeoh
from femcheck.mesh import build_mesh, tip_centre_node
from femcheck.point import (
    ChamberMeasure,
    FEMProblem,
    Loads,
    PointResult,
    module_materials,
    solve_point,
)
from femcheck.solver import SolverSettings, Status
from femcheck.winding import FibreWinding

__all__ = [
    "ChamberMeasure",
    "ClosedTube",
    "FEMProblem",
    "FibreWinding",
    "GeometryError",
    "HoopReinforcement",
    "Loads",
    "Material",
    "MaterialSet",
    "MeshError",
    "ModuleGeometry",
    "PointResult",
    "SolidCylinder",
    "SolverSettings",
    "Status",
    "build_mesh",
    "geometry_fields",
    "module_materials",
    "neo_hookean",
    "solve_point",
    "tip_centre_node",
    "yeoh",
]
