"""The names of the files and folders of a run folder (their schemas: docs/CONTRACTS.md).

The report reads the same names (the contract is the file, not the code: ``reports`` imports
nothing of the pipelines); ``tests/test_layers.py`` checks that the two packages agree.
"""

#: The sweep's result: the workspace over the study's axes.
WORKSPACE = "workspace.nc"
#: The sweep's second result for a study over Fe and three chambers: the reachable volume.
REACH = "reach3d.json"
#: The validate stage's result: the FEM against the rod at the validation points.
VALIDATION = "validation.nc"
#: Folder of the validation's deformed meshes, ``point_XX.vtu``.
FEM_DIR = "fem"
#: The fit stage's results: the surrogates, their coefficients as a table.
FIT = "fit.json"
COEFFICIENTS = "coefficients.csv"
#: The fit's polynomials evaluated where the report draws them (a fit of one robot).
SURROGATES = "surrogates.nc"
#: The report's folder (``index.html`` and its figures).
REPORT_DIR = "report"
REPORT_INDEX = "index.html"
#: Prefix of the folders the report builds its page in (``.report-<pid>-<hex>``,
#: ``.report-old-*``): a killed build leaves one, removed by the next command that holds the
#: run folder (:func:`pipelines.files.runfolder.claim`).
REPORT_SCRATCH = ".report-"
#: ``softreach simulate``: the trajectory.
TRAJECTORY = "trajectory.nc"
PREDICTIONS = "predictions.csv"
#: ``softreach calibrate``: the calibration, its residual map, the calibrated config and, for
#: a polynomial source, the calibrated rod's coefficients beside the source's.
CALIBRATION = "calibration.json"
RESIDUALS = "residuals.csv"
CALIBRATED = "calibrated.toml"
#: A calibration on rows: each row with every model's markers (calibrated, uncalibrated rod,
#: the linear data map) and its set (fitted or held out).
CALIBRATION_ROWS = "rows.csv"
COEFFICIENTS_COMPARISON = "coefficients_comparison.csv"
#: ``softreach design``: the optimum and its checks, and the config with it laid over.
DESIGN = "design.json"
DESIGNED = "design.toml"
#: The workspaces (workspace.nc's schema) of the design's start and optimum over its [sweep].
DESIGN_START = "workspace_start.nc"
DESIGN_OPTIMUM = "workspace_optimum.nc"
#: A run folder's own bookkeeping: the lock, the stage records, checkpoints, the mesh cache.
CACHE_DIR = ".cache"
STAGE_RECORD = "stages.json"
