"""The files of the fit stage: ``fit.json`` and ``coefficients.csv`` (schemas in CONTRACTS.md).

Public API (stable; used by ``pipelines.stages``)
-------------------------------------------------
``write_fit(result, out_dir) -> tuple[Path, Path]``
    Writes ``out_dir/fit.json`` and ``out_dir/coefficients.csv``, each atomically.
``read_fit(path) -> dict``
    Reads a ``fit.json`` and checks that the surrogate of ``ux`` can be rebuilt from it.
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path
from typing import Any

from pipelines.atomic import atomic_path
from pipelines.errors import UserError
from pipelines.surrogate import surrogate_from_fit, term_exponents, term_names

__all__ = ["read_fit", "write_fit"]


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


def write_fit(result: dict[str, Any], out_dir: str | os.PathLike[str]) -> tuple[Path, Path]:
    """Write ``fit.json`` and ``coefficients.csv`` into ``out_dir``, each atomically.

    ``coefficients.csv`` is laid out like the study's Tables 1-2, one column per output:
    ``coefficient, term, units, ux, uz[, uy]`` with rows ``c0, c1, ...`` in Eq. (14) order
    (cells are empty past an output's own order); the units are those of the output (m) over
    the inputs' (N for Fe and Fc). A fit of a study with more axes has one block of rows per
    group, led by one column per group axis.

    Parameters
    ----------
    result : dict
        Output of :func:`pipelines.fit_groups.fit_study` (JSON-serialisable, no NaN).
    out_dir : path
        Folder to write into (created if needed).

    Returns
    -------
    tuple of Path
        Paths of ``fit.json`` and ``coefficients.csv``.

    Examples
    --------
    >>> import tempfile
    >>> fit = {"outputs": {"ux": {"order": 1, "units": "m", "coefficients": [0.0, 1e-3, 2e-3]}}}
    >>> json_path, csv_path = write_fit(fit, tempfile.mkdtemp())
    >>> csv_path.read_text().splitlines()[2]
    'c1,Fe,m/N,0.001'
    """
    out = Path(out_dir)
    json_path, csv_path = out / "fit.json", out / "coefficients.csv"
    with atomic_path(json_path) as tmp:
        tmp.write_text(json.dumps(result, indent=2, allow_nan=False) + "\n")
    inputs = tuple(result.get("inputs", ("Fe", "Fc")))
    input_units = result.get("input_units", {})
    units_in = tuple(input_units.get(n, "N") for n in inputs)
    dims = result.get("groups", {}).get("dims", [])
    groups = [(g["at"], g["outputs"]) for g in result["fits"]] if dims else [
        ({}, result["outputs"])
    ]
    with atomic_path(csv_path) as tmp, tmp.open("w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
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
    return json_path, csv_path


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
        (see :func:`pipelines.surrogate.surrogate_from_fit`).

    Examples
    --------
    >>> import json, pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "fit.json"
    >>> _ = path.write_text("{not json")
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
