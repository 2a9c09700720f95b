"""Synthetic, schema-exact run folders for the report tests (schemas in docs/CONTRACTS.md).

The rod shapes come from a small planar elastica (fixed-point iteration on the bending angle),
not from rodsim: the report must work on any file in the schema. ``surrogates.nc`` is written
as the fit stage writes it, from the folder's fit.json and workspace.nc
(:func:`write_surrogates`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import meshio
import numpy as np
import pytest
import xarray as xr

PNG_ONLY = ("png",)
"""Figure formats of the reports built by tests that check no vector file (faster)."""

LENGTH = 0.112
BENDING_STIFFNESS = 0.02
AXIAL_STIFFNESS = 400.0
CHAMBER_OFFSET = 0.01
CHAMBER_AREA = 5.0e-5


def _attrs(units: str, long_name: str) -> dict[str, str]:
    return {"units": units, "long_name": long_name}


def _rod_shape(fe: float, fc: float, nodes: int) -> tuple[np.ndarray, int, int, float]:
    """Planar rod hanging along -z: rest curvature Fc*a/EI, tip load Fe along -z."""
    s = np.linspace(0.0, LENGTH, nodes)
    ds = s[1] - s[0]
    kappa0 = fc * CHAMBER_OFFSET / BENDING_STIFFNESS
    theta = kappa0 * s
    residual = np.inf
    iterations = 0
    for iterations in range(1, 400):  # noqa: B007
        stretch = 1.0 + fe * np.cos(theta) / AXIAL_STIFFNESS
        x = np.concatenate([[0.0], np.cumsum(np.sin(theta[:-1]) * stretch[:-1] * ds)])
        kappa = kappa0 - fe * (x[-1] - x) / BENDING_STIFFNESS
        new = np.concatenate([[0.0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * ds)])
        residual = float(np.max(np.abs(new - theta))) * BENDING_STIFFNESS
        theta = 0.5 * theta + 0.5 * new
        if residual < 1e-12:
            break
    stretch = 1.0 + fe * np.cos(theta) / AXIAL_STIFFNESS
    x = np.concatenate([[0.0], np.cumsum(np.sin(theta[:-1]) * stretch[:-1] * ds)])
    z = -np.concatenate([[0.0], np.cumsum(np.cos(theta[:-1]) * stretch[:-1] * ds)])
    line = np.stack([x, np.zeros_like(x), z], axis=1)
    return line, int(residual < 1e-9), iterations, residual


def make_workspace(
    path: Path, n_fe: int = 5, n_fc: int = 6, title: str = "synthetic module", **config: Any
) -> xr.Dataset:
    """Write a schema-exact workspace.nc; the case (Fe max, Fc max) is marked non-converged."""
    fe = np.linspace(0.0, 6.0, n_fe)
    fc = np.linspace(0.0, 10.0, n_fc)
    nodes = 21
    line = np.zeros((n_fe, n_fc, nodes, 3))
    conv = np.zeros((n_fe, n_fc), dtype=np.int8)
    its = np.zeros((n_fe, n_fc), dtype=np.int32)
    res = np.zeros((n_fe, n_fc))
    for i, j in itertools.product(range(n_fe), range(n_fc)):
        line[i, j], conv[i, j], its[i, j], res[i, j] = _rod_shape(fe[i], fc[j], nodes)
    conv[-1, -1] = 0
    res[-1, -1] = 0.25
    tip = line[:, :, -1, :]
    rest = np.array([0.0, 0.0, -LENGTH])
    cfg = {
        "robot": {"length": LENGTH, "chamber_offset": CHAMBER_OFFSET, "name": title},
        "solver": {"elements": nodes - 1, "tolerance": 1e-9, "max_iterations": 400},
        "sweep": {"Fe": [0.0, 6.0, n_fe], "Fc": [0.0, 10.0, n_fc]},
    }
    cfg.update(config)
    dims2 = ("Fe", "Fc")
    ds = xr.Dataset(
        {
            **{
                k: (dims2, tip[:, :, n], _attrs("m", f"tip {k} position"))
                for n, k in enumerate("xyz")
            },
            **{
                f"u{k}": (dims2, tip[:, :, n] - rest[n], _attrs("m", f"tip {k} displacement"))
                for n, k in enumerate("xyz")
            },
            "converged": (dims2, conv, _attrs("1", "solver converged")),
            "iterations": (dims2, its, _attrs("1", "solver iterations")),
            "residual": (dims2, res, _attrs("N m", "max-norm of the torque balance")),
            "centerline": (
                ("Fe", "Fc", "node", "xyz"),
                line,
                _attrs("m", "deformed centreline"),
            ),
        },
        coords={
            "Fe": ("Fe", fe, _attrs("N", "tip load")),
            "Fc": ("Fc", fc, _attrs("N", "chamber 1 force")),
            "node": ("node", np.arange(nodes), _attrs("1", "node index (0 = clamp)")),
            "xyz": ("xyz", ["x", "y", "z"]),
        },
        attrs={
            "config": json.dumps(cfg),
            "softreach_version": "0.1.0",
            "title": title,
            "length": LENGTH,
            "bending_stiffness": BENDING_STIFFNESS,
            "axial_stiffness": AXIAL_STIFFNESS,
            "shear_stiffness": 1000.0,
            "chamber_area": CHAMBER_AREA,
            "chamber_offset": CHAMBER_OFFSET,
            "constitutive": "linear",
            "actuation": "rest curvature",
            "elements": nodes - 1,
            "solve_time": 1.25,
        },
    )
    ds.to_netcdf(path)
    return ds


def _terms(order: int) -> list[tuple[str, int, int]]:
    out = [("1", 0, 0)]
    for degree in range(1, order + 1):
        for p in range(degree, -1, -1):
            q = degree - p
            parts = [f"Fe^{p}" if p > 1 else "Fe"] * (p > 0) + [f"Fc^{q}" if q > 1 else "Fc"] * (
                q > 0
            )
            out.append(("*".join(parts), p, q))
    return out


def _design(fe: np.ndarray, fc: np.ndarray, order: int) -> np.ndarray:
    return np.stack([fe**p * fc**q for _, p, q in _terms(order)], axis=1)


TABLE_1 = [0.00053, -0.001239, 0.00431, 0.0005059, -0.0008825,
           -1.349e-5, -5.366e-5, 6.66e-5, 4.519e-6, -5.082e-7]  # fmt: skip
TABLE_2 = [-0.0003464, -0.0007543, 0.0002173, 0.0001893, -0.0002307,
           9.324e-5, -2.785e-5, 3.801e-5, -1.54e-5, -3.171e-8]  # fmt: skip
"""The study's Tables 1-2 as printed (Eq. (14) order, SI)."""


