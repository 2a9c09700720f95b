"""The FEM validation section: the rod-vs-FEM table of every point with the summary, the
identified rod, the gain law and the bands' spreads, and the cause of the largest difference
(:func:`fem_cause`, which the card at the top of the page states too)."""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from reports.data import RunData
from reports.figures import ROD_ERRORS
from reports.html import _finite as _number
from reports.html import mm, num

VALIDATION_COLUMNS = frozenset(
    {
        "Fe",
        "Fc",
        "pressure",
        "tip_error",
        "tip_error_percent_length",
        "dofs",
        "newton_iterations",
        "load_steps",
        "wall_time",
        "converged",
        "load_fraction",
        "reason",
        "vtu_file",
        "max_principal_stretch",
    }
    | {f"{side}_{q}" for side in ("fem", "rod") for q in ("x", "y", "z", "ux", "uy", "uz")}
    | {f"diff_{a}" for a in "xyz"}
)
"""Per-point variables of ``validation.nc`` with a place of their own on the page; any other
per-point variable is shown in an extra table (files written by later versions)."""

IDENTIFIED_ATTRS = ("identified_rod", "geometric_rod", "identification_probes",
                    "identification_responses", "gain_law")
"""validation.nc attributes (JSON) shown in tables of their own."""


def _json_attr(val: Any, name: str) -> dict[str, Any]:
    try:
        return dict(json.loads(str(val.attrs.get(name, "{}"))))
    except (ValueError, TypeError):
        return {}


def _identified_rows(val: Any) -> list[dict[str, Any]]:
    """The identified rod's values beside the geometry-derived ones ([] when absent)."""
    identified, geometric = _json_attr(val, "identified_rod"), _json_attr(val, "geometric_rod")
    return [{"name": name, "units": entry.get("units", ""), "identified": entry.get("value"),
             "geometric": geometric.get(name, {}).get("value")}
            for name, entry in identified.items()]


def _gain_law_rows(val: Any) -> list[dict[str, Any]]:
    """The gain law's nodes: chamber force [N] and the two gains ([] when absent)."""
    law = _json_attr(val, "gain_law")
    if not law:
        return []
    return [{"Fc": fc, "bending": b, "axial": a} for fc, b, a in zip(
        law["chamber_force"]["value"], law["bending_gain"]["value"], law["axial_gain"]["value"],
        strict=True)]


def _band_rows(val: Any) -> list[dict[str, Any]]:
    """Per point, each rod's tip error [% of L] and its spread over the bands' variants."""
    rows = []
    for rod, name in ROD_ERRORS.items():
        if f"{name}_low" not in val:
            continue
        for p in range(val.sizes["point"]):
            rows.append({"rod": rod,
                         "Fe": float(val["Fe"].values[p]), "Fc": float(val["Fc"].values[p]),
                         "value": float(val[name].values[p]),
                         "low": float(val[f"{name}_low"].values[p]),
                         "high": float(val[f"{name}_high"].values[p])})
    return rows


