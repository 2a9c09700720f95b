"""Static equilibria: one load case, or a path of cases solved with warm starts."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rodsim import kernels, path
from rodsim.loads import LoadFamily, Loads
from rodsim.rod import Rod
from rodsim.settings import SolverSettings
from rodsim.status import Status


@dataclass(frozen=True, eq=False)
class Solution:
    """Static equilibria of a rod: the one result type of the rod solver.

    A path of ``m`` load cases has a leading case axis on every field; a single solve
    (:func:`solve`) has none. ``solution[k]`` is the single case ``k`` of a path.

    Attributes
    ----------
    values : ndarray (..., k)
        Load-family parameters of each case (see :class:`rodsim.LoadFamily`).
    positions : ndarray (..., n+1, 3)
        Node positions, m; NaN where the case did not converge.
    directors : ndarray (..., n, 3, 3)
        Element directors (rows d1, d2, d3); NaN where the case did not converge.
    status : ndarray (...) of int8
        :class:`rodsim.Status` codes.
    iterations, load_steps : ndarray (...) of int32
        Newton iterations (summed over load steps) and load steps used.
    residual : ndarray (...)
        Max-norm of the torque balance at the end, N m.
    unstable_modes : ndarray (...) of int32
        Negative eigenvalues of the tangent stiffness (0: stable), all six strain modes.
    stability_margin : ndarray (...)
        Lowest eigenvalue of ``K v = lambda M v`` (``M``: element lengths) in units of
        ``EI / L^2`` (largest bending stiffness, total length): pi^2 / 4 for bending of an
        unloaded cantilever, lowered one for one by an axial compression ``P L^2 / EI``;
        negative when unstable, NaN where not converged.
    critical_values : ndarray (..., k)
        Where a critical point was crossed on the way from the previous case to this one
        (family parameters, located to 1e-6 relative), else NaN.
    critical_kind : ndarray (...) of int8
        0 none, 1 bifurcation (stability lost on a branch that goes on), 2 limit point (the
        branch folds back; the rod snaps).
    """

    values: np.ndarray
    positions: np.ndarray
    directors: np.ndarray
    status: np.ndarray
    iterations: np.ndarray
    load_steps: np.ndarray
    residual: np.ndarray
    unstable_modes: np.ndarray
    stability_margin: np.ndarray
    critical_values: np.ndarray
    critical_kind: np.ndarray

    def __len__(self) -> int:
        if self.status.ndim == 0:
            raise TypeError("a single-case solution has no length")
        return len(self.status)

    def __getitem__(self, index: int | slice) -> Solution:
        if self.status.ndim == 0:
            raise TypeError("a single-case solution cannot be indexed")
        return Solution(*(getattr(self, f)[index] for f in self.__dataclass_fields__))

    @property
    def converged(self) -> bool | np.ndarray:
        """Whether each case converged (a bool for a single case)."""
        flag = self.status == Status.CONVERGED
        return bool(flag) if flag.ndim == 0 else flag

    @property
    def stable(self) -> bool | np.ndarray:
        """Whether each case converged to a stable equilibrium (a bool for a single case)."""
        flag = (self.status == Status.CONVERGED) & (self.unstable_modes == 0)
        return bool(flag) if flag.ndim == 0 else flag

    @property
    def message(self) -> str | list[str]:
        """How each case ended, in words (:attr:`rodsim.Status.message`)."""
        if self.status.ndim == 0:
            return Status(int(self.status)).message
        return [Status(int(code)).message for code in self.status]

    @property
    def tip(self) -> np.ndarray:
        """Tip position (..., 3), m."""
        return self.positions[..., -1, :]


def _torque_scale(rod: Rod, basis, params: np.ndarray) -> float:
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


def solve_path(
    rod: Rod,
    family: LoadFamily,
    values: np.ndarray,
    *,
    settings: SolverSettings | None = None,
    start: Solution | None = None,
) -> Solution:
    """Solve the load cases ``family.at(values[c])`` in the order given.

    Each case starts from the previous converged one (warm start) and, if Newton fails from
    there, continues the load in halved steps. Order the cases so that neighbours are close,
    e.g. with :func:`snake_order` for a grid.

    Parameters
    ----------
    rod : Rod
    family : LoadFamily
        The loads as a linear family in ``k`` parameters.
    values : array (m, k)
        Parameter values of each case (e.g. Fe in N, Fc in N).
    settings : SolverSettings, optional
    start : Solution, optional
        A single converged case of the same family to start from. By default the path starts
        at the straight, unloaded rod (no base load either).

    Returns
    -------
    Solution
        With a leading case axis of length m, in the order of ``values``.

    Examples
    --------
    >>> from rodsim import Module, Rod, Section
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e6, shear=1e6,
    ...                             linear_density=1.0)
    >>> rod = Rod((Module(1.0, 20, section),))
    >>> tip_down = LoadFamily((Loads(tip_force=np.array([0.0, 0.0, -1.0])),))
    >>> result = solve_path(rod, tip_down, np.array([[1.0], [2.0]]))   # EA = 1e6 N
    >>> result.converged.tolist(), np.round(result.tip[:, 2], 6).tolist()
    ([True, True], [-1.000001, -1.000002])
    """
    settings = settings or SolverSettings()
    if settings.method == "shooting" and rod.constitutive == "linear":
        from rodsim.shooting import solve_path_shooting

        return solve_path_shooting(rod, family, values, settings=settings, start=start)
    values = np.atleast_2d(np.asarray(values, dtype=float))
    if values.shape[1] != family.parameters:
        raise ValueError(f"values has {values.shape[1]} columns for {family.parameters} loads")
    basis = family.basis(rod)
    params = np.column_stack([np.ones(len(values)), values])
    if start is None:
        directors = rod.initial_directors()
        p_start = np.zeros(params.shape[1])
    else:
        if not start.converged:
            raise ValueError("a path can only start from a converged case")
        directors = np.ascontiguousarray(start.directors, dtype=float).copy()
        p_start = np.concatenate([[1.0], np.asarray(start.values, dtype=float)])
    tolerance = settings.relative_tolerance * _torque_scale(
        rod, basis, np.vstack([params, p_start])
    )
    controls = (
        tolerance,
        settings.max_iterations,
        settings.max_rotation_step,
        settings.min_load_step,
    )
    scale = rod.bending_scale
    (
        positions,
        all_directors,
        status,
        iterations,
        residual,
        steps,
        unstable,
        lowest,
        critical,
        kind,
    ) = path.solve_cases(
        rod.kernel_data,
        basis,
        directors,
        p_start,
        params,
        rod.base_position,
        controls,
        rod.rest_lengths[rod.elements - rod.free_elements :].copy(),
        scale,
        settings.check_stability,
    )
    return Solution(
        values=values,
        positions=positions,
        directors=all_directors,
        status=status.astype(np.int8),
        iterations=iterations,
        load_steps=steps,
        residual=residual,
        unstable_modes=unstable,
        stability_margin=lowest / scale,
        critical_values=critical[:, 1:],
        critical_kind=kind,
    )


def solve(rod: Rod, loads: Loads, *, settings: SolverSettings | None = None) -> Solution:
    """Static equilibrium of ``rod`` under ``loads``, a single-case :class:`Solution`.

    Continues the load from the straight, unloaded rod, so large deflections stay on the
    branch reached by loading quasi-statically.

    Examples
    --------
    >>> from rodsim import Module, Rod, Section
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e9, shear=1e9,
    ...                             linear_density=1.0)
    >>> rod = Rod((Module(1.0, 40, section),))
    >>> eq = solve(rod, Loads(tip_moment=np.array([0.0, -np.pi / 2, 0.0])))
    >>> eq.converged, np.round(eq.tip, 4).tolist()   # quarter circle of radius 2/pi
    (True, [0.6366, 0.0, -0.6366])
    """
    return solve_path(rod, LoadFamily((loads,)), np.ones((1, 1)), settings=settings)[0]


def solve_paths(
    rod: Rod,
    family: LoadFamily,
    paths: list[np.ndarray],
    *,
    settings: SolverSettings | None = None,
    starts: list[Solution | None] | None = None,
) -> list[Solution]:
    """Several independent paths of one rod and load family, :func:`solve_path` each
    (``paths[k]`` from ``starts[k]``, None: the unloaded rod), with the solver set up once.

    The same results as separate :func:`solve_path` calls, without their per-call set-up
    (about 2 ms for the shooting solver), which dominates short paths.

    Examples
    --------
    >>> from rodsim import Module, Rod, Section
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e6, shear=1e6,
    ...                             linear_density=1.0)
    >>> rod = Rod((Module(1.0, 20, section),))
    >>> tip_down = LoadFamily((Loads(tip_force=np.array([0.0, 0.0, -1.0])),))
    >>> one, two = solve_paths(rod, tip_down, [np.array([[1.0]]), np.array([[2.0]])])
    >>> round(float(one.tip[0, 2]), 6), round(float(two.tip[0, 2]), 6)
    (-1.000001, -1.000002)
    """
    settings = settings or SolverSettings()
    starts = starts if starts is not None else [None] * len(paths)
    if settings.method == "shooting" and rod.constitutive == "linear":
        from rodsim.shooting import ShootingSolver, solve_path_shooting

        solver = ShootingSolver(rod, family, settings)
        return [
            solve_path_shooting(rod, family, v, settings=settings, start=s, solver=solver)
            for v, s in zip(paths, starts, strict=True)
        ]
    return [
        solve_path(rod, family, v, settings=settings, start=s)
        for v, s in zip(paths, starts, strict=True)
    ]


def snake_order(shape: tuple[int, ...]) -> np.ndarray:
    """Flat (C-order) indices of a grid in boustrophedon order: each case is a neighbour of
    the last (one step along one axis), in any number of dimensions.

    Examples
    --------
    >>> snake_order((2, 3)).tolist()
    [0, 1, 2, 5, 4, 3]
    >>> snake_order((2, 2, 2)).tolist()
    [0, 1, 3, 2, 6, 7, 5, 4]
    """
    if len(shape) <= 1:
        return np.arange(shape[0] if shape else 1)
    inner = snake_order(tuple(shape[1:]))
    rows = [(inner if i % 2 == 0 else inner[::-1]) + i * inner.size for i in range(shape[0])]
    return np.concatenate(rows)


def tangent_stiffness(rod: Rod, loads: Loads, equilibrium: Solution) -> np.ndarray:
    """Tangent stiffness at a single-case ``equilibrium`` under ``loads``: minus the Jacobian
    of the torque balance in the rotations of the free elements, dense (3 nb, 3 nb), N m/rad.

    The positions are eliminated exactly (dead loads), so the equilibrium of the whole rod is
    stable when every eigenvalue has a positive real part; an eigenvalue crossing zero marks
    buckling or a fold. Exact for the ``linear`` law, forward differences for ``pyelastica``.

    Examples
    --------
    >>> from rodsim import Module, Rod, Section, solve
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