def make_study_block(ws: xr.Dataset) -> dict[str, Any]:
    """The fit.json ``study`` block of ``ws``, computed here by plain monomial algebra."""
    fe2, fc2 = np.meshgrid(ws["Fe"].values, ws["Fc"].values, indexing="ij")
    ok = ws["converged"].values.astype(bool)
    fe, fc = fe2[ok], fc2[ok]
    a = _design(fe, fc, 3)
    outputs = {}
    for name, table, data_name in (("x", TABLE_1, "x"), ("z", TABLE_2, "uz")):
        y = ws[data_name].values[ok]
        err = a @ np.array(table) - y
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        own = a @ coef - y
        k = int(np.argmax(np.abs(err)))
        origin = np.flatnonzero((fe == 0) & (fc == 0))
        outputs[name] = {
            "table": 1 if name == "x" else 2,
            "compared_with": data_name,
            "units": "m",
            "coefficients": list(table),
            "ours": {
                "coefficients": [float(c) for c in coef],
                "rmse": float(np.sqrt(np.mean(own**2))),
                "max_abs_error": float(np.max(np.abs(own))),
            },
            "rmse": float(np.sqrt(np.mean(err**2))),
            "max_abs_error": float(np.max(np.abs(err))),
            "error_at_origin": float(err[origin[0]]) if origin.size else None,
            "worst": {"Fe": float(fe[k]), "Fc": float(fc[k]), "error": float(err[k])},
        }
    return {
        "source": "the seed study, Tables 1 (x) and 2 (z)",
        "order": 3,
        "terms": [t for t, _, _ in _terms(3)],
        "interval": {"Fe": [0.0, 6.0], "Fc": [0.0, 10.0]},
        "cases": {"used": int(ok.sum()), "inside_interval": int(ok.sum())},
        "outputs": outputs,
    }


