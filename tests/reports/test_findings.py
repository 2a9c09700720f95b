"""Findings first: the summary at the top, the numbers that matter and their causes, the
assumptions that decide them, the appendix, and files that may come later (trajectory.nc)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from collections.abc import Callable
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from reports.data import load_run
from reports.environment import current_environment, git_commit
from reports.page import findings, fit, stability, validation

from .conftest import AXIAL_STIFFNESS, LENGTH, add_stability


class _Outline(HTMLParser):
    """Ids, internal links and the order of sections and headings of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.order: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        values = dict(attrs)
        if values.get("id"):
            self.ids.add(str(values["id"]))
        if tag == "a" and str(values.get("href", "")).startswith("#"):
            self.links.append(str(values["href"])[1:])
        if tag in ("section", "h2"):
            self.order.append(f"{tag}#{values.get('id', '')}")


def _outline(index: Path) -> _Outline:
    page = _Outline()
    page.feed(index.read_text(encoding="utf-8"))
    return page


def _text(index: Path) -> str:
    return " ".join(index.read_text(encoding="utf-8").split())


def test_the_summary_comes_first_and_every_internal_link_lands(full_report: Path) -> None:
    page = _outline(full_report)
    assert page.order[0] == "section#summary"
    assert page.order[1] == "h2#summary" or page.order[1].startswith("h2#")
    assert set(page.links) <= page.ids, set(page.links) - page.ids
    text = _text(full_report)
    start = text.index('<section id="findings">')
    findings = text[start : text.index("</section>", start)]
    for title in ("Surrogate", "Study, Tables 1–2", "Rod vs FEM"):
        assert title in findings
    for anchor in ("assume-hoop", "assume-cap", "assume-geometry", "assume-shear"):
        assert f'href="#{anchor}"' in findings


def test_the_appendix_holds_config_solver_timings_and_versions_once(full_report: Path) -> None:
    text = _text(full_report)
    appendix = text[text.index('<h2 id="appendix">') :]
    for anchor in ("solver", "timings", "versions", "config"):
        assert f'id="{anchor}"' in appendix
    assert text.count("<caption>[robot]</caption>") == 1, "the config is shown once"
    assert "Resolved configuration" in appendix


def test_fem_cause_splits_the_worst_difference_along_and_across_the_tip_tangent(
    run_factory: Callable[..., Path],
) -> None:
    run = run_factory()
    data = load_run(run)
    val = data.validation
    assert val is not None
    worst = 1  # the conftest's converged point with the largest error (Fe = 3 N, Fc = 6 N)
    fe, fc = float(val["Fe"][worst]), float(val["Fc"][worst])
    line = data.workspace["centerline"].sel(Fe=fe, Fc=fc).values
    tangent = (line[-1] - line[-2]) / np.linalg.norm(line[-1] - line[-2])
    normal = np.cross(tangent, [0.0, 1.0, 0.0])
    diff = 3e-3 * tangent + 1e-3 * normal
    for k, axis in enumerate("xyz"):
        val[f"diff_{axis}"].values[worst] = diff[k]
    val["tip_error"].values[worst] = np.linalg.norm(diff)
    data.workspace.attrs["actuation"] = "moment"
    cause = validation.fem_cause(data)
    assert cause is not None
    assert (cause["Fe"], cause["Fc"]) == (fe, fc)
    assert cause["along"] == pytest.approx(3e-3, rel=1e-9)
    assert cause["across"] == pytest.approx(1e-3, rel=1e-9)
    assert cause["pull"] == pytest.approx(fc * LENGTH / AXIAL_STIFFNESS, rel=1e-12)
    assert "Fc·L/EA = 1.7 mm" in cause["sentence"]  # 6 N * 0.112 m / 400 N
    assert "longer" in cause["sentence"]


