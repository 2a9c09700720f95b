"""Shipped presets: named partial configs laid over the embedded default, below a user's file.

A preset is a TOML file ``pipelines/config/presets/NAME.toml`` in the config schema that names
only what differs from ``pipelines/config/default.toml``. ``--preset NAME`` on a command lays it
over the default and the user's config file (if any) over it, key by key, exactly as a config
file is laid over the default (:func:`pipelines.config.loading.resolve`). ``paper`` holds the rod
calibrated to the study's Tables 1-2 (``softreach calibrate``; the command is in its header and
the README); ``fine-mesh`` the FEM on the coarsest mesh within 1 % of converged (its cost in
its header).

Public API (stable)
-------------------
``preset_names() -> list[str]``
    The shipped presets.
``preset_toml(name) -> str``
    The preset's text, with its comments.
``preset_data(name) -> dict``
    The preset as a config mapping (not yet laid over the default).
``over_preset(name, data) -> dict``
    ``data`` (a user's config mapping) laid over the preset.

Examples
--------
>>> "paper" in preset_names()
True
>>> over_preset("paper", {"robot": {"elements": 20}})["robot"]["elements"]
20
"""

from __future__ import annotations

import tomllib
from importlib import resources
from typing import Any

from pipelines.config.overlay import overlay
from pipelines.errors import UserError

__all__ = ["over_preset", "preset_data", "preset_names", "preset_toml"]

#: Folder of the presets inside the ``pipelines`` package (installed as package data).
PRESET_FOLDER = "presets"


def preset_names() -> list[str]:
    """Names of the shipped presets (``pipelines/config/presets/*.toml``), sorted.

    Examples
    --------
    >>> preset_names()
    ['fine-mesh', 'paper']
    """
    folder = resources.files("pipelines.config").joinpath(PRESET_FOLDER)
    return sorted(
        entry.name.removesuffix(".toml")
        for entry in folder.iterdir()
        if entry.is_file() and entry.name.endswith(".toml")
    )


def preset_toml(name: str) -> str:
    """The text of preset ``name``, as shipped (TOML with comments).

    Raises
    ------
    UserError
        Under ``--preset`` if no preset has that name (the shipped ones are listed).

    Examples
    --------
    >>> preset_toml("nope")
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: --preset = 'nope': one of ['fine-mesh', 'paper']
    """
    names = preset_names()
    if name not in names:
        raise UserError("--preset", name, f"one of {names}")
    return resources.files("pipelines.config").joinpath(PRESET_FOLDER, f"{name}.toml").read_text()


def preset_data(name: str) -> dict[str, Any]:
    """Preset ``name`` as a config mapping (only the keys it sets).

    Examples
    --------
    >>> preset_data("paper")["robot"]["constitutive"]
    'pyelastica'
    """
    return tomllib.loads(preset_toml(name))


def over_preset(name: str, data: dict[str, Any]) -> dict[str, Any]:
    """A user's config mapping ``data`` laid over preset ``name`` (tables merge key by key,
    the atomic tables of :data:`pipelines.config.overlay.ATOMIC_TABLES` are replaced whole); the
    result is then laid over the default like any config (:func:`pipelines.config.loading.resolve`).
    """
    return overlay(preset_data(name), data)
