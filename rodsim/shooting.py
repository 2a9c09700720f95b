"""A fourth-order static solver for the ``linear`` law: shooting with RK4 on the continuum rod.

The continuum equations with dead loads reduce to three unknowns, the clamp moment, and three
residuals, the tip moment's misfit; each residual is one RK4 pass over the rod, its Jacobian
comes from the variational equations (the method and its compiled kernels:
:mod:`rodsim._shooting_kernels`). This module sets a solve up (:class:`ShootingSolver`: the
continuum rod and its loads as arrays, fast single solves) and drives a path of cases
(:func:`solve_path_shooting`).

Stability (:attr:`rodsim.SolverSettings.certificate`): by default each state's conjugate
points, from the Jacobi fields of the solution integrated over its own RK4 steps (one more pass
at about the cost of a Newton iteration, :func:`rodsim._shooting_kernels.conjugate_pass`; fourth
order, tested against the Euler column's closed forms and the discrete tangent). Where that test
is not conclusive -- its margin near zero, a conjugate point found, or the rod not resolved --
the discrete tangent of :mod:`rodsim.stability` decides, evaluated at the discrete state
reconstructed from the continuum solution (directors = the frame at the element midpoints);
that state is an equilibrium of the discrete torque balance only up to its O(h^2) truncation
error, so its inertia and margin agree with the discrete solver's to O(h^2). Each case records
which test decided (:class:`rodsim.StabilityTest`). Along a path the sign of
``det dm(L)/dm(0)`` is watched as well: it changes where the tangent of the continuum problem
is singular (a conjugate point at the tip). A case that is unstable, where that sign changes,
or where Newton does not converge from the prediction (a fold may lie in between, which
shooting could jump over unnoticed) is handed to the discrete path solver
(:func:`rodsim.discrete.solve_path_discrete`, started from the previous case), which locates
the critical point and follows a stable branch; shooting resumes from its result. Those cases
carry the discrete solver's second-order accuracy.
"""

from __future__ import annotations

from dataclasses import fields, replace

import numpy as np

from rodsim._shooting_kernels import (
    buffers,
    certified,
    combine_loads,
    conjugate_test,
    moment_from_positions,
    pack,
    refresh_mode,
    shoot,
    solve_cases,
    solve_one,
)
from rodsim.discrete import solve_path_discrete
from rodsim.kernels import STATUS_OK, jacobian_store, loads_at
from rodsim.loads import LoadFamily, Loads
from rodsim.path import located
from rodsim.rod import Rod
from rodsim.settings import SolverSettings
from rodsim.solution import Solution, empty_path, from_kernel, start_weights, store
from rodsim.stability import stability
from rodsim.status import CriticalKind, StabilityTest, Status

#: Newton steps in the clamp moment are capped at this many times ``max_rotation_step``
#: (rad) of rotation over the rod, ``|dm| L / EI_min``: a step cannot wind the rod round.
MAX_STEP_TURNS = 16.0


# ----------------------------------------------------------------------------------------
# the continuum rod and its loads as arrays


def continuum_data(rod: Rod) -> tuple:
    """Per module: reference length, 1/B, 1/K, linear density; ``(lengths, binv, kinv,
    density)``."""
    lengths = np.array([m.length for m in rod.modules])
    binv = np.array([1.0 / m.section.bend_twist for m in rod.modules])
    kinv = np.array([1.0 / m.section.shear_stretch for m in rod.modules])
    density = np.array([m.section.linear_density for m in rod.modules])
    return lengths, binv, kinv, density


