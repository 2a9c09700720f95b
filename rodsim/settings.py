"""The static solver's controls: a module of its own, free of compiled code, so that a
configuration can take its defaults and the solver's choices from here without loading numba."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, get_args

#: The static solver (:attr:`SolverSettings.method`).
SolverMethod = Literal["shooting", "discrete"]
#: The stability test of the shooting solver (:attr:`SolverSettings.certificate`).
Certificate = Literal["conjugate", "tangent"]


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
    check_stability : bool
        Examine every state's stability and follow stable branches (see :mod:`rodsim.path`).
        Off only to measure what the check costs: the states are then not vouched for.
    method : SolverMethod
        ``shooting``: the continuum equations by RK4 shooting, fourth order in the step
        (:mod:`rodsim.shooting`; the ``linear`` law only, unstable cases and folds handed to
        the discrete solver). ``discrete``: the second-order discrete rod of
        :mod:`rodsim.discrete` (always for the ``pyelastica`` law).
    shooting_steps : int
        RK4 steps over the rod for ``shooting``. At 20: 7.5e-9 m max tip error on the study's
        grid (benchmarks/shooting_vs_peer.py; 6 steps reach 1e-6 m). The error goes as
        (kappa h)^4: a rod curled far past the study's range (kappa L ~ 5) needs ~64 for 1e-8 m.
    certificate : Certificate
        How ``shooting`` certifies a state's stability. ``conjugate``: no conjugate point
        along the rod, from the Jacobi fields of the solution integrated over its own RK4
        steps (:func:`rodsim._shooting_kernels.conjugate_pass`, about the cost of one Newton
        iteration), with the discrete tangent's inertia deciding where that test is near zero,
        finds a conjugate point or does not resolve the rod. ``tangent``: the discrete
        tangent's inertia for every state (the reference; ten times the cost). The discrete
        solver always uses the tangent.
    """

    relative_tolerance: float = 1e-10
    max_iterations: int = 30
    max_rotation_step: float = 0.5
    min_load_step: float = 1.0 / 4096.0
    check_stability: bool = True
    method: SolverMethod = "shooting"
    shooting_steps: int = 20
    certificate: Certificate = "conjugate"

    def shoots(self, constitutive: str) -> bool:
        """Whether these settings solve a rod of the ``constitutive`` law by shooting (the
        ``linear`` law only; any other goes to the discrete solver)."""
        return self.method == "shooting" and constitutive == "linear"

    def __post_init__(self) -> None:
        if self.method not in get_args(SolverMethod):
            raise ValueError(f"unknown solver method {self.method!r}")
        if self.certificate not in get_args(Certificate):
            raise ValueError(f"unknown stability certificate {self.certificate!r}")
