"""The tip of a simulated robot against time (the study's Fig. 3) from a ``trajectory.nc``."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from reports.errors import ReportError  # noqa: E402
from reports.files import TRAJECTORY  # noqa: E402

MM = 1e3
"""Metres to millimetres, for axis labels only."""

NAME = "trajectory_tip"
"""File name (without suffix) of the figure."""


def plot_tip_history(
    trajectory: str | os.PathLike[str], folder: str | os.PathLike[str]
) -> list[Path]:
    """Draw the tip against time, and the energies below, as PNG and SVG (the study's Fig. 3).

    Parameters
    ----------
    trajectory : path
        A ``trajectory.nc`` (``docs/CONTRACTS.md``): ``x``, ``y``, ``z`` over ``time`` and, when
        present, ``kinetic_energy``, ``potential_energy``, ``dissipated_energy``. The tip is
        drawn as its displacement from the start, the energies as their change since then
        (with their sum: zero while the loads stay constant).
    folder : path
        Where ``trajectory_tip.png`` and ``trajectory_tip.svg`` are written (each appears only
        when complete).

    Returns
    -------
    list of Path
        The PNG and the SVG.

    Raises
    ------
    ReportError
        When the file cannot be read or has no tip coordinate over ``time``.
    """
    source = Path(trajectory)
    try:
        with xr.open_dataset(source) as opened:
            data = opened.load()
    except (OSError, ValueError) as error:
        raise ReportError(str(source), "unreadable", f"a {TRAJECTORY} file ({error})") from None
    tips = [n for n in ("x", "y", "z") if n in data and data[n].dims == ("time",)]
    if not tips:
        raise ReportError(f"{source} variables", sorted(data.data_vars), "x, y or z over time")
    fig = tip_history_figure(data)
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for suffix in (".png", ".svg"):
        target = out / f"{NAME}{suffix}"
        fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=out)
        os.close(fd)
        try:
            fig.savefig(name, dpi=200, format=suffix[1:])
            os.chmod(name, 0o666 & ~_umask())
            os.replace(name, target)
        finally:
            Path(name).unlink(missing_ok=True)
        written.append(target)
    return written


def tip_history_figure(data: xr.Dataset) -> Figure:
    """The tip's displacement from its start against time, and below it the energies' change
    since the start with their sum (zero while the loads stay constant), from a loaded
    ``trajectory.nc`` with at least one of ``x``, ``y``, ``z`` over ``time``."""
    tips = [n for n in ("x", "y", "z") if n in data and data[n].dims == ("time",)]
    time = data["time"].values.astype(float)
    start = {n: float(data[n].values[0]) for n in tips}
    moved = {n: data[n].values.astype(float) - start[n] for n in tips}
    # a coordinate that never moves (y of a planar motion) is left out unless all stay put
    scale = max(np.abs(v).max() for v in moved.values())
    moving = [n for n in tips if np.abs(moved[n]).max() > 1e-9 * scale] or tips[:1]
    energies = [
        n
        for n in ("kinetic_energy", "potential_energy", "dissipated_energy")
        if n in data and data[n].dims == ("time",)
    ]
    fig = Figure(figsize=(6.4, 5.2 if energies else 3.2), layout="constrained")
    axes = fig.subplots(2 if energies else 1, 1, sharex=True, squeeze=False)[:, 0]
    for name, style in zip(moving, ("-", "--", ":"), strict=False):
        label = f"tip {name} (from {start[name] * MM:.4g} mm)"
        axes[0].plot(time, moved[name] * MM, ls=style, label=label)
    axes[0].set_ylabel("tip displacement [mm]")
    title = "Tip against time"
    if "damping_ratio" in data.attrs:
        title += f" (damping ratio {float(data.attrs['damping_ratio']):g})"
    axes[0].set_title(title)
    axes[0].legend()
    if energies:
        total = np.zeros_like(time)
        for name in energies:
            values = data[name].values.astype(float)
            values = values - values[0]
            total += values
            axes[1].plot(time, values, label=name.replace("_", " "))
        axes[1].plot(time, total, color="black", lw=0.8, ls="--", label="sum")
        axes[1].set_ylabel("energy change since the start [J]")
        axes[1].legend(fontsize="small")
    axes[-1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, lw=0.4, alpha=0.5)
    return fig


def _umask() -> int:
    """The process' file-creation mask (read by setting and restoring it)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask
