"""A data file's rows as load cases: the actuators' columns (in their units), ``Fe`` (N,
optional: 0), and the other columns kept as labels.

Columns are matched by name to ``[[robot.actuators]]``; each value is converted once, here, to
SI (Pa for a pressure, N for a chamber force, :mod:`pipelines.config.units`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipelines.config import Config
from pipelines.config.units import to_si
from pipelines.errors import UserError
from pipelines.files.table import read_table, table_number

__all__ = ["Rows", "read_rows"]

#: The tip load's column, N.
TIP_LOAD = "Fe"


@dataclass(frozen=True)
class Rows:
    """The rows of a data file, as the robot's load-family parameters.

    Attributes
    ----------
    values : ndarray (m, 1 + k)
        Per row ``(Fe, actuator 1, ..., actuator k)``: N, then Pa or N (SI).
    header : list of str
        The file's columns, in its order.
    cells : list of list of str
        The file's cells, row by row as written (inputs and labels are copied from them).
    source : Path
        The file (its name in messages about a cell).
    """

    values: np.ndarray
    header: list[str]
    cells: list[list[str]]
    source: Path = Path("DATA")


def read_rows(path: Path, config: Config) -> Rows:
    """The rows of the CSV ``path`` for the actuators of ``config``.

    Raises
    ------
    UserError
        No ``[[robot.actuators]]``, an actuator's column missing, a cell of an input column
        that is not a finite number, a negative tip load, or no data row.

    Examples
    --------
    >>> import tempfile
    >>> from pipelines.config import parse_config
    >>> config = parse_config({"robot": {"actuators": [
    ...     {"name": "p1", "module": 1, "chamber": 1, "unit": "mbar"}]}})
    >>> path = Path(tempfile.mkdtemp()) / "rows.csv"
    >>> _ = path.write_text("p1,hold\\n250,a\\n500,b\\n")
    >>> read_rows(path, config).values.tolist()
    [[0.0, 25000.0], [0.0, 50000.0]]
    """
    actuators = config.robot.actuators or []
    if not actuators:
        raise UserError("robot.actuators", None, "[[robot.actuators]] naming the data's input "
                        "columns (name, module, chamber, unit)")
    header, body = read_table(path)
    missing = [a.name for a in actuators if a.name not in header]
    if missing:
        raise UserError("DATA", str(path), f"a column for every actuator; missing: "
                        f"{', '.join(missing)} (columns: {', '.join(header)})")
    if not body:
        raise UserError("DATA", str(path), "a CSV with at least one data row")
    values = np.zeros((len(body), 1 + len(actuators)))
    for line, row in enumerate(body, start=2):
        if TIP_LOAD in header:
            values[line - 2, 0] = table_number(path, line, TIP_LOAD, row[header.index(TIP_LOAD)])
            if values[line - 2, 0] < 0.0:
                raise UserError(f"DATA {path.name} line {line}, column {TIP_LOAD}",
                                row[header.index(TIP_LOAD)], "a tip load >= 0 in N")
        for j, actuator in enumerate(actuators, start=1):
            cell = row[header.index(actuator.name)]
            values[line - 2, j] = to_si(table_number(path, line, actuator.name, cell),
                                        actuator.unit)
    return Rows(values, header, body, path)