def make_fit(path: Path, ws: xr.Dataset, order: int = 3, study: bool = True) -> dict[str, Any]:
    """Write a schema-exact fit.json fitted (monomial least squares) to ``ws``, with the
    study's block unless ``study`` is False."""
    fe2, fc2 = np.meshgrid(ws["Fe"].values, ws["Fc"].values, indexing="ij")
    ok = ws["converged"].values.astype(bool)
    fe, fc = fe2[ok], fc2[ok]
    inner = {"Fe": [float(fe.min()), float(np.quantile(fe, 0.75))], "Fc": [0.0, 7.5]}
    held = [[float(fe2[1, 1]), float(fc2[1, 1])], [float(fe2[2, 3]), float(fc2[2, 3])]]
    outputs = {}
    for name in ("ux", "uz"):
        y = ws[name].values[ok]
        a = _design(fe, fc, order)
        coef, *_ = np.linalg.lstsq(a, y, rcond=None)
        err = a @ coef - y
        cv = []
        for k in range(1, 5):
            ak = _design(fe, fc, k)
            hat = ak @ np.linalg.pinv(ak)
            press = (y - hat @ y) / (1.0 - np.diag(hat))
            cv.append(float(np.sqrt(np.mean(press**2))))
        outputs[name] = {
            "order": order,
            "units": "m",
            "terms": [t for t, _, _ in _terms(order)],
            "coefficients": [float(c) for c in coef],
            "rmse": float(np.sqrt(np.mean(err**2))),
            "max_abs_error": float(np.max(np.abs(err))),
            "r2": float(1.0 - np.sum(err**2) / np.sum((y - y.mean()) ** 2)),
            "cond": float(np.linalg.cond(a)),
            "rank": int(np.linalg.matrix_rank(a)),
            "cv": {"method": "loo", "orders": [1, 2, 3, 4], "rmse": cv},
            "interpolation": {
                "held_out": len(held),
                "rmse": float(np.sqrt(np.mean(err**2))) * 1.5,
                "max_abs_error": float(np.max(np.abs(err))) * 1.2,
                "points": held,
            },
            "extrapolation": {
                "inner_box": inner,
                "rmse": float(np.sqrt(np.mean(err**2))) * 8,
                "max_abs_error": float(np.max(np.abs(err))) * 10,
            },
        }
    fit = {
        "softreach_version": "0.1.0",
        "source": "workspace.nc",
        "inputs": ["Fe", "Fc"],
        "scaling": {
            "Fe": {"center": 3.0, "half_range": 3.0},
            "Fc": {"center": 5.0, "half_range": 5.0},
        },
        "outputs": outputs,
    }
    if study:
        fit["study"] = make_study_block(ws)
    path.write_text(json.dumps(fit, indent=1))
    rows = ["coefficient,term,units,ux,uz"]
    for k, (term, _, _) in enumerate(_terms(order)):
        ux, uz = outputs["ux"]["coefficients"][k], outputs["uz"]["coefficients"][k]
        rows.append(f"c{k},{term},m,{ux!r},{uz!r}")
    (path.parent / "coefficients.csv").write_text("\n".join(rows) + "\n")
    write_surrogates(path.parent)
    return fit


def write_surrogates(run_dir: Path) -> xr.Dataset:
    """Write ``run_dir/surrogates.nc`` from its fit.json and workspace.nc as the fit stage
    does (:func:`pipelines.fit.surfaces.surrogate_surfaces`): after a test edits fit.json, the
    polynomials the report draws are those of the edited file."""
    from pipelines.fit.surfaces import surrogate_surfaces
    from pipelines.stages import write_dataset

    text = (run_dir / "fit.json").read_bytes()
    with xr.open_dataset(run_dir / "workspace.nc") as stored:
        surfaces = surrogate_surfaces(json.loads(text), stored.load(),
                                      fit_sha256=hashlib.sha256(text).hexdigest())
    assert surfaces is not None, "a fit of one robot over two inputs"
    write_dataset(surfaces, run_dir / "surrogates.nc")
    return surfaces


