"""Paths read from result files stay inside the run folder (the reliability issue).

``validation.nc`` lists its meshes in ``vtu_files``; an entry that leads out of the run folder
(``../x.vtu``, an absolute path, a symbolic link pointing out) is never opened: the report
warns, names it on the page and renders without that 3D picture.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
import xarray as xr

import reports.offscreen
import reports.render3d
from reports import build_report
from reports.data import inside_run, load_run


def _list_vtus(run: Path, entries: list[str]) -> None:
    path = run / "validation.nc"
    with xr.open_dataset(path) as ds:
        validation = ds.load()
    validation.attrs["vtu_files"] = json.dumps(entries)
    validation.to_netcdf(path)


@pytest.fixture
def escaping_run(run_factory: Callable[..., Path], tmp_path: Path) -> tuple[Path, list[str]]:
    """A run whose vtu_files list one good mesh and three that lead outside the folder."""
    run = run_factory()
    good = sorted((run / "fem").glob("*.vtu"))[0]
    outside = tmp_path / "secret.vtu"
    shutil.copy(good, outside)
    (run / "fem" / "link.vtu").symlink_to(outside)
    escaping = [f"../{outside.name}", str(outside), "fem/link.vtu"]
    _list_vtus(run, [good.relative_to(run).as_posix(), *escaping])
    return run, escaping


def test_entries_leading_out_of_the_run_folder_are_refused_with_a_warning(escaping_run):
    run, escaping = escaping_run
    with pytest.warns(UserWarning, match="outside the run folder"):
        data = load_run(run)
    assert data.refused_vtu == escaping
    assert [p.name for p in data.vtu_files] == [sorted((run / "fem").glob("point_*.vtu"))[0].name]
    assert all(p.resolve().is_relative_to(run.resolve()) for p in data.vtu_files)


def test_the_report_still_renders_and_names_the_refused_entries(escaping_run, monkeypatch):
    run, escaping = escaping_run
    opened: list[Path] = []
    render = reports.render3d.fem_module

    def spy(data, vtu, path, point, **options):
        opened.append(Path(vtu))
        return render(data, vtu, path, point, **options)

    monkeypatch.setattr(reports.render3d, "fem_module", spy)
    with pytest.warns(UserWarning):
        index = build_report(run, formats=("png",))
    page = index.read_text(encoding="utf-8")
    assert "outside the run folder, not opened" in page
    assert all(entry in page for entry in escaping)
    assert [p.parent.name for p in opened] == ["fem"]
    assert all(p.resolve().is_relative_to(run.resolve()) for p in opened)


def test_the_renderer_refuses_a_mesh_outside_the_run_folder_without_opening_it(
    run_factory: Callable[..., Path], tmp_path: Path, monkeypatch
) -> None:
    run = run_factory(validation=False)
    data = load_run(run)
    monkeypatch.setattr(
        reports.offscreen,
        "pyvista_offscreen",
        lambda: pytest.fail("PyVista asked to open a file outside the run"),
    )
    with pytest.raises(ValueError, match="outside the run folder"):
        reports.render3d.fem_module(data, run / ".." / "x.vtu", tmp_path / "x.png", None)


@pytest.mark.parametrize(
    "entry, inside",
    [
        ("fem/point_00.vtu", True),
        ("fem/../fem/point_00.vtu", True),
        ("../x.vtu", False),
        ("fem/../../x.vtu", False),
        ("/etc/passwd", False),
    ],
)
def test_inside_run_resolves_before_deciding(tmp_path: Path, entry: str, inside: bool) -> None:
    assert (inside_run(tmp_path / "run", entry) is not None) is inside
