"""The 3D inverse: the three chamber forces that put the tip at a target X, Y, Z under a load.

Given a tip load ``Fe`` [N] and a target ``(X, Y, Z)`` [m], find chamber forces ``F`` in the
box ``[lower, upper]`` [N] (the sweep's chamber axes) with ``tip(Fe, F) = target``, solved on
the rod itself:

1. starts: the grid tips (a :class:`pipelines.sweep.reach3d.ChamberGrid`, e.g. the sweep's, or a
   coarse grid solved here) that are local minima of the distance to the target over the
   grid, nearest first, at most ``max_starts`` of them (one per basin, so that a map that
   reaches the target twice is seen twice);
2. from each start, bounded nonlinear least squares on ``|tip(F) - target|`` (scipy's
   trust-region-reflective ``least_squares`` with the box as bounds) with the rod's exact
   Jacobian (the tip's sensitivities in the chamber forces, :func:`rodsim.sensitivities`, at
   the equilibrium solved there: no extra solve);
3. a solution set that is a curve (the Jacobian has a null direction, e.g. the idle common
   mode of ``actuation = "moment"``) is followed along that direction to the least total
   force that stays in the box, and polished again;
4. the target is reachable when the best residual is at most ``tolerance`` [m]; the distinct
   reachable solutions are counted and the one of least total force is returned. Otherwise
   the result is ``"unreachable"`` with the nearest reachable point (the best least-squares
   minimum over the starts: a point of the reachable set's boundary) and its forces.

With ``actuation = "moment+axial"`` the common mode stretches the rod, the Jacobian is regular
and the map injective on the box wherever :func:`pipelines.sweep.reach3d.check_boundary` holds, so
the solution is unique (``solutions == 1``).

Public API (for ``pipelines.cli``'s ``softreach inverse --target X,Y,Z``)
-------------------------------------------------------------------------
``invert_tip_3d(target, *, forward, lower, upper, grid=None, chamber_area,
tolerance=1e-9, max_starts=4) -> Inverse3DResult``
``inverse_3d_for_config(config, *, Fe, target, grid=None, **same) -> Inverse3DResult``
``chamber_box(config, rod) -> (lower, upper)``: the box from the sweep's chamber axes
``Inverse3DResult.to_dict()``: the ``--json`` object
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from pipelines.config import Config, chamber_axis
from pipelines.errors import UserError
from pipelines.model import build_rod, chamber_pressure, load_family, solver_settings
from pipelines.sweep.reach3d import ChamberGrid, solve_chamber_grid
from rodsim import LoadFamily, Loads, Rod, Solution, SolverSettings, sensitivities, solve_path

__all__ = [
    "ChamberForward",
    "Inverse3DResult",
    "chamber_box",
    "invert_tip_3d",
    "inverse_3d_for_config",
]

#: The Jacobian has a null direction when its smallest singular value is below this share of
#: its largest (the exact Jacobian's null direction gives ~1e-9; the regular maps >= 1e-2).
NULL_SHARE = 1e-4
#: Two solutions are the same when their forces differ by less than this share of the box.
SAME_SOLUTION = 1e-6
#: Grid points per chamber of the starting grid when none is given (125 solves).
SEED_POINTS = 5
#: A force this share of the box's width from a bound is on it: the trust-region-reflective
#: iterates stay strictly inside the box (scipy starts 1e-10 N inside a bound at 0 N and ends
#: at such a force or at 1e-59 N), which would print "Fc2 = 1e-10 N" for "chamber 2 off". On
#: the default robot a 1e-7 N move of a 10 N box moves the tip by about 1e-10 m.
ON_BOUND = 1e-8


@dataclass(frozen=True)
class Inverse3DResult:
    """The chamber forces for one target, or the nearest reachable point.

    Attributes
    ----------
    status : {"ok", "unreachable"}
    Fe : float
        Tip load, N.
    target : tuple of float
        The asked tip position, m.
    Fc1, Fc2, Fc3 : float
        Chamber forces, N (for ``"unreachable"``: those of the nearest reachable point).
    pressure1, pressure2, pressure3 : float
        The chamber pressures ``F / A``, Pa.
    x, y, z : float
        Tip position the rod reaches with these forces, m.
    residual : float
        ``|tip - target|``, m (for ``"unreachable"``: the distance to the reachable set).
    rod_solves : int
        Rod solves spent (starting grid included).
    solutions : int
        Distinct solutions found from the starts (0 when unreachable).
    """

    status: str
    Fe: float
    target: tuple[float, float, float]
    Fc1: float
    Fc2: float
    Fc3: float
    pressure1: float
    pressure2: float
    pressure3: float
    x: float
    y: float
    z: float
    residual: float
    rod_solves: int
    solutions: int

    @property
    def forces(self) -> np.ndarray:
        """``(Fc1, Fc2, Fc3)``, N."""
        return np.array([self.Fc1, self.Fc2, self.Fc3])

    @property
    def tip(self) -> np.ndarray:
        """``(x, y, z)``, m."""
        return np.array([self.x, self.y, self.z])

    def to_dict(self) -> dict[str, Any]:
        """The result as one JSON-ready object (SI units), for ``--json``.

        Examples
        --------
        >>> result = Inverse3DResult("ok", 1.0, (0.0, 0.0, -0.1), 1.0, 2.0, 3.0, 1e4, 2e4,
        ...                          3e4, 0.0, 0.0, -0.1, 1e-12, 20, 1)
        >>> sorted(result.to_dict())[:4], result.to_dict()["target"]
        (['Fc1', 'Fc2', 'Fc3', 'Fe'], [0.0, 0.0, -0.1])
        """
        out = asdict(self)
        out["target"] = list(self.target)
        return out


class ChamberForward:
    """The rod's tip as a function of the three chamber forces at a fixed tip load.

    Every solve starts from the last converged equilibrium (a warm start; the inverse's forces
    move a little at a time) and is counted in :attr:`solves`.

    Parameters
    ----------
    rod : Rod
    family : LoadFamily
        Parameters ``(Fe, F1, F2, F3)`` [N] (:func:`pipelines.model.load_family` with three
        chamber force axes).
    Fe : float
        Tip load, N.
    settings : SolverSettings, optional
    """

    def __init__(
        self, rod: Rod, family: LoadFamily, *, Fe: float, settings: SolverSettings | None = None
    ) -> None:
        if family.parameters != 4:
            raise ValueError(f"the family has {family.parameters} parameters, not (Fe, F1, F2, F3)")
        self.rod, self.family, self.Fe, self.settings = rod, family, float(Fe), settings
        self.solves = 0
        self._last: Solution | None = None

    def tip(self, forces: Sequence[float] | np.ndarray) -> np.ndarray:
        """Tip position (3,) [m] at chamber forces ``forces`` [N].

        Raises
        ------
        RuntimeError
            The rod solver did not converge.
        """
        values = np.concatenate([[self.Fe], np.asarray(forces, dtype=float)])[None, :]
        case = solve_path(self.rod, self.family, values, settings=self.settings, start=self._last)[
            0
        ]
        self.solves += 1
        if not case.converged:
            raise RuntimeError(
                f"rod solver did not converge at Fe = {self.Fe:g} N, forces "
                f"{np.round(values[0, 1:], 6).tolist()} N ({case.message})"
            )
        self._last = case
        return np.asarray(case.tip, dtype=float).copy()

    def jacobian(self, forces: np.ndarray, *, columns: np.ndarray | None = None) -> np.ndarray:
        """``d tip / d F`` (3, c) [m/N] at chamber forces ``forces`` [N], exact (the tip's
        sensitivities at the equilibrium there: the last one solved, or solved now), for the
        chambers selected by the boolean ``columns`` (default all)."""
        forces = np.asarray(forces, dtype=float)
        last = self._last
        if last is None or not np.array_equal(last.values[1:], forces):
            self.tip(forces)
            last = self._last

        def build(q: np.ndarray) -> tuple[Rod, Loads]:
            return self.rod, self.family.at(np.concatenate([[self.Fe], q]))

        found = sensitivities(build, forces, last, tip_only=True, settings=self.settings)
        return found.d_tip[:, np.ones(3, dtype=bool) if columns is None else columns]


def chamber_box(config: Config, rod: Rod) -> tuple[np.ndarray, np.ndarray]:
    """The chamber-force box ``[lower, upper]`` (3,) [N] spanned by the sweep's chamber axes.

    ``Fc<k>`` (``Fc`` is ``Fc1``) gives forces directly, ``pressure<k>`` pressures in Pa
    (times the bore area of the first actuated module).

    Raises
    ------
    UserError
        The sweep does not have an axis for each of chambers 1, 2 and 3.
    """
    actuated = config.sweep.actuated_modules or [1]
    area = rod.modules[actuated[0] - 1].section.chamber_area
    lower, upper = np.full(3, np.nan), np.full(3, np.nan)
    for name, axis in config.sweep.axes().items():
        chamber = chamber_axis(name)
        if chamber is None or chamber[0] > 3:
            continue
        values = axis.grid() * (area if chamber[1] == "pressure" else 1.0)
        lower[chamber[0] - 1], upper[chamber[0] - 1] = values.min(), values.max()
    if not np.isfinite(lower).all():
        raise UserError(
            "sweep", sorted(config.sweep.axes()), "axes for chambers 1, 2 and 3 (Fc1, Fc2, Fc3)"
        )
    return lower, upper


def _starts(grid: ChamberGrid, target: np.ndarray, count: int) -> list[np.ndarray]:
    """Forces of the grid points whose tips are local minima of the distance to ``target``."""
    distance = np.linalg.norm(grid.tips - target, axis=-1)
    distance = np.where(np.isfinite(distance), distance, np.inf)
    padded = np.pad(distance, 1, constant_values=np.inf)
    shape = distance.shape
    minimum = np.ones(shape, dtype=bool)
    for shift in np.ndindex(3, 3, 3):
        if shift == (1, 1, 1):
            continue
        neighbour = padded[
            shift[0] : shift[0] + shape[0],
            shift[1] : shift[1] + shape[1],
            shift[2] : shift[2] + shape[2],
        ]
        minimum &= distance <= neighbour
    minimum &= np.isfinite(distance)
    candidates = np.argwhere(minimum)
    candidates = candidates[np.argsort(distance[tuple(candidates.T)])][:count]
    starts = []
    for i in candidates:
        start = np.array([grid.forces[k][i[k]] for k in range(3)])
        # a start on a face of the box a quarter of a grid step inside it: from the face, the
        # reflective least squares stalls on a minimum of the face where the residual's
        # gradient points out, though the solution may lie inside (it did: 2 of 20 targets)
        for k in range(3):
            axis = np.asarray(grid.forces[k], dtype=float)
            if len(axis) > 1 and i[k] in (0, len(axis) - 1):
                inward = axis[1] - axis[0] if i[k] == 0 else axis[-2] - axis[-1]
                start[k] += 0.25 * inward
        starts.append(start)
    return starts


@dataclass(frozen=True)
class _Local:
    forces: np.ndarray
    tip: np.ndarray
    residual: float


def _polish(
    forward: ChamberForward,
    target: np.ndarray,
    start: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    free: np.ndarray | None = None,
) -> tuple[_Local, np.ndarray]:
    """Bounded least squares from ``start`` over the ``free`` chambers (default all; the
    others stay at ``start``); the local minimum and the Jacobian (3, 3) there."""
    free = np.ones(3, dtype=bool) if free is None else free
    width = upper - lower
    memo: dict[bytes, np.ndarray] = {}
    base = np.clip(start, lower, upper)

    def full(x: np.ndarray) -> np.ndarray:
        forces = base.copy()
        forces[free] = x
        return forces

    def tip(forces: np.ndarray) -> np.ndarray:
        key = np.asarray(forces, dtype=float).tobytes()
        if key not in memo:
            memo[key] = forward.tip(forces)
        return memo[key]

    fit = least_squares(
        lambda x: tip(full(x)) - target,
        base[free],
        jac=lambda x: forward.jacobian(full(x), columns=free),
        bounds=(lower[free], upper[free]),
        method="trf",
        x_scale=width[free],
        xtol=1e-14,
        ftol=1e-14,
        gtol=1e-14,
        max_nfev=100,
    )
    forces = np.clip(full(fit.x), lower, upper)
    forces = np.where(forces - lower < ON_BOUND * width, lower, forces)
    forces = np.where(upper - forces < ON_BOUND * width, upper, forces)
    reached = tip(forces)
    local = _Local(forces, reached, float(np.linalg.norm(reached - target)))
    return local, forward.jacobian(forces)


def _least_force_on_curve(
    forward: ChamberForward,
    target: np.ndarray,
    local: _Local,
    jac: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    tolerance: float,
) -> _Local:
    """Where the Jacobian has a null direction, slide along it to the least total force in the
    box, hold the chambers that reach a bound there and polish the others; keep the move only
    if the residual stays within ``tolerance`` [m] of the first one."""
    _, singular, right = np.linalg.svd(jac)
    if singular[-1] > NULL_SHARE * singular[0]:
        return local
    null = right[-1] if right[-1].sum() > 0 else -right[-1]
    if null.sum() < 1e-6:
        return local  # the null direction does not change the total force
    moving = np.abs(null) > 1e-9
    room = np.full(3, np.inf)
    room[moving] = np.where(
        null[moving] > 0,
        (local.forces - lower)[moving] / null[moving],
        (local.forces - upper)[moving] / null[moving],
    )
    shift = float(room.min())
    if not shift > 0:
        return local
    held = np.isclose(room, shift, rtol=1e-9, atol=0.0)
    start = local.forces - shift * null
    start[held] = np.where(null[held] > 0, lower[held], upper[held])
    moved, _ = _polish(forward, target, start, lower, upper, free=~held)
    if moved.residual <= local.residual + tolerance and moved.forces.sum() < local.forces.sum():
        return moved
    return local


def invert_tip_3d(
    target: Sequence[float] | np.ndarray,
    *,
    forward: ChamberForward,
    lower: Sequence[float] | np.ndarray,
    upper: Sequence[float] | np.ndarray,
    chamber_area: float,
    grid: ChamberGrid | None = None,
    tolerance: float = 1e-9,
    max_starts: int = 4,
) -> Inverse3DResult:
    """The chamber forces in ``[lower, upper]`` that put the tip at ``target``, on the rod.

    Parameters
    ----------
    target : (3,) float
        Tip position, m (the clamp at the origin).
    forward : ChamberForward
        The rod at the tip load of the question.
    lower, upper : (3,) float
        The chamber-force box, N.
    chamber_area : float
        Bore area of one chamber, m^2 (the pressures are ``F / chamber_area``).
    grid : ChamberGrid, optional
        Tips on a chamber-force grid to start from (e.g. the sweep's at the nearest tip load);
        default: a grid of ``SEED_POINTS`` per chamber over the box, solved here.
    tolerance : float
        Largest residual of a reachable target, m.
    max_starts : int
        Most local least-squares runs (distinct basins of the grid distance).

    Returns
    -------
    Inverse3DResult
        ``status == "ok"`` with the least total force among the solutions found, or
        ``"unreachable"`` with the nearest reachable point.

    Raises
    ------
    UserError
        A target that is not three finite numbers, or an empty box.
    """
    target = np.asarray(target, dtype=float).reshape(-1)
    if target.shape != (3,) or not np.isfinite(target).all():
        raise UserError("--target", target.tolist(), "three finite numbers X,Y,Z in m")
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if not (upper > lower).all():
        raise UserError("sweep", [lower.tolist(), upper.tolist()], "chamber axes with stop > start")
    solves_before = forward.solves
    if grid is None:
        axes = tuple(np.linspace(lower[k], upper[k], SEED_POINTS) for k in range(3))
        grid, _ = solve_chamber_grid(
            forward.rod, forward.family, Fe=forward.Fe, forces=axes, settings=forward.settings
        )
        seed_solves = grid.tips[..., 0].size
    else:
        seed_solves = 0
    found: list[_Local] = []
    for start in _starts(grid, target, max_starts):
        local, jac = _polish(forward, target, start, lower, upper)
        local = _least_force_on_curve(forward, target, local, jac, lower, upper, tolerance)
        found.append(local)
    if not found:
        raise RuntimeError("no converged grid tip to start the inverse from")
    reachable = [s for s in found if s.residual <= tolerance]
    distinct: list[_Local] = []
    for solution in sorted(reachable, key=lambda s: s.forces.sum()):
        if all(
            np.abs(solution.forces - d.forces).max() > SAME_SOLUTION * (upper - lower).max()
            for d in distinct
        ):
            distinct.append(solution)
    if distinct:
        best, status = distinct[0], "ok"
    else:
        best, status = min(found, key=lambda s: s.residual), "unreachable"
    pressures = chamber_pressure(best.forces, chamber_area)
    return Inverse3DResult(
        status=status,
        Fe=forward.Fe,
        target=tuple(float(t) for t in target),  # type: ignore[arg-type]
        Fc1=float(best.forces[0]),
        Fc2=float(best.forces[1]),
        Fc3=float(best.forces[2]),
        pressure1=float(pressures[0]),
        pressure2=float(pressures[1]),
        pressure3=float(pressures[2]),
        x=float(best.tip[0]),
        y=float(best.tip[1]),
        z=float(best.tip[2]),
        residual=best.residual,
        rod_solves=forward.solves - solves_before + seed_solves,
        solutions=len(distinct),
    )


def inverse_3d_for_config(
    config: Config,
    *,
    Fe: float,
    target: Sequence[float] | np.ndarray,
    grid: ChamberGrid | None = None,
    tolerance: float = 1e-9,
    max_starts: int = 4,
) -> Inverse3DResult:
    """:func:`invert_tip_3d` for the robot, loads, solver and chamber box of ``config``.

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> axis = {"start": 0.0, "stop": 10.0, "step": 5.0}
    >>> config = parse_config({"robot": {"actuation": "moment+axial", "elements": 10},
    ...     "sweep": {"Fe": {"values": [0.0]}, "Fc1": axis, "Fc2": axis, "Fc3": axis}})
    >>> result = inverse_3d_for_config(config, Fe=0.0, target=(0.0, 0.0, -0.115))
    >>> result.status, round(result.Fc1 + result.Fc2 + result.Fc3, 3)  # (0.115/0.108 - 1) EA
    ('ok', 11.679)
    """
    rod = build_rod(config)
    family = load_family(config, rod, chambers=((1, "force"), (2, "force"), (3, "force")))
    lower, upper = chamber_box(config, rod)
    actuated = config.sweep.actuated_modules or [1]
    forward = ChamberForward(rod, family, Fe=Fe, settings=solver_settings(config))
    return invert_tip_3d(
        target,
        forward=forward,
        lower=lower,
        upper=upper,
        chamber_area=rod.modules[actuated[0] - 1].section.chamber_area,
        grid=grid,
        tolerance=tolerance,
        max_starts=max_starts,
    )


def polish_for_config(config: Config, *, Fe: float, target: Sequence[float] | np.ndarray,
                      start: np.ndarray) -> tuple[np.ndarray, float]:
    """The three chamber forces [N] of ``config``'s robot nearest ``target`` (x, y, z) [m]
    under ``Fe`` [N], by bounded least squares from ``start`` (a neighbouring robot's answer:
    the same branch), and the distance [m] the tip stays from the target."""
    rod = build_rod(config)
    family = load_family(config, rod, chambers=((1, "force"), (2, "force"), (3, "force")))
    lower, upper = chamber_box(config, rod)
    forward = ChamberForward(rod, family, Fe=Fe, settings=solver_settings(config))
    local, _ = _polish(forward, np.asarray(target, dtype=float), np.asarray(start, dtype=float),
                       lower, upper)
    return local.forces, local.residual
