"""The uncertainty budget: how sure the tip is, source by source, and which source dominates.

Each source is a half width of the tip in metres and in % of the robot's length L, taken at
the case where it is largest, with where that is:

- parameters: half of ``u_high - u_low`` of workspace.nc's ``[uncertainty]`` band, the larger
  of x and z, largest over the grid;
- model form: the rod-vs-FEM tip difference (validation.nc ``tip_error``), largest over the
  converged points; with the discrepancy model (validation.nc ``discrepancy``), also what is
  left after its correction, ``z * sd`` at the level of its leave-one-out check (1.96 sd at
  95 %), largest over its grid, and that check's coverage;
- FEM mesh: a stated fact of the mesh study (docs/femcheck.md), not computed here;
- FEM band: half the spread ``(high - low) / 2`` of ``tip_error_percent_length`` over
  ``[fem.bands]``' variants, largest over the points;
- surrogate: the polynomials' conformal interval (fit.json ``conformal``).

A source the run did not assess is listed as not assessed, with what would assess it: it may
be larger than every source that was. Nothing here solves: every number is read from, or is
arithmetic on, the run's files (the mesh's, stated, excepted).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any

import numpy as np

from reports.data import RunData
from reports.grids import converged_grid, output_on_grid
from reports.html import _finite as _number
from reports.html import mm, num
from reports.page.inverse_budget import chamber_force_spread
from reports.page.validation import band_inputs

LEVEL = 0.95
"""Level of every interval when the file does not say (the pipelines' default)."""

MESH_ERROR_PERCENT_U = 2.2
"""The default 3 mm mesh's tip error at the hardest point of the default study, in % of |u|
(docs/femcheck.md, "Limits": 2.17 % from the Richardson limit of the refined family)."""

MESH_SHIFT_PERCENT_L = 0.34
"""The most the fine-mesh preset moved a rod-vs-FEM difference of the default study, in % of L
(docs/femcheck.md, "Limits": 0.10 % geometric rod, 0.34 % identified rod, 0.03 % gain law)."""

MESH_SOURCE = "docs/femcheck.md"

PARAMETER_HINT = (
    'add an [uncertainty] section to the config (e.g. samples = 64 and "robot.bending_gain" '
    "= { normal = [1.0, 0.05] }, or from = a calibration's file) and sweep again"
)


@dataclass(frozen=True)
class Source:
    """One source of the tip's uncertainty, as the budget shows it.

    Attributes
    ----------
    key : str
        ``parameters``, ``model_form``, ``fem_mesh``, ``fem_band`` or ``surrogate``.
    name : str
        Its name on the page.
    assessed : bool
        The run's files assess it (a stated source is not assessed by them).
    half_width : float or None
        Its size at the case where it is largest [m] (None when not assessed, or stated in %
        of L only).
    percent : float or None
        The same in % of L.
    where : str
        Where it is largest ("Fe = 6 N, Fc = 10 N, in z"), or why no case is named.
    what : str
        What the number is and which file it comes from.
    missing : str
        Why it is not assessed ("not assessed: no FEM check", "not run ([fem.bands] is
        off)"; "" when assessed).
    hint : str
        What would assess it ("" when assessed or nothing to say).
    notes : list of str
        Further sentences: coverage, what is left after a correction, checks.
    stated : bool
        A number stated from a study of the default module (with its source), not from files.
    plus_minus : bool
        The number is a half width (±), not a difference.
    """

    key: str
    name: str
    assessed: bool
    half_width: float | None = None
    percent: float | None = None
    where: str = ""
    what: str = ""
    missing: str = ""
    hint: str = ""
    notes: list[str] = field(default_factory=list)
    stated: bool = False
    plus_minus: bool = True

    @property
    def ranked(self) -> bool:
        """Counted for the dominant source: assessed from the files, with a size in metres."""
        return self.assessed and not self.stated and self.half_width is not None

    @property
    def reason(self) -> str:
        """``missing`` without its "not assessed: " (for a list of sources not assessed)."""
        return self.missing.removeprefix("not assessed: ")


def _json_attr(attrs: Any, name: str) -> Any:
    """A JSON attribute decoded, None when absent or not JSON."""
    raw = attrs.get(name)
    if raw is None:
        return None
    try:
        return json.loads(str(raw))
    except (TypeError, ValueError):
        return None


def _percent_text(level: object) -> str:
    """``95 %`` for a level of 0.95."""
    value = _number(level)
    return f"{100 * (value if value is not None else LEVEL):g} %"


def _where(fe: float, fc: float, axis: str | None = None) -> str:
    text = f"Fe = {num(fe)} N, Fc = {num(fc)} N"
    return text + (f", in {axis}" if axis else "")


def robot_length(data: RunData) -> float | None:
    """The robot's length L [m]: workspace.nc ``length``, else validation.nc ``length``."""
    length = _number(data.workspace.attrs.get("length"))
    if length is None and data.validation is not None:
        length = _number(data.validation.attrs.get("length"))
    return length if length and length > 0 else None


def _of_length(value: float | None, length: float | None) -> float | None:
    return None if value is None or length is None else 100.0 * value / length


def has_parameter_band(data: RunData) -> bool:
    """workspace.nc has the x and z bands of ``[uncertainty]``."""
    return all(f"u{a}_{s}" in data.workspace for a in "xz" for s in ("low", "high"))


def band_sentence(data: RunData) -> str:
    """``the tip's 95 % band over 64 drawn robots of robot.bending_gain`` ("" without
    workspace.nc's ``[uncertainty]`` band), for the sentence of what was computed."""
    if not has_parameter_band(data):
        return ""
    spec = _json_attr(data.workspace.attrs, "uncertainty")
    spec = spec if isinstance(spec, dict) else {}
    inputs = _json_attr(data.workspace.attrs, "uncertainty_inputs")
    text = f"the tip's {_percent_text(spec.get('level', LEVEL))} band over "
    text += f"{spec['samples']} drawn robots" if spec.get("samples") else "drawn robots"
    if isinstance(inputs, list) and inputs:
        text += " of " + ", ".join(str(k) for k in inputs)
    return text


def parameters(data: RunData, length: float | None) -> tuple[Source, list[dict[str, Any]]]:
    """The band over the uncertain inputs (workspace.nc ``[uncertainty]``), and the check that
    it holds the nominal tip.

    Returns
    -------
    Source, list of dict
        The source, and the checks (``text``, ``ok``).
    """
    name = "parameters"
    if not has_parameter_band(data):
        return Source("parameters", name, False,
                      missing="not assessed: no [uncertainty] in the config",
                      hint=PARAMETER_HINT), []
    ws = data.workspace
    half = {a: 0.5 * (output_on_grid(data, f"u{a}_high") - output_on_grid(data, f"u{a}_low"))
            for a in "xz"}
    larger = np.fmax(half["x"], half["z"])
    if not np.isfinite(larger).any():
        return Source("parameters", name, False,
                      missing="not assessed: the [uncertainty] band is NaN at every case (no "
                              "drawn robot converged)"), []
    i, j = np.unravel_index(int(np.nanargmax(larger)), larger.shape)
    axis = "x" if not half["z"][i, j] > half["x"][i, j] else "z"
    spec = _json_attr(ws.attrs, "uncertainty") or {}
    inputs = _json_attr(ws.attrs, "uncertainty_inputs")
    level = spec.get("level", LEVEL) if isinstance(spec, dict) else LEVEL
    samples = spec.get("samples") if isinstance(spec, dict) else None
    drawn = f"{samples} drawn robots" if samples else "the drawn robots"
    if isinstance(inputs, list) and inputs:
        drawn += " of " + ", ".join(str(k) for k in inputs)
    fe, fc = ws["Fe"].values.astype(float), ws["Fc"].values.astype(float)
    width = float(larger[i, j])
    notes = []
    if "converged_fraction" in ws:
        share = output_on_grid(data, "converged_fraction")
        if np.isfinite(share).any() and np.nanmin(share) < 1.0:
            k, m = np.unravel_index(int(np.nanargmin(share)), share.shape)
            notes.append(f"Only {num(100 * share[k, m], 3)} % of the drawn robots converged at "
                         f"{_where(fe[k], fc[m])}; the band is over those.")
    if "stable_fraction" in ws:
        stable = output_on_grid(data, "stable_fraction")
        if np.isfinite(stable).any() and np.nanmin(stable) < 1.0:
            k, m = np.unravel_index(int(np.nanargmin(stable)), stable.shape)
            notes.append(f"Only {num(100 * stable[k, m], 3)} % of the drawn robots are "
                         f"certified stable at {_where(fe[k], fc[m])}.")
    fixed = _json_attr(ws.attrs, "uncertainty_fixed")
    if isinstance(fixed, list) and fixed:
        notes.append("Kept at their values (undetermined by the calibration): "
                     + ", ".join(str(k) for k in fixed) + ".")
    source = Source(
        "parameters", name, True, width, _of_length(width, length),
        _where(fe[i], fc[j], axis),
        f"half of u_high − u_low, the {_percent_text(level)} band of the tip over {drawn} "
        "(workspace.nc ux_low … uz_high), the larger of x and z",
        notes=notes,
    )
    return source, [_band_holds_nominal(data)]


def _band_holds_nominal(data: RunData) -> dict[str, Any]:
    """How many converged cases have the nominal ux and uz inside their band."""
    ok = converged_grid(data)  # and a band: NaN where no drawn robot converged
    inside = ok.copy()
    for a in "xz":
        value = output_on_grid(data, f"u{a}")
        low, high = output_on_grid(data, f"u{a}_low"), output_on_grid(data, f"u{a}_high")
        ok &= np.isfinite(low) & np.isfinite(high)
        tol = 1e-12 * np.fmax(np.abs(low), np.abs(high))  # a band of zero width
        inside &= (low - tol <= value) & (value <= high + tol)
    count, total = int((inside & ok).sum()), int(ok.sum())
    text = (f"The nominal tip (workspace.nc ux, uz) lies inside the parameter band at {count} "
            f"of {total} converged cases")
    if count < total:
        text += (": outside it the nominal robot sits at the edge of the drawn ones (a skewed "
                 "input, or too few samples)")
    return {"text": text + ".", "ok": count == total}


def model_form(data: RunData, length: float | None) -> tuple[Source, list[dict[str, Any]]]:
    """The geometric rod's tip difference from the FEM and, with the discrepancy model, what
    is left after its correction."""
    name = "model form"
    val = data.validation
    if val is None:
        return Source("model_form", name, False,
                      missing="not assessed: no FEM check, no validation.nc",
                      hint="set [fem] enabled = true, or run softreach validate"), []
    err = val["tip_error"].values.astype(float)
    ok = (val["converged"].values.astype(int) == 1) & np.isfinite(err)
    if not ok.any():
        return Source("model_form", name, False,
                      missing="not assessed: no FEM point converged"), []
    p = int(np.argmax(np.where(ok, err, -np.inf)))
    percent = None
    if "tip_error_percent_length" in val:
        percent = _number(val["tip_error_percent_length"].values[p])
    if percent is None:
        percent = _of_length(float(err[p]), length)
    notes, checks = _discrepancy(data, length)
    source = Source(
        "model_form", name, True, float(err[p]), percent,
        _where(float(val["Fe"].values[p]), float(val["Fc"].values[p])),
        f"the geometric rod against the 3D FEM: their largest tip difference |u_FEM − u_rod| "
        f"over the {int(ok.sum())} converged FEM points (validation.nc tip_error)",
        plus_minus=False,
        notes=notes,
    )
    return source, checks


def discrepancy(data: RunData, length: float | None) -> dict[str, Any] | None:
    """The discrepancy model of validation.nc (FEM minus rod over the grid): its largest
    ``z * sd`` [m] (``half_width``, % of L ``percent``, at ``Fe``, ``Fc``, in ``axis``), its
    ``level``, ``method`` and leave-one-out ``points`` and ``coverage``; None without it."""
    val = data.validation
    if val is None:
        return None
    spec = _json_attr(val.attrs, "discrepancy")
    spec = spec if isinstance(spec, dict) else {}
    outputs = spec.get("outputs") if isinstance(spec.get("outputs"), list) else ["ux", "uz"]
    sds = {str(o): val[f"discrepancy_{o}_sd"] for o in outputs if f"discrepancy_{o}_sd" in val
           and set(val[f"discrepancy_{o}_sd"].dims) == {"grid_Fe", "grid_Fc"}}
    if not sds:
        return None
    loo = spec.get("loo") if isinstance(spec.get("loo"), dict) else {}
    level = _number(loo.get("level")) or LEVEL
    z = NormalDist().inv_cdf(0.5 * (1.0 + level))
    best: dict[str, Any] | None = None
    for output, sd in sds.items():
        grid = sd.transpose("grid_Fe", "grid_Fc")
        values = z * grid.values.astype(float)
        fe, fc = (grid[d].values.astype(float) if d in grid.coords  # the grid's loads [N]
                  else np.full(n, np.nan) for d, n in zip(grid.dims, values.shape, strict=True))
        if not np.isfinite(values).any():
            continue
        i, j = np.unravel_index(int(np.nanargmax(values)), values.shape)
        if best is None or values[i, j] > best["half_width"]:
            best = {"half_width": float(values[i, j]),
                    "Fe": float(fe[i]), "Fc": float(fc[j]),
                    "axis": output.removeprefix("u")}
    if best is None:
        return None
    return {**best, "percent": _of_length(best["half_width"], length), "level": level,
            "z": z, "method": str(spec.get("method", "")),
            "points": loo.get("points"), "coverage": _number(loo.get("coverage"))}


def _discrepancy(data: RunData, length: float | None) -> tuple[list[str], list[dict[str, Any]]]:
    """The model-form source's sentence on the discrepancy model, and the check that the
    corrected band holds the corrected tip."""
    found = discrepancy(data, length)
    if found is None:
        return [], []
    text = corrected_sentence(found, brief=False)
    return [text], _corrected_checks(data)


def corrected_sentence(found: dict[str, Any], *, brief: bool) -> str:
    """What the discrepancy model (:func:`discrepancy`) leaves of the model form, and its
    leave-one-out coverage; ``brief`` for the card (no method, sd or place)."""
    pct = f" = {num(found['percent'], 2)} % of L" if found["percent"] is not None else ""
    level = _percent_text(found["level"])
    if brief:
        text = f"Corrected by the discrepancy model, ± {mm(found['half_width'], 2)} mm{pct} is left"
    else:
        method = found["method"].split(" (")[0].split(":")[0] if found["method"] else ""
        text = (f"Corrected by the discrepancy model (FEM minus rod over the grid, validation.nc "
                f"discrepancy_*{', ' + method if method else ''}): "
                f"± {mm(found['half_width'], 2)} mm{pct} is left")
    text += f" at {level}"
    if not brief:
        text += (f" ({num(found['z'], 3)} sd), largest at "
                 f"{_where(found['Fe'], found['Fc'], found['axis'])}")
    if found["coverage"] is not None:
        points = f" of {found['points']} FEM points" if found["points"] else ""
        text += (f"; its leave-one-out intervals cover {num(100 * found['coverage'], 3)} %"
                 f"{points}" + ("" if brief else f" (aimed at {level})"))
    return text + "."


def _corrected_checks(data: RunData) -> list[dict[str, Any]]:
    """The FEM-corrected band holds the corrected tip, for each output that has one."""
    val = data.validation
    assert val is not None
    checks = []
    for output in ("ux", "uy", "uz"):
        names = [f"corrected_{output}{s}" for s in ("", "_low", "_high")]
        if not all(n in val for n in names):
            continue
        value, low, high = (val[n].values.astype(float) for n in names)
        finite = np.isfinite(value) & np.isfinite(low) & np.isfinite(high)
        inside = int((finite & (low <= value) & (value <= high)).sum())
        checks.append({"text": f"The FEM-corrected {output} (validation.nc corrected_{output}) "
                               f"lies inside its band at {inside} of {int(finite.sum())} grid "
                               "cases.", "ok": inside == int(finite.sum())})
    return checks


def fem_mesh() -> Source:
    """The FEM mesh's error: a stated fact of the mesh study, not computed from the files."""
    return Source(
        "fem_mesh", "FEM mesh", False, None, MESH_SHIFT_PERCENT_L,
        "the hardest point of the default study, Fe = 6 N, Fc = 10 N",
        f"stated, not computed: the default 3 mm mesh's tip is {num(MESH_ERROR_PERCENT_U)} % "
        f"of |u| from the converged one there; the fine-mesh preset moved the rod-vs-FEM "
        f"differences by at most {num(MESH_SHIFT_PERCENT_L)} % of L ({MESH_SOURCE}, Limits)",
        stated=True, plus_minus=False,
    )


def fem_band(data: RunData, length: float | None) -> Source:
    """Half the spread of the geometric rod's tip error over ``[fem.bands]``' variants."""
    name = "FEM reinforcement band"
    val = data.validation
    if val is None:
        return Source("fem_band", name, False, missing="not run (no FEM check)")
    low_name, high_name = "tip_error_percent_length_low", "tip_error_percent_length_high"
    if low_name not in val or high_name not in val:
        return Source("fem_band", name, False, missing="not run ([fem.bands] is off)",
                      hint="set [fem.bands] enabled = true")
    spread = 0.5 * (val[high_name].values.astype(float) - val[low_name].values.astype(float))
    spread = np.where(val["converged"].values.astype(int) == 1, spread, np.nan)
    if not np.isfinite(spread).any():
        return Source("fem_band", name, False,
                      missing="not assessed: no converged FEM point has a band")
    p = int(np.nanargmax(spread))
    percent = float(spread[p])
    over = ", ".join(band_inputs(val))
    variants = val.sizes.get("variant", 0)
    variants_text = f"its {variants} variants" if variants else "its variants"
    return Source(
        "fem_band", name, True, None if length is None else percent * length / 100.0, percent,
        _where(float(val["Fe"].values[p]), float(val["Fc"].values[p])),
        "half the spread (high − low) / 2 of the rod-vs-FEM tip error over the nominal FEM "
        f"and {variants_text} of {over} (validation.nc "
        "tip_error_percent_length_low, _high)",
    )


def conformal_blocks(fit: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
    """fit.json's ``conformal`` block of each output (of a fit of several groups, the group
    whose ``half_width_max`` is largest), by output name."""
    if fit is None:
        return {}
    groups = fit.get("fits") if isinstance(fit.get("fits"), list) else [fit]
    blocks: dict[str, dict[str, Any]] = {}
    for group in groups:
        outputs = group.get("outputs") if isinstance(group, dict) else None
        for name, out in (outputs or {}).items():
            block = out.get("conformal") if isinstance(out, dict) else None
            if not isinstance(block, dict) or _number(block.get("half_width_max")) is None:
                continue
            if name not in blocks or block["half_width_max"] > blocks[name]["half_width_max"]:
                blocks[name] = block
    return blocks


def method_words(method: str) -> str:
    """A fit.json ``conformal`` block's ``method`` in words.

    Examples
    --------
    >>> method_words("split"), method_words("jackknife+")
    ('split conformal on check cases drawn in the box', 'jackknife+ of the grid')
    """
    return {"split": "split conformal on check cases drawn in the box",
            "jackknife+": "jackknife+ of the grid"}.get(method, method or "an unnamed method")


def surrogate_rows(data: RunData) -> list[dict[str, Any]]:
    """One row per output with a conformal block: ``name``, ``level``, ``mean``, ``max`` [m],
    held-out ``cases`` and ``coverage`` [1] (None when not checked)."""
    rows = []
    for name, block in conformal_blocks(data.fit).items():
        held = block.get("held_out") if isinstance(block.get("held_out"), dict) else {}
        rows.append({"name": name, "level": _number(block.get("level")) or LEVEL,
                     "method": str(block.get("method", "")),
                     "mean": _number(block.get("half_width_mean")),
                     "max": _number(block.get("half_width_max")),
                     "cases": held.get("cases"), "coverage": _number(held.get("coverage"))})
    return rows


def surrogate(data: RunData, length: float | None) -> tuple[Source, list[dict[str, Any]]]:
    """The polynomials' conformal interval against the rod (fit.json ``conformal``)."""
    name = "surrogate"
    if data.fit is None:
        return Source("surrogate", name, False, missing="not assessed: no fit.json",
                      hint="run softreach fit"), []
    rows = [r for r in surrogate_rows(data) if r["name"] in ("ux", "uz")] or surrogate_rows(data)
    if not rows:
        return Source("surrogate", name, False,
                      missing="not assessed: fit.json has no conformal block",
                      hint="a fit of an older softreach: run softreach fit again"), []
    worst = max(rows, key=lambda r: r["max"])
    level = _percent_text(worst["level"])
    each = "; ".join(f"{r['name']} ± {mm(r['max'], 2)} mm at most (mean {mm(r['mean'], 2)} mm)"
                     for r in rows)
    covered = [f"{r['name']} {num(100 * r['coverage'], 3)} % of {r['cases']}" for r in rows
               if r["coverage"] is not None and r["cases"]]
    notes = [f"Held-out cases inside the interval: {', '.join(covered)} (aimed at {level})."
             ] if covered else []
    checks = [{"text": f"The surrogate's {level} interval of {r['name']} covers "
                       f"{num(100 * r['coverage'], 3)} % of its {r['cases']} held-out cases.",
               "ok": r["coverage"] >= r["level"] - 1.0 / r["cases"]}
              for r in rows if r["coverage"] is not None and r["cases"]]
    where = (f"anywhere in the box, in {worst['name'].removeprefix('u')} (one width)"
             if worst["method"] == "split" else
             f"its widest fitted case, in {worst['name'].removeprefix('u')} (fit.json gives the "
             "width, not the case)")
    source = Source(
        "surrogate", name, True, worst["max"], _of_length(worst["max"], length), where,
        f"the polynomial against the rod: half its {level} prediction interval by "
        f"{method_words(worst['method'])} (fit.json conformal): {each}",
        notes=notes,
    )
    return source, checks


def section(data: RunData) -> dict[str, Any]:
    """The uncertainty budget of the run.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict
        ``sources`` (list of :class:`Source`: parameters, model form, FEM mesh, FEM band,
        surrogate), ``dominant`` (the ranked source of the largest half width, or None),
        ``not_assessed`` (the sources the files do not assess, the stated mesh excepted),
        ``length`` [m] (or None), ``discrepancy`` (:func:`discrepancy`), ``surrogate``
        (:func:`surrogate_rows`), ``checks`` (``text``, ``ok``) and ``inverse`` (each
        source's spread of the chamber force a target x needs,
        :func:`reports.page.inverse_budget.chamber_force_spread`).
    """
    length = robot_length(data)
    params, checks = parameters(data, length)
    form, form_checks = model_form(data, length)
    surr, surr_checks = surrogate(data, length)
    sources = [params, form, fem_mesh(), fem_band(data, length), surr]
    ranked = [s for s in sources if s.ranked]
    dominant = max(ranked, key=lambda s: s.half_width or 0.0) if ranked else None
    ux_block = conformal_blocks(data.fit).get("ux")
    inverse = chamber_force_spread(
        data, _number(ux_block.get("half_width_max")) if ux_block else None)
    return {
        "inverse": inverse,
        "sources": sources,
        "dominant": dominant,
        "not_assessed": [s for s in sources if not s.assessed and not s.stated],
        "length": length,
        "discrepancy": discrepancy(data, length),
        "surrogate": surrogate_rows(data),
        "checks": checks + form_checks + surr_checks,
    }


def _size(source: Source) -> str:
    """``3.47 mm = 3.2 % of L`` (or the part that is known)."""
    parts = []
    sign = "± " if source.plus_minus else ""
    if source.half_width is not None:
        parts.append(f"{sign}{mm(source.half_width, 3)} mm")
        sign = ""
    if source.percent is not None:
        parts.append(f"{sign}{num(source.percent, 2)} % of L")
    return " = ".join(parts) if parts else "size not known (no length L)"


def finding_text(budget: dict[str, Any]) -> tuple[str, str, bool]:
    """Headline, meaning and warning flag of the budget's card at the top of the page."""
    dominant = budget["dominant"]
    missing = budget["not_assessed"]
    if dominant is None:
        headline = "no source of the tip's uncertainty assessed"
    else:
        headline = f"largest: {dominant.name}, {_size(dominant)} at {dominant.where}"
    sentences = []
    others = sorted((s for s in budget["sources"] if s.ranked and s is not dominant),
                    key=lambda s: -(s.half_width or 0.0))
    if others:
        sentences.append("Beside it: " + "; ".join(
            f"{s.name} {_size(s)}" for s in others) + ".")
    found = budget.get("discrepancy")
    if dominant is not None and dominant.key == "model_form" and found is not None:
        sentences.append(corrected_sentence(found, brief=True))
    if missing:
        sentences.append("Not assessed, so possibly larger: " + "; ".join(
            f"{s.name} — {s.reason}" for s in missing)
            + ".")
    forces = {k: v for k, v in budget.get("inverse", {}).items() if v is not None}
    if forces:
        key = max(forces, key=lambda k: forces[k]["force"])
        name = next(s.name for s in budget["sources"] if s.key == key)
        sentences.append(
            f"For the inverse (the chamber force a target x needs): largest {name}, "
            f"± {num(forces[key]['force'], 2)} N at {forces[key]['where']}, to first order.")
    bad = dominant is None or any(s.key in ("parameters", "model_form") for s in missing)
    return headline, " ".join(sentences), bad
