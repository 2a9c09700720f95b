"""Each stage of the study as one call: config or files in, result files out (atomically)."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import xarray as xr

from pipelines.atomic import atomic_path
from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.version import __version__

WORKSPACE = "workspace.nc"
VALIDATION = "validation.nc"
FIT = "fit.json"


def write_dataset(dataset: xr.Dataset, path: Path) -> Path:
    """Write a Dataset as NetCDF so that ``path`` appears only when complete."""
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp)
    return path


#: The config sections each stage's results depend on (the execution section is not among
#: them: results do not depend on where or how the work was cut).
STAGE_SECTIONS = {
    "sweep": ("robot", "load", "sweep", "solver"),
    "validate": ("robot", "load", "sweep", "solver", "fem"),
}


def stage_key(stage: str, config: Config) -> str:
    """Hash of what a stage's results depend on: the softreach version and its config
    sections (:data:`STAGE_SECTIONS`)."""
    data = config.model_dump(mode="json")
    parts = [__version__, stage, *(data[name] for name in STAGE_SECTIONS[stage])]
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


def sweep_stage(config: Config, out: Path, scheduler: str | None = None) -> Path:
    """Solve the sweep grid and write ``out/workspace.nc``.

    Solved blocks are kept in ``out/.cache/sweep-<key>/`` as they finish, so a killed sweep
    resumes there; the folder goes once ``workspace.nc`` is written.
    """
    from pipelines.sweep import run_sweep

    checkpoint = out / ".cache" / f"sweep-{stage_key('sweep', config)[:16]}"
    dataset = run_sweep(config, scheduler=scheduler, checkpoint=checkpoint)
    path = write_dataset(dataset, out / WORKSPACE)
    shutil.rmtree(checkpoint, ignore_errors=True)
    return path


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
    """FEM check of the configured points against ``out/workspace.nc``; writes validation.nc.

    Finished points are kept in ``out/.cache/validate-<key>/`` until the stage ends, so a rerun
    after a kill solves only the rest.
    """
    from pipelines.validate import run_validation, validation_key

    workspace = out / WORKSPACE
    if not workspace.is_file():
        raise UserError(
            "--out", str(out), f"a run folder with {WORKSPACE} (run `softreach sweep` first)"
        )
    checkpoint = out / ".cache" / f"validate-{validation_key(config)}"
    return run_validation(config, workspace, out, checkpoint_dir=checkpoint)


def report_stage(run_dir: Path) -> Path:
    """Write ``run_dir/report/index.html`` from the result files in ``run_dir``."""
    from reports import build_report

    return build_report(run_dir)


def inverse_for_config(
    config: Config, tip_load: float, target_x: float, *, order: int | str
):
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
