"""The findings at the top of the report, the study side by side, and the deciding assumptions.

Everything here is computed from the loaded result files (:class:`reports.data.RunData`):
which numbers matter, what each one means, and the few modelling assumptions that decide
them. Sentences are built from the numbers, so they change with the run; where a sentence
names a cause, the numbers it rests on are on the page next to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from reports.data import RunData
from reports.grids import converged_grid, grid_values, study_target
from reports.html import _finite as _number
from reports.html import mm, num
from reports.surrogates import STUDY_OUTPUTS

CUBIC_RESOLUTION = 2.0
"""Two cubics count as agreeing on an edge of the grid when they differ there by at most this
many times our own cubic's RMS misfit of the rod (what a cubic can resolve at all)."""


@dataclass(frozen=True)
class Finding:
    """One number that matters, at the top of the page.

    Attributes
    ----------
    title : str
        What it is about, e.g. "Surrogate".
    headline : str
        The number(s), short.
    meaning : str
        What the number means for someone using the results.
    link : str
        Anchor of the section that holds the details (``#fit``).
    bad : bool
        True when the finding is a warning (shown highlighted).
    """

    title: str
    headline: str
    meaning: str
    link: str
    bad: bool = False


@dataclass(frozen=True)
class Assumption:
    """A modelling assumption that decides results, with its value and what it decides.

    Attributes
    ----------
    anchor : str
        Element id of its paragraph in the assumptions section.
    title : str
        Short name, e.g. "Smeared hoop fibres".
    value : str
        The value used, with units.
    text : str
        What is assumed and why it matters.
    decides : list of (str, str)
        ``(label, anchor)`` of the results it decides.
    """

    anchor: str
    title: str
    value: str
    text: str
    decides: list[tuple[str, str]] = field(default_factory=list)


def _sentence(text: str) -> str:
    """``text`` with its first letter in upper case (the rest untouched, unlike
    :meth:`str.capitalize`, which would write "ei/l²").

    Examples
    --------
    >>> _sentence("lowest margin 1.6 EI/L²")
    'Lowest margin 1.6 EI/L²'
    """
    return text[:1].upper() + text[1:]


def _section(config: dict[str, Any], *keys: str) -> dict[str, Any]:
    """``config[k1][k2]...`` when every level is a dict, else ``{}``."""
    node: Any = config
    for key in keys:
        node = node.get(key) if isinstance(node, dict) else None
    return node if isinstance(node, dict) else {}


def _axis_text(values: np.ndarray, name: str) -> str:
    """``Fe = 0–6 N (13 values)`` for a swept axis."""
    values = np.asarray(values, dtype=float)
    if values.size == 1:
        return f"{name} = {num(values[0])} N"
    return f"{name} = {num(values.min())}–{num(values.max())} N ({values.size} values)"


def computed(data: RunData) -> str:
    """One sentence saying what was computed: robot, grid and stages.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    str
    """
    ws = data.workspace
    attrs = ws.attrs
    ok = converged_grid(data)
    chambers = attrs.get("chamber_positions")
    n_chambers = len(np.ravel(chambers)) // 2 if chambers is not None else None
    length = _number(attrs.get("length"))
    robot = "module"
    if n_chambers:
        robot = f"{n_chambers}-chamber module"
    if length is not None:
        robot = f"{mm(length, 4)} mm {robot}"
    rod = "Rod model"
    details = [
        f"{attrs['elements']} elements" if "elements" in attrs else "",
        f"law {attrs['constitutive']}" if "constitutive" in attrs else "",
        f"actuation {attrs['actuation']}" if "actuation" in attrs else "",
    ]
    details = [d for d in details if d]
    if details:
        rod += f" ({', '.join(details)})"
    cases = (
        f"{ok.size} cases, all converged"
        if ok.all()
        else f"{ok.size} cases, {int(ok.sum())} converged"
    )
    parts = [
        f"{rod} of a {robot} over {_axis_text(ws['Fe'].values, 'Fe')} × "
        f"{_axis_text(ws['Fc'].values, 'Fc')}: {cases}"
    ]
    if "stability_margin" in ws:
        parts.append("the stability of every equilibrium")
    if data.validation is not None:
        val = data.validation
        n = val.sizes.get("point", 0)
        conv = int((val["converged"].values.astype(int) == 1).sum())
        parts.append(f"a 3D FEM check at {n} points ({conv} converged)")
    if data.fit is not None:
        orders = sorted({o.get("order") for o in data.fit["outputs"].values()})
        parts.append(
            "polynomial surrogates of "
            + ", ".join(data.fit["outputs"])
            + f" (order {', '.join(str(o) for o in orders)})"
        )
    if data.study:
        parts.append("the study's Tables 1–2 on the same grid")
    if data.trajectory is not None:
        parts.append("a dynamic simulation (trajectory.nc)")
    if len(parts) == 1:
        return parts[0] + "."
    return "; ".join(parts[:-1]) + " and " + parts[-1] + "."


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
    asked = _section(data.config, "fit").get("order")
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


