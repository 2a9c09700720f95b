"""An implicit run cut into segments and resumed from their checkpoints is the run that never
stopped, bit for bit."""

import io

import numpy as np
import pytest

from rodsim import LoadFamily, Loads, Module, Rod, Section
from rodsim.checkpoint import Checkpoint, Segment
from rodsim.dynamics import (
    CHUNK_RECORDS,
    Damping,
    DynamicsSettings,
    LoadHistory,
    Trajectory,
    integrate,
    simulate,
)

from .conftest import HORIZONTAL

#: Like tests/rodsim/test_dynamics.py: the first implicit run compiles its kernels (half a
#: minute cold), so these run in the slow tier (`make test-slow`).
pytestmark = pytest.mark.slow

#: What a trajectory records, and how the integration went.
RECORDED = ("time", "positions", "kinetic_energy", "potential_energy", "dissipated_energy",
            "step_sizes")
COUNTED = ("steps", "rejected", "newton_iterations", "jacobians")
#: A tip load stepped on at 0.05 s, ramped to 0.04 s later and eased off: breaks to land on,
#: a jump that restarts the accelerations, steps rejected and tangents rebuilt.
HISTORY = LoadHistory(
    LoadFamily((Loads(tip_force=[0.0, 0.0, -1.0]),)),
    [0.0, 0.05, 0.05, 0.09, 0.15],
    [[0.0], [0.0], [0.02], [0.05], [0.01]],
)
T_END = 0.2


def small_rod() -> Rod:
    """A horizontal cantilever of 6 elements (EI = 1 N m^2, rho A = 1 kg/m, L = 1 m)."""
    section = Section.isotropic(bending=1.0, torsion=1.0, axial=1e5, shear=1e5, linear_density=1.0)
    return Rod((Module(1.0, 6, section),), base_directors=HORIZONTAL)


def cut_at_every_segment(rod: Rod, segment: int, **options) -> tuple[Trajectory, int]:
    """The run stopped after each segment and resumed from its checkpoint, and how many
    segments it took."""
    parts, checkpoint = [], None
    while True:
        part = next(integrate(rod, HISTORY, t_end=T_END, resume=checkpoint, segment=segment,
                              **options), None)
        if part is None:
            return Trajectory.joined(parts), len(parts)
        parts.append(part)
        checkpoint = part.checkpoint


def assert_bit_identical(run: Trajectory, whole: Trajectory) -> None:
    for name in RECORDED:
        assert np.array_equal(getattr(run, name), getattr(whole, name), equal_nan=True), name
    for name in COUNTED:
        assert getattr(run, name) == getattr(whole, name), name
    assert np.array_equal(run.final.velocities, whole.final.velocities)
    assert np.array_equal(run.final.angular_velocities, whole.final.angular_velocities)