def section(data: RunData) -> dict[str, Any] | None:
    """Rod-vs-FEM rows and summary.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    dict or None
        ``rows`` (every per-point variable of each point), ``extra`` (per-point variables
        without a column of their own), ``attrs``, ``identified``, ``gain_law``, ``bands``,
        ``half_model``, ``cause`` (:func:`fem_cause`), the counts ``n`` and ``converged``,
        ``max_error`` and ``mean_error`` [m], ``max_percent`` [% of L], the mesh sizes [m]
        and ``missing_vtu``; None without ``validation.nc``.
    """
    val = data.validation
    if val is None:
        return None
    keys = [str(k) for k in val.variables if val[k].dims == ("point",)]
    rows = []
    for p in range(val.sizes["point"]):
        row = {k: val[k].values[p] for k in keys}
        row["converged"] = int(row["converged"]) == 1
        row["reason"] = str(row.get("reason", ""))
        rows.append(row)
    ok = np.array([r["converged"] for r in rows], dtype=bool)
    err = val["tip_error"].values.astype(float)
    pct = (
        val["tip_error_percent_length"].values.astype(float)
        if ("tip_error_percent_length" in val)
        else np.full(err.shape, np.nan)
    )
    good = ok & np.isfinite(err)
    extra = [
        {
            "name": k,
            "units": str(val[k].attrs.get("units", "")),
            "long_name": str(val[k].attrs.get("long_name", "")),
        }
        for k in keys
        if k not in VALIDATION_COLUMNS
        and k in val.data_vars
        and np.issubdtype(val[k].dtype, np.number)
    ]
    cause = fem_cause(data)
    return {
        "rows": rows,
        "extra": extra,
        "attrs": [
            {"name": k, "value": v}
            for k, v in val.attrs.items()
            if k not in ("config", "vtu_files", "fem_geometry", *IDENTIFIED_ATTRS)
        ],
        "identified": _identified_rows(val),
        "gain_law": _gain_law_rows(val),
        "bands": _band_rows(val),
        "half_model": bool(int(val.attrs.get("half_model", 0))),
        "cause": cause,
        "evidence": evidence_text(fem_evidence(data), identified_said=bool(
            cause and cause["identified_worse"])),
        "n": len(rows),
        "converged": int(ok.sum()),
        "max_error": float(err[good].max()) if good.any() else None,
        "mean_error": float(err[good].mean()) if good.any() else None,
        "max_percent": float(np.nanmax(pct[good])) if good.any() else None,
        "mesh_size": val.attrs.get("mesh_size"),
        # files from before these attrs: the refinements were the mesh size there
        "chamber_mesh_size": val.attrs.get("chamber_mesh_size", val.attrs.get("mesh_size")),
        "corner_mesh_size": val.attrs.get("corner_mesh_size", val.attrs.get("mesh_size")),
        "missing_vtu": data.missing_vtu,
    }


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
        "identified_worse": False,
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
            f" The chamber pressure on the end cap pulls the 3D module with p·π r_i² = Fc, "
            f"about Fc·L/EA = {mm(result['pull'], 2)} mm of stretch, which the rod with "
            f'actuation = "moment" (the study\'s pure moment M = Fc·a) leaves out'
        )
        evidence = fem_evidence(data)
        ident = evidence["identified"]
        if evidence["worse"]:
            text += (
                f"; but it does not explain the difference: the rod identified from the FEM, "
                f"which has that pull, is further from it ({num(ident['percent'], 3)} % of L "
                f"at Fe = {num(ident['Fe'])} N, Fc = {num(ident['Fc'])} N)."
            )
            result["identified_worse"] = True
        else:
            text += "."
    elif result["pull"] is not None:
        text += (
            f" The rod includes the end caps' axial pull (actuation = "
            f'"{result["actuation"]}", Fc·L/EA = {mm(result["pull"], 2)} mm here), so what '
            f"remains is the FEM's own stiffness: reinforcement, caps and linking plates."
        )
    result["sentence"] = text
    return result


