"""The physical rod: modules in series, clamped at one end, and its discretisation to arrays."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal, get_args

import numpy as np

from rodsim.section import Section

#: The constitutive law (:attr:`Rod.constitutive`).
Constitutive = Literal["linear", "pyelastica"]
#: What a chamber force does (:attr:`Rod.actuation`).
Actuation = Literal["moment", "moment+axial"]


@dataclass(frozen=True, eq=False)
class Module:
    """One actuated segment of the robot: a straight rod of uniform section.

    Parameters
    ----------
    length : float
        Reference (unstretched) length, m.
    elements : int
        Number of rod elements.
    section : Section
        Stiffness, linear density and chamber layout.
    """

    length: float
    elements: int
    section: Section

    def __post_init__(self) -> None:
        if not self.length > 0:
            raise ValueError(f"module length must be positive, got {self.length}")
        if self.elements < 2:
            raise ValueError(f"a module needs at least 2 elements, got {self.elements}")


def frame_from_direction(direction: np.ndarray, normal: np.ndarray | None = None) -> np.ndarray:
    """Directors (rows d1, d2, d3) with d3 along ``direction`` and d1 along ``normal``.

    Without ``normal``, d1 is the lab axis e_x projected normal to d3 (e_y if d3 is along
    e_x), so that the default rod hanging along -z has d1 = +x, d2 = -y.

    Examples
    --------
    >>> frame_from_direction(np.array([0.0, 0.0, -1.0])).tolist()
    [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]]
    """
    d3 = np.asarray(direction, dtype=float)
    d3 = d3 / np.linalg.norm(d3)
    if normal is None:
        trial = np.array([1.0, 0.0, 0.0]) if abs(d3[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    else:
        trial = np.asarray(normal, dtype=float)
    d1 = trial - (trial @ d3) * d3
    if np.linalg.norm(d1) < 1e-12:
        raise ValueError("the normal must not be parallel to the rod direction")
    d1 /= np.linalg.norm(d1)
    d2 = np.cross(d3, d1)
    return np.array([d1, d2, d3]) + 0.0


@dataclass(frozen=True, eq=False)
class Rod:
    """A clamped-free Cosserat rod made of modules in series, straight in its reference state.

    Parameters
    ----------
    modules : tuple of Module
        From the clamp to the tip.
    base_position : array (3,)
        Clamp position, m.
    base_directors : array (3, 3)
        Clamp frame, rows d1, d2, d3 (d3 points into the rod); see :func:`frame_from_direction`.
    constitutive : {"linear", "pyelastica"}
        ``linear``: n = K(v - d3), m = B u (the study's Eqs. 7-8). ``pyelastica``: the discrete
        equations PyElastica 1.0 integrates (force over dilatation, couple over its cube).
    actuation : {"moment", "moment+axial"}
        Chamber forces bend the rod (rest curvature ``B^-1 F (r x d3)``); with ``+axial``
        they also stretch it (rest stretch ``F / EA``).
    """

    modules: tuple[Module, ...]
    base_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    base_directors: np.ndarray = field(
        default_factory=lambda: frame_from_direction(np.array([0.0, 0.0, -1.0]))
    )
    constitutive: Constitutive = "linear"
    actuation: Actuation = "moment"

    def __post_init__(self) -> None:
        object.__setattr__(self, "modules", tuple(self.modules))
        object.__setattr__(self, "base_position", np.asarray(self.base_position, dtype=float))
        object.__setattr__(self, "base_directors", np.asarray(self.base_directors, dtype=float))
        if not self.modules:
            raise ValueError("a rod needs at least one module")
        if self.constitutive not in get_args(Constitutive):
            raise ValueError(f"unknown constitutive law {self.constitutive!r}")
        if self.actuation not in get_args(Actuation):
            raise ValueError(f"unknown actuation {self.actuation!r}")
        q = self.base_directors
        if q.shape != (3, 3) or not np.allclose(q @ q.T, np.eye(3), atol=1e-10):
            raise ValueError("base_directors must be a rotation matrix (rows d1, d2, d3)")

    @property
    def length(self) -> float:
        """Total reference length, m."""
        return float(sum(m.length for m in self.modules))

    @property
    def elements(self) -> int:
        """Number of elements of all modules."""
        return int(sum(m.elements for m in self.modules))

    @cached_property
    def element_module(self) -> np.ndarray:
        """Index of the module each element belongs to, (n,)."""
        return np.repeat(np.arange(len(self.modules)), [m.elements for m in self.modules])

    @cached_property
    def rest_lengths(self) -> np.ndarray:
        """Reference element lengths, m, (n,)."""
        return np.concatenate([np.full(m.elements, m.length / m.elements) for m in self.modules])

    @cached_property
    def shear_stretch(self) -> np.ndarray:
        """Element shear/stretch stiffness diagonals, N, (n, 3)."""
        return np.array([self.modules[k].section.shear_stretch for k in self.element_module])

    def to_joints(self, element_values: np.ndarray) -> np.ndarray:
        """Element values onto the n joints: joint 0 (clamp) takes element 0's value, joint
        ``j`` the rest-length-weighted mean of elements ``j-1`` and ``j`` (as PyElastica)."""
        lengths = self.rest_lengths[:, None]
        weighted = element_values * lengths
        interior = (weighted[1:] + weighted[:-1]) / (lengths[1:] + lengths[:-1])
        return np.concatenate([element_values[:1], interior])

    @cached_property
    def joint_lengths(self) -> np.ndarray:
        """Reference length of each joint's Voronoi domain, m, (n,): half an element at the
        clamp, the mean of the two neighbours inside."""
        lengths = self.rest_lengths
        return np.concatenate([lengths[:1] / 2, 0.5 * (lengths[1:] + lengths[:-1])])

    @cached_property
    def element_bend_twist(self) -> np.ndarray:
        """Bending/twist stiffness diagonals of each element's section, N m^2, (n, 3)."""
        return np.array([self.modules[k].section.bend_twist for k in self.element_module])

    @cached_property
    def interfaces(self) -> np.ndarray:
        """Joints between two elements of different bending/twist stiffness, bool (n,)."""
        element = self.element_bend_twist
        out = np.zeros(self.elements, dtype=bool)
        out[1:] = np.any(element[1:] != element[:-1], axis=1)
        return out

    @cached_property
    def bend_twist(self) -> np.ndarray:
        """Bending/twist stiffness diagonals on the joints, N m^2, (n, 3).

        Inside a module the section's own; at a joint between modules of different sections
        (``linear`` law) the series value ``(l_a + l_b) / (l_a / B_a + l_b / B_b)``: the joint
        spans half of each element, and a moment through it turns each half by its own
        compliance. This keeps the scheme second-order accurate across the joint. The
        ``pyelastica`` law keeps PyElastica's length-weighted mean.
        """
        element = self.element_bend_twist
        joints = self.to_joints(element)
        if self.constitutive == "linear" and self.interfaces.any():
            lengths = self.rest_lengths[:, None]
            series = (lengths[1:] + lengths[:-1]) / (
                lengths[:-1] / element[:-1] + lengths[1:] / element[1:]
            )
            joints[1:] = np.where(self.interfaces[1:, None], series, joints[1:])
        return joints

    def rest_curvature(self, element_moment: np.ndarray) -> np.ndarray:
        """Rest curvature on the joints, 1/m, (n, 3), of the active moments ``element_moment``
        (n, 3) N m acting on the elements' sections: ``B^-1 m`` of the section inside a
        module; at an interface (``linear`` law) the length-weighted mean of the two elements'
        rest curvatures, so that the joint's rest rotation is that of its two half elements.
        """
        kappa0 = self.to_joints(element_moment) / self.bend_twist
        if self.constitutive == "linear" and self.interfaces.any():
            per_element = element_moment / self.element_bend_twist
            kappa0[self.interfaces] = self.to_joints(per_element)[self.interfaces]
        return kappa0

    @property
    def bending_scale(self) -> float:
        """``EI / L^2`` with the largest bending stiffness, N: the unit of the stability
        margin (an axial load in these units lowers it one for one)."""
        return float(self.bend_twist[:, :2].max() / self.length**2)

    @property
    def clamp_joint(self) -> bool:
        """Whether the clamp is a half-length joint (``linear``) or a rigid first element
        (``pyelastica``, as PyElastica's OneEndFixedBC)."""
        return self.constitutive == "linear"

    @property
    def free_elements(self) -> int:
        """Number of elements whose rotation is unknown."""
        return self.elements - (0 if self.clamp_joint else 1)

    @cached_property
    def kernel_data(self) -> tuple:
        """The rod as the compiled kernels take it (see :func:`rodsim.kernels.torque_residual`)."""
        return (
            self.rest_lengths,
            self.shear_stretch,
            self.bend_twist,
            self.joint_lengths,
            np.ascontiguousarray(self.base_directors),
            self.clamp_joint,
            self.constitutive == "pyelastica",
        )

    @cached_property
    def reference_positions(self) -> np.ndarray:
        """Node positions of the straight, unloaded rod, m, (n+1, 3)."""
        s = np.concatenate([[0.0], np.cumsum(self.rest_lengths)])
        return self.base_position + s[:, None] * self.base_directors[2]

    @property
    def rest_tip(self) -> np.ndarray:
        """Tip position of the straight, unloaded rod, m, (3,).

        Examples
        --------
        >>> from rodsim import Section
        >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1.0, shear=1.0,
        ...                             linear_density=1.0)
        >>> Rod((Module(0.108, 4, section),), base_position=[0.0, 0.0, 0.5]).rest_tip.tolist()
        [0.0, 0.0, 0.392]
        """
        return self.reference_positions[-1]

    def initial_directors(self) -> np.ndarray:
        """Directors of the straight rod, (n, 3, 3)."""
        return np.repeat(self.base_directors[None], self.elements, axis=0).copy()
