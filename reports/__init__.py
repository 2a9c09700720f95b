"""Reports: turn the result files of a run folder into figures and one offline HTML page.

The package never runs a solver. Its entry point is :func:`build_report`.
"""

from reports.build import build_report

__all__ = ["build_report"]
