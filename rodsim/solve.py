"""Static equilibria: one load case, or a path of cases solved with warm starts."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rodsim import kernels
from rodsim.rod import Loads, Rod

STATUS_NAMES = {
    kernels.STATUS_OK: "converged",
    kernels.STATUS_MAX_ITER: "Newton reached its iteration limit at the smallest load step",
    kernels.STATUS_LINE_SEARCH: "line search found no decrease at the smallest load step",
    kernels.STATUS_SINGULAR: "singular tangent (a fold or bifurcation point)",
    kernels.STATUS_NO_STRETCH: "tension beyond what the stretch law can balance",
    kernels.STATUS_NOT_FINITE: "non-finite residual",
}


@dataclass(frozen=True)
class SolverSettings:
    """Newton and continuation controls.

    Parameters
    ----------
    relative_tolerance : float
        Converged when the max-norm of the torque balance is below this times the torque scale
        of the problem (bending stiffness / length + load moments), dimensionless.
    max_iterations : int
        Newton iterations per load step before the step is halved.
    max_rotation_step : float
        Largest rotation of one element in one Newton step, rad.
    min_load_step : float
        Smallest fraction of a load increment before a case is declared failed.
    """

    relative_tolerance: float = 1e-10
    max_iterations: int = 30
    max_rotation_step: float = 0.5
    min_load_step: float = 1.0 / 4096.0


@dataclass(frozen=True, eq=False)
class Equilibrium:
    """A static state of a rod: node positions (n+1, 3) m, directors (n, 3, 3), and how the
    solver got there (``residual`` is the torque balance max-norm, N m)."""

    positions: np.ndarray
    directors: np.ndarray
    converged: bool
    status: str
    iterations: int
    load_steps: int
    residual: float

    @property
    def tip(self) -> np.ndarray:
        """Tip position, m."""
        return self.positions[-1]


@dataclass(frozen=True, eq=False)
class PathResult:
    """Equilibria along a path of load cases; arrays indexed by case, in the caller's order."""

    positions: np.ndarray  # (m, n+1, 3), NaN where not converged
    converged: np.ndarray  # (m,) bool
    status: np.ndarray  # (m,) int, see STATUS_NAMES
    iterations: np.ndarray  # (m,) Newton iterations summed over load steps
    load_steps: np.ndarray  # (m,)
    residual: np.ndarray  # (m,) N m
    final_directors: np.ndarray  # (n, 3, 3) directors of the last converged case


def _basis(rod: Rod, base: Loads, units: Sequence[Loads]):
    parts = [ld.arrays(rod) for ld in (base, *units)]
    return tuple(np.ascontiguousarray(np.array([p[k] for p in parts])) for k in range(4))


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
    base: Loads,
    units: Sequence[Loads],
    values: np.ndarray,
    settings: SolverSettings | None = None,
    initial: Equilibrium | None = None,
    initial_values: np.ndarray | None = None,
) -> PathResult:
    """Solve the load cases ``base + sum_k values[c, k] * units[k]`` in the order given.

    Each case starts from the previous converged one (warm start) and, if Newton fails from
    there, continues the load in halved steps. Order the cases so that neighbours are close,
    e.g. with :func:`snake_order` for a grid.

    Parameters
    ----------
    rod : Rod
    base : Loads
        Loads present in every case (e.g. gravity).
    units : sequence of Loads
        Loads per unit of each swept parameter (e.g. a 1 N tip force, a 1 N chamber force).
    values : array (m, len(units))
        Parameter values of each case.
    settings : SolverSettings, optional
    initial, initial_values : optional
        An equilibrium to start from and the parameter values it belongs to (the base load
        included as value 1). By default the path starts at the straight, unloaded rod.

    Returns
    -------
    PathResult

    Examples
    --------
    >>> from rodsim import Module, Rod, Section
    >>> rod = Rod((Module(1.0, 20, Section.isotropic(1.0, 1.0, 1e6, 1e6, 1.0)),))
    >>> tip_down = Loads(tip_force=np.array([0.0, 0.0, -1.0]))
    >>> result = solve_path(rod, Loads(), [tip_down], np.array([[1.0], [2.0]]))
    >>> bool(result.converged.all()), np.round(result.positions[:, -1, 2], 6).tolist()
    (True, [-1.000001, -1.000002])
    """
    settings = settings or SolverSettings()
    values = np.atleast_2d(np.asarray(values, dtype=float))
    if values.shape[1] != len(units):
        raise ValueError(f"values has {values.shape[1]} columns for {len(units)} unit loads")
    basis = _basis(rod, base, units)
    params = np.column_stack([np.ones(len(values)), values])
    if initial is None:
        directors = rod.initial_directors()
        p_start = np.zeros(params.shape[1])
    else:
        directors = initial.directors.copy()
        p_start = np.asarray(initial_values, dtype=float)
    tolerance = settings.relative_tolerance * _torque_scale(
        rod, basis, np.vstack([params, p_start])
    )
    controls = (
        tolerance,
        settings.max_iterations,
        settings.max_rotation_step,
        settings.min_load_step,
    )
    positions, status, iterations, residual, steps = kernels.solve_cases(
        rod.kernel_data, basis, directors, p_start, params, rod.base_position, controls
    )
    return PathResult(
        positions=positions,
        converged=status == kernels.STATUS_OK,
        status=status,
        iterations=iterations,
        load_steps=steps,
        residual=residual,
        final_directors=directors,
    )


