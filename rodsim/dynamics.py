"""Rod dynamics on the static solver's discrete rod: implicit midpoint and generalised-alpha on
SO(3), and PyElastica's explicit position Verlet for comparison.

The rod is the one of :mod:`rodsim.kernels` (same elements, joints, clamp and both constitutive
laws, all six strain modes): its elastic torques are the static solver's torque balance, so a
damped run comes to rest on the static solver's equilibrium (``SolverSettings(method=
"discrete")``). Inertia comes from the section (:func:`rod_inertia`). Loads may change in time
(:class:`LoadHistory`: steps and ramps of pressure, a payload added or dropped, gravity
switched on). Damping (:class:`Damping`) is Rayleigh's (mass- and stiffness-proportional) and
PyElastica's analytical linear damper.

- ``scheme="midpoint"`` (default): implicit midpoint rule, with the directors updated on SO(3)
  (Simo and Wong 1991), solved by Newton on the block-tridiagonal tangent; second order,
  unconditionally stable, no numerical damping (energy is kept to O(h^2) without drift);
  adaptive steps from a local error estimate, landing on every time where the loads jump
  or bend.
- ``scheme="generalized_alpha"``: Chung and Hulbert's generalised-alpha on the Lie group
  (Arnold and Bruls' form, Bruls and Cardona 2010), same unknowns, Newton and adaptive steps;
  second order, unconditionally stable, damps the modes far above ``1 / h`` by
  ``spectral_radius`` per step (the waves a sudden load sets off, once the steps outgrow them).
- ``scheme="verlet"``: PyElastica 1.0's position Verlet with a fixed step (stable only below
  about ``2 / omega_max``, the element-scale axial and shear waves: PyElastica uses
  ``0.01 L / n``).

The implicit schemes run in segments (:func:`integrate`): each ends on a
:class:`rodsim.checkpoint.Checkpoint` from which the run goes on bit for bit as if it had not
stopped (a caller can keep them and resume a killed run).

Details of the discrete equations: :mod:`rodsim._dynamics_kernels`; the model and its checks:
``docs/dynamics.md``.
"""

from __future__ import annotations

import time as clock
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from rodsim import _dynamics_kernels as dk
from rodsim.checkpoint import RECORDS, TANGENT_BLOCKS, Checkpoint, Segment
from rodsim.loads import LoadFamily, Loads
from rodsim.rod import Rod
from rodsim.solution import Solution

__all__ = [
    "Damping",
    "DynamicsSettings",
    "LoadHistory",
    "RodState",
    "Trajectory",
    "generalized_alpha_coefficients",
    "integrate",
    "rod_inertia",
    "simulate",
]


def rod_inertia(rod: Rod) -> tuple[np.ndarray, np.ndarray]:
    """Lumped node masses (kg, (n+1,)) and element mass second moments (kg m^2, (n, 3)).

    Each element's mass ``rho A l`` goes half to each of its nodes (the same split as its
    weight in :meth:`rodsim.Loads.arrays`). Its second moment about (d1, d2, d3) is
    ``rho A l (EI_1, EI_2, EI_1 + EI_2) / EA``: for a section of one material the squared
    radius of gyration ``I / A`` is ``EI / EA``, and the polar moment is ``I_1 + I_2``.

    Examples
    --------
    >>> from rodsim import Module, Rod, tube_bundle
    >>> section = tube_bundle(count=3, inner_radius=0.004, outer_radius=0.0075, offset=0.0113,
    ...                       youngs_modulus=4.75e5, poisson_ratio=0.49, density=1100.0)
    >>> mass, inertia = rod_inertia(Rod((Module(0.108, 4, section),)))
    >>> round(float(mass.sum()), 6)   # rho A L, kg
    0.045066
    >>> round(float(inertia[0, 0] / (1100.0 * 0.027)) * 1e8, 4)   # I_1 of the bundle, 1e-8 m^4
    3.1071
    """
    lengths = rod.rest_lengths
    density = np.array([rod.modules[k].section.linear_density for k in rod.element_module])
    element_mass = density * lengths
    mass = np.zeros(rod.elements + 1)
    mass[:-1] += 0.5 * element_mass
    mass[1:] += 0.5 * element_mass
    bend = rod.element_bend_twist
    gyration = np.column_stack([bend[:, 0], bend[:, 1], bend[:, 0] + bend[:, 1]])
    inertia = element_mass[:, None] * gyration / rod.shear_stretch[:, 2:3]
    return mass, inertia