def surrogate_finding(data: RunData) -> Finding | None:
    """Interpolation and extrapolation errors of the surrogates, and their orders.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    Finding or None
        None without a fit.
    """
    if data.fit is None:
        return None
    outputs = data.fit["outputs"]
    names = list(outputs)
    interp = [(outputs[n].get("interpolation") or {}) for n in names]
    extrap = [(outputs[n].get("extrapolation") or {}) for n in names]
    orders = {outputs[n].get("order") for n in names}

    def joined(entries: list[dict[str, Any]], key: str) -> str:
        return " / ".join(mm(e.get(key), 2) for e in entries)

    headline = (
        f"interpolation {joined(interp, 'rmse')} mm RMS, extrapolation up to "
        f"{joined(extrap, 'max_abs_error')} mm ({' / '.join(names)}, order "
        f"{', '.join(str(o) for o in sorted(orders))})"
    )
    checks = data.fit.get("checks") or {}
    held = _number(checks.get("holdout_fraction"))
    margin = _number(checks.get("extrapolation_margin"))
    held_text = f"{held:.0%} of the interior cases" if held is not None else "interior cases"
    box_text = (
        f"the inner box ({margin:.0%} cut from each side of both loads)"
        if margin is not None
        else "an inner box"
    )
    ratio = []
    for i, e in zip(interp, extrap, strict=True):
        a, b = _number(i.get("rmse")), _number(e.get("rmse"))
        if a and b:
            ratio.append(b / a)
    grow = (
        f" {min(ratio):.0f}–{max(ratio):.0f} times"
        if ratio and round(min(ratio)) != round(max(ratio))
        else (f" {ratio[0]:.0f} times" if ratio else "")
    )
    meaning = (
        f"Held out: {held_text}; extrapolated: outside {box_text}, where the RMS error "
        f"grows{grow}. Use the surrogate inside the swept loads only. Order: "
        f"{order_reason(data, names[0])}."
    )
    return Finding("Surrogate", headline, meaning, "#fit")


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


