"""Each stage as one call: its inputs read, its key, its work, its outputs written and recorded.

A stage's work lives in its package (:mod:`pipelines.sweep`, :mod:`pipelines.validate`,
:mod:`pipelines.fit`, :mod:`pipelines.calibrate`, :mod:`pipelines.simulate`) and takes data and
returns data. Here each stage is keyed (:mod:`pipelines.files.keys`: its config sections and
the digests of the files it reads), skipped when its key matches and its outputs are the files
it wrote (:class:`pipelines.files.stagerecord.StageCache`, ``DIR/.cache/stages.json``), and its
results are written, each file atomically: this module is the only place a stage's results
are written. Every function here expects the run folder to be held
(:func:`pipelines.files.runfolder.claim`); the CLI and :func:`pipelines.run.run_all` hold it.

Each stage package is imported when its stage runs, not with this module: a command loads only
what its own stage needs (the FEM's gmsh and scikit-fem, xarray and scipy cost seconds), so
``softreach sweep`` starts in a fraction of a second.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pipelines.errors import Interrupted, UserError
from pipelines.files.atomic import atomic_path, write_text
from pipelines.files.keys import digest_key, stage_key
from pipelines.files.meshcache import user_cache_dir
from pipelines.files.names import (
    CACHE_DIR,
    CALIBRATED,
    CALIBRATION,
    CALIBRATION_ROWS,
    COEFFICIENTS,
    DESIGN,
    DESIGN_OPTIMUM,
    DESIGN_START,
    DESIGNED,
    FIT,
    PREDICTIONS,
    REACH,
    REPORT_DIR,
    REPORT_INDEX,
    RESIDUALS,
    SURROGATES,
    TRAJECTORY,
    VALIDATION,
    WORKSPACE,
)
from pipelines.files.netcdf import Contents, write_netcdf
from pipelines.files.records import RecordFolder
from pipelines.files.runfolder import claim, digest
from pipelines.files.stagerecord import StageCache

if TYPE_CHECKING:  # xarray (pandas, dask) and the config (pydantic, numba) each load in about
    # a second: only the stages that need them import them, when they run
    import xarray as xr

    from pipelines.calibrate.data import TipData
    from pipelines.config import Config
    from pipelines.simulate.trajectory import SimulationCase


def write_dataset(dataset: xr.Dataset | Contents, path: Path) -> Path:
    """Write a Dataset (or the same contents as plain arrays, written without xarray) as
    NetCDF so that ``path`` appears only when complete."""
    with atomic_path(path) as tmp:
        if isinstance(dataset, Contents):
            write_netcdf(dataset, tmp)
        else:
            dataset.to_netcdf(tmp)
    return path


def file_digests(*paths: Path) -> dict[str, Any]:
    """The content digests of the files a stage reads, by name (absent files are left out):
    they enter its key, so that a changed input reruns it."""
    return {path.name: digest(path) for path in paths if path.is_file()}


def _kept_pieces(out: Path, stage: str, key: str, prefix: str) -> RecordFolder:
    """The record folder of a stage's finished pieces for its inputs ``key``:
    ``out/.cache/<stage>-<key16>/<prefix>NNNNN.npz`` (docs/CONTRACTS.md)."""
    return RecordFolder(out / CACHE_DIR / f"{stage}-{key[:16]}", prefix, digits=5)


def sweep_outputs(config: Config, out: Path) -> list[Path]:
    """The files the sweep stage writes for ``config``: the workspace, and the reachable
    volume for a study over Fe and the three chambers."""
    from pipelines.config import chamber_axis  # pydantic loads with a config, not with stages

    names = list(config.sweep.axes())
    chambers = sorted(c[0] for c in map(chamber_axis, names) if c is not None)
    three = chambers == [1, 2, 3] and len(names) == 4
    return [out / WORKSPACE, *([out / REACH] if three else [])]


def sweep_stage(
    config: Config, out: Path, *, scheduler: str | None = None, cache: StageCache | None = None
) -> Path:
    """Solve the sweep grid and write ``out/workspace.nc`` (and ``reach3d.json`` for a study
    over Fe and the three chambers), unless they are up to date.

    Solved blocks are kept in ``out/.cache/sweep-<key>/`` as they finish, so a killed sweep
    resumes there; the folder goes once ``workspace.nc`` is written.

    Parameters
    ----------
    config : Config
        The study (:func:`pipelines.sweep.solve.run_sweep` says what decides the results).
    out : Path
        The run folder, held by the caller.
    scheduler : str, optional
        A Dask scheduler address (``tcp://host:8786``).
    cache : StageCache, optional
        The run folder's stage record (a caller running several stages shares one).

    Returns
    -------
    Path
        ``out/workspace.nc``.

    Raises
    ------
    pipelines.errors.Interrupted
        Ctrl-C or SIGTERM: the blocks kept are said, the same call resumes from them.
    """
    key = stage_key("sweep", config)
    uncertain = config.uncertainty
    if uncertain is not None and uncertain.source is not None:  # the calibration read
        key = digest_key(key, file_digests(Path(uncertain.source)))

    def work() -> None:
        import json

        from pipelines.files.netcdf import Contents
        from pipelines.sweep.solve import sweep_contents

        records = _kept_pieces(out, "sweep", key, "paths_")
        contents = sweep_contents(config, scheduler=scheduler, records=records)
        if uncertain is not None:
            from pipelines.uncertainty.bands import band_contents

            fields, attrs, samples = band_contents(config, scheduler=scheduler)
            contents = Contents({**contents.data_vars, **fields}, contents.coords,
                                {**contents.attrs, **attrs})
        summary = None
        if out / REACH in sweep_outputs(config, out):
            # only then are xarray and scipy.spatial (the hulls) needed: a second at start-up
            from pipelines.sweep.reach3d import reach_from_workspace

            dataset = contents.to_dataset()
            summary = reach_from_workspace(dataset)
            if summary is not None and uncertain is not None:
                from pipelines.uncertainty.bands import volume_bands

                summary = volume_bands(summary, dataset, samples, uncertain.level)
        if summary is None:
            (out / REACH).unlink(missing_ok=True)  # a stale one, of another study
        else:
            write_text(out / REACH, json.dumps(summary, indent=1, allow_nan=False) + "\n")
        write_dataset(contents, out / WORKSPACE)
        records.remove()

    (cache or StageCache(out)).run("sweep", key, sweep_outputs(config, out), work)
    return out / WORKSPACE


def fem_checkable(config: Config) -> bool:
    """Whether the FEM check applies: it compares the rod at points of a study over the tip
    load and chamber 1 only (one robot, the axes Fe and Fc)."""
    return list(config.sweep.axes()) == ["Fe", "Fc"]


def validate_stage(
    config: Config,
    out: Path,
    *,
    workspace: Path | None = None,
    cache: StageCache | None = None,
) -> Path:
    """FEM check of the configured points against the workspace (default
    ``out/workspace.nc``); writes ``out/validation.nc`` (and ``out/fem/point_XX.vtu``), unless
    it is up to date.

    Finished points are kept in ``out/.cache/validate-<key>/`` until the stage ends, so a rerun
    after a kill solves only the rest.

    Parameters
    ----------
    config : Config
        The study; ``[robot]`` and ``[fem]`` define the 3D model, ``[fem] points`` the points.
    out : Path
        The run folder, held by the caller.
    workspace : Path, optional
        The rod's sweep of the same config (default ``out/workspace.nc``).
    cache : StageCache, optional
        The run folder's stage record.

    Returns
    -------
    Path
        ``out/validation.nc`` (schema in docs/CONTRACTS.md).

    Raises
    ------
    UserError
        No workspace, a study over other axes than Fe and Fc, a robot or loads the FEM does
        not model, an invalid geometry, a workspace of another rod.
    pipelines.errors.Interrupted
        Ctrl-C or SIGTERM: how many finished points are kept is said.
    """
    workspace = out / WORKSPACE if workspace is None else workspace
    if not workspace.is_file():
        raise UserError(
            "--out", str(out), f"a run folder with {WORKSPACE} (run `softreach sweep` first)"
        )
    if not fem_checkable(config):
        raise UserError(
            "sweep", list(config.sweep.axes()), "the axes Fe and Fc only: the FEM check "
            "compares one robot's tip at points of (Fe, Fc)"
        )
    key = stage_key("validate", config)
    written: list[Path] = []

    def work() -> None:
        import json

        import xarray as xr

        from pipelines.validate.stage import run_validation

        records = RecordFolder(out / CACHE_DIR / f"validate-{key}", "point_", digits=2)
        with xr.open_dataset(workspace) as stored:
            swept = stored.load()
        try:
            dataset = run_validation(config, swept, out, records_folder=records.folder)
        except KeyboardInterrupt:
            # a stop lands between two Python-level steps of the FEM (a linear solve at most)
            kept = len(list(records.folder.glob("point_*.npz")))
            raise Interrupted(
                f"{kept} finished FEM points are kept in {records.folder}; the same command "
                "resumes from them"
            ) from None
        # validation.nc and the deformed meshes it names: a missing or changed one reruns it
        written.append(write_dataset(dataset, out / VALIDATION))
        written.extend(out / name for name in json.loads(dataset.attrs["vtu_files"]))
        records.remove()

    (cache or StageCache(out)).run(
        "validate", digest_key("validate", key, file_digests(workspace)), lambda: written, work
    )
    return out / VALIDATION


def fit_stage(
    workspace: Path,
    out: Path,
    *,
    order: int | str,
    max_order: int,
    inputs: tuple[str, str] = ("Fe", "Fc"),
    cache: StageCache | None = None,
) -> Path:
    """Fit the surrogates of ``workspace`` over ``inputs`` (at every value of its other axes)
    and write ``out/fit.json``, ``coefficients.csv`` and, for a fit of one robot, the
    polynomials evaluated where the report draws them (``surrogates.nc``), unless they are up
    to date.

    Parameters
    ----------
    workspace : Path
        A ``workspace.nc`` (or any file in its schema, e.g. measured tips).
    out : Path
        The folder the files go to, held by the caller.
    order : int or "auto"
        The polynomials' total order, or chosen per output by leave-one-out cross-validation.
    max_order : int
        The largest order ``auto`` tries (and the cross-validation table's).
    inputs : (str, str)
        The two axes fitted over; each combination of the other axes gets its own fit.
    cache : StageCache, optional
        The folder's stage record.

    Returns
    -------
    Path
        ``out/fit.json`` (schema in docs/CONTRACTS.md).

    Raises
    ------
    UserError
        No such workspace, inputs that are not two of its axes, an order its cases do not
        determine.
    """
    if not workspace.is_file():
        raise UserError("WORKSPACE", str(workspace), "an existing workspace.nc file")
    options = {"order": order, "max_order": max_order, "inputs": list(inputs)}
    written: list[Path] = []

    def work() -> None:
        import xarray as xr

        from pipelines.fit.files import coefficients_csv_text, fit_json_text
        from pipelines.fit.groups import fit_study
        from pipelines.fit.surfaces import surrogate_surfaces
        from pipelines.fit.tables import study_block

        with xr.open_dataset(workspace) as stored:
            dataset = stored.load()
        result = fit_study(dataset, inputs=inputs, order=order, max_order=max_order,
                           source=str(workspace))
        if "outputs" in result and result["inputs"] == ["Fe", "Fc"]:
            # the study's Tables 1-2 are polynomials in (Fe, Fc) of one robot
            result["study"] = study_block(dataset)
        text = fit_json_text(result)
        written.append(write_text(out / FIT, text))
        written.append(write_text(out / COEFFICIENTS, coefficients_csv_text(result)))
        surfaces = surrogate_surfaces(result, dataset,
                                      fit_sha256=hashlib.sha256(text.encode()).hexdigest())
        if surfaces is None:
            (out / SURROGATES).unlink(missing_ok=True)  # a stale one, of a fit of one robot
        else:
            written.append(write_dataset(surfaces, out / SURROGATES))

    (cache or StageCache(out)).run(
        "fit", digest_key("fit", options, file_digests(workspace)), lambda: written, work
    )
    return out / FIT


#: The files of a run folder the report reads (their digests are the report's key).
REPORT_INPUTS = (WORKSPACE, REACH, VALIDATION, FIT, COEFFICIENTS, SURROGATES, TRAJECTORY,
                 CALIBRATION, RESIDUALS, CALIBRATION_ROWS, CALIBRATED, DESIGN, DESIGN_START,
                 DESIGN_OPTIMUM)


def report_stage(run_dir: Path, *, cache: StageCache | None = None) -> Path:
    """Write ``run_dir/report/index.html`` from the result files in ``run_dir`` (unless it is
    up to date): the report of a study over Fe and Fc, the three-chamber workspace page of a
    study over Fe and three chambers, the page of a calibration on a robot's data rows (a
    folder of ``softreach calibrate`` on rows, without a workspace), the page of a design (a
    folder of ``softreach design``, without a workspace), or else the side-by-side
    page of a study's robots.

    Parameters
    ----------
    run_dir : Path
        The run folder (its files are :data:`REPORT_INPUTS`), held by the caller.
    cache : StageCache, optional
        The folder's stage record.

    Returns
    -------
    Path
        ``run_dir/report/index.html``.

    Raises
    ------
    reports.ReportError
        A result file the report cannot use (one line naming it).
    """
    index = run_dir / REPORT_DIR / REPORT_INDEX

    def work() -> None:
        _build_report(run_dir)

    inputs = file_digests(*(run_dir / name for name in REPORT_INPUTS))
    def written() -> list[Path]:
        # every file of the page (figures, tables, meshes), not the index alone
        return sorted(p for p in (run_dir / REPORT_DIR).rglob("*") if p.is_file())

    (cache or StageCache(run_dir)).run("report", digest_key("report", inputs), written, work)
    return index


def _rows_calibration(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds a calibration on rows (its ``calibration.json``'s kind)."""
    try:
        return json.loads((run_dir / CALIBRATION).read_text()).get("kind") == "rows"
    except (OSError, ValueError, AttributeError):
        return False


def _build_report(run_dir: Path) -> Path:
    """The page for what ``run_dir`` holds (see :func:`report_stage`)."""
    import xarray as xr

    dims = ["Fe", "Fc"]  # a folder without a readable workspace: the report says what is wrong
    try:
        with xr.open_dataset(run_dir / WORKSPACE) as dataset:
            dims = [d for d in dataset["ux"].dims if d not in ("node", "xyz")]
    except (OSError, ValueError, KeyError):
        pass
    if not (run_dir / WORKSPACE).exists() and (run_dir / DESIGN).exists():
        from reports.design import build_design_page

        return build_design_page(run_dir, run_dir / REPORT_DIR)
    if not (run_dir / WORKSPACE).exists() and _rows_calibration(run_dir):
        from reports.rows import build_rows_page

        return build_rows_page(run_dir, run_dir / REPORT_DIR)
    if (run_dir / REACH).is_file():
        from reports.workspace3d import build_workspace3d_page

        return build_workspace3d_page(run_dir, run_dir / REPORT_DIR)
    if dims == ["Fe", "Fc"]:
        import itertools

        from pipelines.execution.progress import ProgressLine
        from reports import build_report

        with ProgressLine("report") as line:
            numbers = itertools.count(1)

            def told(name: str) -> None:
                number = next(numbers)
                line.update(number, f"figure {number}: {name}")

            return build_report(run_dir, progress=told)
    from reports.compare import build_comparison

    return build_comparison([run_dir], run_dir / REPORT_DIR)


def simulate_stage(
    config: Config, out: Path, case: SimulationCase, *, cache: StageCache | None = None
) -> list[Path]:
    """Run ``case`` and write ``out/trajectory.nc`` and the tip-against-time figure beside it,
    unless they are up to date.

    Each segment of the run is kept in ``out/.cache/simulate-<key>/`` as it ends, so a killed
    simulation resumes there, with the same trajectory; the folder goes once
    ``trajectory.nc`` is written.

    Parameters
    ----------
    config : Config
        The robot and ``[simulate]``'s scheme and tolerance.
    out : Path
        The folder, held by the caller.
    case : SimulationCase
        The loads Fe, Fc [N], the time [s], the damping ratio and the start
        (:func:`pipelines.simulate.trajectory.check_case`).
    cache : StageCache, optional
        The folder's stage record.

    Returns
    -------
    list of Path
        The trajectory (schema in docs/CONTRACTS.md) and its figures.

    Raises
    ------
    UserError
        Loads under which the rod's motion cannot be followed.
    pipelines.errors.Interrupted
        Ctrl-C or SIGTERM: the simulated time kept is said, the same call resumes there.
    """
    import dataclasses

    record = cache or StageCache(out)
    written: list[Path] = []
    key = digest_key("simulate", stage_key("simulate", config), dataclasses.asdict(case))

    def work() -> None:
        from pipelines.simulate.trajectory import run_simulation
        from reports.trajectory import plot_tip_history

        records = _kept_pieces(out, "simulate", key, "segment_")
        try:
            dataset = run_simulation(config, case, records=records)
        except UserError:
            records.remove()  # a refused run keeps nothing: its segments resume nothing
            raise
        path = write_dataset(dataset, out / TRAJECTORY)
        records.remove()
        written.extend([path, *plot_tip_history(path, out)])

    record.run("simulate", key, lambda: written, work)
    return [out / name for name in record.output_digests("simulate")]


def predict_stage(
    config: Config, data: Path, out: Path, *, calibration: dict[str, Any] | None = None,
    cache: StageCache | None = None,
) -> tuple[Path, int | None]:
    """The robot of ``config`` at every row of the CSV ``data``: write
    ``out/predictions.csv`` (schema in docs/CONTRACTS.md), unless it is up to date.

    With ``calibration`` (the prediction part of the calibration.json of a calibration on
    rows that wrote ``config``, :func:`pipelines.predict.intervals.calibration_beside`), the
    95 % prediction intervals too.

    Returns
    -------
    (Path, int or None)
        The file, and how many rows have another stable state the rows' order reaches
        (``other_branch``; None when the stage was up to date).

    Raises
    ------
    UserError
        Bad data (:func:`pipelines.predict.rows.read_rows`).
    """
    from pipelines.predict.rows import read_rows
    from pipelines.predict.table import prediction_table

    rows = read_rows(data, config)  # refused before any work
    key = digest_key("predict", stage_key("predict", config), file_digests(data), calibration,
                     "other_branch")
    path = out / PREDICTIONS
    flagged: list[int | None] = [None]

    def work() -> None:
        from pipelines.predict.intervals import prediction_bands
        from pipelines.predict.solve import predict_rows

        found = predict_rows(config, rows, branches=True)
        flagged[0] = int(found.other_branch.sum())
        bands = (None if calibration is None else
                 prediction_bands(config, rows, calibration, found.positions))
        write_text(path, prediction_table(rows, found, bands))

    (cache or StageCache(out)).run("predict", key, lambda: [path], work)
    return path, flagged[0]


def calibrate_stage(
    data: TipData,
    config: Config,
    names: tuple[str, ...],
    out: Path,
    *,
    laws: tuple[tuple[str, str], ...] | None,
    config_data: dict[str, Any],
    command: str,
    cache: StageCache | None = None,
) -> tuple[list[Path], Any]:
    """Fit the rod's ``names`` to ``data`` and write ``calibration.json``, ``residuals.csv``,
    ``calibrated.toml`` (and ``coefficients_comparison.csv`` for a polynomial source), unless
    they are up to date.

    Each law's fit and each parameter's profile are kept in ``out/.cache/calibrate-<key>/``
    as they finish, so a killed calibration resumes there; the folder goes once the files are
    written.

    Parameters
    ----------
    data : TipData
        The observed tips [m] at their loads [N] (:func:`pipelines.calibrate.data.read_tip_data`).
    config : Config
        The rod to start from.
    names : tuple of str
        The parameters fitted (:data:`pipelines.calibrate.parameters.PARAMETERS`).
    out : Path
        The folder, held by the caller.
    laws : tuple of (str, str), optional
        Fit each (constitutive, actuation) law and keep the best; None: the config's.
    config_data : dict
        The user's config mapping as written (:func:`pipelines.config.user_mapping`): the
        calibrated config is written over it.
    command : str
        The command line, recorded in the files.
    cache : StageCache, optional
        The folder's stage record.

    Returns
    -------
    (list of Path, Calibration or None)
        The stage's files, and the calibration (None when it was up to date:
        ``calibration.json`` holds it).

    Raises
    ------
    UserError
        A rod the solver cannot solve at the data with the start parameters.
    pipelines.errors.Interrupted
        Ctrl-C or SIGTERM: the parts kept are said, the same call resumes from them.
    """
    record = cache or StageCache(out)
    result: list[Any] = [None]
    written: list[Path] = []

    inputs = {"data": [data.source, data.kind, data.fingerprint()], "names": list(names),
              "laws": laws, "config": config_data}
    key = digest_key("calibrate", stage_key("calibrate", config), inputs)

    def work() -> None:
        from pipelines.calibrate.files import COMPARISON_FILE, calibration_texts
        from pipelines.calibrate.fit import calibrate

        kept = _kept_pieces(out, "calibrate", key, "part_")
        result[0] = calibrate(data, config, names, laws=laws, kept=kept)
        texts = calibration_texts(result[0], config_data=config_data, command=command)
        if COMPARISON_FILE not in texts:  # one of an earlier calibration to a polynomial
            (out / COMPARISON_FILE).unlink(missing_ok=True)
        written.extend(write_text(out / name, text) for name, text in texts.items())
        kept.remove()

    record.run("calibrate", key, lambda: written, work)
    return [out / name for name in record.output_digests("calibrate")], result[0]


def calibrate_rows_stage(
    config: Config,
    data: Path,
    params: str,
    out: Path,
    *,
    holdout: tuple[str, float, float] | None,
    config_data: dict[str, Any],
    command: str,
    cache: StageCache | None = None,
) -> tuple[list[Path], Any]:
    """Fit the robot of ``config`` to the measured markers of the rows of ``data``
    (:mod:`pipelines.calibrate.rows`) and write ``calibration.json``, ``calibrated.toml`` and
    ``rows.csv``, unless they are up to date.

    Returns
    -------
    (list of Path, RowCalibration or None)
        The stage's files, and the calibration (None when it was up to date).

    Raises
    ------
    UserError
        Bad data, parameters or holdout, checked before anything is solved.
    """
    from pipelines.calibrate.rows import row_data
    from pipelines.predict.parameters import parse_robot_parameters
    from pipelines.predict.rows import read_rows

    rows = row_data(read_rows(data, config), config, holdout)  # refused before any work
    parse_robot_parameters(params, config)
    result: list[Any] = [None]
    written: list[Path] = []
    inputs = {"params": params, "holdout": holdout, "config": config_data}
    key = digest_key("calibrate-rows", stage_key("predict", config), file_digests(data), inputs)

    def work() -> None:
        from pipelines.calibrate.files import row_calibration_texts
        from pipelines.calibrate.rows import calibrate_rows

        result[0] = calibrate_rows(config, rows, params)
        texts = row_calibration_texts(result[0], rows, data=str(data), config_data=config_data,
                                      command=command, robot_length=config.robot.total_length())
        written.extend(write_text(out / name, text) for name, text in texts.items())

    record = cache or StageCache(out)
    record.run("calibrate", key, lambda: written, work)
    return [out / name for name in record.output_digests("calibrate")], result[0]


def inverse_run_folder(config: Config, *, order: int | str) -> Path:
    """A run folder holding ``config``'s sweep and its fit of ``order`` (what the inverse reads):
    ``<user cache>/runs/<sweep key>``, its sweep and fit stages run there when they are not up
    to date, quietly (so the second inverse on the same robot solves no sweep)."""
    folder = user_cache_dir() / "runs" / stage_key("sweep", config)[:16]
    with claim(folder):
        cache = StageCache(folder, quiet=True)
        sweep_stage(config, folder, cache=cache)
        fit_stage(folder / WORKSPACE, folder, order=order, max_order=config.fit.max_order,
                  inputs=config.fit_inputs(), cache=cache)
    return folder


def design_stage(problem: Any, out: Path) -> list[Path]:
    """Solve a design problem (:class:`pipelines.design.problem.Problem`) and write
    ``out/design.json``, ``out/design.toml`` and the workspaces of the start and of the optimum
    over the config's ``[sweep]`` grid, ``workspace_start.nc`` and ``workspace_optimum.nc``
    (each file atomically; nothing when no feasible, stable point is found: the UserError says
    so).

    Parameters
    ----------
    problem : Problem
        The checked problem (:func:`pipelines.design.problem.parse_problem`).
    out : Path
        The folder, held by the caller.

    Returns
    -------
    list of Path
        The files.
    """
    from pipelines.config import with_value
    from pipelines.design.problem import design_files
    from pipelines.sweep.solve import sweep_contents

    content, toml = design_files(problem)
    written = [write_text(out / DESIGN, json.dumps(content, indent=1, allow_nan=False) + "\n"),
               write_text(out / DESIGNED, toml)]
    for name, values in ((DESIGN_START, content["start"]), (DESIGN_OPTIMUM, content["optimum"])):
        robot = with_value(problem.config, values)
        written.append(write_dataset(sweep_contents(robot, show_progress=False), out / name))
    return written
