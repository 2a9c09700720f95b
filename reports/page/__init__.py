"""The sections of the report page: the values each part of ``index.html`` shows.

Each module computes one part of the page's template context from a loaded
:class:`reports.data.RunData`; :func:`reports.build.page_context` puts them together.

- :mod:`~reports.page.verdict`: what was calibrated, predicted and checked, or not checkable,
  under the title;
- :mod:`~reports.page.findings`: the sentence of what was computed and the findings' cards;
- :mod:`~reports.page.methods`: the values the methods' equations quote, and the references;
- :mod:`~reports.page.study`: the study's Tables 1-2 side by side with our cubic and rod;
- :mod:`~reports.page.assumptions`: the modelling assumptions that decide the results;
- :mod:`~reports.page.fit`: the polynomial surrogates and why each has its order;
- :mod:`~reports.page.validation`: rod vs FEM, the cause of the largest difference and the
  decisions on the FEM check;
- :mod:`~reports.page.uncertainty`: the uncertainty budget (how sure the tip is, by source);
- :mod:`~reports.page.stability`: the stability counts, margins and critical loads;
- :mod:`~reports.page.dynamics`: the variables of ``trajectory.nc``;
- :mod:`~reports.page.sweep`: the robot, grid, solver, convergence and every rod case;
- :mod:`~reports.page.provenance`: configuration, timings, versions, commit, machine;
- :mod:`~reports.page.figure_list`: which figures the run can show, drawn and described;
- :mod:`~reports.page.renders`: the 3D renders and the reference-configuration meshes;
- :mod:`~reports.page.downloads`: the "Files" list of the run's data to take away.

The calibration's section is :mod:`reports.calibration` (its files, figure, table and card).
"""
