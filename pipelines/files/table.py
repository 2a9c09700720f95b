"""Data files as tables: a CSV's header and rows, and its cells as finite numbers, with one
line naming the file, the line and the column for what is wrong."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from pipelines.errors import UserError

__all__ = ["read_table", "table_number"]


def read_table(path: Path) -> tuple[list[str], list[list[str]]]:
    """The header (stripped names) and the non-empty rows of a CSV data file.

    Raises
    ------
    UserError
        Under ``DATA``: unreadable, empty, repeated column names, a row of another width.
    """
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = [row for row in csv.reader(handle) if any(cell.strip() for cell in row)]
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise UserError("DATA", str(path), f"a readable UTF-8 CSV file ({error})") from None
    if not rows:
        raise UserError("DATA", str(path), "a CSV with a header row and data rows")
    header = [cell.strip() for cell in rows[0]]
    if len(set(header)) != len(header):
        raise UserError("DATA", str(path), f"a CSV whose column names differ ({header})")
    body = rows[1:]
    for k, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise UserError(
                f"DATA line {k}", ",".join(row), f"{len(header)} cells, one per column {header}"
            )
    return header, body


def table_number(path: Path, line: int, column: str, text: str) -> float:
    """The finite number in a cell (UserError naming the file, line and column otherwise)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise UserError(
            f"DATA {path.name} line {line}, column {column}",
            text.strip(),
            "a finite number (no NaN, inf or empty cell)",
        )
    return value
