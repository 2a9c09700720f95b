"""Specifications of the report as a paper: a verdict and a summary figure first, methods with
their equations before the results, references with DOIs, raw tables folded away, one
stylesheet for both pages."""

from __future__ import annotations

import re
from collections.abc import Callable
from html.parser import HTMLParser
from pathlib import Path

import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from reports import figures
from reports.data import load_run
from reports.html import TEMPLATES
from reports.page import uncertainty

from .conftest import AXIAL_STIFFNESS, BENDING_STIFFNESS, CHAMBER_OFFSET, quick_report

FIRST_SCREEN_SHARE = 0.15
"""What of the page's text a reader takes in with the first screen."""


class _Text(HTMLParser):
    """The page's visible text, and where in it (characters before) each image stands."""

    def __init__(self) -> None:
        super().__init__()
        self.text: list[str] = []
        self.images: dict[str, int] = {}
        self._skip = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag in ("style", "title"):
            self._skip += 1
        if tag == "img":
            self.images[str(dict(attrs).get("src"))] = len("".join(self.text))

    def handle_endtag(self, tag: str) -> None:
        if tag in ("style", "title"):
            self._skip -= 1

    def handle_data(self, data: str) -> None:
        if not self._skip:
            self.text.append(" ".join(data.split()) + " " if data.strip() else "")


def _read(index: Path) -> _Text:
    page = _Text()
    page.feed(index.read_text(encoding="utf-8"))
    return page


def test_the_verdict_says_what_was_calibrated_and_what_predicted_first(
    full_report: Path,
) -> None:
    page = _read(full_report)
    text = "".join(page.text)
    first = text[: int(FIRST_SCREEN_SHARE * len(text))]
    for label in ("Calibrated to the study", "Predicted and checked",
                  "Not reproduced or not checkable"):
        assert label in first, label
    assert "calibrated" in first.lower() and "predicted" in first.lower()
    # the calibration is the invented geometry: the EI and EA of workspace.nc's attributes
    ratio = CHAMBER_OFFSET / BENDING_STIFFNESS
    assert (f"EI = {BENDING_STIFFNESS:g} N m², EA = {AXIAL_STIFFNESS:g} N and a/EI = {ratio:g} "
            "1/(N m)") in first


def test_the_summary_figure_comes_with_the_first_screen_of_text(full_report: Path) -> None:
    page = _read(full_report)
    total = len("".join(page.text))
    assert "summary.png" in page.images
    assert page.images["summary.png"] < FIRST_SCREEN_SHARE * total
    assert page.images["summary.png"] == min(page.images.values()), "the first picture"


def test_the_summary_figure_shows_fem_when_validated_else_the_intervals(
    run_factory: Callable[..., Path],
) -> None:
    with_fem = load_run(run_factory())
    fig = figures.summary(with_fem, uncertainty.surrogate_rows(with_fem))
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert [t[:3] for t in titles] == ["(a)", "(b)", "(c)"]
    assert "FEM" in titles[2]
    assert fig.axes[0].get_aspect() == 1.0, "the workspace at equal x-z scale"
    without = load_run(run_factory(validation=False))
    rows = uncertainty.surrogate_rows(without)
    titles = [ax.get_title() for ax in figures.summary(without, rows).axes if ax.get_title()]
    assert "FEM" not in " ".join(titles)
    assert not rows or "intervals" in titles[-1]


def test_methods_with_their_equations_come_before_the_results(full_report: Path) -> None:
    html = full_report.read_text(encoding="utf-8")
    methods = html.index('<section id="methods">')
    assert methods < html.index('<h2 id="study">') < html.index('<h2 id="validation">')
    section = html[methods : html.index("</section>", methods)]
    assert section.count("<math") >= 8
    assert "<script" not in html
    for equation in ("M = F c a", "p = F c π r i 2"):  # Eq. (13) and the FEM's pressure
        flat = " ".join(re.sub(r"<[^>]+>", " ", m) for m in re.findall(
            r"<math.*?</math>", section, re.S))
        assert equation in " ".join(flat.split()), equation


def test_the_references_give_their_dois(full_report: Path) -> None:
    html = full_report.read_text(encoding="utf-8")
    dois = set(re.findall(r"doi:(10\.\d{4,}/[^\s<]+)", html))
    assert len(dois) >= 5
    assert {"10.1098/rsos.171628", "10.1115/1.3625046", "10.1214/20-AOS1965"} <= dois
    assert "A practicable approach for stability analysis in soft robotics" in html


def test_raw_tables_are_folded_and_nothing_is_shown_twice(full_report: Path) -> None:
    html = " ".join(full_report.read_text(encoding="utf-8").split())
    for folded in ('<details id="config">', '<details id="cases">', '<details id="solver">',
                   "<summary>Tables 1–2 beside our order-3 coefficients</summary>"):
        assert folded in html, folded
    assert "Coefficients of ux" not in html, "the coefficients are in the study's table"
    assert "Cross-validation RMSE [mm]" not in html, "the CV curves show the same numbers"
    assert not (full_report.parent / "render_rods.png").exists(), "the centrelines figure"


def test_both_pages_take_the_shared_rules_from_one_file() -> None:
    shared = (TEMPLATES / "style.html").read_text(encoding="utf-8")
    rules = [line.split("{")[0].strip() for line in shared.splitlines() if "{" in line
             and not line.startswith("{#")]
    assert len(rules) >= 10
    for page in ("index.html", "rows.html"):
        source = (TEMPLATES / page).read_text(encoding="utf-8")
        assert '{% include "style.html" %}' in source, page
        # a page may refine a shared rule, never restate it whole
        for line in shared.splitlines():
            if "{" in line and not line.startswith("{#"):
                assert line not in source, (page, line)


@pytest.mark.slow  # two reports of their own
@pytest.mark.parametrize("fit", [True, False])
def test_the_page_builds_without_a_fit_or_a_validation(
    run_factory: Callable[..., Path], fit: bool,
) -> None:
    html = quick_report(run_factory(fit=fit, validation=False)).read_text(encoding="utf-8")
    assert "Not reproduced or not checkable" in html
    assert "The rod against a 3D FEM: not run here" in html


@pytest.mark.slow  # two reports of their own
@pytest.mark.parametrize("validation", [True, False])
def test_no_label_of_the_summary_figure_is_clipped(
    run_factory: Callable[..., Path], validation: bool,
) -> None:
    data = load_run(run_factory(validation=validation))
    fig = figures.summary(data, uncertainty.surrogate_rows(data))
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    page = fig.bbox
    for ax in fig.axes:
        for text in (ax.title, ax.xaxis.label, ax.yaxis.label):
            if text.get_text():
                box = text.get_window_extent(renderer)
                assert page.x0 <= box.x0 and box.x1 <= page.x1, text.get_text()
                assert page.y0 <= box.y0 and box.y1 <= page.y1, text.get_text()
