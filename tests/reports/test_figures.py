"""Figures for papers: formats, resolution, colour maps, Fig. 4B read by Fe and by Fc, axes."""

from __future__ import annotations

import struct
from collections.abc import Callable
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from reports import figures
from reports.data import load_run

#: Every figure of a full report in three formats (20 s): the slow tier (`make test-slow`).
pytestmark = pytest.mark.slow

INCH = 0.0254  # m


def _png_dpi(path: Path) -> float:
    """Pixels per inch stated by a PNG's pHYs chunk (PNG spec, 11.3.5.3)."""
    data = path.read_bytes()
    at = 8
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at : at + 8])
        if kind == b"pHYs":
            per_x, _, unit = struct.unpack(">IIB", data[at + 8 : at + 17])
            assert unit == 1, "pHYs unit is not the metre"
            return per_x * INCH
        at += 12 + length
    raise AssertionError(f"{path.name} states no resolution")


def _srgb_lightness(rgb: np.ndarray) -> np.ndarray:
    """CIE L* of sRGB colours (IEC 61966-2-1 linearisation, D65 luminance Y)."""
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    y = linear @ np.array([0.2126, 0.7152, 0.0722])
    return np.where(y > (6 / 29) ** 3, 116 * np.cbrt(y) - 16, y * (29 / 3) ** 3)


def test_every_page_figure_is_also_svg_and_pdf(full_report: Path) -> None:
    pngs = [p for p in sorted(full_report.parent.glob("*.png")) if not p.stem.startswith("render")]
    assert len(pngs) >= 8
    html = full_report.read_text(encoding="utf-8")
    for png in pngs:
        svg, pdf = png.with_suffix(".svg"), png.with_suffix(".pdf")
        assert b"<svg" in svg.read_bytes()[:2000], svg.name
        assert pdf.read_bytes()[:5] == b"%PDF-", pdf.name
        assert f'href="{svg.name}"' in html and f'href="{pdf.name}"' in html
        assert b"/Type3" not in pdf.read_bytes(), f"{pdf.name} has Type 3 fonts"
        assert _png_dpi(png) >= 200 - 0.5, png.name


@pytest.mark.parametrize("kind", sorted(set(figures.COLOUR_MAPS) - {"signed"}))
def test_colour_maps_keep_their_order_in_grey(kind: str) -> None:
    # Sequential maps whose lightness L* rises monotonically read the same printed in grey and
    # for the usual colour-vision deficiencies (which keep lightness).
    lightness = _srgb_lightness(figures.colour_map(kind)(np.linspace(0, 1, 64))[:, :3])
    steps = np.diff(lightness)
    assert np.all(steps > 0) or np.all(steps < 0), kind
    assert abs(lightness[-1] - lightness[0]) > 40, f"{kind} spans too little lightness"


def test_the_signed_map_diverges_from_white_at_zero() -> None:
    # A signed difference reads its sign from the hue and its size from the distance to the
    # lightest colour, which marks zero: lightness falls monotonically from the middle to both
    # ends.
    lightness = _srgb_lightness(figures.colour_map("signed")(np.linspace(0, 1, 65))[:, :3])
    middle = int(np.argmax(lightness))
    assert abs(middle - 32) <= 1, "the lightest colour is the middle of the map"
    assert lightness[middle] > 90, "zero is (nearly) white"
    assert np.all(np.diff(lightness[: middle + 1]) > 0)
    assert np.all(np.diff(lightness[middle:]) < 0)


@pytest.mark.parametrize("draw", [figures.study_differences, figures.error_maps])
def test_signed_maps_are_centred_on_zero(
    run_factory: Callable[..., Path], draw: Callable[..., Figure]
) -> None:
    data = load_run(run_factory(validation=False))
    meshes = [a.collections[0] for a in draw(data).axes if a.collections
              and a.collections[0].get_array() is not None]
    assert meshes
    for mesh in meshes:
        values = np.ma.masked_invalid(mesh.get_array())
        assert values.min() < 0 < values.max(), "a signed difference, not its size"
        low, high = mesh.norm.vmin, mesh.norm.vmax
        assert low == pytest.approx(-high), "zero is the middle of the colour bar"
        assert high >= np.abs(values).max() - 1e-12
        assert mesh.get_cmap().name == figures.COLOUR_MAPS["signed"]


