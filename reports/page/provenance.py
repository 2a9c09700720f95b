"""The appendix's provenance: the configuration, the timings each stage recorded, and where,
when and with what the report was built (versions, git commit, date, machine).

The stages record only their softreach version and times in their result files; the rest of
the software environment is read now, by :mod:`reports.environment`.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from reports.data import RunData, finite_or_none
from reports.environment import current_environment, file_dates
from reports.files import COEFFICIENTS, FIT, SURROGATES, TRAJECTORY, VALIDATION, WORKSPACE

RESULT_FILES = (WORKSPACE, VALIDATION, FIT, COEFFICIENTS, SURROGATES, TRAJECTORY)
"""Result files whose modification times the appendix lists."""


def flatten(value: Any, prefix: str = "") -> list[tuple[str, str]]:
    """Dotted keys and JSON-encoded leaf values of a nested config.

    Parameters
    ----------
    value : object
        A config, a section of one, or a leaf value.
    prefix : str, optional
        Dotted key of ``value`` itself.

    Returns
    -------
    list of (str, str)
        ``(dotted key, value)``; a string is shown as it is, anything else as JSON.

    Examples
    --------
    >>> flatten({"robot": {"length": 0.112, "name": "m"}, "seed": [1, 2]})
    [('robot.length', '0.112'), ('robot.name', 'm'), ('seed', '[1, 2]')]
    """
    if isinstance(value, dict) and value:
        rows: list[tuple[str, str]] = []
        for key, item in value.items():
            rows += flatten(item, f"{prefix}.{key}" if prefix else str(key))
        return rows
    text = value if isinstance(value, str) else json.dumps(value)
    return [(prefix, text)]


def config_sections(config: dict[str, Any]) -> list[dict[str, Any]]:
    """The config as a list of top-level sections, each with its flattened rows.

    Parameters
    ----------
    config : dict
        The resolved configuration.

    Returns
    -------
    list of dict
        ``name`` and ``rows`` (:func:`flatten`) of each section; values outside any section
        first, as ``(top level)``.
    """
    sections = []
    loose = [(k, v) for k, v in config.items() if not isinstance(v, dict)]
    if loose:
        sections.append({"name": "(top level)", "rows": flatten(dict(loose))})
    for key, value in config.items():
        if isinstance(value, dict):
            sections.append({"name": str(key), "rows": flatten(value, str(key))})
    return sections


def _attr_rows(attrs: dict[str, Any], word: str, source: str) -> list[dict[str, Any]]:
    """Rows (source, name, value) of the attributes whose name contains ``word``."""
    return [
        {"source": source, "name": k, "value": v}
        for k, v in attrs.items()
        if word in k.lower() and k != "config"
    ]


def _versions(data: RunData) -> list[dict[str, Any]]:
    """Versions recorded by each stage."""
    rows = _attr_rows(data.workspace.attrs, "version", WORKSPACE)
    if data.fit is not None:
        rows += _attr_rows(data.fit, "version", FIT)
    if data.surrogates is not None:
        rows += _attr_rows(data.surrogates.attrs, "version", SURROGATES)
    if data.validation is not None:
        rows += _attr_rows(data.validation.attrs, "version", VALIDATION)
    if data.trajectory is not None:
        rows += _attr_rows(data.trajectory.attrs, "version", TRAJECTORY)
    return rows


def environment(data: RunData) -> dict[str, Any]:
    """Software, commit, date and machine of this report build, and when each file was written.

    The stages record only their softreach version (``versions``); a stage version that
    differs from the installed softreach is flagged, since the packages listed are those of
    the report build.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict
        ``packages``, ``python``, ``commit``, ``date``, ``machine`` (see
        :class:`reports.environment.Environment`), ``stages`` (the versions each stage
        recorded), ``mismatch`` (those that differ from the installed softreach) and
        ``written`` (modification time of each result file).
    """
    env = current_environment()
    installed = env.packages[0][1] if env.packages else ""
    stages = _versions(data)
    mismatch = sorted(
        {str(r["value"]) for r in stages if r["name"] == "softreach_version"} - {installed}
    )
    return {
        "packages": env.packages,
        "python": env.python,
        "commit": env.commit,
        "date": env.date,
        "machine": env.machine,
        "stages": stages,
        "mismatch": mismatch,
        "written": file_dates(data.run_dir, RESULT_FILES),
    }


def timings(data: RunData) -> list[dict[str, Any]]:
    """Timings recorded by each stage, with per-case averages where the count is known.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    list of dict
        ``source`` (file), ``name`` (attribute), ``value`` [s] and ``note``.
    """
    rows = []
    n_cases = int(np.prod([data.workspace.sizes[d] for d in ("Fe", "Fc")]))
    for k, v in data.workspace.attrs.items():
        if "time" in k.lower() and finite_or_none(v) is not None:
            rows.append(
                {
                    "source": WORKSPACE,
                    "name": k,
                    "value": float(v),
                    "note": f"{n_cases} rod cases: {float(v) / n_cases * 1e3:.3g} ms of wall time "
                    "per case",
                }
            )
    if data.fit is not None:
        for k, v in data.fit.items():
            if "time" in k.lower() and finite_or_none(v) is not None:
                rows.append({"source": FIT, "name": k, "value": float(v), "note": ""})
    if data.validation is not None:
        val = data.validation
        for k, v in val.attrs.items():
            if "time" in k.lower() and finite_or_none(v) is not None:
                rows.append({"source": VALIDATION, "name": k, "value": float(v), "note": ""})
        if "wall_time" in val:
            wall = val["wall_time"].values.astype(float)
            rows.append(
                {
                    "source": VALIDATION,
                    "name": "sum of wall_time",
                    "value": float(np.nansum(wall)),
                    "note": f"FEM points: {wall.size}, slowest {np.nanmax(wall):.3g} s",
                }
            )
    return rows
