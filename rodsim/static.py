"""Static equilibria: one load case, or a path of cases solved with warm starts.

This module only chooses the solver (:attr:`rodsim.SolverSettings.method`; shooting is for the
``linear`` law only): :mod:`rodsim.shooting` or :mod:`rodsim.discrete`. :func:`snake_order`
sits here beside :func:`solve_path`, whose cases it orders.
"""

from __future__ import annotations

import numpy as np

from rodsim.discrete import solve_path_discrete
from rodsim.loads import LoadFamily, Loads
from rodsim.rod import Rod
from rodsim.settings import SolverSettings
from rodsim.shooting import ShootingSolver, solve_path_shooting
from rodsim.solution import Solution


def solve_path(
    rod: Rod,
    family: LoadFamily,
    values: np.ndarray,
    *,
    settings: SolverSettings | None = None,
    start: Solution | None = None,
    tip_only: bool = False,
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
    tip_only : bool
        Keep each case's tip alone (positions (m, 1, 3), no directors): a study of where the
        tip goes, in a fraction of the memory and, by shooting, without computing the shapes.
        Every other field is the same, bit for bit.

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
    if settings.shoots(rod.constitutive):
        return solve_path_shooting(
            rod, family, values, settings=settings, start=start, tip_only=tip_only
        )
    path = solve_path_discrete(rod, family, values, settings=settings, start=start)
    return path.tips_only() if tip_only else path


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
    tip_only: bool = False,
) -> list[Solution]:
    """Several independent paths of one rod and load family, :func:`solve_path` each
    (``paths[k]`` from ``starts[k]``, None: the unloaded rod; ``tip_only`` as there), with the
    solver set up once.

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
    if settings.shoots(rod.constitutive):
        solver = ShootingSolver(rod, family, settings)
        return [
            solve_path_shooting(
                rod, family, v, settings=settings, start=s, solver=solver, tip_only=tip_only
            )
            for v, s in zip(paths, starts, strict=True)
        ]
    return [
        solve_path(rod, family, v, settings=settings, start=s, tip_only=tip_only)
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
