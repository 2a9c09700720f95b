"""``predictions.csv``: each data row's cells as given, then each marker's predicted position
(``<marker>_x``, ``_y``, ``_z``, m, base frame; a column of the data with the same name is its
measurement and stays beside it as ``<name>_measured``), ``converged`` and ``stable``."""

from __future__ import annotations

import csv
import io

from pipelines.predict.rows import Rows
from pipelines.predict.solve import Prediction

__all__ = ["prediction_table"]

#: The suffix of a data column that a prediction takes the name of.
MEASURED = "_measured"


def prediction_table(rows: Rows, prediction: Prediction) -> str:
    """The CSV text (floats to 17 significant digits: the file round-trips exactly)."""
    predicted = [f"{name}_{axis}" for name in prediction.names for axis in "xyz"]
    header = [f"{c}{MEASURED}" if c in predicted else c for c in rows.header]
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([*header, *predicted, "converged", "stable"])
    for k, cells in enumerate(rows.cells):
        coordinates = prediction.positions[k].ravel()
        writer.writerow([*cells, *(f"{v:.17g}" for v in coordinates),
                         int(prediction.converged[k]), int(prediction.stable[k])])
    return buffer.getvalue()
