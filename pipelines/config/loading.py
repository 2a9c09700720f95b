"""Reading a config: TOML text laid over the embedded default (and a preset), then validated.

``load_config(path)`` reads a file, ``default_config()`` the embedded default (the study's grid
on the default robot); both raise :class:`pipelines.errors.UserError` with the dotted key, the
value and what is allowed. ``config_from_json`` reads the resolved config stored in every
result file.
"""

from __future__ import annotations

import json
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from pipelines.config.overlay import MODULE_SECTIONS, overlay
from pipelines.config.presets import over_preset
from pipelines.config.schema import Config, validated
from pipelines.errors import UserError


def resolve(data: dict[str, Any]) -> dict[str, Any]:
    """The user's config mapping laid over the embedded default (see :data:`ATOMIC_TABLES`).

    A module of ``[[robot.modules]]`` that gives ``material``, ``chambers`` or ``stiffness``
    inherits the robot's values of the keys it leaves out.

    Examples
    --------
    >>> resolved = resolve({"robot": {"material": {"youngs_modulus": 1e6}}})
    >>> resolved["robot"]["material"]["youngs_modulus"], resolved["robot"]["material"]["density"]
    (1000000.0, 1100.0)
    """
    default = tomllib.loads(default_toml())
    sweep = data.get("sweep")
    if isinstance(sweep, dict):
        first = [k for k in ("Fc1", "pressure1") if sweep.get(k) is not None]
        if first and sweep.get("Fc") is not None:
            raise UserError(
                f"sweep.{first[0]}", sweep[first[0]], "no Fc beside it (Fc is Fc1, chamber 1)"
            )
        if first:
            del default["sweep"]["Fc"]  # chamber 1 is swept under its other name
    merged = overlay(default, data)
    robot = merged.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("modules"), list):
        modules = []
        for spec in robot["modules"]:
            if isinstance(spec, dict):
                spec = dict(spec)
                for section in MODULE_SECTIONS:
                    inherited = robot.get(section)
                    if isinstance(spec.get(section), dict) and isinstance(inherited, dict):
                        spec[section] = overlay(inherited, spec[section])
            modules.append(spec)
        robot = {**robot, "modules": modules}
        merged["robot"] = robot
    return merged


def parse_config(data: dict[str, Any]) -> Config:
    """Validate a configuration mapping laid over the embedded default; raises UserError
    naming the first bad key."""
    return validated(resolve(data))


def load_config(path: str | Path | None, *, preset: str | None = None) -> Config:
    """Read and validate a TOML config; ``None`` gives the embedded default.

    ``preset`` names a shipped preset (:mod:`pipelines.config.presets`): it is laid over the default
    and the file over it; an unknown name is a UserError under ``--preset``.
    """
    if path is None:
        return default_config() if preset is None else parse_config(over_preset(preset, {}))
    path = Path(path)
    if not path.is_file():
        raise UserError("CONFIG", str(path), "an existing TOML file")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise UserError("CONFIG", str(path), "a UTF-8 TOML file") from None
    except OSError as error:
        raise UserError("CONFIG", str(path), f"a readable TOML file ({error.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise UserError("CONFIG", str(path), f"valid TOML ({error})") from None
    return parse_config(data if preset is None else over_preset(preset, data))


def default_toml() -> str:
    """The embedded default configuration, as shipped (TOML text with comments)."""
    return resources.files("pipelines.config").joinpath("default.toml").read_text()


def default_config() -> Config:
    """The embedded default study (the seed study's grid on the default module)."""
    return parse_config({})


def config_from_json(text: str) -> Config:
    """Inverse of :meth:`Config.to_json` (reads the ``config`` attribute of result files)."""
    return parse_config(json.loads(text))



def user_mapping(path: str | Path | None, preset: str | None) -> dict[str, Any]:
    """A user's config mapping as written (the file, over the preset if one is given), not
    laid over the default: what a calibrated config file is written over. Read after
    :func:`load_config` accepted the same file."""
    data = {} if path is None else tomllib.loads(Path(path).read_text(encoding="utf-8"))
    return data if preset is None else over_preset(preset, data)
