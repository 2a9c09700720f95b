"""Exact sensitivities of a converged static state to any numeric parameter of the robot.

The discrete equilibrium is the torque balance ``R(Q, p) = 0`` of :func:`rodsim.kernels.
torque_residual` in the rotations ``Q`` of the free elements (positions eliminated exactly),
where ``p`` is whatever the caller's ``build(p) -> (Rod, Loads)`` makes of it: stiffnesses,
module lengths, chamber offsets, section dimensions, loads, chamber forces. By the implicit
function theorem ``dQ/dp = -J^-1 dR/dp`` with ``J = dR/dQ`` the solver's own tangent (block
tridiagonal, solved by its block Thomas sweep), as rotation increments of each element about
its own material axes (the parametrisation of the Newton update, :func:`rodsim.kernels.
rotate_elements`). Any quantity ``f(Q, p)`` then has the total derivative ``df/dp_j = d/dt
f(Q turned by t dQ/dp_j, p + t e_j)`` at ``t = 0``.

Every derivative of a function of a fixed state is taken by central differences in ``p`` (and
along ``dQ/dp_j``) of that function alone, never of a solve. This is accurate because those
functions are smooth in ``p`` and cheap: the residual is linear in the bending stiffnesses,
in the chamber forces and in the rest curvature, linear in the compliances ``1 / kGA``,
``1 / EA``, and at most quadratic in the forces (the shear couple ``l w x QN`` with ``w``
linear in ``N``), so a central difference is exact up to round-off there; in lengths, offsets
and stiffnesses entering as ``1 / K`` it is smooth with a truncation error ``(h / p)^2 / 6
~ 2e-13`` relative for the default step ``h_j = 1e-6 |p_j|``. The round-off of
a difference is ``eps |terms| / (2 h)``: the torque terms are of the order of the torque scale
``T`` and ``dR/dp_j ~ T / p_j``, so ``~ 1e-10`` relative. The same holds for the tip and
markers (positions of size ``L``): a parameter's effect ``p_j dx/dp_j`` is good to about
``eps L / (2e-6) ~ 2e-11 m`` absolute, or 2e-9 relative where it is 1 cm; for the margin, a low
eigenvalue of a matrix of norm ``|A| ~ 4 n^2`` (margin units), to ``eps |A| / 2e-6 ~ 1e-6``
absolute (1e-7 measured). A larger ``relative_step`` lowers that floor at the cost of a
truncation error ``~ (h / p)^2`` times the state's nonlinearity (``3e3 (h / p)^2`` for the
margin of the random robots of the tests). The tangent's own accuracy adds nothing for the
``linear`` law (``J`` is exact); for ``pyelastica`` its forward differences (1e-8 relative)
leave 3e-7 in the sensitivities, amplified by the tangent's conditioning.

The stability margin (:attr:`rodsim.Solution.stability_margin`) is the lowest eigenvalue of
``K v = lambda M v`` over ``EI / L^2``, with ``K`` the symmetric part of ``-J`` and ``M`` the
free elements' lengths. Scaled, ``A = M^-1/2 K M^-1/2 L^2 / EI`` is an ordinary symmetric
matrix whose lowest eigenvalue is the margin, so for a simple eigenvalue with unit eigenvector
``v``, ``d margin / dp_j = v^T (dA/dp_j) v``, ``dA/dp_j`` the total derivative of ``A`` along
``(dQ/dp_j, e_j)`` by central differences (this includes the change of ``M`` and of ``EI /
L^2`` with lengths and stiffnesses). The tangent is symmetric at an equilibrium up to the
discretisation: the torque balance is the energy's gradient in the rotations to second order in
the joint rotations (PyElastica's couple ``A(kappa x m D)``), so the antisymmetric part of
``K`` is O(h^2) in a twisted 3D state (2e-4 relative on the default module at 20 elements,
zero to O(h^3) in a plane). rodsim defines the margin by the symmetric part, so ``v^T dA v``
is the exact derivative of what it reports; the non-symmetric tangent's lowest eigenvalue (for
which left and right eigenvectors would be needed) differs from it by the square of the
asymmetry (1e-9 there), and so does its derivative.

A repeated lowest eigenvalue (the two bending modes of a straight rod of symmetric section,
e.g. the three-chamber module at Fc = 0) is not differentiable in general: a perturbation
splits the cluster. Its one-sided derivatives are the extreme eigenvalues of ``V^T (dA/dp_j)
V`` over an orthonormal basis ``V`` of the cluster (the standard result for a repeated
eigenvalue): the lowest for increasing ``p_j`` (:attr:`Sensitivities.d_margin`), the largest
for decreasing ``p_j`` (:attr:`Sensitivities.d_margin_left`). They agree where the margin is
differentiable.

Shooting solutions
------------------
With the settings of the shooting solver (the default, as for :func:`rodsim.solve`), the
equilibrium linearised is the shooting solver's own, the continuum rod by RK4 (fourth order):
its state is the clamp moment ``x``, its equations the tip moment's misfit ``r(x, p) = 0`` of
one RK4 pass (:func:`rodsim._shooting_kernels.shoot`). ``dr/dx`` is taken by central
differences of passes too: the variational equations the solver integrates beside a pass take
``dR = R [dtheta]`` of the exact flow, which the RK4 stages' ``R`` satisfy only to O(h^4), so
they are the RK4 map's derivative only to that order (3e-5 of a sensitivity at 20 steps:
enough for Newton, not here). So ``dx/dp = -(dr/dx)^-1 dr/dp``, ``dr/dp`` by central
differences of a pass at fixed ``x``, and the shape
(positions at the nodes, directors at the element midpoints: the solver's dense output) moves
along ``(dx/dp_j, e_j)`` as above. A pass is a smooth function of ``x`` and ``p`` (its step
grid is fixed while the module lengths change by ``h``), with the same truncation and
round-off as the discrete residual. The state is first polished to the shooting residual's
tolerance from the clamp moment of the solution's shape (one compiled kernel,
:func:`rodsim._sensitivity_kernels.equilibrium`, for this and for a path's compiled tips).
A case the shooting solver handed to the discrete one (an unstable case, one past a critical
point, or where its Newton failed) is a discrete equilibrium, recognised by its shape, O(h^2)
from the shooting equilibrium's: the discrete rod is linearised there, as it was solved.
(Its discrete torque balance would not tell: where the two rods agree, a uniformly curved
module, it holds at a shooting state too, while their sensitivities still differ by O(h^2).)
The margin is the discrete tangent's at the shooting state, as the shooting solver reports
it: ``dA/dp_j`` along the moved state.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields, replace

import numpy as np
from scipy.linalg import eig_banded

from rodsim import kernels
from rodsim._sensitivity_kernels import (
    CASE_OK,
    CASE_SINGULAR,
    STATE_STEP,
    equilibrium,
    tip_sensitivities,
)
from rodsim._shooting_kernels import buffers, combine_loads, dense_output, shoot
from rodsim.loads import LoadFamily, Loads
from rodsim.markers import marker_positions
from rodsim.rod import Rod
from rodsim.settings import SolverSettings
from rodsim.shooting import ShootingSolver
from rodsim.solution import Solution

__all__ = ["Sensitivities", "SingularTangent", "sensitivities"]

#: What the caller's ``build`` does: the robot and its loads (one case, or a family whose
#: cases the solution's values pick) at a parameter vector.
Build = Callable[[np.ndarray], tuple[Rod, Loads | LoadFamily]]
#: Lowest eigenpairs computed first, among which the lowest cluster is looked for.
PROBE = 4
#: A solution of the shooting solver whose shape is further than this many relative
#: tolerances (of the rod's length) from the shooting equilibrium next to it was solved by the
#: discrete solver (handed over): the discrete equilibrium is linearised.
HANDED_OVER = 100.0
#: Half-bandwidth of a block-tridiagonal matrix of 3x3 blocks.
BANDWIDTH = 5


class SingularTangent(ValueError):
    """The state's tangent is singular (a critical point): it has no sensitivities."""


