"""pipelines: the study as stages, and the only package that knows the others.

config -> sweep (``workspace.nc``) -> validate (``validation.nc``) -> fit (``fit.json``) ->
report, plus the inverse problem. Every file read or written by softreach is read or written
here; ``rodsim`` and ``femcheck`` only compute, ``reports`` only draws. The ``softreach``
command line calls these same functions.

Examples
--------
>>> import pipelines
>>> config = pipelines.parse_config(
...     {"sweep": {"Fe": {"values": [0.0, 3.0]}, "Fc": {"values": [0.0, 5.0]}}}
... )
>>> workspace = pipelines.run_sweep(config, show_progress=False)
>>> round(float(workspace.x.sel(Fe=3.0, Fc=5.0)) * 1e3, 2)   # tip x, mm
10.74
>>> fit = pipelines.fit_workspace(workspace, order=1)
>>> sorted(fit["outputs"])
['ux', 'uz']
"""

from __future__ import annotations

import importlib
from typing import Any

#: Every public name and the module that defines it. They load on first use, so that a
#: command such as ``softreach config check`` starts in half a second instead of loading the
#: solvers, xarray and scipy first (the public names are all listed here all the same).
_PUBLIC = {
    "pipelines.calibrate.data": ("TipData", "read_tip_data"),
    "pipelines.calibrate.result": ("Calibration",),
    "pipelines.config.axes": ("StudyAxis", "study_axes"),
    "pipelines.config.loading": ("default_config", "load_config", "parse_config"),
    "pipelines.config.schema": ("Config",),
    "pipelines.errors": ("Interrupted", "UserError"),
    "pipelines.fit.groups": ("fit_study", "group_fits"),
    "pipelines.fit.workspace": ("fit_workspace",),
    "pipelines.inverse.run_files": ("inverse_for_run",),
    "pipelines.inverse.tip_3d": ("invert_tip_3d",),
    "pipelines.inverse.tip_x": (
        "InverseResult",
        "Unreachable",
        "invert_tip_x",
        "invert_tip_x_batch",
        "reachable_x_range",
    ),
    "pipelines.model": (
        "build_rod",
        "chamber_pressure",
        "load_family",
        "load_paths",
        "pressurise",
        "protocol_tip",
        "rest_tip_x",
        "rod_forward",
    ),
    "pipelines.run": ("run_all",),
    "pipelines.simulate.trajectory": ("SimulationCase", "run_simulation"),
    "pipelines.stages": (
        "calibrate_stage",
        "fit_stage",
        "report_stage",
        "simulate_stage",
        "sweep_stage",
        "validate_stage",
    ),
    "pipelines.sweep.solve": ("run_sweep",),
    "pipelines.validate.stage": ("run_validation",),
}
_MODULE_OF = {name: module for module, names in _PUBLIC.items() for name in names}

__all__ = [
    "Calibration",
    "Config",
    "Interrupted",
    "InverseResult",
    "SimulationCase",
    "StudyAxis",
    "TipData",
    "Unreachable",
    "UserError",
    "build_rod",
    "calibrate_stage",
    "chamber_pressure",
    "default_config",
    "fit_stage",
    "fit_study",
    "fit_workspace",
    "group_fits",
    "inverse_for_run",
    "invert_tip_3d",
    "invert_tip_x",
    "invert_tip_x_batch",
    "load_config",
    "load_family",
    "load_paths",
    "parse_config",
    "pressurise",
    "protocol_tip",
    "reachable_x_range",
    "read_tip_data",
    "report_stage",
    "rest_tip_x",
    "rod_forward",
    "run_all",
    "run_simulation",
    "run_sweep",
    "run_validation",
    "simulate_stage",
    "study_axes",
    "sweep_stage",
    "validate_stage",
]


def __getattr__(name: str) -> Any:
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module 'pipelines' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