@dataclass(frozen=True, eq=False)
class RodState:
    """Positions, directors and their rates: one instant of a moving rod.

    Parameters
    ----------
    positions : array (n+1, 3)
        Node positions, m.
    velocities : array (n+1, 3)
        Node velocities, m/s.
    directors : array (n, 3, 3)
        Element directors as rows (d1, d2, d3).
    angular_velocities : array (n, 3)
        Element angular velocities in the material frame, rad/s.
    """

    positions: np.ndarray
    velocities: np.ndarray
    directors: np.ndarray
    angular_velocities: np.ndarray

    def __post_init__(self) -> None:
        for name in ("positions", "velocities", "directors", "angular_velocities"):
            value = np.ascontiguousarray(getattr(self, name), dtype=float)
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name} must be finite")
            object.__setattr__(self, name, value)
        n = self.directors.shape[0]
        shapes = {
            "positions": (n + 1, 3),
            "velocities": (n + 1, 3),
            "directors": (n, 3, 3),
            "angular_velocities": (n, 3),
        }
        for name, shape in shapes.items():
            if getattr(self, name).shape != shape:
                raise ValueError(f"{name} has shape {getattr(self, name).shape}, not {shape}")

    @classmethod
    def at_rest(cls, rod: Rod, equilibrium: Solution | None = None) -> RodState:
        """The rod at rest: straight and unloaded, or in a single-case static ``equilibrium``
        of the same rod (solve it with ``SolverSettings(method="discrete")``, the discrete rod
        that the dynamics moves; a shooting solution lies on the continuum curve instead)."""
        if equilibrium is None:
            positions, directors = rod.reference_positions, rod.initial_directors()
        else:
            if not equilibrium.converged:
                raise ValueError("a rod can only start at rest in a converged equilibrium")
            positions, directors = equilibrium.positions, equilibrium.directors
        return cls(
            positions=positions,
            velocities=np.zeros((rod.elements + 1, 3)),
            directors=directors,
            angular_velocities=np.zeros((rod.elements, 3)),
        )

    @property
    def tip(self) -> np.ndarray:
        """Tip position (3,), m."""
        return self.positions[-1]


@dataclass(frozen=True, eq=False)
class LoadHistory:
    """Loads that change in time: a :class:`rodsim.LoadFamily` whose parameters are
    piecewise linear in time.

    Parameters
    ----------
    family : LoadFamily
        The loads as ``base + sum_k p_k units[k]``.
    times : array (m,)
        Non-decreasing times, s. Two equal times make a jump (a step): the later value holds
        from that time on. Before the first time and after the last the values are constant.
    values : array (m, k)
        Parameter values at those times; linear in between (a ramp).

    Examples
    --------
    A payload of 2 N added at t = 0.1 s, and a chamber force ramped to 5 N over 0.2 s:

    >>> family = LoadFamily((Loads(tip_force=[0, 0, -1.0]), Loads(chamber_forces=([1.0],))))
    >>> history = LoadHistory(family, [0.0, 0.1, 0.1, 0.2], [[0, 0], [0, 2.5], [2, 2.5], [2, 5]])
    >>> history.at(0.05).tolist(), history.at(0.1).tolist(), history.at(0.3).tolist()
    ([0.0, 1.25], [2.0, 2.5], [2.0, 5.0])
    """

    family: LoadFamily
    times: np.ndarray
    values: np.ndarray

    def __post_init__(self) -> None:
        times = np.ascontiguousarray(np.atleast_1d(self.times), dtype=float)
        values = np.ascontiguousarray(np.atleast_2d(self.values), dtype=float)
        if values.shape[0] == 1 and times.size > 1 and self.family.parameters == values.size:
            values = np.repeat(values, times.size, axis=0)
        if times.ndim != 1 or times.size == 0 or values.shape != (
            times.size,
            self.family.parameters,
        ):
            raise ValueError(
                f"times (m,) and values (m, {self.family.parameters}) are needed, got "
                f"{times.shape} and {values.shape}"
            )
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
            raise ValueError("times and values must be finite")
        if np.any(np.diff(times) < 0):
            raise ValueError("times must not decrease")
        if np.any(times[2:] == times[:-2]):
            raise ValueError("at most two equal times (one jump) at an instant")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    @classmethod
    def constant(cls, loads: Loads) -> LoadHistory:
        """``loads`` at every time (switched on before the run starts)."""
        return cls(LoadFamily((loads,)), np.zeros(1), np.ones((1, 1)))

    def at(self, time: float) -> np.ndarray:
        """Parameter values (k,) at ``time`` (s)."""
        return dk.parameters_at(self.times, self.values, float(time))[1:]

    def loads_at(self, time: float) -> Loads:
        """The load case at ``time`` (s)."""
        return self.family.at(self.at(time))

    def breakpoints(self, start: float, end: float) -> np.ndarray:
        """Times in ``(start, end)`` where the loads jump or change slope, s (sorted)."""
        inside = np.unique(self.times[(self.times > start) & (self.times < end)])
        return inside

    def jumps_at(self, time: float) -> bool:
        """Whether the loads jump at ``time``."""
        same = np.flatnonzero(self.times == time)
        return same.size == 2 and not np.array_equal(self.values[same[0]], self.values[same[1]])


