"""femcheck: a 3D nonlinear FEM of the pneumatic module, to check the rod model at chosen points.

Geometry and meshing (``femcheck.geometry``, ``femcheck.mesh``) and physics and solver
(``femcheck.material``, ``femcheck.pressure``, ``femcheck.solver``, ``femcheck.point``). The
names below are imported lazily, on first use, so that importing femcheck never fails because
one part (or an optional dependency such as gmsh) is missing; see ``femcheck/README.md``.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "errors": ("GeometryError", "MeshError"),
    "geometry": ("ChamberBore", "ClosedTube", "Geometry", "ModuleGeometry", "Slab",
                 "SolidCylinder", "geometry_fields"),
    "mesh": ("build_mesh", "curve_bores", "default_cache_dir", "load_mesh", "mesh_cache_key",
             "mesh_file", "tip_centre_node"),
    "material": ("HoopReinforcement", "Material", "MaterialSet", "neo_hookean", "yeoh"),
    "pressure": ("chamber_force_from_pressure", "pressure_from_chamber_force"),
    "solver": ("NewtonOptions", "make_linear_solver", "newton_path"),
    "point": ("DEFAULT_HOOP_MODULUS", "FEMProblem", "Loads", "PointResult", "module_materials",
              "solve_point", "surface_cylinders"),
}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_MODULE_OF)


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'femcheck' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"femcheck.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
