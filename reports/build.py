"""Build ``DIR/report/index.html`` and its figures from the result files of a run folder.

The report never runs a solver nor evaluates a polynomial: every number on the page is read
from, or computed from, the files in the run folder (``workspace.nc``, ``fit.json``,
``surrogates.nc``, ``validation.nc``, ``fem/*.vtu``, ``trajectory.nc``). The page opens with
a verdict (what was calibrated to the study, what was predicted and checked, what was not)
and a summary figure, then the findings, the methods with their equations and references, and
the results; raw tables are folded, and the configuration, solver settings, timings and
versions are in its appendix.
Every figure is written as PNG (for the page), SVG and PDF (for papers); the FEM meshes are
copied with their points in the reference configuration so that ParaView's Warp By Vector
deforms them once.

Here the page is put together from its sections (:mod:`reports.page`) and put in place at
once: it is built in a new folder that then replaces ``report/``.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from reports import calibration, figures
from reports.data import RunData, load_run
from reports.files import COEFFICIENTS, REPORT_DIR, REPORT_INDEX, REPORT_SCRATCH, SURROGATES
from reports.html import render_page
from reports.page import (
    assumptions,
    downloads,
    dynamics,
    findings,
    fit,
    methods,
    provenance,
    stability,
    study,
    sweep,
    uncertainty,
    validation,
    verdict,
)
from reports.page.figure_list import FigureEntry, write_figures
from reports.page.renders import copy_meshes, write_renders
from reports.tips import write_tips
from reports.viewer import write_viewer


def page_context(
    data: RunData,
    figs: dict[str, FigureEntry],
    renders: list[FigureEntry],
    render_errors: list[str],
    vtu: tuple[list[dict[str, Any]], list[str]] = ([], []),
    viewer: bool = False,
) -> dict[str, Any]:
    """Gather every value the page shows.

    Parameters
    ----------
    data : RunData
        The loaded run.
    figs : dict of str to FigureEntry
        The matplotlib figures, by name.
    renders : list of FigureEntry
        The 3D renders.
    render_errors : list of str
        Messages of renders that failed.
    vtu : tuple of (list of dict, list of str), optional
        Rows of the reference-configuration mesh copies and messages of failed copies.
    viewer : bool, optional
        ``viewer.html`` (:mod:`reports.viewer`) is written beside the page: list it.

    Returns
    -------
    dict
        Template variables of ``index.html``.
    """
    ws = data.workspace
    stable = stability.section(data)
    comparison = study.section(data)
    cause = validation.fem_cause(data)
    calibrated = calibration.section(data)
    budget = uncertainty.section(data)
    cards = [
        findings.uncertainty_finding(budget),
        findings.surrogate_finding(data),
        findings.study_finding(data, comparison),
        findings.fem_finding(data, cause),
        findings.stability_finding(stable, data),
        findings.dynamics_finding(data),
        calibration.finding(calibrated),
    ]
    environment = provenance.environment(data)
    assumed = assumptions.assumptions(data)
    return {
        "title": str(ws.attrs.get("title", "") or "softreach run"),
        "run_name": data.run_dir.resolve().name,
        "built": environment["date"],
        "sliced": [{"name": k, "value": v} for k, v in data.sliced.items()],
        "summary": {
            "computed": findings.computed(data),
            "findings": [c for c in cards if c is not None],
            "verdict": verdict.section(data, assumed, cards, calibrated),
        },
        "methods": methods.section(data),
        "assumptions": assumed,
        "study": comparison,
        "environment": environment,
        "robot": sweep.robot(data),
        "grid": sweep.grid(data),
        "config_sections": provenance.config_sections(data.config),
        "solver": sweep.solver(data),
        "timings": provenance.timings(data),
        "convergence": sweep.convergence(data),
        "cases": sweep.cases(data),
        "stability": stable,
        "figs": figs,
        "fit": fit.section(data),
        "validation": validation.section(data),
        "fem_decisions": validation.fem_decisions(data),
        "uncertainty": budget,
        "dynamics": dynamics.section(data),
        "calibration": calibrated,
        "renders": renders,
        "render_errors": render_errors,
        "vtu_rows": vtu[0],
        "vtu_errors": vtu[1],
        "has_config_json": bool(data.config),
        "downloads": downloads.files(data, viewer),
        "viewer": viewer,
        "surrogates_missing": SURROGATES if data.surrogates_missing else None,
        "dpi": figures.DPI,
    }


def _replace_dir(new: Path, target: Path) -> None:
    """Put folder ``new`` at ``target``, removing an older ``target`` only after the swap."""
    old = None
    if target.exists():
        old = Path(tempfile.mkdtemp(prefix=f"{REPORT_SCRATCH}old-", dir=target.parent))
        os.replace(target, old / REPORT_DIR)
    os.replace(new, target)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def build_report(
    run_dir: Path, *, render_3d: bool = True, formats: tuple[str, ...] = figures.FORMATS,
    progress: Callable[[str], None] | None = None,
) -> Path:
    """Write ``run_dir/report/index.html`` with its figures and files beside it.

    The page is self-contained (relative links, no scripts, no network) and is put in place
    only when complete: it is built in a temporary folder that replaces ``report/``. Beside
    it: every figure as PNG, SVG and PDF, ``coefficients.csv``, ``config.json``, ``tips.csv``
    (:mod:`reports.tips`) and, with
    ``render_3d``, the FEM meshes in the reference configuration (``fem_point_XX.vtu``) and
    the interactive 3D view ``viewer.html`` (:mod:`reports.viewer`, the one page with a
    script).

    Parameters
    ----------
    run_dir : Path
        Run folder with ``workspace.nc`` and optionally ``fit.json``, ``validation.nc`` and the
        ``.vtu`` files listed there.
    render_3d : bool, optional
        Make the PyVista renders, the reference-configuration mesh copies and the
        interactive 3D view (default True).
    formats : tuple of str, optional
        Formats of every figure, some of :data:`reports.figures.FORMATS` (default all); the
        PNG is always written, for the page.
    progress : callable, optional
        Told the name of each figure and render before it is made (a progress line).

    Returns
    -------
    Path
        The written ``index.html``.

    Raises
    ------
    reports.ReportError
        If ``workspace.nc`` is missing or unusable, or another result file is unreadable.
    """
    run_dir = Path(run_dir)
    data = load_run(run_dir)
    tmp = _new_folder(run_dir, REPORT_SCRATCH)
    try:
        fe_index = figures.pick_fe_index(data)
        figs = write_figures(data, tmp, fe_index, formats, progress)
        if (run_dir / COEFFICIENTS).is_file():
            shutil.copyfile(run_dir / COEFFICIENTS, tmp / COEFFICIENTS)
        write_tips(data.workspace, tmp)
        if data.config:
            (tmp / "config.json").write_text(json.dumps(data.config, indent=2) + "\n")
        shots, errors = (write_renders(data, tmp, formats, progress) if render_3d
                         else ([], []))
        vtu = copy_meshes(data, tmp) if render_3d else ([], [])
        viewer = write_viewer(data, tmp) if render_3d else None
        html = render_page(page_context(data, figs, shots, errors, vtu, viewer is not None))
        (tmp / REPORT_INDEX).write_text(html, encoding="utf-8")
        _replace_dir(tmp, run_dir / REPORT_DIR)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return run_dir / REPORT_DIR / REPORT_INDEX


def _new_folder(parent: Path, prefix: str) -> Path:
    """A new, uniquely named folder in ``parent`` with the mode ``mkdir`` gives under the
    umask (0755 under 022: the report is as readable as any folder the user makes), unlike
    ``tempfile.mkdtemp``'s private 0700."""
    while True:
        path = parent / f"{prefix}{os.getpid()}-{secrets.token_hex(4)}"
        try:
            path.mkdir()
        except FileExistsError:
            continue
        return path
