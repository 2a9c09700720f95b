"""`softreach compare`: runs, or the robots of one study, side by side."""

import re

import pytest

from pipelines.cli import main

TOML = """
[robot]
elements = 8
length = {length}
[sweep]
Fe = {{ values = [0.0, 1.0, 2.0, 3.0] }}
Fc = {{ values = [0.0, 2.5, 5.0, 7.5, 10.0] }}
{extra}
[fem]
enabled = false
"""


def _run(folder, length=0.108, extra=""):
    config = folder.parent / f"{folder.name}.toml"
    config.write_text(TOML.format(length=length, extra=extra))
    assert main(["sweep", str(config), "--out", str(folder)]) == 0
    assert main(["fit", str(folder / "workspace.nc"), "--order", "3", "--out", str(folder)]) == 0
    return folder


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("compare")
    return {
        "short": _run(base / "short", 0.08),
        "default": _run(base / "default"),
        "again": _run(base / "again"),
        "lengths": _run(base / "lengths", extra='"robot.length" = { values = [0.08, 0.108] }'),
    }


def _page(out):
    return (out / "index.html").read_text()


def test_two_runs_give_one_page_with_every_figure_in_three_formats(runs, tmp_path):
    assert main(["compare", str(runs["short"]), str(runs["default"]), "--out", str(tmp_path)]) == 0
    page = _page(tmp_path)
    for fmt in ("png", "svg", "pdf"):
        assert (tmp_path / f"workspaces.{fmt}").stat().st_size > 0
    assert "Coefficients of ux side by side" in page and "Coefficients of uz" in page


def test_the_same_robot_twice_differs_by_nothing(runs, tmp_path):
    assert main(["compare", str(runs["default"]), str(runs["again"]), "--out", str(tmp_path)]) == 0
    cells = r"<td>again</td>\s*<td>(\d+)</td>\s*<td>([^<]+)</td>\s*<td>([^<]+)</td>"
    (row,) = re.findall(cells, _page(tmp_path).split("Differences from")[1])
    assert row == ("20", "0", "0")


def test_a_robot_axis_study_is_the_same_comparison_as_its_separate_runs(runs, tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    assert main(["compare", str(runs["lengths"]), "--out", str(one)]) == 0
    assert main(["compare", str(runs["short"]), str(runs["default"]), "--out", str(two)]) == 0

    def coefficient_cells(out):
        return re.findall(r"<td>(-?[0-9.e+-]+)</td>", _page(out).split("Coefficients of ux")[1])

    assert coefficient_cells(one) == coefficient_cells(two)
    assert (one / "trend.png").is_file()  # terms, fit error and linear share against length
    assert "robot.length=0.08" in _page(one)


def test_a_single_robot_is_refused_in_one_line(runs, tmp_path, capsys):
    assert main(["compare", str(runs["default"]), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "RUN" in err[0] and "two or more robots" in err[0]
    assert not (tmp_path / "o").exists()
