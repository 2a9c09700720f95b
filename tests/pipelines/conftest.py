import pytest

from pipelines.cli import main

SMALL_TOML = """
title = "small test study"
[robot]
elements = 12
[sweep]
Fe = { start = 0.0, stop = 4.0, step = 1.0 }
Fc = { start = 0.0, stop = 10.0, step = 1.0 }
[fem]
enabled = false
"""


@pytest.fixture
def small_config(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(SMALL_TOML)
    return path


def command_in_process(capsys, *args: str) -> tuple[int, str]:
    """A softreach command run by its entry point in this process (no interpreter start):
    the exit code and what it wrote to stderr."""
    capsys.readouterr()
    code = main(list(args))
    return code, capsys.readouterr().err
