"""The shipped example configurations are valid and run."""

from pathlib import Path

import pytest

from pipelines.config import load_config
from pipelines.model import build_rod, sweep_loads

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_config_is_valid_and_builds_a_robot(path):
    config = load_config(path)
    rod = build_rod(config)
    sweep_loads(config, rod)
    assert rod.length > 0


def test_two_module_example_sweeps_and_converges():
    from pipelines.sweep import run_sweep

    dataset = run_sweep(
        load_config(Path(EXAMPLES[0]).parent / "two_modules.toml"), show_progress=False
    )
    assert int(dataset.converged.sum()) == dataset.converged.size
    assert dataset.length == pytest.approx(0.216)
