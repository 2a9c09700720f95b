"""Progress bars for long stages: shown on a terminal, silent otherwise."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from pipelines.execution.executor import Executor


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
    from rich.progress import Progress  # only on a terminal: rich costs every command 0.1 s

    with Progress(transient=True) as bar:
        task = bar.add_task(label, total=len(items))
        for index, result in results:
            bar.advance(task)
            yield index, result


def _line():
    """A started rich progress line: description, bar, per cent, elapsed and ETA."""
    from rich.progress import (  # loaded only when a bar is drawn
        BarColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    bar = Progress(TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(),
                   TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                   transient=True)
    bar.__enter__()
    return bar


class PointProgress:
    """A rich progress line for a stage of slow points (the FEM's) on a terminal, silent
    otherwise: the points done plus the current point's estimated share (the ``fraction_done``
    of the state it is called with, femcheck's ``NewtonProgress``), with the Newton
    iteration, the residual and an ETA. The solver only calls back."""

    def __init__(self, total: int, *, show: bool = True) -> None:
        self.total, self.show, self.done = total, show and sys.stderr.isatty(), 0
        self._bar = self._task = None
        self.label = ""

    def __enter__(self) -> PointProgress:
        if self.show:
            self._bar = _line()
            self._task = self._bar.add_task("FEM", total=self.total)
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)

    def start_point(self, label: str) -> None:
        self.label = label

    def finish_point(self) -> None:
        self.done += 1
        if self._bar is not None:
            self._bar.update(self._task, completed=self.done)

    def __call__(self, state) -> None:
        if self._bar is not None:
            self._bar.update(
                self._task, completed=self.done + state.fraction_done,
                description=f"FEM {self.done + 1}/{self.total} {self.label} it "
                            f"{state.newton_iterations} |R| {state.residual_norm:.0e}")


class ProgressLine:
    """A rich progress line on a terminal, silent otherwise: a description, and with a
    ``total`` the share done and an ETA (simulate: over simulated time); without one, a
    running count (calibrate: the sweeps of the model so far)."""

    def __init__(self, label: str, *, total: float | None = None, show: bool = True) -> None:
        self.label, self.total = label, total
        self.show = show and sys.stderr.isatty()
        self._bar = self._task = None

    def __enter__(self) -> ProgressLine:
        if self.show:
            self._bar = _line()
            self._task = self._bar.add_task(self.label, total=self.total)
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)

    def update(self, completed: float, text: str) -> None:
        """``completed`` of the total so far, said as ``text`` after the label."""
        if self._bar is not None:
            self._bar.update(self._task, completed=completed,
                             description=f"{self.label} {text}")
