"""The robot sketch: the module's cross-section and side view, drawn to scale from its result
file (chamber positions) and its config (bore and tube radii, length)."""

from __future__ import annotations

from typing import Any

import matplotlib
import numpy as np
from matplotlib import patches
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from reports.data import RunData
from reports.figures.style import FONT, MM, PALETTE, new_figure

ACCENT = PALETTE["vermillion"]
"""Colour of chamber 1 (the one carrying Fc) and of the tip load."""


def robot_geometry(data: RunData) -> dict[str, Any] | None:
    """Chamber layout and sizes of the robot, as stated by the result file and its config.

    The chamber positions are read from the ``chamber_positions`` attribute of
    ``workspace.nc`` (flattened ``[d1_1, d2_1, d1_2, d2_2, ...]`` [m] in the section frame,
    chamber 1 first); the report does not derive them. Bore and tube radii and the length are
    read from the resolved config (``robot.chambers``, ``robot.length``).

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict or None
        ``positions`` (list of (d1, d2) [m]), ``inner_radius``, ``outer_radius`` and
        ``length`` [m]; None when the attribute is absent or malformed, or a size is missing
        or not a positive number.
    """
    raw = data.workspace.attrs.get("chamber_positions")
    if raw is None:
        return None
    try:
        flat = np.asarray(raw, dtype=float).ravel()
    except (TypeError, ValueError):
        return None
    if flat.size < 2 or flat.size % 2 or not np.all(np.isfinite(flat)):
        return None
    robot = data.config.get("robot")
    if not isinstance(robot, dict) or not isinstance(robot.get("chambers"), dict):
        return None
    chambers = robot["chambers"]
    values = {
        "inner_radius": chambers.get("inner_radius"),
        "outer_radius": chambers.get("outer_radius"),
        "length": robot.get("length", data.workspace.attrs.get("length")),
    }
    try:
        geometry: dict[str, Any] = {k: float(v) for k, v in values.items()}
    except (TypeError, ValueError):
        return None
    if not all(np.isfinite(v) and v > 0 for v in geometry.values()):
        return None
    geometry["positions"] = [(float(d1), float(d2)) for d1, d2 in flat.reshape(-1, 2)]
    return geometry


def robot_sketch(geometry: dict[str, Any]) -> Figure:
    """Cross-section and side view of the module drawn to scale from its result file.

    The chambers are drawn where ``workspace.nc`` ``chamber_positions`` puts them (section
    frame d1 along x, d2 along y); chamber 1 is labelled in vermillion.

    Parameters
    ----------
    geometry : dict
        Output of :func:`robot_geometry`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure; :func:`reports.figures.save` writes it.
    """
    centres = np.asarray(geometry["positions"], dtype=float) * MM
    ri, ro = geometry["inner_radius"] * MM, geometry["outer_radius"] * MM
    with matplotlib.rc_context(FONT):
        fig = new_figure(6.0, 3.7)
        sec, side = fig.subplots(1, 2, width_ratios=[1.1, 1.0])
        _cross_section(sec, centres, ri, ro)
        _side_view(side, centres, ro, geometry["length"] * MM)
    return fig


def _cross_section(sec: Any, centres: np.ndarray, ri: float, ro: float) -> None:
    """The chambers at ``centres`` (d1, d2) [mm] with bore and tube radii ``ri``, ``ro`` [mm],
    numbered from 1, with the distance of chamber 1 from the axis."""
    n = len(centres)
    a = float(np.max(np.hypot(centres[:, 0], centres[:, 1])))
    for k, (cx, cy) in enumerate(centres):
        sec.add_patch(patches.Circle((cx, cy), ro, fc="#c6dbef", ec="k", lw=0.8))
        sec.add_patch(patches.Circle((cx, cy), ri, fc="white", ec="k", lw=0.8))
        radius = float(np.hypot(cx, cy))
        direction = (cx / radius, cy / radius) if radius > 0 else (0.0, 1.0)
        label_r = 1.12 * (radius + ro)
        sec.annotate(
            str(k + 1),
            (label_r * direction[0], label_r * direction[1]),
            ha="center",
            va="center",
            fontsize=10,
            color=ACCENT if k == 0 else "k",
            weight="bold",
        )
    sec.plot(0, 0, "k+", ms=10)
    first = (float(centres[0, 0]), float(centres[0, 1]))
    sec.annotate("", first, (0, 0), arrowprops={"arrowstyle": "<->", "lw": 0.9})
    sec.text(
        first[0] / 2,
        -0.9 * ri,
        f"{np.hypot(*first):.3g} mm",
        ha="center",
        va="top",
        fontsize=8,
        bbox={"fc": "white", "ec": "none", "pad": 1},
    )
    sec.set_title(
        f"Cross-section: {n} chambers, bore {2 * ri:.3g} mm, tube {2 * ro:.3g} mm", fontsize=8.5
    )
    sec.set_aspect("equal")
    lim = (a + ro) * 1.3
    sec.set_xlim(-lim, lim)
    sec.set_ylim(-lim, lim)
    sec.set_xlabel("x [mm]")
    sec.set_ylabel("y [mm]")


def _side_view(side: Any, centres: np.ndarray, ro: float, length: float) -> None:
    """The module of ``length`` [mm] in the x–z plane with its chambers' axes, the clamp and the
    tip load, chamber 1 labelled (``centres`` and tube radius ``ro`` in mm)."""
    half = float(np.max(np.hypot(centres[:, 0], centres[:, 1]))) + ro
    side.add_patch(Rectangle((-half, -length), 2 * half, length, fc="#deebf7", ec="k", lw=0.8))
    for x0 in sorted({round(float(x), 9) for x in centres[:, 0]}):
        side.plot([x0, x0], [0, -length], color="0.4", lw=0.8, ls=":")
    side.plot([-1.6 * half, 1.6 * half], [0, 0], color="k", lw=3)
    side.annotate(
        "",
        (0, -length - 0.22 * length),
        (0, -length),
        arrowprops={"arrowstyle": "-|>", "lw": 1.5, "color": ACCENT},
    )
    side.text(0.08 * half, -length - 0.15 * length, "$F_e$", color=ACCENT)
    side.text(
        float(centres[0, 0]),
        -0.5 * length,
        "1",
        ha="center",
        color=ACCENT,
        weight="bold",
        bbox={"fc": "white", "ec": "none", "pad": 1},
    )
    side.set_title(f"Side view (x–z): L = {length:.4g} mm", fontsize=8.5)
    side.set_aspect("equal")
    side.set_xlim(-1.8 * half, 1.8 * half)
    side.set_ylim(-1.3 * length, 0.08 * length)
    side.set_xlabel("x [mm]")
    side.set_ylabel("z [mm]")
