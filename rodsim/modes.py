"""Small vibrations of the rod about a rest state: its natural frequencies.

The same discrete rod, inertia and elastic torques as the dynamics (:mod:`rodsim.dynamics`):
all six strain modes and rotary inertia count.
"""

from __future__ import annotations

import numpy as np

from rodsim import _dynamics_kernels as dk
from rodsim.dynamics import Damping, RodState, _model
from rodsim.loads import Loads
from rodsim.rod import Rod

__all__ = ["natural_frequencies"]


def natural_frequencies(
    rod: Rod,
    loads: Loads | None = None,
    *,
    state: RodState | None = None,
    count: int = 6,
) -> np.ndarray:
    """Lowest angular frequencies (rad/s) of small vibrations about a rest state.

    The stiffness is the tangent of the node forces and element torques (central differences
    in the element rotations and node positions); the mass the lumped masses and element
    second moments of :func:`rodsim.dynamics.rod_inertia`. All six strain modes and rotary
    inertia count, as in the time integration.

    Parameters
    ----------
    rod : Rod
    loads : Loads, optional
        The loads at rest (default none).
    state : RodState, optional
        The equilibrium under ``loads`` (default: the straight rod, an equilibrium without
        loads).
    count : int
        How many frequencies.

    Examples
    --------
    The first bending frequency of a slender cantilever, 1.8751^2 sqrt(EI / (rho A L^4)):

    >>> from rodsim import Module, Rod, Section
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e5, shear=1e5,
    ...                             linear_density=1.0)
    >>> omega = natural_frequencies(Rod((Module(1.0, 40, section),)), count=1)
    >>> round(float(omega[0] / 1.8751**2), 3)
    1.0
    """
    loads = loads or Loads()
    state = state or RodState.at_rest(rod)
    model = _model(rod, Damping())
    node_forces, tip_moment, kappa0, sigma0 = (np.ascontiguousarray(a) for a in loads.arrays(rod))
    n = rod.elements
    first = 0 if rod.clamp_joint else 1
    mass, inertia = model[1], model[2]

    def generalised(x, Q) -> np.ndarray:
        w, N = np.empty((n, 3)), np.empty((n, 3))
        force, torque = np.empty((n + 1, 3)), np.empty((n, 3))
        if not dk.internal_loads(model[0], kappa0, sigma0, tip_moment, x, Q, w, N, force, torque):
            raise ValueError("the stretch law has no solution at this state")
        return np.concatenate([torque[first:].ravel(), (force + node_forces)[1:].ravel()])

    size = 3 * (n - first) + 3 * n
    stiffness = np.zeros((size, size))
    step_rotation, step_position = 1e-6, 1e-6 * rod.rest_lengths.min()
    rotated = np.empty((3, 3))
    for column in range(size):
        columns = []
        for sign in (1.0, -1.0):
            x = state.positions.copy()
            Q = state.directors.copy()
            if column < 3 * (n - first):
                i, a = divmod(column, 3)
                delta = np.zeros(3)
                delta[a] = sign * step_rotation
                dk._rotate(Q[first + i], delta, 1.0, rotated)
                Q[first + i] = rotated
                step = step_rotation
            else:
                j, a = divmod(column - 3 * (n - first), 3)
                x[j + 1, a] += sign * step_position
                step = step_position
            columns.append(generalised(x, Q))
        stiffness[:, column] = -(columns[0] - columns[1]) / (2.0 * step)
    diagonal = np.concatenate([inertia[first:].ravel(), np.repeat(mass[1:], 3)])
    scale = 1.0 / np.sqrt(diagonal)
    dynamic = scale[:, None] * stiffness * scale[None, :]
    squared = np.linalg.eigvalsh(0.5 * (dynamic + dynamic.T))
    return np.sqrt(np.clip(squared[:count], 0.0, None))