def step_grid(rod: Rod, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RK4 step starts (S,), sizes (S,) and modules (S,): ``steps`` in all, shared among the
    modules by length (at least one each), uniform inside a module."""
    lengths = np.array([m.length for m in rod.modules])
    counts = np.maximum(1, np.round(steps * lengths / lengths.sum()).astype(int))
    starts, sizes, module = [], [], []
    s = 0.0
    for k, (length, count) in enumerate(zip(lengths, counts, strict=True)):
        edges = s + length * np.arange(count + 1) / count
        starts.extend(edges[:-1])
        sizes.extend(np.diff(edges))
        module.extend([k] * count)
        s += length
    return np.array(starts), np.array(sizes), np.array(module, dtype=np.int64)


def continuum_basis(rod: Rod, family: LoadFamily) -> tuple:
    """The continuum loads of the base and each unit, stacked (P, ...): tip force (P, 3), tip
    moment (P, 3), distributed force per module (P, M, 3) incl. self-weight, rest curvature
    ``kappa0`` (P, M, 3) and rest stretch ``sigma0`` (P, M, 3) per module (material)."""
    parts = (family.base, *family.units)
    nm = len(rod.modules)
    tip_force = np.zeros((len(parts), 3))
    tip_moment = np.zeros((len(parts), 3))
    force = np.zeros((len(parts), nm, 3))
    kappa0 = np.zeros((len(parts), nm, 3))
    sigma0 = np.zeros((len(parts), nm, 3))
    for p, ld in enumerate(parts):
        ld.arrays(rod)  # the discrete loads' own checks (chamber counts)
        tip_force[p] = ld.tip_force
        tip_moment[p] = ld.tip_moment
        for k, module in enumerate(rod.modules):
            section = module.section
            force[p, k] = section.linear_density * ld.gravity + ld.distributed_force
            if k < len(ld.chamber_forces):
                active, axial = section.actuation(ld.chamber_forces[k])
                kappa0[p, k] = active / section.bend_twist
                if rod.actuation == "moment+axial":
                    sigma0[p, k, 2] = axial / section.shear_stretch[2]
    return tuple(np.ascontiguousarray(a) for a in (tip_force, tip_moment, force, kappa0, sigma0))


def _load_scales(rod: Rod, cbasis: tuple) -> tuple[float, np.ndarray]:
    """Torque scale of the problem ``base + sum_q |p_q| c_q`` (as the discrete solver's:
    stiffness / length plus the moments of the loads), for the Newton tolerance."""
    tip_force, tip_moment, force, kappa0, _ = cbasis
    lengths = np.array([m.length for m in rod.modules])
    bend = np.array([m.section.bend_twist for m in rod.modules])
    per_part = (
        (np.abs(tip_force) + np.abs(force * lengths[None, :, None]).sum(axis=1)).max(axis=1)
        * rod.length
        + np.abs(tip_moment).max(axis=1)
        + np.abs(kappa0 * bend[None]).max(axis=(1, 2))
    )
    return float(bend.max() / rod.length), per_part


# ----------------------------------------------------------------------------------------
# the solver and the path driver


class ShootingSolver:
    """Compiled single solves of one rod and load family with preallocated buffers.

    ``solve(values)`` starts from the last converged case of this solver (warm) or, the first
    time, from the moment balance of the straight rod (cold), with load continuation from the
    unloaded rod where Newton fails. The result is a single-case :class:`rodsim.Solution`
    (stability checked with the discrete tangent when ``settings.check_stability``).

    Parameters
    ----------
    rod : Rod
        ``linear`` law only.
    family : LoadFamily
    settings : SolverSettings, optional
    steps : int, optional
        RK4 steps over the rod (default ``settings.shooting_steps``).

    Examples
    --------
    >>> from rodsim import Module, Rod, Section
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e9, shear=1e9,
    ...                             linear_density=1.0)
    >>> rod = Rod((Module(1.0, 20, section),))
    >>> solver = ShootingSolver(rod, LoadFamily((Loads(tip_moment=[0.0, -1.0, 0.0]),)))
    >>> eq = solver.solve([np.pi / 2])   # quarter circle of radius 2/pi
    >>> eq.converged, np.round(eq.tip, 6).tolist()
    (True, [0.63662, 0.0, -0.63662])
    """

    def __init__(
        self,
        rod: Rod,
        family: LoadFamily,
        settings: SolverSettings | None = None,
        steps: int | None = None,
    ):
        if rod.constitutive != "linear":
            raise ValueError("shooting solves the linear law only; use the discrete solver")
        self.rod = rod
        self.family = family
        self.settings = settings or SolverSettings()
        self.steps = int(steps or self.settings.shooting_steps)

        lengths, binv, kinv, _ = continuum_data(rod)
        self.lengths = lengths
        starts, sizes, module = step_grid(rod, self.steps)
        self.grid = (starts, sizes, module, np.cumsum(lengths))
        self.rod_c = (
            np.asarray(rod.base_position, dtype=float).copy(),
            np.ascontiguousarray(rod.base_directors.T),
            np.ascontiguousarray(binv),
            np.ascontiguousarray(kinv),
        )
        self.cbasis = continuum_basis(rod, family)
        self.node_s = np.concatenate([[0.0], np.cumsum(rod.rest_lengths)])
        self.mid_s = self.node_s[:-1] + 0.5 * rod.rest_lengths
        self.torque_base, self.torque_per_part = _load_scales(rod, self.cbasis)
        bend_min = min(float(m.section.bend_twist.min()) for m in rod.modules)
        self.max_step = MAX_STEP_TURNS * self.settings.max_rotation_step * bend_min / rod.length
        tolerance_data = np.concatenate(
            [
                [
                    self.settings.relative_tolerance,
                    self.torque_base,
                    self.max_step,
                    self.settings.min_load_step,
                ],
                self.torque_per_part,
            ]
        )
        self.packed = pack(
            self.cbasis,
            self.grid,
            self.rod_c,
            lengths,
            self.node_s,
            self.mid_s,
            tolerance_data,
            int(self.settings.max_iterations),
        )
        # clamp moment, inverse Jacobian, warm flag, parameters of the last case
        self.state = np.zeros(13 + family.parameters + 1)
        self.have_jacobian = np.zeros(1, dtype=np.int64)
        self.positions = np.empty((rod.elements + 1, 3))
        self.directors = np.empty((rod.elements, 3, 3))
        self._params = np.zeros(family.parameters + 1)
        self._no_critical = np.full(family.parameters, np.nan)
        self._basis = None
        self._stability_work = None
        self._conjugate_work = None

    def discrete_basis(self) -> tuple[np.ndarray, np.ndarray]:
        """The family's loads on the discrete rod and the free elements' lengths (for the
        stability test of each state), computed once."""
        if self._basis is None:
            nb = self.rod.free_elements
            weights = self.rod.rest_lengths[self.rod.elements - nb :].copy()
            self._basis = (self.family.basis(self.rod), weights)
        return self._basis

    @property
    def x(self) -> np.ndarray:
        """The clamp moment of the last case solved, N m (lab)."""
        return self.state[:3]

    def controls(self, params: np.ndarray) -> tuple:
        """``(tolerance, max_iterations, max_step, min_load_step)`` for cases up to
        ``params`` (P,) or (m, P) in absolute value."""
        reach = np.abs(np.atleast_2d(params)).max(axis=0)
        tolerance = self.settings.relative_tolerance * (
            self.torque_base + float(reach @ self.torque_per_part)
        )
        return (
            tolerance,
            int(self.settings.max_iterations),
            float(self.max_step),
            float(self.settings.min_load_step),
        )

    def clamp_moment(self, solution: Solution, values: np.ndarray) -> np.ndarray:
        """Clamp moment of a converged single-case ``solution`` at ``values`` (its shape's
        moment balance): how a path or solve starts from any solver's result."""
        params = np.concatenate([[1.0], np.asarray(values, dtype=float).reshape(-1)])
        nm = len(self.lengths)
        loads = (np.zeros(3), np.zeros(3), *(np.zeros((nm, 3)) for _ in range(4)))
        combine_loads(self.cbasis, params, self.lengths, loads)
        x = np.zeros(3)
        moment_from_positions(
            np.ascontiguousarray(solution.positions), self.node_s, loads, self.lengths, x
        )
        return x

    def solve(
        self, values: np.ndarray, start: Solution | None = None, *, cold: bool = False,
        certify: bool = True,
    ) -> Solution:
        """The single case at ``values`` (k,), a single-case Solution; warm from ``start`` (a
        converged single-case Solution) or the last case solved, unless ``cold``; its
        stability tested as the settings say, unless not ``certify`` (a probe whose test the
        caller makes itself)."""
        params = self._params
        params[0] = 1.0
        params[1:] = values
        state = self.state
        if start is not None:
            state[:3] = self.clamp_moment(start, start.values)
            state[12] = 1.0
            state[13] = 1.0
            state[14:] = start.values
            self.positions[:] = start.positions
            self.have_jacobian[0] = 0
        elif cold:
            state[12] = 0.0
        st, it, res, steps = solve_one(
            *self.packed, params, state, self.have_jacobian, self.positions, self.directors
        )
        # a single solve is meant to be cheap from Python: no allocation it can avoid here
        converged = st == STATUS_OK
        unstable, lowest = (-1, np.nan) if converged else (0, np.nan)
        tested, conjugate_margin = StabilityTest.NONE, np.nan
        if converged and certify and self.settings.check_stability:
            unstable, lowest, tested, conjugate_margin = self._certify(params)
        if converged:
            positions, directors = self.positions.copy(), self.directors.copy()
        else:
            positions = np.full_like(self.positions, np.nan)
            directors = np.full_like(self.directors, np.nan)
        cases = (
            positions, directors, st, it, res, steps, unstable, lowest, tested, conjugate_margin
        )
        return from_kernel(
            params[1:].copy(), cases, self.rod.bending_scale, self._no_critical.copy()
        )

    def _certify(self, params: np.ndarray) -> tuple[int, float, int, float]:
        """``(unstable_modes, lowest eigenvalue in N, stability test, conjugate margin)`` of the
        last solved state, decided as the path walk decides
        (:func:`rodsim._shooting_kernels.solve_cases`)."""
        if self.settings.certificate == "tangent":
            return (*self._lowest(params), StabilityTest.DISCRETE_TANGENT, np.nan)
        crossings, margin, change = self.conjugate_points()
        if certified(crossings, margin, change):
            return 0, np.nan, StabilityTest.CONJUGATE_POINTS, margin
        return (*self._lowest(params), StabilityTest.TANGENT_FALLBACK, margin)

    def stability(self, params: np.ndarray) -> tuple[int, float]:
        """``(unstable_modes, margin)`` of the last solved state: the discrete tangent at the
        reconstructed discrete state (see the module notes); the margin in units of EI / L^2."""
        negative, lowest = self._lowest(params)
        return negative, lowest / self.rod.bending_scale

    def conjugate_points(self) -> tuple[int, float, float]:
        """The conjugate-point test of the last case solved
        (:func:`rodsim._shooting_kernels.conjugate_pass`).

        Returns
        -------
        crossings : int
            Simple conjugate points on the rod: its unstable modes (-1: the fields are not
            finite).
        margin : float
            The least ``det T`` along the rod, dimensionless: 1 for an unloaded rod, zero at a
            critical load, negative past one.
        largest_change : float
            The largest change of an entry of ``T`` between two step nodes, relative to its
            largest entry or 1 (the test resolves the rod only when it is well below 1).
        """
        if self._conjugate_work is None:  # allocated once: single solves are called in loops
            self._conjugate_work = buffers(len(self.lengths), self.grid[0].shape[0])
        loads, work, Y = self._conjugate_work
        combine_loads(self.cbasis, self._params, self.lengths, loads)
        shoot(self.x.copy(), False, self.grid, self.rod_c, loads, work, Y, np.empty(3), work[7])
        crossings, margin, change = conjugate_test(self.grid, self.rod_c, loads, Y)
        return int(crossings), float(margin), float(change)

    def _lowest(self, params: np.ndarray) -> tuple[int, float]:
        """``(unstable_modes, lowest eigenvalue in N)`` of the last solved state."""
        if self._stability_work is None:
            nb = self.rod.free_elements
            mode = np.ones((nb, 3)) + 0.1 * np.sin(3.0 * np.arange(nb)[:, None] + np.arange(3))
            self._stability_work = (mode, jacobian_store(nb))
        basis, weights = self.discrete_basis()
        mode, store = self._stability_work
        refresh_mode(mode)
        negative, value = stability(
            self.rod.kernel_data,
            loads_at(params, basis),
            self.directors,
            weights,
            mode,
            True,
            store,
            self.rod.bending_scale,
        )
        return int(negative), float(value)

    def walk(
        self, begin: Solution | None, params: np.ndarray, controls: tuple, *, shapes: bool = True
    ) -> tuple:
        """The compiled path walk (:func:`rodsim._shooting_kernels.solve_cases`) over the
        weights ``params`` (m, P) from ``begin`` (a converged single case; None: the straight,
        unloaded rod); ``shapes`` False: the tip of each case alone. Returns the kernel's
        output: per case fields, clamp moments, the shape of the last case before the one it
        stopped at (without ``shapes``) and the index of that case (m when it went through)."""
        rod = self.rod
        if begin is None:
            x_start = np.zeros(3)
            shape_start = rod.reference_positions.copy()
        else:
            x_start = self.clamp_moment(begin, begin.values)
            shape_start = np.ascontiguousarray(begin.positions, dtype=float).copy()
        basis, weights = self.discrete_basis()
        return solve_cases(
            self.cbasis,
            self.grid,
            self.rod_c,
            self.lengths,
            x_start,
            start_weights(begin, self.family.parameters),
            shape_start,
            params,
            controls,
            self.node_s,
            self.mid_s,
            bool(self.settings.check_stability),
            self.settings.certificate == "conjugate",
            shapes,
            rod.kernel_data,
            basis,
            weights,
            rod.bending_scale,
        )


