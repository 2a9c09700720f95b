"""The layers of the design card hold, and the contracts that enforce them can fail."""

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("rodsim", "femcheck", "pipelines", "reports")
LINT = Path(sys.executable).parent / "lint-imports"
#: The only pipelines modules reports may use: pure functions on result-file content.
REPORTS_MAY_USE = {"pipelines", "pipelines.surrogate"}


def _lint(root: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(LINT), "--no-cache"],
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
    )


def _copy_tree(tmp_path: Path) -> Path:
    for name in PACKAGES:
        shutil.copytree(ROOT / name, tmp_path / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_the_layer_contracts_hold():
    result = _lint(ROOT)
    assert result.returncode == 0, result.stdout[-2000:]


def test_a_solver_importing_the_pipelines_breaks_a_contract(tmp_path):
    tree = _copy_tree(tmp_path)
    section = tree / "rodsim" / "section.py"
    section.write_text("import pipelines.config  # noqa: F401\n" + section.read_text())
    result = _lint(tree)
    assert result.returncode != 0
    assert "rodsim is pure numerics" in result.stdout and "BROKEN" in result.stdout


def test_reports_is_forbidden_every_pipelines_module_but_the_polynomial():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (contract,) = [c for c in config["contracts"] if c["source_modules"] == ["reports"]]
    modules = {
        "pipelines." + p.stem for p in (ROOT / "pipelines").glob("*.py") if p.stem != "__init__"
    }
    assert set(contract["forbidden_modules"]) >= modules - REPORTS_MAY_USE
    assert {"rodsim", "femcheck"} <= set(contract["forbidden_modules"])


def test_the_solvers_do_no_file_io():
    # file access is the pipelines' job: no open/read/write call in rodsim or femcheck
    calls = (
        "open(",
        ".read_text(",
        ".write_text(",
        ".read_bytes(",
        ".write_bytes(",
        "to_netcdf(",
        "meshio.read(",
        "meshio.write(",
        "np.save",
        "np.load(",
        "Path.home(",
    )
    for package in ("rodsim", "femcheck"):
        for path in (ROOT / package).rglob("*.py"):
            text = path.read_text()
            found = [c for c in calls if c in text]
            assert not found, f"{path.relative_to(ROOT)} calls {found}"


def test_the_public_names_of_pipelines_are_listed_once_and_all_load():
    import pipelines

    assert pipelines.__all__ == sorted(pipelines._MODULE_OF)
    for name in pipelines.__all__:
        assert getattr(pipelines, name).__module__ == pipelines._MODULE_OF[name]
