"""The second-order discrete rod (:mod:`rodsim.kernels`): a path of load cases, and the tangent
stiffness of an equilibrium.

Every case starts from the previous converged one and is checked for stability; critical
points are located and stable branches followed (:mod:`rodsim.path`). This is the solver of
the ``pyelastica`` law, of ``method = "discrete"``, and the one the shooting solver hands
unstable cases and folds to.
"""

from __future__ import annotations

import numpy as np

from rodsim import kernels, path
from rodsim.loads import LoadFamily, Loads
from rodsim.rod import Rod
from rodsim.settings import SolverSettings
from rodsim.solution import Solution, from_kernel, start_weights


def _torque_scale(rod: Rod, basis, params: np.ndarray) -> float:
    """Torque scale of the cases ``params`` (m, P), N m: the bending stiffness over the length
    plus the largest moments of the loads (what the relative tolerance is relative to)."""
    forces, moment, kappa0, _ = basis
    reach = np.abs(params).max(axis=0) if params.size else np.zeros(len(forces))
    load_moment = sum(
        r
        * (
            np.abs(f).sum(axis=0).max() * rod.length
            + np.abs(mo).max()
            + np.abs(k * rod.bend_twist).max()
        )
        for r, f, mo, k in zip(reach, forces, moment, kappa0, strict=True)
    )
    return float(rod.bend_twist.max() / rod.length + load_moment)


def solve_path_discrete(
    rod: Rod,
    family: LoadFamily,
    values: np.ndarray,
    *,
    settings: SolverSettings,
    start: Solution | None = None,
) -> Solution:
    """:func:`rodsim.solve_path` on the discrete rod, whatever ``settings.method`` says.

    Parameters
    ----------
    rod : Rod
    family : LoadFamily
    values : array (m, k)
        Parameter values of each case (e.g. Fe in N, Fc in N), in path order.
    settings : SolverSettings
    start : Solution, optional
        A single converged case of the same family to start from (default: the straight,
        unloaded rod).

    Returns
    -------
    Solution
        With a leading case axis of length m.

    Examples
    --------
    >>> from rodsim import Module, Section
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e6, shear=1e6,
    ...                             linear_density=1.0)
    >>> rod = Rod((Module(1.0, 20, section),))
    >>> tip_down = LoadFamily((Loads(tip_force=np.array([0.0, 0.0, -1.0])),))
    >>> result = solve_path_discrete(rod, tip_down, [[1.0]], settings=SolverSettings())
    >>> bool(result.converged[0]), round(float(result.tip[0, 2]), 6)   # EA = 1e6 N
    (True, -1.000001)
    """
    values = family.path_values(values)
    basis = family.basis(rod)
    params = np.column_stack([np.ones(len(values)), values])
    p_start = start_weights(start, family.parameters)
    if start is None:
        directors = rod.initial_directors()
    else:
        directors = np.ascontiguousarray(start.directors, dtype=float).copy()
    tolerance = settings.relative_tolerance * _torque_scale(
        rod, basis, np.vstack([params, p_start])
    )
    controls = (
        tolerance,
        settings.max_iterations,
        settings.max_rotation_step,
        settings.min_load_step,
    )
    out = path.solve_cases(
        rod.kernel_data,
        basis,
        directors,
        p_start,
        params,
        rod.base_position,
        controls,
        rod.rest_lengths[rod.elements - rod.free_elements :].copy(),
        rod.bending_scale,
        settings.check_stability,
    )
    critical, kind = out[8:]
    return from_kernel(values, out[:8], rod.bending_scale, critical[:, 1:], kind)


def tangent_stiffness(rod: Rod, loads: Loads, equilibrium: Solution) -> np.ndarray:
    """Tangent stiffness at a single-case ``equilibrium`` under ``loads``: minus the Jacobian
    of the torque balance in the rotations of the free elements, dense (3 nb, 3 nb), N m/rad.

    The positions are eliminated exactly (dead loads), so the equilibrium of the whole rod is
    stable when every eigenvalue has a positive real part; an eigenvalue crossing zero marks
    buckling or a fold. Exact for the ``linear`` law, forward differences for ``pyelastica``.

    Examples
    --------
    >>> from rodsim import Module, Section, solve
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e9, shear=1e9,
    ...                             linear_density=1.0)
    >>> rod = Rod((Module(1.0, 20, section),))
    >>> eq = solve(rod, Loads())
    >>> bool(np.linalg.eigvals(tangent_stiffness(rod, Loads(), eq)).real.min() > 0)
    True
    """
    node_forces, moment, kappa0, sigma0 = loads.arrays(rod)
    load_data = (kappa0, sigma0, kernels.internal_forces(node_forces), moment)
    nb = rod.free_elements
    residual = np.empty((nb, 3))
    w = np.empty((rod.elements, 3))
    kernels.torque_residual(rod.kernel_data, load_data, equilibrium.directors, w, residual)
    if rod.constitutive == "linear":
        blocks = kernels.jacobian_linear(rod.kernel_data, load_data, equilibrium.directors, w, nb)
    else:
        blocks = kernels.jacobian_blocks(
            rod.kernel_data, load_data, equilibrium.directors, residual
        )
    lower, diag, upper = blocks
    out = np.zeros((3 * nb, 3 * nb))
    for r in range(nb):
        out[3 * r : 3 * r + 3, 3 * r : 3 * r + 3] = -diag[r]
        if r > 0:
            out[3 * r : 3 * r + 3, 3 * r - 3 : 3 * r] = -lower[r]
            out[3 * r - 3 : 3 * r, 3 * r : 3 * r + 3] = -upper[r - 1]
    return out
