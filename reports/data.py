"""Read the result files of a run folder into one object, and evaluate fitted surrogates.

Nothing here solves anything: it only reads ``workspace.nc``, ``fit.json`` and
``validation.nc`` (schemas in ``docs/CONTRACTS.md``) and checks that they are usable. The
polynomials of ``fit.json`` are evaluated by :class:`pipelines.fit.surrogate.PolynomialSurrogate`
(the project's one evaluator), rebuilt with :func:`pipelines.fit.surrogate.surrogate_from_fit`.
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from pipelines.fit.surrogate import (
    PolynomialSurrogate,
    n_terms,
    surrogate_from_fit,
    term_names,
)
from reports.errors import ReportError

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

STUDY_OUTPUTS = {"x": 1, "z": 2}
"""The study's polynomials in the ``study`` block of ``fit.json``, with their table number."""

TRAJECTORY = "trajectory.nc"
"""Optional result of ``softreach simulate`` (damped dynamics over the dimension ``time``)."""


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
    surrogates : dict of str to PolynomialSurrogate
        The polynomial of each output of ``fit.json`` (empty without a fit).
    study : dict of str to PolynomialSurrogate
        The study's Tables 1-2 polynomials (``"x"``, ``"z"``) from the ``study`` block of
        ``fit.json`` (empty when the block is absent).
    study_ours : dict of str to PolynomialSurrogate
        Our own order-3 polynomials of the same block (``"x"``, ``"z"``; an entry is absent
        when the block has none).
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
    surrogates: dict[str, PolynomialSurrogate] = field(default_factory=dict)
    study: dict[str, PolynomialSurrogate] = field(default_factory=dict)
    study_ours: dict[str, PolynomialSurrogate] = field(default_factory=dict)
    trajectory: xr.Dataset | None = None

    @property
    def study_block(self) -> dict[str, Any] | None:
        """The ``study`` block of ``fit.json`` (schema in CONTRACTS.md), or None."""
        block = self.fit.get("study") if self.fit is not None else None
        return block if isinstance(block, dict) and self.study else None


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


def _finite(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)


def fit_surrogates(fit: dict[str, Any]) -> dict[str, PolynomialSurrogate]:
    """Check the polynomials of a ``fit.json`` dict and rebuild them.

    Parameters
    ----------
    fit : dict
        ``fit.json`` content with an ``outputs`` object.

    Returns
    -------
    dict of str to PolynomialSurrogate
        One per output; each evaluates in the output's units at ``Fe, Fc`` in newtons.

    Raises
    ------
    ReportError
        If the scaling is not finite centres with positive half ranges [N], or an output's
        ``terms`` are not ``term_names(order)`` or its ``coefficients`` not one finite number
        per term.

    Examples
    --------
    >>> fit = {"scaling": {"Fe": {"center": 3.0, "half_range": 3.0},
    ...                    "Fc": {"center": 5.0, "half_range": 5.0}},
    ...        "outputs": {"ux": {"order": 1, "terms": ["1", "Fe", "Fc"],
    ...                           "coefficients": [1e-3, 0.0, 2e-3]}}}
    >>> round(float(fit_surrogates(fit)["ux"](0.0, 2.0)), 12)   # 1e-3 m + 2e-3 m/N * 2 N
    0.005
    >>> fit["outputs"]["ux"]["terms"] = ["1", "Fe", "P"]
    >>> fit_surrogates(fit)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reports.errors.ReportError: fit.json outputs.ux.terms = ['1', 'Fe', 'P']: the terms of ...
    """
    scaling = fit.get("scaling")
    for name in ("Fe", "Fc"):
        entry = scaling.get(name) if isinstance(scaling, dict) else None
        ok = (
            isinstance(entry, dict)
            and _finite(entry.get("center"))
            and _finite(entry.get("half_range"))
            and entry["half_range"] > 0
        )
        if not ok:
            raise ReportError(
                f"fit.json scaling.{name}", entry, "finite center and positive half_range in N"
            )
    surrogates = {}
    for name, out in fit["outputs"].items():
        key = f"fit.json outputs.{name}"
        order = out.get("order") if isinstance(out, dict) else None
        if isinstance(order, bool) or not isinstance(order, int) or order < 0:
            raise ReportError(f"{key}.order", order, "a non-negative integer")
        if out.get("terms") != term_names(order):
            raise ReportError(
                f"{key}.terms",
                out.get("terms"),
                f"the terms of order {order} in Eq. (14) order: {term_names(order)}",
            )
        coefs = out.get("coefficients")
        if not (
            isinstance(coefs, list)
            and len(coefs) == n_terms(order)
            and all(_finite(c) for c in coefs)
        ):
            raise ReportError(
                f"{key}.coefficients", coefs, f"{n_terms(order)} finite numbers (one per term)"
            )
        surrogates[name] = surrogate_from_fit(fit, name)
    return surrogates


