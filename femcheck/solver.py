"""Sparse direct solvers and a load-stepping Newton method with line search.

The Newton method works on any system exposing ``evaluate(x, lam, want_tangent)`` that returns
``(R, K, min_J, ref)``: the residual [N], the tangent (fixed-pattern CSR), the smallest det F, and
the norm of the external load at ``lam`` that the relative tolerance is measured against.
"""

from __future__ import annotations

import contextlib
import ctypes
import enum
import functools
import logging
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

_log = logging.getLogger(__name__)

__all__ = [
    "NewtonProgress",
    "PardisoSolver",
    "SolverSettings",
    "Status",
    "SuperLUSolver",
    "make_linear_solver",
    "nested_dissection_order",
    "newton_path",
    "pardiso_available",
]


class Status(enum.IntEnum):
    """How a load path ended: the one status vocabulary of femcheck.

    ``CONVERGED`` is the only success. A path that stops short ends with
    ``LOAD_STEP_TOO_SMALL`` or ``MAX_LOAD_STEPS``; the other members name why a single load step
    failed (the detail text of a result says which one forced the cut-backs).

    Examples
    --------
    >>> Status.CONVERGED.message
    'converged'
    >>> Status(2).name, bool(Status.CONVERGED), bool(Status.MAX_LOAD_STEPS)
    ('MAX_LOAD_STEPS', False, True)
    """

    CONVERGED = 0
    LOAD_STEP_TOO_SMALL = 1
    MAX_LOAD_STEPS = 2
    MAX_ITERATIONS = 3
    INVERTED_ELEMENT = 4
    LINE_SEARCH_FAILED = 5
    LINEAR_SOLVE_FAILED = 6

    @property
    def message(self) -> str:
        """One line saying what the status means."""
        return _MESSAGES[self]


_MESSAGES = {
    Status.CONVERGED: "converged",
    Status.LOAD_STEP_TOO_SMALL: "load step cut below the minimum without converging",
    Status.MAX_LOAD_STEPS: "too many load steps without reaching full load",
    Status.MAX_ITERATIONS: "no convergence within the maximum Newton iterations",
    Status.INVERTED_ELEMENT: "an element inverted (det F <= 0) in the predicted state",
    Status.LINE_SEARCH_FAILED: "line search failed (det F <= 0 or no residual decrease)",
    Status.LINEAR_SOLVE_FAILED: "linear solve failed (singular tangent)",
}


class LinearSolver(Protocol):
    """A direct solver for a sequence of matrices sharing one sparsity pattern."""

    name: str

    def solve(self, A: sp.csr_matrix, b: np.ndarray) -> np.ndarray:  # pragma: no cover
        """Solve ``A x = b``."""
        ...


@functools.cache
def _mkl_library() -> str | None:
    """Path of MKL's runtime library as pypardiso finds it, or None without pypardiso / MKL.

    pypardiso searches the whole environment for it on every new solver (over a second on a
    full venv); after the first search its documented ``PYPARDISO_MKL_RT`` variable is set to
    the result (unless the user set it), so later solvers load it directly.
    """
    try:
        import pypardiso

        path = pypardiso.PyPardisoSolver().libmkl._name
    except (ImportError, OSError):
        return None
    os.environ.setdefault("PYPARDISO_MKL_RT", path)
    return path


