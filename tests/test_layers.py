"""The layers of the design card hold, and the contracts that enforce them can fail."""

import ast
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("rodsim", "femcheck", "pipelines", "reports")
LINT = Path(sys.executable).parent / "lint-imports"
#: The stage packages of pipelines: they compute, pipelines.stages writes their results.
STAGE_PACKAGES = ("sweep", "validate", "fit", "inverse", "calibrate", "simulate")
#: A module a newcomer reads in one sitting, and a function read at a glance (compiled
#: kernels excepted: a numba kernel is one loop that cannot call Python helpers cheaply).
MODULE_LINES, FUNCTION_LINES = 900, 100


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


def test_reports_is_forbidden_all_of_the_other_packages():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    (contract,) = [c for c in config["contracts"] if c.get("source_modules") == ["reports"]]
    assert set(contract["forbidden_modules"]) == {"rodsim", "femcheck", "pipelines"}
    assert "ignore_imports" not in contract, "reports reads files: no import of them allowed"


def _names(module: object) -> dict[str, str]:
    return {k: v for k, v in vars(module).items() if k.isupper() and isinstance(v, str)}


def test_the_report_reads_each_file_under_the_name_the_pipelines_write():
    # the two packages may not import each other: their names of the run folder's files agree
    # by this test alone
    import pipelines.files.names
    import reports.files

    read, written = _names(reports.files), _names(pipelines.files.names)
    assert read and {k: written.get(k) for k in read} == read


def test_a_stage_importing_the_command_line_breaks_the_layers(tmp_path):
    tree = _copy_tree(tmp_path)
    checks = tree / "pipelines" / "fit" / "checks.py"
    checks.write_text(checks.read_text() + "\n\ndef _late():\n    import pipelines.cli  # noqa\n")
    result = _lint(tree)
    assert result.returncode != 0
    assert "pipelines in layers" in result.stdout and "BROKEN" in result.stdout


def _module_imports() -> dict[str, set[str]]:
    """Every module of the four packages and the modules of the four packages it imports, at
    any level (module, function, ``TYPE_CHECKING``), a package's own parents left out."""
    modules = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in modules.items():
        here = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        targets = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                wanted = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = ".".join(here[: len(here) - node.level + 1] + [base] * bool(base))
                wanted = [f"{base}.{alias.name}" for alias in node.names] + [base]
            else:
                continue
            for target in wanted:
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != name and not name.startswith(target + "."):
                    targets.add(target)
        graph[name] = targets
    return graph


def test_no_module_imports_one_that_imports_it_back():
    graph = _module_imports()
    cycles = []

    def reaches(start: str, goal: str) -> bool:
        seen, stack = set(), [start]
        while stack:
            node = stack.pop()
            if node == goal:
                return True
            if node not in seen:
                seen.add(node)
                stack.extend(graph[node])
        return False

    for name, targets in graph.items():
        cycles += [(name, t) for t in targets if reaches(t, name)]
    assert not cycles, cycles


def test_the_stages_compute_and_only_pipelines_stages_writes_results():
    # a result is written by pipelines.stages (through pipelines.files): no stage package
    # writes a file itself
    calls = ("to_netcdf(", ".write_text(", ".write_bytes(", "np.save", "meshio.write(",
             'open("w"', "atomic_path(")
    for package in STAGE_PACKAGES:
        for path in (ROOT / "pipelines" / package).rglob("*.py"):
            found = [c for c in calls if c in path.read_text()]
            assert not found, f"{path.relative_to(ROOT)} calls {found}"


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


def _is_kernel(node: ast.FunctionDef) -> bool:
    return any("jit" in ast.unparse(decorator) for decorator in node.decorator_list)


def test_no_module_and_no_function_outgrows_a_reading():
    long_modules, long_functions = [], []
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            tree = ast.parse(path.read_text())
            functions = [n for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)]
            kernels = sum(_is_kernel(f) for f in functions)
            lines = len(path.read_text().splitlines())
            if lines > MODULE_LINES and kernels * 2 < len(functions):  # not a kernel file
                long_modules.append((str(path.relative_to(ROOT)), lines))
            long_functions += [
                (f"{path.relative_to(ROOT)}:{f.name}", f.end_lineno - f.lineno + 1)
                for f in functions
                if not _is_kernel(f) and f.end_lineno - f.lineno + 1 > FUNCTION_LINES
            ]
    assert not long_modules, long_modules
    assert not long_functions, long_functions