@dataclass(frozen=True)
class Damping:
    """Damping of the rod's motion (all zero: none).

    Parameters
    ----------
    mass : float
        Rayleigh's mass-proportional coefficient ``alpha``, 1/s: a force ``-alpha m v`` on
        every node and a torque ``-alpha J om`` on every element (in the midpoint equations).
        ``alpha = 2 zeta omega`` gives the damping ratio ``zeta`` at angular frequency
        ``omega`` (:meth:`ratio`).
    stiffness : float
        Rayleigh's stiffness-proportional coefficient ``beta``, s: Kelvin-Voigt stresses
        ``beta K dw/dt`` and couples ``beta B dkappa/dt`` on all six strains (damping ratio
        ``beta omega / 2`` at ``omega``: it damps the fast axial and shear waves most).
        Implicit scheme only.
    analytical : float
        PyElastica's ``AnalyticalLinearDamper`` with ``uniform_damping_constant = nu``, 1/s:
        the exact decay ``v, om *= exp(-nu dt)`` applied between the steps (Strang-split
        around each implicit step, after the kick in position Verlet, as PyElastica does).
        The same physics as ``mass = nu``, integrated differently.

    Examples
    --------
    >>> Damping.ratio(0.5, 40.0)
    Damping(mass=40.0, stiffness=0.0, analytical=0.0)
    """

    mass: float = 0.0
    stiffness: float = 0.0
    analytical: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mass", "stiffness", "analytical"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"damping {name} must be finite and >= 0, got {value}")

    @classmethod
    def ratio(cls, zeta: float, omega: float) -> Damping:
        """Mass-proportional damping with ratio ``zeta`` (1: critical) at ``omega`` (rad/s)."""
        return cls(mass=2.0 * zeta * omega)


