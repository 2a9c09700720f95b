"""``predictions.csv``: each data row's cells as given, then each marker's predicted position
(``<marker>_x``, ``_y``, ``_z``, m, base frame; a column of the data with the same name is its
measurement and stays beside it as ``<name>_measured``), for a calibrated robot their 95 %
prediction intervals (``<marker>_x_low``, ``<marker>_x_high``, ...), ``converged``,
``stable`` and, when looked for, ``other_branch``."""

from __future__ import annotations

import csv
import io

import numpy as np

from pipelines.predict.rows import Rows
from pipelines.predict.solve import Prediction

__all__ = ["prediction_table"]

#: The suffix of a data column that a prediction takes the name of.
MEASURED = "_measured"


def prediction_table(rows: Rows, prediction: Prediction,
                     bands: tuple[np.ndarray, np.ndarray] | None = None) -> str:
    """The CSV text (floats to 17 significant digits: the file round-trips exactly); with
    ``bands`` (low, high) the columns ``<marker>_x_low``, ``<marker>_x_high`` and so on."""
    predicted = [f"{name}_{axis}" for name in prediction.names for axis in "xyz"]
    limits = [f"{c}_{side}" for c in predicted for side in ("low", "high")] if bands else []
    header = [f"{c}{MEASURED}" if c in (*predicted, *limits) else c for c in rows.header]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    other = prediction.other_branch
    writer.writerow([*header, *predicted, *limits, "converged", "stable",
                     *(["other_branch"] if other is not None else [])])
    for k, cells in enumerate(rows.cells):
        coordinates = prediction.positions[k].ravel()
        bounds = (np.column_stack([bands[0][k].ravel(), bands[1][k].ravel()]).ravel()
                  if bands else [])
        writer.writerow([*cells, *(f"{v:.17g}" for v in coordinates),
                         *(f"{v:.17g}" for v in bounds),
                         int(prediction.converged[k]), int(prediction.stable[k]),
                         *([int(other[k])] if other is not None else [])])
    return buffer.getvalue()
