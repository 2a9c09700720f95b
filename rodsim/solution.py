"""The one result type of the static solvers, and how a solver builds it.

Free of compiled code: a result can be handled without loading numba.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from rodsim.status import CriticalKind, StabilityTest, Status

#: The fields of :class:`Solution` every solver kernel returns first, in this order (the last
#: one unscaled: the lowest eigenvalue in N, the margin times :attr:`rodsim.Rod.bending_scale`);
#: the shooting kernel adds :data:`_CERTIFICATE_FIELDS`.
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
_CERTIFICATE_FIELDS = ("stability_test", "conjugate_margin")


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
        Node positions, m; NaN where the case did not converge. Solved with ``tip_only``
        (:func:`rodsim.solve_path`): the tip alone, (..., 1, 3).
    directors : ndarray (..., n, 3, 3)
        Element directors (rows d1, d2, d3); NaN where the case did not converge. With
        ``tip_only``: none, (..., 0, 3, 3).
    status : ndarray (...) of int8
        :class:`rodsim.Status` codes.
    iterations, load_steps : ndarray (...) of int32
        Newton iterations (summed over load steps) and load steps used.
    residual : ndarray (...)
        Max-norm of the torque balance at the end, N m.
    unstable_modes : ndarray (...) of int32
        Unstable modes (0: stable; -1: not checked): negative eigenvalues of the tangent
        stiffness, all six strain modes, or the conjugate points along the rod.
    stability_margin : ndarray (...)
        Lowest eigenvalue of the discrete tangent ``K v = lambda M v`` (``M``: element
        lengths) in units of ``EI / L^2`` (largest bending stiffness, total length): pi^2 / 4
        for bending of an unloaded cantilever, lowered one for one by an axial compression
        ``P L^2 / EI``; negative when unstable, NaN where not converged or where the
        conjugate-point test certified the state without the tangent.
    stability_test : ndarray (...) of int8
        :class:`rodsim.StabilityTest` codes: which test decided ``unstable_modes``.
    conjugate_margin : ndarray (...)
        The conjugate-point test's margin, the least ``det T`` along the rod (dimensionless:
        1 unloaded, 0 at a critical load, negative past one); NaN where it did not run.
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
    stability_test: np.ndarray
    conjugate_margin: np.ndarray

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

    def tips_only(self) -> Solution:
        """This solution with the tip alone for positions (..., 1, 3) and no directors, as a
        path solved with ``tip_only`` holds it (copies: the full arrays can be let go)."""
        return replace(self, positions=self.positions[..., -1:, :].copy(),
                       directors=self.directors[..., :0, :, :].copy())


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
        eigenvalue of the tangent in N (margin times ``bending_scale``), and from the shooting
        kernel ``(stability_test, conjugate_margin)`` after them (else the tangent tested
        every converged case it checked); arrays with a case axis, or scalars for a single
        case.
    bending_scale : float
        :attr:`rodsim.Rod.bending_scale`, N: the unit of the stability margin.
    critical_values, critical_kind : ndarray, optional
        Critical points located on the way to each case; by default none.

    Examples
    --------
    >>> one = from_kernel(np.array([1.0]), (np.zeros((3, 3)), np.zeros((2, 3, 3)), 0, 4, 1e-12,
    ...                                     1, 0, 2.0), bending_scale=4.0)
    >>> one.converged, float(one.stability_margin), int(one.critical_kind), int(one.stability_test)
    (True, 0.5, 0, 2)
    """
    positions, directors, status, iterations, residual, load_steps, unstable, lowest = cases[:8]
    tested, conjugate = cases[8:] if len(cases) > 8 else _tangent_tested(status, unstable)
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
        stability_test=_typed(tested, np.int8),
        conjugate_margin=_typed(conjugate, np.float64),
    )


def _tangent_tested(status, unstable) -> tuple[np.ndarray, np.ndarray]:
    """``(stability_test, conjugate_margin)`` of a kernel that tests with the tangent alone:
    the tangent where a converged case was checked (``unstable >= 0``)."""
    checked = (np.asarray(status) == Status.CONVERGED) & (np.asarray(unstable) >= 0)
    tested = np.where(checked, StabilityTest.DISCRETE_TANGENT, StabilityTest.NONE)
    return tested, np.full(np.shape(status), np.nan)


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
    if len(cases) == len(_KERNEL_FIELDS):
        cases = (*cases, *_tangent_tested(cases[2], cases[6]))
    for name, array in zip(_KERNEL_FIELDS + _CERTIFICATE_FIELDS, cases, strict=True):
        getattr(path, name)[done] = array[:count]
    path.stability_margin[done] /= bending_scale


def _typed(value, dtype) -> np.ndarray:
    """``value`` as an array of ``dtype`` (a numpy scalar for a single case)."""
    return np.asarray(value).astype(dtype, copy=False)[()]


def empty_path(values: np.ndarray, elements: int, *, tip_only: bool = False) -> Solution:
    """A :class:`Solution` of ``len(values)`` cases of a rod of ``elements`` elements, none
    solved yet (status 0, the rest NaN or 0): filled case by case by a path driver
    (``tip_only``: positions of the tip alone, no directors).

    Examples
    --------
    >>> path = empty_path(np.zeros((2, 1)), elements=3)
    >>> path.positions.shape, path.status.tolist()
    ((2, 4, 3), [0, 0])
    """
    m = len(values)
    return Solution(
        values=values,
        positions=np.full((m, 1 if tip_only else elements + 1, 3), np.nan),
        directors=np.full((m, 0 if tip_only else elements, 3, 3), np.nan),
        status=np.zeros(m, dtype=np.int8),
        iterations=np.zeros(m, dtype=np.int32),
        load_steps=np.zeros(m, dtype=np.int32),
        residual=np.full(m, np.inf),
        unstable_modes=np.zeros(m, dtype=np.int32),
        stability_margin=np.full(m, np.nan),
        critical_values=np.full(values.shape, np.nan),
        critical_kind=np.full(m, CriticalKind.NONE, dtype=np.int8),
        stability_test=np.zeros(m, dtype=np.int8),
        conjugate_margin=np.full(m, np.nan),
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
