"""Reports: turn the result files of a run folder into figures and one offline HTML page.

The package never runs a solver. Its entry point is :func:`build_report`; a run folder it
cannot use raises :class:`ReportError`. Of ``pipelines`` it uses only ``pipelines.fit.surrogate``
(the polynomial of ``fit.json``); it imports no solver.
"""

from reports.build import build_report
from reports.errors import ReportError

__all__ = ["ReportError", "build_report"]