def _interval_scaling(block: dict[str, Any]) -> dict[str, Any]:
    """The ``scaling`` entry of a fit.json dict equivalent to the block's ``interval``."""
    interval = block.get("interval")
    scaling: dict[str, Any] = {}
    for name in ("Fe", "Fc"):
        bounds = interval.get(name) if isinstance(interval, dict) else None
        ok = (
            isinstance(bounds, list)
            and len(bounds) == 2
            and all(_finite(b) for b in bounds)
            and bounds[1] > bounds[0]
        )
        if not ok:
            raise ReportError(f"fit.json study.interval.{name}", bounds, "[low, high] in N")
        scaling[name] = {
            "center": 0.5 * (bounds[0] + bounds[1]),
            "half_range": 0.5 * (bounds[1] - bounds[0]),
        }
    return scaling


def study_surrogates(
    fit: dict[str, Any],
) -> tuple[dict[str, PolynomialSurrogate], dict[str, PolynomialSurrogate]]:
    """Rebuild the polynomials of the ``study`` block of a ``fit.json`` dict.

    Parameters
    ----------
    fit : dict
        ``fit.json`` content; without a ``study`` block nothing is rebuilt.

    Returns
    -------
    study, ours : dict of str to PolynomialSurrogate
        The study's Tables 1-2 (``"x"``, ``"z"``) and our own cubic of the same cases (an
        output is left out of ``ours`` when the block has none); both evaluate in metres at
        ``Fe, Fc`` in newtons.

    Raises
    ------
    ReportError
        If the block's ``interval`` is not two increasing finite bounds per force, or an
        output's coefficients are not 10 finite numbers (a cubic in Eq. (14) order).

    Examples
    --------
    >>> table_1 = [0.00053, -0.001239, 0.00431, 0.0005059, -0.0008825,
    ...            -1.349e-5, -5.366e-5, 6.66e-5, 4.519e-6, -5.082e-7]
    >>> block = {"interval": {"Fe": [0.0, 6.0], "Fc": [0.0, 10.0]},
    ...          "outputs": {"x": {"coefficients": table_1, "ours": None},
    ...                      "z": {"coefficients": [0.0] * 10, "ours": None}}}
    >>> study, ours = study_surrogates({"study": block})
    >>> round(float(study["x"](0.0, 1.0)), 10), sorted(ours)   # c0 + c2 + c5 + c9 [m]
    (0.0048260018, [])
    """
    block = fit.get("study")
    if block is None:
        return {}, {}
    if not isinstance(block, dict) or not isinstance(block.get("outputs"), dict):
        raise ReportError("fit.json study", str(block)[:60], "the study block of CONTRACTS.md")
    scaling = _interval_scaling(block)
    study: dict[str, PolynomialSurrogate] = {}
    ours: dict[str, PolynomialSurrogate] = {}
    for name in STUDY_OUTPUTS:
        out = block["outputs"].get(name)
        if not isinstance(out, dict):
            raise ReportError(f"fit.json study.outputs.{name}", out, "an object (CONTRACTS.md)")
        own = out.get("ours")
        for target, key, coefs in (
            (study, f"study.outputs.{name}.coefficients", out.get("coefficients")),
            (
                ours,
                f"study.outputs.{name}.ours.coefficients",
                own.get("coefficients") if isinstance(own, dict) else None,
            ),
        ):
            if coefs is None and target is ours:
                continue
            if not (
                isinstance(coefs, list)
                and len(coefs) == n_terms(3)
                and all(_finite(c) for c in coefs)
            ):
                raise ReportError(f"fit.json {key}", coefs, "10 finite numbers (a cubic)")
            fake = {"scaling": scaling, "outputs": {name: {"order": 3, "coefficients": coefs}}}
            target[name] = surrogate_from_fit(fake, name)
    return study, ours


