"""Jinja2 rendering of the report page, with autoescaping on and number filters.

Every user string (config values, titles, FEM failure reasons) reaches the page through
autoescaping; the only markup produced in Python is :func:`sci`, built from a float.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from jinja2 import Environment, FileSystemLoader, StrictUndefined
from markupsafe import Markup

TEMPLATES = Path(__file__).parent / "templates"
MISSING = "—"
"""Shown in place of a number that is absent or not finite."""


def _finite(value: object) -> float | None:
    """``value`` as a finite float, or None."""
    if value is None or isinstance(value, bool):
        return None
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def num(value: object, digits: int = 4) -> str:
    """Format a number with ``digits`` significant digits.

    Parameters
    ----------
    value : object
        A number, or None / NaN.
    digits : int, optional
        Significant digits.

    Returns
    -------
    str
        The formatted number, or an em dash when missing.

    Examples
    --------
    >>> num(0.000123456)
    '0.0001235'
    >>> num(float("nan"))
    '—'
    """
    number = _finite(value)
    return MISSING if number is None else f"{number:.{digits}g}"


def mm(value: object, digits: int = 4) -> str:
    """Format a length given in metres as millimetres (no unit appended).

    Parameters
    ----------
    value : object
        A length in metres, or None / NaN.
    digits : int, optional
        Significant digits.

    Returns
    -------
    str
        The length in millimetres.

    Examples
    --------
    >>> mm(0.0125)
    '12.5'
    """
    number = _finite(value)
    return MISSING if number is None else num(number * 1e3, digits)


def sci(value: object, digits: int = 4) -> Markup:
    """Format a number like the study's tables: plain when moderate, else ``m·10^e``.

    Parameters
    ----------
    value : object
        A number, or None / NaN (shown as an em dash).
    digits : int, optional
        Significant digits, of the plain number or of the mantissa.

    Returns
    -------
    markupsafe.Markup
        HTML built only from the formatted float.

    Examples
    --------
    >>> str(sci(-5.082e-7))
    '−5.082·10<sup>−7</sup>'
    >>> str(sci(0.00431))
    '0.00431'
    """
    number = _finite(value)
    if number is None:
        return Markup(MISSING)
    if number == 0 or 1e-4 <= abs(number) < 1e4:
        return Markup(f"{number:.{digits}g}".replace("-", "−"))
    mantissa, exponent = f"{number:.{digits - 1}e}".split("e")
    mantissa = mantissa.rstrip("0").rstrip(".").replace("-", "−")
    return Markup(f"{mantissa}·10<sup>{int(exponent)}</sup>".replace("-", "−"))


def term_label(term: str) -> str:
    """Readable monomial of Eq. (14): ``Fe^2*Fc`` becomes ``Fe²·Fc``.

    Parameters
    ----------
    term : str
        A term name of ``fit.json`` (``1``, ``Fe``, ``Fe^2*Fc``, ...).

    Returns
    -------
    str

    Examples
    --------
    >>> term_label("Fe^2*Fc"), term_label("1")
    ('Fe²·Fc', '1')
    """
    superscripts = str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹")
    parts = []
    for factor in term.split("*"):
        base, _, power = factor.partition("^")
        parts.append(base.strip() + power.strip().translate(superscripts))
    return "·".join(parts)


def environment() -> Environment:
    """The Jinja2 environment of the report: autoescape on, strict undefined variables.

    Returns
    -------
    jinja2.Environment
        Environment loading from ``reports/templates``.
    """
    env = Environment(
        loader=FileSystemLoader(TEMPLATES),
        autoescape=True,
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters.update(num=num, mm=mm, sci=sci, term=term_label)
    return env


def render_page(context: dict[str, Any]) -> str:
    """Render ``index.html`` with ``context``.

    Parameters
    ----------
    context : dict
        Template variables (see :func:`reports.build.page_context`).

    Returns
    -------
    str
        The page's HTML.
    """
    return environment().get_template("index.html").render(**context)