@dataclass(frozen=True)
class DynamicsSettings:
    """Time-integration controls.

    Parameters
    ----------
    scheme : {"midpoint", "generalized_alpha", "verlet"}
        Implicit midpoint on SO(3) (conserves energy), generalised-alpha on SO(3) (damps the
        unresolved high frequencies, :func:`generalized_alpha_coefficients`), or PyElastica's
        explicit position Verlet.
    spectral_radius : float
        Generalised-alpha: ``rho_inf`` in [0, 1], the amplification of a mode far above
        ``1 / h`` per step (1: no numerical damping, the trapezoidal rule; 0: such a mode is
        gone after one step).
    time_step : float, optional
        s. Verlet: its fixed step (required). Midpoint: the first step (default: from the
        initial acceleration and the tolerance), and every step when not ``adaptive``.
    adaptive : bool
        Midpoint: choose each step from the local error estimate.
    tolerance : float
        Largest local error of one step, as a fraction of the rod length (node positions;
        element rotations times their length), estimated from the distance between Newton's
        converged step and its predictor ``h v + h^2/2 a`` (Milne's device; midpoint: a third
        of it when the acceleration is the step's start value, a sixth when it lags by a
        step; generalised-alpha: ``(c - 1/6) / c`` of it, ``c = beta + (alpha_m - alpha_f) /
        2``). A mode left at rest with an error below the tolerance is not damped by the
        midpoint rule (steps far beyond its period reflect it about the equilibrium): the end
        of a damped run is on the static solution to about this tolerance.
    max_step, min_step : float
        Bounds of the adaptive step, s (``max_step`` None: unbounded). A step that needs
        less than ``min_step`` stops the run (``RuntimeError``): a rejected step is retried
        shorter, and one to be retried below ``min_step`` ends it (a step shortened to land
        on a load break is not a rejection).
    newton_tolerance : float, optional
        Newton stops when its last correction moved no node (and no element rotation times
        its length) by more than this fraction of the step tolerance, or when its observed
        contraction puts the iterate within a tenth of that. Default (None): 0.03 in a
        damped run, RADAU5's ``fnewt`` (Hairer and Wanner, IV.8; Newton's error a few per
        cent of the local error it is measured against), and 0.001 in an undamped one, where
        Newton's small errors, not the steps', make the energy drift (over 400 periods of a
        swinging cantilever 1.3e-3 of it at 0.03, 8.7e-5 at 0.001).
    max_newton_iterations : int
        Per attempt of a step; a step that fails is retried at half the size.
    record_every : int
        Keep every this many steps in the :class:`Trajectory` (the last step always).
    """

    scheme: Literal["midpoint", "generalized_alpha", "verlet"] = "midpoint"
    spectral_radius: float = 0.5
    time_step: float | None = None
    adaptive: bool = True
    tolerance: float = 1e-6
    max_step: float | None = None
    min_step: float = 1e-10
    newton_tolerance: float | None = None
    max_newton_iterations: int = 12
    record_every: int = 1

    def __post_init__(self) -> None:
        if self.scheme not in ("midpoint", "generalized_alpha", "verlet"):
            raise ValueError(f"unknown scheme {self.scheme!r}")
        if not 0.0 <= self.spectral_radius <= 1.0:
            raise ValueError(f"spectral_radius must be in [0, 1], got {self.spectral_radius}")
        if self.scheme == "verlet" and self.time_step is None:
            raise ValueError("position Verlet needs a fixed time_step")
        if self.time_step is not None and not self.time_step > 0:
            raise ValueError("time_step must be positive")
        newton_ok = self.newton_tolerance is None or self.newton_tolerance > 0
        if not self.tolerance > 0 or not newton_ok:
            raise ValueError("tolerances must be positive")
        if self.record_every < 1:
            raise ValueError("record_every must be at least 1")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A simulated motion: the recorded instants and how the integration went.

    Attributes
    ----------
    time : ndarray (m,)
        s, the start first.
    positions : ndarray (m, n+1, 3)
        Node positions, m.
    kinetic_energy, potential_energy, dissipated_energy : ndarray (m,)
        J. Potential: elastic energy plus the potential ``-F . x`` of the dead node forces
        (tip load, weight, distributed force) at that instant's loads (a dead tip moment has
        none). Dissipated: the work of the damping since the start. While the loads are
        constant, kinetic + potential + dissipated stays constant up to the integration error
        (generalised-alpha: less its own numerical dissipation, which is not counted).
    step_sizes : ndarray (m,)
        Length of the step that ended at each instant, s (NaN at the start).
    final : RodState
        The state at the end.
    steps, rejected, newton_iterations, jacobians : int
        Steps taken, steps rejected (error or Newton), Newton iterations and tangents built.
    wall_time : float
        s.
    """

    time: np.ndarray
    positions: np.ndarray
    kinetic_energy: np.ndarray
    potential_energy: np.ndarray
    dissipated_energy: np.ndarray
    step_sizes: np.ndarray
    final: RodState
    steps: int
    rejected: int
    newton_iterations: int
    jacobians: int
    wall_time: float

    @property
    def tip(self) -> np.ndarray:
        """Tip positions (m, 3), m."""
        return self.positions[:, -1, :]

    @property
    def total_energy(self) -> np.ndarray:
        """Kinetic + potential + dissipated energy (m,), J."""
        return self.kinetic_energy + self.potential_energy + self.dissipated_energy

    @classmethod
    def joined(cls, segments: Sequence[Segment], *, wall_time: float = 0.0) -> Trajectory:
        """The trajectory of the consecutive segments of one run (:func:`integrate`), the
        first from its start; ``wall_time`` in s."""
        if not segments:
            raise ValueError("a trajectory needs at least the run's first segment")
        last = segments[-1].checkpoint
        parts = {name: np.concatenate([getattr(s, name) for s in segments]) for name in RECORDS}
        return cls(
            **parts,
            final=RodState(last.positions, last.velocities, last.directors,
                           last.angular_velocities),
            steps=last.steps,
            rejected=last.rejected,
            newton_iterations=last.newton_iterations,
            jacobians=last.jacobians,
            wall_time=wall_time,
        )


def generalized_alpha_coefficients(spectral_radius: float) -> tuple[float, float, float, float]:
    """``(alpha_m, alpha_f, beta, gamma)`` of Chung and Hulbert's generalised-alpha method.

    Second order and unconditionally stable with the amplification ``spectral_radius``
    (``rho_inf``) of the modes far above ``1 / h`` and minimal damping of the resolved ones:
    ``alpha_m = (2 rho - 1) / (rho + 1)``, ``alpha_f = rho / (rho + 1)``, ``gamma = 1/2 +
    alpha_f - alpha_m``, ``beta = (gamma + 1/2)^2 / 4``.

    Examples
    --------
    >>> generalized_alpha_coefficients(1.0)   # the trapezoidal rule
    (0.5, 0.5, 0.25, 0.5)
    """
    rho = float(spectral_radius)
    alpha_m = (2.0 * rho - 1.0) / (rho + 1.0)
    alpha_f = rho / (rho + 1.0)
    gamma = 0.5 + alpha_f - alpha_m
    return alpha_m, alpha_f, 0.25 * (gamma + 0.5) ** 2, gamma


def _model(rod: Rod, damping: Damping) -> tuple:
    mass, inertia = rod_inertia(rod)
    return (
        rod.kernel_data,
        mass,
        np.ascontiguousarray(inertia),
        float(damping.mass),
        float(damping.stiffness),
        rod.constitutive == "pyelastica",
    )


def _energies(model, basis, history: LoadHistory, t, x, v, Q, om) -> tuple[float, float]:
    p = dk.parameters_at(history.times, history.values, t)
    forces, _, kappa0, sigma0 = dk.loads_from_parameters(basis, p)
    kinetic = dk.kinetic_energy(model, x, v, Q, om)
    potential = dk.strain_energy(model[0], kappa0, sigma0, x, Q) + dk.load_potential(forces, x)
    return float(kinetic), float(potential)


def simulate(
    rod: Rod,
    history: LoadHistory,
    *,
    t_end: float,
    initial: RodState | None = None,
    damping: Damping | None = None,
    settings: DynamicsSettings | None = None,
    t_start: float = 0.0,
) -> Trajectory:
    """Move ``rod`` from ``initial`` under the loads of ``history`` until ``t_end``.

    Parameters
    ----------
    rod : Rod
    history : LoadHistory
        The loads in time (:meth:`LoadHistory.constant` for fixed loads).
    t_end : float
        End time, s.
    initial : RodState, optional
        Start state (default: straight and at rest).
    damping : Damping, optional
        Default none.
    settings : DynamicsSettings, optional
    t_start : float
        Start time, s.

    Returns
    -------
    Trajectory

    Raises
    ------
    RuntimeError
        When a step cannot be completed above ``settings.min_step`` (or, in Verlet, the
        stretch law fails: the step is beyond its stability limit).

    Examples
    --------
    A cantilever released from a 0.01 N tip load (PL^3 / 3EI = 3.3 mm) swings up:

    >>> from rodsim import Module, Rod, Section, SolverSettings, frame_from_direction, solve
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e5, shear=1e5,
    ...                             linear_density=1.0)
    >>> frame = frame_from_direction(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))
    >>> rod = Rod((Module(1.0, 18, section),), base_directors=frame)
    >>> discrete = SolverSettings(method="discrete")
    >>> bent = solve(rod, Loads(tip_force=[0, 0, -0.01]), settings=discrete)
    >>> run = simulate(rod, LoadHistory.constant(Loads()), t_end=0.5,
    ...                initial=RodState.at_rest(rod, bent))
    >>> round(float(run.tip[0, 2]), 4), bool(run.tip[-1, 2] > run.tip[0, 2])
    (-0.0033, True)
    """
    settings = settings or DynamicsSettings()
    damping = damping or Damping()
    started = clock.perf_counter()
    if settings.scheme != "verlet":
        segments = list(integrate(rod, history, t_end=t_end, initial=initial, damping=damping,
                                  settings=settings, t_start=t_start))
        return Trajectory.joined(segments, wall_time=clock.perf_counter() - started)
    _check_damping(settings, damping)
    x, v, Q, om = _start_state(rod, initial, t_start, t_end)
    return _run_verlet(rod, _model(rod, damping), history.family.basis(rod), history, damping,
                       settings, t_start, t_end, x, v, Q, om, started)


def _check_damping(settings: DynamicsSettings, damping: Damping) -> None:
    """Stiffness-proportional damping only in the midpoint rule."""
    if damping.stiffness > 0.0 and settings.scheme == "verlet":
        raise ValueError("stiffness-proportional damping needs the implicit scheme")
    if damping.stiffness > 0.0 and settings.scheme == "generalized_alpha":
        raise ValueError("stiffness-proportional damping needs the midpoint scheme")


def _start_state(rod: Rod, initial: RodState | None, t_start: float, t_end: float) -> tuple:
    """Copies of the start's ``(x, v, Q, om)``, the clamped node (and element) held."""
    initial = initial or RodState.at_rest(rod)
    if initial.directors.shape[0] != rod.elements:
        raise ValueError(
            f"the state has {initial.directors.shape[0]} elements, the rod {rod.elements}"
        )
    if not t_end > t_start:
        raise ValueError(f"t_end must be after t_start = {t_start}, got {t_end}")
    x, v = initial.positions.copy(), initial.velocities.copy()
    Q, om = initial.directors.copy(), initial.angular_velocities.copy()
    v[0] = 0.0
    if not rod.clamp_joint:
        om[0] = 0.0
    return x, v, Q, om


