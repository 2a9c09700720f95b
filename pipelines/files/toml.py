"""A config mapping as TOML text (tomllib reads TOML; nothing in the standard library writes it)."""

from __future__ import annotations

import json
import math
import tomllib  # noqa: F401  (the doctest reads the text back)
from typing import Any

__all__ = ["toml_text"]


def _toml_key(key: str) -> str:
    bare = key and all(c.isalnum() or c in "_-" for c in key) and key.isascii()
    return key if bare else json.dumps(key)


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"no finite TOML number: {value}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        inner = ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items())
        return "{ " + inner + " }" if inner else "{}"
    raise TypeError(f"no TOML value for {type(value).__name__}")


def toml_text(data: dict[str, Any]) -> str:
    """A config mapping as TOML text: values first, then one ``[table]`` per sub-table.

    Examples
    --------
    >>> text = toml_text({"title": "t", "robot": {"length": 0.1, "stiffness": {"axial": 1.0}}})
    >>> print(text.strip())
    title = "t"
    <BLANKLINE>
    [robot]
    length = 0.1
    <BLANKLINE>
    [robot.stiffness]
    axial = 1.0
    >>> tomllib.loads(text)["robot"]["stiffness"]["axial"]
    1.0
    """
    lines: list[str] = []

    def table(prefix: str, mapping: dict[str, Any]) -> None:
        plain = [(k, v) for k, v in mapping.items() if not isinstance(v, dict)]
        tables = [(k, v) for k, v in mapping.items() if isinstance(v, dict)]
        if prefix and (plain or not tables):
            lines.append(f"[{prefix}]")
        lines.extend(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in plain)
        if plain or (prefix and not tables):
            lines.append("")
        for key, sub in tables:
            table(f"{prefix}.{_toml_key(key)}" if prefix else _toml_key(key), sub)

    table("", data)
    return "\n".join(lines).rstrip("\n") + "\n"
