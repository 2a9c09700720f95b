"""The figures' style and their files: palette, colour maps, fonts, and saving as PNG, SVG, PDF.

Colour: every colour map of a magnitude is sequential with lightness rising monotonically
(:data:`COLOUR_MAPS`), so a map printed in grey keeps its order and reads the same for the
common colour-vision deficiencies; a signed quantity gets a diverging map centred on zero
(purple-orange, white at zero) and a labelled zero contour. Lines and markers use the
Okabe-Ito palette (:data:`PALETTE`) and differ in shape as well as colour.

:func:`save` writes a figure in each of :data:`FORMATS`: PNG at :data:`DPI` for the page, SVG
and PDF (TrueType fonts, no Type 3) for papers. Data stay in SI units; lengths are converted to
millimetres (:data:`MM`) only for the axes.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib import colors, patheffects  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.image import imread  # noqa: E402

MM = 1e3
"""Metres to millimetres, for axis labels only."""

DPI = 200
"""Resolution of the PNG files [dots per inch]."""

FORMATS = ("png", "svg", "pdf")
"""Every figure is written in these formats, with the same stem."""

VECTOR_FORMATS = FORMATS[1:]
"""The formats offered for papers beside the page's PNG."""

PALETTE = {
    "blue": "#0072B2",
    "orange": "#E69F00",
    "vermillion": "#D55E00",
    "green": "#009E73",
    "sky": "#56B4E9",
    "purple": "#CC79A7",
    "black": "#000000",
}
"""Okabe & Ito's colour-blind-safe palette (Color Universal Design, 2008)."""

COLOUR_MAPS = {
    "fc": "viridis",
    "fe": "plasma",
    "error": "magma",
    "signed": "PuOr_r",
    "margin": "cividis",
    "displacement": "plasma",
}
"""Colour map of each kind of quantity: monotonic in lightness, but for signed quantities
(diverging, centred on zero, purple-orange for the common colour-vision deficiencies)."""

TRUNCATE = {"viridis": 0.9, "plasma": 0.88}
"""Upper end used of maps whose lightest colours vanish on white when drawn as lines."""

FAILED = {"marker": "x", "color": PALETTE["vermillion"], "ms": 8, "mew": 2.2}
"""Marker of a case that did not converge."""

HALO = [patheffects.withStroke(linewidth=3.0, foreground="w")]
"""White halo that keeps a line or marker readable on any colour."""

FONT = {"font.size": 9, "axes.titlesize": 9.5, "axes.labelsize": 9, "legend.fontsize": 8}
"""Sizes for a figure printed about 8-16 cm wide."""


def colour_map(kind: str) -> colors.Colormap:
    """The colour map of a kind of quantity (:data:`COLOUR_MAPS`), truncated for lines.

    Parameters
    ----------
    kind : str
        A key of :data:`COLOUR_MAPS`.

    Returns
    -------
    matplotlib.colors.Colormap
    """
    name = COLOUR_MAPS[kind]
    base = matplotlib.colormaps[name]
    top = TRUNCATE.get(name)
    if top is None:
        return base
    return colors.ListedColormap(base(np.linspace(0.0, top, 256)), name=f"{name}_lines")


def new_figure(width: float, height: float) -> Figure:
    """A constrained-layout figure of ``width`` x ``height`` inches.

    Parameters
    ----------
    width, height : float
        Size [in].

    Returns
    -------
    matplotlib.figure.Figure
    """
    return Figure(figsize=(width, height), layout="constrained")


def save(fig: Figure, path: Path, formats: tuple[str, ...] = FORMATS) -> None:
    """Write ``fig`` in ``formats`` with the stem of ``path``: PNG at :data:`DPI`, SVG, PDF.

    The SVG and PDF carry no creation date, so the same data give the same bytes, and the
    PDF embeds TrueType fonts (journals refuse Type 3); parts drawn as rasters inside them
    (smooth colour maps) are at :data:`DPI` too.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : Path
        Its PNG file; the other formats go beside it with the same stem.
    formats : tuple of str, optional
        Some of :data:`FORMATS`.
    """
    stem = Path(path).with_suffix("")
    metadata = {"svg": {"Date": None}, "pdf": {"CreationDate": None}, "png": {}}
    with matplotlib.rc_context({"pdf.fonttype": 42, "svg.hashsalt": "softreach"}):
        for fmt in formats:
            fig.savefig(stem.with_suffix(f".{fmt}"), dpi=DPI, metadata=metadata[fmt])


def raster_formats(png: Path, formats: tuple[str, ...] = VECTOR_FORMATS) -> None:
    """Write SVG and PDF companions of a raster picture (a 3D render) beside it.

    A render has no vector form; the companions hold the PNG itself at its native size, so a
    paper can take every figure of the report in the same formats.

    Parameters
    ----------
    png : Path
        The rendered PNG; ``png.with_suffix(".svg")`` and ``".pdf"`` are written.
    formats : tuple of str, optional
        Some of :data:`VECTOR_FORMATS`; empty for none.
    """
    if not formats:
        return
    image = imread(png)
    height, width = image.shape[:2]
    fig = Figure(figsize=(width / DPI, height / DPI))
    fig.figimage(image, resize=False)
    save(fig, png, tuple(f for f in formats if f != "png"))