def study_comparison(data: RunData) -> dict[str, Any] | None:
    """The study's Tables 1-2 beside our cubic and our rod, with a sentence per difference.

    The difference of the study's polynomial from our rod is split into what a cubic cannot
    represent at all (our own cubic's misfit of the rod, ``ours - rod``) and the difference
    of the two cubics (``study - ours``), read on the grid's edges where one load is zero
    (chambers alone: bending per newton a/EI; tip load alone: the stretch of a straight rod,
    L/EA) and in the interior (the tip load acting on the bent rod).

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
        target, variable = study_target(data, name)
        stored = block["outputs"][name]
        study = data.study[name](grid["Fe"], grid["Fc"])
        diff = np.where(use, study - target, np.nan)
        entry: dict[str, Any] = {
            "variable": variable,
            "rmse": _number(stored.get("rmse")),
            "max": _number(stored.get("max_abs_error")),
            "origin": _number(stored.get("error_at_origin")),
            "worst": stored.get("worst") if isinstance(stored.get("worst"), dict) else None,
            "diff": diff,
            "misfit": None,
            "poly": None,
        }
        if name in data.study_ours:
            ours = data.study_ours[name](grid["Fe"], grid["Fc"])
            entry["misfit"] = _number((stored.get("ours") or {}).get("rmse"))
            entry["ours_origin"] = float(data.study_ours[name](0.0, 0.0))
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
        "outputs": {
            n: {k: v for k, v in o.items() if k not in ("diff", "poly")} for n, o in outputs.items()
        },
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
    attrs = data.workspace.attrs
    x, z = outputs["x"], outputs["z"]
    sentences = []
    if x["origin"] is not None and z["origin"] is not None:
        text = (
            f"At rest (Fe = Fc = 0), where every rod hangs straight, the study's polynomials "
            f"are {mm(x['origin'], 2)} mm off in x and {mm(z['origin'], 2)} mm in z"
        )
        if "ours_origin" in x and "ours_origin" in z:
            # the rod at rest, recovered from the stored study-minus-rod error there
            rod_x = float(data.study["x"](0.0, 0.0)) - x["origin"]
            rod_z = float(data.study["z"](0.0, 0.0)) - z["origin"]
            text += (
                f", our own cubic {mm(x['ours_origin'] - rod_x, 2)} and "
                f"{mm(z['ours_origin'] - rod_z, 2)} mm: a cubic through this response does "
                f"not pass through the rest state, so c₀ is fitting misfit, not a property "
                f"of either robot"
            )
        sentences.append(text + ".")
    if x["misfit"] is not None and z["misfit"] is not None:
        sentences.append(
            f"Our own cubic misses our rod by {mm(x['misfit'], 2)} mm RMS in x and "
            f"{mm(z['misfit'], 2)} mm in z: this much of any difference belongs to the cubic, "
            f"not to the robots; higher orders fit better (see the surrogate section)."
        )
    if x["poly"] is None or z["poly"] is None:
        return sentences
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
    poly = x["poly"] if _max_abs(x["poly"]) >= _max_abs(z["poly"]) else z["poly"]
    name = "x" if poly is x["poly"] else "z"
    finite = np.where(np.isfinite(poly), np.abs(poly), -1.0)
    i, j = np.unravel_index(int(np.argmax(finite)), poly.shape)
    grid_fe, grid_fc = fe[i], fc[j]
    if grid_fe > 0 and grid_fc > 0:
        target, _ = study_target(data, name)
        along = np.diff(target[:, j])
        yields = "less" if np.sign(poly[i, j]) != np.sign(np.nanmean(along)) else "more"
        sentences.append(
            f"The two cubics are furthest apart where both loads act: {mm(abs(poly[i, j]), 2)} "
            f"mm in {name} at Fe = {num(grid_fe)} N, Fc = {num(grid_fc)} N, the study's robot "
            f"giving way {yields} to the tip load once bent. That response is set by the "
            f"bending stiffness EI (a/EI being fixed by the chambers) and by the shear "
            f"stiffness, neither of which the study states: see the invented geometry and "
            f"the shear factor below."
        )
    return sentences


def study_finding(data: RunData, comparison: dict[str, Any] | None) -> Finding | None:
    """The study's polynomials against our rod, in one card.

    Parameters
    ----------
    data : RunData
        The loaded run.
    comparison : dict or None
        Output of :func:`study_comparison`.

    Returns
    -------
    Finding or None
    """
    if comparison is None:
        return None
    x, z = comparison["outputs"]["x"], comparison["outputs"]["z"]
    headline = (
        f"x {mm(x['rmse'], 2)} mm RMS (max {mm(x['max'], 2)}), z {mm(z['rmse'], 2)} mm RMS "
        f"(max {mm(z['max'], 2)})"
    )
    meaning = "The study's Tables 1–2 evaluated on our grid, minus our rod."
    if x.get("misfit") is not None:
        meaning += (
            f" A cubic alone misses our rod by {mm(x['misfit'], 2)} / {mm(z['misfit'], 2)} mm;"
            " the rest is how the bent rod gives way to the tip load (EI, shear), which the "
            "study does not state."
        )
    return Finding("Study, Tables 1–2", headline, meaning, "#study")


def fem_cause(data: RunData) -> dict[str, Any] | None:
    """The largest rod-vs-FEM tip difference and the share of it along the rod's tip tangent.

    The FEM's end caps carry the chamber pressure p over the bore area π r_i², i.e. the force
    Fc per chamber, which pulls the module longer by about Fc·L/EA; a rod with actuation
    ``"moment"`` (the study's pure moment) leaves that pull out. The difference is split into
    its component along the rod's tip tangent (a change of length) and across it (bending).

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict or None
        ``Fe``, ``Fc`` [N], ``error``, ``along``, ``across``, ``pull`` [m], ``percent`` [%
        of L], ``actuation`` and ``sentence``; None without a converged FEM point.
    """
    val = data.validation
    if val is None:
        return None
    ok = (val["converged"].values.astype(int) == 1) & np.isfinite(val["tip_error"].values)
    if not ok.any():
        return None
    errors = np.where(ok, val["tip_error"].values.astype(float), -1.0)
    p = int(np.argmax(errors))
    fe, fc = float(val["Fe"].values[p]), float(val["Fc"].values[p])
    diff = np.array(
        [float(val[f"diff_{a}"].values[p]) if f"diff_{a}" in val else 0.0 for a in "xyz"]
    )
    attrs = data.workspace.attrs
    percent = (
        float(val["tip_error_percent_length"].values[p])
        if "tip_error_percent_length" in val
        else None
    )
    result: dict[str, Any] = {
        "Fe": fe,
        "Fc": fc,
        "error": float(errors[p]),
        "percent": percent,
        "along": None,
        "across": None,
        "pull": None,
        "actuation": str(attrs.get("actuation", "")),
    }
    tangent = _tip_tangent(data, fe, fc)
    length, ea = _number(attrs.get("length")), _number(attrs.get("axial_stiffness"))
    if length and ea:
        result["pull"] = fc * length / ea
    where = f"at Fe = {num(fe)} N, Fc = {num(fc)} N"
    text = f"The largest difference, {mm(errors[p], 3)} mm {where}"
    if percent is not None:
        text += f" ({num(percent, 2)} % of L)"
    if tangent is None:
        result["sentence"] = text + "."
        return result
    along = float(diff @ tangent)
    across = float(np.linalg.norm(diff - along * tangent))
    result.update(along=along, across=across)
    text += (
        f", is {mm(abs(along), 2)} mm along the rod's tip tangent (the FEM module is "
        f"{'longer' if along > 0 else 'shorter'}) and {mm(across, 2)} mm across it."
    )
    if result["pull"] is not None and result["actuation"] == "moment":
        text += (
            f" The chamber pressure on the end cap pulls the 3D module with p·π r_i² = Fc and "
            f"lengthens it by about Fc·L/EA = {mm(result['pull'], 2)} mm, which the rod with "
            f'actuation = "moment" (the study\'s pure moment M = Fc·a) leaves out; the part '
            f"across the tangent is bending, decided in the FEM by the reinforcement."
        )
    elif result["pull"] is not None:
        text += (
            f" The rod includes the end caps' axial pull (actuation = "
            f'"{result["actuation"]}", Fc·L/EA = {mm(result["pull"], 2)} mm here), so what '
            f"remains is the FEM's own stiffness: reinforcement, caps and linking plates."
        )
    result["sentence"] = text
    return result


def _tip_tangent(data: RunData, fe: float, fc: float) -> np.ndarray | None:
    """Unit tangent of the rod at its tip at loads (fe, fc), from the workspace centreline."""
    ws = data.workspace
    if "centerline" not in ws:
        return None
    fes, fcs = ws["Fe"].values.astype(float), ws["Fc"].values.astype(float)
    if not (fes.min() <= fe <= fes.max() and fcs.min() <= fc <= fcs.max()):
        return None
    line = ws["centerline"].interp(Fe=fe, Fc=fc).transpose("node", "xyz").values.astype(float)
    step = line[-1] - line[-2]
    norm = float(np.linalg.norm(step))
    return step / norm if np.isfinite(norm) and norm > 0 else None


def fem_finding(data: RunData, cause: dict[str, Any] | None) -> Finding | None:
    """Rod vs FEM in one card.

    Parameters
    ----------
    data : RunData
        The loaded run.
    cause : dict or None
        Output of :func:`fem_cause`.

    Returns
    -------
    Finding or None
    """
    val = data.validation
    if val is None:
        return None
    n = val.sizes.get("point", 0)
    conv = int((val["converged"].values.astype(int) == 1).sum())
    if cause is None:
        return Finding(
            "Rod vs FEM",
            f"0 of {n} FEM points converged",
            "No comparison.",
            "#validation",
            bad=True,
        )
    headline = f"worst {mm(cause['error'], 2)} mm"
    if cause["percent"] is not None:
        headline += f" = {num(cause['percent'], 2)} % of L"
    headline += f" at Fe = {num(cause['Fe'])} N, Fc = {num(cause['Fc'])} N"
    if cause["along"] is not None:
        meaning = f"{mm(abs(cause['along']), 2)} mm of it along the rod axis" + (
            f": the end caps' pull Fc·L/EA = {mm(cause['pull'], 2)} mm, absent from the "
            f"study's pure-moment rod."
            if cause["pull"] is not None and cause["actuation"] == "moment"
            else "."
        )
    else:
        meaning = "Tip difference of the rod from the 3D FEM."
    if conv < n:
        meaning += f" Only {conv} of {n} FEM points converged."
    if "identified_tip_error_percent_length" in val:
        ident = val["identified_tip_error_percent_length"].values.astype(float)
        ident = ident[np.isfinite(ident)]
        if ident.size:
            meaning += f" A rod identified from the FEM: at most {num(ident.max(), 2)} % of L."
    if "gain_law_tip_error_percent_length" in val and "gain_law_node" in val:
        law = val["gain_law_tip_error_percent_length"].values.astype(float)
        law = law[(val["gain_law_node"].values == 0) & np.isfinite(law)]
        if law.size:
            meaning += (f" That rod with the FEM's gain law: at most {num(law.max(), 2)} % of L "
                        "at the points that set none of its gains.")
    meaning += _band_sentence(val)
    return Finding("Rod vs FEM", headline, meaning, "#validation", bad=conv < n)


def _band_sentence(val: Any) -> str:
    """The spread of the worst point's tip error over ``[fem.bands]`` ("" without bands)."""
    name = "tip_error_percent_length"
    if f"{name}_low" not in val or f"{name}_high" not in val:
        return ""
    values = val[name].values.astype(float)
    if not np.isfinite(values).any():
        return ""
    worst = int(np.nanargmax(values))
    low = float(val[f"{name}_low"].values[worst])
    high = float(val[f"{name}_high"].values[worst])
    return (f" Over the uncertain FEM inputs ({val.sizes.get('variant', 0)} variants) the worst "
            f"point's error spans {num(low, 2)}–{num(high, 2)} % of L.")


def stability_finding(stability: dict[str, Any]) -> Finding | None:
    """The stability summary in one card.

    Parameters
    ----------
    stability : dict
        Output of ``reports.build._stability``.

    Returns
    -------
    Finding or None
        None when the workspace has no stability variables.
    """
    if not stability.get("available"):
        return None
    low = stability.get("min")
    margin = (
        f"lowest margin {num(low['value'], 3)} EI/L² at Fe = {num(low['Fe'])} N, "
        f"Fc = {num(low['Fc'])} N"
        if low
        else "no margin"
    )
    if stability["unstable"] == 0 and not stability["critical"]:
        headline = f"all {stability['stable']} converged equilibria stable"
        meaning = (
            f"{_sentence(margin)}; no tip load in the swept range makes the module buckle "
            "or snap at any chamber force."
        )
        return Finding("Stability", headline, meaning, "#stability")
    headline = (
        f"{stability['unstable']} unstable of {stability['total']}; stability lost at "
        f"{len(stability['critical'])} of {stability['n_fc']} chamber forces"
    )
    first = min(stability["critical"], key=lambda c: c["Fe"]) if stability["critical"] else None
    meaning = _sentence(margin) + "."
    if first:
        meaning += (
            f" Lowest critical tip load {num(first['Fe'])} N ({first['kind_name']}) at Fc = "
            f"{num(first['Fc'])} N."
        )
    return Finding("Stability", headline, meaning, "#stability", bad=True)


def dynamics_finding(data: RunData) -> Finding | None:
    """The dynamic simulation (``trajectory.nc``) in one card, when present.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    Finding or None
    """
    traj = data.trajectory
    if traj is None:
        return None
    time = traj["time"].values.astype(float)
    headline = f"{time.size} samples to t = {num(time.max(), 3)} s"
    parts = []
    for name in ("x", "z"):
        if name in traj and traj[name].dims == ("time",):
            parts.append(f"{name} = {mm(traj[name].values[-1], 4)} mm")
    meaning = ("Final tip " + ", ".join(parts) + ".") if parts else "Tip not recorded."
    return Finding("Dynamics", headline, meaning, "#dynamics")


def assumptions(data: RunData) -> list[Assumption]:
    """The modelling assumptions that decide the results, with the values this run used.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    list of Assumption
        Smeared hoop fibres (with a FEM check), the end caps' pull, the invented geometry
        and the shear factor.
    """
    attrs = data.workspace.attrs
    robot = _section(data.config, "robot")
    material = _section(data.config, "robot", "material")
    chambers = _section(data.config, "robot", "chambers")
    youngs = _number(material.get("youngs_modulus"))
    poisson = _number(material.get("poisson_ratio"))
    shear_modulus = youngs / (2 * (1 + poisson)) if youngs and poisson is not None else None
    out: list[Assumption] = []
    val = data.validation
    if val is not None:
        hoop = _number(val.attrs.get("hoop_modulus"))
        if hoop is None:
            hoop = _number(_section(data.config, "fem").get("hoop_modulus"))
        pressure = val["pressure"].values.astype(float) if "pressure" in val else np.array([])
        p_max = float(np.nanmax(pressure)) if pressure.size else None
        text = (
            "The FEM's tube walls carry smeared, tension-only hoop fibres standing for the "
            "rings or fibre winding of a real module; without them the chambers balloon at "
            "these pressures"
        )
        if p_max is not None and shear_modulus:
            text += (
                f" (up to {num(p_max / 1e3, 3)} kPa = {num(p_max / shear_modulus, 2)} μ of the "
                f"silicone, μ = E/2(1+ν) = {num(shear_modulus / 1e3, 3)} kPa)"
            )
        text += (
            ". The FEM tip, and with it the rod-vs-FEM difference, depends on this modulus: "
            "calibrate it when measurements exist."
        )
        out.append(
            Assumption(
                "assume-hoop",
                "Smeared hoop fibres",
                f"hoop modulus {num(hoop / 1e6, 3)} MPa" if hoop else "hoop modulus not recorded",
                text,
                [("FEM validation", "#validation"), ("3D renders", "#renders")],
            )
        )
    actuation = str(attrs.get("actuation", ""))
    fc = data.workspace["Fc"].values.astype(float)
    length, ea = _number(attrs.get("length")), _number(attrs.get("axial_stiffness"))
    pull = f"{mm(fc.max() * length / ea, 2)} mm at Fc = {num(fc.max())} N" if length and ea else ""
    if actuation == "moment":
        text = (
            "The rod is bent by the pure moment M = Fc·a of the study's Eq. (13). In 3D the "
            "pressure on each chamber's end cap also pulls the module longer, by about "
            f"Fc·L/EA ({pull}); the rod leaves that out, and it is most of the rod-vs-FEM "
            "difference."
        )
    else:
        text = (
            f'The rod\'s actuation is "{actuation}": with "moment+axial" the end caps\' pull '
            f"Fc·L/EA ({pull}) is included as a rest stretch; the study's pure moment leaves "
            "it out."
        )
    out.append(
        Assumption(
            "assume-cap",
            "End caps' axial pull",
            f'actuation = "{actuation or "not recorded"}"',
            text,
            [("FEM validation", "#validation"), ("the study side by side", "#study")],
        )
    )
    pieces = []
    if _number(robot.get("length")) is not None:
        pieces.append(f"L = {mm(robot['length'], 4)} mm")
    if chambers:
        ri, ro = _number(chambers.get("inner_radius")), _number(chambers.get("outer_radius"))
        offset = _number(chambers.get("offset"))
        if ri and ro:
            pieces.append(f"tubes r_i / r_o = {mm(ri, 3)} / {mm(ro, 3)} mm")
        if offset:
            pieces.append(f"a = {mm(offset, 3)} mm")
    if youngs:
        pieces.append(f"E = {num(youngs / 1e6, 3)} MPa")
    if poisson is not None:
        pieces.append(f"ν = {num(poisson, 3)}")
    out.append(
        Assumption(
            "assume-geometry",
            "Invented geometry and material",
            ", ".join(pieces) if pieces else "from [robot.stiffness]",
            "The study gives no geometry or material for its robot. These values are chosen to "
            "be consistent with its Tables 1–2; they set EI, EA and a/EI, and so every number "
            "on this page. A different module needs its own measured values.",
            [("the robot", "#robot"), ("the study side by side", "#study")],
        )
    )
    shear = _number(attrs.get("shear_stiffness"))
    factor = None
    if shear and shear_modulus and chambers:
        ri, ro = _number(chambers.get("inner_radius")), _number(chambers.get("outer_radius"))
        count = _number(chambers.get("count")) or (
            len(np.ravel(attrs.get("chamber_positions", []))) // 2 or None
        )
        if ri and ro and count:
            factor = shear / (shear_modulus * count * math.pi * (ro**2 - ri**2))
    given = isinstance(_section(data.config, "robot", "stiffness").get("shear"), int | float)
    value = f"k·G·A = {num(shear, 3)} N" if shear else "not recorded"
    if factor is not None:
        value += f", k = {num(factor, 3)}"
    text = (
        "given in [robot.stiffness] shear"
        if given
        else "Cowper's shear factor k of a hollow circle (G = E/2(1+ν), A the tubes' area)"
    )
    out.append(
        Assumption(
            "assume-shear",
            "Shear factor",
            value,
            f"The rod's shear stiffness is {text}. It decides how much the bent rod shears "
            "under the tip load, where the study's polynomials and our rod differ most; the "
            "study does not state its value.",
            [("the study side by side", "#study"), ("the robot", "#robot")],
        )
    )
    return out