def fem_evidence(data: RunData) -> dict[str, Any]:
    """What the FEM's own files say about why the rod and the FEM differ (validation.nc).

    Returns
    -------
    dict
        ``ratios``: the FEM-identified rod's stiffness over the geometric rod's, by name
        (``bending``, ``axial``, ``shear``; only those both give); ``identified``: the
        identified rod's largest tip difference (``percent`` of L, ``Fe``, ``Fc`` [N]) or None;
        ``geometric``: the same of the geometric rod; ``worse``: whether the identified rod's is
        the larger (the geometric rod's agreement then partly cancels errors); ``carried``: the
        largest ratio of the
        force the FEM's end cap carries to the nominal Fc (``ratio``, ``Fc`` [N]) over the
        points with Fc > 0, or None; ``gains``: the gain law's bending gains at its ends
        (``low``, ``high`` at ``Fc_low``, ``Fc_high`` [N]) or None; ``law``: the gain-law rod's
        largest difference at the points that set none of its gains (``percent``, ``points``)
        or None.
    """
    val = data.validation
    out: dict[str, Any] = {"ratios": {}, "identified": None, "geometric": None,
                           "worse": False, "carried": None, "gains": None, "law": None}
    if val is None:
        return out
    identified, geometric = _json_attr(val, "identified_rod"), _json_attr(val, "geometric_rod")
    for name in ("bending", "axial", "shear"):
        a = _number(identified.get(name, {}).get("value"))
        b = _number(geometric.get(name, {}).get("value"))
        if a is not None and b:
            out["ratios"][name] = a / b
    ok = val["converged"].values.astype(int) == 1
    fe, fc = val["Fe"].values.astype(float), val["Fc"].values.astype(float)

    def worst(name: str, where: np.ndarray) -> dict[str, Any] | None:
        if name not in val:
            return None
        values = np.where(where, val[name].values.astype(float), np.nan)
        if not np.isfinite(values).any():
            return None
        k = int(np.nanargmax(values))
        return {"percent": float(values[k]), "Fe": float(fe[k]), "Fc": float(fc[k]),
                "points": int(np.isfinite(values).sum())}

    out["identified"] = worst("identified_tip_error_percent_length", ok)
    out["geometric"] = worst("tip_error_percent_length", ok)
    out["worse"] = bool(out["identified"] and out["geometric"]
                        and out["identified"]["percent"] > out["geometric"]["percent"])
    if "gain_law_node" in val:
        out["law"] = worst("gain_law_tip_error_percent_length",
                           ok & (val["gain_law_node"].values == 0))
    if "chamber_force_carried" in val:
        pressed = ok & (fc > 0)
        ratio = np.where(pressed, val["chamber_force_carried"].values.astype(float)
                         / np.where(pressed, fc, 1.0), np.nan)
        if np.isfinite(ratio).any():
            k = int(np.nanargmax(ratio))
            out["carried"] = {"ratio": float(ratio[k]), "Fc": float(fc[k]),
                              "force": float(val["chamber_force_carried"].values[k])}
    law = _json_attr(val, "gain_law")
    forces = law.get("chamber_force", {}).get("value")
    gains = law.get("bending_gain", {}).get("value")
    if isinstance(forces, list) and isinstance(gains, list) and len(gains) >= 2:
        out["gains"] = {"low": float(gains[0]), "high": float(gains[-1]),
                        "Fc_low": float(forces[0]), "Fc_high": float(forces[-1])}
    return out


def evidence_text(evidence: dict[str, Any], *, brief: bool = False,
                  identified_said: bool = False) -> str:
    """What the FEM's files say about the rod-vs-FEM difference (:func:`fem_evidence`), as
    sentences each led by a space ("" when they say nothing); ``brief`` for the card at the
    top of the page: the identified rod's difference and the gains, without the stiffness
    ratios and the carried force that the section states; ``identified_said`` leaves out the
    identified rod's difference (the cause's sentence, :func:`fem_cause`, gave it)."""
    text = ""
    names = {"bending": "EI", "axial": "EA", "shear": "kGA"}
    ident, worse = evidence["identified"], evidence["worse"]
    if ident is not None and not identified_said:
        text += (f" A rod identified from the FEM's small-load responses is at most "
                 f"{num(ident['percent'], 3)} % of L from it (at Fe = {num(ident['Fe'])} N, "
                 f"Fc = {num(ident['Fc'])} N)")
        text += (": further than the geometric rod, whose agreement at large load comes partly "
                 "from errors that cancel." if worse else ".")
    ratios = evidence["ratios"]
    if ratios and not brief:
        text += (" The FEM's module is not the geometric rod: the identified rod has " + ", ".join(
            f"{names[k]} ×{num(v, 3)}" for k, v in ratios.items()) + " of the geometric one.")
    carried, gains = evidence["carried"], evidence["gains"]
    if carried is not None and carried["ratio"] > 1.0 and not brief:
        text += (f" The FEM's chamber carries {num(carried['force'], 4)} N at a nominal Fc = "
                 f"{num(carried['Fc'])} N (the pressure on the deformed bore and caps).")
    if gains is not None:
        owner = ("Its" if brief else "The identified rod's") if ident is not None else "The"
        text += (f" {owner} actuation gains "
                 + ("" if brief else "that make it reach the FEM under pressure alone ")
                 + f"rise from {num(gains['low'], 3)} at Fc = {num(gains['Fc_low'])} N to "
                 f"{num(gains['high'], 3)} at {num(gains['Fc_high'])} N"
                 + ("" if brief else " (from the FEM's pure-pressure points)"))
        law = evidence["law"]
        text += (f"; with them it is at most {num(law['percent'], 2)} % of L off at the "
                 f"{law['points']} point{'s' if law['points'] != 1 else ''} that set none of "
                 "them." if law is not None else ".")
    return text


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


