"""A NetCDF file's contents as plain arrays, written without xarray.

``xarray.Dataset.to_netcdf`` costs a fresh ``softreach sweep`` more than its solve: importing
xarray loads pandas, building its variables loads ``dask.array`` and writing asks ``distributed``
for a scheduler, about a second together. :class:`Contents` holds what a stage writes (data
variables, coordinates, attributes), :func:`write_netcdf` writes it with netCDF4 directly, making
the same calls in the same order as xarray's netCDF4 backend (so the file is the one
``to_netcdf`` writes, byte for byte; ``tests/pipelines/test_ncfile.py`` compares them), and
:meth:`Contents.to_dataset` gives the xarray Dataset for code that works on one.

Only what softreach's files hold is supported: numbers and unicode strings. xarray's encoding of
those, reproduced here: a floating variable gets ``_FillValue = NaN``; a coordinate that is not a
dimension is named in the ``coordinates`` attribute of every other variable that has all its
dimensions (or in a global ``coordinates`` attribute if there is none); strings are written as
variable-length strings.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

#: dtype kinds written as they are: signed and unsigned integers, floats, unicode strings.
SUPPORTED_KINDS = "iufU"


@dataclass(frozen=True)
class Field:
    """One variable: its dimension names, its values and its attributes (units, long_name...)."""

    dims: tuple[str, ...]
    data: np.ndarray
    attrs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "data", np.asarray(self.data))
        if self.data.ndim != len(self.dims):
            raise ValueError(f"{self.data.ndim}-d data on the dimensions {self.dims}")
        if self.data.dtype.kind not in SUPPORTED_KINDS:
            raise TypeError(f"dtype {self.data.dtype} is not written by pipelines.files.netcdf")


@dataclass(frozen=True)
class Contents:
    """A file's contents: data variables, coordinates and global attributes, in file order."""

    data_vars: Mapping[str, Field]
    coords: Mapping[str, Field]
    attrs: Mapping[str, Any]

    def variables(self) -> dict[str, Field]:
        """Data variables then coordinates, the order in which xarray writes them."""
        return {**self.data_vars, **self.coords}

    def to_dataset(self) -> xr.Dataset:
        """The same contents as an ``xarray.Dataset`` (imports xarray)."""
        import xarray as xr

        def variable(f: Field) -> xr.Variable:
            return xr.Variable(f.dims, f.data, dict(f.attrs))

        return xr.Dataset(
            {name: variable(f) for name, f in self.data_vars.items()},
            coords={name: variable(f) for name, f in self.coords.items()},
            attrs=dict(self.attrs),
        )


def _encoded_attrs(contents: Contents) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """Each variable's attributes as written (``_FillValue`` first, then its own attributes,
    then ``coordinates``) and the global attributes, as xarray's CF encoding gives them."""
    variables = contents.variables()
    dims = {d for f in variables.values() for d in f.dims}
    auxiliary = {name for name in contents.coords if name not in dims and " " not in name}
    named: dict[str, set[str]] = {name: set() for name in variables}
    for coord in auxiliary:
        target = set(variables[coord].dims)
        for name, f in variables.items():
            if name not in auxiliary and name not in f.dims and target <= set(f.dims):
                named[name].add(coord)
    encoded = {}
    for name, f in variables.items():
        attrs = dict(f.attrs)
        if f.data.dtype.kind == "f" and "_FillValue" not in attrs:
            attrs = {"_FillValue": f.data.dtype.type(np.nan), **attrs}
        if "coordinates" not in attrs and named[name]:
            attrs["coordinates"] = " ".join(sorted(named[name]))
        encoded[name] = attrs
    written = {c for attrs in encoded.values() for c in str(attrs.get("coordinates", "")).split()}
    unnamed = auxiliary - written
    attrs = dict(contents.attrs)
    if unnamed and "coordinates" not in attrs:
        attrs["coordinates"] = " ".join(sorted(unnamed))
    return encoded, attrs


def _list_of_strings(value: Any) -> bool:
    """Whether a global attribute is written as a list of strings (xarray's test)."""
    array = np.asarray(value)
    return array.dtype.kind in "US" and array.size > 1


def write_netcdf(contents: Contents, path: str | os.PathLike[str]) -> None:
    """Write ``contents`` to ``path`` (NETCDF4 format), as ``contents.to_dataset().to_netcdf``
    would.

    Parameters
    ----------
    contents : Contents
        The variables (SI values with their ``units`` attributes) and global attributes.
    path : path
        The file; an existing one is replaced.
    """
    import netCDF4  # only a command that writes a NetCDF file pays for it

    encoded, global_attrs = _encoded_attrs(contents)
    variables = contents.variables()
    with netCDF4.Dataset(
        os.fspath(path), mode="w", clobber=True, diskless=False, persist=False, format="NETCDF4"
    ) as ds:
        for key, value in global_attrs.items():
            if _list_of_strings(value):  # NC_STRING; a single string stays NC_CHAR
                ds.setncattr_string(key, value)
            else:
                ds.setncattr(key, value)
        sizes: dict[str, int] = {}
        for f in variables.values():
            sizes.update(zip(f.dims, f.data.shape, strict=True))
        for dim, size in sizes.items():
            ds.createDimension(dim, size=size)
        for name, f in variables.items():
            attrs = dict(encoded[name])
            fill_value = attrs.pop("_FillValue", None)
            var = ds.createVariable(
                varname=name,
                datatype=str if f.data.dtype.kind == "U" else f.data.dtype,
                dimensions=f.dims,
                zlib=False,
                complevel=4,
                shuffle=True,
                fletcher32=False,
                contiguous=False,
                chunksizes=None,
                endian="native",
                least_significant_digit=None,
                fill_value=fill_value,
            )
            var.setncatts(attrs)
            var.set_auto_maskandscale(False)
            var.set_auto_chartostring(False)
            var[...] = f.data
