"""Check cases: loads drawn uniformly at random in a two-axis study's box, solved by its protocol.

A polynomial surrogate is used anywhere in the box, and the grid it is fitted on is no random
sample of the box (its edge cases stand for half a cell, its residuals are largest there), so
an interval calibrated on the grid's own residuals covers a case drawn in the box more often
than it says (the jackknife+ of the default study: 98 % at a stated 95 %). Cases drawn
independently and uniformly in the box are exchangeable with such a use: a split-conformal
interval calibrated on them covers a new one with probability between its level and
``level + 1 / (n + 1)`` (Vovk, Gammerman and Shafer 2005; Lei et al., JASA 113, 2018), which
:mod:`pipelines.fit.conformal` uses. Each case follows the study's loading protocol (the
chambers raised at Fe = 0, then the tip load), so it is the case the grid would hold there.
"""

from __future__ import annotations

import numpy as np

from pipelines.config import Config
from pipelines.config.axes import study_axes
from pipelines.files.netcdf import Field
from pipelines.model import build_rod, load_paths, pressurise, solver_settings, study_family

__all__ = ["CHECK_DIM", "check_fields", "draw_check_cases"]

#: The dimension of workspace.nc's check cases.
CHECK_DIM = "check"


def draw_check_cases(config: Config) -> np.ndarray:
    """The ``[sweep] check_cases`` loads, (n, 2): Fe [N] and the chamber axis (its SI unit),
    each uniform over its axis' range, from ``[sweep] check_seed``.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> cases = draw_check_cases(default_config())
    >>> cases.shape, bool(cases[:, 0].max() <= 6.0), bool(cases[:, 1].max() <= 10.0)
    ((273, 2), True, True)
    """
    count = config.sweep.check_count()
    if not count:
        return np.zeros((0, 2))
    low = np.array([a.values.min() for a in study_axes(config)])
    high = np.array([a.values.max() for a in study_axes(config)])
    return np.random.default_rng(config.sweep.check_seed).uniform(low, high, (count, 2))


def check_fields(config: Config) -> dict[str, Field]:
    """workspace.nc's check cases of ``config`` (none when it draws none): their loads
    ``check_Fe`` [N] and ``check_<axis>``, the tip displacements ``check_ux``, ``check_uy``,
    ``check_uz`` [m] from the straight tip, ``check_converged`` and ``check_stable``, on the
    dimension :data:`CHECK_DIM`, in the order drawn."""
    cases = draw_check_cases(config)
    if not len(cases):
        return {}
    fe_axis, chamber_axis = study_axes(config)
    rod = build_rod(config)
    family = study_family(config, rod)
    settings = solver_settings(config)
    # pressurised in increasing order, each from the last (as the grid's chamber axis is)
    order = np.argsort(cases[:, 1], kind="stable")
    chambers = cases[order, 1:]
    starts = pressurise(rod, family, chambers, settings=settings)
    paths = load_paths(rod, family, chambers, [cases[order[j], :1] for j in range(len(order))],
                       starts, settings=settings, tip_only=True)
    solved = np.empty(len(cases), dtype=object)
    solved[order] = [path[0] for path in paths]
    tips = np.array([s.positions[-1] for s in solved]) - rod.rest_tip
    converged = np.array([s.converged for s in solved], dtype=np.int8)
    stable = np.array([s.stable for s in solved], dtype=np.int8)
    dims = (CHECK_DIM,)

    def field(data: np.ndarray, long_name: str, units: str) -> Field:
        return Field(dims, data, {"long_name": f"check case: {long_name}", "units": units})

    fields = {
        "check_Fe": field(cases[:, 0], fe_axis.long_name, fe_axis.units),
        f"check_{chamber_axis.name}": field(cases[:, 1], chamber_axis.long_name,
                                            chamber_axis.units),
    }
    for k, axis in enumerate("xyz"):
        fields[f"check_u{axis}"] = field(
            tips[:, k], f"tip {axis} displacement from the unloaded, unactuated tip", "m")
    fields["check_converged"] = field(converged, "1 if it converged", "1")
    fields["check_stable"] = field(stable, "1 if certified stable", "1")
    return fields
