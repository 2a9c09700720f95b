"""The module as the FEM builds it: its geometry and materials from the config, and the
robots and loads the FEM does not model (refused up front)."""

from __future__ import annotations

import dataclasses

import numpy as np

from femcheck import GeometryError, ModuleGeometry, module_materials, neo_hookean, yeoh
from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.model import build_rod
from rodsim import chamber_layout

#: femcheck.geometry.ModuleGeometry field -> config key, for one-line errors.
GEOMETRY_KEYS = {
    "length": "robot.length",
    "chamber_centres": "robot.chambers.offset",
    "inner_radius": "robot.chambers.inner_radius",
    "outer_radius": "robot.chambers.outer_radius",
    "base_cap_thickness": "fem.caps.base_thickness",
    "end_cap_thickness": "fem.caps.end_thickness",
    "cap_rim_width": "fem.caps.rim_width",
    "link_position_fractions": "fem.links.positions",
    "link_thickness": "fem.links.thickness",
    "rings_per_gap": "fem.rings.per_gap",
    "ring_width": "fem.rings.width",
    "ring_thickness": "fem.rings.thickness",
    "ring_youngs_modulus": "fem.rings.youngs_modulus",
    "ring_poissons_ratio": "fem.rings.poisson_ratio",
    "h": "fem.mesh_size",
    "chamber_h": "fem.chamber_mesh_size",
    "corner_h": "fem.corner_mesh_size",
}


def chamber_centres(config: Config) -> np.ndarray:
    """Lab (x, y) centre of each chamber at the clamp [m], shape (count, 2), chamber 1 first.

    The rod's layout (:func:`rodsim.chamber_layout`, components along the section directors
    d1, d2) mapped into the lab with the rod's clamp directors: ``c1 d1 + c2 d2``. For the
    default robot hanging along -z (d1 = +x, d2 = -y) chamber 1 is at (-offset, 0) and
    chamber 2 on the +y side.
    """
    chambers = config.robot.chambers
    directors = build_rod(config).base_directors
    layout = chamber_layout(chambers.count, chambers.offset)
    lab = layout[:, :1] * directors[0] + layout[:, 1:2] * directors[1]
    return lab[:, :2] + 0.0


def fem_geometry(config: Config):
    """The femcheck module geometry of ``config`` (``[robot]`` sizes, ``[fem]`` details), validated.

    Raises
    ------
    UserError
        The geometry cannot be built (a ring wider than its gap, ...), with the config key of
        the offending field.
    """
    robot, fem = config.robot, config.fem
    geometry = ModuleGeometry(
        length=robot.length,
        chamber_centres=tuple(map(tuple, chamber_centres(config))),
        inner_radius=robot.chambers.inner_radius,
        outer_radius=robot.chambers.outer_radius,
        base_cap_thickness=fem.caps.base_thickness,
        end_cap_thickness=fem.caps.end_thickness,
        cap_rim_width=fem.caps.rim_width,
        link_position_fractions=tuple(fem.links.positions),
        link_thickness=fem.links.thickness,
        rings_per_gap=fem.rings.per_gap,
        ring_width=fem.rings.width,
        ring_thickness=fem.rings.thickness,
        ring_youngs_modulus=fem.rings.youngs_modulus,
        ring_poissons_ratio=fem.rings.poisson_ratio,
        wall_through_links=fem.winding.enabled,
    )
    try:
        return geometry.validate()
    except GeometryError as error:
        raise geometry_error(error) from None


def geometry_error(error) -> UserError:
    """A femcheck geometry error as a UserError under the config key of its field."""
    return UserError(GEOMETRY_KEYS.get(error.field, f"fem.{error.field}"), error.value,
                     error.allowed)


def check_supported(config: Config) -> None:
    """Loads and robots the FEM does not model are refused up front (exit 2, one line)."""
    robot, load = config.robot, config.load
    if robot.modules:
        raise UserError("robot.modules", len(robot.modules),
                        "validate models one module: omit [[robot.modules]]")
    direction = np.asarray(robot.base_direction) / np.linalg.norm(robot.base_direction)
    if not np.allclose(direction, [0.0, 0.0, -1.0], atol=1e-12):
        raise UserError("robot.base_direction", list(robot.base_direction),
                        "validate hangs the module along -z: [0, 0, -1]")
    if robot.base_normal is not None:
        normal = np.asarray(robot.base_normal, dtype=float)
        normal = normal - (normal @ direction) * direction
        if not np.allclose(normal / np.linalg.norm(normal), [1.0, 0.0, 0.0], atol=1e-9):
            raise UserError("robot.base_normal", list(robot.base_normal),
                            "validate puts chamber 1 on -x: omit it or give [1, 0, 0]")
    for key in ("angles", "area"):
        if getattr(robot.chambers, key) is not None:
            raise UserError(f"robot.chambers.{key}", getattr(robot.chambers, key),
                            "none for validate: the FEM builds equally spaced round tubes")
    for key in ("tip_moment", "distributed_force"):
        if any(getattr(load, key)):
            raise UserError(f"load.{key}", list(getattr(load, key)),
                            "not modelled by the FEM: [0, 0, 0] for validate")


def fem_material(config: Config, geometry):
    """Materials of the FEM model, per mesh subdomain.

    Silicone from ``[robot.material]`` (Neo-Hookean, or Yeoh with the same small-strain shear
    modulus, C10 = E / (4 (1 + nu))), rings from ``[fem.rings]``, links from ``[fem.links]``
    when it gives them a modulus (else silicone), hoop fibres of ``[fem] hoop_modulus`` [Pa] in
    the tube walls (none when 0).
    """
    material, fem = config.robot.material, config.fem
    silicone = None
    if fem.material_model == "yeoh":
        c10 = material.youngs_modulus / (4.0 * (1.0 + material.poisson_ratio))
        silicone = yeoh(c10, fem.yeoh_c20_over_c10 * c10, fem.yeoh_c30_over_c10 * c10,
                        poisson_ratio=material.poisson_ratio, density=material.density,
                        name="silicone")
    materials = module_materials(geometry, material.youngs_modulus, material.poisson_ratio,
                                 density=material.density, silicone=silicone,
                                 hoop_modulus=fem.hoop_modulus or None,
                                 winding=fem.winding.femcheck_parameters())
    if fem.links.youngs_modulus is None or not geometry.link_position_fractions:
        return materials
    links = neo_hookean(fem.links.youngs_modulus, fem.links.poisson_ratio,
                        density=material.density, name="links")
    return dataclasses.replace(materials, by_subdomain={**materials.by_subdomain, "links": links})
