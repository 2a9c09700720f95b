"""The dynamics figure: the tip of ``trajectory.nc`` against time (the study's Fig. 3)."""

from __future__ import annotations

from matplotlib.figure import Figure

from reports.data import RunData
from reports.trajectory import tip_history_figure

TRAJECTORY_TIP = ("x", "z")
"""Tip coordinates of ``trajectory.nc`` drawn against time (those present)."""


def trajectory_tip(data: RunData) -> Figure:
    """Tip against time from ``trajectory.nc`` (the study's Fig. 3), and the energies
    (:func:`reports.trajectory.tip_history_figure`, also drawn by ``softreach simulate``).

    Parameters
    ----------
    data : RunData
        The loaded run; ``data.trajectory`` must not be None and hold at least one of
        :data:`TRAJECTORY_TIP` over ``time``.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    assert data.trajectory is not None
    return tip_history_figure(data.trajectory)