def load_run(run_dir: Path) -> RunData:
    """Read the result files of ``run_dir``.

    Parameters
    ----------
    run_dir : Path
        A run folder holding ``workspace.nc`` and optionally ``fit.json``, ``validation.nc``
        and ``trajectory.nc``.

    Returns
    -------
    RunData
        The loaded files.

    Raises
    ------
    ReportError
        If ``workspace.nc`` is missing, unreadable or lacks a variable the report needs, or if
        ``fit.json``, ``validation.nc`` or ``trajectory.nc`` exist but cannot be read.
    """
    run_dir = Path(run_dir)
    ws_path = run_dir / "workspace.nc"
    if not ws_path.is_file():
        raise ReportError(
            "run_dir",
            str(run_dir),
            "a run folder containing workspace.nc (run `softreach sweep` first)",
        )
    try:
        with xr.open_dataset(ws_path) as ds:
            workspace = ds.load()
    except (OSError, ValueError) as exc:
        raise ReportError(str(ws_path), "unreadable", f"a netCDF file ({exc})") from exc
    missing = [v for v in WORKSPACE_VARS if v not in workspace.variables]
    missing += [d for d in ("Fe", "Fc") if d not in workspace.dims]
    if missing:
        raise ReportError(
            f"{ws_path.name} variables",
            missing,
            "workspace.nc must hold " + ", ".join(WORKSPACE_VARS) + " over dims Fe, Fc",
        )
    if "centerline" in workspace and not {"node", "xyz"} <= set(workspace["centerline"].dims):
        raise ReportError(
            f"{ws_path.name} centerline dims", workspace["centerline"].dims, "(Fe, Fc, node, xyz)"
        )
    sliced: dict[str, object] = {}
    for dim in [d for d in workspace.dims if d not in ("Fe", "Fc", "node", "xyz")]:
        first = workspace[dim].values[0] if dim in workspace.coords else 0
        sliced[str(dim)] = first.item() if hasattr(first, "item") else first
        workspace = workspace.isel({dim: 0})
    data = RunData(
        run_dir=run_dir,
        workspace=workspace,
        sliced=sliced,
        config=_decode_config(workspace.attrs.get("config"), "workspace.nc config"),
    )

    fit_path = run_dir / "fit.json"
    if fit_path.is_file():
        try:
            data.fit = json.loads(fit_path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ReportError(str(fit_path), "unreadable", f"a JSON file ({exc})") from exc
        if not isinstance(data.fit, dict) or not isinstance(data.fit.get("outputs"), dict):
            raise ReportError(str(fit_path), "no 'outputs' object", "fit.json as in CONTRACTS.md")
        data.surrogates = fit_surrogates(data.fit)
        data.study, data.study_ours = study_surrogates(data.fit)

    trajectory_path = run_dir / TRAJECTORY
    if trajectory_path.is_file():
        try:
            with xr.open_dataset(trajectory_path) as ds:
                data.trajectory = ds.load()
        except (OSError, ValueError) as exc:
            raise ReportError(str(trajectory_path), "unreadable", f"a netCDF file ({exc})") from exc
        if "time" not in data.trajectory.dims:
            raise ReportError(
                f"{TRAJECTORY} dims", tuple(data.trajectory.dims), "a dimension 'time' (s)"
            )

    val_path = run_dir / "validation.nc"
    if val_path.is_file():
        try:
            with xr.open_dataset(val_path) as ds:
                data.validation = ds.load()
        except (OSError, ValueError) as exc:
            raise ReportError(str(val_path), "unreadable", f"a netCDF file ({exc})") from exc
        lacking = [v for v in VALIDATION_VARS if v not in data.validation.variables]
        if lacking:
            raise ReportError(
                f"{val_path.name} variables",
                lacking,
                "validation.nc must hold " + ", ".join(VALIDATION_VARS),
            )
        raw = data.validation.attrs.get("vtu_files", "[]")
        try:
            listed = json.loads(str(raw))
        except json.JSONDecodeError as exc:
            raise ReportError("validation.nc vtu_files", str(raw)[:60], "a JSON list") from exc
        listed = listed if isinstance(listed, list) else []
        per_point = len(listed) == data.validation.sizes.get("point", -1)
        for index, rel in enumerate(listed):
            path = inside_run(run_dir, rel)
            if path is None:
                warnings.warn(
                    f"validation.nc vtu_files entry {str(rel)!r} lies outside the run "
                    f"folder {run_dir}: not opened",
                    stacklevel=2,
                )
                data.refused_vtu.append(str(rel))
                data.missing_vtu.append(f"{rel} (outside the run folder, not opened)")
            elif path.is_file():
                data.vtu_files.append(path)
                data.vtu_points.append(index if per_point else None)
            else:
                data.missing_vtu.append(str(rel))
    return data


def grid_values(data: RunData) -> dict[str, np.ndarray]:
    """Return the (Fe, Fc) grid of the workspace as two broadcast 2-D arrays.

    Parameters
    ----------
    data : RunData
        The loaded run; its ``Fe`` and ``Fc`` coordinates give the grid.

    Returns
    -------
    dict
        ``{"Fe": array (nFe, 1), "Fc": array (1, nFc)}`` in newtons.
    """
    fe = data.workspace["Fe"].values.astype(float)
    fc = data.workspace["Fc"].values.astype(float)
    return {"Fe": fe[:, None], "Fc": fc[None, :]}


def surrogate_on_grid(data: RunData, name: str) -> np.ndarray:
    """Evaluate the surrogate of output ``name`` on the workspace grid (Fe, Fc).

    Parameters
    ----------
    data : RunData
        The loaded run; ``name`` must be one of ``data.surrogates``.
    name : str
        An output of ``fit.json`` (e.g. ``"ux"``).

    Returns
    -------
    numpy.ndarray
        Array of shape (nFe, nFc) in the output's units.
    """
    grid = grid_values(data)
    return data.surrogates[name](grid["Fe"], grid["Fc"])


def output_on_grid(data: RunData, name: str) -> np.ndarray:
    """Return workspace variable ``name`` as an (Fe, Fc) array.

    Parameters
    ----------
    data : RunData
        The loaded run.
    name : str
        A data variable over (Fe, Fc), e.g. ``"ux"``.

    Returns
    -------
    numpy.ndarray
        Array of shape (nFe, nFc).
    """
    return data.workspace[name].transpose("Fe", "Fc").values.astype(float)


def converged_grid(data: RunData) -> np.ndarray:
    """Return a boolean (Fe, Fc) array, True where the rod solve converged.

    Parameters
    ----------
    data : RunData
        The loaded run; without a ``converged`` variable every case counts as converged.

    Returns
    -------
    numpy.ndarray
        Boolean array of shape (nFe, nFc).
    """
    ws = data.workspace
    if "converged" not in ws:
        return np.ones((ws.sizes["Fe"], ws.sizes["Fc"]), dtype=bool)
    return ws["converged"].transpose("Fe", "Fc").values.astype(int) == 1


def centerlines_at(data: RunData, fe_index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chamber forces, centrelines and convergence of the cases at one tip load.

    Parameters
    ----------
    data : RunData
        The loaded run; its workspace must hold ``centerline``.
    fe_index : int
        Index of the tip load into the ``Fe`` coordinate.

    Returns
    -------
    fc : numpy.ndarray
        The ``Fc`` coordinate [N], shape (nFc,).
    lines : numpy.ndarray
        Centreline node positions [m], shape (nFc, nnode, 3).
    ok : numpy.ndarray
        Boolean array of shape (nFc,), True where the rod solve converged.
    """
    ws = data.workspace
    fc = ws["Fc"].values.astype(float)
    lines = ws["centerline"].isel(Fe=fe_index).transpose("Fc", "node", "xyz").values
    return fc, lines, converged_grid(data)[fe_index]


def tip_xz(data: RunData) -> tuple[np.ndarray, np.ndarray, bool]:
    """Tip x and z over (Fe, Fc): positions when the workspace has them, else displacements.

    Parameters
    ----------
    data : RunData
        The loaded run; its workspace may lack ``x`` and ``z``.

    Returns
    -------
    x, z : numpy.ndarray
        Arrays of shape (nFe, nFc) [m].
    positions : bool
        True for tip positions ``x, z``, False for displacements ``ux, uz``.
    """
    if "x" in data.workspace and "z" in data.workspace:
        return output_on_grid(data, "x"), output_on_grid(data, "z"), True
    return output_on_grid(data, "ux"), output_on_grid(data, "uz"), False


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


STABILITY_VARS = ("stability_margin", "stable")
"""Variables of ``workspace.nc`` over (Fe, Fc) without which the report shows no stability."""


def flag_names(attrs: dict[str, Any]) -> dict[int, str]:
    """Names of the codes of a CF flag variable, from its ``flag_values`` and ``flag_meanings``.

    Parameters
    ----------
    attrs : dict
        The variable's attributes.

    Returns
    -------
    dict of int to str
        Code to meaning with underscores shown as spaces; empty when the attributes are
        absent or do not pair up.

    Examples
    --------
    >>> flag_names({"flag_values": [0, 1, 2], "flag_meanings": "none bifurcation limit_point"})
    {0: 'none', 1: 'bifurcation', 2: 'limit point'}
    >>> flag_names({})
    {}
    """
    values = np.atleast_1d(np.asarray(attrs.get("flag_values", []))).ravel()
    meanings = str(attrs.get("flag_meanings", "")).split()
    if values.size != len(meanings):
        return {}
    try:
        codes = [int(v) for v in values]
    except (TypeError, ValueError):
        return {}
    return {c: m.replace("_", " ") for c, m in zip(codes, meanings, strict=True)}


@dataclass
class StabilityGrids:
    """The stability variables of ``workspace.nc`` on the (Fe, Fc) grid, as the file states them.

    Attributes
    ----------
    margin : numpy.ndarray
        ``stability_margin`` [EI/L²], shape (nFe, nFc); NaN where the file has none.
    stable : numpy.ndarray
        Boolean (nFe, nFc): converged and ``stable == 1``.
    unstable : numpy.ndarray
        Boolean (nFe, nFc): converged but ``stable == 0``.
    failed : numpy.ndarray
        Boolean (nFe, nFc): not converged (``status != 0``, else ``converged == 0``); the
        three masks do not overlap and together cover the grid.
    critical : list of dict
        One entry per Fc with a finite ``critical_Fe``: ``Fc``, ``Fe`` [N], ``kind`` (the code
        of ``critical_kind``, or None) and ``kind_name``.
    """

    margin: np.ndarray
    stable: np.ndarray
    unstable: np.ndarray
    failed: np.ndarray
    critical: list[dict[str, Any]]


def stability_grids(data: RunData) -> StabilityGrids | None:
    """Read the stability variables of the workspace; None when it has none (older files).

    Parameters
    ----------
    data : RunData
        The loaded run; it needs ``stability_margin`` and ``stable`` over (Fe, Fc), and may
        have ``status``, ``critical_Fe`` and ``critical_kind`` (over Fc).

    Returns
    -------
    StabilityGrids or None
        The file's values, or None when ``stability_margin`` or ``stable`` is absent.
    """
    ws = data.workspace
    if any(v not in ws for v in STABILITY_VARS):
        return None
    margin = output_on_grid(data, "stability_margin")
    stable = output_on_grid(data, "stable") == 1
    if "status" in ws:
        converged = output_on_grid(data, "status") == 0
    else:
        converged = converged_grid(data)
    critical: list[dict[str, Any]] = []
    if "critical_Fe" in ws and ws["critical_Fe"].dims == ("Fc",):
        fc = ws["Fc"].values.astype(float)
        crit = ws["critical_Fe"].values.astype(float)
        has_kind = "critical_kind" in ws and ws["critical_kind"].dims == ("Fc",)
        kinds = ws["critical_kind"].values if has_kind else None
        names = flag_names(dict(ws["critical_kind"].attrs)) if has_kind else {}
        for j in np.flatnonzero(np.isfinite(crit)):
            kind = int(kinds[j]) if kinds is not None else None
            critical.append(
                {
                    "Fc": float(fc[j]),
                    "Fe": float(crit[j]),
                    "kind": kind,
                    "kind_name": "—" if kind is None else names.get(kind, f"code {kind}"),
                }
            )
    return StabilityGrids(
        margin=margin,
        stable=converged & stable,
        unstable=converged & ~stable,
        failed=~converged,
        critical=critical,
    )


def study_target(data: RunData, name: str) -> tuple[np.ndarray, str]:
    """The workspace quantity a study polynomial is compared with, on the (Fe, Fc) grid.

    Parameters
    ----------
    data : RunData
        The loaded run.
    name : str
        ``"x"`` (Table 1: the tip's horizontal coordinate, ``ux`` when the file has no ``x``)
        or ``"z"`` (Table 2: the tip's vertical displacement ``uz``).

    Returns
    -------
    values : numpy.ndarray
        Shape (nFe, nFc) [m].
    variable : str
        The workspace variable used.
    """
    if name == "x":
        variable = "x" if "x" in data.workspace else "ux"
    else:
        variable = "uz"
    return output_on_grid(data, variable), variable


def study_difference(data: RunData, name: str) -> np.ndarray:
    """The study's polynomial minus our rod on the workspace grid, NaN where not converged.

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.study`` must hold ``name``.
    name : str
        ``"x"`` or ``"z"``.

    Returns
    -------
    numpy.ndarray
        Shape (nFe, nFc) [m].
    """
    grid = grid_values(data)
    values, _ = study_target(data, name)
    diff = data.study[name](grid["Fe"], grid["Fc"]) - values
    return np.where(converged_grid(data), diff, np.nan)
