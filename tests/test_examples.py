"""The shipped examples and the README's Python code run as they are written."""

import re
import runpy
from pathlib import Path

import pytest

from pipelines.config import load_config
from pipelines.model import build_rod, load_family

ROOT = Path(__file__).parent.parent
EXAMPLES = ROOT / "examples"
CONFIGS = sorted(EXAMPLES.glob("*.toml"))
SCRIPTS = sorted(EXAMPLES.glob("*.py"))


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_example_config_is_valid_and_builds_a_robot(path):
    config = load_config(path)
    rod = build_rod(config)
    load_family(config, rod)
    assert rod.length > 0


def test_two_module_example_sweeps_and_converges():
    from pipelines.sweep.solve import run_sweep

    dataset = run_sweep(load_config(EXAMPLES / "two_modules.toml"), show_progress=False)
    assert int(dataset.converged.sum()) == dataset.converged.size
    assert dataset.length == pytest.approx(0.216)


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_example_script_runs(path, capsys):
    runpy.run_path(str(path), run_name="__main__")
    assert capsys.readouterr().out.strip(), f"{path.name} printed nothing"


def readme_python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_the_readme_has_python_examples():
    assert readme_python_blocks()


@pytest.mark.parametrize("index", range(len(readme_python_blocks())))
def test_readme_python_block_runs(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    exec(compile(readme_python_blocks()[index], f"README.md block {index}", "exec"), {})
    assert capsys.readouterr().out.strip(), "a README example should show its result"
