"""Which polynomial orders a sweep grid determines, checked before any solve."""

from __future__ import annotations

from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.fit.surrogate import n_terms


def check_fit_order(
    config: Config, order: int | str | None = None, key: str = "fit.order"
) -> None:
    """UserError under ``key`` when the sweep grid cannot determine a fit of ``order``
    (default ``[fit] order``): on an ``nFe x nFc`` grid a full polynomial of total order k
    is determined only if k < nFe and k < nFc (then its (k+1)(k+2)/2 terms are at most the
    cases); ``"auto"`` needs order 1 and a case more, for its cross-validation.

    Not part of the config's own validation (a config only swept or validated may have a
    grid too small to fit): ``softreach run``, ``config check`` and ``inverse`` call it before
    any solve.

    Examples
    --------
    >>> from pipelines.config import parse_config
    >>> small = parse_config({"sweep": {"Fe": {"values": [0.0, 1.0]}, "Fc": {"values": [0.0]}}})
    >>> check_fit_order(small)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: fit.order = 3: an order the grid determines: order 3 needs ...
    """
    order = config.fit.order if order is None else order
    first, second = config.fit_inputs()
    axes = config.sweep.axes()
    n_fe, n_fc = axes[first].count(), axes[second].count()
    grid = f"the sweep grid has {n_fe} {first} x {n_fc} {second} values"
    k = 1 if order == "auto" else int(order)
    if min(n_fe, n_fc) <= k:
        what = "auto (its lowest order, 1)" if order == "auto" else f"order {k}"
        raise UserError(
            key,
            order,
            f"an order the grid determines: {what} needs at least {k + 1} values of each of "
            f"{first} and {second} ({n_terms(k)} terms); {grid}",
        )
    if order == "auto" and n_fe * n_fc <= n_terms(1):
        raise UserError(key, order, f"at least {n_terms(1) + 1} cases for auto; {grid}")
