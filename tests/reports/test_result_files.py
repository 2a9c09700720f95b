"""Files for other tools and the command line around them: modes, meshes, --version, fit."""

from __future__ import annotations

import importlib.metadata
import json
import os
import stat
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

from pipelines.files.atomic import atomic_path
from reports.data import load_run
from reports.fem_meshes import vtu_configuration, write_reference_vtu

from .conftest import quick_report


@pytest.fixture
def umask() -> Iterator[Callable[[int], None]]:
    """Set the process umask for one test and put the old one back."""
    previous = os.umask(0o022)
    os.umask(previous)
    yield os.umask
    os.umask(previous)


@pytest.mark.parametrize("mask, mode", [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_result_files_get_the_mode_the_umask_gives_new_files(
    tmp_path: Path, umask: Callable[[int], None], mask: int, mode: int
) -> None:
    umask(mask)
    plain = tmp_path / "plain.txt"
    plain.write_text("x")  # what open() gives under this umask
    with atomic_path(tmp_path / "result.json") as tmp:
        tmp.write_text("{}")
    assert stat.S_IMODE((tmp_path / "result.json").stat().st_mode) == mode
    assert stat.S_IMODE(plain.stat().st_mode) == mode


def test_the_report_folder_is_readable_by_the_group(run_factory: Callable[..., Path]) -> None:
    # a page without its 3D renders: the modes are the folder's, whatever it holds
    report = quick_report(run_factory(validation=False))
    mask = os.umask(0o022)
    os.umask(mask)
    assert stat.S_IMODE(report.parent.stat().st_mode) == 0o777 & ~mask
    for path in report.parent.iterdir():
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask, path.name


def test_the_report_copies_meshes_with_reference_points(
    run_factory: Callable[..., Path], tmp_path: Path
) -> None:
    import meshio

    run = run_factory()
    data = load_run(run)
    source = data.vtu_files[0]
    assert vtu_configuration(source)["stored"] == "deformed"  # as femcheck writes them
    copy = tmp_path / "copy.vtu"
    info = write_reference_vtu(data, source, copy)
    assert info == {"field": "displacement", "stored": "deformed"}
    original, reference = meshio.read(source), meshio.read(copy)
    u = reference.point_data["displacement"]
    # Warp By Vector adds the displacement to the points: it must give the stored deformed mesh
    np.testing.assert_allclose(reference.points + u, original.points, atol=1e-15)
    # and the reference configuration of the module is straight along z
    top = reference.points[:, 2] > -1e-12
    bottom = reference.points[:, 2] < reference.points[:, 2].min() + 1e-12
    np.testing.assert_allclose(
        reference.points[bottom, :2].mean(axis=0),
        reference.points[top, :2].mean(axis=0),
        atol=1e-12,
    )
    assert vtu_configuration(copy)["stored"] == "reference"
    with pytest.raises(ValueError, match="outside the run folder"):
        write_reference_vtu(data, copy, tmp_path / "again.vtu")


def test_the_page_lists_the_mesh_copies_and_says_what_the_sources_hold(full_report: Path) -> None:
    text = " ".join(full_report.read_text(encoding="utf-8").split())
    copies = sorted(full_report.parent.glob("fem_point_*.vtu"))
    assert copies
    for copy in copies:
        assert f'<a href="{copy.name}">{copy.name}</a>' in text
    assert "Warp By Vector" in text
    assert "deformed points (Warp By Vector on the source would deform twice)" in text


def test_version_prints_the_installed_version(capsys: pytest.CaptureFixture[str]) -> None:
    from pipelines.cli import main

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out.startswith(f"softreach {importlib.metadata.version('softreach')} ")


def test_fit_says_which_order_it_chose_and_why(
    run_factory: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from pipelines.cli import main

    run = run_factory(fit=False, validation=False)
    out = tmp_path / "fit"
    assert main(["fit", str(run / "workspace.nc"), "--out", str(out), "--order", "2"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    fit = json.loads((out / "fit.json").read_text())
    for name, entry in fit["outputs"].items():
        cv = dict(zip(entry["cv"]["orders"], entry["cv"]["rmse"], strict=True))
        line = next(x for x in lines if x.startswith(f"{name}: "))
        assert line.startswith(f"{name}: order 2 (fixed by --order 2")
        assert f"leave-one-out RMSE {cv[2] * 1e3:.3g} mm" in line
    assert main(["fit", str(run / "workspace.nc"), "--out", str(out), "--order", "auto"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    fit = json.loads((out / "fit.json").read_text())
    for name, entry in fit["outputs"].items():
        line = next(x for x in lines if x.startswith(f"{name}: "))
        assert line.startswith(f"{name}: order {entry['order']} (--order auto")
