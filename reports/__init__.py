"""Reports: turn the result files of a run folder into figures and offline HTML pages.

The package reads result files only: it imports nothing of ``pipelines``, ``rodsim`` or
``femcheck``, runs no solver and evaluates no polynomial (the fit stage writes fit.json's
polynomials evaluated where the report draws them, ``surrogates.nc``).

Public API
----------
build_report : ``DIR/report/index.html`` of a run over Fe and Fc, with its figures
build_comparison, load_members : several runs (or the robots of one study) side by side
build_workspace3d_page : the three-chamber workspace page of a study over Fe and 3 chambers
build_rows_page : the page of a calibration on a robot's own rows (does the rod beat a data fit?)
build_design_page : the page of a ``softreach design`` folder (optimum, limits, sensitivities)
plot_tip_history : the tip of a ``trajectory.nc`` against time, as PNG and SVG
ReportError : a run folder the report cannot use

Layout
------
Reading: :mod:`~reports.files` (the run folder's file names), :mod:`~reports.data` (its files),
:mod:`~reports.fit_checks` (fit.json's polynomials checked), :mod:`~reports.surrogates` (the
polynomials evaluated, surrogates.nc), :mod:`~reports.grids` (the workspace on its (Fe, Fc)
grid). Drawing: :mod:`reports.figures` (matplotlib, one module per kind of figure),
:mod:`~reports.render3d` (PyVista, with :mod:`~reports.fem_meshes` and
:mod:`~reports.offscreen`). The page: :mod:`reports.page` (one module per section),
:mod:`~reports.calibration` (the calibration's section), :mod:`~reports.html` (templates and
number filters), :mod:`~reports.environment` (versions, commit, machine), :mod:`~reports.build`
(the page put together and in place).
Other pages: :mod:`~reports.compare`, :mod:`~reports.workspace3d`, :mod:`~reports.trajectory`,
:mod:`~reports.rows`,
:mod:`~reports.design`.
"""

from reports.build import build_report
from reports.compare import build_comparison, load_members
from reports.design import build_design_page
from reports.errors import ReportError
from reports.rows import build_rows_page
from reports.trajectory import plot_tip_history
from reports.workspace3d import build_workspace3d_page

__all__ = [
    "ReportError",
    "build_comparison",
    "build_design_page",
    "build_report",
    "build_rows_page",
    "build_workspace3d_page",
    "load_members",
    "plot_tip_history",
]
