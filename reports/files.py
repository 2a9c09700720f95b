"""The names of the run folder's files that the report reads and writes (schemas:
docs/CONTRACTS.md).

The pipelines write these files under the names of ``pipelines.files.names``; reports imports
nothing of the pipelines (the contract is the file, not the code), so it spells the names here,
once, and ``tests/test_layers.py`` checks that each equals the pipelines' name of the same
meaning.
"""

#: The sweep's result: the workspace over the study's axes.
WORKSPACE = "workspace.nc"
#: The sweep's second result for a study over Fe and three chambers: the reachable volume.
REACH = "reach3d.json"
#: The validate stage's result: the FEM against the rod at the validation points.
VALIDATION = "validation.nc"
#: The fit stage's results: the polynomials, their coefficients as a table, and the
#: polynomials evaluated where the report draws them (a fit of one robot over two inputs).
FIT = "fit.json"
COEFFICIENTS = "coefficients.csv"
SURROGATES = "surrogates.nc"
#: ``softreach simulate``: the trajectory.
TRAJECTORY = "trajectory.nc"
#: ``softreach calibrate``: the calibration and its residual map.
CALIBRATION = "calibration.json"
RESIDUALS = "residuals.csv"
#: A calibration on rows: each row with every model's markers (calibrated, uncalibrated rod,
#: the linear data map) and its set (fitted or held out).
CALIBRATION_ROWS = "rows.csv"
#: The report's folder in the run folder, and the page in it.
REPORT_DIR = "report"
REPORT_INDEX = "index.html"
#: Prefix of the folders the page is built in beside ``report/`` before it replaces it (a
#: killed build leaves one; the next command holding the run folder removes it).
REPORT_SCRATCH = ".report-"
#: ``softreach design``: the optimum and its checks, the config with it laid over, and the
#: workspaces (workspace.nc's schema) of the design's start and optimum over its grid.
DESIGN = "design.json"
DESIGNED = "design.toml"
DESIGN_START = "workspace_start.nc"
DESIGN_OPTIMUM = "workspace_optimum.nc"