def test_the_order_is_explained_by_the_config_and_the_cv_table(
    run_factory: Callable[..., Path],
) -> None:
    data = load_run(run_factory(validation=False))
    cv = data.fit["outputs"]["ux"]["cv"]
    best = cv["orders"][int(np.argmin(cv["rmse"]))]
    data.config["fit"] = {"order": 3}
    reason = fit.order_reason(data, "ux")
    assert reason.startswith("fixed by [fit] order = 3 (the study's order)")
    assert f"leave-one-out RMSE {cv['rmse'][2] * 1e3:.3g} mm" in reason
    if best != 3 and min(cv["rmse"]) < 0.5 * cv["rmse"][2]:
        assert f"order {best} would give" in reason
    data.config["fit"] = {"order": "auto"}
    assert fit.order_reason(data, "ux").startswith("chosen by leave-one-out")


def test_a_trajectory_gets_its_section_and_figure(variant_report: Path) -> None:
    with xr.open_dataset(variant_report.parent.parent / "trajectory.nc") as ds:
        final_x, samples = float(ds["x"].values[-1]), ds.sizes["time"]
    text = _text(variant_report)
    assert 'id="dynamics"' in text and 'href="#dynamics"' in text
    assert '<img src="trajectory.png"' in text
    assert f"{final_x * 1e3:.4g} mm" in text  # the final tip x, in the card
    assert f"{samples} samples" in text


def test_without_a_trajectory_there_is_no_dynamics_section(full_report: Path) -> None:
    text = _text(full_report)
    assert 'id="dynamics"' not in text and "trajectory.png" not in text


def test_later_validation_variables_are_shown_and_summarised(variant_report: Path) -> None:
    text = _text(variant_report)
    assert "Other per-point variables of validation.nc" in text
    assert "identified_tip_error_percent_length [%]" in text
    assert "small-load responses is at most 0.75 % of L from it" in text


def test_the_environment_names_every_dependency_with_its_installed_version() -> None:
    import importlib.metadata

    env = current_environment()
    names = {name for name, _, _ in env.packages}
    for requirement in importlib.metadata.requires("softreach") or []:
        if "extra ==" not in requirement:
            assert re.split(r"[<>=!~ ;\[]", requirement)[0] in names
    numpy_row = next(row for row in env.packages if row[0] == "numpy")
    assert numpy_row[1] == np.__version__
    assert dict(env.machine)["logical CPUs"].isdigit()


