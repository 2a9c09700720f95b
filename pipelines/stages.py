"""Each stage of the study as one call: config or files in, result files out (atomically)."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path
from typing import TYPE_CHECKING

from pipelines.atomic import atomic_path
from pipelines.errors import UserError
from pipelines.ncfile import Contents, write_netcdf
from pipelines.version import __version__

if TYPE_CHECKING:  # xarray (pandas, dask) and the config (pydantic, numba) each load in about
    # a second: only the stages that need them import them, when they run
    import xarray as xr

    from pipelines.config import Config

WORKSPACE = "workspace.nc"
VALIDATION = "validation.nc"
FIT = "fit.json"
REACH = "reach3d.json"


def write_dataset(dataset: xr.Dataset | Contents, path: Path) -> Path:
    """Write a Dataset (or the same contents as plain arrays, written without xarray) as
    NetCDF so that ``path`` appears only when complete."""
    with atomic_path(path) as tmp:
        if isinstance(dataset, Contents):
            write_netcdf(dataset, tmp)
        else:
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
    from pipelines.sweep import sweep_contents

    checkpoint = out / ".cache" / f"sweep-{stage_key('sweep', config)[:16]}"
    contents = sweep_contents(config, scheduler=scheduler, checkpoint=checkpoint)
    if out / REACH in sweep_outputs(config, out):  # only then is xarray needed
        reach_file(contents.to_dataset(), out)
    else:
        (out / REACH).unlink(missing_ok=True)  # a stale one, of another study
    path = write_dataset(contents, out / WORKSPACE)
    shutil.rmtree(checkpoint, ignore_errors=True)
    return path


def sweep_outputs(config: Config, out: Path) -> list[Path]:
    """The files the sweep stage writes for ``config``: the workspace, and the reachable
    volume for a study over Fe and the three chambers."""
    from pipelines.config import chamber_axis

    names = list(config.sweep.axes())
    chambers = sorted(c[0] for c in map(chamber_axis, names) if c is not None)
    three = chambers == [1, 2, 3] and len(names) == 4
    return [out / WORKSPACE, *([out / REACH] if three else [])]


def reach_file(dataset: xr.Dataset, out: Path) -> Path | None:
    """For a study over Fe and three chambers, write ``out/reach3d.json``: the reachable
    volume per tip load and its checks (:func:`pipelines.reach3d.reach_from_workspace`);
    remove a stale one otherwise. Returns the file, or None."""
    from pipelines.reach3d import reach_from_workspace

    path = out / REACH
    summary = reach_from_workspace(dataset)
    if summary is None:
        path.unlink(missing_ok=True)
        return None
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    return path


def fit_stage(
    workspace: Path,
    out: Path,
    *,
    order: int | str,
    max_order: int,
    inputs: tuple[str, str] = ("Fe", "Fc"),
) -> Path:
    """Fit the surrogates of ``workspace`` over ``inputs`` (at every value of its other axes)
    and write ``out/fit.json`` and ``coefficients.csv``."""
    from pipelines.fit_files import write_fit
    from pipelines.fit_groups import fit_study
    from pipelines.study import study_block

    if not workspace.is_file():
        raise UserError("WORKSPACE", str(workspace), "an existing workspace.nc file")
    import xarray as xr

    with xr.open_dataset(workspace) as dataset:
        result = fit_study(
            dataset.load(), inputs=inputs, order=order, max_order=max_order,
            source=str(workspace),
        )
        if "outputs" in result and result["inputs"] == ["Fe", "Fc"]:
            # the study's Tables 1-2 are polynomials in (Fe, Fc) of one robot
            result["study"] = study_block(dataset)
    fit_json, _ = write_fit(result, out)
    return fit_json


def fem_checkable(config: Config) -> bool:
    """Whether the FEM check applies: it compares the rod at points of a study over the tip
    load and chamber 1 only (one robot, the axes Fe and Fc)."""
    return list(config.sweep.axes()) == ["Fe", "Fc"]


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
    if not fem_checkable(config):
        raise UserError(
            "sweep", list(config.sweep.axes()), "the axes Fe and Fc only: the FEM check "
            "compares one robot's tip at points of (Fe, Fc)"
        )
    checkpoint = out / ".cache" / f"validate-{validation_key(config)}"
    return run_validation(config, workspace, out, checkpoint_dir=checkpoint)


def report_stage(run_dir: Path) -> Path:
    """Write ``run_dir/report/index.html`` from the result files in ``run_dir``: the report
    of a study over Fe and Fc, the three-chamber workspace page of a study over Fe and three
    chambers, or else the side-by-side page of a study's robots."""
    import xarray as xr

    dims = ["Fe", "Fc"]  # a folder without a readable workspace: the report says what is wrong
    try:
        with xr.open_dataset(run_dir / WORKSPACE) as dataset:
            dims = [d for d in dataset["ux"].dims if d not in ("node", "xyz")]
    except (OSError, ValueError, KeyError):
        pass
    if (run_dir / REACH).is_file():
        from reports.workspace3d import build_workspace3d_page

        return build_workspace3d_page(run_dir, run_dir / "report")
    if dims == ["Fe", "Fc"]:
        from reports import build_report

        return build_report(run_dir)
    from reports.compare import build_comparison

    return build_comparison([run_dir], run_dir / "report")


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