#: Records per segment of :func:`integrate` by default.
SEGMENT_RECORDS = 4096
#: Records per call of the compiled loop: :func:`integrate`'s ``monitor`` is called between
#: calls (the loop's state is carried whole, so the cut changes no bit of the run).
CHUNK_RECORDS = 128


def integrate(
    rod: Rod,
    history: LoadHistory,
    *,
    t_end: float,
    initial: RodState | None = None,
    damping: Damping | None = None,
    settings: DynamicsSettings | None = None,
    t_start: float = 0.0,
    resume: Checkpoint | None = None,
    segment: int = SEGMENT_RECORDS,
    monitor: Callable[[float], bool] | None = None,
) -> Iterator[Segment]:
    """:func:`simulate`'s implicit run, one :class:`rodsim.checkpoint.Segment` at a time: each
    holds ``segment`` recorded instants (the first one also the start; the last one what is
    left) and the :class:`rodsim.checkpoint.Checkpoint` it ended on.

    A run resumed from any segment's checkpoint takes the same steps as the run that did not
    stop: its segments' records, joined (:meth:`Trajectory.joined`), are those of
    :func:`simulate` bit for bit, however the run was cut. Position Verlet is not resumable
    (``settings.scheme = "verlet"``: :func:`simulate` runs it in one go).

    Parameters
    ----------
    rod, history, t_end, initial, damping, settings, t_start
        As in :func:`simulate` (``t_end`` in s); the same for every part of one run.
    resume : Checkpoint, optional
        Go on from here (the last segment's checkpoint) to ``t_end``, instead of starting at
        ``t_start`` from ``initial`` (then not used: leave it None). Nothing is left to do
        when the checkpoint is at ``t_end``.
    segment : int
        Recorded instants per segment (``settings.record_every`` steps each).
    monitor : callable, optional
        Called with the time reached (s) after every :data:`CHUNK_RECORDS` recorded instants
        (the compiled loop returns to Python that often: about 10 ms of steps on the default
        robot); when it returns True the run ends there, its last segment cut short (and
        still a checkpoint to resume from). For progress and for a stop request.

    Yields
    ------
    Segment
        In time order; the first (when not resumed) begins with the start.

    Raises
    ------
    ValueError
        Position Verlet, a checkpoint of another scheme or rod or later than ``t_end``, an
        ``initial`` with a checkpoint, ``segment`` below 1 (and :func:`simulate`'s).
    RuntimeError
        As in :func:`simulate`, when the segment that cannot be completed is asked for.

    Examples
    --------
    Cut after the first segment of 5 instants, resumed from its checkpoint:

    >>> from rodsim import Module, Rod, Section, frame_from_direction
    >>> section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e5, shear=1e5,
    ...                             linear_density=1.0)
    >>> frame = frame_from_direction(np.array([1.0, 0, 0]), np.array([0, 0, 1.0]))
    >>> rod = Rod((Module(1.0, 6, section),), base_directors=frame)
    >>> history = LoadHistory.constant(Loads(tip_force=[0, 0, -0.01]))
    >>> first = next(integrate(rod, history, t_end=0.2, segment=5))
    >>> rest = list(integrate(rod, history, t_end=0.2, resume=first.checkpoint, segment=5))
    >>> joined = Trajectory.joined([first, *rest])
    >>> whole = simulate(rod, history, t_end=0.2)
    >>> len(first.time), bool(np.array_equal(joined.positions, whole.positions))
    (6, True)
    """
    settings = settings or DynamicsSettings()
    damping = damping or Damping()
    if settings.scheme == "verlet":
        raise ValueError("position Verlet is not resumable: simulate() runs it in one go")
    _check_damping(settings, damping)
    if segment < 1:
        raise ValueError(f"segment must be at least 1 record, got {segment}")
    model = _model(rod, damping)
    basis = history.family.basis(rod)
    if resume is None:
        x, v, Q, om = _start_state(rod, initial, t_start, t_end)
        start, first = _starting_point(rod, model, basis, history, settings, t_start, t_end,
                                       x, v, Q, om)
        return _segments(rod, model, basis, history, damping, settings, t_end, start, first,
                         segment, monitor)
    if initial is not None:
        raise ValueError("a resumed run goes on from its checkpoint: initial must be None")
    if resume.scheme != settings.scheme or resume.elements != rod.elements:
        raise ValueError(
            f"a checkpoint of {resume.scheme} on {resume.elements} elements cannot go on in "
            f"{settings.scheme} on {rod.elements}"
        )
    if resume.time > t_end:
        raise ValueError(f"the checkpoint at t = {resume.time} s is after t_end = {t_end} s")
    return _segments(rod, model, basis, history, damping, settings, t_end, resume, None,
                     segment, monitor)


