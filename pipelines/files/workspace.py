"""Read a dataset in the ``workspace.nc`` schema into its usable (converged, finite) points.

Public API (stable; used by ``pipelines.fit.workspace`` and ``pipelines.fit.tables``)
---------------------------------------------------------------------
``open_workspace(dataset) -> xarray.Dataset``
    The dataset itself, or the file it names loaded into memory.
``workspace_points(dataset) -> WorkspacePoints``
    The usable cases as flat arrays: loads [N], tip displacements [m], tip x [m], counts.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from pipelines.errors import UserError

__all__ = [
    "REQUIRED_VARIABLES",
    "UY_VARIES_RTOL",
    "WorkspacePoints",
    "check_workspace_file",
    "open_workspace",
    "workspace_points",
]

REQUIRED_VARIABLES = ("Fe", "Fc", "ux", "uz")
#: First bytes of a netCDF file: classic, 64-bit offset, CDF-5, and netCDF-4 (HDF5).
NETCDF_SIGNATURES = (b"CDF\x01", b"CDF\x02", b"CDF\x05", b"\x89HDF\r\n\x1a\n")
#: Relative spread of ``uy`` (against ux, uz) below which ``uy`` counts as not varying.
UY_VARIES_RTOL = 1e-9


@dataclass(frozen=True)
class WorkspacePoints:
    """The usable cases of a workspace, flattened.

    Attributes
    ----------
    Fe, Fc : ndarray
        Tip load and chamber force of each used case [N].
    outputs : dict[str, ndarray]
        Fitted tip displacements by name (``ux``, ``uz`` and ``uy`` if it varies) [m].
    units : dict[str, str]
        Units of each output.
    tip_x : ndarray
        Tip's horizontal coordinate ``x`` of each used case [m] (``ux`` if the file has no x).
    total, skipped_nonconverged, skipped_nonfinite : int
        Number of cases in the file, and of those left out.
    """

    Fe: NDArray[np.float64]
    Fc: NDArray[np.float64]
    outputs: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    tip_x: NDArray[np.float64]
    total: int
    skipped_nonconverged: int
    skipped_nonfinite: int


def check_workspace_file(path: str | os.PathLike[str], key: str = "workspace") -> Path:
    """``path`` if it is an existing netCDF file that opens, else UserError under ``key``.

    Reads only the signature and the header (the data stay on disk), so a text file or a
    damaged file is refused before any work.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> text = pathlib.Path(tempfile.mkdtemp()) / "notes.nc"
    >>> _ = text.write_text("Fe,Fc,ux")
    >>> check_workspace_file(text)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: workspace = '...notes.nc': a netCDF file (... no netCDF signature)
    """
    path = Path(path)
    if not path.is_file():
        raise UserError(key, str(path), "an existing workspace.nc file")
    try:
        with path.open("rb") as handle:
            head = handle.read(8)
    except OSError as exc:
        raise UserError(key, str(path), f"a readable file ({exc.strerror})") from None
    if not head.startswith(NETCDF_SIGNATURES):
        raise UserError(
            key, str(path), "a netCDF file (workspace.nc schema; this one has no netCDF signature)"
        )
    try:
        with xr.open_dataset(path):
            pass
    except Exception as exc:  # noqa: BLE001 - whatever the backend raises, the file is at fault
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError(key, str(path), f"a readable netCDF file ({reason})") from None
    return path


def open_workspace(dataset: xr.Dataset | str | os.PathLike[str]) -> xr.Dataset:
    """The dataset itself, or the netCDF file ``dataset`` names, loaded into memory.

    Parameters
    ----------
    dataset : xarray.Dataset or path
        A dataset in the ``workspace.nc`` schema, or the path of one.

    Returns
    -------
    xarray.Dataset

    Raises
    ------
    UserError
        If the path is not an existing, readable netCDF file.

    Examples
    --------
    >>> open_workspace("no/such/workspace.nc")
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: workspace = 'no/such/workspace.nc': an existing workspace.nc file
    """
    if isinstance(dataset, xr.Dataset):
        return dataset
    path = check_workspace_file(dataset)
    try:
        return xr.load_dataset(path)
    except (OSError, ValueError, RuntimeError, KeyError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise UserError("workspace", str(path), f"a readable netCDF file ({reason})") from exc


def workspace_points(dataset: xr.Dataset | str | os.PathLike[str]) -> WorkspacePoints:
    """Extract the converged, finite cases of a ``workspace.nc`` dataset as flat arrays.

    ``Fe`` and ``Fc`` may be grid coordinates (the sweep's layout) or per-point variables
    (a user's scattered measurements); they are broadcast against ``ux``.

    Parameters
    ----------
    dataset : xarray.Dataset or path
        Workspace with ``Fe, Fc`` [N] and ``ux, uz`` [m] over the Fe and Fc dims only;
        ``uy``, ``x`` [m] and ``converged`` are used when present.

    Returns
    -------
    WorkspacePoints
        The converged, finite cases (``uy`` only when it varies).

    Raises
    ------
    UserError
        If one of ``Fe, Fc, ux, uz`` is missing, or no case is usable.

    Examples
    --------
    >>> import xarray as xr
    >>> ds = xr.Dataset({"ux": ("Fe", [0.0, 1e-3]), "uz": ("Fe", [0.0, -1e-3]),
    ...                  "Fc": ("Fe", [0.0, 1.0])}, coords={"Fe": [0.0, 1.0]})
    >>> workspace_points(ds).Fc.tolist()
    [0.0, 1.0]
    """
    ds = open_workspace(dataset)
    for name in REQUIRED_VARIABLES:
        if name not in ds.variables:
            raise UserError(
                "workspace", f"missing variable {name!r}", "a file with Fe, Fc, ux and uz"
            )
    swept = set(ds["Fe"].dims) | set(ds["Fc"].dims)
    if not set(ds["ux"].dims) <= swept:
        raise UserError(
            "workspace",
            f"ux dims {tuple(ds['ux'].dims)}",
            "ux over the Fe and Fc dims only (select one value of the other swept quantities)",
        )
    names = ["ux", "uz"] + (["uy"] if "uy" in ds.variables else [])
    extra = ["x"] if "x" in ds.variables else []
    arrays = xr.broadcast(*(ds[n] for n in ["ux", "Fe", "Fc", *names[1:], *extra]))
    template = arrays[0]
    flat = {
        n: np.asarray(a.transpose(*template.dims).values, dtype=float).ravel()
        for n, a in zip(["ux", "Fe", "Fc", *names[1:], *extra], arrays, strict=True)
    }
    total = flat["ux"].size
    converged = np.ones(total, dtype=bool)
    if "converged" in ds.variables:
        conv = xr.broadcast(ds["converged"], template)[0].transpose(*template.dims)
        converged = np.asarray(conv.values).ravel() == 1
    finite = np.logical_and.reduce([np.isfinite(flat[n]) for n in flat])
    use = converged & finite
    if not np.any(use):
        raise UserError("workspace", f"{total} cases", "at least one converged, finite case")
    outputs = {n: flat[n][use] for n in names}
    if "uy" in outputs:
        scale = max(np.ptp(outputs["ux"]), np.ptp(outputs["uz"]), np.finfo(float).tiny)
        if np.ptp(outputs["uy"]) <= UY_VARIES_RTOL * scale:
            del outputs["uy"]
    units = {n: str(ds[n].attrs.get("units", "m")) for n in outputs}
    return WorkspacePoints(
        Fe=flat["Fe"][use],
        Fc=flat["Fc"][use],
        outputs=outputs,
        units=units,
        tip_x=flat.get("x", flat["ux"])[use],
        total=total,
        skipped_nonconverged=int(np.sum(~converged)),
        skipped_nonfinite=int(np.sum(converged & ~finite)),
    )