def solve(
    rod: Rod,
    loads: Loads,
    settings: SolverSettings | None = None,
    initial: tuple[Equilibrium, Loads] | None = None,
) -> Equilibrium:
    """Static equilibrium of ``rod`` under ``loads``.

    Starts from the straight rod (or from ``initial = (equilibrium, its loads)``) and
    continues the load from there, so large deflections stay on the physical branch.

    Examples
    --------
    >>> from rodsim import Module, Rod, Section
    >>> rod = Rod((Module(1.0, 40, Section.isotropic(1.0, 1.0, 1e9, 1e9, 1.0)),))
    >>> eq = solve(rod, Loads(tip_moment=np.array([0.0, -np.pi / 2, 0.0])))
    >>> eq.converged, np.round(eq.tip, 4).tolist()   # quarter circle of radius 2/pi
    (True, [0.6366, 0.0, -0.6366])
    """
    if initial is None:
        result = solve_path(rod, Loads(), [loads], np.ones((1, 1)), settings)
    else:
        start, start_loads = initial
        result = solve_path(
            rod,
            Loads(),
            [start_loads, loads],
            np.array([[0.0, 1.0]]),
            settings,
            initial=start,
            initial_values=np.array([0.0, 1.0, 0.0]),
        )
    code = int(result.status[0])
    return Equilibrium(
        positions=result.positions[0],
        directors=result.final_directors,
        converged=bool(result.converged[0]),
        status=STATUS_NAMES[code],
        iterations=int(result.iterations[0]),
        load_steps=int(result.load_steps[0]),
        residual=float(result.residual[0]),
    )


def snake_order(shape: tuple[int, int]) -> np.ndarray:
    """Flat indices of a 2D grid in boustrophedon order: each case is a neighbour of the last.

    Examples
    --------
    >>> snake_order((2, 3)).tolist()
    [0, 1, 2, 5, 4, 3]
    """
    rows, cols = shape
    index = np.arange(rows * cols).reshape(rows, cols)
    index[1::2] = index[1::2, ::-1]
    return index.ravel()


def tangent_stiffness(rod: Rod, loads: Loads, equilibrium: Equilibrium) -> np.ndarray:
    """Tangent stiffness at ``equilibrium``: minus the Jacobian of the torque balance in the
    rotations of the free elements, dense (3 nb, 3 nb), N m/rad.

    The positions are eliminated exactly (dead loads), so the equilibrium of the whole rod is
    stable when every eigenvalue has a positive real part; an eigenvalue crossing zero marks
    buckling or a fold. Exact for the ``linear`` law, forward differences for ``pyelastica``.

    Examples
    --------
    >>> from rodsim import Module, Rod, Section, solve
    >>> rod = Rod((Module(1.0, 20, Section.isotropic(1.0, 1.0, 1e9, 1e9, 1.0)),))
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
