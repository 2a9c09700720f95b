"""``[fem]``: the 3D check of ``softreach validate`` (the module's geometry comes from
``[robot]``; this section holds what only the FEM needs: mesh, materials, rings, winding,
links, caps, the identification and the bands)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from pipelines.config.base import (
    Bool,
    FiniteFloat,
    Float,
    Int,
    NonNegativeFloat,
    PoissonRatio,
    PositiveFloat,
    Strict,
)
from pipelines.errors import UserError


class FemRings(Strict):
    """Reinforcement rings on every tube (femcheck.geometry.ModuleGeometry ring fields)."""

    per_gap: Annotated[Int, Field(ge=0, le=50)]  # rings per tube in each span between plates
    width: PositiveFloat  # axial, m
    thickness: PositiveFloat  # radial, m
    youngs_modulus: PositiveFloat  # Pa
    poisson_ratio: PoissonRatio


class FemWinding(Strict):
    """``[fem.winding]``: a double-helix thread winding on every tube's outer wall (the
    as-built reinforcement of fibre-reinforced chambers, femcheck.winding.FibreWinding)."""

    enabled: Bool
    angle_deg: Annotated[Float, Field(gt=0.0, le=90.0)]  # helix angle to the tube axis, deg
    pitch: PositiveFloat  # m, axial spacing of one family's turns along a generator
    fibre_diameter: PositiveFloat  # m
    fibre_modulus: PositiveFloat  # Pa
    toe_strain: NonNegativeFloat  # Green strain of the thread's toe (stiffness ramps up), -

    def femcheck_parameters(self) -> dict[str, float] | None:
        """The winding in femcheck's SI terms (angle in rad) for ``module_materials``; None
        when it is off."""
        if not self.enabled:
            return None
        return {"angle": math.radians(self.angle_deg), "pitch": self.pitch,
                "fibre_diameter": self.fibre_diameter, "fibre_modulus": self.fibre_modulus,
                "toe_strain": self.toe_strain}


class FemLinks(Strict):
    """Linking plates (discs pierced by the bores) joining the tubes."""

    positions: list[Annotated[Float, Field(gt=0.0, lt=1.0)]]  # of length
    thickness: PositiveFloat  # m
    youngs_modulus: PositiveFloat | None = None  # Pa; None: silicone, as [robot.material]
    poisson_ratio: PoissonRatio  # used with youngs_modulus


class FemCaps(Strict):
    """Base cap (clamped face) and end cap (tip face); plates reach rim_width past the tubes."""

    base_thickness: PositiveFloat  # m
    end_thickness: PositiveFloat  # m
    rim_width: PositiveFloat  # m


class FemGridPoints(Strict):
    """``[fem] points = { stride = [i, j] }``: every i-th Fe and j-th Fc of the sweep grid (its
    last values always included), solved along a snake path in ``chains`` warm-started pieces
    (one task each; default ``[execution] workers`` or 1)."""

    stride: tuple[Annotated[Int, Field(ge=1)], Annotated[Int, Field(ge=1)]]
    chains: Annotated[Int, Field(ge=1, le=1024)] | None = None


class FemBands(Strict):
    """``[fem.bands]``: rod-vs-FEM spread over uncertain FEM inputs (pipelines.validate.bands)."""

    enabled: Bool
    # dotted config key -> [low, high]; the FEM is solved again for each variant
    inputs: dict[str, tuple[FiniteFloat, FiniteFloat]]
    design: Literal["one-at-a-time", "two-level"]
    mesh_sizes: list[PositiveFloat]  # m, each one more variant (the other inputs nominal)


class FemIdentify(Strict):
    """``[fem.identify]``: a rod identified from small-load FEM responses
    (:mod:`pipelines.validate.identify`)."""

    enabled: Bool
    # probe loads: this fraction of the sweep's largest Fe (axial and lateral tip force) and Fc
    load_fraction: Annotated[Float, Field(gt=0.0, le=0.1)]


class FemAdaptivePoints(Strict):
    """``[fem] points = { adaptive = N, tolerance = 0.01 }``: the points chosen one by one on
    the sweep grid, each where the model-form discrepancy's 95 % band is widest
    (pipelines.validate.adaptive), from the corners and the centre; until the band's half
    width is at most ``tolerance`` of the robot's length everywhere, or ``adaptive`` points."""

    adaptive: Annotated[Int, Field(ge=6, le=500)]
    tolerance: Annotated[Float, Field(gt=0.0, lt=1.0)] = 0.01


