"""The study configuration: TOML in, validated, frozen pydantic models out (SI units).

The one place that holds the default robot and study is ``default.toml`` beside this file; a
user's config (and a shipped preset, :mod:`pipelines.config.presets`) is laid over it key by
key (:mod:`pipelines.config.overlay`) and validated into a :class:`Config`
(:mod:`pipelines.config.schema`). Every mistake is one :class:`pipelines.errors.UserError`
naming the dotted key, the value and what is allowed.

Examples
--------
>>> from pipelines.config import load_config, parse_config
>>> config = parse_config({"robot": {"length": 0.15}, "sweep": {"Fe": {"values": [0.0, 1.0]}}})
>>> config.robot.length, [axis for axis in config.sweep.axes()]
(0.15, ['Fe', 'Fc'])
>>> load_config(None).robot.chambers.count     # the embedded default study
3
"""

from pipelines.config.axes import StudyAxis, axes_of, chamber_grid, robots, study_axes
from pipelines.config.loading import (
    config_from_json,
    default_config,
    default_toml,
    load_config,
    parse_config,
    resolve,
    user_mapping,
)
from pipelines.config.overlay import overlay
from pipelines.config.presets import over_preset, preset_data, preset_names, preset_toml
from pipelines.config.schema import (
    Chambers,
    Config,
    Load,
    Material,
    ModuleSpec,
    Robot,
    Shape,
    Solver,
    Stiffness,
    with_value,
)
from pipelines.config.sweep import LOAD_ANGLE, Axis, Sweep, axis_key, chamber_axis

__all__ = [
    "LOAD_ANGLE",
    "Axis",
    "Chambers",
    "Config",
    "Load",
    "Material",
    "ModuleSpec",
    "Robot",
    "Shape",
    "Solver",
    "StudyAxis",
    "Stiffness",
    "Sweep",
    "axes_of",
    "axis_key",
    "chamber_axis",
    "chamber_grid",
    "config_from_json",
    "default_config",
    "default_toml",
    "load_config",
    "over_preset",
    "overlay",
    "parse_config",
    "preset_data",
    "preset_names",
    "preset_toml",
    "resolve",
    "robots",
    "study_axes",
    "user_mapping",
    "with_value",
]
