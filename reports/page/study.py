"""The study side by side: the study's Tables 1-2 beside our cubic and our rod, with one
sentence per difference and where it comes from.

Read from the ``study`` block of ``fit.json``, the polynomials as the fit stage evaluated them
(``surrogates.nc``; without it only what fit.json states) and the workspace they were fitted
on (:class:`reports.data.RunData`); the card at the top of the page is
:func:`reports.page.findings.study_finding`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from reports.data import RunData
from reports.fit_checks import STUDY_OUTPUTS
from reports.grids import converged_grid, grid_values, study_target, surrogate_on_grid
from reports.html import _finite as _number
from reports.html import mm, num
from reports.surrogates import at_origin

CUBIC_RESOLUTION = 2.0
"""Two cubics count as agreeing on an edge of the grid when they differ there by at most this
many times our own cubic's RMS misfit of the rod (what a cubic can resolve at all)."""


def _edge(values: np.ndarray, fe: np.ndarray, fc: np.ndarray, axis: str) -> np.ndarray | None:
    """``values`` on the grid line Fe = 0 (``axis="Fe"``) or Fc = 0, None when not swept."""
    if axis == "Fe":
        index = np.flatnonzero(np.isclose(fe, 0.0, atol=1e-12))
        return values[index[0], :] if index.size else None
    index = np.flatnonzero(np.isclose(fc, 0.0, atol=1e-12))
    return values[:, index[0]] if index.size else None


def _max_abs(values: np.ndarray | None) -> float | None:
    """Largest finite |value|, None when there is none."""
    if values is None:
        return None
    finite = np.asarray(values, float)[np.isfinite(values)]
    return float(np.max(np.abs(finite))) if finite.size else None


def section(data: RunData) -> dict[str, Any] | None:
    """The study's Tables 1-2 beside our cubic and our rod, with a sentence per difference.

    The difference of the study's polynomial from our rod is split into what a cubic cannot
    represent at all (our own cubic's misfit of the rod, ``ours - rod``) and the difference
    of the two cubics (``study - ours``), read on the grid's edges where one load is zero
    (chambers alone: bending per newton a/EI; tip load alone: the stretch of a straight rod,
    L/EA) and in the interior (the tip load acting on the bent rod). Without ``surrogates.nc``
    only the sentences that need no polynomial on the grid are said.

    Parameters
    ----------
    data : RunData
        The loaded run; without the ``study`` block of ``fit.json`` there is no comparison.

    Returns
    -------
    dict or None
        ``rows`` (coefficient table: term, units, study x, ours x, study z, ours z), per
        output ``outputs[name]`` (``rmse``, ``max``, ``worst``, ``misfit``, ``poly_rmse``,
        ``poly_max``, ``variable``), ``sentences`` (list of str) and ``cases``.
    """
    block = data.study_block
    if block is None:
        return None
    grid = grid_values(data)
    fe, fc = grid["Fe"].ravel(), grid["Fc"].ravel()
    ok = converged_grid(data)
    inside = np.ones(ok.shape, dtype=bool)
    interval = block.get("interval") or {}
    for name, values, axis in (("Fe", fe, 0), ("Fc", fc, 1)):
        lo, hi = interval.get(name, (values.min(), values.max()))
        mask = (values >= lo - 1e-9) & (values <= hi + 1e-9)
        inside &= mask[:, None] if axis == 0 else mask[None, :]
    use = ok & inside
    outputs: dict[str, Any] = {}
    for name in STUDY_OUTPUTS:
        _, variable = study_target(data, name)
        stored = block["outputs"][name]
        entry: dict[str, Any] = {
            "variable": variable,
            "rmse": _number(stored.get("rmse")),
            "max": _number(stored.get("max_abs_error")),
            "origin": _number(stored.get("error_at_origin")),
            "worst": stored.get("worst") if isinstance(stored.get("worst"), dict) else None,
            "misfit": None,
            "poly": None,
        }
        if stored.get("ours") is not None:
            entry["misfit"] = _number(stored["ours"].get("rmse"))
            if data.surrogates is not None:
                study = surrogate_on_grid(data, f"study_{name}")
                ours = surrogate_on_grid(data, f"ours_{name}")
                entry["study_origin"] = at_origin(data.surrogates, f"study_{name}")
                entry["ours_origin"] = at_origin(data.surrogates, f"ours_{name}")
                entry["poly"] = np.where(use, study - ours, np.nan)
        outputs[name] = entry
    terms = block.get("terms") or []
    rows = []
    for k, term in enumerate(terms):
        degree = sum(int(p) if p else 1 for _, _, p in (f.partition("^") for f in term.split("*")))
        degree = 0 if term == "1" else degree
        units = "m" if degree == 0 else ("m/N" if degree == 1 else f"m/N{_sup(degree)}")
        row: dict[str, Any] = {"index": k, "term": term, "units": units}
        for name in STUDY_OUTPUTS:
            stored = block["outputs"][name]
            row[f"study_{name}"] = stored["coefficients"][k]
            own = stored.get("ours")
            row[f"ours_{name}"] = own["coefficients"][k] if isinstance(own, dict) else None
        rows.append(row)
    return {
        "rows": rows,
        "outputs": {n: {k: v for k, v in o.items() if k != "poly"} for n, o in outputs.items()},
        "sentences": _study_sentences(data, outputs, fe, fc),
        "cases": block.get("cases") or {},
        "source": str(block.get("source", "")),
    }


def _sup(power: int) -> str:
    """Superscript digits of ``power``."""
    return str(power).translate(str.maketrans("0123456789", "⁰¹²³⁴⁵⁶⁷⁸⁹"))


