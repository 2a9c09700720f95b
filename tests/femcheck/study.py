"""The default study's module, stated explicitly for the femcheck tests (femcheck has no defaults).

Sizes are those of ``pipelines/default.toml`` (length 0.108 m, tubes 4 / 7.5 mm at 11.3 mm,
caps 4 mm, links 3 mm at 1/4, 1/2, 3/4, three 2 mm x 1 mm rings of 1 GPa per span). Chambers are
numbered like the rod's: chamber 1 on -x, then counterclockwise seen from the tip (the rod's
d2 = -y), so chamber 2 is on +y.
"""

from __future__ import annotations

import math

from femcheck.geometry import ClosedTube, ModuleGeometry, SolidCylinder

OFFSET = 0.0113  # m
E, NU = 0.475e6, 0.49  # silicone, Pa and -
HOOP_MODULUS = 2.0e7  # Pa


def centres(count: int = 3, offset: float = OFFSET) -> tuple[tuple[float, float], ...]:
    """Lab (x, y) of each tube axis [m]: chamber 1 at (-offset, 0), then by -2 pi / count."""
    out = []
    for k in range(count):
        angle = math.pi - 2.0 * math.pi * k / count
        out.append((offset * math.cos(angle), offset * math.sin(angle)))
    return tuple(out)


def module(*, count: int = 3, offset: float = OFFSET, **overrides) -> ModuleGeometry:
    """The study's module, with ``overrides`` of any field."""
    fields = dict(
        length=0.108, inner_radius=0.004, outer_radius=0.0075,
        chamber_centres=centres(count, offset), base_cap_thickness=0.004,
        end_cap_thickness=0.004, cap_rim_width=0.001, link_position_fractions=(0.25, 0.5, 0.75),
        link_thickness=0.003, rings_per_gap=3, ring_width=0.002, ring_thickness=0.001,
        ring_youngs_modulus=1.0e9, ring_poissons_ratio=0.35,
    )
    fields.update(overrides)
    return ModuleGeometry(**fields)


def short_module() -> ModuleGeometry:
    """50 mm, one link, one ring per span: the coarse module of the quick physics tests."""
    return module(length=0.05, link_position_fractions=(0.5,), rings_per_gap=1)


def tube(**overrides) -> ClosedTube:
    """A closed tube of the study's tube section, 0.1 m long with 4 mm caps."""
    fields = dict(inner_radius=0.004, outer_radius=0.0075, length=0.1, cap_thickness=0.004)
    fields.update(overrides)
    return ClosedTube(**fields)


def bar(radius: float = 0.01, length: float = 0.1) -> SolidCylinder:
    """A solid cylinder [m]."""
    return SolidCylinder(radius=radius, length=length)
