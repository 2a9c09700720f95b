"""``fit.json``'s polynomials checked as a file: the scaling, each output's terms and
coefficients, the study's interval and cubics (schema in docs/CONTRACTS.md).

The report evaluates no polynomial (the fit stage writes them evaluated, ``surrogates.nc``,
checked by :mod:`reports.surrogates`), but it prints fit.json's coefficients beside their terms
and draws the study's interval, so it checks here that they are what the schema promises.
"""

from __future__ import annotations

import math
from typing import Any

from reports.errors import ReportError
from reports.files import FIT

STUDY_OUTPUTS = {"x": 1, "z": 2}
"""The study's polynomials in the ``study`` block of ``fit.json``, with their table number."""

STUDY_TERMS = 10
"""Coefficients of the study's cubics (Eq. (14) to order 3)."""


def _finite(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)


def term_powers(term: object, inputs: tuple[str, str]) -> tuple[int, int] | None:
    """The powers of the two inputs in a term of ``fit.json`` (``"1"``, ``"Fe"``,
    ``"Fe^2*Fc"``: each input at most once, ``^k`` for a power above 1), None when ``term`` is
    not such a product.

    Examples
    --------
    >>> term_powers("Fe^2*Fc", ("Fe", "Fc")), term_powers("1", ("Fe", "Fc"))
    ((2, 1), (0, 0))
    >>> term_powers("Fe^2*P", ("Fe", "Fc")) is None, term_powers("Fc^1", ("Fe", "Fc")) is None
    (True, True)
    """
    if term == "1":
        return 0, 0
    if not isinstance(term, str):
        return None
    powers = [0, 0]
    for factor in term.split("*"):
        name, caret, power = factor.partition("^")
        if name not in inputs or powers[inputs.index(name)]:
            return None
        if caret and not (power.isdigit() and int(power) > 1):
            return None
        powers[inputs.index(name)] = int(power) if caret else 1
    return powers[0], powers[1]


def _inputs(fit: dict[str, Any]) -> tuple[str, str]:
    """The two inputs the fit names (Fe, Fc when it names none)."""
    inputs = fit.get("inputs", ["Fe", "Fc"])
    if not (
        isinstance(inputs, list)
        and len(inputs) == 2
        and all(isinstance(n, str) for n in inputs)
        and inputs[0] != inputs[1]
    ):
        raise ReportError(f"{FIT} inputs", inputs, "the names of two inputs")
    return inputs[0], inputs[1]


def _check_scaling(fit: dict[str, Any], inputs: tuple[str, str]) -> None:
    """Each input's scaling: a finite centre and a positive half range [N]."""
    scaling = fit.get("scaling")
    for name in inputs:
        entry = scaling.get(name) if isinstance(scaling, dict) else None
        ok = (
            isinstance(entry, dict)
            and _finite(entry.get("center"))
            and _finite(entry.get("half_range"))
            and entry["half_range"] > 0
        )
        if not ok:
            raise ReportError(
                f"{FIT} scaling.{name}", entry, "finite center and positive half_range in N"
            )


def _check_output(name: str, out: object, inputs: tuple[str, str]) -> None:
    """An output's order, its terms (every monomial in the inputs up to the order, once) and
    its coefficients (one finite number per term)."""
    key = f"{FIT} outputs.{name}"
    if not isinstance(out, dict):
        raise ReportError(key, out, "an object (CONTRACTS.md)")
    order = out.get("order")
    if isinstance(order, bool) or not isinstance(order, int) or order < 0:
        raise ReportError(f"{key}.order", order, "a non-negative integer")
    terms = out.get("terms")
    powers = [term_powers(t, inputs) for t in terms] if isinstance(terms, list) else [None]
    found = [p for p in powers if p is not None]
    # distinct monomials of degree <= order, as many as there are: each of them once
    complete = (
        len(found) == len(powers) == len(set(found)) == (order + 1) * (order + 2) // 2
        and all(i + j <= order for i, j in found)
    )
    if not complete:
        raise ReportError(
            f"{key}.terms",
            terms,
            f"every product of powers of {' and '.join(inputs)} up to order {order}, once "
            "(Eq. (14))",
        )
    coefs = out.get("coefficients")
    if not (
        isinstance(coefs, list) and len(coefs) == len(terms) and all(_finite(c) for c in coefs)
    ):
        raise ReportError(
            f"{key}.coefficients", coefs, f"{len(terms)} finite numbers (one per term)"
        )


