"""The rods compared with the FEM: their tips at the validation points, and their distance.

The study's rod is read from the workspace where a point lies on the grid (solved by the
loading protocol where it does not); every other rod (identified, with the gain law, of a band
variant) is solved at each point by the protocol on its own
(:func:`pipelines.model.protocol_tip`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import xarray as xr

from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.files.keys import ROD_SECTIONS
from pipelines.model import build_rod, protocol_tip


@dataclass(frozen=True)
class RodTip:
    """The rod's tip at one point: position and displacement (3,) [m], and whether it converged."""

    position: np.ndarray
    displacement: np.ndarray
    converged: bool


def check_same_rod(config: Config, workspace: xr.Dataset) -> None:
    """UserError unless ``workspace`` was swept with the rod of ``config`` (the sections of
    :data:`pipelines.files.keys.ROD_SECTIONS`)."""
    stored = json.loads(workspace.attrs.get("config", "{}"))
    mine = json.loads(config.to_json())
    for section in ROD_SECTIONS:
        if stored.get(section) != mine[section]:
            raise UserError("workspace.nc", f"[{section}] differs",
                            "a workspace swept with this config (run `softreach sweep` first)")


def _solved(config: Config, tip_load: float, chamber_force: float) -> tuple[np.ndarray, bool]:
    """The rod's tip [m] at (Fe, Fc) by the loading protocol, and whether it converged."""
    case = protocol_tip(config, tip_load, chamber_force)
    return case.positions[0, -1], bool(case.converged[0])


def rod_tips(config: Config, workspace: xr.Dataset, points: np.ndarray) -> list[RodTip]:
    """The rod's tip at each (Fe, Fc) [N]: read from the grid, or solved when off the grid."""
    fe, fc = workspace["Fe"].values, workspace["Fc"].values
    straight_tip = build_rod(config).rest_tip
    tips = []
    for tip_load, chamber_force in points:
        i = np.nonzero(np.isclose(fe, tip_load, rtol=0, atol=1e-9 * max(1.0, np.ptp(fe))))[0]
        j = np.nonzero(np.isclose(fc, chamber_force, rtol=0, atol=1e-9 * max(1.0, np.ptp(fc))))[0]
        if i.size and j.size:
            case = workspace.isel(Fe=int(i[0]), Fc=int(j[0]))
            position = np.array([float(case[a]) for a in ("x", "y", "z")])
            converged = bool(int(case["converged"]))
        else:
            position, converged = _solved(config, tip_load, chamber_force)
        tips.append(RodTip(position, position - straight_tip, converged))
    return tips


def solved_rod_tips(config: Config, points: np.ndarray) -> list[RodTip]:
    """The tip of ``config``'s rod at each (Fe, Fc) [N], each solved by the loading protocol."""
    straight_tip = build_rod(config).rest_tip
    tips = []
    for tip_load, chamber_force in points:
        position, converged = _solved(config, float(tip_load), float(chamber_force))
        tips.append(RodTip(position, position - straight_tip, converged))
    return tips


def rod_tip_errors(tips: list[RodTip], fem: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A rod's tip displacements (n, 3) [m] (NaN where it did not converge, all NaN without
    ``tips``) and their distances [m] from the FEM's ``fem`` (n, 3)."""
    shown = np.array([t.displacement if t.converged else np.full(3, np.nan) for t in tips]
                     ) if tips else np.full(fem.shape, np.nan)
    return shown, np.linalg.norm(fem - shown, axis=1)


def percent_of_length(error: np.ndarray, length: float) -> np.ndarray:
    """A tip error [m] in percent of the module's length [m].

    Examples
    --------
    >>> percent_of_length(np.array([0.0054]), 0.108).tolist()
    [5.0]
    """
    return 100.0 * error / length