@pytest.mark.parametrize(
    ("settings", "damping"),
    [
        (DynamicsSettings(tolerance=1e-7), Damping(mass=1.0, stiffness=1e-4)),
        (DynamicsSettings(scheme="generalized_alpha", tolerance=1e-7), Damping(mass=1.0)),
    ],
    ids=["midpoint", "generalized_alpha"],
)
def test_a_run_stopped_every_7_records_and_resumed_is_the_uninterrupted_run(settings, damping):
    rod = small_rod()
    whole = simulate(rod, HISTORY, t_end=T_END, settings=settings, damping=damping)
    run, pieces = cut_at_every_segment(rod, 7, settings=settings, damping=damping)
    assert pieces == -(-(len(whole.time) - 1) // 7)  # every boundary was a stop
    assert_bit_identical(run, whole)


@pytest.mark.parametrize(
    ("scheme", "record_every"),
    [("midpoint", 1), ("generalized_alpha", 1), ("generalized_alpha", 3)],
)
def test_a_run_with_pyelasticas_damper_resumes_bit_for_bit(scheme, record_every):
    # the damper's decay makes the kinetic energy that the steps carry differ in its last bits
    # from the one of the decayed rates (here in both schemes): the checkpoint carries it
    rod = small_rod()
    settings = DynamicsSettings(scheme=scheme, tolerance=1e-8, max_step=1e-3,
                                record_every=record_every)
    damping = Damping(analytical=20.0)
    whole = simulate(rod, HISTORY, t_end=T_END, settings=settings, damping=damping)
    run, _ = cut_at_every_segment(rod, 7, settings=settings, damping=damping)
    assert_bit_identical(run, whole)


def test_a_segment_kept_as_an_npz_file_goes_on_as_the_one_in_memory():
    rod = small_rod()
    first = next(integrate(rod, HISTORY, t_end=T_END, segment=20))
    buffer = io.BytesIO()
    np.savez(buffer, **first.to_arrays())
    buffer.seek(0)
    with np.load(buffer, allow_pickle=False) as stored:
        kept = Segment.from_arrays({name: stored[name] for name in stored.files})
    rest = list(integrate(rod, HISTORY, t_end=T_END, resume=kept.checkpoint))
    assert_bit_identical(Trajectory.joined([kept, *rest]), simulate(rod, HISTORY, t_end=T_END))


def test_a_run_resumed_at_its_end_has_nothing_left_to_do():
    rod = small_rod()
    *_, last = integrate(rod, HISTORY, t_end=T_END, segment=50)
    assert last.checkpoint.time == T_END
    assert list(integrate(rod, HISTORY, t_end=T_END, resume=last.checkpoint)) == []


def test_a_checkpoint_goes_on_only_in_its_own_scheme_and_rod():
    rod = small_rod()
    checkpoint = next(integrate(rod, HISTORY, t_end=T_END, segment=5)).checkpoint
    other = DynamicsSettings(scheme="generalized_alpha")
    with pytest.raises(ValueError, match="cannot go on"):
        integrate(rod, HISTORY, t_end=T_END, settings=other, resume=checkpoint)
    section = rod.modules[0].section
    longer = Rod((Module(1.0, 8, section),), base_directors=HORIZONTAL)
    with pytest.raises(ValueError, match="cannot go on"):
        integrate(longer, HISTORY, t_end=T_END, resume=checkpoint)


def test_position_verlet_is_not_resumable():
    with pytest.raises(ValueError, match="not resumable"):
        integrate(small_rod(), HISTORY, t_end=T_END,
                  settings=DynamicsSettings(scheme="verlet", time_step=1e-5))


def test_a_damaged_checkpoint_is_refused_when_read_back():
    arrays = next(integrate(small_rod(), HISTORY, t_end=T_END, segment=5)).to_arrays()
    missing = {k: v for k, v in arrays.items() if k != "checkpoint_tangent"}
    with pytest.raises(ValueError, match="tangent"):
        Segment.from_arrays(missing)
    cut = {**arrays, "checkpoint_velocities": arrays["checkpoint_velocities"][:-1]}
    with pytest.raises(ValueError, match="velocities"):
        Segment.from_arrays(cut)
    with pytest.raises(ValueError, match="scheme"):
        Checkpoint.from_arrays({k[11:]: v for k, v in arrays.items()
                                if k.startswith("checkpoint_")} | {"scheme": np.array("euler")})


def test_a_monitor_that_asks_to_stop_ends_the_run_mid_segment_and_it_resumes_bit_for_bit():
    rod = small_rod()
    settings = DynamicsSettings(max_step=1e-4)  # 2000 steps
    whole = simulate(rod, HISTORY, t_end=T_END, settings=settings)
    assert len(whole.time) > 3 * CHUNK_RECORDS + 1  # the run is longer than the stop
    seen: list[float] = []

    def third_call_stops(time: float) -> bool:
        seen.append(time)
        return len(seen) == 3

    parts = list(integrate(rod, HISTORY, t_end=T_END, settings=settings,
                           monitor=third_call_stops))
    assert len(parts) == 1 and len(parts[0].time) == 1 + 3 * CHUNK_RECORDS  # start + 3 calls
    assert seen == sorted(seen) and seen[-1] == parts[0].checkpoint.time < T_END
    rest = list(integrate(rod, HISTORY, t_end=T_END, settings=settings,
                          resume=parts[0].checkpoint))
    assert_bit_identical(Trajectory.joined([*parts, *rest]), whole)


def test_steps_that_collapse_below_min_step_end_the_run_with_that_said():
    rod = small_rod()
    whole = simulate(rod, HISTORY, t_end=T_END)
    # a least step above the median one: the error estimate asks for steps below it
    settings = DynamicsSettings(min_step=float(np.nanmedian(whole.step_sizes)))
    with pytest.raises(RuntimeError, match="the error estimate asks for smaller steps"):
        simulate(rod, HISTORY, t_end=T_END, settings=settings)


def test_a_step_cut_short_to_land_on_a_load_break_is_not_a_collapse():
    # two breaks 1e-9 s apart: the step landing on the second is 1e-9 s, far below min_step
    close = LoadHistory(HISTORY.family, [0.0, 0.05, 0.05 + 1e-9, 0.2], [[0.0], [0.0], [0.02],
                                                                          [0.02]])
    run = simulate(small_rod(), close, t_end=T_END, settings=DynamicsSettings(min_step=1e-6))
    assert run.time[-1] == T_END and np.nanmin(run.step_sizes) < 1e-8