def solve_path_shooting(
    rod: Rod,
    family: LoadFamily,
    values: np.ndarray,
    *,
    settings: SolverSettings | None = None,
    start: Solution | None = None,
    steps: int | None = None,
    solver: ShootingSolver | None = None,
    tip_only: bool = False,
) -> Solution:
    """:func:`rodsim.solve_path` by shooting (RK4, fourth order) for the ``linear`` law.

    Same arguments and the same :class:`rodsim.Solution`: positions at the rod's nodes,
    directors at its element midpoints (the continuum solution there), stability certified as
    :attr:`rodsim.SolverSettings.certificate` says. A case that is unstable, where Newton does
    not converge from the prediction, or where the sign of the shooting Jacobian changes (a
    critical point in between) is handed to the discrete path solver
    (:func:`rodsim.discrete.solve_path_discrete`, from the previous case: it locates critical
    points and follows a stable branch), and shooting resumes from its result; those cases
    have the discrete solver's (second-order) accuracy. ``solver``, a :class:`ShootingSolver`
    of this rod and family, saves its set-up when many paths are solved
    (:func:`rodsim.solve_paths`). ``tip_only``: positions hold the tip alone (m, 1, 3) and
    directors nothing (m, 0, 3, 3); the rest is the same, bit for bit.

    Examples
    --------
    >>> from rodsim import Module, Rod, Section
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e6, shear=1e6,
    ...                             linear_density=1.0)
    >>> rod = Rod((Module(1.0, 20, section),))
    >>> tip_down = LoadFamily((Loads(tip_force=np.array([0.0, 0.0, -1.0])),))
    >>> result = solve_path_shooting(rod, tip_down, np.array([[1.0], [2.0]]))
    >>> result.converged.tolist(), np.round(result.tip[:, 2], 6).tolist()
    ([True, True], [-1.000001, -1.000002])
    """
    solver = solver or ShootingSolver(rod, family, settings, steps)
    values = family.path_values(values)
    k = family.parameters
    params = np.column_stack([np.ones(len(values)), values])
    reach = params if start is None else np.vstack([params, start_weights(start, k)])
    controls = solver.controls(reach)
    m = len(values)
    result = None  # allocated when a case leaves shooting (else the kernel's arrays serve)
    begin = start  # the state the next stretch of shooting starts from (None: unloaded)
    conjugate = solver.settings.certificate == "conjugate"  # bifurcations located again
    first = 0
    while first < m:
        out = solver.walk(begin, params[first:], controls, shapes=not tip_only)
        stopped = int(out[-1])
        if result is None and stopped == m:  # the whole path by shooting
            return from_kernel(values, out[:10], rod.bending_scale)
        if result is None:
            result = empty_path(values, rod.elements, tip_only=tip_only)
        store(result, out[:10], first, stopped, rod.bending_scale)
        if first + stopped >= m:
            break
        c = first + stopped
        shot = None  # case c - 1 when this walk solved it (by shooting, stable)
        if stopped > 0 and result.status[c - 1] == Status.CONVERGED:
            begin = result[c - 1]
            if tip_only:  # its shape, which the walk computed for this hand-over
                begin = replace(begin, positions=out[-2][0], directors=out[-2][1])
            shot = begin if conjugate else None
        begin = _hand_over(solver, result, c, begin)
        if shot is not None and result.critical_kind[c] == CriticalKind.BIFURCATION:
            located = _critical_by_shooting(solver, shot, result.values[c])
            if located is not None:
                result.critical_values[c] = located
        first += stopped + 1
    return result if result is not None else empty_path(values, rod.elements, tip_only=tip_only)


