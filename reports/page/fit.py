"""The fit section: each polynomial's summary, coefficient table and checks (with its RMSE
recomputed from ``workspace.nc`` and ``surrogates.nc``), and why it has its order."""

from __future__ import annotations

from typing import Any

import numpy as np

from reports.data import RunData, config_section, finite_or_none
from reports.files import COEFFICIENTS
from reports.grids import converged_grid, output_on_grid, surrogate_on_grid
from reports.html import _finite as _number
from reports.html import mm, term_label
from reports.page.provenance import flatten


def section(data: RunData) -> dict[str, Any] | None:
    """Fit summaries, coefficient tables and a recomputed RMSE for each output.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict or None
        ``source``, ``inputs``, ``scaling``, ``outputs`` (one row per fitted output, see
        :func:`_output`), ``cases``, ``extra`` (keys of fit.json the page has no place for,
        flattened) and ``csv`` (``coefficients.csv`` exists); None without a fit.
    """
    if data.fit is None:
        return None
    ok = converged_grid(data)
    outputs = [_output(data, name, out, ok) for name, out in data.fit["outputs"].items()]
    scaling = [
        {"name": k, "center": v.get("center"), "half_range": v.get("half_range")}
        for k, v in (data.fit.get("scaling") or {}).items()
        if isinstance(v, dict)
    ]
    cases = data.fit.get("cases") if isinstance(data.fit.get("cases"), dict) else {}
    known = {"softreach_version", "source", "inputs", "scaling", "outputs", "cases", "study"}
    extra = {k: v for k, v in data.fit.items() if k not in known}
    return {
        "source": data.fit.get("source", ""),
        "inputs": data.fit.get("inputs", []),
        "scaling": scaling,
        "outputs": outputs,
        "cases": [{"name": k, "value": v} for k, v in cases.items()],
        "extra": flatten(extra) if extra else [],
        "csv": (data.run_dir / COEFFICIENTS).is_file(),
    }


def _output(data: RunData, name: str, out: dict[str, Any], ok: np.ndarray) -> dict[str, Any]:
    """The row of fitted output ``name`` (its ``fit.json`` entry ``out``): summary, the RMSE
    recomputed on the converged cases ``ok`` (None without ``surrogates.nc``) and whether it
    agrees, coefficients in rows of five, CV table, checks and the reason for its order."""
    recomputed = None
    if name in data.workspace and data.surrogates is not None:
        err = surrogate_on_grid(data, name) - output_on_grid(data, name)
        err = err[ok & np.isfinite(err)]
        recomputed = float(np.sqrt(np.mean(err**2))) if err.size else None
    stored = finite_or_none(out.get("rmse"))
    agrees = (
        recomputed is not None
        and stored is not None
        and abs(recomputed - stored) <= 0.02 * stored + 1e-12
    )
    coefs = [
        {"index": k, "term": term_label(t), "value": c}
        for k, (t, c) in enumerate(zip(out["terms"], out["coefficients"], strict=True))
    ]
    cv = out.get("cv") or {}
    interp = out.get("interpolation") or {}
    extrap = out.get("extrapolation") or {}
    box = extrap.get("inner_box") or {}
    return {
        "name": name,
        "order": out.get("order"),
        "units": out.get("units", ""),
        "rmse": stored,
        "max_abs_error": out.get("max_abs_error"),
        "r2": out.get("r2"),
        "cond": out.get("cond"),
        "rank": out.get("rank"),
        "n_terms": len(coefs),
        "recomputed_rmse": recomputed,
        "agrees": agrees,
        "coef_rows": [coefs[k : k + 5] for k in range(0, len(coefs), 5)],
        "cv_method": cv.get("method", ""),
        "cv": [
            {"order": o, "rmse": r}
            for o, r in zip(cv.get("orders", []), cv.get("rmse", []), strict=False)
        ],
        "interp": {k: interp.get(k) for k in ("held_out", "rmse", "max_abs_error")},
        "extrap": {k: extrap.get(k) for k in ("rmse", "max_abs_error")},
        "box": box if box.get("Fe") and box.get("Fc") else None,
        "has_points": bool(interp.get("points")),
        "reason": order_reason(data, name),
    }


def order_reason(data: RunData, name: str) -> str:
    """Why output ``name`` of ``fit.json`` has its order, from the config and the CV table.

    Parameters
    ----------
    data : RunData
        The loaded run with a fit; its config's ``[fit] order`` says how the order was asked.
    name : str
        A fitted output.

    Returns
    -------
    str
        E.g. "fixed by [fit] order = 3; leave-one-out RMSE 0.227 mm (order 6 would give
        0.00641 mm)".
    """
    assert data.fit is not None
    out = data.fit["outputs"][name]
    order = out.get("order")
    cv = out.get("cv") or {}
    table = {
        int(o): r
        for o, r in zip(cv.get("orders", []), cv.get("rmse", []), strict=False)
        if _number(r) is not None
    }
    asked = config_section(data.config, "fit").get("order")
    if asked == "auto":
        reason = "chosen by leave-one-out cross-validation: the lowest order within round-off "
        reason += "of the smallest error"
    elif asked == order:
        reason = f"fixed by [fit] order = {order}"
        if order == 3:
            reason += " (the study's order)"
    else:
        reason = f"order {order} as fitted (fit.json)"
    if order in table:
        reason += f"; leave-one-out RMSE {mm(table[order], 3)} mm"
        best = min(table, key=lambda k: (table[k], k))
        if best != order and table[best] < 0.5 * table[order]:
            reason += f" (order {best} would give {mm(table[best], 3)} mm)"
    return reason
