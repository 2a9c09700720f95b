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

from pipelines.config import Config, default_config, load_config, parse_config
from pipelines.errors import UserError
from pipelines.fit import fit_workspace
from pipelines.inverse import (
    InverseResult,
    Unreachable,
    invert_tip_x,
    invert_tip_x_batch,
    reachable_x_range,
)
from pipelines.inverse_run import inverse_for_run
from pipelines.model import build_rod, chamber_pressure, load_family, rest_tip_x, rod_forward
from pipelines.run import run_all
from pipelines.stages import fit_stage, report_stage, sweep_stage, validate_stage
from pipelines.sweep import run_sweep
from pipelines.validate import run_validation

__all__ = [
    "Config",
    "InverseResult",
    "Unreachable",
    "UserError",
    "build_rod",
    "chamber_pressure",
    "default_config",
    "fit_stage",
    "fit_workspace",
    "inverse_for_run",
    "invert_tip_x",
    "invert_tip_x_batch",
    "load_config",
    "load_family",
    "parse_config",
    "reachable_x_range",
    "report_stage",
    "rest_tip_x",
    "rod_forward",
    "run_all",
    "run_sweep",
    "run_validation",
    "sweep_stage",
    "validate_stage",
]