def _hand_over(
    solver: ShootingSolver, path: Solution, c: int, begin: Solution | None
) -> Solution | None:
    """Case ``c`` of ``path`` by the discrete path solver from ``begin`` (the last case
    solved: None, the unloaded rod), written into ``path`` (its tip alone where ``path`` holds
    no shapes). Returns the state the next stretch of shooting starts from."""
    other = solve_path_discrete(
        solver.rod, solver.family, path.values[c : c + 1], settings=solver.settings, start=begin
    )
    nodes, elements = path.positions.shape[1], path.directors.shape[1]
    for field in fields(Solution):
        value = getattr(other, field.name)[0]
        if field.name == "positions":
            value = value[len(value) - nodes :]
        elif field.name == "directors":
            value = value[:elements]
        if field.name != "values":
            getattr(path, field.name)[c] = value
    return other[0] if other.converged[0] else begin


def _critical_by_shooting(
    solver: ShootingSolver, stable: Solution, values: np.ndarray
) -> np.ndarray | None:
    """Where the branch through the stable shooting state ``stable`` loses stability on the way to
    ``values``, by bisection on the conjugate-point test of shooting solutions (each probe warm
    from the last stable one) to :data:`rodsim.path.CRITICAL_RTOL`: the critical load at the
    solver's fourth order, where the discrete solver located it at its second.

    None where the test cannot tell: the branch is not followed to ``values``, or ``det T``
    does not change sign there (a double conjugate point, of a rod with equal bending
    stiffnesses, only touches zero); the discrete solver's location then stands.
    """
    p_from = np.asarray(stable.values, dtype=float)
    delta = np.asarray(values, dtype=float) - p_from
    # each probe is solved without the settings' test: the conjugate points alone decide here
    end = solver.solve(p_from + delta, start=stable, certify=False)
    if not end.converged or solver.conjugate_points()[0] < 1:
        return None
    span = float(np.sqrt(delta @ delta))
    below = stable
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        here = p_from + mid * delta
        if located(lo, hi, span, here):
            break
        probe = solver.solve(here, start=below, certify=False)
        if not probe.converged:
            return None
        crossings, margin, _ = solver.conjugate_points()
        if crossings == 0 and margin > 0.0:
            lo, below = mid, probe
        else:
            hi = mid
    return p_from + 0.5 * (lo + hi) * delta


def shooting_solve(
    rod: Rod, loads: Loads, *, settings: SolverSettings | None = None, steps: int | None = None
) -> Solution:
    """:func:`rodsim.solve` by shooting: a single-case Solution (cold start)."""
    return solve_path_shooting(
        rod, LoadFamily((loads,)), np.ones((1, 1)), settings=settings, steps=steps
    )[0]


__all__ = [
    "ShootingSolver",
    "shooting_solve",
    "solve_path_shooting",
]
