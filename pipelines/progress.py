"""Progress bars for long stages: shown on a terminal, silent otherwise."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from pipelines.executor import Executor


def progress_unordered(
    executor: Executor,
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    *,
    label: str,
    show: bool = True,
) -> Iterator[tuple[int, Any]]:
    """``executor.map_unordered(fn, items)`` with a rich progress bar when stderr is a
    terminal; yields ``(index, result)`` as each task finishes."""
    results = executor.map_unordered(fn, items)
    if not (show and sys.stderr.isatty()) or len(items) < 2:
        yield from results
        return
    from rich.progress import Progress

    with Progress(transient=True) as bar:
        task = bar.add_task(label, total=len(items))
        for index, result in results:
            bar.advance(task)
            yield index, result