def _study_sentences(
    data: RunData, outputs: dict[str, Any], fe: np.ndarray, fc: np.ndarray
) -> list[str]:
    """One sentence per difference between the study's polynomials and our rod."""
    x, z = outputs["x"], outputs["z"]
    first = (_rest_sentence(x, z), _misfit_sentence(x, z))
    sentences = [s for s in first if s is not None]
    if x["poly"] is None or z["poly"] is None:
        return sentences
    sentences += _edge_sentences(data, outputs, fe, fc)
    interior = _interior_sentence(data, x, z, fe, fc)
    return sentences + ([interior] if interior is not None else [])


def _rest_sentence(x: dict[str, Any], z: dict[str, Any]) -> str | None:
    """How far the study's polynomials (and our cubic) are off at rest, Fe = Fc = 0."""
    if x["origin"] is None or z["origin"] is None:
        return None
    text = (
        f"At rest (Fe = Fc = 0), where every rod hangs straight, the study's polynomials "
        f"are {mm(x['origin'], 2)} mm off in x and {mm(z['origin'], 2)} mm in z"
    )
    if "ours_origin" in x and "ours_origin" in z:
        # the rod at rest, recovered from the stored study-minus-rod error there
        rod_x = x["study_origin"] - x["origin"]
        rod_z = z["study_origin"] - z["origin"]
        text += (
            f", our own cubic {mm(x['ours_origin'] - rod_x, 2)} and "
            f"{mm(z['ours_origin'] - rod_z, 2)} mm: a cubic through this response does "
            f"not pass through the rest state, so c₀ is fitting misfit, not a property "
            f"of either robot"
        )
    return text + "."


def _misfit_sentence(x: dict[str, Any], z: dict[str, Any]) -> str | None:
    """How much of any difference belongs to the cubic (our own cubic's misfit of our rod)."""
    if x["misfit"] is None or z["misfit"] is None:
        return None
    return (
        f"Our own cubic misses our rod by {mm(x['misfit'], 2)} mm RMS in x and "
        f"{mm(z['misfit'], 2)} mm in z: this much of any difference belongs to the cubic, "
        f"not to the robots; higher orders fit better (see the surrogate section)."
    )


def _edge_sentences(
    data: RunData, outputs: dict[str, Any], fe: np.ndarray, fc: np.ndarray
) -> list[str]:
    """The two cubics on the grid's edges: chambers alone (bending per newton, a/EI) and tip
    load alone (the stretch of a straight rod, L/EA)."""
    attrs = data.workspace.attrs
    x, z = outputs["x"], outputs["z"]
    sentences = []
    tolerance = {n: CUBIC_RESOLUTION * (o["misfit"] or 0.0) for n, o in outputs.items()}
    bend_x = _max_abs(_edge(x["poly"], fe, fc, "Fe"))
    bend_z = _max_abs(_edge(z["poly"], fe, fc, "Fe"))
    if bend_x is not None and bend_z is not None:
        agree = bend_x <= tolerance["x"] and bend_z <= tolerance["z"]
        ratio = ""
        ei, a = _number(attrs.get("bending_stiffness")), _number(attrs.get("chamber_offset"))
        if ei and a:
            ratio = f" (ours: a/EI = {num(a / ei, 4)} 1/(N·m), from the invented geometry)"
        sentences.append(
            f"With the chambers alone (Fe = 0) the two cubics differ by at most "
            f"{mm(bend_x, 2)} mm in x and {mm(bend_z, 2)} mm in z: "
            + (
                "the bending per newton of chamber force agrees with the study's"
                if agree
                else "the bending per newton of chamber force differs from the study's"
            )
            + ratio
            + "."
        )
    stretch_z = _max_abs(_edge(z["poly"], fe, fc, "Fc"))
    if stretch_z is not None:
        agree = stretch_z <= tolerance["z"]
        ea = _number(attrs.get("axial_stiffness"))
        stiff = f" (ours: EA = {num(ea, 4)} N)" if ea else ""
        sentences.append(
            f"With the tip load alone (Fc = 0, a straight rod in tension) they differ by at "
            f"most {mm(stretch_z, 2)} mm in z: the axial stiffness "
            + ("agrees" if agree else "differs")
            + stiff
            + "."
        )
    return sentences


def _interior_sentence(
    data: RunData, x: dict[str, Any], z: dict[str, Any], fe: np.ndarray, fc: np.ndarray
) -> str | None:
    """Where the two cubics are furthest apart, when both loads act there (the tip load on the
    bent rod)."""
    poly = x["poly"] if _max_abs(x["poly"]) >= _max_abs(z["poly"]) else z["poly"]
    name = "x" if poly is x["poly"] else "z"
    finite = np.where(np.isfinite(poly), np.abs(poly), -1.0)
    i, j = np.unravel_index(int(np.argmax(finite)), poly.shape)
    grid_fe, grid_fc = fe[i], fc[j]
    if not (grid_fe > 0 and grid_fc > 0):
        return None
    target, _ = study_target(data, name)
    along = np.diff(target[:, j])
    yields = "less" if np.sign(poly[i, j]) != np.sign(np.nanmean(along)) else "more"
    return (
        f"The two cubics are furthest apart where both loads act: {mm(abs(poly[i, j]), 2)} "
        f"mm in {name} at Fe = {num(grid_fe)} N, Fc = {num(grid_fc)} N, the study's robot "
        f"giving way {yields} to the tip load once bent. That response is set by the "
        f"bending stiffness EI (a/EI being fixed by the chambers) and by the shear "
        f"stiffness, neither of which the study states: see the invented geometry and "
        f"the shear factor below."
    )
