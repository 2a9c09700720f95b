"""``python -m pipelines.cli``: the ``softreach`` command."""

from pipelines.cli import console

console()
