"""The robot's motion under loads applied at t = 0: ``trajectory.nc``'s content.

The rod is the config's robot on the discrete rod (``rodsim.dynamics``: implicit midpoint or
generalised-alpha on SO(3), ``[simulate] scheme``, adaptive steps). Loading protocol:

- default: the robot starts straight and at rest; at t = 0 the chamber force Fc, the tip load
  Fe, gravity and the fixed loads of ``[load]`` are all switched on;
- ``from_static``: the robot starts at rest in its static equilibrium under Fc, gravity and
  the fixed loads (the discrete solver); at t = 0 the payload Fe is added (the study's order:
  shape first, then load).

Damping is the ratio ``zeta`` of the robot's first mode: mass-proportional Rayleigh damping
``alpha = 2 zeta omega_1``, with ``omega_1`` the lowest natural frequency of the straight,
unloaded robot (all six strain modes and rotary inertia).

The run goes in segments of :data:`SEGMENT_RECORDS` instants (:func:`rodsim.dynamics.integrate`);
handed a record folder, it keeps each one as it ends and goes on from the kept ones, so a
killed run resumes where it stopped, with the trajectory it would have had. After each segment
the records the whole run would take at the rate of its steps so far are held against the memory
budget (``[execution] memory_budget``, as the sweep's), and a run that would exceed it is
refused there, after its first segment, not after the machine's memory. Inside a segment the
compiled loop returns every :data:`rodsim.dynamics.CHUNK_RECORDS` instants (about 10 ms on
the default robot): a progress line moves on a terminal, and Ctrl-C or SIGTERM ends the run
there, the segment so far kept.

A run whose steps collapse, the error asking for a step below :data:`COLLAPSE` of the period
of the robot's fastest mode, ends with that said: an implicit scheme is stable at any step,
so steps far below every period of the robot mean loads that move it faster than it can
respond (``--Fc 1e6``), not a mode to resolve.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Iterator

import numpy as np
import xarray as xr

from pipelines.config import Config
from pipelines.config.budget import memory_limit
from pipelines.errors import Interrupted, UserError
from pipelines.execution.executor import check_stop, graceful_interrupts, stop_requested
from pipelines.execution.progress import ProgressLine
from pipelines.files.records import RecordFolder
from pipelines.model import build_rod, load_family, solver_settings
from pipelines.version import __version__
from rodsim import Rod, solve
from rodsim.checkpoint import RECORDS, Checkpoint, Segment
from rodsim.dynamics import (
    Damping,
    DynamicsSettings,
    LoadHistory,
    RodState,
    Trajectory,
    integrate,
)
from rodsim.modes import natural_frequencies

_SCHEMES = {
    "midpoint": "implicit midpoint on SO(3), adaptive steps",
    "generalized_alpha": "generalised-alpha on SO(3) (rho_inf = {:g}), adaptive steps",
}
#: Steps at least this many per run, for a smooth tip history: ``max_step = t_end / SAMPLES``.
SAMPLES = 500
#: Recorded instants (one per step) per kept segment of a run: a kill loses at most this many
#: steps (the default robot takes about 4000 in 0.35 s).
SEGMENT_RECORDS = 4096
#: The least step, as a fraction of the period of the robot's fastest mode (straight,
#: unloaded): on the default robot 3.3e-8 s, 17 times below its first step (5.7e-7 s) and
#: 1000 times below its steps once moving; ``--Fc 1e6`` asks for 1e-8 s within 0.5 ms.
COLLAPSE = 1e-4


@dataclasses.dataclass(frozen=True)
class SimulationCase:
    """One ``softreach simulate`` run, resolved and checked.

    Attributes
    ----------
    tip_load, chamber_force : float
        Fe and Fc, N.
    t_end : float
        Simulated time, s.
    damping : float
        Damping ratio of the first mode, dimensionless.
    from_static : bool
        Start in the static equilibrium under Fc (Fe added at t = 0) instead of straight.
    """

    tip_load: float
    chamber_force: float
    t_end: float
    damping: float
    from_static: bool


def check_case(
    config: Config,
    *,
    tip_load: float,
    chamber_force: float,
    t_end: float | None = None,
    damping: float | None = None,
    from_static: bool = False,
) -> SimulationCase:
    """The run's inputs, with ``t_end`` and ``damping`` from ``[simulate]`` where not given.

    Raises
    ------
    UserError
        Under ``--Fe``, ``--Fc``, ``--t-end`` or ``--damping`` for a value out of range.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> check_case(default_config(), tip_load=3.0, chamber_force=5.0).t_end
    1.0
    >>> check_case(default_config(), tip_load=3.0, chamber_force=5.0, t_end=0.0)
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: --t-end = 0.0: a finite time > 0 in s
    """
    for key, value, what in (("--Fe", tip_load, "tip load in N"),
                             ("--Fc", chamber_force, "chamber force in N")):
        if not math.isfinite(value):
            raise UserError(key, value, f"a finite {what}")
    t_end = config.simulate.t_end if t_end is None else t_end
    damping = config.simulate.damping if damping is None else damping
    if not (math.isfinite(t_end) and t_end > 0):
        raise UserError("--t-end", t_end, "a finite time > 0 in s")
    if not (math.isfinite(damping) and damping >= 0):
        raise UserError("--damping", damping, "a finite damping ratio >= 0 (1: critical)")
    return SimulationCase(
        float(tip_load), float(chamber_force), float(t_end), float(damping), bool(from_static)
    )


def _start(config: Config, rod: Rod, case: SimulationCase) -> tuple[LoadHistory, RodState, str]:
    """The load history, the initial state and the protocol in words."""
    family = load_family(config, rod)
    full = (case.tip_load, case.chamber_force)
    if not case.from_static:
        protocol = (
            "The robot starts straight and at rest; at t = 0 the chamber force Fc, the tip "
            "load Fe, gravity and the fixed loads are switched on together."
        )
        return LoadHistory(family, [0.0], [full]), RodState.at_rest(rod), protocol
    settings = dataclasses.replace(solver_settings(config), method="discrete")
    shaped = solve(rod, family.at((0.0, case.chamber_force)), settings=settings)
    if not shaped.converged:
        raise UserError(
            "--Fc", case.chamber_force,
            f"a chamber force with a static equilibrium to start from ({shaped.message})",
        )
    protocol = (
        "The robot starts at rest in its static equilibrium under the chamber force Fc, "
        "gravity and the fixed loads (discrete rod solver); at t = 0 the tip load Fe is added."
    )
    history = LoadHistory(family, [0.0, 0.0], [(0.0, case.chamber_force), full])
    return history, RodState.at_rest(rod, shaped), protocol


@dataclasses.dataclass(frozen=True, eq=False)
class _Simulation:
    """A case set up on the config's robot: what its run and its trajectory need.

    Attributes
    ----------
    rod : Rod
    history : LoadHistory
        The loads in time (N, from t = 0 s).
    initial : RodState
        The start.
    damping : Damping
        Mass-proportional, ``alpha`` in 1/s.
    settings : DynamicsSettings
    omega : float
        The first natural frequency of the straight unloaded robot, rad/s.
    fastest : float
        Its highest natural frequency, rad/s (the steps' collapse is measured by it).
    protocol : str
        The loading protocol in words.
    """

    rod: Rod
    history: LoadHistory
    initial: RodState
    damping: Damping
    settings: DynamicsSettings
    omega: float
    fastest: float
    protocol: str


def _set_up(config: Config, case: SimulationCase) -> _Simulation:
    """The robot, loads, start, damping and integration settings of ``case``."""
    rod = build_rod(config)
    history, initial, protocol = _start(config, rod, case)
    frequencies = natural_frequencies(rod, count=6 * rod.elements)
    omega, fastest = float(frequencies[0]), float(frequencies[-1])
    settings = DynamicsSettings(scheme=config.simulate.scheme,
                                spectral_radius=config.simulate.spectral_radius,
                                tolerance=config.simulate.tolerance,
                                max_step=case.t_end / SAMPLES,
                                min_step=COLLAPSE * 2.0 * math.pi / fastest)
    return _Simulation(rod, history, initial, Damping.ratio(case.damping, omega), settings,
                       omega, fastest, protocol)


def _segments(
    simulation: _Simulation, case: SimulationCase, *, resume: Checkpoint | None = None,
    progress: ProgressLine | None = None,
) -> Iterator[Segment]:
    """The run's segments of :data:`SEGMENT_RECORDS` instants, from the start or from
    ``resume`` (a kept segment's checkpoint) to ``case.t_end``; a stop request ends the run
    with the segment so far.

    Raises
    ------
    UserError
        Under ``--Fe, --Fc``: loads under which the rod's motion cannot be followed (its steps
        collapse, Newton fails, the stretch law has no solution).
    """

    def monitor(time: float) -> bool:
        if progress is not None:
            progress.update(time, f"t = {time:.4g} of {case.t_end:g} s")
        return stop_requested()

    parts = integrate(simulation.rod, simulation.history, t_end=case.t_end,
                      initial=simulation.initial if resume is None else None,
                      damping=simulation.damping, settings=simulation.settings, resume=resume,
                      segment=SEGMENT_RECORDS, monitor=monitor)
    try:
        yield from parts
    except RuntimeError as error:
        raise UserError(
            "--Fe, --Fc", (case.tip_load, case.chamber_force),
            f"loads whose motion the rod can follow ({error}; min_step is {COLLAPSE:g} of the "
            "period of the robot's fastest mode)",
        ) from None


def _kept_segments(case: SimulationCase, records: RecordFolder) -> list[Segment]:
    """The kept segments ``0, 1, ...`` up to the first one missing or damaged (it and the rest
    are done again). The folder is the stage's for exactly these inputs (its key), and a run is
    deterministic, so each kept segment is the one the run would take there."""
    kept: list[Segment] = []
    for index in itertools.count():
        stored = records.load(index)
        try:
            segment = None if stored is None else Segment.from_arrays(stored)
        except (ValueError, TypeError):
            segment = None
        if segment is None:
            break
        kept.append(segment)
        if segment.checkpoint.time >= case.t_end:
            break
    return kept


def run_simulation(
    config: Config, case: SimulationCase, *, records: RecordFolder | None = None
) -> xr.Dataset:
    """Simulate ``case`` on the robot of ``config``; the trajectory as a Dataset
    (schema: ``docs/CONTRACTS.md``, trajectory.nc).

    Parameters
    ----------
    config : Config
        The robot (``[robot]``, ``[load]``, ``[solver]``) and ``[simulate]``.
    case : SimulationCase
        Fe, Fc [N], t_end [s], the damping ratio and the start.
    records : RecordFolder, optional
        Where each segment of the run is kept the moment it ends; the segments already kept
        there are not simulated again, so a killed run resumes where it stopped, with the
        same trajectory (:func:`pipelines.stages.simulate_stage` passes one owned by these
        inputs).

    Raises
    ------
    UserError
        Loads under which the rod's motion cannot be followed.
    pipelines.errors.Interrupted
        Ctrl-C or SIGTERM; it says how much simulated time was kept.
    """
    started = time.perf_counter()
    done: list[Segment] = []
    try:
        with graceful_interrupts():
            simulation = _set_up(config, case)
            if records is not None:
                done += _kept_segments(case, records)
            if done:
                print(f"simulate: the first {done[-1].checkpoint.time:.6g} s kept by an "
                      "earlier, stopped run of these inputs; going on from there", flush=True)
            check_stop()
            with ProgressLine("simulate", total=case.t_end) as progress:
                for segment in _segments(simulation, case, progress=progress,
                                        resume=done[-1].checkpoint if done else None):
                    if records is not None:
                        records.save(len(done), segment.to_arrays())
                    done.append(segment)
                    _check_budget(config, case, done)
                    check_stop()  # after a segment a stop cut short, or between two
    except KeyboardInterrupt:
        reached = done[-1].checkpoint.time if done else 0.0
        kept = (
            f"the first {reached:.6g} s of the {case.t_end:g} s simulated are kept in "
            f"{records.folder}; the same command resumes from there"
            if records is not None
            else "nothing was kept (an in-memory simulation)"
        )
        raise Interrupted(kept) from None
    run = Trajectory.joined(done, wall_time=time.perf_counter() - started)
    return trajectory_dataset(config, case, run, length=simulation.rod.length,
                              omega=simulation.omega, damping=simulation.damping,
                              protocol=simulation.protocol, wall_time=run.wall_time)


#: Copies of the records a run holds at once: its segments and the joined trajectory.
RECORD_COPIES = 2


def _check_budget(config: Config, case: SimulationCase, done: list[Segment]) -> None:
    """UserError under ``--t-end`` when the whole run, at the rate of its recorded instants so
    far, would hold more than the memory budget (``[execution] memory_budget``, else a quarter
    of the machine's RAM, as the sweep's)."""
    start, reached = float(done[0].time[0]), float(done[-1].checkpoint.time)
    if reached <= start or reached >= case.t_end:
        return
    instants = sum(len(s.time) for s in done)
    per_instant = sum(np.asarray(getattr(done[0], n)).nbytes for n in RECORDS) / len(done[0].time)
    projected = instants * (case.t_end - start) / (reached - start)
    estimate = RECORD_COPIES * projected * per_instant
    limit, source = memory_limit(config.execution.memory_budget)
    if estimate > limit:
        raise UserError(
            "--t-end", case.t_end,
            f"a run within the memory budget: {instants} steps covered {reached - start:.3g} s "
            f"(the loads set their size), so {case.t_end:g} s takes about {projected:.3g} "
            f"steps, {estimate / 1e9:.3g} GB > {limit / 1e9:.3g} GB ({source})",
        )


def trajectory_dataset(
    config: Config,
    case: SimulationCase,
    run: Trajectory,
    *,
    length: float,
    omega: float,
    damping: Damping,
    protocol: str,
    wall_time: float,
) -> xr.Dataset:
    """A :class:`rodsim.dynamics.Trajectory` in the trajectory.nc layout."""
    tip = run.tip
    nodes = run.positions.shape[1]

    def var(dims, values, units: str, long_name: str) -> tuple:
        return dims, np.asarray(values), {"units": units, "long_name": long_name}

    data = {
        "x": var(("time",), tip[:, 0], "m", "tip x"),
        "y": var(("time",), tip[:, 1], "m", "tip y"),
        "z": var(("time",), tip[:, 2], "m", "tip z"),
        "centerline": var(("time", "node", "xyz"), run.positions, "m", "node positions"),
        "kinetic_energy": var(("time",), run.kinetic_energy, "J", "kinetic energy"),
        "potential_energy": var(
            ("time",), run.potential_energy, "J",
            "elastic energy plus the potential -F.x of the dead forces at that time's loads",
        ),
        "dissipated_energy": var(
            ("time",), run.dissipated_energy, "J", "energy taken out by damping since t = 0"
        ),
        "step_size": var(("time",), run.step_sizes, "s", "length of the step ending here"),
    }
    coords = {
        "time": ("time", run.time, {"units": "s", "long_name": "time"}),
        "node": ("node", np.arange(nodes), {"units": "1", "long_name": "node (0 = clamp)"}),
        "xyz": ("xyz", ["x", "y", "z"], {"long_name": "lab axis"}),
    }
    attrs = {
        "title": "Motion of the robot under loads applied at t = 0",
        "config": config.to_json(),
        "softreach_version": __version__,
        "Fe": case.tip_load,
        "Fc": case.chamber_force,
        "t_end": case.t_end,
        "damping_ratio": case.damping,
        "mass_damping": damping.mass,
        "first_frequency": omega,
        "from_static": int(case.from_static),
        "loading_protocol": protocol,
        "scheme": _SCHEMES[config.simulate.scheme].format(config.simulate.spectral_radius),
        "tolerance": config.simulate.tolerance,
        "length": length,
        "elements": config.elements(),
        "steps": run.steps,
        "rejected_steps": run.rejected,
        "newton_iterations": run.newton_iterations,
        "wall_time": wall_time,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