def _check_interval(block: dict[str, Any]) -> None:
    """The study's interval: two increasing finite bounds per force [N]."""
    interval = block.get("interval")
    for name in ("Fe", "Fc"):
        bounds = interval.get(name) if isinstance(interval, dict) else None
        ok = (
            isinstance(bounds, list)
            and len(bounds) == 2
            and all(_finite(b) for b in bounds)
            and bounds[1] > bounds[0]
        )
        if not ok:
            raise ReportError(f"{FIT} study.interval.{name}", bounds, "[low, high] in N")


def _check_cubic(key: str, coefs: object) -> None:
    """A cubic's coefficients: :data:`STUDY_TERMS` finite numbers."""
    if not (
        isinstance(coefs, list) and len(coefs) == STUDY_TERMS and all(_finite(c) for c in coefs)
    ):
        raise ReportError(f"{FIT} {key}", coefs, f"{STUDY_TERMS} finite numbers (a cubic)")


def check_study_block(block: object) -> None:
    """Check the ``study`` block of a ``fit.json`` dict (nothing when it is None).

    Parameters
    ----------
    block : dict or None
        ``fit.json``'s ``study`` block: the study's Tables 1-2 (``x``, ``z``), each with our
        own cubic of the same cases (``ours``, or None).

    Raises
    ------
    ReportError
        If it is no object with ``outputs``, its ``interval`` is not two increasing finite
        bounds per force, or a table's (or our cubic's) coefficients are not 10 finite numbers.

    Examples
    --------
    >>> block = {"interval": {"Fe": [0.0, 6.0], "Fc": [0.0, 10.0]},
    ...          "outputs": {"x": {"coefficients": [0.0] * 10, "ours": None},
    ...                      "z": {"coefficients": [0.0] * 9, "ours": None}}}
    >>> check_study_block(block)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reports.errors.ReportError: fit.json study.outputs.z.coefficients = [0.0, ...
    """
    if block is None:
        return
    if not isinstance(block, dict) or not isinstance(block.get("outputs"), dict):
        raise ReportError(f"{FIT} study", str(block)[:60], "the study block of CONTRACTS.md")
    _check_interval(block)
    for name in STUDY_OUTPUTS:
        out = block["outputs"].get(name)
        if not isinstance(out, dict):
            raise ReportError(f"{FIT} study.outputs.{name}", out, "an object (CONTRACTS.md)")
        _check_cubic(f"study.outputs.{name}.coefficients", out.get("coefficients"))
        own = out.get("ours")
        if own is not None:
            coefs = own.get("coefficients") if isinstance(own, dict) else own
            _check_cubic(f"study.outputs.{name}.ours.coefficients", coefs)


def check_fit(fit: dict[str, Any]) -> None:
    """Check the polynomials of a ``fit.json`` dict.

    Parameters
    ----------
    fit : dict
        ``fit.json`` content with an ``outputs`` object.

    Raises
    ------
    ReportError
        If the inputs are not two names, their scaling not finite centres with positive half
        ranges [N], an output's ``terms`` not every product of powers of the inputs up to its
        ``order`` once, its ``coefficients`` not one finite number per term, or the ``study``
        block not as :func:`check_study_block` asks.

    Examples
    --------
    >>> fit = {"scaling": {"Fe": {"center": 3.0, "half_range": 3.0},
    ...                    "Fc": {"center": 5.0, "half_range": 5.0}},
    ...        "outputs": {"ux": {"order": 1, "terms": ["1", "Fe", "Fc"],
    ...                           "coefficients": [1e-3, 0.0, 2e-3]}}}
    >>> check_fit(fit)
    >>> fit["outputs"]["ux"]["terms"] = ["1", "Fe", "P"]
    >>> check_fit(fit)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reports.errors.ReportError: fit.json outputs.ux.terms = ['1', 'Fe', 'P']: every product ...
    """
    inputs = _inputs(fit)
    _check_scaling(fit, inputs)
    for name, out in fit["outputs"].items():
        _check_output(name, out, inputs)
    check_study_block(fit.get("study"))
