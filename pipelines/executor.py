"""One interface for running independent tasks: inline, a local process pool, or Dask.

Every executor yields results in task order as they become ready, so a stage's output does not
depend on where its tasks ran, and a progress bar can follow it.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Protocol

from pipelines.errors import UserError


class Executor(Protocol):
    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[Any]: ...


class InlineExecutor:
    """Runs tasks one after the other in this process (no start-up cost)."""

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        return (fn(item) for item in items)


class PoolExecutor:
    """A local process pool with one single-threaded worker per core."""

    def __init__(self, workers: int) -> None:
        self._pool = ProcessPoolExecutor(max_workers=workers)

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        return self._pool.map(fn, items)

    def close(self) -> None:
        self._pool.shutdown()


class DaskExecutor:
    """Tasks on a Dask distributed cluster (``tcp://host:port``), gathered in order."""

    def __init__(self, address: str) -> None:
        from distributed import Client

        try:
            self._client = Client(address, timeout="10s")
        except OSError as error:
            raise UserError(
                "execution.scheduler", address, f"a reachable Dask scheduler ({error})"
            ) from None

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        futures = self._client.map(fn, list(items), pure=False)
        return (future.result() for future in futures)

    def close(self) -> None:
        self._client.close()


@contextlib.contextmanager
def executor_for(
    tasks: int, scheduler: str | None = None, workers: int | None = None
) -> Iterator[Executor]:
    """The executor for ``tasks`` independent tasks.

    A Dask cluster when ``scheduler`` is given; else a process pool of ``workers`` processes
    (default: the cores of this machine), or inline when there is one task or one worker,
    where starting processes would cost more than it saves.
    """
    if scheduler:
        if not scheduler.startswith(("tcp://", "tls://", "inproc://")):
            raise UserError("execution.scheduler", scheduler, "an address like tcp://host:8786")
        executor: Any = DaskExecutor(scheduler)
    else:
        count = min(workers or os.cpu_count() or 1, tasks)
        executor = PoolExecutor(count) if count > 1 else InlineExecutor()
    try:
        yield executor
    finally:
        if hasattr(executor, "close"):
            executor.close()
