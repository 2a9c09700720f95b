"""The page's "Files" list: the run's data to take away, linked relative to the page.

Only files that exist are listed: a run without FEM has no validation.nc to link, and a link
to nothing would read as a promise.
"""

from __future__ import annotations

from reports.data import RunData
from reports.files import COEFFICIENTS, FIT, VALIDATION, WORKSPACE
from reports.tips import TIPS
from reports.viewer import VIEWER

RUN_FILES = (
    (WORKSPACE, "every rod case: tips, centrelines, convergence and stability (NetCDF)"),
    (VALIDATION, "rod vs FEM at the validation points (NetCDF)"),
    (FIT, "the polynomial surrogates, their errors and the study's block (JSON)"),
    (COEFFICIENTS, "the surrogates' coefficients as a table (CSV)"),
)
"""Files of the run folder the list links, with what each holds."""


def files(data: RunData, viewer: bool = False) -> list[dict[str, str]]:
    """The links of the "Files" list, in reading order.

    Parameters
    ----------
    data : RunData
        The loaded run.
    viewer : bool, optional
        The interactive 3D view ``viewer.html`` was written beside the page: link it.

    Returns
    -------
    list of dict
        ``href`` (relative to ``report/index.html``), ``what`` and ``more`` (the other hrefs
        listed on its line: the FEM meshes after the first, else none) of each existing file:
        the run folder's result files, ``tips.csv`` (written beside the page), the FEM
        meshes listed in validation.nc and, with ``viewer``, ``viewer.html``.
    """
    rows = [{"href": f"../{name}", "what": what, "more": []} for name, what in RUN_FILES
            if (data.run_dir / name).is_file()]
    rows.append({"href": TIPS, "what": "the tip of every rod case, 17 significant digits (CSV)",
                 "more": []})
    meshes = [f"../{path.relative_to(data.run_dir).as_posix()}" for path in data.vtu_files]
    if meshes:  # one line for them all: they differ only by their point
        rows.append({"href": meshes[0], "more": meshes[1:],
                     "what": "the FEM meshes with their displacement, one per validation point "
                             "(VTU)"})
    if viewer:
        rows.append({"href": VIEWER, "what": "interactive 3D view: the deformed "
                     "FEM modules and the rod's workspace, to rotate in a browser (it has a "
                     "script; works offline)", "more": []})
    return rows
