"""The markers of the config's robot at each data row, by the loading protocol.

Each row is solved on its own from the unloaded, straight robot: its actuators raised at
Fe = 0, then its tip load (:func:`pipelines.model.pressurise`'s and
:func:`pipelines.model.load_paths`' protocol, on the row's family,
:func:`pipelines.model.row_family`). So a row's prediction does not depend on the other rows
or their order; where the robot is multistable it is the branch this protocol reaches. With
``branches``, the rows are also walked in their order, each from the last (as the robot is
driven through them): a row where that walk ends in another stable state is flagged
(``other_branch``), the robot being multistable there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipelines.config import Config
from pipelines.model import build_rod, row_family, solver_settings
from pipelines.predict.rows import Rows
from rodsim import solve_path, solve_paths
from rodsim.markers import marker_positions

__all__ = ["Prediction", "marker_table", "predict_rows"]

#: The marker predicted when the config names none: the tip's centre.
TIP_MARKER = "tip"
#: Two states of a row are distinct branches when a marker differs by more than this share
#: of the robot's length (the protocol's and the walk's solves of one state agree to the
#: discrete solver's O(h^2), ~1e-4 of the length where a case is handed to it).
BRANCH_SEPARATION = 0.01


def marker_table(config: Config) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The markers' names, arc lengths (m) and offsets (m, section frame): ``[[robot.markers]]``,
    or the tip's centre alone as ``tip``."""
    markers = config.robot.markers or []
    if not markers:
        return [TIP_MARKER], np.array([config.robot.total_length()]), np.zeros((1, 3))
    return ([m.name for m in markers], np.array([m.s for m in markers]),
            np.array([m.offset for m in markers], dtype=float))


@dataclass(frozen=True)
class Prediction:
    """Per row: each marker's position (m, base frame), whether the state converged and is
    stable (certified by the solver's stability test).

    Attributes
    ----------
    names : list of str
        The markers, in the order of ``positions``' second axis.
    positions : ndarray (rows, markers, 3)
        m, base frame; NaN where the row did not converge.
    converged, stable : ndarray (rows,) of bool
    other_branch : ndarray (rows,) of bool or None
        Whether walking the rows in their order reaches another stable state at the row
        (None: not looked for).
    """

    names: list[str]
    positions: np.ndarray
    converged: np.ndarray
    stable: np.ndarray
    other_branch: np.ndarray | None = None


def predict_rows(config: Config, rows: Rows, *, branches: bool = False) -> Prediction:
    """Solve every row of ``rows`` on the robot of ``config``; the markers there (and with
    ``branches`` the rows where the robot is multistable, see the module notes).

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> config = parse_config({"robot": {"actuators": [
    ...     {"name": "F1", "module": 1, "chamber": 1, "unit": "N"}]}})
    >>> rows = Rows(np.array([[0.0, 0.0], [3.0, 5.0]]), ["Fe", "F1"], [["0", "0"], ["3", "5"]])
    >>> found = predict_rows(config, rows)
    >>> np.round(found.positions[:, 0] * 1e3, 2).tolist(), found.stable.tolist()  # tip, mm
    ([[0.0, 0.0, -108.0], [10.74, 0.0, -109.03]], [True, True])
    """
    rod = build_rod(config)
    family = row_family(config, rod)
    # the protocol: the row's actuators at Fe = 0, then its tip load (one case if it is 0)
    paths = []
    for fe, *actuators in rows.values:
        pressurised = np.array([[0.0, *actuators]])
        paths.append(pressurised if fe == 0.0 else np.vstack([pressurised, [[fe, *actuators]]]))
    solved = solve_paths(rod, family, paths, settings=solver_settings(config))
    names, arc_lengths, offsets = marker_table(config)
    ends = [path[-1] for path in solved]
    positions = np.array([marker_positions(rod, end, arc_lengths, offsets) for end in ends])
    other = None
    if branches and len(ends):
        walked = solve_path(rod, family, rows.values, settings=solver_settings(config))
        moved = np.array([marker_positions(rod, walked[k], arc_lengths, offsets)
                          for k in range(len(ends))])
        apart = np.linalg.norm(moved - positions, axis=2).max(axis=1)
        other = (walked.converged & walked.stable
                 & (apart > BRANCH_SEPARATION * config.robot.total_length()))
    return Prediction(names, positions, np.array([end.converged for end in ends]),
                      np.array([end.stable for end in ends]), other)
