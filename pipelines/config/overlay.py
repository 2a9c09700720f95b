"""How one config mapping is laid over another: tables merge key by key, values replace.

The one rule behind a user's file over the embedded default, over a preset, and a
calibration's keys over the config it started from.
"""

from __future__ import annotations

from typing import Any

#: Tables whose keys are one value each: a user's table replaces the default's whole (so does
#: every ``[sweep]`` axis: a ``{values = [...]}`` axis must not inherit ``start/stop/step``).
ATOMIC_TABLES = ("robot.stiffness", "fem.bands.inputs")  # and every axis of [sweep]
#: Module sub-tables that fall back to the robot's (per key) when a module gives them.
MODULE_SECTIONS = ("material", "chambers", "stiffness")


def overlay(below: dict[str, Any], above: dict[str, Any], where: str = "") -> dict[str, Any]:
    """``above`` laid over ``below``: tables merge key by key (except :data:`ATOMIC_TABLES` and
    every ``[sweep]`` axis, which ``above`` replaces whole), everything else replaces.

    Parameters
    ----------
    below, above : dict
        Config mappings (TOML tables); neither is changed.
    where : str
        The dotted key of the tables being merged ("" at the top).

    Examples
    --------
    >>> overlay({"robot": {"length": 0.1, "elements": 50}}, {"robot": {"elements": 20}})
    {'robot': {'length': 0.1, 'elements': 20}}
    >>> overlay({"sweep": {"Fe": {"start": 0.0, "stop": 6.0, "step": 0.5}}},
    ...         {"sweep": {"Fe": {"values": [1.0]}}})
    {'sweep': {'Fe': {'values': [1.0]}}}
    """
    out = dict(below)
    for key, value in above.items():
        path = f"{where}.{key}" if where else key
        under = out.get(key)
        atomic = path in ATOMIC_TABLES or path.startswith("sweep.")
        if isinstance(value, dict) and isinstance(under, dict) and not atomic:
            out[key] = overlay(under, value, path)
        else:
            out[key] = value
    return out