def _module_mesh(centerline: np.ndarray, rest: np.ndarray) -> meshio.Mesh:
    """A hexahedral box of the module, deformed like femcheck writes it: deformed points plus
    the ``displacement`` point field."""
    half = 0.012
    nxy, nz = 3, len(rest)
    grid = np.linspace(-half, half, nxy)
    pts, disp = [], []
    for k in range(nz):
        for gx, gy in itertools.product(grid, grid):
            pts.append(centerline[k] + [gx, gy, 0.0])
            disp.append(centerline[k] - rest[k])
    cells = []

    def idx(k: int, a: int, b: int) -> int:
        return k * nxy * nxy + a * nxy + b

    for k, a, b in itertools.product(range(nz - 1), range(nxy - 1), range(nxy - 1)):
        lo = [idx(k, a, b), idx(k, a + 1, b), idx(k, a + 1, b + 1), idx(k, a, b + 1)]
        hi = [
            idx(k + 1, a, b),
            idx(k + 1, a + 1, b),
            idx(k + 1, a + 1, b + 1),
            idx(k + 1, a, b + 1),
        ]
        cells.append(lo + hi)
    return meshio.Mesh(
        np.array(pts),
        [("hexahedron", np.array(cells))],
        point_data={"displacement": np.array(disp)},
    )


def make_validation(path: Path, ws: xr.Dataset, run_dir: Path) -> xr.Dataset:
    """Write a schema-exact validation.nc with three points (one not converged) and .vtu files."""
    picks = [(1, 1), (2, 3), (len(ws["Fe"]) - 1, len(ws["Fc"]) - 2)]
    fem_dir = run_dir / "fem"
    fem_dir.mkdir(exist_ok=True)
    rest = np.stack(
        [
            np.zeros(len(ws["node"])),
            np.zeros(len(ws["node"])),
            -np.linspace(0, LENGTH, len(ws["node"])),
        ],
        axis=1,
    )
    rows: dict[str, list[Any]] = {}
    vtus = []
    for n, (i, j) in enumerate(picks):
        rod = ws["centerline"].values[i, j, -1]
        fem = rod + np.array([0.6e-3, 0.0, -0.4e-3]) * (n + 1)
        du = fem - rod
        row = {
            "Fe": float(ws["Fe"][i]),
            "Fc": float(ws["Fc"][j]),
            "pressure": float(ws["Fc"][j]) / CHAMBER_AREA,
            **{f"fem_{k}": fem[m] for m, k in enumerate("xyz")},
            **{f"fem_u{k}": fem[m] - rest[-1, m] for m, k in enumerate("xyz")},
            **{f"rod_{k}": rod[m] for m, k in enumerate("xyz")},
            **{f"rod_u{k}": rod[m] - rest[-1, m] for m, k in enumerate("xyz")},
            **{f"diff_{k}": du[m] for m, k in enumerate("xyz")},
            "tip_error": float(np.linalg.norm(du)),
            "tip_error_percent_length": float(np.linalg.norm(du)) / LENGTH * 100,
            "dofs": 1234 * (n + 1),
            "newton_iterations": 7 + n,
            "load_steps": 4,
            "wall_time": 2.5 * (n + 1),
            "converged": int(n != 2),
            "load_fraction": 1.0 if n != 2 else 0.6,
            "reason": "" if n != 2 else "newton diverged",
        }
        for key, value in row.items():
            rows.setdefault(key, []).append(value)
        rel = f"fem/point_{n}.vtu"
        meshio.write(run_dir / rel, _module_mesh(ws["centerline"].values[i, j], rest))
        vtus.append(rel)
    units = {
        "Fe": "N",
        "Fc": "N",
        "pressure": "Pa",
        "tip_error_percent_length": "%",
        "wall_time": "s",
    }
    data = {}
    for key, values in rows.items():
        arr = np.array(values)
        if key == "converged":
            arr = arr.astype(np.int8)
        elif key in ("dofs", "newton_iterations", "load_steps"):
            arr = arr.astype(np.int32)
        elif key == "reason":
            arr = arr.astype(str)
        data[key] = ("point", arr, _attrs(units.get(key, "m" if key != "reason" else ""), key))
    ds = xr.Dataset(
        data,
        attrs={
            "config": ws.attrs["config"],
            "softreach_version": "0.1.0",
            "mesh_size": 0.002,
            "vtu_files": json.dumps(vtus),
        },
    )
    ds.to_netcdf(path)
    return ds


def quick_report(run_dir: Path) -> Path:
    """``build_report`` without 3D renders and with PNG figures only (for tests that check
    neither)."""
    from reports import build_report

    return build_report(run_dir, render_3d=False, formats=PNG_ONLY)


