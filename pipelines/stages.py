"""Each stage of the study as one call: config or files in, result files out (atomically)."""

from __future__ import annotations

from pathlib import Path

import xarray as xr

from pipelines.atomic import atomic_path
from pipelines.config import Config
from pipelines.errors import UserError

WORKSPACE = "workspace.nc"
VALIDATION = "validation.nc"
FIT = "fit.json"


def write_dataset(dataset: xr.Dataset, path: Path) -> Path:
    """Write a Dataset as NetCDF so that ``path`` appears only when complete."""
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp)
    return path


def sweep_stage(config: Config, out: Path, scheduler: str | None = None) -> Path:
    """Solve the sweep grid and write ``out/workspace.nc``."""
    from pipelines.sweep import run_sweep

    dataset = run_sweep(config, scheduler=scheduler)
    return write_dataset(dataset, out / WORKSPACE)


def fit_stage(workspace: Path, out: Path, *, order: int | str, max_order: int) -> Path:
    """Fit the surrogates of ``workspace`` and write ``out/fit.json`` and ``coefficients.csv``."""
    from pipelines.fit import fit_workspace
    from pipelines.fit_files import write_fit

    if not workspace.is_file():
        raise UserError("WORKSPACE", str(workspace), "an existing workspace.nc file")
    with xr.open_dataset(workspace) as dataset:
        result = fit_workspace(
            dataset.load(), order=order, max_order=max_order, source=str(workspace)
        )
    fit_json, _ = write_fit(result, out)
    return fit_json


def validate_stage(config: Config, out: Path) -> Path:
    """FEM check of the configured points against ``out/workspace.nc``; writes validation.nc."""
    from pipelines.validate import run_validation

    workspace = out / WORKSPACE
    if not workspace.is_file():
        raise UserError(
            "--out", str(out), f"a run folder with {WORKSPACE} (run `softreach sweep` first)"
        )
    return run_validation(config, workspace, out)


def report_stage(run_dir: Path) -> Path:
    """Write ``run_dir/report/index.html`` from the result files in ``run_dir``."""
    from reports import build_report

    return build_report(run_dir)


def inverse_for_config(config: Config, tip_load: float, target_x: float, order: int | str):
    """Chamber force putting the tip at ``target_x`` (m) under ``tip_load`` (N) for ``config``.

    Sweeps the configured grid in memory, fits the surrogate of ``ux`` for the first guess
    and refines it with the rod solver; raises ``pipelines.inverse.Unreachable`` outside the
    workspace. For a finished run folder use ``pipelines.inverse_run.inverse_for_run``, which
    reuses its ``fit.json`` instead.
    """
    from pipelines.fit import fit_workspace
    from pipelines.inverse import invert_tip_x
    from pipelines.model import rest_tip_x, rod_forward
    from pipelines.sweep import run_sweep

    dataset = run_sweep(config, show_progress=False)
    fit = fit_workspace(dataset, order=order, max_order=config.fit.max_order)
    return invert_tip_x(
        tip_load,
        target_x,
        fit,
        forward=rod_forward(config),
        x_rest=rest_tip_x(config),
        chamber_area=float(dataset.attrs["chamber_area"]),
    )
