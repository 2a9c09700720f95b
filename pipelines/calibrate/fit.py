"""``softreach calibrate``: the rod's parameters fitted to tip data, with their uncertainty.

The model is the sweep's: the config's rod (:func:`pipelines.model.build_rod`), loaded by the
study's protocol (pressurised at Fe = 0 through the data's chamber forces in increasing order,
then, per chamber force, a warm-started path in Fe through the data's tip loads;
:func:`rodsim.solve_paths`), so that the calibrated rod is exactly the one ``softreach sweep``
solves with the calibrated config. The fitted parameters (:data:`PARAMETERS`) are effective
section values (``[robot.stiffness]``), the length, and a gain on the chamber moment arm.

Least squares in the logarithms of the parameters (positive, scale-free): Levenberg-Marquardt
on the tip residuals (model - data) [m], with the exact Jacobian: each case's tip
sensitivities at the states the sweep found (:meth:`pipelines.calibrate.model.TipModel.
exact_jacobian`; central differences of sweeps where a state has none). Each step lies in the
span of the Jacobian's significant singular directions, so parameters the data cannot see are
never moved (no arbitrary values).

Uncertainty: the covariance ``s^2 (J^T J)^-1`` of the log-parameters from the Jacobian and the
residual variance ``s^2 = |r|^2 / (n - rank)`` gives the correlations and the Wald intervals
``value * exp(+-t se)`` (Student's t, ``n - rank`` degrees of freedom). The reported 95 %
intervals are the profile-likelihood ones: where the sum of squares, minimised over the other
parameters, rises by ``t^2 s^2`` (each side starts at the Wald bound, which it equals for a
model linear in the parameters; the stretch ``P L / EA`` nearly is). They differ where the
model is not: the shear stiffness of a robot 1.5 times as stiff in shear as the default,
under 0.1 mm noise on the study's grid, is bounded well from below and loosely, sometimes not
at all, from above; its Wald interval covered the truth in 12 of 20 seeds, the profile one in
20 (``benchmarks/calibrate_speed.py --shear 1.5``). Both assume independent,
equal errors of every tip value; for a polynomial (the study) the residual is the model's
misfit, not noise, and the intervals say how well the data pin the parameters down.

Identifiability (reported, never silently papered over):

- a parameter whose column of the column-scaled Jacobian is below :data:`UNSEEN_RTOL` of the
  largest does not affect the tips (e.g. the torsion of a planar robot);
- a direction whose singular value is below :data:`RANK_RTOL` of the largest cannot be seen
  (e.g. the bending stiffness against the actuation gain from tips at one load: only their
  ratio counts); parameters with a component above :data:`ENTANGLED` on it are not separated;
- both stay at their start values along what the data do not see, and get no interval;
- a parameter the fit drives to where the tips stop depending on it (e.g. a shear stiffness
  growing without bound) ran off: the data bound it on one side only; its value stands for
  "beyond any bound" and its interval is one-sided;
- a determined parameter whose 95 % interval spans more than a factor :data:`WEAK_FACTOR`
  either way is weakly determined; pairs correlated beyond :data:`CORRELATED` are named.

The two thresholds lie above the Jacobian's error (~4e-6 of the largest column for the
``pyelastica`` law, whose tangent is a forward difference, round-off for ``linear``) and far
below any direction a real data set determines (>= 1e-2 on the study's grid).

Public API (stable)
-------------------
``calibrate(data, config, names, *, laws=None) -> Calibration`` here; the parameters, laws
and checks in :mod:`pipelines.calibrate.parameters`, the model in
:mod:`pipelines.calibrate.model`, the fit in :mod:`pipelines.calibrate.least_squares`, the
intervals in :mod:`pipelines.calibrate.profiles`, what the data tell in
:mod:`pipelines.calibrate.identifiability`, the result in :mod:`pipelines.calibrate.result`;
the files' content in :mod:`pipelines.calibrate.files`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy import stats

from pipelines.calibrate.data import TipData
from pipelines.calibrate.identifiability import identifiability, runaway
from pipelines.calibrate.least_squares import LeastSquaresFit, least_squares
from pipelines.calibrate.model import TipModel
from pipelines.calibrate.parameters import (
    DEFAULT_PARAMETERS,
    calibrated_overlay,
    check_calibration,
)
from pipelines.calibrate.profiles import profile_bounds
from pipelines.calibrate.result import LEVEL, Calibration, rms, warnings_of
from pipelines.config import Config, overlay, parse_config
from pipelines.errors import Interrupted
from pipelines.execution.executor import graceful_interrupts
from pipelines.execution.progress import ProgressLine

if TYPE_CHECKING:
    from pipelines.files.records import RecordFolder

#: A residual standard deviation below this [m] is the solver's own noise (exact data, e.g. a
#: rod's own output): intervals are then the Wald ones (no profile at that scale).
EXACT_SIGMA = 1e-8
#: Record numbers of one law's finished parts: ``law * SLOTS`` its fit, ``+ 1 + k`` the profile
#: of parameter k.
SLOTS = 1000


def _kept_fit(kept: RecordFolder | None, slot: int) -> tuple[LeastSquaresFit, int] | None:
    """The Levenberg-Marquardt fit kept in record ``slot``, and the sweeps it took."""
    arrays = kept.load(slot) if kept else None
    if arrays is None:
        return None
    values = {f.name: arrays[f.name] for f in dataclasses.fields(LeastSquaresFit)}
    fit = LeastSquaresFit(**{k: v.item() if v.ndim == 0 else v for k, v in values.items()})
    return fit, int(arrays["evaluations"])


def _keep_fit(kept: RecordFolder | None, slot: int, fit: LeastSquaresFit, evaluations: int):
    if kept:
        arrays = {f.name: np.asarray(getattr(fit, f.name)) for f in dataclasses.fields(fit)}
        kept.save(slot, arrays | {"evaluations": np.array(evaluations)})


def _profile(
    kept: RecordFolder | None, slot: int, model: TipModel, bounds: Callable[[], tuple]
) -> tuple:
    """The profile bounds ``(lower, upper)`` of one parameter (None: unbounded on that side)
    from record ``slot``, or computed by ``bounds()`` and kept there."""
    arrays = kept.load(slot) if kept else None
    if arrays is not None:
        model.evaluations += int(arrays["evaluations"])
        return tuple(None if math.isnan(b) else float(b) for b in arrays["bounds"])
    before = model.evaluations
    lower, upper = bounds()
    if kept:
        kept.save(slot, {
            "bounds": np.array([math.nan if b is None else b for b in (lower, upper)]),
            "evaluations": np.array(model.evaluations - before),
        })
    return lower, upper


def _fit_law(
    data: TipData,
    config: Config,
    names: Sequence[str],
    law: tuple[str, str],
    *,
    kept: RecordFolder | None,
    slot: int,
    line: ProgressLine,
) -> tuple[Calibration, int]:
    law_config = parse_config(
        overlay(json.loads(config.to_json()), {"robot": {"constitutive": law[0],
                                                          "actuation": law[1]}})
    )
    phase = ["fit"]
    model = TipModel(law_config, data, names, progress=lambda sweeps: line.update(
        sweeps, f"{law[0]}/{law[1]} law, {phase[0]}: sweep {sweeps} of the model"))
    stored = _kept_fit(kept, slot)
    if stored is None:
        fit = least_squares(model, law)
        _keep_fit(kept, slot, fit, model.evaluations)
    else:
        fit, model.evaluations = stored
    info = identifiability(fit.jacobian, names)
    ran_off = runaway(fit.theta, info["directions"])
    n = len(fit.residual)
    dof = n - info["rank"]
    cost = float(fit.residual @ fit.residual)
    sigma = math.sqrt(cost / dof) if dof > 0 else math.nan
    t = float(stats.t.ppf(0.5 + LEVEL / 2.0, dof)) if dof > 0 else math.nan
    determined = info["determined"]
    covariance = sigma**2 * info["inverse"]
    covariance[~determined, :] = np.nan
    covariance[:, ~determined] = np.nan
    values = model.values(fit.theta)
    profile = {}
    for k, name in enumerate(names):
        if not (determined[k] or k in ran_off):
            continue
        wald = t * math.sqrt(covariance[k, k]) if determined[k] else 1.0
        if not sigma > EXACT_SIGMA:  # exact data: the residual is the solver's noise
            spread = math.exp(wald) if determined[k] else math.inf
            profile[name] = (values[name] / spread, values[name] * spread)
            continue
        back = -1.0 if fit.theta[k] > 0.0 else 1.0  # the side of the start
        bounds = functools.partial(
            profile_bounds, model, law, fit.theta, cost, fit.jacobian,
            np.nan_to_num(covariance), k, threshold=(t * sigma) ** 2, wald=wald, clean=fit.clean,
            sides=(-1.0, 1.0) if determined[k] else (back,),
        )
        phase[0] = f"profile of {name}"
        lower, upper = _profile(kept, slot + 1 + k, model, bounds)
        profile[name] = (
            0.0 if lower is None else values[name] * math.exp(lower),
            math.inf if upper is None else values[name] * math.exp(upper),
        )
    calibrated = calibrated_overlay(law_config, law, values, names)
    result = Calibration(
        names=tuple(names),
        start={name: model.start[name] for name in names},
        values=values,
        log_covariance=covariance,
        determined=tuple(bool(d) for d in determined),
        t_quantile=t,
        singular_values=info["singular"],
        not_separated=tuple(
            d for d, v in zip(info["not_separated"], info["directions"], strict=True)
            if not any(abs(v[k]) == np.abs(v).max() for k in ran_off)
        ),
        collinearity_index=info["gamma"],
        data=data,
        quantities=np.repeat(np.array(model.quantities), data.points),
        model=fit.residual + model.observed,
        residual=fit.residual,
        start_residual=fit.start_residual,
        sigma=sigma,
        dof=dof,
        law=law,
        config=parse_config(overlay(json.loads(config.to_json()), calibrated)),
        overlay=calibrated,
        iterations=fit.iterations,
        evaluations=model.evaluations,
        wall_time=0.0,
        converged=fit.converged,
        message=fit.message,
        warnings=(),
        ran_off=tuple(names[k] for k in ran_off),
        profile=profile,
    )
    return dataclasses.replace(result, warnings=warnings_of(result)), model.evaluations


def calibrate(
    data: TipData,
    config: Config,
    names: Sequence[str] = DEFAULT_PARAMETERS,
    *,
    laws: Sequence[tuple[str, str]] | None = None,
    kept: RecordFolder | None = None,
) -> Calibration:
    """Fit the parameters ``names`` of the config's rod to ``data``.

    Parameters
    ----------
    data : TipData
        Observed tips (:func:`pipelines.calibrate.data.read_tip_data`).
    config : Config
        The rod to start from (and everything not fitted: laws, elements, solver, loads).
    names : sequence of str
        Parameters of :data:`PARAMETERS` to fit.
    laws : sequence of (constitutive, actuation), optional
        Fit each of these laws instead of the config's, and keep the one with the smallest
        residual (all are listed in :attr:`Calibration.laws`).
    kept : RecordFolder, optional
        Where each law's fit and each parameter's profile are kept as they finish (and found
        again: a calibration stopped part-way resumes there, with the same result).

    Returns
    -------
    Calibration

    Raises
    ------
    UserError
        See :func:`check_calibration`; or the rod does not converge at the start parameters.
    pipelines.errors.Interrupted
        Ctrl-C or SIGTERM (between two sweeps of the model): what is kept is said.

    Examples
    --------
    >>> from pipelines.calibrate.data import TipData
    >>> from pipelines.calibrate.parameters import start_values
    >>> from pipelines.config import parse_config
    >>> from pipelines.sweep.solve import run_sweep
    >>> grid = {"Fe": {"values": [0.0, 2.0, 4.0]}, "Fc": {"values": [0.0, 5.0]}}
    >>> config = parse_config({"sweep": grid})
    >>> start = start_values(config)
    >>> stiffness = {k: start[k] for k in ("axial", "shear", "torsion")} | {"bending": 0.02}
    >>> truth = parse_config({"robot": {"stiffness": stiffness}, "sweep": grid})
    >>> ws = run_sweep(truth, show_progress=False).stack(case=("Fe", "Fc"))
    >>> data = TipData(ws.Fe.values, ws.Fc.values, {"ux": ws.ux.values, "uz": ws.uz.values},
    ...                "demo", "workspace")
    >>> result = calibrate(data, config, ["bending"])
    >>> round(result.values["bending"], 6), result.warnings
    (0.02, ())
    """
    check_calibration(config, data, names)
    start = time.perf_counter()
    candidates = []
    evaluations = 0
    try:
        with graceful_interrupts(), ProgressLine("calibrate") as line:
            for number, law in enumerate(laws or [(config.robot.constitutive,
                                                   config.robot.actuation)]):
                result, count = _fit_law(data, config, names, law, kept=kept,
                                         slot=number * SLOTS, line=line)
                candidates.append(result)
                evaluations += count
    except KeyboardInterrupt:
        raise Interrupted(
            f"the calibration's finished fits and profiles are kept in {kept.folder}; the same "
            "command resumes from them" if kept else "nothing was kept (an in-memory calibration)"
        ) from None
    candidates.sort(key=lambda c: float(c.residual @ c.residual))
    best = candidates[0]
    table = tuple(
        {
            "constitutive": c.law[0],
            "actuation": c.law[1],
            "rms": rms(c.residual),
            "max_abs": float(np.abs(c.residual).max()),
            "tip_distance_rms": rms(c.tip_distance()),
            "tip_distance_max": float(c.tip_distance().max()),
            "parameters": dict(c.values),
            "converged": c.converged,
        }
        for c in candidates
    ) if laws else ()
    return dataclasses.replace(
        best, evaluations=evaluations, wall_time=time.perf_counter() - start, laws=table
    )