def make_run(
    run_dir: Path,
    *,
    fit: bool = True,
    validation: bool = True,
    n_fe: int = 5,
    n_fc: int = 6,
    title: str = "synthetic module",
    **config: Any,
) -> Path:
    """Write a complete synthetic run folder and return it."""
    run_dir.mkdir(parents=True, exist_ok=True)
    ws = make_workspace(run_dir / "workspace.nc", n_fe, n_fc, title, **config)
    if fit:
        make_fit(run_dir / "fit.json", ws)
    if validation:
        make_validation(run_dir / "validation.nc", ws, run_dir)
    return run_dir


STATUS_FLAGS = {
    "flag_values": [0, 1, 2, 3, 4, 5],
    "flag_meanings": "converged max_iterations line_search singular no_stretch not_finite",
}
KIND_FLAGS = {"flag_values": [0, 1, 2], "flag_meanings": "none bifurcation limit_point"}
PROTOCOL = "Fc first at Fe = 0, then Fe upwards (synthetic protocol)"


def add_stability(run_dir: Path, *, critical: bool = True) -> xr.Dataset:
    """Add the stability variables of a rod sweep to ``run_dir/workspace.nc``, made up.

    Failed cases keep their ``converged = 0`` (status 3, singular), two converged cases are
    unstable (negative margin, one negative eigenvalue), the rest stable. With ``critical``,
    ``critical_Fe`` is finite at two chamber forces (a bifurcation and a limit point).
    """
    path = run_dir / "workspace.nc"
    with xr.open_dataset(path) as ds:
        ws = ds.load()
    n_fe, n_fc = ws.sizes["Fe"], ws.sizes["Fc"]
    converged = ws["converged"].values.astype(int) == 1
    i, j = np.meshgrid(np.arange(n_fe), np.arange(n_fc), indexing="ij")
    margin = 2.0 - 0.3 * i + 0.05 * j
    modes = np.zeros((n_fe, n_fc), dtype=np.int8)
    for a, b in ((n_fe - 2, n_fc - 1), (n_fe - 1, n_fc - 2)):
        margin[a, b], modes[a, b] = -0.4 - 0.1 * a, 1
    margin[~converged] = np.nan
    modes[~converged] = -1
    status = np.where(converged, 0, 3).astype(np.int8)
    critical_fe = np.full(n_fc, np.nan)
    kind = np.zeros(n_fc, dtype=np.int8)
    if critical:
        critical_fe[n_fc - 2], kind[n_fc - 2] = 4.125, 1
        critical_fe[n_fc - 1], kind[n_fc - 1] = 3.875, 2
    dims2 = ("Fe", "Fc")
    ws["status"] = (dims2, status, {"long_name": "rod solve outcome", **STATUS_FLAGS})
    ws["stable"] = (dims2, (converged & (modes == 0)).astype(np.int8), _attrs("1", "stable"))
    ws["unstable_modes"] = (dims2, modes, _attrs("1", "negative eigenvalues"))
    ws["stability_margin"] = (dims2, margin, _attrs("1", "lowest eigenvalue, EI/L^2 units"))
    ws["critical_Fe"] = ("Fc", critical_fe, _attrs("N", "first critical tip load"))
    ws["critical_kind"] = ("Fc", kind, {"long_name": "kind", **KIND_FLAGS})
    ws.attrs["loading_protocol"] = PROTOCOL
    ws.to_netcdf(path)
    return ws


TEST_FLAGS = {
    "flag_values": [0, 1, 2, 3],
    "flag_meanings": "none conjugate_points discrete_tangent tangent_fallback",
}
CONJUGATE_UNSTABLE = (-0.25, -0.5)
"""``conjugate_margin`` of the two unstable cases of :func:`add_conjugate_stability`, in the
order of :func:`add_stability`'s (Fe, Fc) = (second-to-last, last), (last, second-to-last)."""


