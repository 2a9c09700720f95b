"""The one result type of the static solvers, and how a solver builds it.

Free of compiled code: a result can be handled without loading numba.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from rodsim.status import CriticalKind, Status

#: The fields of :class:`Solution` every solver kernel returns first, in this order (the last
#: one unscaled: the lowest eigenvalue in N, the margin times :attr:`rodsim.Rod.bending_scale`).
_KERNEL_FIELDS = (
    "positions",
    "directors",
    "status",
    "iterations",
    "residual",
    "load_steps",
    "unstable_modes",
    "stability_margin",
)


@dataclass(frozen=True, eq=False)
class Solution:
    """Static equilibria of a rod: the one result type of the rod solver.

    A path of ``m`` load cases has a leading case axis on every field; a single solve
    (:func:`rodsim.solve`) has none. ``solution[k]`` is the single case ``k`` of a path.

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
        :class:`rodsim.CriticalKind` codes: 0 none, 1 bifurcation (stability lost on a branch
        that goes on), 2 limit point (the branch folds back; the rod snaps).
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
        return Solution(*(getattr(self, f.name)[index] for f in fields(self)))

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


def from_kernel(
    values: np.ndarray,
    cases: tuple,
    bending_scale: float,
    critical_values: np.ndarray | None = None,
    critical_kind: np.ndarray | None = None,
) -> Solution:
    """The :class:`Solution` of a solver kernel's output.

    Parameters
    ----------
    values : ndarray (..., k)
        Load-family parameters of the cases.
    cases : tuple
        What every solver kernel returns first, per case: ``(positions, directors, status,
        iterations, residual, load_steps, unstable_modes, lowest)``, ``lowest`` the lowest
        eigenvalue of the tangent in N (margin times ``bending_scale``); arrays with a case
        axis, or scalars for a single case.
    bending_scale : float
        :attr:`rodsim.Rod.bending_scale`, N: the unit of the stability margin.
    critical_values, critical_kind : ndarray, optional
        Critical points located on the way to each case; by default none.

    Examples
    --------
    >>> one = from_kernel(np.array([1.0]), (np.zeros((3, 3)), np.zeros((2, 3, 3)), 0, 4, 1e-12,
    ...                                     1, 0, 2.0), bending_scale=4.0)
    >>> one.converged, float(one.stability_margin), int(one.critical_kind)
    (True, 0.5, 0)
    """
    positions, directors, status, iterations, residual, load_steps, unstable, lowest = cases
    if critical_values is None:
        critical_values = np.full(np.shape(values), np.nan)
    if critical_kind is None:
        critical_kind = np.full(np.shape(status), CriticalKind.NONE, dtype=np.int8)
    return Solution(
        values=values,
        positions=positions,
        directors=directors,
        status=_typed(status, np.int8),
        iterations=_typed(iterations, np.int32),
        load_steps=_typed(load_steps, np.int32),
        residual=_typed(residual, np.float64),
        unstable_modes=_typed(unstable, np.int32),
        stability_margin=_typed(lowest, np.float64) / bending_scale,
        critical_values=critical_values,
        critical_kind=_typed(critical_kind, np.int8),
    )


def store(path: Solution, cases: tuple, first: int, count: int, bending_scale: float) -> None:
    """Write the first ``count`` cases of a kernel's output ``cases`` (as in
    :func:`from_kernel`) into cases ``first, first + 1, ...`` of ``path``.

    Examples
    --------
    >>> path = empty_path(np.zeros((3, 1)), elements=1)
    >>> cases = (np.zeros((1, 2, 3)), np.zeros((1, 1, 3, 3)), np.zeros(1, dtype=np.int32),
    ...          np.full(1, 4), np.zeros(1), np.ones(1), np.zeros(1), np.full(1, 2.0))
    >>> store(path, cases, 1, 1, bending_scale=4.0)
    >>> path.iterations.tolist(), path.stability_margin.tolist()
    ([0, 4, 0], [nan, 0.5, nan])
    """
    done = slice(first, first + count)
    for name, array in zip(_KERNEL_FIELDS, cases, strict=True):
        getattr(path, name)[done] = array[:count]
    path.stability_margin[done] /= bending_scale


def _typed(value, dtype) -> np.ndarray:
    """``value`` as an array of ``dtype`` (a numpy scalar for a single case)."""
    return np.asarray(value).astype(dtype, copy=False)[()]


def empty_path(values: np.ndarray, elements: int) -> Solution:
    """A :class:`Solution` of ``len(values)`` cases of a rod of ``elements`` elements, none
    solved yet (status 0, the rest NaN or 0): filled case by case by a path driver.

    Examples
    --------
    >>> path = empty_path(np.zeros((2, 1)), elements=3)
    >>> path.positions.shape, path.status.tolist()
    ((2, 4, 3), [0, 0])
    """
    m = len(values)
    return Solution(
        values=values,
        positions=np.full((m, elements + 1, 3), np.nan),
        directors=np.full((m, elements, 3, 3), np.nan),
        status=np.zeros(m, dtype=np.int8),
        iterations=np.zeros(m, dtype=np.int32),
        load_steps=np.zeros(m, dtype=np.int32),
        residual=np.full(m, np.inf),
        unstable_modes=np.zeros(m, dtype=np.int32),
        stability_margin=np.full(m, np.nan),
        critical_values=np.full(values.shape, np.nan),
        critical_kind=np.full(m, CriticalKind.NONE, dtype=np.int8),
    )


def start_weights(start: Solution | None, parameters: int) -> np.ndarray:
    """Weights ``(1, values...)`` of the base and unit loads at a path's start (P,), zero
    for the straight, unloaded rod (``start`` None, no base load either).

    Examples
    --------
    >>> start_weights(None, 2).tolist()
    [0.0, 0.0, 0.0]
    """
    if start is None:
        return np.zeros(parameters + 1)
    if not start.converged:
        raise ValueError("a path can only start from a converged case")
    return np.concatenate([[1.0], np.asarray(start.values, dtype=float)])
