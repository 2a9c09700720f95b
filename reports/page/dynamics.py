"""The dynamics section: the variables of ``trajectory.nc`` with their final values; its card
at the top of the page is :func:`reports.page.findings.dynamics_finding`."""

from __future__ import annotations

from typing import Any

import numpy as np

from reports.data import RunData


def section(data: RunData) -> dict[str, Any] | None:
    """Variables and final values of ``trajectory.nc``, when the run has one.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict or None
        ``samples``, ``start`` and ``end`` [s] of ``time``, ``rows`` (``name``, ``dims``,
        ``units``, ``long_name`` and the ``final`` value of each variable over ``time``
        alone) and ``attrs``; None without ``trajectory.nc``.
    """
    traj = data.trajectory
    if traj is None:
        return None
    time = traj["time"].values.astype(float)
    rows = []
    for name, var in traj.data_vars.items():
        final = None
        if var.dims == ("time",) and np.issubdtype(var.dtype, np.number):
            final = float(var.values[-1])
        rows.append(
            {
                "name": str(name),
                "dims": ", ".join(str(d) for d in var.dims),
                "units": str(var.attrs.get("units", "")),
                "long_name": str(var.attrs.get("long_name", "")),
                "final": final,
            }
        )
    return {
        "samples": int(time.size),
        "start": float(time.min()) if time.size else None,
        "end": float(time.max()) if time.size else None,
        "rows": rows,
        "attrs": [{"name": k, "value": v} for k, v in traj.attrs.items() if k != "config"],
    }