def add_conjugate_stability(run_dir: Path) -> xr.Dataset:
    """:func:`add_stability` as the default certificate writes it: the conjugate-point test
    decided every case.

    ``conjugate_margin`` [det T] is ``1 - 0.1 i - 0.02 j`` at the stable case (i, j) (1 at
    Fe = Fc = 0), :data:`CONJUGATE_UNSTABLE` at the two unstable ones and NaN at the failed
    one, as the sweep writes it; ``stability_margin`` is NaN everywhere; ``stability_test``
    is 1 (conjugate points) on every case, the failed one included, so only a count over the
    converged cases gives 29 of the 30.
    """
    ws = add_stability(run_dir)
    n_fe, n_fc = ws.sizes["Fe"], ws.sizes["Fc"]
    i, j = np.meshgrid(np.arange(n_fe), np.arange(n_fc), indexing="ij")
    margin = 1.0 - 0.1 * i - 0.02 * j
    margin[n_fe - 2, n_fc - 1], margin[n_fe - 1, n_fc - 2] = CONJUGATE_UNSTABLE
    margin[ws["status"].values != 0] = np.nan
    dims2 = ("Fe", "Fc")
    ws["conjugate_margin"] = (
        dims2, margin, _attrs("1", "least det T of the Jacobi fields from the free tip")
    )
    ws["stability_margin"] = (
        dims2, np.full((n_fe, n_fc), np.nan), ws["stability_margin"].attrs
    )
    ws["stability_test"] = (
        dims2, np.ones((n_fe, n_fc), dtype=np.int8), {"long_name": "test", **TEST_FLAGS}
    )
    ws.to_netcdf(run_dir / "workspace.nc")
    return ws


@pytest.fixture
def run_factory(tmp_path: Path) -> Callable[..., Path]:
    """Return a function making a synthetic run folder under a fresh temporary directory."""
    counter = itertools.count()

    def factory(**kwargs: Any) -> Path:
        return make_run(tmp_path / f"run{next(counter)}", **kwargs)

    return factory


def built_once(tmp_path_factory: pytest.TempPathFactory, worker_id: str, name: str,
               build: Callable[[Path], Path]) -> Path:
    """``build(folder)`` of a session-wide fixture, run once for all pytest-xdist workers.

    The workers of one session share the parent of their temporary roots: the first to ask
    builds under it, holding a lock, and the others wait and read what it built (the report
    with its 3D renders takes ~20 s, which each worker spent on its own copy). Tests only read
    these folders. Without xdist it is built in the session's own temporary root.
    """
    import fcntl

    if worker_id == "master":
        return build(tmp_path_factory.mktemp(name))
    root = tmp_path_factory.getbasetemp().parent
    folder, done = root / name, root / f"{name}.done"
    with (root / f"{name}.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            folder.mkdir()
            done.write_text(str(build(folder)))
    return Path(done.read_text())


@pytest.fixture(scope="session")
def full_report(tmp_path_factory: pytest.TempPathFactory, worker_id: str) -> Path:
    """The report of a complete synthetic run folder (workspace, fit, validation with .vtu
    files; its index.html, the run folder two levels up), with its 3D renders and every figure
    format."""
    from reports import build_report

    return built_once(tmp_path_factory, worker_id, "full",
                      lambda folder: build_report(make_run(folder / "run")))


def add_trajectory(run_dir: Path) -> xr.Dataset:
    """Write a ``trajectory.nc`` (``softreach simulate``'s schema) of a tip settling in x."""
    time = np.linspace(0.0, 2.0, 41)
    ds = xr.Dataset(
        {
            "x": ("time", 0.01 * (1 - np.exp(-time)), _attrs("m", "tip x")),
            "y": ("time", np.zeros_like(time), _attrs("m", "tip y")),
            "z": ("time", np.full_like(time, -LENGTH), _attrs("m", "tip z")),
            "kinetic_energy": ("time", np.exp(-time), _attrs("J", "kinetic energy")),
        },
        coords={"time": ("time", time, _attrs("s", "time"))},
    )
    ds.to_netcdf(run_dir / "trajectory.nc")
    return ds


@pytest.fixture(scope="session")
def variant_report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The report of a run holding what later versions add or older ones lack: a
    ``trajectory.nc``, a per-point validation variable the page has no column for
    (``identified_tip_error_percent_length``) and a fit.json without the study's block."""
    run = make_run(tmp_path_factory.mktemp("variant") / "run")
    add_trajectory(run)
    path = run / "validation.nc"
    with xr.open_dataset(path) as ds:
        val = ds.load()
    val["identified_tip_error_percent_length"] = (
        "point",
        np.array([0.25, 0.75, np.nan]),
        _attrs("%", "tip error of the FEM-identified rod"),
    )
    val.to_netcdf(path)
    fit = json.loads((run / "fit.json").read_text())
    del fit["study"]
    (run / "fit.json").write_text(json.dumps(fit))
    write_surrogates(run)
    return quick_report(run)