def _run_verlet(rod, model, basis, history, damping, settings, t0, t_end, x, v, Q, om, started):
    dt = float(settings.time_step)
    steps = int(np.ceil((t_end - t0) / dt - 1e-9))
    every = settings.record_every
    rows = steps // every + 1
    n = rod.elements
    rec = (
        np.zeros(rows),
        np.zeros((rows, n + 1, 3)),
        np.zeros(rows),
        np.zeros(rows),
        np.zeros(rows),
    )
    kinetic, potential = _energies(model, basis, history, t0, x, v, Q, om)
    rec[0][0], rec[1][0], rec[2][0], rec[3][0] = t0, x, kinetic, potential
    ok = dk.verlet_run(model, basis, history.times, history.values, float(damping.analytical),
                       x, v, Q, om, t0, dt, steps, every, rec)
    if not ok:
        raise RuntimeError(
            f"position Verlet diverged at dt = {dt:g} s (beyond its stability limit)"
        )
    final_dissipated = rec[4][0]
    rec[4][0] = 0.0
    kept = slice(0, rows)
    time = rec[0][kept]
    if steps % every:
        kinetic, potential = _energies(model, basis, history, t0 + steps * dt, x, v, Q, om)
        time = np.append(time, t0 + steps * dt)
        rec = (time, np.concatenate([rec[1], x[None]]), np.append(rec[2], kinetic),
               np.append(rec[3], potential), np.append(rec[4], final_dissipated))
    step_sizes = np.full(len(time), dt * every)
    step_sizes[0] = np.nan
    return Trajectory(
        time=rec[0],
        positions=rec[1],
        kinetic_energy=rec[2],
        potential_energy=rec[3],
        dissipated_energy=rec[4],
        step_sizes=step_sizes,
        final=RodState(x, v, Q, om),
        steps=steps,
        rejected=0,
        newton_iterations=0,
        jacobians=0,
        wall_time=clock.perf_counter() - started,
    )


