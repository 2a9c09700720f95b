"""Fits of a study over any axes: a surrogate over two input axes for every other combination.

A workspace over the study's two axes (Fe, Fc) is fitted exactly as :func:`pipelines.fit.
fit_workspace` does. A workspace with more axes (a robot axis such as ``robot.length``, more
chambers...) is fitted over the two input axes (default ``Fe`` and ``Fc``) separately at every
combination of the other axes (the groups); ``fit.json`` then holds one fit per group, in C
order of the group axes (schema in ``docs/CONTRACTS.md``).

Examples
--------
>>> import numpy as np, xarray as xr
>>> fe, fc, length = np.arange(4.0), np.arange(5.0), np.array([0.1, 0.2])
>>> E, C, L = np.meshgrid(fe, fc, length, indexing="ij")
>>> ds = xr.Dataset({"ux": (("Fe", "Fc", "robot.length"), L * C),
...                  "uz": (("Fe", "Fc", "robot.length"), -L * E)},
...                 coords={"Fe": fe, "Fc": fc, "robot.length": length})
>>> fit = fit_study(ds, order=1)
>>> fit["groups"]["dims"], [g["at"] for g in fit["fits"]]
(['robot.length'], [{'robot.length': 0.1}, {'robot.length': 0.2}])
>>> [round(g["outputs"]["ux"]["coefficients"][2], 12) for g in fit["fits"]]
[0.1, 0.2]
"""

from __future__ import annotations

import itertools
import os
from typing import Any

import xarray as xr

from pipelines.errors import UserError
from pipelines.files.workspace import open_workspace
from pipelines.fit.workspace import fit_workspace

#: Dims of a workspace that are no study axes.
NOT_AXES = ("node", "xyz")
#: Keys of a fit that belong to the whole file, not to one group.
FILE_KEYS = ("softreach_version", "source", "inputs", "input_units")


def study_dims(dataset: xr.Dataset) -> list[str]:
    """The study axes of a workspace: the dims of ``ux``, in its order."""
    if "ux" not in dataset.variables:
        raise UserError("workspace", "missing variable 'ux'", "a file with Fe, Fc, ux and uz")
    return [d for d in dataset["ux"].dims if d not in NOT_AXES]


def check_inputs(
    dataset: xr.Dataset, inputs: tuple[str, str], key: str = "--inputs"
) -> tuple[str, str]:
    """``inputs`` as two different axes of the workspace (``Fc`` stands for chamber 1's axis
    under its other names, ``Fc1`` or ``pressure1``), else UserError under ``key``."""
    dims = study_dims(dataset)
    alias = next((d for d in ("Fc", "Fc1", "pressure1") if d in dims), "Fc")
    named = tuple(alias if n == "Fc" else n for n in inputs)
    if len(set(named)) != 2 or any(name not in dims for name in named):
        raise UserError(key, ",".join(inputs), f"two different axes of the workspace: {dims}")
    return named


def fit_study(
    dataset: xr.Dataset | str | os.PathLike[str],
    *,
    inputs: tuple[str, str] = ("Fe", "Fc"),
    order: int | str = "auto",
    max_order: int = 6,
    source: str = "",
) -> dict[str, Any]:
    """Fit a workspace's outputs over ``inputs`` at every combination of its other axes.

    Parameters
    ----------
    dataset : xarray.Dataset or path
        A workspace (``workspace.nc`` schema) of any number of axes.
    inputs : (str, str)
        The two axes the polynomials are fitted over.
    order, max_order
        As :func:`pipelines.fit.workspace.fit_workspace`, the same for every group.
    source : str
        Recorded as ``"source"``; default: the file the dataset was read from.

    Returns
    -------
    dict
        ``fit.json`` content: with no other axis, that of
        :func:`pipelines.fit.workspace.fit_workspace`; else ``inputs``, ``groups`` (``dims``,
        ``coords``, ``units`` of the other axes) and
        ``fits`` (one fit per group, each with ``at``: the group's axis values).
    """
    ds = open_workspace(dataset)
    inputs = check_inputs(ds, inputs)
    source = source or str(ds.encoding.get("source", ""))
    groups = [d for d in study_dims(ds) if d not in inputs]
    input_units = {n: str(ds[n].attrs.get("units", "N")) for n in inputs}
    if not groups:
        fit = _fit_two_axes(ds, inputs, order=order, max_order=max_order, source=source)
        return {**fit, "input_units": input_units}
    fits, shared = [], {}
    for index in itertools.product(*(range(ds.sizes[d]) for d in groups)):
        where = dict(zip(groups, index, strict=True))
        fit = _fit_two_axes(ds.isel(where), inputs, order=order, max_order=max_order,
                            source=source)
        shared = {k: fit[k] for k in FILE_KEYS if k in fit}
        at = {d: float(ds[d].values[i]) for d, i in where.items()}
        fits.append({"at": at, **{k: v for k, v in fit.items() if k not in FILE_KEYS}})
    return {
        **shared,
        "input_units": input_units,
        "groups": {
            "dims": groups,
            "coords": {d: [float(v) for v in ds[d].values] for d in groups},
            "units": {d: str(ds[d].attrs.get("units", "")) for d in groups},
        },
        "fits": fits,
    }


def _fit_two_axes(
    ds: xr.Dataset, inputs: tuple[str, str], *, order: int | str, max_order: int, source: str
) -> dict[str, Any]:
    """One group: its two input axes fitted under their own names."""
    if tuple(inputs) != ("Fe", "Fc"):
        # the fitter reads its inputs as Fe and Fc; the other axes are scalars here
        scalars = [name for name in ("Fe", "Fc") if name in ds.variables and name not in inputs]
        checks = {f"check_{a}": f"check_{b}" for a, b in zip(inputs, ("Fe", "Fc"), strict=True)
                  if f"check_{a}" in ds.variables}
        ds = ds.drop_vars(scalars + [f"check_{n}" for n in scalars if f"check_{n}" in ds])
        ds = ds.rename({inputs[0]: "Fe", inputs[1]: "Fc", **checks})
    return fit_workspace(
        ds, order=order, max_order=max_order, source=source, inputs=tuple(inputs)
    )


def group_fits(fit: dict[str, Any]) -> list[tuple[dict[str, float], dict[str, Any]]]:
    """Every group of a ``fit.json`` as ``(at, fit)``, ``fit`` in the two-axis layout (what
    :func:`pipelines.fit.surrogate.surrogate_from_fit` reads); one ``({}, fit)`` without groups.

    Examples
    --------
    >>> group_fits({"inputs": ["Fe", "Fc"], "outputs": {}})
    [({}, {'inputs': ['Fe', 'Fc'], 'outputs': {}})]
    """
    if "fits" not in fit:
        return [({}, fit)]
    shared = {k: fit[k] for k in FILE_KEYS if k in fit}
    return [(g["at"], {**shared, **{k: v for k, v in g.items() if k != "at"}}) for g in fit["fits"]]
