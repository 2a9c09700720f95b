"""The interactive 3D view beside the report (``report/viewer.html``, :mod:`reports.viewer`).

Expectations come from the files (the report's mesh copies read with meshio, workspace.nc with
xarray), never from the viewer's own code; the page's scene is read back from the written
HTML.
"""

from __future__ import annotations

import itertools
import json
import re
import shutil
import subprocess
from collections.abc import Callable
from html.parser import HTMLParser
from pathlib import Path

import meshio
import numpy as np
import pytest
import xarray as xr
from scipy.spatial import cKDTree

from reports.data import load_run
from reports.page.downloads import files
from reports.page.renders import copy_meshes
from reports.viewer import VIEWER, write_viewer

ROUNDING = 0.0051
"""Coordinates are written to 0.01 mm: a point may be this far from the exact one [mm]."""

HEX_FACES = ((0, 1, 2, 3), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7))
TET_FACES = ((0, 1, 2), (0, 1, 3), (1, 2, 3), (0, 2, 3))


def page_scene(page: Path) -> dict:
    """The scene inline in ``viewer.html``, parsed as JSON."""
    found = re.search(r"^const SCENE = (.*);$", page.read_text(encoding="utf-8"), re.MULTILINE)
    assert found, "the page holds its scene inline"
    return json.loads(found.group(1))


def outer_faces(mesh: meshio.Mesh) -> list[tuple[int, ...]]:
    """Faces of the volume cells that belong to one cell only: the mesh's outer surface."""
    count: dict[tuple[int, ...], list[tuple[int, ...]]] = {}
    for block in mesh.cells:
        local = {"hexahedron": HEX_FACES, "tetra": TET_FACES}[block.type]
        for cell in block.data:
            for face in local:
                corners = tuple(int(cell[k]) for k in face)
                count.setdefault(tuple(sorted(corners)), []).append(corners)
    return [faces[0] for faces in count.values() if len(faces) == 1]


def surface_area(points: np.ndarray, faces: list[tuple[int, ...]]) -> float:
    """Area of planar polygons, each split into a fan of triangles."""
    area = 0.0
    for face in faces:
        a = points[face[0]]
        for b, c in itertools.pairwise(face[1:]):
            area += 0.5 * float(np.linalg.norm(np.cross(points[b] - a, points[c] - a)))
    return area


def triangle_area(module: dict) -> float:
    points = np.reshape(module["points"], (-1, 3))
    triangles = np.reshape(module["triangles"], (-1, 3))
    return surface_area(points, [tuple(t) for t in triangles])


def expected_surface(copy: Path) -> dict[str, np.ndarray | int | float]:
    """From a report copy (reference points + displacement): the outer surface's deformed
    points [mm], |u| at them [mm], its triangle count and its deformed area [mm²]."""
    mesh = meshio.read(copy)
    faces = outer_faces(mesh)
    used = np.unique(np.concatenate(faces))
    deformed = (mesh.points + mesh.point_data["displacement"]) * 1e3
    return {
        "points": deformed[used],
        "u": np.linalg.norm(mesh.point_data["displacement"][used], axis=1) * 1e3,
        "on_plane": int(np.sum(np.abs(mesh.points[used, 1]) < 1e-12)),
        "triangles": sum(len(f) - 2 for f in faces),
        "area": surface_area(deformed, faces),
    }


def keep_half(vtu: Path) -> None:
    """Rewrite a FEM mesh as the half model y <= 0 (the cells on that side, their points)."""
    mesh = meshio.read(vtu)
    cells = mesh.cells[0].data
    keep = cells[(mesh.points[cells, 1] <= 1e-12).all(axis=1)]
    used = np.unique(keep)
    new_index = np.full(len(mesh.points), -1)
    new_index[used] = np.arange(len(used))
    meshio.write(vtu, meshio.Mesh(
        mesh.points[used], [("hexahedron", new_index[keep])],
        point_data={"displacement": mesh.point_data["displacement"][used]},
    ))