def _loads(basis, history: LoadHistory, t: float) -> tuple:
    return dk.loads_from_parameters(basis, dk.parameters_at(history.times, history.values, t))


_FAILURES = {
    dk.RUN_MIN_STEP_NEWTON: "Newton does not converge",
    dk.RUN_MIN_STEP_ERROR: "the error estimate asks for smaller steps",
    dk.RUN_NO_STRETCH: "the stretch law has no solution",
}


def _step_limits(rod: Rod, settings: DynamicsSettings) -> tuple[float, float]:
    """The error tolerance of a step, m, and the longest step, s."""
    max_step = np.inf if settings.max_step is None else float(settings.max_step)
    return settings.tolerance * rod.length, max_step


def _starting_point(rod, model, basis, history, settings, t0, t_end, x, v, Q, om) -> tuple:
    """The checkpoint a run starts from (the accelerations at ``t0``, the first step, no
    tangent yet) and its first record, the start."""
    n = rod.elements
    lengths = rod.rest_lengths
    tolerance, max_step = _step_limits(rod, settings)
    acc, alpha = np.zeros_like(x), np.zeros_like(om)
    if not dk.accelerations(model, _loads(basis, history, t0), x, v, Q, om, acc, alpha):
        raise RuntimeError(f"the stretch law has no solution at t = {t0:g} s")
    if settings.time_step is not None:
        h = float(settings.time_step)
    else:
        scale = max(np.abs(acc).max(), (np.linalg.norm(alpha, axis=1) * lengths).max())
        h = min(max_step, t_end - t0,
                0.1 * np.sqrt(2.0 * tolerance / scale) if scale > 0 else (t_end - t0) / 100.0)
    first = _buffers(1, n)
    kinetic, potential = _energies(model, basis, history, t0, x, v, Q, om)
    first[0][0], first[1][0], first[2][0], first[3][0], first[5][0] = (
        t0, x, kinetic, potential, np.nan
    )
    # the generalised-alpha's auxiliary accelerations start as the true ones (a_0 = vdot_0)
    start = Checkpoint(
        scheme=settings.scheme, time=t0, step=h, lag=0.0, dissipated=0.0, kinetic=kinetic,
        tangent_step=np.nan, steps=0, rejected=0, newton_iterations=0, jacobians=0,
        positions=x, velocities=v, directors=Q, angular_velocities=om, accelerations=acc,
        angular_accelerations=alpha, auxiliary=acc, auxiliary_angular=alpha,
        tangent=np.zeros((len(TANGENT_BLOCKS), n, 6, 6)),
    )
    return start, first


