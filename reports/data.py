"""Read the result files of a run folder into one object, :class:`RunData`.

Nothing here solves or evaluates anything: it only reads ``workspace.nc``, ``fit.json``,
``surrogates.nc``, ``validation.nc`` and ``trajectory.nc`` (schemas in ``docs/CONTRACTS.md``)
and checks that they are usable (fit.json's polynomials by :mod:`reports.fit_checks`, the
polynomials evaluated by :mod:`reports.surrogates`); the workspace's values on its (Fe, Fc)
grid are read by :mod:`reports.grids`.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import xarray as xr

from reports.errors import ReportError
from reports.files import FIT, SURROGATES, TRAJECTORY, VALIDATION, WORKSPACE
from reports.fit_checks import check_fit
from reports.surrogates import check_surrogates

WORKSPACE_VARS = ("ux", "uz")
"""Variables of ``workspace.nc`` that the report cannot do without (a user's measured data may
have only these over Fe and Fc; ``x``, ``z``, ``converged`` and ``centerline`` are used when
present)."""

VALIDATION_VARS = (
    "Fe",
    "Fc",
    "rod_x",
    "rod_z",
    "fem_x",
    "fem_z",
    "tip_error",
    "converged",
)
"""Variables of ``validation.nc`` that the report cannot do without."""


@dataclass
class RunData:
    """Everything the report shows, as read from one run folder.

    Attributes
    ----------
    run_dir : Path
        The run folder.
    workspace : xarray.Dataset
        Contents of ``workspace.nc`` (loaded into memory).
    config : dict
        The resolved configuration, decoded from the ``config`` attribute (``{}`` if absent).
    fit : dict or None
        Contents of ``fit.json``, or None when the file is absent.
    validation : xarray.Dataset or None
        Contents of ``validation.nc``, or None when the file is absent.
    vtu_files : list of Path
        FEM result meshes listed in the ``vtu_files`` attribute of ``validation.nc`` that exist.
    vtu_points : list of int or None
        For each of ``vtu_files``, the index of its validation point (the list is taken to
        follow the ``point`` dimension when it has one entry per point), else None.
    missing_vtu : list of str
        Entries of ``vtu_files`` whose file does not exist, and entries refused because they
        lead outside the run folder (marked so).
    refused_vtu : list of str
        Entries of ``vtu_files`` that resolve outside the run folder (``../x.vtu``, an absolute
        path, a symbolic link out): never opened, see :func:`inside_run`.
    sliced : dict
        Swept dimensions beyond Fe and Fc, each reduced to its first value (name to value).
    surrogates : xarray.Dataset or None
        Contents of ``surrogates.nc`` (the polynomials of ``fit.json`` evaluated by the fit
        stage, checked against fit.json and the workspace's grid), or None without a fit or
        without the file.
    trajectory : xarray.Dataset or None
        Contents of ``trajectory.nc`` (dynamics over ``time``), or None when absent.
    """

    run_dir: Path
    workspace: xr.Dataset
    config: dict[str, Any]
    fit: dict[str, Any] | None = None
    validation: xr.Dataset | None = None
    vtu_files: list[Path] = field(default_factory=list)
    vtu_points: list[int | None] = field(default_factory=list)
    missing_vtu: list[str] = field(default_factory=list)
    refused_vtu: list[str] = field(default_factory=list)
    sliced: dict[str, object] = field(default_factory=dict)
    surrogates: xr.Dataset | None = None
    trajectory: xr.Dataset | None = None

    @property
    def study_block(self) -> dict[str, Any] | None:
        """The ``study`` block of ``fit.json`` (schema in CONTRACTS.md), or None."""
        block = self.fit.get("study") if self.fit is not None else None
        return block if isinstance(block, dict) else None

    @property
    def surrogates_missing(self) -> bool:
        """A fit without ``surrogates.nc`` (an older softreach's, or a fit.json written by
        hand): what needs the polynomials evaluated is left out."""
        return self.fit is not None and self.surrogates is None

    @property
    def study_evaluated(self) -> bool:
        """The study's Tables 1-2 (and our cubic) are in ``surrogates.nc``, evaluated."""
        return self.study_block is not None and self.surrogates is not None


def inside_run(run_dir: Path, entry: object) -> Path | None:
    """``run_dir / entry`` when it resolves (symbolic links followed) inside ``run_dir``, else
    None: a path read from a result file is never followed out of the run folder.

    Examples
    --------
    >>> inside_run(Path("runs/a"), "fem/point_00.vtu").as_posix()
    'runs/a/fem/point_00.vtu'
    >>> inside_run(Path("runs/a"), "../b/x.vtu") is None, inside_run(Path("runs/a"), "/x.vtu")
    (True, None)
    """
    path = run_dir / str(entry)
    try:
        inside = path.resolve().is_relative_to(run_dir.resolve())
    except (OSError, RuntimeError, ValueError):  # a symlink loop, a NUL byte
        inside = False
    return path if inside else None


def _decode_config(raw: object, key: str) -> dict[str, Any]:
    """Decode a JSON ``config`` attribute; an absent attribute gives ``{}``."""
    if raw is None:
        return {}
    try:
        value = json.loads(str(raw))
    except json.JSONDecodeError as exc:
        raise ReportError(key, str(raw)[:60], f"a JSON object ({exc.msg})") from exc
    if not isinstance(value, dict):
        raise ReportError(key, str(raw)[:60], "a JSON object")
    return value


def config_section(config: dict[str, Any], *keys: str) -> dict[str, Any]:
    """``config[k1][k2]...`` when every level is a dict, else ``{}``.

    Examples
    --------
    >>> config_section({"robot": {"chambers": {"count": 3}}}, "robot", "chambers")
    {'count': 3}
    >>> config_section({"robot": {"length": 0.1}}, "robot", "length")
    {}
    """
    node: Any = config
    for key in keys:
        node = node.get(key) if isinstance(node, dict) else None
    return node if isinstance(node, dict) else {}


def _open_netcdf(path: Path) -> xr.Dataset:
    """The netCDF file at ``path``, loaded into memory; ReportError when it cannot be read."""
    try:
        with xr.open_dataset(path) as ds:
            return ds.load()
    except (OSError, ValueError) as exc:
        raise ReportError(str(path), "unreadable", f"a netCDF file ({exc})") from exc


def _read_workspace(run_dir: Path) -> tuple[xr.Dataset, dict[str, object]]:
    """``workspace.nc`` checked for what the report needs, with each swept dimension beyond Fe
    and Fc reduced to its first value; returns the workspace and those values by name."""
    ws_path = run_dir / WORKSPACE
    if not ws_path.is_file():
        raise ReportError(
            "run_dir",
            str(run_dir),
            f"a run folder containing {WORKSPACE} (run `softreach sweep` first)",
        )
    workspace = _open_netcdf(ws_path)
    missing = [v for v in WORKSPACE_VARS if v not in workspace.variables]
    missing += [d for d in ("Fe", "Fc") if d not in workspace.dims]
    if missing:
        raise ReportError(
            f"{ws_path.name} variables",
            missing,
            f"{WORKSPACE} must hold " + ", ".join(WORKSPACE_VARS) + " over dims Fe, Fc",
        )
    if "centerline" in workspace and not {"node", "xyz"} <= set(workspace["centerline"].dims):
        raise ReportError(
            f"{ws_path.name} centerline dims", workspace["centerline"].dims, "(Fe, Fc, node, xyz)"
        )
    sliced: dict[str, object] = {}
    # the study's own dims are those of its tips; others (the check cases' "check") are kept
    for dim in [d for d in workspace["ux"].dims if d not in ("Fe", "Fc", "node", "xyz")]:
        first = workspace[dim].values[0] if dim in workspace.coords else 0
        sliced[str(dim)] = first.item() if hasattr(first, "item") else first
        workspace = workspace.isel({dim: 0})
    return workspace, sliced


def _read_fit(fit_path: Path) -> dict[str, Any] | None:
    """``fit.json`` with its ``outputs`` object and its polynomials checked, None when the file
    is absent."""
    if not fit_path.is_file():
        return None
    try:
        fit = json.loads(fit_path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ReportError(str(fit_path), "unreadable", f"a JSON file ({exc})") from exc
    if not isinstance(fit, dict) or not isinstance(fit.get("outputs"), dict):
        raise ReportError(str(fit_path), "no 'outputs' object", f"{FIT} as in CONTRACTS.md")
    check_fit(fit)
    return fit


def _read_surrogates(
    path: Path, fit: dict[str, Any], workspace: xr.Dataset
) -> xr.Dataset | None:
    """``surrogates.nc`` checked against ``fit`` and ``workspace``, None when it is absent."""
    if not path.is_file():
        return None
    surfaces = _open_netcdf(path)
    check_surrogates(surfaces, fit, workspace, fit_bytes=(path.parent / FIT).read_bytes())
    return surfaces


def _read_trajectory(trajectory_path: Path) -> xr.Dataset | None:
    """``trajectory.nc`` with its dimension ``time``, None when the file is absent."""
    if not trajectory_path.is_file():
        return None
    trajectory = _open_netcdf(trajectory_path)
    if "time" not in trajectory.dims:
        raise ReportError(f"{TRAJECTORY} dims", tuple(trajectory.dims), "a dimension 'time' (s)")
    return trajectory


def _read_validation(val_path: Path) -> xr.Dataset | None:
    """``validation.nc`` with the variables the report needs, None when the file is absent."""
    if not val_path.is_file():
        return None
    validation = _open_netcdf(val_path)
    lacking = [v for v in VALIDATION_VARS if v not in validation.variables]
    if lacking:
        raise ReportError(
            f"{val_path.name} variables",
            lacking,
            f"{VALIDATION} must hold " + ", ".join(VALIDATION_VARS),
        )
    return validation


def _list_vtu(data: RunData) -> None:
    """Sort the entries of ``validation.nc`` ``vtu_files`` into ``data.vtu_files`` (with their
    ``vtu_points``), ``missing_vtu`` and ``refused_vtu`` (outside the run folder: warned of,
    never opened)."""
    assert data.validation is not None
    raw = data.validation.attrs.get("vtu_files", "[]")
    try:
        listed = json.loads(str(raw))
    except json.JSONDecodeError as exc:
        raise ReportError(f"{VALIDATION} vtu_files", str(raw)[:60], "a JSON list") from exc
    listed = listed if isinstance(listed, list) else []
    per_point = len(listed) == data.validation.sizes.get("point", -1)
    for index, rel in enumerate(listed):
        path = inside_run(data.run_dir, rel)
        if path is None:
            warnings.warn(
                f"{VALIDATION} vtu_files entry {str(rel)!r} lies outside the run "
                f"folder {data.run_dir}: not opened",
                stacklevel=3,  # at the caller of load_run
            )
            data.refused_vtu.append(str(rel))
            data.missing_vtu.append(f"{rel} (outside the run folder, not opened)")
        elif path.is_file():
            data.vtu_files.append(path)
            data.vtu_points.append(index if per_point else None)
        else:
            data.missing_vtu.append(str(rel))


def load_run(run_dir: Path) -> RunData:
    """Read the result files of ``run_dir``.

    Parameters
    ----------
    run_dir : Path
        A run folder holding ``workspace.nc`` and optionally ``fit.json`` (with
        ``surrogates.nc``), ``validation.nc`` and ``trajectory.nc``.

    Returns
    -------
    RunData
        The loaded files.

    Raises
    ------
    ReportError
        If ``workspace.nc`` is missing, unreadable or lacks a variable the report needs, if
        ``fit.json``, ``surrogates.nc``, ``validation.nc`` or ``trajectory.nc`` exist but
        cannot be read, or if fit.json's polynomials are malformed or surrogates.nc does not
        hold them on the workspace's grid.
    """
    run_dir = Path(run_dir)
    workspace, sliced = _read_workspace(run_dir)
    data = RunData(
        run_dir=run_dir,
        workspace=workspace,
        sliced=sliced,
        config=_decode_config(workspace.attrs.get("config"), f"{WORKSPACE} config"),
    )
    data.fit = _read_fit(run_dir / FIT)
    if data.fit is not None:
        data.surrogates = _read_surrogates(run_dir / SURROGATES, data.fit, workspace)
    data.trajectory = _read_trajectory(run_dir / TRAJECTORY)
    data.validation = _read_validation(run_dir / VALIDATION)
    if data.validation is not None:
        _list_vtu(data)
    return data


def finite_or_none(value: object) -> float | None:
    """Return ``value`` as a float, or None when it is missing or not finite.

    Parameters
    ----------
    value : object
        A number read from a file (may be None or NaN).

    Returns
    -------
    float or None
        The number, or None.

    Examples
    --------
    >>> finite_or_none("nan") is None
    True
    >>> finite_or_none(2)
    2.0
    """
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None