@pytest.fixture
def viewer_of(tmp_path: Path) -> Callable[[Path], tuple[Path, Path]]:
    """Write the report's mesh copies and viewer.html of a run folder into a fresh folder;
    return the page and the folder."""

    def make(run: Path) -> tuple[Path, Path]:
        folder = tmp_path / f"report-{run.name}"
        folder.mkdir()
        data = load_run(run)
        rows, errors = copy_meshes(data, folder)
        assert rows and not errors
        return write_viewer(data, folder), folder

    return make


def test_each_fem_module_is_the_surface_of_its_copy_deformed_by_its_displacement(
    run_factory: Callable[..., Path], viewer_of: Callable[[Path], tuple[Path, Path]]
) -> None:
    page, folder = viewer_of(run_factory())
    modules = page_scene(page)["modules"]
    copies = sorted(folder.glob("fem_point_*.vtu"))
    assert [m["name"] for m in modules] == [c.name for c in copies]
    for module, copy in zip(modules, copies, strict=True):
        want = expected_surface(copy)
        points = np.reshape(module["points"], (-1, 3))
        assert not module["half"]
        assert len(module["triangles"]) // 3 == want["triangles"]
        assert len(points) == len(want["points"])
        # every drawn point is a deformed surface point of the file (reference + u), and the
        # colour value |u| is the file's displacement there
        distance, nearest = cKDTree(want["points"]).query(points)
        assert distance.max() < np.sqrt(3) * ROUNDING
        assert len(set(nearest.tolist())) == len(points)
        np.testing.assert_allclose(module["u"], want["u"][nearest], atol=6e-4)
        assert module["u_max"] == pytest.approx(float(want["u"].max()), abs=6e-4)
        # the triangles join the right points: they cover the deformed surface's area
        assert triangle_area(module) == pytest.approx(want["area"], rel=1e-3)


def test_a_half_model_is_mirrored_to_the_full_module(
    run_factory: Callable[..., Path], viewer_of: Callable[[Path], tuple[Path, Path]]
) -> None:
    run = run_factory()
    for vtu in sorted((run / "fem").glob("*.vtu")):
        keep_half(vtu)
    page, folder = viewer_of(run)
    for module, copy in zip(page_scene(page)["modules"], sorted(folder.glob("fem_*.vtu")),
                            strict=True):
        want = expected_surface(copy)
        points = np.reshape(module["points"], (-1, 3))
        assert module["half"]
        assert len(module["triangles"]) // 3 == 2 * want["triangles"]
        # the halves share their points on the symmetry plane y = 0
        assert len(points) == 2 * len(want["points"]) - want["on_plane"]
        assert points[:, 1].max() == pytest.approx(-points[:, 1].min(), abs=0.011)
        assert triangle_area(module) == pytest.approx(2 * want["area"], rel=1e-3)
        assert "half model" in " ".join(module["notes"])


def test_the_rod_inside_each_module_is_the_workspace_centreline_at_its_loads(
    run_factory: Callable[..., Path], viewer_of: Callable[[Path], tuple[Path, Path]]
) -> None:
    run = run_factory()
    page, _ = viewer_of(run)
    ws = xr.open_dataset(run / "workspace.nc").load()
    val = xr.open_dataset(run / "validation.nc").load()
    modules = page_scene(page)["modules"]
    assert len(modules) == val.sizes["point"]
    for k, module in enumerate(modules):
        fe, fc = float(val["Fe"][k]), float(val["Fc"][k])
        line = ws["centerline"].sel(Fe=fe, Fc=fc).transpose("node", "xyz").values * 1e3
        np.testing.assert_allclose(np.reshape(module["rod"], (-1, 3)), line, atol=ROUNDING)
        assert module["loads"] == f"Fe = {fe:.3g} N, Fc = {fc:.3g} N"
        assert module["converged"] == (int(val["converged"][k]) == 1)


