"""The FEM renders of one report share one colour scale, read from the meshes' displacements."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import meshio
import numpy as np
import pytest

import reports.render3d
from reports.data import load_run
from reports.page.renders import write_renders

ROUND = (1.0, 2.0, 2.5, 5.0)
"""Tick spacings a round colour bar may have, times a power of ten."""


def _peak_mm(vtu: Path) -> float:
    """Largest |u| of a mesh's ``displacement`` point field [mm], read with meshio."""
    u = np.asarray(meshio.read(vtu).point_data["displacement"], dtype=float)
    return float(np.linalg.norm(u, axis=1).max()) * 1e3


@pytest.mark.slow  # three renders: 7 s
def test_the_fem_renders_of_a_report_share_one_colour_scale(
    run_factory: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    data = load_run(run_factory(fit=False))
    ranges: list[tuple[float, float]] = []
    finish = reports.render3d.finish

    def spy(plotter: Any, path: Path, title: str, **options: Any) -> None:
        ranges.append(tuple(plotter.scalar_bar.GetLookupTable().GetRange()))
        finish(plotter, path, title, **options)

    monkeypatch.setattr(reports.render3d, "finish", spy)
    entries, errors = write_renders(data, tmp_path, ("png",))
    shown = [vtu for vtu in data.vtu_files if any(vtu.name in e.title for e in entries)]
    peaks = [_peak_mm(vtu) for vtu in shown]
    assert not errors and len(entries) == len(ranges) == len(shown) == 3
    assert len(set(np.round(peaks, 6))) == 3, "the meshes rendered differ in |u|"
    low, high = ranges[0]
    assert all(r == ranges[0] for r in ranges), ranges
    # from 0 to the largest |u| of all the meshes, rounded up to a round number
    assert low == 0.0 and max(peaks) <= high < 1.5 * max(peaks)
    step = high / (reports.render3d.displacement_scale(data, shown).labels - 1)
    mantissa = step / 10.0 ** np.floor(np.log10(step))
    assert any(np.isclose(mantissa, r) for r in ROUND), step
    for entry in entries:
        assert f"colour scale shared by all FEM renders: 0–{high:g} mm" in entry.caption


def test_the_shared_colour_scale_covers_every_mesh_at_round_ticks(
    run_factory: Callable[..., Path],
) -> None:
    data = load_run(run_factory(fit=False))
    peaks = [_peak_mm(vtu) for vtu in data.vtu_files]
    scale = reports.render3d.displacement_scale(data, data.vtu_files)
    assert max(peaks) <= scale.high < 1.5 * max(peaks)
    step = scale.high / (scale.labels - 1)
    mantissa = step / 10.0 ** np.floor(np.log10(step))
    assert any(np.isclose(mantissa, r) for r in ROUND), step
    assert scale.fmt % step == f"{step:g}"  # labels at as many decimals as the step needs


def test_the_colour_scale_of_one_mesh_is_its_own(run_factory: Callable[..., Path]) -> None:
    data = load_run(run_factory(fit=False))
    for vtu in data.vtu_files:
        scale = reports.render3d.displacement_scale(data, [vtu])
        assert _peak_mm(vtu) <= scale.high < 1.5 * _peak_mm(vtu)
