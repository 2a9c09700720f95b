"""Off-screen PyVista render of the three-chamber reachable workspace: tip cloud and boundary.

The boundary drawn is the image of the six faces of the chamber-force box (the tips on the
outer layers of the ``(Fc1, Fc2, Fc3)`` grid, as a structured grid's surface), the boundary
that ``pipelines.sweep.reach3d`` checks and measures; this module only draws it (no volume, no
check: those come from the run's files). Geometry is scaled to millimetres for display.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr
from jinja2 import Environment, StrictUndefined, select_autoescape
from matplotlib.figure import Figure

from reports.compare import staged
from reports.errors import ReportError
from reports.figures import FORMATS, save
from reports.files import REACH, REPORT_INDEX, WORKSPACE
from reports.html import num as number
from reports.offscreen import pyvista_offscreen
from reports.render3d import MM, WINDOW, finish, new_plotter

CHAMBER_DIMS = ("Fc1", "Fc2", "Fc3")
"""Dimensions of ``workspace.nc`` that hold the three chamber forces (N)."""
COLOURS = ("#3b75af", "#ef8636", "#519e3e", "#c53a32", "#8d69b8", "#84584e")


def tips_on_chamber_grid(workspace: xr.Dataset, *, fe_index: int | None = None) -> np.ndarray:
    """Tip positions ``(n1, n2, n3, 3)`` [m] on the chamber grid of a 3D ``workspace.nc``.

    Parameters
    ----------
    workspace : xarray.Dataset
        With ``x``, ``y``, ``z`` over ``Fc1``, ``Fc2``, ``Fc3`` and at most ``Fe`` besides.
    fe_index : int, optional
        Index into ``Fe`` when the file has that dimension.

    Raises
    ------
    ValueError
        The file has no three chamber dims, or other dims left over.

    Examples
    --------
    >>> f = np.arange(2.0)
    >>> data = {k: (CHAMBER_DIMS, np.full((2, 2, 2), v)) for k, v in zip("xyz", (1, 2, 3))}
    >>> ds = xr.Dataset(data, coords=dict.fromkeys(CHAMBER_DIMS, f))
    >>> tips_on_chamber_grid(ds)[1, 0, 1].tolist()
    [1.0, 2.0, 3.0]
    """
    if not set(CHAMBER_DIMS) <= set(workspace["x"].dims):
        raise ValueError(f"workspace has dims {workspace['x'].dims}, not {CHAMBER_DIMS}")
    chosen = workspace[["x", "y", "z"]]
    if "Fe" in chosen.dims:
        chosen = chosen.isel(Fe=0 if fe_index is None else fe_index)
    extra = set(chosen["x"].dims) - set(CHAMBER_DIMS)
    if extra:
        raise ValueError(f"workspace dims {sorted(extra)} besides {CHAMBER_DIMS}: select first")
    return np.stack(
        [chosen[k].transpose(*CHAMBER_DIMS).values.astype(float) for k in "xyz"], axis=-1
    )


def render_workspace3d(
    layers: Sequence[tuple[str, np.ndarray]],
    path: Path,
    *,
    title: str = "Reachable tip positions, three chambers",
) -> str:
    """Render tip clouds and their face-image boundaries, one layer per tip load, to a PNG.

    Parameters
    ----------
    layers : sequence of (label, tips)
        ``tips`` (n1, n2, n3, 3) [m] on a chamber-force grid; ``label`` names it in the legend
        (e.g. ``"Fe = 2 N"``). Layers with a non-finite tip are drawn as points only.
    path : Path
        PNG to write.
    title : str

    Returns
    -------
    str
        A caption saying what is shown.
    """
    pv = pyvista_offscreen()
    plotter = new_plotter(pv)
    drawn_surfaces = 0
    try:
        legend = []
        for k, (label, tips) in enumerate(layers):
            tips = np.asarray(tips, dtype=float) * MM
            colour = COLOURS[k % len(COLOURS)]
            finite = np.isfinite(tips).all(axis=-1)
            cloud = tips[finite]
            if cloud.size:
                plotter.add_mesh(
                    pv.PolyData(cloud), color=colour, point_size=4, render_points_as_spheres=True
                )
            if finite.all():
                grid = pv.StructuredGrid(tips[..., 0], tips[..., 1], tips[..., 2])
                surface = grid.extract_surface(algorithm=None)
                plotter.add_mesh(surface, color=colour, opacity=0.35, smooth_shading=True)
                plotter.add_mesh(surface, style="wireframe", color=colour, opacity=0.25)
                drawn_surfaces += 1
            legend.append([label, colour])
        for row, (label, colour) in enumerate(legend):  # a legend: one coloured line per layer
            plotter.add_text(
                f"o {label}",
                position=(WINDOW[0] - 230, WINDOW[1] - 60 - 26 * row),
                font_size=11,
                color=colour,
            )
        finish(plotter, path, title, view=(0.6, -1.0, 0.3))
    finally:
        plotter.close()
    return (
        f"tips on the chamber-force grid (dots) and the image of the faces of the chamber-force "
        f"box (translucent surface) for {drawn_surfaces} of {len(layers)} tip loads"
    )


PAGE = """<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{{ title }}</title>
<style>
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 1.5em auto; padding: 0 1em;
       line-height: 1.45; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.6em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: right; }