def test_the_workspace_tips_are_workspace_nc_s_tips_of_every_case(
    run_factory: Callable[..., Path], tmp_path: Path
) -> None:
    run = run_factory(validation=False)
    scene = page_scene(write_viewer(load_run(run), tmp_path))
    ws = xr.open_dataset(run / "workspace.nc").load().transpose("Fe", "Fc", ...)
    tips = np.stack([ws[k].values for k in "xyz"], axis=-1).reshape(-1, 3) * 1e3
    np.testing.assert_allclose(np.reshape(scene["workspace"]["tips"], (-1, 3)), tips,
                               atol=ROUNDING)
    assert scene["workspace"]["converged"] == (ws["converged"].values.ravel() == 1).tolist()
    assert False in scene["workspace"]["converged"]  # the synthetic run's one failed case
    # the centrelines of the four corners of the (Fe, Fc) box
    lines = scene["workspace"]["centrelines"]
    assert len(lines) == 4
    for line, (i, j) in zip(lines, itertools.product((0, -1), (0, -1)), strict=True):
        want = ws["centerline"].values[i, j] * 1e3
        np.testing.assert_allclose(np.reshape(line["points"], (-1, 3)), want, atol=ROUNDING)
    # a run without FEM shows the workspace only
    assert scene["modules"] == [] and scene["errors"] == []


def test_a_workspace_without_centrelines_is_said_on_the_page(
    run_factory: Callable[..., Path], tmp_path: Path
) -> None:
    run = run_factory(validation=False)
    ws = xr.open_dataset(run / "workspace.nc").load().drop_vars("centerline")
    ws.to_netcdf(run / "workspace.nc")
    page = write_viewer(load_run(run), tmp_path)
    text = " ".join(page.read_text(encoding="utf-8").split())
    assert "workspace.nc has no centerline: no rod centrelines drawn" in text
    assert page_scene(page)["workspace"]["centrelines"] == []


class _Links(HTMLParser):
    """Every src and href of a page, and its script elements."""

    def __init__(self) -> None:
        super().__init__()
        self.links: list[str] = []
        self.scripts: list[dict[str, str | None]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.links += [v or "" for k, v in attrs if k in ("src", "href")]
        if tag == "script":
            self.scripts.append(dict(attrs))


def test_the_page_links_nothing_outside_the_report_folder(
    run_factory: Callable[..., Path], viewer_of: Callable[[Path], tuple[Path, Path]]
) -> None:
    page, _ = viewer_of(run_factory())
    html = page.read_text(encoding="utf-8")
    parsed = _Links()
    parsed.feed(html)
    assert parsed.links == ["index.html"]
    for link in parsed.links:
        assert not link.startswith(("http:", "https:", "//")), link
    assert parsed.scripts == [{}], "one inline script, no src"
    assert "http://" not in html and "https://" not in html


def test_the_main_page_lists_the_viewer_only_when_it_is_written(
    run_factory: Callable[..., Path],
) -> None:
    data = load_run(run_factory(validation=False))
    listed = [f for f in files(data, viewer=True) if f["href"] == VIEWER]
    assert len(listed) == 1 and listed[0]["what"].startswith("interactive 3D view")
    assert VIEWER not in [f["href"] for f in files(data)]


FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", "--hide-scrollbars", "--no-first-run",
         "--disable-background-networking", "--window-size=1200,800",
         "--virtual-time-budget=5000"]
"""Chromium without a GPU: WebGL drawn in software by SwiftShader."""


class _Body(HTMLParser):
    """The attributes of a dumped DOM's ``<body>``."""

    def __init__(self) -> None:
        super().__init__()
        self.body: dict[str, str | None] = {}

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "body" and not self.body:
            self.body = dict(attrs)


