"""The calibrated model: the config's rod with some parameters set, solved at the data's cases
by the loading protocol (:mod:`pipelines.model`), its residuals and their Jacobian.

The Jacobian is exact: each data case's tip sensitivities in the log-parameters
(:func:`rodsim.sensitivities`, the implicit function theorem on the equilibrium the solver
found there, the shooting solver's own or the discrete rod's), at the states the residual
solved, with no further sweep. Central differences of whole sweeps remain for a case that has
none (a state at a critical point, where the tangent is singular) and as the reference the
exact one is tested against.
"""

from __future__ import annotations

import dataclasses
import functools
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
from rodsim import CriticalKind, LoadFamily, Rod, SingularTangent, Solution, sensitivities

#: Central-difference step in the log-parameters (truncation ~1e-7, solver noise ~1e-7).
FD_STEP = 1e-3
#: Sweeps kept for the Jacobian (their states, the size of a sweep's shapes each).
KEPT_SWEEPS = 4
#: The sensitivities' relative step in a log-parameter (of max(|theta|, 1)): a factor 1 + 1e-6.
SENSITIVITY_STEP = 1e-6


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
        #: The last sweeps' ``(settings, paths)`` by ``(theta, law)``: where the Jacobian is
        #: taken (least squares asks for it at a point whose residual it has, the last one or,
        #: after a failed step, the one before).
        self._solved: dict[tuple[bytes, tuple[str, str]], tuple] = {}

    def values(self, theta: np.ndarray) -> dict[str, float]:
        return {n: self.start[n] * math.exp(t) for n, t in zip(self.names, theta, strict=True)}

    def config_at(self, theta: np.ndarray, law: tuple[str, str]) -> Config:
        """The config at ``theta`` (the base is resolved already: validated, not re-resolved);
        values no config accepts (a moment arm the tubes cannot have) fail like a solve."""
        calibrated = calibrated_overlay(
            self.config, law, self.values(theta), self.names, start=self.start, digits=None
        )
        try:
            return Config.model_validate(overlay(self.base, calibrated))
        except (ValidationError, UserError) as error:
            raise NotSolved(f"no valid config ({str(error).splitlines()[0]})") from None

    def robot_at(self, theta: np.ndarray, law: tuple[str, str]
                 ) -> tuple[Config, Rod, LoadFamily]:
        """The config, rod and load family of the model at ``theta``."""
        config = self.config_at(theta, law)
        rod = build_rod(config)
        return config, rod, load_family(config, rod)

    def model(self, theta: np.ndarray, law: tuple[str, str], *, check: bool) -> tuple:
        """``(model values (n_obs,), clean)``: clean when every state is stable and no path
        crosses a critical point (then the stability check may be skipped nearby)."""
        check_stop()  # Ctrl-C or SIGTERM stops between two sweeps
        self.evaluations += 1
        if self.progress is not None:
            self.progress(self.evaluations)
        config, rod, family = self.robot_at(theta, law)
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
        self._solved[(np.asarray(theta, dtype=float).tobytes(), law)] = (settings, paths)
        while len(self._solved) > KEPT_SWEEPS:
            self._solved.pop(next(iter(self._solved)))
        return self._stacked(tips, rod.rest_tip), clean

    def _stacked(self, tips: np.ndarray, rest: np.ndarray) -> np.ndarray:
        """The model's values (n_obs, ...) from the tips (points, 3, ...) and the straight tip
        (3, ...), quantity by quantity (a displacement from the straight tip for ``u*``)."""
        columns = []
        for quantity in self.quantities:
            axis = "xyz".index(quantity[-1])
            columns.append(tips[:, axis] - (rest[axis] if quantity.startswith("u") else 0.0))
        return np.concatenate(columns)

    def residual(self, theta, law, *, check: bool = True) -> tuple[np.ndarray, bool]:
        model, clean = self.model(theta, law, check=check)
        return model - self.observed, clean

    def jacobian(self, theta: np.ndarray, law, *, clean: bool) -> np.ndarray:
        """d residual / d log-parameter (n_obs, k), exact (:meth:`exact_jacobian`); by central
        differences of sweeps (:meth:`difference_jacobian`) where a case's tangent is
        singular (a critical point: no sensitivities there) or a parameter sits on a bound of
        its config (no model a step beyond it)."""
        try:
            return self.exact_jacobian(theta, law)
        except (SingularTangent, NotSolved):
            return self.difference_jacobian(theta, law, clean=clean)

    def exact_jacobian(self, theta: np.ndarray, law: tuple[str, str]) -> np.ndarray:
        """d residual / d log-parameter (n_obs, k) from each distinct case's tip sensitivities
        at the states of the sweep at ``theta`` (the last one when it was there), and the
        straight tip's change (a length moves it)."""
        theta = np.asarray(theta, dtype=float)
        if (theta.tobytes(), law) not in self._solved:
            self.model(theta, law, check=True)
        settings, paths = self._solved[(theta.tobytes(), law)]

        @functools.cache
        def robot(q: bytes) -> tuple[Rod, LoadFamily]:
            return self.robot_at(np.frombuffer(q), law)[1:]

        def build(q: np.ndarray) -> tuple[Rod, LoadFamily]:
            return robot(np.asarray(q, dtype=float).tobytes())

        # every path's cases at once: the models at theta +- h are set up once
        cases = Solution(**{f.name: np.concatenate([getattr(path, f.name) for path in paths])
                            for f in dataclasses.fields(Solution)})
        found = sensitivities(build, theta, cases, tip_only=True, settings=settings,
                              typical=1.0, relative_step=SENSITIVITY_STEP)
        d_tips = np.empty((self.points, 3, len(theta)))
        first = np.cumsum([0] + [len(path.values) for path in paths])[:-1]
        for (_, index, inverse), at in zip(self.paths, first, strict=True):
            d_tips[index] = found.d_tip[at + inverse]
        h = found.steps
        d_rest = np.stack([build(theta + step)[0].rest_tip - build(theta - step)[0].rest_tip
                           for step in h[:, None] * np.eye(len(theta))], axis=-1) / (2 * h)
        return self._stacked(d_tips, d_rest)

    def difference_jacobian(self, theta: np.ndarray, law, *, clean: bool) -> np.ndarray:
        """d residual / d log-parameter by central differences of whole sweeps (one-sided
        where a side fails), step :data:`FD_STEP`: ``2 k`` sweeps."""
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
