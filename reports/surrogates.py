"""The polynomials of ``fit.json``, checked and rebuilt: the fit's own and the study's.

The one module of reports that uses ``pipelines``: the polynomials are evaluated by
:class:`pipelines.fit.surrogate.PolynomialSurrogate` (the project's one evaluator), rebuilt with
:func:`pipelines.fit.surrogate.surrogate_from_fit`; everything else of reports reaches them
through here.
"""

from __future__ import annotations

import math
from typing import Any

from pipelines.fit.surrogate import (
    PolynomialSurrogate,
    n_terms,
    surrogate_from_fit,
    term_names,
)
from reports.errors import ReportError

STUDY_OUTPUTS = {"x": 1, "z": 2}
"""The study's polynomials in the ``study`` block of ``fit.json``, with their table number."""

def _finite(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)


def fit_surrogates(fit: dict[str, Any]) -> dict[str, PolynomialSurrogate]:
    """Check the polynomials of a ``fit.json`` dict and rebuild them.

    Parameters
    ----------
    fit : dict
        ``fit.json`` content with an ``outputs`` object.

    Returns
    -------
    dict of str to PolynomialSurrogate
        One per output; each evaluates in the output's units at ``Fe, Fc`` in newtons.

    Raises
    ------
    ReportError
        If the scaling is not finite centres with positive half ranges [N], or an output's
        ``terms`` are not ``term_names(order)`` or its ``coefficients`` not one finite number
        per term.

    Examples
    --------
    >>> fit = {"scaling": {"Fe": {"center": 3.0, "half_range": 3.0},
    ...                    "Fc": {"center": 5.0, "half_range": 5.0}},
    ...        "outputs": {"ux": {"order": 1, "terms": ["1", "Fe", "Fc"],
    ...                           "coefficients": [1e-3, 0.0, 2e-3]}}}
    >>> round(float(fit_surrogates(fit)["ux"](0.0, 2.0)), 12)   # 1e-3 m + 2e-3 m/N * 2 N
    0.005
    >>> fit["outputs"]["ux"]["terms"] = ["1", "Fe", "P"]
    >>> fit_surrogates(fit)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reports.errors.ReportError: fit.json outputs.ux.terms = ['1', 'Fe', 'P']: the terms of ...
    """
    scaling = fit.get("scaling")
    for name in ("Fe", "Fc"):
        entry = scaling.get(name) if isinstance(scaling, dict) else None
        ok = (
            isinstance(entry, dict)
            and _finite(entry.get("center"))
            and _finite(entry.get("half_range"))
            and entry["half_range"] > 0
        )
        if not ok:
            raise ReportError(
                f"fit.json scaling.{name}", entry, "finite center and positive half_range in N"
            )
    surrogates = {}
    for name, out in fit["outputs"].items():
        key = f"fit.json outputs.{name}"
        order = out.get("order") if isinstance(out, dict) else None
        if isinstance(order, bool) or not isinstance(order, int) or order < 0:
            raise ReportError(f"{key}.order", order, "a non-negative integer")
        if out.get("terms") != term_names(order):
            raise ReportError(
                f"{key}.terms",
                out.get("terms"),
                f"the terms of order {order} in Eq. (14) order: {term_names(order)}",
            )
        coefs = out.get("coefficients")
        if not (
            isinstance(coefs, list)
            and len(coefs) == n_terms(order)
            and all(_finite(c) for c in coefs)
        ):
            raise ReportError(
                f"{key}.coefficients", coefs, f"{n_terms(order)} finite numbers (one per term)"
            )
        surrogates[name] = surrogate_from_fit(fit, name)
    return surrogates


def _interval_scaling(block: dict[str, Any]) -> dict[str, Any]:
    """The ``scaling`` entry of a fit.json dict equivalent to the block's ``interval``."""
    interval = block.get("interval")
    scaling: dict[str, Any] = {}
    for name in ("Fe", "Fc"):
        bounds = interval.get(name) if isinstance(interval, dict) else None
        ok = (
            isinstance(bounds, list)
            and len(bounds) == 2
            and all(_finite(b) for b in bounds)
            and bounds[1] > bounds[0]
        )
        if not ok:
            raise ReportError(f"fit.json study.interval.{name}", bounds, "[low, high] in N")
        scaling[name] = {
            "center": 0.5 * (bounds[0] + bounds[1]),
            "half_range": 0.5 * (bounds[1] - bounds[0]),
        }
    return scaling


def study_surrogates(
    fit: dict[str, Any],
) -> tuple[dict[str, PolynomialSurrogate], dict[str, PolynomialSurrogate]]:
    """Rebuild the polynomials of the ``study`` block of a ``fit.json`` dict.

    Parameters
    ----------
    fit : dict
        ``fit.json`` content; without a ``study`` block nothing is rebuilt.

    Returns
    -------
    study, ours : dict of str to PolynomialSurrogate
        The study's Tables 1-2 (``"x"``, ``"z"``) and our own cubic of the same cases (an
        output is left out of ``ours`` when the block has none); both evaluate in metres at
        ``Fe, Fc`` in newtons.

    Raises
    ------
    ReportError
        If the block's ``interval`` is not two increasing finite bounds per force, or an
        output's coefficients are not 10 finite numbers (a cubic in Eq. (14) order).

    Examples
    --------
    >>> table_1 = [0.00053, -0.001239, 0.00431, 0.0005059, -0.0008825,
    ...            -1.349e-5, -5.366e-5, 6.66e-5, 4.519e-6, -5.082e-7]
    >>> block = {"interval": {"Fe": [0.0, 6.0], "Fc": [0.0, 10.0]},
    ...          "outputs": {"x": {"coefficients": table_1, "ours": None},
    ...                      "z": {"coefficients": [0.0] * 10, "ours": None}}}
    >>> study, ours = study_surrogates({"study": block})
    >>> round(float(study["x"](0.0, 1.0)), 10), sorted(ours)   # c0 + c2 + c5 + c9 [m]
    (0.0048260018, [])
    """
    block = fit.get("study")
    if block is None:
        return {}, {}
    if not isinstance(block, dict) or not isinstance(block.get("outputs"), dict):
        raise ReportError("fit.json study", str(block)[:60], "the study block of CONTRACTS.md")
    scaling = _interval_scaling(block)
    study: dict[str, PolynomialSurrogate] = {}
    ours: dict[str, PolynomialSurrogate] = {}
    for name in STUDY_OUTPUTS:
        out = block["outputs"].get(name)
        if not isinstance(out, dict):
            raise ReportError(f"fit.json study.outputs.{name}", out, "an object (CONTRACTS.md)")
        own = out.get("ours")
        for target, key, coefs in (
            (study, f"study.outputs.{name}.coefficients", out.get("coefficients")),
            (
                ours,
                f"study.outputs.{name}.ours.coefficients",
                own.get("coefficients") if isinstance(own, dict) else None,
            ),
        ):
            if coefs is None and target is ours:
                continue
            if not (
                isinstance(coefs, list)
                and len(coefs) == n_terms(3)
                and all(_finite(c) for c in coefs)
            ):
                raise ReportError(f"fit.json {key}", coefs, "10 finite numbers (a cubic)")
            fake = {"scaling": scaling, "outputs": {name: {"order": 3, "coefficients": coefs}}}
            target[name] = surrogate_from_fit(fake, name)
    return study, ours