def open_in_chromium(page: Path, profile: Path, shot: Path) -> dict[str, str | None]:
    """Open ``page`` by file:// in headless Chromium, screenshot it to ``shot``; return the
    attributes of the dumped DOM's ``<body>``."""
    done = subprocess.run(
        [str(shutil.which("chromium")), *FLAGS, f"--user-data-dir={profile}",
         f"--screenshot={shot}", "--dump-dom", page.resolve().as_uri()],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    parsed = _Body()
    parsed.feed(done.stdout)
    return parsed.body


def coloured_share(shot: Path, body: dict[str, str | None]) -> float:
    """Share of the canvas's pixels in the screenshot that are coloured (not white or grey)."""
    from PIL import Image

    left, top, width, height = (int(v) for v in (body["data-canvas"] or "").split(","))
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=int)
    canvas = pixels[top:min(top + height, pixels.shape[0]), left:left + width]
    colourful = (canvas.max(axis=-1) - canvas.min(axis=-1)) > 40
    return float(colourful.mean())


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")
def test_headless_chromium_draws_the_module(
    run_factory: Callable[..., Path],
    viewer_of: Callable[[Path], tuple[Path, Path]],
    tmp_path: Path,
) -> None:
    page, _ = viewer_of(run_factory())
    scene = page_scene(page)
    shot = tmp_path / "viewer.png"
    body = open_in_chromium(page, tmp_path / "profile", shot)
    assert "data-error" not in body, body.get("data-error")
    assert body.get("data-drawn") == "yes", body
    assert body["data-view"] == "m0"
    assert int(body["data-triangles"] or 0) == len(scene["modules"][0]["triangles"]) // 3
    # the canvas, cut out of the screenshot, is coloured by the module's colour map
    assert coloured_share(shot, body) > 0.05
    _, _, width, height = (int(v) for v in (body["data-canvas"] or "").split(","))
    assert int(body["data-pixels"] or 0) > 0.05 * width * height


PROBE = """<script>
// drag (pointer 1: the mouse), zoom, opaque surface, the workspace, the last module, reset
const c = document.getElementById("view");
const ev = (type, x, y) =>
  c.dispatchEvent(new PointerEvent(type, {clientX: x, clientY: y, pointerId: 1}));
ev("pointerdown", 500, 400); ev("pointermove", 700, 300); ev("pointerup", 700, 300);
c.dispatchEvent(new WheelEvent("wheel", {deltaY: -300, cancelable: true}));
document.getElementById("see").click();
const pick = document.getElementById("pick");
for (const value of ["w", pick.options[pick.options.length - 2].value]) {
  pick.value = value;
  pick.dispatchEvent(new Event("change"));
}
document.getElementById("reset").click();
document.body.dataset.probe = "done " + pick.value;
</script></body>"""


@pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")
def test_the_controls_redraw_without_errors(
    run_factory: Callable[..., Path],
    viewer_of: Callable[[Path], tuple[Path, Path]],
    tmp_path: Path,
) -> None:
    page, _ = viewer_of(run_factory())
    probe = page.with_name("probe.html")  # beside the page: opened by file:// as it is
    probe.write_text(page.read_text(encoding="utf-8").replace("</body>", PROBE, 1))
    shot = tmp_path / "controls.png"
    body = open_in_chromium(probe, tmp_path / "profile", shot)
    assert "data-error" not in body, body.get("data-error")
    assert body.get("data-probe") == f"done m{len(page_scene(page)['modules']) - 1}"
    assert coloured_share(shot, body) > 0.05, "the last module, opaque, is drawn"


def test_surfaces_are_decimated_only_when_the_scene_would_be_too_large(
    run_factory: Callable[..., Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    data = load_run(run_factory())
    whole = page_scene(write_viewer(data, tmp_path))["modules"]
    assert not any("decimated" in " ".join(m["notes"]) for m in whole)
    size = (tmp_path / VIEWER).stat().st_size
    monkeypatch.setattr("reports.viewer.MAX_JSON_BYTES", size // 2)
    small = page_scene(write_viewer(data, tmp_path))
    assert len(json.dumps(small, separators=(",", ":"))) <= size // 2
    for before, after in zip(whole, small["modules"], strict=True):
        assert len(after["triangles"]) < len(before["triangles"])
        assert "decimated" in " ".join(after["notes"])
        # what is left still carries the displacement colours
        assert len(after["u"]) == len(after["points"]) // 3
        assert max(after["u"]) == pytest.approx(max(before["u"]), rel=0.2)
