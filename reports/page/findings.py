"""The findings at the top of the report: one sentence of what was computed, and one card per
number that matters (surrogate, the study, rod vs FEM, stability, dynamics).

Everything here is computed from the loaded result files (:class:`reports.data.RunData`) or
from the sections built from them: which numbers matter and what each one means. Sentences are
built from the numbers, so they change with the run; where a sentence names a cause, the
numbers it rests on are on the page next to it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from reports.data import RunData
from reports.grids import converged_grid, stability_missing
from reports.html import _finite as _number
from reports.html import mm, num
from reports.page import uncertainty, validation
from reports.page.fit import order_reason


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


def _sentence(text: str) -> str:
    """``text`` with its first letter in upper case (the rest untouched, unlike
    :meth:`str.capitalize`, which would write "ei/l²").

    Examples
    --------
    >>> _sentence("lowest stability margin 1.6 (EI/L²)")
    'Lowest stability margin 1.6 (EI/L²)'
    """
    return text[:1].upper() + text[1:]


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
    if not stability_missing(data):
        parts.append("the stability of every equilibrium")
    band = uncertainty.band_sentence(data)
    if band:
        parts.append(band)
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
    if data.study_block is not None:
        parts.append("the study's Tables 1–2 on the same grid")
    if data.trajectory is not None:
        parts.append("a dynamic simulation (trajectory.nc)")
    if len(parts) == 1:
        return parts[0] + "."
    return "; ".join(parts[:-1]) + " and " + parts[-1] + "."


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


def study_finding(data: RunData, comparison: dict[str, Any] | None) -> Finding | None:
    """The study's polynomials against our rod, in one card.

    Parameters
    ----------
    data : RunData
        The loaded run.
    comparison : dict or None
        Output of :func:`reports.page.study.section`.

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


def fem_finding(data: RunData, cause: dict[str, Any] | None) -> Finding | None:
    """Rod vs FEM in one card.

    Parameters
    ----------
    data : RunData
        The loaded run.
    cause : dict or None
        Output of :func:`reports.page.validation.fem_cause`.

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
    meaning = (f"{mm(abs(cause['along']), 2)} mm of it along the rod axis."
               if cause["along"] is not None else "Tip difference of the rod from the 3D FEM.")
    if conv < n:
        meaning += f" Only {conv} of {n} FEM points converged."
    meaning += validation.evidence_text(validation.fem_evidence(data), brief=True)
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


def uncertainty_finding(budget: dict[str, Any]) -> Finding:
    """How sure the tip is: the largest source of its uncertainty, the others beside it and
    those not assessed (:func:`reports.page.uncertainty.finding_text`).

    Parameters
    ----------
    budget : dict
        Output of :func:`reports.page.uncertainty.section`.

    Returns
    -------
    Finding
        Flagged when no source is assessed, or the parameters or the model form are not.
    """
    headline, meaning, bad = uncertainty.finding_text(budget)
    return Finding("How sure: the tip's uncertainty", headline, meaning, "#uncertainty", bad)


def stability_finding(stability: dict[str, Any], data: RunData | None = None
                      ) -> Finding | None:
    """The stability summary in one card: the lowest margin, named with its scale (e.g.
    "lowest stability margin 1.6 (EI/L²)" or "lowest conjugate-point margin 1 (det T; ...)"),
    and the unstable cases and critical loads; with the run's ``data``, what the margin's
    range and its value at rest mean (:func:`_margin_context`).

    Parameters
    ----------
    stability : dict
        Output of :func:`reports.page.stability.section`.
    data : RunData, optional
        The loaded run.

    Returns
    -------
    Finding or None
        None when the workspace has no stability variables.
    """
    if not stability.get("available"):
        return None
    low = stability.get("min")
    margin = (
        f"lowest {stability['margin_name']} {num(low['value'], 3)} "
        f"({stability['margin_scale']}) at Fe = {num(low['Fe'])} N, Fc = {num(low['Fc'])} N"
        if low
        else f"no {stability['margin_name']}"
    )
    context = _margin_context(stability, data) if data is not None else ""
    if stability["unstable"] == 0 and not stability["critical"]:
        headline = f"all {stability['stable']} converged equilibria stable"
        meaning = (f"{_sentence(margin)}.{context}" if "tension" in context else
                   f"{_sentence(margin)}; no tip load in the swept range makes the module "
                   f"buckle or snap at any chamber force.{context}")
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


def _margin_context(stability: dict[str, Any], data: RunData) -> str:
    """Sentences (each led by a space) on what the stability margin says here: a tip load
    along the rod's own axis is a pull (tension), which cannot buckle it, so all-stable is
    expected; the margin's range; its value at rest beside the unloaded cantilever's lowest
    modes, (pi/2)^2 in bending and (pi/2)^2 GJ/EI in torsion [EI/L^2]."""
    text = ""
    try:
        along = np.dot(data.config["load"]["direction"], data.config["robot"]["base_direction"])
    except (KeyError, TypeError, ValueError):
        along = None
    if along is not None and along > 0.99:
        text += (" The tip load pulls the module along its own axis (it hangs in tension), "
                 "which cannot buckle it: that every state is stable is expected, not found.")
    low, high = stability.get("min"), stability.get("max")
    if stability.get("margin_variable") != "stability_margin" or not low or not high:
        return text
    text += (f" The margin moves only from {num(low['value'], 4)} to {num(high['value'], 4)} "
             f"{stability['margin_scale']} over the grid.")
    attrs = data.workspace.attrs
    gj, ei = _number(attrs.get("torsion_stiffness")), _number(attrs.get("bending_stiffness"))
    ws = data.workspace
    if gj and ei and 0.0 in ws["Fe"].values and 0.0 in ws["Fc"].values:
        rest = float(ws["stability_margin"].sel(Fe=0.0, Fc=0.0).values)
        bending, torsion = (np.pi / 2) ** 2, (np.pi / 2) ** 2 * gj / ei
        mode, value = ("torsion", torsion) if torsion < bending else ("bending", bending)
        text += (f" At rest it is {num(rest, 4)}: the unloaded cantilever's lowest mode, "
                 f"{mode} ((π/2)²{'·GJ/EI' if mode == 'torsion' else ''} = "
                 f"{num(value, 4)}; in bending (π/2)² = {num(bending, 4)}).")
    return text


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
