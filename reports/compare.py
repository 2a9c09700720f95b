"""``softreach compare``: several runs (or the robots of one study) side by side on one page.

A *member* is one robot: a run folder of a two-axis study, or one value of the robot axes of
a study over more axes (each combination of the axes that are not the fit's two inputs). The
page overlays the members' tip workspaces (the study's Fig. 4B), lists their fitted
coefficients side by side, gives the tip differences against the first member on the grid
points they share, and, for the members of one robot axis, draws each term's contribution,
the fit error and the linear share against the axis value.

The package never runs a solver: every number comes from the runs' ``workspace.nc`` and
``fit.json`` (schemas in ``docs/CONTRACTS.md``).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr
from jinja2 import Environment, StrictUndefined, select_autoescape
from matplotlib.figure import Figure

from reports.errors import ReportError
from reports.figures import FORMATS, MM, PALETTE, save
from reports.files import FIT, REPORT_INDEX, WORKSPACE
from reports.html import mm, num

#: Dims of a workspace that are no study axes.
NOT_AXES = ("node", "xyz")
#: Members drawn with their own colour; more share the palette cyclically.
COLOURS = list(PALETTE.values())


@dataclass(frozen=True)
class Member:
    """One robot of the comparison: its label, run folder, robot-axis values and data."""

    label: str
    run: Path
    at: dict[str, float]
    workspace: xr.Dataset  # over the two inputs only
    fit: dict[str, Any] | None  # the two-axis fit of this robot, if the run has fit.json
    inputs: tuple[str, str]


def _inputs(dataset: xr.Dataset, fit: dict[str, Any] | None) -> tuple[str, str]:
    if fit is not None and isinstance(fit.get("inputs"), list) and len(fit["inputs"]) == 2:
        return tuple(fit["inputs"])
    dims = [d for d in dataset["ux"].dims if d not in NOT_AXES]
    chamber = next((d for d in ("Fc", "Fc1", "pressure1") if d in dims), None)
    if "Fe" not in dims or chamber is None:
        raise ReportError("workspace dims", dims, "an Fe and a chamber-1 axis to compare over")
    return "Fe", chamber


def _group_fit(fit: dict[str, Any] | None, at: dict[str, float]) -> dict[str, Any] | None:
    if fit is None:
        return None
    if "fits" not in fit:
        return fit if not at else None
    for group in fit["fits"]:
        if all(math.isclose(group["at"].get(k, math.nan), v) for k, v in at.items()):
            return {**fit, **group}
    return None


def load_members(runs: list[Path]) -> list[Member]:
    """The members of the runs, in the order given (a run's robots in C order of its axes)."""
    members = []
    for run in runs:
        workspace_path = run / WORKSPACE
        if not workspace_path.is_file():
            raise ReportError("RUN", str(run), f"a run folder with {WORKSPACE}")
        try:
            dataset = xr.load_dataset(workspace_path)
        except (OSError, ValueError) as error:
            raise ReportError(
                "RUN", str(workspace_path), f"a readable netCDF file ({error})"
            ) from None
        fit = None
        if (run / FIT).is_file():
            try:
                fit = json.loads((run / FIT).read_text())
            except (OSError, json.JSONDecodeError) as error:
                raise ReportError("RUN", str(run / FIT), f"readable JSON ({error})") from None
        inputs = _inputs(dataset, fit)
        others = [d for d in dataset["ux"].dims if d not in (*NOT_AXES, *inputs)]
        for index in itertools.product(*(range(dataset.sizes[d]) for d in others)):
            at = {d: float(dataset[d].values[i]) for d, i in zip(others, index, strict=True)}
            part = dataset.isel(dict(zip(others, index, strict=True)))
            label = run.name + "".join(f" {k}={v:g}" for k, v in at.items())
            members.append(Member(label, run, at, part, _group_fit(fit, at), inputs))
    if len(runs) == 1 and len(members) > 1:  # one study's robots: their axis values say it
        members = [dataclasses.replace(m, label=m.label.split(" ", 1)[1]) for m in members]
    if len(members) < 2:
        raise ReportError(
            "RUN",
            [str(r) for r in runs],
            "two or more robots: two runs, or a run with a robot axis",
        )
    return members


def _save(fig: Figure, stem: Path) -> dict[str, str]:
    """The figure in every format (:func:`reports.figures.save`), by format: file name."""
    save(fig, stem.with_suffix(".png"))
    return {fmt: stem.with_suffix(f".{fmt}").name for fmt in FORMATS}


def _colour(k: int) -> str:
    return COLOURS[k % len(COLOURS)]


def workspace_figure(members: list[Member], stem: Path) -> dict[str, str]:
    """Overlaid tip workspaces in the x-z plane (the study's Fig. 4B): each member's outline
    (the image of its grid's border) and its lines of constant tip load."""
    fig = Figure(figsize=(6.4, 4.8))
    ax = fig.add_subplot()
    for k, m in enumerate(members):
        first, second = m.inputs
        ws = m.workspace.transpose(first, second, ...)
        x, z = ws["x"].values * MM, ws["uz"].values * MM
        colour = _colour(k)
        for row in range(x.shape[0]):
            ax.plot(x[row], z[row], color=colour, lw=0.6, alpha=0.6)
        border = np.concatenate(
            [
                np.c_[x[0], z[0]],
                np.c_[x[:, -1], z[:, -1]],
                np.c_[x[-1, ::-1], z[-1, ::-1]],
                np.c_[x[::-1, 0], z[::-1, 0]],
            ]
        )
        ax.fill(border[:, 0], border[:, 1], color=colour, alpha=0.12, lw=0)
        ax.plot(border[:, 0], border[:, 1], color=colour, lw=1.4, label=m.label)
    ax.set_xlabel("tip $x$ [mm]")
    ax.set_ylabel("tip $u_z$ [mm]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, loc="best")
    ax.set_title("Tip workspaces (lines: constant tip load)", fontsize=9)
    return _save(fig, stem)


def differences(members: list[Member]) -> list[dict[str, Any]]:
    """Tip distance of each member from the first on the grid points both have [m]."""
    reference = members[0]
    rows = []
    for m in members[1:]:
        first, second = m.inputs
        a = reference.workspace
        b = m.workspace
        if reference.inputs != m.inputs:
            rows.append({"label": m.label, "shared": 0, "rms": None, "max": None})
            continue
        a, b = xr.align(a[["x", "y", "z"]], b[["x", "y", "z"]], join="inner")
        shared = int(a[first].size * a[second].size)
        if not shared:
            rows.append({"label": m.label, "shared": 0, "rms": None, "max": None})
            continue
        distance = np.sqrt(sum((a[c] - b[c]) ** 2 for c in "xyz")).values
        rows.append(
            {
                "label": m.label,
                "shared": shared,
                "rms": float(np.sqrt(np.nanmean(distance**2))),
                "max": float(np.nanmax(distance)),
            }
        )
    return rows


def coefficient_table(members: list[Member], output: str) -> dict[str, Any] | None:
    """Terms and each member's monomial coefficients of ``output`` (None without fits)."""
    fits = [m.fit["outputs"].get(output) if m.fit else None for m in members]
    if any(f is None for f in fits):
        return None
    longest = max(fits, key=lambda f: len(f["terms"]))
    rows = []
    for k, term in enumerate(longest["terms"]):
        rows.append(
            {
                "term": term,
                "values": [
                    f["coefficients"][k] if k < len(f["coefficients"]) else None for f in fits
                ],
            }
        )
    return {
        "output": output,
        "rows": rows,
        "rmse": [f.get("rmse") for f in fits],
        "linear_share": [f.get("linear_share") for f in fits],
        "order": [f.get("order") for f in fits],
    }


def _box(member: Member) -> tuple[float, float]:
    first, second = member.inputs
    return float(np.max(np.abs(member.workspace[first]))), float(
        np.max(np.abs(member.workspace[second]))
    )


def trend_figure(members: list[Member], axis: str, units: str, stem: Path) -> dict[str, str]:
    """Against one robot axis: each term's largest contribution over the box
    ``|c_ij| Fe_max^i Fc_max^j`` [mm] per output, the order-3 fit error, the linear share."""
    values = np.array([m.at[axis] for m in members])
    outputs = [o for o in ("ux", "uz") if all(m.fit and o in m.fit["outputs"] for m in members)]
    fig = Figure(figsize=(4.2 * (len(outputs) + 2), 3.6))
    for k, output in enumerate(outputs):
        ax = fig.add_subplot(1, len(outputs) + 2, k + 1)
        fits = [m.fit["outputs"][output] for m in members]
        terms = fits[0]["terms"]
        for t, term in enumerate(terms[1:], start=1):
            size = []
            for m, f in zip(members, fits, strict=True):
                top_a, top_b = _box(m)
                i, j = _exponents(term, m.inputs)
                size.append(abs(f["coefficients"][t]) * top_a**i * top_b**j * MM)
            ax.semilogy(
                values,
                size,
                marker="o",
                ms=3,
                lw=1,
                color=_colour(t),
                ls="-" if sum(_exponents(term, members[0].inputs)) == 1 else "--",
                label=term,
            )
        ax.set_title(f"{output}: term size over the box [mm]", fontsize=9)
        ax.set_xlabel(f"{axis} [{units}]")
        ax.legend(fontsize=6, ncol=2)
    ax = fig.add_subplot(1, len(outputs) + 2, len(outputs) + 1)
    for k, output in enumerate(outputs):
        fits = [m.fit["outputs"][output] for m in members]
        ax.semilogy(
            values,
            [f["rmse"] * MM for f in fits],
            marker="o",
            color=_colour(k),
            label=f"{output}: RMSE on the grid",
        )
        held = [f.get("interpolation", {}).get("max_abs_error") for f in fits]
        ax.semilogy(
            values,
            [np.nan if h is None else h * MM for h in held],
            marker="s",
            ls="--",
            color=_colour(k),
            label=f"{output}: max on held-out cases",
        )
    orders = sorted({m.fit["outputs"][o]["order"] for m in members for o in outputs})
    ax.set_title(f"order-{'/'.join(map(str, orders))} fit error [mm]", fontsize=9)
    ax.set_xlabel(f"{axis} [{units}]")
    ax.legend(fontsize=6)
    ax = fig.add_subplot(1, len(outputs) + 2, len(outputs) + 2)
    for k, output in enumerate(outputs):
        share = [m.fit["outputs"][output].get("linear_share") for m in members]
        ax.plot(
            values,
            [np.nan if s is None else s for s in share],
            marker="o",
            color=_colour(k),
            label=f"linear share of {output}",
        )
    ax.set_ylim(0.0, 1.05)
    ax.set_xlabel(f"{axis} [{units}]")
    ax.set_title("linear share ||P1 u|| / ||u - mean||", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, stem)


def _exponents(term: str, inputs: tuple[str, str]) -> tuple[int, int]:
    """``(i, j)`` of a term name such as ``"Fe^2*Fc"``."""
    powers = dict.fromkeys(inputs, 0)
    if term != "1":
        for part in term.split("*"):
            name, _, power = part.partition("^")
            powers[name] = int(power or 1)
    return powers[inputs[0]], powers[inputs[1]]


PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>softreach compare</title>
<style>
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 1.5em auto; padding: 0 1em;
       line-height: 1.45; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.6em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
img { max-width: 100%; }
.note { color: #555; font-size: 0.9em; }
.wide { overflow-x: auto; }
</style></head><body>
<h1>Comparison of {{ members|length }} robots</h1>
<p class="note">From {{ runs|join(", ") }}. Tip positions in mm; coefficients in SI
(m N<sup>-(i+j)</sup>). The linear share of an output is the L2 norm of its polynomial's linear
part over the L2 norm of its variation over the grid's box (1: a plane).</p>
<h2>Robots</h2>
<table><tr><th>robot</th><th>inputs</th><th>cases</th><th>converged</th><th>stable</th>
<th>length [m]</th><th>EI [N m²]</th></tr>
{% for r in robots %}<tr><td>{{ r.label }}</td><td>{{ r.inputs }}</td><td>{{ r.cases }}</td>
<td>{{ r.converged }}</td><td>{{ r.stable }}</td><td>{{ r.length }}</td><td>{{ r.ei }}</td></tr>
{% endfor %}</table>
<h2>Tip workspaces</h2>
<img src="{{ workspace.png }}" alt="overlaid tip workspaces">
<p class="note">Also as {% for f in ["svg", "pdf"] %}<a href="{{ workspace[f] }}">{{ f }}</a>
{% endfor %}</p>
<h2>Differences from {{ members[0].label }}</h2>
<table><tr><th>robot</th><th>shared grid points</th><th>RMS tip distance [mm]</th>
<th>max tip distance [mm]</th></tr>
{% for d in diffs %}<tr><td>{{ d.label }}</td><td>{{ d.shared }}</td><td>{{ mm(d.rms) }}</td>
<td>{{ mm(d.max) }}</td></tr>{% endfor %}</table>
{% for table in tables %}
<h2>Coefficients of {{ table.output }} side by side</h2>
<div class="wide"><table><tr><th>term</th>
{% for m in members %}<th>{{ m.label }}</th>{% endfor %}</tr>
{% for row in table.rows %}<tr><td>{{ row.term }}</td>{% for v in row["values"] %}
<td>{{ sci(v) }}</td>{% endfor %}</tr>{% endfor %}
<tr><td>order</td>{% for v in table.order %}<td>{{ v }}</td>{% endfor %}</tr>
<tr><td>fit RMSE [mm]</td>{% for v in table.rmse %}<td>{{ mm(v) }}</td>{% endfor %}</tr>
<tr><td>linear share</td>{% for v in table.linear_share %}<td>{{ share(v) }}</td>
{% endfor %}</tr></table></div>
{% endfor %}
{% if not tables %}<p class="note">No fit.json in the runs: run `softreach fit` for the
coefficients.</p>{% endif %}
{% for t in trends %}
<h2>Against {{ t.axis }}</h2>
<img src="{{ t.files.png }}" alt="coefficients against {{ t.axis }}">
<p class="note">Left: the largest contribution of each term over the grid's box,
|c<sub>ij</sub>| F<sub>e,max</sub><sup>i</sup> F<sub>c,max</sub><sup>j</sup> (solid: linear
terms). Then the fit's error on the grid and on held-out cases, and the linear share.</p>
{% endfor %}
</body></html>
"""


def build_comparison(runs: list[Path], out: Path) -> Path:
    """Write ``out/index.html`` (and its figures) comparing the robots of ``runs``."""
    members = load_members(runs)
    return staged(out, lambda stage: _build(members, runs, stage))


def staged(out: Path, build: Callable[[Path], Path]) -> Path:
    """Run ``build`` in a temporary folder inside ``out``, then move its files into ``out``,
    the page it returns last: the page appears only when everything it shows is there."""
    out.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=".page-", dir=out))
    try:
        page = build(stage)
        for path in sorted(stage.iterdir(), key=lambda p: p == page):
            os.replace(path, out / path.name)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return out / page.name


def _build(members: list[Member], runs: list[Path], out: Path) -> Path:
    workspace = workspace_figure(members, out / "workspaces")
    tables = [t for t in (coefficient_table(members, o) for o in ("ux", "uz")) if t]
    trends = []
    axes = {k for m in members for k in m.at}
    if len(axes) == 1 and tables and len({m.run for m in members}) == 1:
        (axis,) = axes
        units = str(members[0].workspace[axis].attrs.get("units", ""))
        trends.append({"axis": axis, "files": trend_figure(members, axis, units, out / "trend")})
    robots = []
    for m in members:
        ws = m.workspace
        length = float(ws["length"]) if "length" in ws.variables else ws.attrs.get("length")
        ei = (
            float(ws["bending_stiffness"])
            if "bending_stiffness" in ws.variables
            else ws.attrs.get("bending_stiffness")
        )
        robots.append(
            {
                "label": m.label,
                "inputs": " × ".join(f"{ws.sizes[n]} {n}" for n in m.inputs),
                "cases": int(ws["ux"].size),
                "converged": int(ws["converged"].sum()) if "converged" in ws else "—",
                "stable": int(ws["stable"].sum()) if "stable" in ws else "—",
                "length": "—" if length is None else f"{length:g}",
                "ei": "—" if ei is None else f"{ei:.5g}",
            }
        )
    env = Environment(autoescape=select_autoescape(default=True), undefined=StrictUndefined)
    page = env.from_string(PAGE).render(
        members=members,
        runs=[str(r) for r in runs],
        robots=robots,
        workspace=workspace,
        diffs=differences(members),
        tables=tables,
        trends=trends,
        mm=mm,
        sci=num,
        share=num,
    )
    index = out / REPORT_INDEX
    index.write_text(page)
    return index
