"""The calibrated model: the config's rod with some parameters set, solved at the data's cases
by the loading protocol (:mod:`pipelines.model`), its residuals and their Jacobian."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Sequence

import numpy as np
from pydantic import ValidationError

from pipelines.calibrate.data import TipData
from pipelines.calibrate.parameters import calibrated_overlay, start_values
from pipelines.config import Config, overlay
from pipelines.errors import UserError
from pipelines.execution.executor import check_stop
from pipelines.model import build_rod, load_family, load_paths, pressurise, solver_settings
from rodsim import CriticalKind

#: Central-difference step in the log-parameters (truncation ~1e-7, solver noise ~1e-7).
FD_STEP = 1e-3


class NotSolved(Exception):
    """The rod solver did not converge at a data point for some trial parameters."""


class TipModel:
    """The config's rod with some parameters set, solved at the data's cases by the sweep's
    loading protocol; residuals (model - data) [m] stacked quantity by quantity."""

    def __init__(self, config: Config, data: TipData, names: Sequence[str], *,
                 progress: Callable[[int], None] | None = None) -> None:
        self.config, self.progress = config, progress
        self.base = json.loads(config.to_json())
        self.names = tuple(names)
        self.start = start_values(config)
        self.levels, group = np.unique(data.Fc, return_inverse=True)
        self.paths = []
        for j in range(len(self.levels)):
            index = np.flatnonzero(group == j)
            loads, inverse = np.unique(data.Fe[index], return_inverse=True)
            self.paths.append((loads, index, inverse))
        self.quantities = list(data.observed)
        self.observed = np.concatenate([data.observed[q] for q in self.quantities])
        self.points = data.points
        self.evaluations = 0

    def values(self, theta: np.ndarray) -> dict[str, float]:
        return {n: self.start[n] * math.exp(t) for n, t in zip(self.names, theta, strict=True)}

    def config_at(self, theta: np.ndarray, law: tuple[str, str]) -> Config:
        """The config at ``theta`` (the base is resolved already: validated, not re-resolved);
        values no config accepts (a moment arm the tubes cannot have) fail like a solve."""
        calibrated = calibrated_overlay(
            self.config, law, self.values(theta), self.names, start=self.start
        )
        try:
            return Config.model_validate(overlay(self.base, calibrated))
        except (ValidationError, UserError) as error:
            raise NotSolved(f"no valid config ({str(error).splitlines()[0]})") from None

    def model(self, theta: np.ndarray, law: tuple[str, str], *, check: bool) -> tuple:
        """``(model values (n_obs,), clean)``: clean when every state is stable and no path
        crosses a critical point (then the stability check may be skipped nearby)."""
        check_stop()  # Ctrl-C or SIGTERM stops between two sweeps
        self.evaluations += 1
        if self.progress is not None:
            self.progress(self.evaluations)
        config = self.config_at(theta, law)
        rod = build_rod(config)
        family = load_family(config, rod)
        settings = solver_settings(config)
        if not check:
            settings = dataclasses.replace(settings, check_stability=False)
        chamber_values = self.levels[:, None]
        pressurised = pressurise(rod, family, chamber_values, settings=settings)
        paths = load_paths(rod, family, chamber_values, [fe for fe, _, _ in self.paths],
                           pressurised, settings=settings)
        tips = np.empty((self.points, 3))
        clean = True
        for (fe, index, inverse), fc, path in zip(self.paths, self.levels, paths, strict=True):
            if not np.all(path.converged):
                bad = int(np.flatnonzero(~path.converged)[0])
                raise NotSolved(f"Fe = {fe[bad]:g} N, Fc = {fc:g} N")
            tips[index] = path.tip[inverse]
            clean &= bool(np.all(path.stable)) and not np.any(
                path.critical_kind != CriticalKind.NONE)
        rest = rod.rest_tip
        columns = []
        for quantity in self.quantities:
            axis = "xyz".index(quantity[-1])
            columns.append(tips[:, axis] - (rest[axis] if quantity.startswith("u") else 0.0))
        return np.concatenate(columns), clean

    def residual(self, theta, law, *, check: bool = True) -> tuple[np.ndarray, bool]:
        model, clean = self.model(theta, law, check=check)
        return model - self.observed, clean

    def jacobian(self, theta: np.ndarray, law, *, clean: bool) -> np.ndarray:
        """d residual / d log-parameter by central differences (one-sided where a side fails)."""
        columns = []
        for k in range(len(theta)):
            step = np.zeros(len(theta))
            step[k] = FD_STEP
            sides = []
            for sign in (1.0, -1.0):
                try:
                    side = self.residual(theta + sign * step, law, check=not clean)[0]
                except NotSolved:
                    continue
                sides.append((sign, side))
            if len(sides) == 2:
                columns.append((sides[0][1] - sides[1][1]) / (2.0 * FD_STEP))
            elif sides:
                sign, side = sides[0]
                columns.append(sign * (side - self.residual(theta, law)[0]) / FD_STEP)
            else:
                raise NotSolved(f"{self.names[k]} changed by a factor {math.exp(FD_STEP):.4f}")
        return np.column_stack(columns)