def fem_decisions(data: RunData) -> list[dict[str, str]]:
    """The decisions on the FEM check that every page states (``title``, ``text``), each with
    what this run's validation.nc shows of it when it has one.

    The mesh stays at 3 mm with its stated error, the smeared hoop is a labelled
    simplification whose modulus is a band input, the gain-law rod counts as validated where
    it set no gain, and the ten-times speed goal is withdrawn on this machine (the numbers are
    those of docs/femcheck.md, not of the run).

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    list of dict
    """
    val = data.validation
    mesh = (
        "The default 3 mm mesh stays. It is not converged: at the hardest point of the "
        "default study, (Fe, Fc) = (6, 10) N, its tip is 2.2 % of |u| from the converged one; "
        "the fine-mesh preset (walls 1.5 mm, edges 0.75 mm, 6.5 times the unknowns) moved the "
        "rod-vs-FEM differences by at most 0.34 % of L, at about 30 times the cost "
        "(docs/femcheck.md, Limits: stated, not computed here)."
    )
    if val is not None and _number(val.attrs.get("mesh_size")) is not None:
        mesh += f" This run's mesh: {mm(val.attrs['mesh_size'])} mm."
    hoop = (
        "The FEM's smeared, tension-only hoop fibres are a labelled simplification: they stand "
        "for the rings or winding of a real module, and their modulus moves the bending by "
        "about 10 % (docs/femcheck.md). That modulus is an input of the FEM's band "
        "([fem.bands], fem.hoop_modulus)."
    )
    if val is not None:
        inputs = band_inputs(val)
        hoop += (
            f" In this run the band spans {', '.join(inputs)}."
            if "tip_error_percent_length_low" in val
            else " In this run [fem.bands] is off: the band was not computed."
        )
    gain = (
        "The rod with the FEM's gain law counts as validated only at the points that set "
        "none of its gains. Its gains come from the FEM's pure-pressure points (Fe = 0, "
        "Fc > 0), where it matches the FEM's tip by construction."
    )
    if val is not None and "gain_law_node" in val:
        nodes = int((val["gain_law_node"].values == 1).sum())
        gain += (f" In this run {nodes} of {val.sizes.get('point', 0)} points set a gain and "
                 "are not counted.")
    speed = (
        "The goal of a ten times faster FEM is withdrawn on this machine: the hardest point "
        "takes about a minute and the five default points about 90 s at 3 mm on its two "
        "cores, and what is left is the direct solver's factorisations and the Newton "
        "iterations of the pressure path (docs/femcheck.md, Where the time goes)."
    )
    return [
        {"title": "Mesh", "text": mesh},
        {"title": "Smeared hoop", "text": hoop},
        {"title": "Gain law", "text": gain},
        {"title": "Speed", "text": speed},
    ]


def band_inputs(val: Any) -> list[str]:
    """``fem.hoop_modulus = 5e+06–2e+07`` for each input of ``[fem.bands]`` (validation.nc
    ``band_inputs``), the extra mesh sizes in mm; ["the uncertain FEM inputs"] when unnamed."""
    shown = []
    for key, value in _json_attr(val, "band_inputs").items():
        values = [v for v in (value if isinstance(value, list) else [value])
                  if _number(v) is not None]
        if key == "fem.mesh_size":
            if values:
                shown.append(f"mesh sizes {', '.join(mm(v) for v in values)} mm")
        elif len(values) == 2:
            shown.append(f"{key} = {num(values[0], 3)}–{num(values[1], 3)}")
        else:
            shown.append(str(key))
    return shown or ["the uncertain FEM inputs"]