class FemConfig(Strict):
    """``[fem]``: the 3D check of ``softreach validate`` (geometry from ``[robot]``)."""

    enabled: Bool  # run the validate stage inside `softreach run`
    mesh_size: PositiveFloat  # target tet size h, m
    chamber_mesh_size: PositiveFloat | None = None  # finer size on the chamber walls, m
    # finer size along the re-entrant edges (bore rims at the caps, tube walls at the plates
    # and at the rings), where the stress is singular, m
    corner_mesh_size: PositiveFloat | None = None
    # [Fe, Fc] pairs [N], "grid" (the whole sweep grid) or {stride = [i, j]}; None: corners
    # and centre
    points: (list[tuple[FiniteFloat, FiniteFloat]] | Literal["grid"] | FemGridPoints
             | FemAdaptivePoints | None) = None
    half_model: Bool | Literal["auto"]  # auto: when every load lies in the x-z plane
    material_model: Literal["neo-hookean", "yeoh"]
    # smeared tension-only hoop fibres through the tube walls: a simplification of the
    # reinforcement, not a measured property (docs/femcheck.md, "Reinforcement"); 0 leaves
    # them out (rings only; the chambers then balloon before Fc = 10 N)
    hoop_modulus: NonNegativeFloat  # Pa
    yeoh_c20_over_c10: NonNegativeFloat  # Elastosil M4601 ratio (0.02 / 0.11 MPa)
    yeoh_c30_over_c10: NonNegativeFloat
    rings: FemRings
    winding: FemWinding
    links: FemLinks
    caps: FemCaps
    identify: FemIdentify
    bands: FemBands
    # auto: PARDISO where MKL loads, else SuperLU (portable); superlu forces the fallback
    linear_solver: Literal["auto", "pardiso", "superlu"]
    solver_threads: Annotated[Int, Field(ge=1, le=1024)] | None = None  # MKL; 1: reproducible
    cache_dir: str | None = None  # mesh cache; None: <run dir>/.cache/meshes
    write_vtu: Bool  # DIR/fem/*.vtu deformed meshes

    @model_validator(mode="before")
    @classmethod
    def _points_kind(cls, data: Any) -> Any:
        points = data.get("points") if isinstance(data, dict) else None
        if isinstance(points, str) and points != "grid" or isinstance(points, bool | int | float):
            raise UserError("fem.points", points,
                            '[[Fe, Fc], ...] in N, "grid", { stride = [i, j] } or '
                            "{ adaptive = N }")
        return data

    @model_validator(mode="after")
    def _sizes(self) -> FemConfig:
        for key in ("chamber_mesh_size", "corner_mesh_size"):
            size = getattr(self, key)
            if size is not None and size > self.mesh_size:
                raise UserError(f"fem.{key}", size, f"at most mesh_size = {self.mesh_size} m")
        if self.points is not None and not self.points:
            raise UserError("fem.points", self.points, "at least one [Fe, Fc] pair, or omit it")
        if sorted(set(self.links.positions)) != self.links.positions:
            raise UserError("fem.links.positions", self.links.positions,
                            "strictly increasing fractions of the length")
        return self

    def quick(self) -> FemConfig:
        """A coarse variant for ``softreach run --quick``: mesh size at least 5 mm."""
        return self.model_copy(update={"mesh_size": max(self.mesh_size, 0.005),
                                       "chamber_mesh_size": None, "corner_mesh_size": None})