@dataclass(frozen=True, eq=False)
class Sensitivities:
    """Derivatives of a converged static state with respect to ``k`` parameters.

    For a path of ``m`` cases every field after ``steps`` has a leading case axis (``margin``
    and ``multiplicity`` are then arrays (m,)).

    Attributes
    ----------
    parameters : ndarray (k,)
        Where the derivatives are taken (the caller's units).
    steps : ndarray (k,)
        Central-difference step of each parameter (its units).
    tip : ndarray (3,)
        Tip position, m (the solution's).
    d_tip : ndarray (3, k)
        ``d tip / dp_j``, m per unit of ``p_j``.
    d_rotations : ndarray (nb, 3, k)
        ``dQ / dp_j`` of the free elements, rad per unit of ``p_j``: a rotation of each element
        about its own material axes (d1, d2, d3), as the Newton update turns them.
    markers : ndarray (m, 3)
        Marker positions, m (m = 0 without markers).
    d_markers : ndarray (m, 3, k)
        ``d marker / dp_j``, m per unit of ``p_j``.
    margin : float
        Stability margin (lowest eigenvalue of the tangent, EI / L^2 units), computed here
        from the tangent at the state (exactly, not by inverse iteration); NaN if not asked.
    d_margin : ndarray (k,)
        ``d margin / dp_j`` for increasing ``p_j`` (per unit of ``p_j``); NaN if not asked for.
    d_margin_left : ndarray (k,)
        The same for decreasing ``p_j``: equal to ``d_margin`` unless the lowest eigenvalue is
        repeated (see :mod:`rodsim.sensitivity`).
    multiplicity : int
        Number of eigenvalues in the lowest cluster (1: simple; 0: margin not asked for).
    """

    parameters: np.ndarray
    steps: np.ndarray
    tip: np.ndarray
    d_tip: np.ndarray
    d_rotations: np.ndarray
    markers: np.ndarray
    d_markers: np.ndarray
    margin: float
    d_margin: np.ndarray
    d_margin_left: np.ndarray
    multiplicity: int