img { max-width: 100%; }
.note { color: #555; font-size: 0.9em; }
</style></head><body>
<h1>{{ title }}</h1>
<p><b>Reachable volume</b> of the tip over the chamber-force box
{{ box }}: <b>{{ first }} cm³</b>{% if band %} ({{ band }} band {{ loads[0].band }}
cm³){% endif %} at Fe = {{ loads[0].Fe }} N{% if loads|length > 1 %}, falling to {{ last }}
cm³{% if band %} ({{ loads[-1].band }}){% endif %} at Fe = {{ loads[-1].Fe }} N{% endif %}.
Boundary: {{ boundary }} (valid where
det J keeps one sign on every cell and the surface does not cross itself; a convex hull
would fill the bowl the set forms). {{ cases }} cases, {{ stable }} stable.</p>
<img src="{{ render }}" alt="reachable tip positions in 3D">
<p class="note">{{ caption }}</p>
<img src="{{ volume.png }}" alt="reachable volume against the tip load">
<p class="note">{% if band %}Error bars: the {{ band }} band of the volume over the drawn robots
([uncertainty], reach3d.json volume_low, volume_high), each robot's volume found on its own tips
over the same grid, over those whose boundary is valid. {% endif %}Also as
<a href="{{ volume.svg }}">svg</a>, <a href="{{ volume.pdf }}">pdf</a>.</p>
<table><tr><th>Fe [N]</th><th>volume [cm³]</th>{% if band %}<th>{{ band }} band [cm³]</th>
<th>robots with a valid boundary</th>{% endif %}<th>change</th><th>grid</th><th>valid</th>
<th>det J min … max [m³/N³]</th><th>folded cells</th><th>self-crossings</th></tr>
{% for l in loads %}<tr><td>{{ l.Fe }}</td><td>{{ l.volume }}</td>{% if band %}<td>{{ l.band }}</td>
<td>{{ l.band_valid }}</td>{% endif %}<td>{{ l.change }}</td>
<td>{{ l.shape }}</td><td>{{ l.valid }}</td><td>{{ l.det }}</td><td>{{ l.folded }}</td>
<td>{{ l.crossings }}</td></tr>{% endfor %}</table>
</body></html>
"""


def volume_band(loads: list[dict]) -> tuple[np.ndarray, np.ndarray] | None:
    """The low and high ends [cm³] of each load's volume band (reach3d.json
    ``volume_low_cm3``, ``volume_high_cm3``; NaN where a load has none), None when no load
    has a band (a run without ``[uncertainty]``)."""
    if not any(x.get("volume_low_cm3") is not None for x in loads):
        return None
    def ends(key: str) -> np.ndarray:
        return np.array([np.nan if x.get(key) is None else float(x[key]) for x in loads])
    return ends("volume_low_cm3"), ends("volume_high_cm3")


def volume_figure(loads: list[dict]) -> Figure:
    """The reachable volume against the tip load (reach3d.json ``loads``), with the band of
    :func:`volume_band` as error bars from its low to its high end when the file has one."""
    fig = Figure(figsize=(5.0, 3.4))
    ax = fig.add_subplot()
    fe = [x["Fe"] for x in loads]
    volumes = np.array([np.nan if x["volume_cm3"] is None else x["volume_cm3"] for x in loads])
    ax.plot(fe, volumes, marker="o", color="#0072B2")
    band = volume_band(loads)
    if band is not None:
        low, high = band
        # each bar from the band's low to its high end (centred on the band, not on the
        # nominal volume, which need not be its middle)
        ax.errorbar(fe, 0.5 * (low + high), yerr=0.5 * (high - low), fmt="none",
                    ecolor="#0072B2", elinewidth=1.0, capsize=3,
                    label="band over the uncertain inputs")
        ax.legend(loc="lower left", frameon=False)
    ax.set_xlabel("tip load Fe [N]")
    ax.set_ylabel("reachable volume [cm³]")
    ax.set_ylim(bottom=0)
    return fig


def build_workspace3d_page(run_dir: Path, out: Path) -> Path:
    """Write ``out/index.html``: the three-chamber workspace of a run (``workspace.nc`` and
    ``reach3d.json``), its render, the volume against the tip load and its checks."""
    try:
        reach = json.loads((run_dir / REACH).read_text())
        workspace = xr.load_dataset(run_dir / WORKSPACE)
    except (OSError, ValueError) as error:
        raise ReportError(
            "run_dir", str(run_dir), f"readable {REACH} and {WORKSPACE} ({error})"
        ) from None
    return staged(out, lambda stage: _page(workspace, reach, stage))


def _page(workspace: xr.Dataset, reach: dict, stage: Path) -> Path:
    """The 3D page and its figures, written into ``stage``."""
    names = reach["chambers"]
    ws = workspace.rename(dict(zip(names, CHAMBER_DIMS, strict=True)))
    fe = ws["Fe"].values
    shown = sorted({0, len(fe) // 2, len(fe) - 1})
    layers = [(f"Fe = {fe[i]:g} N", tips_on_chamber_grid(ws, fe_index=i)) for i in shown]
    caption = render_workspace3d(layers, stage / "workspace3d.png")
    loads = reach["loads"]
    band = volume_band(loads)
    save(volume_figure(loads), stage / "volume.png")
    volume = {fmt: f"volume.{fmt}" for fmt in FORMATS}

    rows = [
        {
            "Fe": f"{x['Fe']:g}",
            "volume": number(x["volume_cm3"]),
            "change": "—"
            if x["relative_change"] is None
            else f"{100 * x['relative_change']:+.1f} %",
            "shape": " × ".join(map(str, x["shape"])),
            "valid": "yes" if x["valid"] else "no",
            "det": f"{number(x.get('det_min'), 3)} … {number(x.get('det_max'), 3)}",
            "folded": x.get("folded", "—"),
            "crossings": x.get("self_intersections", "—"),
            "band": f"{number(x.get('volume_low_cm3'))} – {number(x.get('volume_high_cm3'))}",
            "band_valid": "—" if x.get("volume_valid_fraction") is None
            else f"{100 * x['volume_valid_fraction']:.3g} %",
        }
        for x in loads
    ]
    box = ", ".join(
        f"{n} {float(workspace[n].min()):g}–{float(workspace[n].max()):g}" for n in names
    )
    env = Environment(autoescape=select_autoescape(default=True), undefined=StrictUndefined)
    page = env.from_string(PAGE).render(
        title=workspace.attrs.get("title", "Three-chamber workspace"),
        box=box,
        first=rows[0]["volume"],
        last=rows[-1]["volume"],
        loads=rows,
        boundary=reach["boundary"],
        render="workspace3d.png",
        caption=caption,
        volume=volume,
        band=None if band is None else f"{100 * float(reach.get('volume_band_level', 0.95)):g} %",
        cases=int(workspace["ux"].size),
        stable=int(workspace["stable"].sum()),
    )
    (stage / REPORT_INDEX).write_text(page, encoding="utf-8")
    return stage / REPORT_INDEX
