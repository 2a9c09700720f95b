"""Progress bars for long stages: shown on a terminal, silent otherwise."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

from pipelines.executor import Executor


def progress_map(
    executor: Executor,
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    label: str,
    show: bool = True,
) -> list[Any]:
    """``list(executor.map(fn, items))`` with a rich progress bar when stderr is a terminal."""
    results = executor.map(fn, items)
    if not (show and sys.stderr.isatty()) or len(items) < 2:
        return list(results)
    from rich.progress import Progress

    with Progress(transient=True) as bar:
        task = bar.add_task(label, total=len(items))
        out = []
        for result in results:
            out.append(result)
            bar.advance(task)
        return out