@dataclass(frozen=True, eq=False)
class _Discrete:
    """The discrete problem at one parameter vector: the rod and its loads as the kernels
    take them."""

    rod: Rod
    load_data: tuple

    def residual(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Torque balance (nb, 3), N m, and the stretch vectors (n, 3) of the state ``Q``."""
        rod = self.rod
        w = np.empty((rod.elements, 3))
        out = np.empty((rod.free_elements, 3))
        if not kernels.torque_residual(rod.kernel_data, self.load_data, Q, w, out):
            raise ValueError("the stretch law has no solution at this state (pyelastica law)")
        return out, w

    def jacobian(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The solver's block-tridiagonal ``dR/dQ`` at ``Q``: ``(lower, diag, upper)``."""
        residual, w = self.residual(Q)
        rod = self.rod
        if rod.constitutive == "linear":
            return kernels.jacobian_linear(rod.kernel_data, self.load_data, Q, w, rod.free_elements)
        return kernels.jacobian_blocks(rod.kernel_data, self.load_data, Q, residual)

    def positions(self, Q: np.ndarray) -> np.ndarray:
        """Node positions (n+1, 3), m, of the state ``Q`` (the discrete rod's formula)."""
        _, w = self.residual(Q)
        return kernels.node_positions(Q, w, self.rod.rest_lengths, self.rod.base_position)

    def scaled_tangent(self, Q: np.ndarray) -> np.ndarray:
        """``M^-1/2 K M^-1/2 / (EI / L^2)``, dense (3 nb, 3 nb): its lowest eigenvalue is the
        stability margin of :mod:`rodsim.stability` (``K`` the symmetric part of ``-J``)."""
        lower, diag, upper = self.jacobian(Q)
        nb = diag.shape[0]
        dense = np.zeros((nb, 3, nb, 3))
        rows = np.arange(nb)
        dense[rows, :, rows, :] = -diag
        dense[rows[1:], :, rows[:-1], :] = -lower[1:]
        dense[rows[:-1], :, rows[1:], :] = -upper[:-1]
        dense = dense.reshape(3 * nb, 3 * nb)
        root = np.repeat(self.rod.rest_lengths[self.rod.elements - nb :], 3) ** -0.5
        symmetric = 0.5 * (dense + dense.T) * root[:, None] * root[None, :]
        return symmetric / self.rod.bending_scale

    def linearise(self, solution: Solution) -> _DiscreteState:
        """The equilibrium of ``solution`` on this problem, with its tangent."""
        Q = _directors(solution)
        return _DiscreteState(Q, self.jacobian(Q))


@dataclass(frozen=True, eq=False)
class _DiscreteState:
    """A discrete equilibrium: the directors ``Q`` and the tangent's blocks there."""

    Q: np.ndarray
    blocks: tuple

    @property
    def directors(self) -> np.ndarray:
        return self.Q

    def moved(self, sides: tuple[_Discrete, _Discrete], h: float) -> tuple:
        """``(dQ/dp_j (nb, 3), the shapes (positions, directors) at p +- h e_j along the
        equilibrium)`` from the problems ``sides`` at ``p +- h e_j``."""
        # dR/dp at fixed Q, then the IFT: the state moves by dQ = -J^-1 dR/dp
        d_residual = (sides[0].residual(self.Q)[0] - sides[1].residual(self.Q)[0]) / (2 * h)
        dq = -_solve_tangent(self.blocks, d_residual)
        states = [_turned(self.Q, sign * h * dq) for sign in (1, -1)]
        return dq, [(side.positions(Q), Q) for side, Q in zip(sides, states, strict=True)]


@dataclass(frozen=True, eq=False)
class _Model:
    """The robot and its load family at one parameter vector, set up once for all the cases
    of a solution: the discrete loads of the family, and the shooting solver's continuum rod
    where the settings take the rod there (``solver`` None: the discrete rod); ``single``:
    ``build`` gave one case's loads (its family of one unit at the value 1)."""

    rod: Rod
    basis: tuple
    solver: ShootingSolver | None
    single: bool

    @classmethod
    def at(cls, build: Build, p: np.ndarray, elements: int, settings: SolverSettings) -> _Model:
        rod, loads = build(p)
        if rod.elements != elements:
            raise ValueError(
                f"build(p) made a rod of {rod.elements} elements at p = {p}; the solution has "
                f"{elements}: the element count must not depend on the parameters"
            )
        single = not isinstance(loads, LoadFamily)
        family = LoadFamily((loads,)) if single else loads
        shooting = settings.shoots(rod.constitutive)
        solver = ShootingSolver(rod, family, settings) if shooting else None
        return cls(rod, family.basis(rod), solver, single)

    def discrete(self) -> _Model:
        """The same model on the discrete rod."""
        return replace(self, solver=None)

    def case(self, values: np.ndarray) -> _Discrete | _Continuum:
        """The problem of the case at the family's ``values`` (k,)."""
        params = np.concatenate([[1.0], values])
        if self.solver is None:
            return _Discrete(self.rod, kernels.loads_at(params, self.basis))
        solver = self.solver
        work = buffers(len(solver.lengths), solver.grid[0].shape[0])
        combine_loads(solver.cbasis, params, solver.lengths, work[0])
        return _Continuum(self, work, values, solver.controls(params)[0])


@dataclass(frozen=True, eq=False)
class _Continuum:
    """The shooting solver's problem of one case of a ``model``: the work arrays of a pass
    with the case's loads in them (see :mod:`rodsim._shooting_kernels`), the case's family
    values and its Newton tolerance (N m)."""

    model: _Model
    work: tuple
    values: np.ndarray
    tolerance: float

    @property
    def solver(self) -> ShootingSolver:
        return self.model.solver

    @property
    def rod(self) -> Rod:
        return self.model.rod

    def scaled_tangent(self, Q: np.ndarray) -> np.ndarray:
        """The discrete rod's scaled tangent at the directors ``Q`` (:class:`_Discrete`)."""
        return self.model.discrete().case(self.values).scaled_tangent(Q)

    def residual(self, x: np.ndarray) -> np.ndarray:
        """The tip moment's misfit ``m(L) - M_tip`` (3,), N m, of one RK4 pass from the clamp
        moment ``x``."""
        loads, work, Y = self.work
        residual = np.empty(3)
        if not shoot(x.copy(), False, self.solver.grid, self.solver.rod_c, loads, work, Y,
                     residual, work[7]):
            raise ValueError("the shooting pass is not finite at this state")
        return residual

    def shape(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(positions (n+1, 3), directors (n, 3, 3))`` from the clamp moment ``x``: the
        solver's dense output."""
        self.residual(x)
        loads, _, Y = self.work
        solver = self.solver
        positions = np.empty((self.rod.elements + 1, 3))
        directors = np.empty((self.rod.elements, 3, 3))
        dense_output(solver.grid, solver.rod_c, loads, Y, solver.node_s, solver.mid_s,
                     positions, directors)
        return positions, directors

    def linearise(self, solution: Solution) -> _ContinuumState | None:
        """The shooting equilibrium of ``solution`` with ``dr/dx`` there
        (:func:`rodsim._sensitivity_kernels.equilibrium`: the kernel the compiled tips use).
        None where ``solution`` is not it: its shape more than :data:`HANDED_OVER`
        tolerances (relative, of the rod's length) from that equilibrium's (a case the
        shooting solver handed to the discrete one is O(h^2) off, 3e-4 L on the random robots
        of the tests; its own states are within 1e-11 L at the default tolerance 1e-10), or
        Newton does not converge from it."""
        solver, (loads, work, Y) = self.solver, self.work
        x, J = np.empty(3), np.empty((3, 3))
        shape = np.empty((self.rod.elements + 1, 3))
        directors = np.empty((self.rod.elements, 3, 3))
        status = equilibrium(
            solver.grid, solver.rod_c, loads, solver.lengths, solver.node_s, solver.mid_s,
            np.ascontiguousarray(solution.positions, dtype=float), self.tolerance,
            solver.settings.max_iterations, STATE_STEP * solver.torque_base,
            _gap_limit(self.model), work, Y, x, shape, directors, J)
        if status == CASE_SINGULAR:
            raise SingularTangent("the shooting Jacobian is singular here (a conjugate point "
                                  "at the tip): no sensitivities")
        return _ContinuumState(self, x, J, directors) if status == CASE_OK else None


@dataclass(frozen=True, eq=False)
class _ContinuumState:
    """A shooting equilibrium: the clamp moment ``x`` (lab, N m), ``dr/dx`` there and the
    directors of its dense output."""

    problem: _Continuum
    x: np.ndarray
    jacobian: np.ndarray
    directors: np.ndarray

    def moved(self, sides: tuple[_Continuum, _Continuum], h: float) -> tuple:
        """``(the element rotations' derivative (nb, 3), the shapes at p +- h e_j along the
        equilibrium)``, as :meth:`_DiscreteState.moved`."""
        d_residual = (sides[0].residual(self.x) - sides[1].residual(self.x)) / (2 * h)
        dx = -np.linalg.solve(self.jacobian, d_residual)
        shapes = [sides[0].shape(self.x + h * dx), sides[1].shape(self.x - h * dx)]
        # the directors' change as a turn about the material axes: dQ = -[delta] Q
        nb = self.problem.rod.free_elements
        turn = -np.einsum("iab,icb->iac", shapes[0][1] - shapes[1][1], self.directors) / (2 * h)
        turn = turn[len(turn) - nb :]
        delta = 0.5 * np.stack(
            [turn[:, 2, 1] - turn[:, 1, 2], turn[:, 0, 2] - turn[:, 2, 0],
             turn[:, 1, 0] - turn[:, 0, 1]], axis=-1)
        return delta, shapes


def _gap_limit(model: _Model) -> float:
    """How far (m) a shooting solution's shape may be from the shooting equilibrium next to
    it and still be it (:data:`HANDED_OVER` relative tolerances of the rod's length)."""
    return HANDED_OVER * model.solver.settings.relative_tolerance * model.rod.length


def _turned(Q: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """``Q`` with its free elements turned by ``delta`` (nb, 3), rad."""
    out = np.empty_like(Q)
    kernels.rotate_elements(Q, np.ascontiguousarray(delta), out)
    return out


def _solve_tangent(blocks: tuple, rhs: np.ndarray) -> np.ndarray:
    """``J^-1 rhs`` for one right-hand side (nb, 3) by the solver's block Thomas sweep."""
    out = np.empty_like(rhs)
    if not kernels.solve_block_tridiagonal(*blocks, np.ascontiguousarray(rhs), out):
        raise SingularTangent("the tangent is singular here (a critical point): no sensitivities")
    return out


def _lowest_cluster(matrix: np.ndarray, tolerance: float) -> tuple[float, np.ndarray]:
    """Lowest eigenvalue of a symmetric block-tridiagonal ``matrix`` (3x3 blocks) and an
    orthonormal basis (columns) of the eigenvectors of every eigenvalue within ``tolerance
    max(1, |lowest|)`` of it.

    The lowest :data:`PROBE` eigenpairs by the banded solver (a dense one is ~20 times
    slower, and far more on a machine whose BLAS threads contend); all of them only when the
    cluster fills the probe (a rod's symmetries repeat an eigenvalue twice, not four times).
    """
    size = matrix.shape[0]
    band = np.zeros((BANDWIDTH + 1, size))
    for offset in range(BANDWIDTH + 1):
        band[BANDWIDTH - offset, offset:] = np.diagonal(matrix, offset)
    values, vectors = eig_banded(band, select="i", select_range=(0, min(PROBE, size) - 1))
    cluster = values <= values[0] + tolerance * max(1.0, abs(values[0]))
    if cluster.all() and size > PROBE:
        values, vectors = np.linalg.eigh(matrix)
        cluster = values <= values[0] + tolerance * max(1.0, abs(values[0]))
    return float(values[0]), vectors[:, cluster]


def _directors(solution: Solution) -> np.ndarray:
    """The directors of a single case, contiguous."""
    return np.ascontiguousarray(solution.directors, dtype=float)


def _as_path(solution: Solution) -> Solution:
    """``solution`` as a path (a single case: a path of one), checked: every case converged,
    with its shape."""
    path = solution if np.ndim(solution.status) else Solution(
        *(np.asarray(getattr(solution, f.name))[None] for f in fields(Solution)))
    if len(path) == 0 or not np.all(path.converged):
        raise ValueError("sensitivities need converged solutions")
    if path.directors.shape[1] == 0:
        raise ValueError("sensitivities need the solution's directors (not tip_only)")
    return path


@dataclass(frozen=True, eq=False)
class _Linearisation:
    """A converged state and what its derivatives need: the equilibrium linearised, the
    markers, and the margin with its lowest cluster (``(margin, basis)``; basis None: not
    asked)."""

    solution: Solution
    state: _DiscreteState | _ContinuumState
    arcs: np.ndarray
    offsets: np.ndarray
    margin: tuple[float, np.ndarray | None]

    @classmethod
    def of(
        cls,
        here: _Discrete | _Continuum,
        state: _DiscreteState | _ContinuumState,
        solution: Solution,
        arcs: np.ndarray | None,
        offsets: np.ndarray | None,
        cluster_tolerance: float | None,
    ) -> _Linearisation:
        """The linearisation of ``solution`` at its equilibrium ``state`` on the problem
        ``here``; the margin's cluster only with a ``cluster_tolerance``."""
        arcs = np.zeros(0) if arcs is None else np.asarray(arcs, dtype=float).reshape(-1)
        offsets = np.zeros((arcs.size, 3)) if offsets is None else np.asarray(offsets, float)
        if cluster_tolerance is None:
            margin = (np.nan, None)
        else:
            margin = _lowest_cluster(here.scaled_tangent(state.directors), cluster_tolerance)
        return cls(solution, state, arcs, offsets.reshape(-1, 3), margin)

    def markers(self, rod: Rod, solution: Solution) -> np.ndarray:
        """The markers' positions (m, 3) in ``solution`` on ``rod``, m."""
        if self.arcs.size == 0:
            return np.zeros((0, 3))
        return marker_positions(rod, solution, self.arcs, self.offsets)

    def column(self, sides: tuple, h: float) -> tuple[np.ndarray, ...]:
        """The derivatives in one parameter from the problems at ``p +- h e_j``: the element
        rotations' (nb, 3), the tip's (3,), the markers' (m, 3) and the margin's ``(right,
        left)``."""
        d_rotations, shapes = self.state.moved(sides, h)
        moved = [
            self.markers(side.rod, replace(self.solution, positions=x, directors=Q))
            for side, (x, Q) in zip(sides, shapes, strict=True)
        ]
        d_margin = np.full(2, np.nan)
        cluster = self.margin[1]
        if cluster is not None:
            d_matrix = (sides[0].scaled_tangent(shapes[0][1])
                        - sides[1].scaled_tangent(shapes[1][1]))
            projected = np.linalg.eigvalsh(cluster.T @ (d_matrix / (2 * h)) @ cluster)
            d_margin[:] = projected[0], projected[-1]
        return (
            d_rotations,
            (shapes[0][0][-1] - shapes[1][0][-1]) / (2 * h),
            (moved[0] - moved[1]) / (2 * h),
            d_margin,
        )


def sensitivities(
    build: Build,
    parameters: np.ndarray,
    solution: Solution,
    *,
    marker_arc_lengths: np.ndarray | None = None,
    marker_offsets: np.ndarray | None = None,
    margin: bool = True,
    tip_only: bool = False,
    settings: SolverSettings | None = None,
    typical: float | np.ndarray | None = None,
    relative_step: float = 1e-6,
    cluster_tolerance: float = 1e-6,
) -> Sensitivities:
    """Derivatives of the tip, markers and stability margin of a converged static state with
    respect to every component of ``parameters``, by the implicit function theorem on the
    equilibrium the solver of ``settings`` solves (method and accuracy:
    :mod:`rodsim.sensitivity`).

    Parameters
    ----------
    build : callable
        ``build(p) -> (Rod, Loads)``: the robot and its loads at the parameter vector ``p``
        (k,); ``p`` means whatever the caller decides. Or ``build(p) -> (Rod, LoadFamily)``:
        the cases are the family's at each case's ``values``. The element count must not
        depend on ``p``. Called once at ``p`` and twice per parameter, at ``p +- h_j e_j``,
        for all the cases.
    parameters : array (k,)
        Where ``solution`` was solved, ``build(parameters)`` being its rod and loads.
    solution : Solution
        The converged state at ``parameters`` (:func:`rodsim.solve`, either solver), or a
        path of converged cases of the family ``build`` gives (:func:`rodsim.solve_path`).
    marker_arc_lengths : array (m,), optional
        Markers' arc lengths from the clamp, m (:func:`rodsim.markers.marker_positions`),
        kept when a length changes: inside the rod at ``p +- h``.
    marker_offsets : array (m, 3), optional
        Their offsets in the section frame (d1, d2, d3), m; default on the centreline.
    margin : bool
        Also the margin's derivative (``linear`` law: ``pyelastica``'s tangent is too coarse).
    tip_only : bool
        The tip's derivatives alone (no markers, margin or rotations: ``d_rotations`` empty).
        For the shooting solver's states this runs compiled, every case in one call
        (:mod:`rodsim._sensitivity_kernels`): a sweep's cases cost about ``4 k + 10`` RK4
        passes each.
    settings : SolverSettings, optional
        The settings ``solution`` was solved with (default ``SolverSettings()``, as for
        :func:`rodsim.solve`): their solver's equilibrium is linearised, the shooting
        solver's continuum rod (at ``settings.shooting_steps``) or the discrete rod.
    typical : float or array (k,), optional
        Typical size of each parameter (its units), for the step of a parameter at or near
        zero: ``h_j = relative_step max(|p_j|, typical_j)``. By default ``|p_j|``, and 1 (of
        the parameter's unit) where ``p_j = 0``.
    relative_step : float
        Relative central-difference step (dimensionless).
    cluster_tolerance : float
        Eigenvalues within this (relative, in margin units) of the lowest form its cluster.

    Returns
    -------
    Sensitivities

    Raises
    ------
    ValueError
        An unconverged or ``tip_only`` solution, a path without its family; an element count
        that changes with ``p``; the margin asked of a ``pyelastica`` rod.
    SingularTangent
        The tangent is singular at the state (a critical point); a ValueError.

    Examples
    --------
    A horizontal cantilever, ``p = (EI [N m^2], F [N])``, a small tip force F down: the
    deflection ``F L^3 / (3 EI) + F L / kGA`` (here L = 1 m, kGA = 100 N):

    >>> from rodsim import Module, Section, frame_from_direction, solve
    >>> def build(p):
    ...     section = Section.isotropic(bending=p[0], torsion=p[0], axial=1e6, shear=100.0,
    ...                                 linear_density=1.0)
    ...     frame = frame_from_direction(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))
    ...     rod = Rod((Module(1.0, 50, section),), base_directors=frame)
    ...     return rod, Loads(tip_force=np.array([0.0, 0.0, -p[1]]))
    >>> p = np.array([2.0, 1e-3])
    >>> out = sensitivities(build, p, solve(*build(p)), margin=False)
    >>> np.round(-out.d_tip[2] / [-1e-3 / 3 / 2.0**2, 1 / 3 / 2.0 + 1 / 100.0], 4).tolist()
    [1.0, 1.0]
    """
    p = np.asarray(parameters, dtype=float).reshape(-1)
    if tip_only:
        margin, marker_arc_lengths = False, None
    path = _as_path(solution)
    size = np.where(p != 0.0, np.abs(p), 1.0) if typical is None else np.maximum(abs(p), typical)
    steps = relative_step * size
    here, sides = _models(build, p, steps, path, settings or SolverSettings(), margin)
    markers = (marker_arc_lengths, marker_offsets, cluster_tolerance if margin else None)
    found = _path_sensitivities(here, sides, p, steps, path, markers, tip_only)
    if np.ndim(solution.status):
        return found
    single = (getattr(found, f.name)[0] for f in fields(Sensitivities)[2:])
    return Sensitivities(p, steps, *(v.item() if np.ndim(v) == 0 else v for v in single))


def _path_sensitivities(here: _Model, sides: list, p: np.ndarray, steps: np.ndarray,
                        path: Solution, markers: tuple, tip_only: bool) -> Sensitivities:
    """The sensitivities of every case of ``path`` (a leading case axis on each field)."""
    if tip_only:
        d_tip, done = _compiled_tips(here, sides, steps, path)
        for i in np.flatnonzero(~done):  # the general path: cases handed to the discrete solver
            d_tip[i] = _case_sensitivities(here, sides, p, steps, path[i], *markers).d_tip
        return _tips_alone(p, steps, path, d_tip)
    cases = [_case_sensitivities(here, sides, p, steps, path[i], *markers)
             for i in range(len(path))]
    return Sensitivities(p, steps, *(
        np.stack([getattr(f, name.name) for f in cases]) for name in fields(Sensitivities)[2:]))


def _models(build: Build, p: np.ndarray, steps: np.ndarray, path: Solution,
            settings: SolverSettings, margin: bool) -> tuple[_Model, list]:
    """The models at ``p`` and at ``p +- steps_j e_j`` of the path's rod, checked."""
    elements = path.directors.shape[1]
    here = _Model.at(build, p, elements, settings)
    if here.single and len(path) > 1:
        raise ValueError("a path's sensitivities need build(p) to give its load family")
    if margin and here.rod.constitutive != "linear":
        raise ValueError("the margin's derivative needs the linear law's exact tangent")
    sides = [
        tuple(_Model.at(build, p + sign * step, elements, settings) for sign in (1, -1))
        for step in steps[:, None] * np.eye(p.size)
    ]
    return here, sides


def _tips_alone(p: np.ndarray, steps: np.ndarray, path: Solution, d_tip: np.ndarray
                ) -> Sensitivities:
    """The sensitivities of a path's tips ``d_tip`` (m, 3, k), the rest empty or NaN."""
    m, k = len(path), p.size
    none = np.full((m, k), np.nan)
    return Sensitivities(p, steps, np.asarray(path.tip, dtype=float).copy(), d_tip,
                         np.zeros((m, 0, 3, k)), np.zeros((m, 0, 3)), np.zeros((m, 0, 3, k)),
                         np.full(m, np.nan), none, none.copy(), np.zeros(m, dtype=int))


def _compiled_tips(here: _Model, sides: list[tuple[_Model, _Model]], steps: np.ndarray,
                   path: Solution) -> tuple[np.ndarray, np.ndarray]:
    """The tip sensitivities (m, 3, k) of the cases of ``path`` the shooting solver solved
    itself, by :func:`rodsim._sensitivity_kernels.tip_sensitivities`, and which cases those
    are (m,): not the ones it handed to the discrete solver, none where the models are not
    all shooting ones of one structure."""
    m, k = len(path), len(steps)
    d_tip, done = np.zeros((m, 3, k)), np.zeros(m, dtype=bool)
    models = [here, *(model for pair in sides for model in pair)]
    if any(model.solver is None for model in models) or any(
            not np.array_equal(model.solver.packed[1], here.solver.packed[1])
            or model.solver.packed[0].shape != here.solver.packed[0].shape for model in models):
        return d_tip, done
    values = np.ones((m, 1)) if here.single else np.asarray(path.values, dtype=float)
    params = np.column_stack([np.ones(m), values])
    status = np.zeros(m, dtype=np.int64)
    tip_sensitivities(np.ascontiguousarray([model.solver.packed[0] for model in models]),
                      here.solver.packed[1], params,
                      np.ascontiguousarray(path.positions, dtype=float),
                      np.asarray(steps, dtype=float), _gap_limit(here), d_tip, status)
    if np.any(status == CASE_SINGULAR):
        raise SingularTangent("the shooting Jacobian is singular here (a conjugate point at "
                              "the tip): no sensitivities")
    return d_tip, status == CASE_OK


def _case_sensitivities(
    here: _Model,
    sides: list[tuple[_Model, _Model]],
    p: np.ndarray,
    steps: np.ndarray,
    case: Solution,
    arcs: np.ndarray | None,
    offsets: np.ndarray | None,
    cluster_tolerance: float | None,
) -> Sensitivities:
    """The sensitivities of one ``case`` from the models at ``p`` and at ``p +- steps_j e_j``."""
    values = np.ones(1) if here.single else np.asarray(case.values, dtype=float)
    problem = here.case(values)
    equilibrium = problem.linearise(case)
    if equilibrium is None:  # a case the shooting solver handed to the discrete one
        here, sides = here.discrete(), [(a.discrete(), b.discrete()) for a, b in sides]
        problem = here.case(values)
        equilibrium = problem.linearise(case)
    state = _Linearisation.of(problem, equilibrium, case, arcs, offsets, cluster_tolerance)
    columns = [
        state.column((plus.case(values), minus.case(values)), h)
        for (plus, minus), h in zip(sides, steps, strict=True)
    ]
    d_rotations, d_tip, d_markers, d_margin = (
        np.stack(c, axis=-1) for c in zip(*columns, strict=True)
    )
    return Sensitivities(
        parameters=p,
        steps=steps,
        tip=np.asarray(case.tip, dtype=float).copy(),
        d_tip=d_tip,
        d_rotations=d_rotations,
        markers=state.markers(here.rod, case),
        d_markers=d_markers,
        margin=state.margin[0],
        d_margin=d_margin[0],
        d_margin_left=d_margin[1],
        multiplicity=0 if state.margin[1] is None else state.margin[1].shape[1],
    )