@pytest.mark.skipif(shutil.which("git") is None, reason="git is not installed")
def test_the_commit_is_that_of_the_work_tree() -> None:
    root = Path(__file__).parents[2]
    if not (root / ".git").exists():
        pytest.skip("not a git work tree")
    head = subprocess.run(
        ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    commit = git_commit(root)
    assert commit is not None and commit.split()[0] == head


def test_the_page_records_when_each_file_was_written(full_report: Path) -> None:
    text = _text(full_report)
    block = text[text.index("Result files written") :]
    for name in ("workspace.nc", "fit.json", "validation.nc"):
        assert f'<td class="l">{name}</td>' in block


def test_config_json_is_the_resolved_config(full_report: Path) -> None:
    run = full_report.parent.parent
    with xr.open_dataset(run / "workspace.nc") as ds:
        config = json.loads(ds.attrs["config"])
    assert json.loads((full_report.parent / "config.json").read_text()) == config


def test_the_fem_card_says_what_the_fems_files_say_about_the_difference(
    run_factory: Callable[..., Path],
) -> None:
    # conftest's validation given by hand what validate writes beside it: an identified rod
    # of twice the geometric EI and half its shear stiffness, 9 % of L from the FEM (further
    # than the geometric rod's conftest errors), end caps carrying 1.05 and 1.1 times Fc, a
    # gain law 1.2 -> 1.6
    data = load_run(run_factory())
    val = data.validation
    assert val is not None
    val.attrs["identified_rod"] = json.dumps({"bending": {"value": 0.04, "units": "N m^2"},
                                              "shear": {"value": 10.0, "units": "N"}})
    val.attrs["geometric_rod"] = json.dumps({"bending": {"value": 0.02, "units": "N m^2"},
                                             "shear": {"value": 20.0, "units": "N"}})
    val.attrs["gain_law"] = json.dumps({"chamber_force": {"value": [0.0, 10.0]},
                                        "bending_gain": {"value": [1.2, 1.6]}})
    fc = val["Fc"].values.astype(float)
    val["identified_tip_error_percent_length"] = ("point", np.full(fc.size, 9.0))
    val["chamber_force_carried"] = ("point", [1.05, 1.1, 1.2] * fc)  # the third not converged
    evidence = validation.fem_evidence(data)
    assert evidence["ratios"] == {"bending": 2.0, "shear": 0.5}
    assert evidence["carried"]["ratio"] == pytest.approx(1.1, rel=1e-12)  # at Fc = 6 N
    card = findings.fem_finding(data, validation.fem_cause(data))
    assert card is not None
    assert "is at most 9 % of L from it" in card.meaning
    assert "errors that cancel" in card.meaning
    assert "rise from 1.2 at Fc = 0 N to 1.6 at 10 N" in card.meaning
    section = validation.evidence_text(evidence)  # the section says the rest
    assert "EI ×2, kGA ×0.5" in section and "carries 6.6 N at a nominal Fc = 6 N" in section


def test_a_hanging_modules_stability_card_says_what_its_margin_means(
    run_factory: Callable[..., Path],
) -> None:
    # conftest's stability margin made all stable: 2 - 0.3 i + 0.05 j at case (i, j), from
    # 0.8 (Fe = 6 N, Fc = 0) to 2.25 (Fe = 0, Fc = 10 N), 2 at rest; with GJ/EI = 0.8 the
    # unloaded cantilever's lowest mode is torsion, (pi/2)^2 0.8 = 1.974 < (pi/2)^2 = 2.467
    run = run_factory(fit=False, validation=False)
    add_stability(run, critical=False)
    data = load_run(run)
    ws = data.workspace
    i, j = np.meshgrid(np.arange(ws.sizes["Fe"]), np.arange(ws.sizes["Fc"]), indexing="ij")
    converged = ws["converged"].values == 1
    ws["stability_margin"].values[:] = np.where(converged, 2.0 - 0.3 * i + 0.05 * j, np.nan)
    ws["stable"].values[:] = converged
    ws["unstable_modes"].values[:] = np.where(converged, 0, -1)
    ws.attrs.update(torsion_stiffness=0.016, bending_stiffness=0.02)
    config = {"load": {"direction": [0.0, 0.0, -1.0]}, "robot": {"base_direction": [0, 0, -1]}}
    data.config.update(config)
    card = findings.stability_finding(stability.section(data), data)
    assert card is not None and "hangs in tension" in card.meaning
    assert "moves only from 0.8 to 2.25 EI/L²" in card.meaning
    assert "At rest it is 2: the unloaded cantilever's lowest mode, torsion" in card.meaning
    assert "= 1.974" in card.meaning
    config["load"]["direction"] = [1.0, 0.0, 0.0]  # a sideways push: no such sentence
    data.config.update(config)
    card = findings.stability_finding(stability.section(data), data)
    assert card is not None and "tension" not in card.meaning


def test_the_first_screen_says_when_a_rod_of_the_fems_own_stiffness_is_further_off(
    run_factory: Callable[..., Path],
) -> None:
    from reports.page import verdict

    data = load_run(run_factory())
    val = data.validation
    assert val is not None
    card = findings.fem_finding(data, validation.fem_cause(data))
    assert card is not None
    cards = {"Rod vs FEM": card}
    line = next(x for x in verdict.predicted(data, cards) if x.startswith("Rod vs a 3D FEM"))
    assert "further off" not in line  # conftest has no identified rod
    val["identified_tip_error_percent_length"] = ("point", np.full(val.sizes["point"], 9.0))
    line = next(x for x in verdict.predicted(data, cards) if x.startswith("Rod vs a 3D FEM"))
    assert line.endswith("a rod with the FEM's own stiffness is further off (9 % of L): errors "
                         "that cancel.")
