"""The report's own error: a result file it cannot use, as one line (key, value, allowed)."""

from __future__ import annotations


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
