"""The memory a sweep's results take, and the budget they must fit (checked before any solve).

``[execution] memory_budget`` [bytes] bounds the results; without it, :data:`RAM_FRACTION` of
the machine's RAM. The estimate is computed from the axes' counts, without building the grid.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

from pipelines.errors import UserError

#: Fraction of the machine's RAM that the sweep's results may take when
#: ``[execution] memory_budget`` is not given.
RAM_FRACTION = 0.25
#: float64 values stored per case besides the centreline (tip, status, residual, stability...).
PER_CASE_VALUES = 20


def results_bytes(cases: int, elements: int, *, centerline: bool = True) -> int:
    """Estimated size in bytes of the sweep's results: per case the centreline (elements + 1
    nodes x 3 float64; without ``centerline`` the tip alone, 3) and :data:`PER_CASE_VALUES`
    other float64 values.

    Examples
    --------
    >>> results_bytes(273, 50), results_bytes(273, 50, centerline=False)
    (377832, 50232)
    """
    nodes = elements + 1 if centerline else 1
    return cases * (nodes * 3 * 8 + PER_CASE_VALUES * 8)


def default_memory_budget() -> float:
    """:data:`RAM_FRACTION` of the machine's physical memory in bytes (16 GB if unknown)."""
    try:
        ram = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        ram = 0
    return RAM_FRACTION * (ram if ram > 0 else 64e9)


def memory_limit(budget: float | None) -> tuple[float, str]:
    """The memory a command's results may take, bytes, and where that limit comes from:
    ``[execution] memory_budget`` when given, else :func:`default_memory_budget`.

    Examples
    --------
    >>> memory_limit(1e9)
    (1000000000.0, '[execution] memory_budget')
    """
    if budget is not None:
        return float(budget), "[execution] memory_budget"
    return default_memory_budget(), (
        f"{RAM_FRACTION:g} of this machine's RAM; set [execution] memory_budget"
    )


def check_results_size(
    counts: Sequence[int], elements: int, budget: float | None, *, centerline: bool = True
) -> None:
    """UserError naming the sweep grid when its results would exceed the memory budget.

    Parameters
    ----------
    counts : sequence of int
        Number of values of each swept axis.
    elements : int
        Elements of the whole rod.
    budget : float or None
        ``[execution] memory_budget`` [bytes]; None: :func:`default_memory_budget`.
    centerline : bool
        ``[sweep] centerline``: whether every case's centreline is kept.

    Examples
    --------
    >>> check_results_size([13, 21], 50, budget=1e6)
    >>> check_results_size([1001, 1001], 50, budget=1e6)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: sweep = '1001 x 1001 = 1.002e+06 cases': results within ...
    """
    cases = math.prod(counts)
    estimate = results_bytes(cases, elements, centerline=centerline)
    limit, source = memory_limit(budget)
    if estimate > limit:
        raise UserError(
            "sweep",
            f"{' x '.join(map(str, counts))} = {cases:.4g} cases",
            f"results within the memory budget: about {estimate / 1e9:.3g} GB estimated "
            f"> {limit / 1e9:.3g} GB ({source})"
            + ("; [sweep] centerline = false keeps the tips alone" if centerline else ""),
        )
