"""The bands of the workspace: every drawn robot swept over the study's grid.

Each drawn robot (:func:`pipelines.uncertainty.samples.draw`) is one task, solved by the
sweep's own protocol (:func:`pipelines.sweep.solve.solve_chunk`: pressurised from the
straight robot through the chamber grid, then loaded in Fe), its tips alone kept; so a band
does not depend on how the samples were cut into tasks. At each case the band is the
empirical ``(1 - level) / 2`` and ``(1 + level) / 2`` quantiles of the samples' ``ux, uy, uz``
over those that converged, and ``stable_fraction`` the share of all samples certified stable
there.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipelines.config import Config, axes_of, chamber_grid, study_axes
from pipelines.execution.executor import executor_for, graceful_interrupts
from pipelines.execution.progress import progress_unordered
from pipelines.files.netcdf import Field
from pipelines.model import build_rod
from pipelines.sweep.solve import INLINE_BELOW, Chunk, solve_chunk
from pipelines.uncertainty.samples import draw
from rodsim import Status

__all__ = ["SampleTips", "band_contents", "volume_bands"]


@dataclass(frozen=True)
class SampleTips:
    """The drawn robots' tips on the study's grid: ``tips`` (samples, *grid, 3) displacements,
    m, NaN where a case did not converge; ``stable`` (samples, *grid) of bool."""

    tips: np.ndarray
    stable: np.ndarray


def _sample_tips(configs: list[Config], *, scheduler: str | None, workers: int | None,
                 show_progress: bool) -> tuple[np.ndarray, np.ndarray]:
    """Each drawn robot's tip displacements (samples, Fe, paths, 3), m, NaN where a case did
    not converge, and whether each case is stable (samples, Fe, paths)."""
    tip_loads = axes_of(configs[0], "load")[0].values
    chunks = [Chunk(c.to_json(), tip_loads, chamber_grid(c)) for c in configs]
    parts: list = [None] * len(chunks)
    with graceful_interrupts(), executor_for(len(chunks), scheduler, workers) as executor:
        for index, part in progress_unordered(executor, solve_chunk, chunks,
                                              label="uncertainty", show=show_progress):
            parts[index] = part
    straight = np.array([build_rod(c).rest_tip for c in configs])
    tips = np.stack([p["centerline"][:, :, -1, :] for p in parts]) - straight[:, None, None]
    converged = np.stack([p["status"] == Status.CONVERGED for p in parts])
    stable = converged & (np.stack([p["unstable_modes"] for p in parts]) == 0)
    return np.where(converged[..., None], tips, np.nan), stable


def band_contents(config: Config, *, scheduler: str | None = None,
                  show_progress: bool = True
                  ) -> tuple[dict[str, Field], dict[str, object], SampleTips]:
    """workspace.nc's band fields on the study's grid (``ux_low``, ``ux_high``, ``uy_low``,
    ..., m; ``stable_fraction``) and attributes (the inputs, samples, level) of ``config``'s
    ``[uncertainty]``, and the samples' tips (for the bands of what is computed from them).

    Raises
    ------
    UserError
        As :func:`pipelines.uncertainty.samples.draw`.
    pipelines.errors.Interrupted
        Ctrl-C or SIGTERM (nothing of the samples is kept: a band is one stage's work).
    """
    drawn = draw(config)
    spec = config.uncertainty
    workers = config.execution.workers
    if workers is None and spec.samples * config.sweep.cases() < INLINE_BELOW:
        workers = 1  # as the sweep: fewer cases solve faster than a process pool starts
    tips, stable = _sample_tips(drawn.configs, scheduler=scheduler or config.execution.scheduler,
                                workers=workers, show_progress=show_progress)
    axes = study_axes(config)
    dims = tuple(a.name for a in axes)
    shape = tuple(len(a.values) for a in axes)
    low, high = np.nanquantile(tips, [(1 - spec.level) / 2, (1 + spec.level) / 2], axis=0)
    percent = f"{100 * spec.level:g} %"
    fields: dict[str, Field] = {}
    for k, axis in enumerate("xyz"):
        for side, values in (("low", low), ("high", high)):
            fields[f"u{axis}_{side}"] = Field(dims, values[..., k].reshape(shape), {
                "long_name": f"{'lower' if side == 'low' else 'upper'} end of the {percent} "
                             f"band of u{axis} over the uncertain inputs", "units": "m"})
    fields["stable_fraction"] = Field(dims, stable.mean(axis=0).reshape(shape), {
        "long_name": "share of the drawn robots certified stable at the case", "units": "1"})
    fields["converged_fraction"] = Field(
        dims, np.isfinite(tips[..., 0]).mean(axis=0).reshape(shape),
        {"long_name": "share of the drawn robots that converged at the case (the band is "
                      "over those)", "units": "1"})
    attrs = {"uncertainty": json.dumps(spec.describe()),
             "uncertainty_inputs": json.dumps(drawn.labels),
             "uncertainty_fixed": json.dumps(drawn.fixed),
             "uncertainty_method": "scrambled Sobol points through each input's inverse "
                                   "distribution; empirical quantiles of the drawn robots' tips"}
    return fields, attrs, SampleTips(tips.reshape((len(tips), *shape, 3)),
                                     stable.reshape((len(tips), *shape)))


def volume_bands(summary: dict[str, Any], workspace: Any, samples: SampleTips,
                 level: float) -> dict[str, Any]:
    """``reach3d.json``'s summary with, per tip load, the band of the reachable volume over
    the drawn robots: ``volume_low``, ``volume_high`` [m^3] (and ``_cm3``), the empirical
    quantiles over the samples whose boundary is valid there, ``volume_valid_fraction``
    their share (:func:`pipelines.sweep.reach3d.reach_from_workspace` of each sample's tips
    on the nominal ``workspace``'s grid; a volume does not move with the tips' origin)."""
    from pipelines.sweep.reach3d import CM3, reach_from_workspace

    volumes = []
    for tips, stable in zip(samples.tips, samples.stable, strict=True):
        ws = workspace.copy()
        for k, axis in enumerate("xyz"):
            ws[axis] = (ws["ux"].dims, tips[..., k])
        ws["converged"] = (ws["ux"].dims, np.isfinite(tips[..., 0]).astype(np.int8))
        ws["stable"] = (ws["ux"].dims, stable.astype(np.int8))
        found = reach_from_workspace(ws)
        volumes.append([np.nan if x["volume"] is None else x["volume"] for x in found["loads"]])
    volumes = np.array(volumes)
    loads = []
    for k, load in enumerate(summary["loads"]):
        valid = volumes[np.isfinite(volumes[:, k]), k]
        low, high = (np.quantile(valid, [(1 - level) / 2, (1 + level) / 2]) if valid.size
                     else (None, None))
        loads.append({**load, "volume_low": None if low is None else float(low),
                      "volume_high": None if high is None else float(high),
                      "volume_low_cm3": None if low is None else float(low) / CM3,
                      "volume_high_cm3": None if high is None else float(high) / CM3,
                      "volume_valid_fraction": float(valid.size / len(volumes))})
    return {**summary, "loads": loads, "volume_band_level": level}
