"""Loads on a rod: one load case (:class:`Loads`) and a family of cases (:class:`LoadFamily`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from rodsim.rod import Rod


@dataclass(frozen=True, eq=False)
class Loads:
    """One load case: dead loads and chamber actuation. All vectors in the lab frame.

    Parameters
    ----------
    tip_force : array (3,)
        Force on the tip node, N.
    tip_moment : array (3,)
        Moment on the last element, N m.
    gravity : array (3,)
        Gravitational acceleration, m/s^2; self-weight is ``linear_density * gravity``.
    distributed_force : array (3,)
        Uniform force per unit reference length, N/m.
    chamber_forces : tuple of arrays
        One array per module with the force of each of its chambers, N (the study's Fc).
        Empty means no actuation.
    """

    tip_force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tip_moment: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(3))
    distributed_force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    chamber_forces: tuple[np.ndarray, ...] = ()

    def __post_init__(self) -> None:
        for name in ("tip_force", "tip_moment", "gravity", "distributed_force"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,):
                raise ValueError(f"{name} must have three components")
            object.__setattr__(self, name, value)
        forces = tuple(np.atleast_1d(np.asarray(f, dtype=float)) for f in self.chamber_forces)
        object.__setattr__(self, "chamber_forces", forces)

    def arrays(self, rod: Rod) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Discrete loads: node forces (n+1, 3) N, tip moment (3,) N m, rest curvature on the
        joints (n, 3) 1/m and rest strain on the elements (n, 3). Linear in the loads.
        """
        n = rod.elements
        lengths = rod.rest_lengths
        density = np.array([rod.modules[k].section.linear_density for k in rod.element_module])
        per_element = (density[:, None] * self.gravity + self.distributed_force) * lengths[:, None]
        node_forces = np.zeros((n + 1, 3))
        node_forces[:-1] += 0.5 * per_element
        node_forces[1:] += 0.5 * per_element
        node_forces[-1] += self.tip_force
        moment = np.zeros((n, 3))
        stretch = np.zeros(n)
        if self.chamber_forces and len(self.chamber_forces) != len(rod.modules):
            raise ValueError(
                f"chamber_forces has {len(self.chamber_forces)} entries for "
                f"{len(rod.modules)} modules"
            )
        for k, forces in enumerate(self.chamber_forces):
            section = rod.modules[k].section
            if forces.size > section.chamber_count:
                raise ValueError(
                    f"module {k} has {section.chamber_count} chambers, got {forces.size} forces"
                )
            active, axial = section.actuation(forces)
            moment[rod.element_module == k] = active
            stretch[rod.element_module == k] = axial
        kappa0 = rod.rest_curvature(moment)
        sigma0 = np.zeros((n, 3))
        if rod.actuation == "moment+axial":
            sigma0[:, 2] = stretch / rod.shear_stretch[:, 2]
        return node_forces, self.tip_moment.copy(), kappa0, sigma0


@dataclass(frozen=True, eq=False)
class LoadFamily:
    """Load cases linear in ``k`` parameters: ``base + sum_j values[j] * units[j]``.

    This is what a sweep walks: e.g. ``units = (1 N of tip load, 1 N in chamber 1)`` and the
    parameter values ``(Fe, Fc)`` of each case.

    Parameters
    ----------
    units : sequence of Loads
        The loads per unit of each parameter.
    base : Loads
        Loads present in every case (e.g. gravity, fixed chamber forces).

    Examples
    --------
    >>> family = LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]),), base=Loads(gravity=[0, 0, -9.81]))
    >>> family.at([2.0]).tip_force.tolist(), family.at([2.0]).gravity.tolist()
    ([0.0, 0.0, -2.0], [0.0, 0.0, -9.81])
    """

    units: tuple[Loads, ...]
    base: Loads = field(default_factory=Loads)

    def __post_init__(self) -> None:
        object.__setattr__(self, "units", tuple(self.units))
        if not self.units:
            raise ValueError("a load family needs at least one unit load")

    @property
    def parameters(self) -> int:
        """Number of parameters ``k``."""
        return len(self.units)

    def path_values(self, values: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
        """The parameter values of a path of cases as a float array (m, k), checked.

        Examples
        --------
        >>> LoadFamily((Loads(),)).path_values([2.0]).tolist()
        [[2.0]]
        """
        values = np.atleast_2d(np.asarray(values, dtype=float))
        if values.shape[1] != self.parameters:
            raise ValueError(f"values has {values.shape[1]} columns for {self.parameters} loads")
        return values

    def at(self, values: Sequence[float] | np.ndarray) -> Loads:
        """The load case at parameter ``values`` (k,)."""
        values = np.asarray(values, dtype=float).reshape(-1)
        if values.size != self.parameters:
            raise ValueError(f"{values.size} values for {self.parameters} parameters")
        parts = [(1.0, self.base), *zip(values, self.units, strict=True)]
        modules = max(len(ld.chamber_forces) for _, ld in parts)
        chambers = []
        for k in range(modules):
            sizes = [ld.chamber_forces[k].size for _, ld in parts if len(ld.chamber_forces) > k]
            total = np.zeros(max(sizes))
            for weight, ld in parts:
                if len(ld.chamber_forces) > k:
                    total[: ld.chamber_forces[k].size] += weight * ld.chamber_forces[k]
            chambers.append(total)

        def combined(name: str) -> np.ndarray:
            return sum(weight * getattr(ld, name) for weight, ld in parts)

        return Loads(
            tip_force=combined("tip_force"),
            tip_moment=combined("tip_moment"),
            gravity=combined("gravity"),
            distributed_force=combined("distributed_force"),
            chamber_forces=tuple(chambers),
        )

    def basis(self, rod: Rod) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The discrete loads of the base and of each unit, stacked (k+1, ...), as the
        compiled kernels combine them (see :meth:`Loads.arrays`)."""
        parts = [ld.arrays(rod) for ld in (self.base, *self.units)]
        return tuple(np.ascontiguousarray(np.array([p[j] for p in parts])) for j in range(4))
