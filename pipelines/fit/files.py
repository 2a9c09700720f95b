"""The files of the fit stage: ``fit.json`` and ``coefficients.csv`` (schemas in CONTRACTS.md).

Public API (stable; used by ``pipelines.stages``)
-------------------------------------------------
``fit_json_text(result) -> str``, ``coefficients_csv_text(result) -> str``
    The two files' contents (``pipelines.stages`` writes them).
``read_fit(path) -> dict``
    Reads a ``fit.json`` and checks that the surrogate of ``ux`` can be rebuilt from it.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path
from typing import Any

from pipelines.errors import UserError
from pipelines.fit.surrogate import surrogate_from_fit, term_exponents, term_names

__all__ = ["coefficients_csv_text", "fit_json_text", "read_fit"]


def _coefficient_units(units: str, i: int, j: int, inputs: tuple[str, str]) -> str:
    """Units of the coefficient of ``a^i b^j`` for inputs in units ``inputs``.

    Examples
    --------
    >>> _coefficient_units("m", 1, 2, ("N", "N")), _coefficient_units("m", 1, 1, ("N", "m"))
    ('m/N^3', 'm/(N*m)')
    """
    if inputs[0] == inputs[1]:
        degree = i + j
        return units if degree == 0 else f"{units}/{_power(inputs[0], degree)}"
    parts = [_power(u, k) for u, k in zip(inputs, (i, j), strict=True) if k]
    if not parts:
        return units
    return f"{units}/{parts[0]}" if len(parts) == 1 else f"{units}/({'*'.join(parts)})"


def _power(unit: str, k: int) -> str:
    return unit if k == 1 else f"{unit}^{k}"


def fit_json_text(result: dict[str, Any]) -> str:
    """The text of ``fit.json``: ``result`` (:func:`pipelines.fit.groups.fit_study`) as JSON,
    indented, no NaN."""
    return json.dumps(result, indent=2, allow_nan=False) + "\n"


def coefficients_csv_text(result: dict[str, Any]) -> str:
    """The text of ``coefficients.csv``, laid out like the study's Tables 1-2, one column per
    output.

    Columns ``coefficient, term, units, ux, uz[, uy]`` with rows ``c0, c1, ...`` in Eq. (14)
    order (cells are empty past an output's own order); the units are those of the output (m)
    over the inputs' (N for Fe and Fc). A fit of a study with more axes has one block of rows
    per group, led by one column per group axis.

    Parameters
    ----------
    result : dict
        Output of :func:`pipelines.fit.groups.fit_study` (JSON-serialisable, no NaN).

    Examples
    --------
    >>> fit = {"outputs": {"ux": {"order": 1, "units": "m", "coefficients": [0.0, 1e-3, 2e-3]}}}
    >>> coefficients_csv_text(fit).splitlines()[2]
    'c1,Fe,m/N,0.001'
    """
    inputs = tuple(result.get("inputs", ("Fe", "Fc")))
    input_units = result.get("input_units", {})
    units_in = tuple(input_units.get(n, "N") for n in inputs)
    dims = result.get("groups", {}).get("dims", [])
    groups = [(g["at"], g["outputs"]) for g in result["fits"]] if dims else [
        ({}, result["outputs"])
    ]
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    header_outputs = list(groups[0][1])
    writer.writerow([*dims, "coefficient", "term", "units", *header_outputs])
    for at, outputs in groups:
        top = max(o["order"] for o in outputs.values())
        units = next(iter(outputs.values()))["units"]
        terms = zip(term_exponents(top), term_names(top, inputs), strict=True)
        for k, ((i, j), term) in enumerate(terms):
            row = [*(repr(at[d]) for d in dims), f"c{k}", term,
                   _coefficient_units(units, i, j, units_in)]
            for o in outputs.values():
                row.append(repr(o["coefficients"][k]) if k < len(o["coefficients"]) else "")
            writer.writerow(row)
    return text.getvalue()


def read_fit(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Read a ``fit.json`` whose surrogate of ``ux`` can be rebuilt.

    Parameters
    ----------
    path : path
        The ``fit.json`` file.

    Returns
    -------
    dict
        Its content.

    Raises
    ------
    UserError
        If the file is missing, is not a JSON object, or its ``ux`` surrogate is malformed
        (see :func:`pipelines.fit.surrogate.surrogate_from_fit`).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from pipelines.files.atomic import write_text
    >>> path = write_text(pathlib.Path(tempfile.mkdtemp()) / "fit.json", "{not json")
    >>> read_fit(path)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: fit.json = '...fit.json': a JSON object (Expecting ...)
    """
    path = Path(path)
    if not path.is_file():
        raise UserError("fit.json", str(path), "an existing fit.json (run `softreach fit` first)")
    try:
        fit = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        message = getattr(exc, "msg", str(exc))
        raise UserError("fit.json", str(path), f"a JSON object ({message})") from exc
    if not isinstance(fit, dict):
        raise UserError("fit.json", str(path), "a JSON object (see docs/CONTRACTS.md)")
    groups = fit.get("fits")
    if isinstance(groups, list) and groups and isinstance(groups[0], dict):
        surrogate_from_fit({**fit, **groups[0]}, "ux")
    else:
        surrogate_from_fit(fit, "ux")
    return fit