class _PardisoFixedPattern:
    """One PARDISO instance whose analysis (ordering) runs once per sparsity pattern.

    For a symmetric matrix type (``mtype`` 2 or -2) PARDISO reads the upper triangle only: the
    entries of the pattern on and above the diagonal are picked out once per pattern, and each
    solve copies their values into a matrix of that triangle."""

    def __init__(self, mtype: int) -> None:
        import pypardiso

        _mkl_library()
        self._solver = pypardiso.PyPardisoSolver(mtype=mtype)
        self._symmetric = mtype in (2, -2)
        self._indptr: np.ndarray | None = None
        self._nnz = -1
        self._upper: np.ndarray | None = None  # where the triangle's values sit in A.data
        self._triangle: sp.csr_matrix | None = None

    def _matrix(self, A: sp.csr_matrix) -> sp.csr_matrix:
        if not self._symmetric:
            return A
        if self._upper is None:
            rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))
            self._upper = np.flatnonzero(A.indices >= rows)
            counts = np.bincount(rows[self._upper], minlength=A.shape[0])
            indptr = np.concatenate(([0], np.cumsum(counts)))
            self._triangle = sp.csr_matrix(
                (A.data[self._upper], A.indices[self._upper], indptr), shape=A.shape)
        self._triangle.data[:] = A.data[self._upper]
        return self._triangle

    def solve(self, A: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
        if self._indptr is None or A.nnz != self._nnz or not np.array_equal(self._indptr,
                                                                             A.indptr):
            self._solver.free_memory(everything=True)
            self._upper = None
            self._solver.set_phase(11)
            self._solver._call_pardiso(self._matrix(A), np.zeros((A.shape[0], 1)))
            self._indptr, self._nnz = A.indptr.copy(), A.nnz
        self._solver.set_phase(23)
        return self._solver._call_pardiso(self._matrix(A),
                                          np.asfortranarray(b.reshape(-1, 1)))[:, 0]

    def __del__(self) -> None:
        try:
            self._solver.free_memory(everything=True)
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass


@contextlib.contextmanager
def mkl_threads(count: int | None) -> Iterator[None]:
    """MKL (and so PARDISO) on ``count`` threads inside the block; ``None`` leaves it as it is.

    With one thread a factorisation is reproducible to the last bit, run to run and process to
    process; MKL's threaded reductions are not (two solves of one point differ by ~1e-12
    relative). On this project's 2-core machines one thread was also the faster.

    Examples
    --------
    >>> with mkl_threads(1):
    ...     pass
    """
    if count is None or not pardiso_available():
        yield
        return
    mkl = ctypes.CDLL(_mkl_library())
    before = mkl.MKL_Get_Max_Threads()
    mkl.MKL_Set_Num_Threads(ctypes.c_int(count))
    try:
        yield
    finally:
        mkl.MKL_Set_Num_Threads(ctypes.c_int(before))


class PardisoSolver:
    """MKL PARDISO (through pypardiso) with the ordering computed once per pattern.

    The femcheck tangent is symmetric: a hyperelastic body, fibres and a winding with an
    energy, and follower pressure on closed chambers (the half model's symmetry plane closes
    the cut ones), whose load stiffness is symmetric when summed over the closed surface. It
    is a saddle-point matrix (the mixed pressure block), so the symmetric indefinite mode
    (``mtype = -2``: Bunch–Kaufman pivoting with perturbation and iterative refinement, on the
    upper triangle) is tried first; it factorises ~1.5x faster than the structurally symmetric
    mode used before. When its relative residual on the whole matrix exceeds ``check`` (a
    tangent that is not symmetric after all) the system is solved again in the general
    non-symmetric mode (``mtype = 11``, with matching and scaling). The symbolic analysis runs
    on the first matrix of a pattern; later matrices of the same pattern (the femcheck
    assembly guarantees one) only pay numerical factorisation + solve (phase 23).

    Parameters
    ----------
    check : float
        Largest accepted ``||A x - b|| / ||b||`` of the fast mode [-].
    """

    name = "pardiso"

    def __init__(self, check: float = 1e-8) -> None:
        self.check = check
        self._fast = _PardisoFixedPattern(mtype=-2)
        self._general: _PardisoFixedPattern | None = None
        self.fallbacks = 0

    def solve(self, A: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
        """Solve ``A x = b`` [same units as the system].

        Parameters
        ----------
        A : scipy.sparse.csr_matrix
            Square matrix with sorted indices and the fixed pattern.
        b : numpy.ndarray
            Right-hand side.

        Returns
        -------
        numpy.ndarray
        """
        x = self._fast.solve(A, b)
        bnorm = float(np.linalg.norm(b))
        if np.all(np.isfinite(x)) and np.linalg.norm(A @ x - b) <= self.check * bnorm:
            return x
        self.fallbacks += 1
        if self._general is None:
            self._general = _PardisoFixedPattern(mtype=11)
        return self._general.solve(A, b)


class SuperLUSolver:
    """SciPy SuperLU on a nested-dissection ordering computed once per sparsity pattern.

    The portable solver: SciPy and pymetis have wheels where MKL has none (macOS on Apple
    silicon). On the first matrix of a pattern the unknowns whose rows share one pattern (the
    components of a node) are merged, METIS orders the merged graph by nested dissection and
    the permuted structure is kept; every later matrix is only permuted (a fixed map of its
    data) and factorised in that order without row interchanges (``diag_pivot_thresh = 0``,
    SuperLU still pivots off an exactly zero diagonal). A solve whose relative residual exceeds
    ``check`` is refactorised with threshold partial pivoting (counted in ``fallbacks``). On a
    platform without pymetis SuperLU's own COLAMD ordering is used (several times slower).

    Parameters
    ----------
    check : float
        Largest accepted ``||A x - b|| / ||b||`` of the unpivoted factorisation [-].

    Examples
    --------
    >>> A = sp.csr_matrix(np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]]))
    >>> x = SuperLUSolver().solve(A, np.array([1.0, 2.0, 3.0]))
    >>> bool(np.allclose(A @ x, [1.0, 2.0, 3.0]))
    True
    """

    name = "superlu"

    def __init__(self, check: float = 1e-8) -> None:
        self.check = check
        self.fallbacks = 0
        self._indptr: np.ndarray | None = None
        self._indices: np.ndarray | None = None

    def _analyse(self, A: sp.csr_matrix) -> None:
        n = A.shape[0]
        order = nested_dissection_order(A)
        self.ordering = "metis" if order is not None else "colamd"
        perm = np.arange(n) if order is None else order
        # each entry marked by its position + 1 (no zero a sparse operation might drop)
        marker = sp.csr_matrix((np.arange(1, A.nnz + 1, dtype=np.float64), A.indices,
                                A.indptr), shape=A.shape)
        permuted = marker[perm][:, perm].tocsc()
        permuted.sort_indices()
        self._map = permuted.data.astype(np.int64) - 1
        self._structure = (permuted.indices.copy(), permuted.indptr.copy())
        self._perm = perm
        self._indptr, self._indices = A.indptr.copy(), A.indices.copy()

    def solve(self, A: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
        """Solve ``A x = b`` [same units as the system].

        Parameters
        ----------
        A : scipy.sparse.csr_matrix
            Square matrix with sorted indices and the fixed pattern.
        b : numpy.ndarray
            Right-hand side.

        Returns
        -------
        numpy.ndarray
        """
        if (self._indptr is None or A.nnz != self._indices.size
                or not np.array_equal(self._indptr, A.indptr)
                or not np.array_equal(self._indices, A.indices)):
            self._analyse(A)
        permuted = sp.csc_matrix((A.data[self._map], *self._structure), shape=A.shape)
        colperm = "NATURAL" if self.ordering == "metis" else "COLAMD"
        bp = b[self._perm]
        y = spla.splu(permuted, permc_spec=colperm, diag_pivot_thresh=0.0).solve(bp)
        if not (np.all(np.isfinite(y))
                and np.linalg.norm(permuted @ y - bp) <= self.check * np.linalg.norm(bp)):
            self.fallbacks += 1
            y = spla.splu(permuted, permc_spec=colperm, diag_pivot_thresh=1.0).solve(bp)
        x = np.empty_like(y)
        x[self._perm] = y
        return x


def nested_dissection_order(A: sp.csr_matrix) -> np.ndarray | None:
    """A fill-reducing symmetric ordering of ``A``'s pattern: METIS nested dissection.

    Unknowns whose rows have the same pattern (the three displacement components of a P2 node
    and a vertex's pressure) are merged first, so METIS orders nodes, not unknowns.

    Parameters
    ----------
    A : scipy.sparse.csr_matrix
        Square, structurally symmetric, sorted indices.

    Returns
    -------
    numpy.ndarray or None
        ``perm`` with ``A[perm][:, perm]`` the reordered matrix; None without pymetis.

    Examples
    --------
    >>> A = sp.csr_matrix(sp.diags([1.0, 4.0, 1.0], [-1, 0, 1], shape=(6, 6)))
    >>> sorted(nested_dissection_order(A).tolist())
    [0, 1, 2, 3, 4, 5]
    """
    try:
        import pymetis
    except ImportError:
        return None
    n = A.shape[0]
    rows = np.repeat(np.arange(n), np.diff(A.indptr))
    counts = np.diff(A.indptr).astype(np.int64)
    cols = A.indices.astype(np.int64)
    signature = np.column_stack([
        counts, np.bincount(rows, cols, minlength=n).astype(np.int64),
        np.bincount(rows, (cols * cols) % 1_000_003, minlength=n).astype(np.int64),
        A.indices[A.indptr[:-1]], A.indices[A.indptr[1:] - 1]])
    _, group = np.unique(signature, axis=0, return_inverse=True)
    group = group.ravel()
    n_groups = int(group.max()) + 1
    merge = sp.csr_matrix((np.ones(n), (np.arange(n), group)), shape=(n, n_groups))
    pattern = sp.csr_matrix((np.ones(A.nnz), A.indices, A.indptr), shape=A.shape)
    graph = (merge.T @ pattern @ merge).tocsr()
    graph.setdiag(0.0)
    graph.eliminate_zeros()
    graph.sort_indices()
    if graph.nnz == 0:
        return np.argsort(group, kind="stable")
    order, _ = pymetis.nested_dissection(
        pymetis.CSRAdjacency(graph.indptr.astype(np.int32), graph.indices.astype(np.int32)))
    rank = np.empty(n_groups, dtype=np.int64)
    rank[np.asarray(order)] = np.arange(n_groups)
    return np.lexsort((np.arange(n), rank[group]))


def pardiso_available() -> bool:
    """Whether MKL PARDISO (pypardiso and its MKL library) can be loaded here.

    Examples
    --------
    >>> isinstance(pardiso_available(), bool)
    True
    """
    return _mkl_library() is not None


def make_linear_solver(name: str) -> LinearSolver:
    """Linear solver by name: ``"auto"``, ``"pardiso"`` or ``"superlu"``.

    ``"auto"`` is PARDISO where MKL can be loaded (the fast path) and the portable
    :class:`SuperLUSolver` elsewhere; the returned solver's ``name`` says which.

    Parameters
    ----------
    name : {"auto", "pardiso", "superlu"}
        Which solver.

    Returns
    -------
    LinearSolver

    Examples
    --------
    >>> make_linear_solver("superlu").name
    'superlu'
    >>> make_linear_solver("auto").name in ("pardiso", "superlu")
    True

    Raises
    ------
    ValueError
        Unknown name.
    """
    if name == "auto":
        name = "pardiso" if pardiso_available() else "superlu"
    if name == "pardiso":
        return PardisoSolver()
    if name == "superlu":
        return SuperLUSolver()
    raise ValueError(f"linear solver {name!r}: use 'auto', 'pardiso' or 'superlu'")


@dataclass(frozen=True, kw_only=True)
class SolverSettings:
    """Tolerances and step control of :func:`newton_path` (the names of rodsim's settings).

    Attributes
    ----------
    relative_tolerance : float
        Converged when ``||R|| <= max(relative_tolerance * ||f_ext||, absolute_tolerance)`` [-].
    absolute_tolerance : float
        Absolute residual floor [N] (decides points without load).
    max_iterations : int
        Newton iterations per load step before the step is cut back.
    initial_load_step, min_load_step, max_load_step : float
        Load-fraction increments [-]: the first, the smallest before giving up, the largest.
    load_step_growth, load_step_cut : float
        Factor on the increment after an easy step and after a failed one [-].
    easy_iterations : int
        A step converging in at most this many iterations lets the next one grow.
    line_search_halvings : int
        Backtracking halvings before the iteration is declared failed.
    max_load_steps : int
        Attempted load steps (accepted + rejected) before giving up.

    Examples
    --------
    >>> SolverSettings(min_load_step=0.05).relative_tolerance
    1e-08
    """

    relative_tolerance: float = 1e-8
    absolute_tolerance: float = 1e-9
    max_iterations: int = 20
    initial_load_step: float = 1.0
    min_load_step: float = 1.0 / 512.0
    max_load_step: float = 1.0
    load_step_growth: float = 1.5
    load_step_cut: float = 0.5
    easy_iterations: int = 6
    line_search_halvings: int = 6
    max_load_steps: int = 200


@dataclass
class _PathOutcome:
    """Internal record of :func:`newton_path`, turned into a ``PointResult`` by ``solve_point``.

    ``x`` is the last converged state, ``load_fraction`` the largest converged load fraction,
    ``status`` and ``detail`` say how the path ended; counts and times [s] follow.
    """

    x: np.ndarray
    load_fraction: float = 0.0
    status: Status = Status.CONVERGED
    detail: str = ""
    newton_iterations: int = 0
    load_steps: int = 0
    rejected_steps: int = 0
    residual_norm: float = float("nan")
    assembly_time: float = 0.0
    solve_time: float = 0.0
    assemblies: int = 0
    solves: int = 0
    history: list = field(default_factory=list)


@dataclass(frozen=True)
class NewtonProgress:
    """Where a load path is, passed to a progress callback after every Newton iteration.

    Attributes
    ----------
    load_fraction : float
        Last converged load fraction [-].
    target : float
        Load fraction of the step being solved [-].
    newton_iterations : int
        Linear solves so far along the path.
    residual_norm, initial_residual_norm, tolerance : float
        ||R|| now, at the start of the step, and the convergence tolerance [N].

    Examples
    --------
    >>> p = NewtonProgress(0.0, 1.0, 3, 1e-6, 1.0, 1e-8)
    >>> round(p.fraction_done, 3)   # 6 of 8 decades of the residual
    0.75
    """

    load_fraction: float
    target: float
    newton_iterations: int
    residual_norm: float
    initial_residual_norm: float
    tolerance: float

    @property
    def fraction_done(self) -> float:
        """Estimated fraction of the whole path done [-]: the converged load plus the step's
        share of residual decades already gained."""
        span = np.log(self.initial_residual_norm / self.tolerance)
        gained = np.log(self.initial_residual_norm / max(self.residual_norm, self.tolerance))
        step = float(np.clip(gained / span, 0.0, 1.0)) if span > 0 else 1.0
        return self.load_fraction + step * (self.target - self.load_fraction)


ProgressCallback = Callable[[NewtonProgress], None]


class _Timed:
    def __init__(self, system, solver: LinearSolver, out: _PathOutcome,
                 progress: ProgressCallback | None = None) -> None:
        self.system, self.solver, self.out = system, solver, out
        self.progress = progress
        self.lam = 0.0

    def report(self, target: float, rnorm: float, r0: float, tol: float) -> None:
        if self.progress is not None:
            self.progress(NewtonProgress(self.lam, target, self.out.newton_iterations, rnorm,
                                         r0, tol))

    def evaluate(self, x, lam, want_tangent=True):
        t0 = time.perf_counter()
        res = self.system.evaluate(x, lam, want_tangent)
        self.out.assembly_time += time.perf_counter() - t0
        self.out.assemblies += 1
        return res

    def solve(self, K, b):
        t0 = time.perf_counter()
        dx = self.solver.solve(K, b)
        self.out.solve_time += time.perf_counter() - t0
        self.out.solves += 1
        self.out.newton_iterations += 1
        return dx


def _newton_step(ts: _Timed, x0: np.ndarray, lam: float, opts: SolverSettings):
    """Newton iterations at fixed load. Returns (x, iterations, rnorm, status)."""
    x = x0.copy()
    R, K, min_j, ref = ts.evaluate(x, lam)
    if not min_j > 0.0:
        return x, 0, np.inf, Status.INVERTED_ELEMENT
    rnorm = float(np.linalg.norm(R))
    r0 = rnorm
    for it in range(opts.max_iterations + 1):
        tol = max(opts.relative_tolerance * ref, opts.absolute_tolerance)
        ts.report(lam, rnorm, r0, tol)
        if rnorm <= tol:
            return x, it, rnorm, Status.CONVERGED
        if it == opts.max_iterations:
            break
        dx = ts.solve(K, -R)
        if not np.all(np.isfinite(dx)):
            return x, it, rnorm, Status.LINEAR_SOLVE_FAILED
        alpha = 1.0
        slope = abs(float(dx @ R))
        for halving in range(opts.line_search_halvings + 1):
            xt = x + alpha * dx
            # the full step comes with its tangent (usually accepted); shorter trials are
            # residual-only, the tangent assembled once one is accepted
            Rt, Kt, min_j, ref_t = ts.evaluate(xt, lam, want_tangent=halving == 0)
            rt = float(np.linalg.norm(Rt))
            if min_j > 0.0 and np.isfinite(rt) and (
                rt <= (1.0 - 1e-4 * alpha) * rnorm or abs(float(dx @ Rt)) <= 0.5 * slope
            ):
                break
            alpha *= 0.5
        else:
            return x, it + 1, rnorm, Status.LINE_SEARCH_FAILED
        if halving:
            Rt, Kt, min_j, ref_t = ts.evaluate(xt, lam)
        x, R, K, ref, rnorm = xt, Rt, Kt, ref_t, rt
    return x, opts.max_iterations, rnorm, Status.MAX_ITERATIONS


def newton_path(system, x0: np.ndarray, solver: LinearSolver, *,
                settings: SolverSettings | None = None,
                progress: ProgressCallback | None = None) -> _PathOutcome:
    """Follow the load fraction from 0 to 1 with adaptive steps.

    Each step starts from a secant predictor (or the last state if that inverts an element).
    Each Newton update is backtracked (halving) until it keeps every det F > 0 and either
    decreases the residual norm or halves the residual's projection on the update
    (``|dx · R(x + a dx)| <= |dx · R(x)| / 2``, a Matthies–Strang type test that admits the
    residual growth of large rotations). A step whose iterations fail (no convergence, J <= 0,
    line search exhausted) is rejected and retried with a smaller increment; easy steps let the
    increment grow.

    Parameters
    ----------
    system : object
        Provides ``evaluate(x, lam, want_tangent) -> (R, K, min_J, ref)``; ``lam = 0`` must be
        the state ``x0`` is in equilibrium with (up to the tolerance).
    x0 : numpy.ndarray
        Starting state.
    solver : LinearSolver
        Direct solver.
    settings : SolverSettings, optional
        Default: ``SolverSettings()``.
    progress : callable, optional
        Called with a :class:`NewtonProgress` after every Newton iteration (e.g. to draw a
        progress line); it must not change the solve.

    Returns
    -------
    _PathOutcome
        Internal record (``status`` is :attr:`Status.CONVERGED` only at full load).
    """
    opts = settings or SolverSettings()
    out = _PathOutcome(x=x0.copy())
    ts = _Timed(system, solver, out, progress)
    lam, dlam = 0.0, min(opts.initial_load_step, opts.max_load_step)
    x_prev, dlam_prev = None, None
    attempts = 0
    status, detail = Status.CONVERGED, ""
    while lam < 1.0:
        if attempts >= opts.max_load_steps:
            status = Status.MAX_LOAD_STEPS
            detail = f"{attempts} load steps attempted; last failure: {detail or 'none'}"
            break
        attempts += 1
        dlam = min(dlam, 1.0 - lam)
        target = 1.0 if 1.0 - (lam + dlam) < 1e-12 else lam + dlam
        x_start = out.x
        if x_prev is not None:
            x_start = out.x + (dlam / dlam_prev) * (out.x - x_prev)
        x_new, its, rnorm, why = _newton_step(ts, x_start, target, opts)
        if why and x_prev is not None and its == 0:
            x_new, its, rnorm, why = _newton_step(ts, out.x, target, opts)
        _log.info("load %.4f: %s after %d iterations, residual %.3e N", target,
                  why.message, its, rnorm)
        if why:
            out.rejected_steps += 1
            detail = f"at load fraction {target:.4g}: {why.message}"
            dlam *= opts.load_step_cut
            if dlam < opts.min_load_step:
                status = Status.LOAD_STEP_TOO_SMALL
                detail += f"; step {dlam:.3g} below the minimum {opts.min_load_step:.3g}"
                break
            continue
        detail = ""
        x_prev, dlam_prev = out.x, target - lam
        out.x, lam = x_new, target
        ts.lam = lam
        out.load_fraction = lam
        out.residual_norm = rnorm
        out.load_steps += 1
        out.history.append((lam, its, rnorm))
        if its <= opts.easy_iterations:
            dlam = min(dlam_prev * opts.load_step_growth, opts.max_load_step)
        else:
            dlam = dlam_prev
    out.status = Status.CONVERGED if lam >= 1.0 else status
    out.detail = "" if lam >= 1.0 else detail
    return out
