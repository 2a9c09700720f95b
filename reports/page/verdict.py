"""The verdict under the title: what was calibrated to the study, what was predicted and
checked, and what was not reproduced or cannot be checked.

A reader of a reproduction first needs to know which agreements are by construction: the
study gives no geometry or material, so the invented ones were chosen to match its Tables
1-2, and that match proves nothing about the rod. The sentences reuse the findings' headlines
(:mod:`reports.page.findings`), so each number is the one shown, with its source, below.
"""

from __future__ import annotations

from typing import Any

from reports.data import RunData
from reports.grids import converged_grid
from reports.html import _finite as _number
from reports.html import num
from reports.page import validation
from reports.page.assumptions import Assumption
from reports.page.findings import Finding


def _by_title(cards: list[Finding | None]) -> dict[str, Finding]:
    """The findings present, by title."""
    return {c.title: c for c in cards if c is not None}


def calibrated(data: RunData, assumptions: list[Assumption],
               cards: dict[str, Finding]) -> list[str]:
    """What was chosen to match the study's Tables 1-2, and the match it gives.

    Parameters
    ----------
    data : RunData
        The loaded run.
    assumptions : list of Assumption
        :func:`reports.page.assumptions.assumptions` of the run.
    cards : dict of str to Finding
        The findings by title.

    Returns
    -------
    list of str
    """
    attrs = data.workspace.attrs
    out = [f"{a.title} ({a.value}): the study gives none; chosen to match its Tables 1–2."
           for a in assumptions if a.anchor == "assume-geometry"]
    ei, ea = _number(attrs.get("bending_stiffness")), _number(attrs.get("axial_stiffness"))
    offset = _number(attrs.get("chamber_offset"))
    if ei and ea and offset:
        out.append(f"They set EI = {num(ei, 4)} N m², EA = {num(ea, 4)} N and "
                   f"a/EI = {num(offset / ei, 4)} 1/(N m), the rod's whole response.")
    study = cards.get("Study, Tables 1–2")
    if study is not None:
        out.append(f"So Tables 1–2 minus our rod: {study.headline}; an agreement by "
                   "construction, not a test of the rod.")
    block = data.study_block
    if block is not None and "interval" in block:
        fe, fc = block["interval"]["Fe"], block["interval"]["Fc"]
        out.append(f"The loads' interval (Fe {num(fe[0])}–{num(fe[1])} N, Fc {num(fc[0])}–"
                   f"{num(fc[1])} N) and the cubic's order {block.get('order', 3)} are the "
                   "study's.")
    return out


def predicted(data: RunData, cards: dict[str, Finding]) -> list[str]:
    """What the run computed that the study did not give it, and how it was checked.

    Parameters
    ----------
    data : RunData
        The loaded run.
    cards : dict of str to Finding
        The findings by title.

    Returns
    -------
    list of str
    """
    ok = converged_grid(data)
    out = [f"Convergence: {int(ok.sum())} of {ok.size} rod cases converged."]
    labels = (
        ("Stability", "Stability of every state"),
        ("Rod vs FEM", "Rod vs a 3D FEM of the module"),
        ("Surrogate", "The surrogates' held-out errors"),
        ("How sure: the tip's uncertainty", "How sure the tip is"),
        ("Dynamics", "Damped dynamics against the statics"),
    )
    evidence = validation.fem_evidence(data)
    worse = ("; a rod with the FEM's own stiffness is further off "
             f"({num(evidence['identified']['percent'], 3)} % of L): errors that cancel"
             if evidence["worse"] else "")
    out += [f"{label}: {cards[key].headline}{worse if key == 'Rod vs FEM' else ''}."
            for key, label in labels if key in cards]
    return out


def not_checked(data: RunData, cards: dict[str, Finding], calibration: Any) -> list[str]:
    """What the study has that this run does not reproduce, and what nothing here can check.

    Parameters
    ----------
    data : RunData
        The loaded run.
    cards : dict of str to Finding
        The findings by title.
    calibration : dict or None
        :func:`reports.calibration.section` of the run (a calibration on measured data).

    Returns
    -------
    list of str
    """
    out = ["The study's own robot: without its geometry and material no number here predicts "
           "it, and the study gives no measurement to compare with."]
    if calibration is None:
        out.append("Measured tips: this run has none (softreach calibrate fits the rod to "
                   "data).")
    if "Dynamics" not in cards:
        out.append("The study's damped PyElastica dynamics (its Fig. 3): replaced by the "
                   "direct static solution; no trajectory.nc in this run.")
    if data.validation is None:
        out.append("The rod against a 3D FEM: not run here (no validation.nc).")
    if "Stability" not in cards:
        out.append("Stability: workspace.nc has no stability variables.")
    if data.study_block is None:
        out.append("The study's Tables 1–2: fit.json has no study block.")
    return out


def section(data: RunData, assumptions: list[Assumption], cards: list[Finding | None],
            calibration: Any) -> list[dict[str, Any]]:
    """The three labelled lists of the verdict.

    Parameters
    ----------
    data : RunData
        The loaded run.
    assumptions : list of Assumption
        The run's modelling assumptions.
    cards : list of Finding or None
        The findings (None: not shown for this run).
    calibration : dict or None
        The calibration's section, None without one.

    Returns
    -------
    list of dict
        ``label`` and ``items`` of each list, in reading order.
    """
    found = _by_title(cards)
    return [
        {"label": "Calibrated to the study", "kind": "calibrated",
         "items": calibrated(data, assumptions, found)},
        {"label": "Predicted and checked", "kind": "predicted",
         "items": predicted(data, found)},
        {"label": "Not reproduced or not checkable", "kind": "open",
         "items": not_checked(data, found, calibration)},
    ]
