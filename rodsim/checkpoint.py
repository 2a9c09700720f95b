"""Where an implicit integration stopped, and the piece of motion before it: what a run cut
into segments (:func:`rodsim.dynamics.integrate`) hands over from one segment to the next.

Free of compiled code, and plain arrays both ways (:meth:`Checkpoint.to_arrays`,
:meth:`Segment.from_arrays`), so that a caller can keep them wherever it likes: rodsim does no
file I/O.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Literal

import numpy as np

__all__ = ["Checkpoint", "Segment"]

#: The blocks of the kept tangent in :attr:`Checkpoint.tangent` (see
#: :func:`rodsim._dynamics_kernels.block_factor`): the matrix's four bands, then its
#: factorisation (the pivot indices are scratch of the factorisation, not kept).
TANGENT_BLOCKS = ("lower", "lower2", "diag", "upper", "inverse", "gain", "gain2")
_SCALARS = ("time", "step", "lag", "dissipated", "kinetic", "tangent_step")
_COUNTS = ("steps", "rejected", "newton_iterations", "jacobians")
_NODE_ARRAYS = ("positions", "velocities", "accelerations", "auxiliary")
_ELEMENT_ARRAYS = ("angular_velocities", "angular_accelerations", "auxiliary_angular")


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """The whole state of an implicit run (midpoint or generalised-alpha) between two steps:
    continued from here it takes the same steps, bit for bit, as a run that never stopped.

    Attributes
    ----------
    scheme : {"midpoint", "generalized_alpha"}
        The scheme that took the steps (a checkpoint continues only with the same one).
    time : float
        s.
    step : float
        The next step to try, s.
    lag : float
        How far the midpoint's mean acceleration lags behind ``time``, s (0 for
        generalised-alpha and after a load jump).
    dissipated : float
        Energy taken out by damping since the start, J.
    kinetic : float
        Kinetic energy at ``time``, J.
    tangent_step : float
        The step the kept tangent was built for, s (NaN: none, the next step builds one).
    steps, rejected, newton_iterations, jacobians : int
        Totals since the start (as in :class:`rodsim.Trajectory`).
    positions, velocities : ndarray (n+1, 3)
        Node positions, m, and velocities, m/s.
    directors : ndarray (n, 3, 3)
        Element directors as rows (d1, d2, d3).
    angular_velocities : ndarray (n, 3)
        Material-frame angular velocities, rad/s.
    accelerations, angular_accelerations : ndarray (n+1, 3), (n, 3)
        m/s^2 and rad/s^2: the midpoint's last mean accelerations, generalised-alpha's true
        ones at ``time``; the predictor of the next step starts from them.
    auxiliary, auxiliary_angular : ndarray (n+1, 3), (n, 3)
        Generalised-alpha's auxiliary accelerations, m/s^2 and rad/s^2.
    tangent : ndarray (7, n, 6, 6)
        The kept Newton tangent and its factorisation, blocks :data:`TANGENT_BLOCKS`
        (N/m, N/rad, N m/m and N m/rad entries, and their inverses).
    """

    scheme: Literal["midpoint", "generalized_alpha"]
    time: float
    step: float
    lag: float
    dissipated: float
    kinetic: float
    tangent_step: float
    steps: int
    rejected: int
    newton_iterations: int
    jacobians: int
    positions: np.ndarray
    velocities: np.ndarray
    directors: np.ndarray
    angular_velocities: np.ndarray
    accelerations: np.ndarray
    angular_accelerations: np.ndarray
    auxiliary: np.ndarray
    auxiliary_angular: np.ndarray
    tangent: np.ndarray

    def __post_init__(self) -> None:
        if self.scheme not in ("midpoint", "generalized_alpha"):
            raise ValueError(f"a checkpoint of an implicit scheme, not {self.scheme!r}")
        for name in _SCALARS:
            object.__setattr__(self, name, float(getattr(self, name)))
        for name in _COUNTS:
            object.__setattr__(self, name, int(getattr(self, name)))
        n = np.shape(self.directors)[0] if np.ndim(self.directors) == 3 else -1
        shapes = {
            **dict.fromkeys(_NODE_ARRAYS, (n + 1, 3)),
            **dict.fromkeys(_ELEMENT_ARRAYS, (n, 3)),
            "directors": (n, 3, 3),
            "tangent": (len(TANGENT_BLOCKS), n, 6, 6),
        }
        for name, shape in shapes.items():
            value = np.ascontiguousarray(getattr(self, name), dtype=float)
            if value.shape != shape:
                raise ValueError(f"{name} has shape {value.shape}, not {shape}")
            object.__setattr__(self, name, value)
        # the tangent may hold a failed factorisation's leftovers (tangent_step is NaN then)
        finite = [*_SCALARS[:5], *_NODE_ARRAYS, *_ELEMENT_ARRAYS, "directors"]
        if not all(np.isfinite(getattr(self, name)).all() for name in finite):
            raise ValueError("a checkpoint's state, time, step and energies must be finite")

    @property
    def elements(self) -> int:
        """Elements of the rod."""
        return self.directors.shape[0]

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every field as an array (scalars 0-d, the scheme a string): plain data for any
        store that keeps named arrays (an ``.npz`` file, no pickle)."""
        return {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> Checkpoint:
        """The checkpoint of :meth:`to_arrays`' arrays.

        Raises
        ------
        ValueError
            A field is missing or of the wrong kind or shape.
        """
        missing = [f.name for f in fields(cls) if f.name not in arrays]
        if missing:
            raise ValueError(f"a checkpoint needs {missing}")
        values = {f.name: arrays[f.name] for f in fields(cls)}
        for name in ("scheme", *_SCALARS, *_COUNTS):
            if np.shape(values[name]) != ():
                raise ValueError(f"{name} must be a scalar")
            values[name] = values[name].item()
        return cls(**values)


#: What a :class:`Segment` records per instant (the names of :class:`rodsim.Trajectory`).
RECORDS = (
    "time",
    "positions",
    "kinetic_energy",
    "potential_energy",
    "dissipated_energy",
    "step_sizes",
)


@dataclass(frozen=True, eq=False)
class Segment:
    """A piece of an implicit run: the instants recorded in it and where it stopped.

    Attributes
    ----------
    time : ndarray (m,)
        s (the first segment of a run begins with its start).
    positions : ndarray (m, n+1, 3)
        Node positions, m.
    kinetic_energy, potential_energy, dissipated_energy : ndarray (m,)
        J, as in :class:`rodsim.Trajectory`.
    step_sizes : ndarray (m,)
        Length of the step that ended at each instant, s (NaN at the start).
    checkpoint : Checkpoint
        The run's state at the segment's end: the next segment starts there.
    """

    time: np.ndarray
    positions: np.ndarray
    kinetic_energy: np.ndarray
    potential_energy: np.ndarray
    dissipated_energy: np.ndarray
    step_sizes: np.ndarray
    checkpoint: Checkpoint

    def __post_init__(self) -> None:
        rows = np.shape(self.time)
        nodes = self.checkpoint.elements + 1
        for name in RECORDS:
            value = np.ascontiguousarray(getattr(self, name), dtype=float)
            shape = (*rows, nodes, 3) if name == "positions" else rows
            if len(rows) != 1 or value.shape != shape:
                raise ValueError(f"{name} has shape {value.shape}, not {shape}")
            object.__setattr__(self, name, value)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The records and the checkpoint (its fields prefixed ``checkpoint_``) as arrays."""
        records = {name: getattr(self, name) for name in RECORDS}
        kept = {f"checkpoint_{k}": v for k, v in self.checkpoint.to_arrays().items()}
        return {**records, **kept}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray]) -> Segment:
        """The segment of :meth:`to_arrays`' arrays.

        Raises
        ------
        ValueError
            A field is missing or of the wrong kind or shape.

        Examples
        --------
        >>> n = 2
        >>> state = dict(positions=np.zeros((n + 1, 3)), velocities=np.zeros((n + 1, 3)),
        ...              directors=np.tile(np.eye(3), (n, 1, 1)),
        ...              angular_velocities=np.zeros((n, 3)))
        >>> rates = dict(accelerations=np.zeros((n + 1, 3)), auxiliary=np.zeros((n + 1, 3)),
        ...              angular_accelerations=np.zeros((n, 3)),
        ...              auxiliary_angular=np.zeros((n, 3)))
        >>> checkpoint = Checkpoint("midpoint", 0.5, 1e-3, 0.0, 0.0, 0.0, np.nan, 10, 0, 20, 1,
        ...                         **state, **rates, tangent=np.zeros((7, n, 6, 6)))
        >>> segment = Segment(np.array([0.5]), state["positions"][None], *np.zeros((4, 1)),
        ...                   checkpoint=checkpoint)
        >>> again = Segment.from_arrays(segment.to_arrays())
        >>> again.checkpoint.time, again.checkpoint.steps, again.positions.shape
        (0.5, 10, (1, 3, 3))
        """
        prefix = "checkpoint_"
        checkpoint = {k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}
        missing = [name for name in RECORDS if name not in arrays]
        if missing:
            raise ValueError(f"a segment needs {missing}")
        records = {name: arrays[name] for name in RECORDS}
        return cls(**records, checkpoint=Checkpoint.from_arrays(checkpoint))