def _segments(rod, model, basis, history, damping, settings, t_end, start: Checkpoint,
              first: tuple | None, segment: int,
              monitor: Callable[[float], bool] | None) -> Iterator[Segment]:
    """The compiled loop from ``start`` to ``t_end``, one segment per return (its records
    after ``first``'s, when given), in calls of :data:`CHUNK_RECORDS` records with ``monitor``
    asked between them."""
    n = rod.elements
    coefficients = np.zeros(5)
    if settings.scheme == "generalized_alpha":
        coefficients[0] = dk.GENERALIZED_ALPHA
        coefficients[1:] = generalized_alpha_coefficients(settings.spectral_radius)
    tolerance, max_step = _step_limits(rod, settings)
    # the breaks still ahead (the ones passed were landed on: none is at start.time or before)
    breaks = np.append(history.breakpoints(start.time, t_end), t_end)
    jumps = np.array([history.jumps_at(b) for b in breaks])
    x, v, Q, om = (a.copy() for a in (start.positions, start.velocities, start.directors,
                                      start.angular_velocities))
    accs = tuple(a.copy() for a in (start.accelerations, start.angular_accelerations,
                                    start.auxiliary, start.auxiliary_angular))
    tangent = start.tangent.copy()
    # (lower, lower2, diag, upper, inverse, piv, gain, gain2), see dk.block_factor
    factors = (*tangent[:5], np.zeros((n, 6), dtype=np.int64), *tangent[5:])
    control = np.array([start.time, start.step, start.lag, start.dissipated,
                        start.tangent_step, start.kinetic])
    counts = np.array([start.steps, start.rejected, start.newton_iterations, start.jacobians,
                       0, 0], dtype=np.int64)
    controls = (tolerance, _newton_tolerance(settings, damping) * tolerance,
                settings.max_newton_iterations, max_step, float(settings.min_step),
                settings.adaptive, settings.record_every, float(t_end))
    stopped = False
    while control[0] < t_end and not stopped:
        rec = _buffers(segment, n)
        counts[4] = 0
        while True:
            rows = min(int(counts[4]) + CHUNK_RECORDS, segment)
            status = dk.implicit_run(
                model, basis, (history.times, history.values), breaks, jumps,
                float(damping.analytical), coefficients, x, v, Q, om, accs, factors, control,
                counts, controls, tuple(part[:rows] for part in rec),
            )
            if status != dk.RUN_FULL or rows == segment:
                break
            if monitor is not None and monitor(float(control[0])):
                stopped = True
                break
        if status not in (dk.RUN_DONE, dk.RUN_FULL):
            raise RuntimeError(
                f"no step above min_step = {settings.min_step:g} s at t = {control[0]:.6g} s "
                f"({_FAILURES[status]})"
            )
        records = [part[: counts[4]] for part in rec]
        if first is not None:
            records = [np.concatenate([head, part]) for head, part in zip(first, records,
                                                                           strict=True)]
            first = None
        checkpoint = Checkpoint(
            scheme=settings.scheme, time=control[0], step=control[1], lag=control[2],
            dissipated=control[3], kinetic=control[5], tangent_step=control[4],
            steps=counts[0], rejected=counts[1], newton_iterations=counts[2],
            jacobians=counts[3], positions=x.copy(), velocities=v.copy(), directors=Q.copy(),
            angular_velocities=om.copy(), accelerations=accs[0].copy(),
            angular_accelerations=accs[1].copy(), auxiliary=accs[2].copy(),
            auxiliary_angular=accs[3].copy(), tangent=tangent.copy(),
        )
        yield Segment(*records, checkpoint=checkpoint)


#: Newton's tolerance (a fraction of the step tolerance) in damped and in undamped runs, see
#: DynamicsSettings.newton_tolerance.
NEWTON_TOLERANCE_DAMPED = 0.03
NEWTON_TOLERANCE_UNDAMPED = 0.001


def _newton_tolerance(settings: DynamicsSettings, damping: Damping) -> float:
    if settings.newton_tolerance is not None:
        return settings.newton_tolerance
    damped = damping.mass > 0.0 or damping.stiffness > 0.0 or damping.analytical > 0.0
    return NEWTON_TOLERANCE_DAMPED if damped else NEWTON_TOLERANCE_UNDAMPED


def _buffers(rows: int, elements: int) -> tuple[np.ndarray, ...]:
    """Room for ``rows`` records: time, positions, kinetic, potential, dissipated, step."""
    return (
        np.zeros(rows),
        np.zeros((rows, elements + 1, 3)),
        np.zeros(rows),
        np.zeros(rows),
        np.zeros(rows),
        np.zeros(rows),
    )
