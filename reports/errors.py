"""The report's own error: a result file it cannot use, as one line (key, value, allowed)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any


class ReportError(Exception):
    """A run folder the report cannot use. The CLI prints it as one line and exits with code 2.

    Parameters
    ----------
    key : str
        What is wrong, e.g. ``run_dir`` or ``fit.json outputs.ux.coefficients``.
    value : object
        The value found.
    allowed : str
        What would have been accepted, in words.

    Examples
    --------
    >>> str(ReportError("run_dir", "runs/a", "a run folder containing workspace.nc"))
    "run_dir = 'runs/a': a run folder containing workspace.nc"
    """

    def __init__(self, key: str, value: object, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key} = {value!r}: {allowed}")


def is_number(value: Any) -> bool:
    """Whether ``value`` is a finite JSON number (a bool is none).

    Examples
    --------
    >>> is_number(1.5), is_number(True), is_number(float("nan"))
    (True, False, False)
    """
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def require(ok: bool, path: Path, key: str, value: Any, allowed: str) -> None:
    """Refuse ``path`` when ``ok`` is false: a :class:`ReportError` naming the file and key."""
    if not ok:
        raise ReportError(f"{path} {key}", value, allowed)
