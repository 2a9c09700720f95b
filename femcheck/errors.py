"""Errors raised by femcheck: one line naming the field, the value and what is allowed."""

from __future__ import annotations


class GeometryError(ValueError):
    """A geometry that cannot be built, found before any meshing.

    Parameters
    ----------
    field : str
        Name of the offending geometry field, e.g. ``ring_width``.
    value : object
        The value given.
    allowed : str
        What would have been accepted, in words (with units).
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field, self.value, self.allowed = field, value, allowed
        super().__init__(f"{field} = {value!r}: {allowed}")


class MeshError(RuntimeError):
    """gmsh could not build or mesh a geometry that passed validation."""
