"""The inverse's interval: the chamber forces that put each drawn robot's tip at the target.

Each robot of :func:`pipelines.uncertainty.samples.draw` is solved on the rod for the same
target, from the nominal robot's answer: for the study's 2D inverse (chamber 1's force for a
tip x at a tip load) by ``brentq`` on its tip x, bracketed outward from it; for the 3D one
(three forces for a tip position) by the inverse's own bounded least squares started there
(:func:`pipelines.inverse.tip_3d.polish_for_config`, so the same branch). The interval is the
empirical quantiles of the forces over the robots that reach the target (within the search
range; in 3D to the inverse's tolerance).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from pipelines.config import Config
from pipelines.model import rod_forward
from pipelines.uncertainty.samples import draw

__all__ = ["force_band", "forces_band_3d"]

#: The first bracket about the nominal force (relative), widened by this factor each time.
FIRST_BRACKET, WIDEN = 0.05, 2.0
#: Tip-x tolerance of each drawn robot's solve, relative to the robot's length.
X_TOLERANCE = 1e-9


def _force(forward, tip_load: float, target_x: float, nominal: float,
           bounds: tuple[float, float], length: float) -> float:
    """The force in ``bounds`` [N] where ``forward``'s tip x is ``target_x`` [m], or NaN."""
    def misfit(force: float) -> float:
        return forward(tip_load, force) - target_x

    step = FIRST_BRACKET * max(abs(nominal), 1e-3 * (bounds[1] - bounds[0]))
    low, high = max(nominal - step, bounds[0]), min(nominal + step, bounds[1])
    f_low, f_high = misfit(low), misfit(high)
    while f_low * f_high > 0:
        if low <= bounds[0] and high >= bounds[1]:
            return math.nan
        step *= WIDEN
        low, high = max(nominal - step, bounds[0]), min(nominal + step, bounds[1])
        f_low, f_high = misfit(low), misfit(high)
    return float(optimize.brentq(misfit, low, high, xtol=X_TOLERANCE * length, rtol=1e-12))


def force_band(config: Config, tip_load: float, target_x: float, nominal: float,
               bounds: tuple[float, float]) -> dict[str, object]:
    """The ``[uncertainty]`` interval of chamber 1's force [N] putting the tip at
    ``target_x`` [m] under ``tip_load`` [N], searched in ``bounds`` [N]: ``Fc1_low``,
    ``Fc1_high``, ``level``, ``samples`` and ``reached`` (how many drawn robots reach it;
    the interval is over those, None when none does)."""
    spec = config.uncertainty
    drawn = draw(config)
    forces = np.array([_force(rod_forward(c), tip_load, target_x, nominal, bounds,
                              c.robot.total_length()) for c in drawn.configs])
    reached = forces[np.isfinite(forces)]
    low, high = (np.quantile(reached, [(1 - spec.level) / 2, (1 + spec.level) / 2])
                 if reached.size else (None, None))
    return {"Fc1_low": None if low is None else float(low),
            "Fc1_high": None if high is None else float(high),
            "level": spec.level, "samples": spec.samples, "reached": int(reached.size)}


def forces_band_3d(config: Config, tip_load: float, target: np.ndarray, nominal: np.ndarray,
                   *, tolerance: float) -> dict[str, object]:
    """The ``[uncertainty]`` intervals of the three chamber forces [N] putting the tip at
    ``target`` [m] under ``tip_load`` [N]: ``Fc1_low``, ``Fc1_high`` (2, 3), ``level``,
    ``samples``, ``reached`` (drawn robots whose tip comes within ``tolerance`` [m])."""
    from pipelines.inverse.tip_3d import polish_for_config

    spec = config.uncertainty
    found = []
    for drawn in draw(config).configs:
        forces, residual = polish_for_config(drawn, Fe=tip_load, target=target, start=nominal)
        if residual <= tolerance:
            found.append(forces)
    out: dict[str, object] = {"level": spec.level, "samples": spec.samples,
                              "reached": len(found)}
    quantiles = (np.quantile(np.array(found), [(1 - spec.level) / 2, (1 + spec.level) / 2],
                             axis=0) if found else np.full((2, 3), np.nan))
    for k in range(3):
        out[f"Fc{k + 1}_low"] = float(quantiles[0, k]) if found else None
        out[f"Fc{k + 1}_high"] = float(quantiles[1, k]) if found else None
    return out