def test_fig_4b_has_a_line_per_tip_load_and_per_chamber_force(
    run_factory: Callable[..., Path],
) -> None:
    data = load_run(run_factory(validation=False))
    fig = figures.workspace_lines(data)
    ax = fig.axes[0]
    n_fe, n_fc = data.workspace.sizes["Fe"], data.workspace.sizes["Fc"]
    with_markers = [ln for ln in ax.get_lines() if ln.get_marker() == "o" and ln.get_xdata().size]
    grey = [
        ln
        for ln in ax.get_lines()
        if matplotlib.colors.to_hex(ln.get_color()) == matplotlib.colors.to_hex("0.3")
    ]
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(with_markers) == n_fe
    assert len(grey) == n_fc
    assert 2 <= len(dashed) <= n_fe, "the study's lines of constant Fe"
    fc_grid = data.workspace["Fc"].values
    labels = {t.get_text() for t in ax.texts}
    assert {f"{fc_grid[0]:g}", f"{fc_grid[-1]:g}"} <= labels, "Fc lines are labelled"


def _round(step: float) -> bool:
    mantissa = step / 10 ** np.floor(np.log10(step))
    return any(np.isclose(mantissa, m) for m in (1.0, 2.0, 2.5, 5.0, 10.0))


def test_x_z_figures_hug_the_data_with_round_ticks(run_factory: Callable[..., Path]) -> None:
    data = load_run(run_factory(validation=False))
    for fig in (figures.workspace_lines(data), figures.centerlines(data, 2)):
        ax = fig.axes[0]
        xs = np.concatenate([ln.get_xdata() for ln in ax.get_lines() if len(ln.get_xdata())])
        ys = np.concatenate([ln.get_ydata() for ln in ax.get_lines() if len(ln.get_ydata())])
        xs, ys = xs[np.isfinite(xs)], ys[np.isfinite(ys)]
        span = max(np.ptp(xs), np.ptp(ys))
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        for gap in (xs.min() - x0, x1 - xs.max(), ys.min() - y0, y1 - ys.max()):
            assert -1e-9 <= gap <= 0.05 * span
        for ticks in (ax.get_xticks(), ax.get_yticks()):
            assert _round(float(np.diff(ticks)[0]))


def test_the_fem_half_model_is_mirrored_to_the_full_module() -> None:
    import pyvista as pv

    from reports.fem_meshes import mirrored

    half = pv.Box(bounds=(-1.0, 1.0, -1.0, 0.0, -5.0, 0.0)).triangulate()
    half.point_data["displacement"] = np.column_stack(
        [np.ones(half.n_points), np.full(half.n_points, 0.25), np.zeros(half.n_points)]
    )
    full = mirrored(pv, half, ("displacement",))
    assert full.bounds[2:4] == pytest.approx((-1.0, 1.0))
    other = np.asarray(full.points)[:, 1] > 1e-12
    u = np.asarray(full.point_data["displacement"])
    np.testing.assert_array_equal(u[other, 1], -0.25)
    np.testing.assert_array_equal(u[other, 0], 1.0)


def test_renders_come_with_svg_and_pdf(full_report: Path) -> None:
    renders = sorted(full_report.parent.glob("render_*.png"))
    assert renders
    for png in renders:
        assert b"<svg" in png.with_suffix(".svg").read_bytes()[:2000]
        assert png.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-"


def test_legend_marks_differ_in_shape_not_only_colour(run_factory: Callable[..., Path]) -> None:
    data = load_run(run_factory())
    fig = figures.validation_tips(data)
    markers = {
        h.get_marker() for h in fig.axes[0].get_legend().legend_handles if isinstance(h, Line2D)
    }
    assert {"o", "^"} <= markers
