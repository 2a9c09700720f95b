"""Tip data for ``softreach calibrate``: measurements, sweeps, FEM or a polynomial, as points.

Every source becomes a :class:`TipData`: load cases ``(Fe, Fc)`` [N] and, per case, the
observed tip quantities [m] — ``x, y, z`` (tip position, clamp at the origin) or ``ux, uy,
uz`` (tip displacement from the unloaded, unactuated straight tip, as in ``workspace.nc``).

Sources (``DATA`` of ``softreach calibrate``):

- ``study``: the study's Tables 1-2 (:mod:`pipelines.fit.tables`: Table 1 is the tip's horizontal
  coordinate ``x``, Table 2 its vertical displacement ``uz``), evaluated on the ``[sweep]``
  Fe x Fc grid of the config (the default grid is the study's: Fe 0-6 N, Fc 0-10 N, steps
  0.5 N), which must lie in the study's box;
- a ``fit.json`` (its polynomials of ``ux, uz[, uy]`` on the same grid, which must lie in the
  box of its ``scaling``) or a coefficient table CSV in Eq. (14)'s layout (``term`` column
  ``1, Fe, Fc, Fe^2, ...`` and columns ``ux``/``x``, ``uz``/``z``, optional ``uy``; ``z`` is
  the study's vertical displacement ``uz``), as ``softreach fit`` writes it; it states no box;
- a CSV of measurements with columns ``Fe, Fc, ux, uz`` (``uy`` optional) in N and m, one row
  per case; other numeric columns are further swept quantities: each must be constant in the
  rows used (choose rows with ``--select NAME=VALUE``), non-numeric columns are ignored;
- a ``workspace.nc`` (any file in its schema, e.g. measured data; ``--select`` picks one value
  of further dims) or a ``validation.nc`` (the FEM tips ``fem_u*`` of the points that reached
  their full load).

Cases marked not converged in a netCDF file are left out and counted; a NaN in a case that is
used is a user error, like a missing column.

Public API (stable)
-------------------
``TipData``, ``read_tip_data(source, config, *, select=()) -> TipData``, ``QUANTITIES``.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.files.table import read_table, table_number
from pipelines.files.workspace import check_workspace_file, open_workspace, workspace_points
from pipelines.fit.files import read_fit
from pipelines.fit.surrogate import PolynomialSurrogate, Scaling, surrogate_from_fit, term_names
from pipelines.fit.tables import (
    STUDY_COEFFICIENTS,
    STUDY_SCALING_FC,
    STUDY_SCALING_FE,
    study_surrogate,
)

__all__ = [
    "QUANTITIES",
    "STUDY_SOURCE",
    "TipData",
    "parse_select",
    "read_tip_data",
    "tip_data_json",
]

#: Tip quantities a data set may hold [m]: position (clamp at the origin), then displacement
#: from the unloaded, unactuated straight tip.
QUANTITIES = ("x", "y", "z", "ux", "uy", "uz")
#: ``DATA`` naming the study's Tables 1-2.
STUDY_SOURCE = "study"
#: Columns a CSV of measurements must have.
REQUIRED_COLUMNS = ("Fe", "Fc", "ux", "uz")
#: Names of a coefficient table's output columns and the quantity each is (the study's ``z``
#: is the tip's vertical displacement).
TABLE_OUTPUTS = {"ux": "ux", "uy": "uy", "uz": "uz", "x": "x", "z": "uz"}
#: Relative spread of uy (against ux, uz) below which it counts as not observed (planar data).
UY_VARIES_RTOL = 1e-9
#: Slack on a box's bounds and on --select matches, relative to the value's size.
MATCH_RTOL = 1e-9


@dataclass(frozen=True)
class TipData:
    """Observed tips at load cases: what a calibration fits.

    Attributes
    ----------
    Fe, Fc : ndarray (n,)
        Tip load and chamber-1 force of each case [N].
    observed : dict[str, ndarray (n,)]
        Each observed quantity of :data:`QUANTITIES` at every case [m].
    source : str
        What was read (a path, or ``study``).
    kind : str
        ``study``, ``polynomial``, ``measurements``, ``workspace`` or ``validation``.
    skipped : int
        Cases of the source left out (not converged, or short of their full load).
    polynomials : dict[str, tuple[float, ...]]
        For a polynomial source: its monomial coefficients per quantity, Eq. (14) order.
    box : dict[str, list[float]] or None
        For a polynomial source that states one: its box ``{"Fe": [lo, hi], "Fc": [lo, hi]}``.

    Examples
    --------
    >>> data = TipData(np.array([0.0, 1.0]), np.array([2.0, 2.0]),
    ...                {"ux": np.array([1e-3, 2e-3]), "uz": np.array([0.0, -1e-3])}, "demo",
    ...                "measurements")
    >>> data.points, data.observations
    (2, 4)
    """

    Fe: NDArray[np.float64]
    Fc: NDArray[np.float64]
    observed: dict[str, NDArray[np.float64]]
    source: str
    kind: str
    skipped: int = 0
    polynomials: dict[str, tuple[float, ...]] = field(default_factory=dict)
    box: dict[str, list[float]] | None = None

    @property
    def points(self) -> int:
        """Number of load cases."""
        return int(self.Fe.size)

    @property
    def observations(self) -> int:
        """Number of observed values (cases x quantities)."""
        return self.points * len(self.observed)

    def fingerprint(self) -> str:
        """SHA-256 (hex) of the values: the cases and every observed quantity (what a
        calibration's result depends on; the key of its stage)."""
        sha = hashlib.sha256()
        for name, values in (("Fe", self.Fe), ("Fc", self.Fc), *sorted(self.observed.items())):
            sha.update(name.encode())
            sha.update(np.ascontiguousarray(values, dtype=float).tobytes())
        return sha.hexdigest()


def parse_select(items: Sequence[str]) -> dict[str, float]:
    """``--select NAME=VALUE`` options as ``{NAME: VALUE}``.

    Examples
    --------
    >>> parse_select(["length=0.1", "T = 20"])
    {'length': 0.1, 'T': 20.0}
    >>> parse_select(["length"])
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: --select = 'length': NAME=VALUE with a finite number VALUE
    """
    out: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not sep or not name.strip() or not math.isfinite(value):
            raise UserError("--select", item, "NAME=VALUE with a finite number VALUE")
        out[name.strip()] = value
    return out


def read_tip_data(
    source: str, config: Config, *, select: dict[str, float] | None = None
) -> TipData:
    """Read the tip data of ``source`` (see the module notes for the accepted sources).

    Parameters
    ----------
    source : str
        ``study``, or the path of a ``.csv``, ``.json`` (fit.json) or ``.nc`` file.
    config : Config
        Its ``[sweep]`` Fe x Fc grid is where a polynomial is evaluated.
    select : dict, optional
        ``{name: value}``: keep only the rows (CSV) or the slice (netCDF) at these values of
        further swept quantities.

    Returns
    -------
    TipData

    Raises
    ------
    UserError
        Under ``DATA`` (or ``--select``) for a missing or unreadable file, a missing column,
        a value that is not a finite number, a further swept quantity that varies, or a
        polynomial grid outside the polynomial's box.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> data = read_tip_data("study", default_config())
    >>> data.points, sorted(data.observed), round(float(data.observed["x"][0]), 8)
    (273, ['uz', 'x'], 0.00053)
    """
    select = select or {}
    if source == STUDY_SOURCE:
        _no_select(select, "the study's polynomial")
        return _study(config)
    path = Path(source)
    if not path.is_file():
        raise UserError(
            "DATA", source, "'study' or an existing .csv, .json (fit.json) or .nc file"
        )
    suffix = path.suffix.lower()
    if suffix == ".nc":
        return _netcdf(path, select)
    if suffix == ".json":
        _no_select(select, "a polynomial")
        return _fit_json(path, config)
    if suffix == ".csv":
        return _csv(path, config, select)
    raise UserError("DATA", source, "'study' or a .csv, .json (fit.json) or .nc file")


def _no_select(select: dict[str, float], what: str) -> None:
    if select:
        raise UserError("--select", select, f"nothing to select in {what} (leave --select out)")


def _grid(config: Config) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The ``[sweep]`` Fe x Fc grid as flat arrays, Fe varying slowest [N]."""
    if config.sweep.Fc is None:
        raise UserError(
            "sweep.Fc", None, "an Fc axis: a polynomial is evaluated on the [sweep] Fe x Fc grid"
        )
    fe, fc = np.meshgrid(config.sweep.Fe.grid(), config.sweep.Fc.grid(), indexing="ij")
    return fe.ravel(), fc.ravel()


def _check_box(fe: np.ndarray, fc: np.ndarray, box: dict[str, list[float]], what: str) -> None:
    for name, values in (("Fe", fe), ("Fc", fc)):
        lo, hi = box[name]
        slack = MATCH_RTOL * max(1.0, abs(lo), abs(hi))
        if values.min() < lo - slack or values.max() > hi + slack:
            raise UserError(
                f"sweep.{name}",
                [float(values.min()), float(values.max())],
                f"a grid inside the box of {what}, {name} in [{lo:g}, {hi:g}] N (a polynomial "
                "is not extrapolated)",
            )


def _polynomial_data(
    polynomials: dict[str, tuple[PolynomialSurrogate, list[float]]],
    config: Config,
    source: str,
    kind: str,
    box: dict[str, list[float]] | None,
) -> TipData:
    """The polynomials (each with its coefficients as the source gives them) on the grid."""
    fe, fc = _grid(config)
    if box is not None:
        _check_box(fe, fc, box, source)
    return TipData(
        Fe=fe,
        Fc=fc,
        observed={q: np.asarray(s(fe, fc), dtype=float) for q, (s, _) in polynomials.items()},
        source=source,
        kind=kind,
        polynomials={q: tuple(float(v) for v in c) for q, (_, c) in polynomials.items()},
        box=box,
    )


def _study(config: Config) -> TipData:
    box = {"Fe": list(STUDY_SCALING_FE.bounds), "Fc": list(STUDY_SCALING_FC.bounds)}
    polynomials = {
        quantity: (study_surrogate(table), list(STUDY_COEFFICIENTS[table]))
        for quantity, table in (("x", "x"), ("uz", "z"))
    }
    return _polynomial_data(polynomials, config, STUDY_SOURCE, "study", box)


def _fit_json(path: Path, config: Config) -> TipData:
    fit = read_fit(path)
    names = [q for q in ("ux", "uy", "uz") if q in fit["outputs"]]
    if "uz" not in names:
        raise UserError("DATA", str(path), "a fit.json with outputs ux and uz")
    polynomials = {
        q: (surrogate_from_fit(fit, q), fit["outputs"][q]["coefficients"]) for q in names
    }
    scaling = polynomials["uz"][0]
    box = {"Fe": list(scaling.scaling_Fe.bounds), "Fc": list(scaling.scaling_Fc.bounds)}
    return _polynomial_data(polynomials, config, str(path), "polynomial", box)


def _csv(path: Path, config: Config, select: dict[str, float]) -> TipData:
    header, body = read_table(path)
    if "term" in header:
        _no_select(select, "a coefficient table")
        return _coefficient_table(path, header, body, config)
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise UserError(
            "DATA",
            str(path),
            f"a CSV with columns Fe, Fc, ux, uz (uy optional; SI units), or a coefficient table "
            f"with a term column; missing: {', '.join(missing)}",
        )
    used = [c for c in (*REQUIRED_COLUMNS, "uy") if c in header]
    numeric_extra = [
        c
        for c in header
        if c not in used and all(_is_number(row[header.index(c)]) for row in body)
    ]
    for name in select:
        if name not in numeric_extra:
            raise UserError("--select", name, f"a further numeric column of {path.name}: "
                            f"{numeric_extra or 'none'}")
    rows = [
        (line, row)
        for line, row in enumerate(body, start=2)
        if all(_matches(float(row[header.index(n)]), v) for n, v in select.items())
    ]
    if not rows:
        raise UserError("--select", select, f"values that rows of {path.name} have")
    for name in numeric_extra:
        values = {float(row[header.index(name)]) for _, row in rows}
        if len(values) > 1:
            raise UserError(
                "DATA",
                f"column {name!r} takes {len(values)} values",
                "one value of each further swept quantity: choose one with "
                f"--select {name}=VALUE",
            )
    columns = {
        c: np.array([table_number(path, line, c, row[header.index(c)]) for line, row in rows])
        for c in used
    }
    observed = {q: columns[q] for q in ("ux", "uz")}
    if "uy" in columns and _varies(columns["uy"], columns["ux"], columns["uz"]):
        observed["uy"] = columns["uy"]
    return TipData(columns["Fe"], columns["Fc"], observed, str(path), "measurements")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _matches(value: float, wanted: float) -> bool:
    return abs(value - wanted) <= MATCH_RTOL * max(1.0, abs(wanted))


def _varies(uy: np.ndarray, ux: np.ndarray, uz: np.ndarray) -> bool:
    scale = max(np.ptp(ux), np.ptp(uz), np.finfo(float).tiny)
    return bool(np.ptp(uy) > UY_VARIES_RTOL * scale)


def _coefficient_table(
    path: Path, header: list[str], body: list[list[str]], config: Config
) -> TipData:
    outputs = [c for c in header if c in TABLE_OUTPUTS]
    quantities = [TABLE_OUTPUTS[c] for c in outputs]
    if "uz" not in quantities or not {"ux", "x"} & set(quantities) or len(set(quantities)) < len(
        quantities
    ):
        raise UserError(
            "DATA",
            str(path),
            "a coefficient table with a term column and columns ux (or x) and uz (or z)",
        )
    terms = [row[header.index("term")].strip() for row in body]
    fe, fc = _grid(config)
    scaling_fe, scaling_fc = Scaling.from_values(fe), Scaling.from_values(fc)
    polynomials = {}
    for column, quantity in zip(outputs, quantities, strict=True):
        cells = [row[header.index(column)].strip() for row in body]
        while cells and not cells[-1]:
            cells.pop()
        order = next((k for k in range(13) if len(term_names(k)) == len(cells)), None)
        if order is None or terms[: len(cells)] != term_names(order):
            raise UserError(
                f"DATA {path.name} column {column}",
                terms[: len(cells)],
                "the terms of Eq. (14) in order: 1, Fe, Fc, Fe^2, Fe*Fc, Fc^2, ...",
            )
        coefficients = [table_number(path, k, column, c) for k, c in enumerate(cells, start=2)]
        polynomials[quantity] = (
            PolynomialSurrogate.from_monomial(coefficients, scaling_fe, scaling_fc),
            coefficients,
        )
    return _polynomial_data(polynomials, config, str(path), "polynomial", None)


def _netcdf(path: Path, select: dict[str, float]) -> TipData:
    check_workspace_file(path, "DATA")
    ds = open_workspace(path)
    for name, value in select.items():
        if name not in ds.coords:
            raise UserError("--select", name, f"a coordinate of {path.name}: {sorted(ds.coords)}")
        try:
            ds = ds.sel({name: value})
        except KeyError:
            values = np.asarray(ds[name].values).ravel().tolist()
            raise UserError(f"--select {name}", value, f"one of {values}") from None
    if "fem_ux" in ds.variables:
        return _validation(ds, path)
    return _from_points(workspace_points(ds), path, "workspace")


def _validation(ds: xr.Dataset, path: Path) -> TipData:
    missing = [n for n in ("Fe", "Fc", "fem_ux", "fem_uz") if n not in ds.variables]
    if missing:
        raise UserError("DATA", str(path), f"a validation.nc with {', '.join(missing)}")
    reached = xr.ones_like(ds["fem_ux"], dtype=bool)
    if "converged" in ds.variables:
        reached &= ds["converged"] == 1
    if "load_fraction" in ds.variables:
        reached &= ds["load_fraction"] >= 1.0 - MATCH_RTOL
    tips = xr.Dataset(
        {
            "ux": ds["fem_ux"],
            "uz": ds["fem_uz"],
            **({"uy": ds["fem_uy"]} if "fem_uy" in ds.variables else {}),
            "Fe": ds["Fe"],
            "Fc": ds["Fc"],
            "converged": reached.astype(np.int8),
        }
    )
    return _from_points(workspace_points(tips), path, "validation")


def _from_points(points, path: Path, kind: str) -> TipData:
    if points.skipped_nonfinite:
        raise UserError(
            "DATA",
            str(path),
            f"finite tips in every case used ({points.skipped_nonfinite} cases have NaN or inf; "
            "mark cases that are not data with converged = 0)",
        )
    return TipData(
        Fe=points.Fe,
        Fc=points.Fc,
        observed=dict(points.outputs),
        source=str(path),
        kind=kind,
        skipped=points.skipped_nonconverged,
    )


def tip_data_json(data: TipData) -> dict[str, object]:
    """What ``calibration.json`` says about the data (JSON-ready; schema in CONTRACTS.md)."""
    return {
        "source": data.source,
        "kind": data.kind,
        "points": data.points,
        "observations": data.observations,
        "quantities": list(data.observed),
        "skipped": data.skipped,
        "box": data.box,
        "Fe_range": [float(data.Fe.min()), float(data.Fe.max())],
        "Fc_range": [float(data.Fc.min()), float(data.Fc.max())],
    }
