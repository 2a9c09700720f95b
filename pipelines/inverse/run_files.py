"""``softreach inverse --run DIR``: the inverse problem from a finished run folder.

It reads ``DIR/fit.json`` (the surrogate's first guess) and the run's resolved config (the
``config`` attribute of ``DIR/workspace.nc``), and refines with the rod solver of that config.
Nothing is swept or fitted again.

Public API (stable; called by ``pipelines.cli``)
-----------------------------------------------
``load_run_inputs(run_dir) -> RunInputs``
    The fit, the config and the chamber area of a run folder.
``inverse_for_run(run_dir, tip_load, target_x) -> InverseRunResult``
    The rod-refined solution and, when the fit has ``uz``, the surrogate's tip ``uz`` there.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import xarray as xr

from pipelines.config import Config, config_from_json
from pipelines.errors import UserError
from pipelines.files.names import FIT, WORKSPACE
from pipelines.fit.files import read_fit
from pipelines.fit.surrogate import surrogate_from_fit
from pipelines.inverse.tip_3d import inverse_3d_for_config
from pipelines.inverse.tip_x import InverseResult, invert_tip_x
from pipelines.model import rest_tip_x, rod_forward
from pipelines.sweep.reach3d import chamber_grids

__all__ = [
    "InverseRunResult",
    "RunInputs",
    "inverse_3d_for_run",
    "inverse_for_run",
    "load_run_inputs",
]


@dataclass(frozen=True)
class RunInputs:
    """What the inverse problem needs from a run folder.

    Attributes
    ----------
    fit : dict
        Content of ``fit.json``.
    config : Config
        The resolved config the run was made with.
    chamber_area : float or None
        ``chamber_area`` attribute of ``workspace.nc`` [m^2], if present and positive.
    """

    fit: dict[str, Any]
    config: Config
    chamber_area: float | None


@dataclass(frozen=True)
class InverseRunResult:
    """Solution of the inverse problem from a run folder.

    Attributes
    ----------
    result : InverseResult
        The rod-refined solution.
    uz_surrogate : float or None
        The fit's tip displacement ``uz`` at (Fe, Fc) of the solution [m] (None if the fit has
        no ``uz`` or the solution has no finite Fc); a surrogate value, not a rod solve.
    """

    result: InverseResult
    uz_surrogate: float | None


def load_run_inputs(run_dir: str | os.PathLike[str]) -> RunInputs:
    """Read ``fit.json`` and the resolved config of a run folder.

    Parameters
    ----------
    run_dir : path
        A run folder holding ``workspace.nc`` (with its ``config`` attribute) and ``fit.json``.

    Returns
    -------
    RunInputs

    Raises
    ------
    UserError
        If ``fit.json`` is missing or invalid, or ``workspace.nc`` is missing, unreadable or
        has no valid ``config`` attribute.

    Examples
    --------
    >>> load_run_inputs("no/such/run")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: fit.json = 'no/such/run/fit.json': an existing fit.json ...
    """
    run = Path(run_dir)
    fit = read_fit(run / FIT)
    ws_path = run / WORKSPACE
    if not ws_path.is_file():
        raise UserError("--run", str(run), "a run folder with workspace.nc and fit.json")
    try:
        with xr.open_dataset(ws_path) as ds:
            attrs = dict(ds.attrs)
    except (OSError, ValueError) as exc:
        raise UserError("workspace.nc", str(ws_path), f"a readable netCDF file ({exc})") from exc
    raw = attrs.get("config")
    if raw is None:
        raise UserError("workspace.nc config", None, "the run's resolved config (JSON)")
    try:
        config = config_from_json(str(raw))
    except json.JSONDecodeError as exc:
        raise UserError("workspace.nc config", str(raw)[:60], f"JSON ({exc.msg})") from exc
    area = attrs.get("chamber_area")
    try:
        area = float(area) if area is not None else None
    except (TypeError, ValueError):
        area = None
    if area is not None and not (math.isfinite(area) and area > 0.0):
        area = None
    return RunInputs(fit=fit, config=config, chamber_area=area)


def inverse_for_run(
    run_dir: str | os.PathLike[str],
    tip_load: float,
    target_x: float,
    *,
    inputs: RunInputs | None = None,
) -> InverseRunResult:
    """Chamber force putting the tip at ``target_x`` [m] under ``tip_load`` [N], from a run.

    The first guess comes from the run's ``fit.json``, the refinement from the rod solver of
    the run's resolved config (:func:`pipelines.model.rod_forward`, with
    :func:`pipelines.model.rest_tip_x` as the rest tip x). No sweep, no refit.

    Parameters
    ----------
    run_dir : path
        The run folder (``workspace.nc`` and ``fit.json``).
    tip_load : float
        Tip load Fe [N], within the fitted range.
    target_x : float
        Target tip x [m].
    inputs : RunInputs, optional
        The run's inputs when already read (:func:`load_run_inputs`).

    Returns
    -------
    InverseRunResult

    Raises
    ------
    pipelines.inverse.tip_x.Unreachable
        If the target is outside the reachable range at ``tip_load``.
    UserError
        If the run folder's files are missing or invalid, or the target is not finite.
    """
    inputs = inputs or load_run_inputs(run_dir)
    result = invert_tip_x(
        tip_load,
        target_x,
        inputs.fit,
        forward=rod_forward(inputs.config),
        x_rest=rest_tip_x(inputs.config),
        chamber_area=inputs.chamber_area,
    )
    uz = None
    if "uz" in inputs.fit["outputs"] and math.isfinite(result.Fc):
        uz = float(surrogate_from_fit(inputs.fit, "uz")(result.Fe, result.Fc))
    return InverseRunResult(result=result, uz_surrogate=uz)


def run_config(run_dir: str | os.PathLike[str]) -> Config:
    """The resolved config a run folder's workspace was swept with."""
    path = Path(run_dir) / WORKSPACE
    if not path.is_file():
        raise UserError("--run", str(run_dir), "a run folder with workspace.nc")
    with xr.open_dataset(path) as dataset:
        return config_from_json(dataset.attrs["config"])


def inverse_3d_for_run(run_dir: str | os.PathLike[str], tip_load: float, target):
    """The three chamber forces putting the tip at ``target`` (x, y, z) [m] under
    ``tip_load`` [N], on the rod of a run's config, started from the run's own tips at that
    load when its workspace has them (:func:`pipelines.inverse.tip_3d.inverse_3d_for_config`)."""
    config = run_config(run_dir)  # refuses a folder without workspace.nc
    with xr.open_dataset(Path(run_dir) / WORKSPACE) as dataset:
        found = chamber_grids(dataset.load())
    grid = None
    if found is not None:
        grid = next((g for g in found[1] if g.Fe == tip_load), None)
    return inverse_3d_for_config(config, Fe=tip_load, target=target, grid=grid)
