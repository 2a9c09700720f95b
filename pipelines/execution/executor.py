"""One interface for running independent tasks: inline, a local process pool, or Dask.

Every executor yields ``(index, result)`` as each task finishes, so a stage can keep each
result the moment it exists (and resume after a kill); it places them by index, so its output
does not depend on where or in which order the tasks ran.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any, Protocol

from pipelines.errors import UserError
from pipelines.execution.scheduler import check_scheduler

#: Linux prctl option: the signal a process gets when its parent dies.
PR_SET_PDEATHSIG = 1
#: Seconds between looks at a stop request while waiting for pool tasks.
POLL = 0.1

_stop = {"requested": False}

@contextlib.contextmanager
def graceful_interrupts() -> Iterator[None]:
    """Ctrl-C and SIGTERM only set a flag in this block; the executors and the tasks look at it
    between pieces of work and raise ``KeyboardInterrupt`` there. (A signal arriving inside
    compiled numba code would otherwise surface as a SystemError.)"""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def request(signum, frame) -> None:
        _stop["requested"] = True

    previous = {sig: signal.signal(sig, request) for sig in (signal.SIGINT, signal.SIGTERM)}
    _stop["requested"] = False
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _stop["requested"] = False


def stop_requested() -> bool:
    """Whether Ctrl-C or SIGTERM came in a :func:`graceful_interrupts` block (for compiled
    work that returns to Python between chunks and ends there)."""
    return _stop["requested"]


def check_stop() -> None:
    """Raise ``KeyboardInterrupt`` if a stop was requested (call between pieces of work)."""
    if stop_requested():
        raise KeyboardInterrupt


class Executor(Protocol):
    """What a stage needs of an executor: run ``fn`` on every item, yield as they finish."""

    def map_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any]
    ) -> Iterator[tuple[int, Any]]:
        """``(index, fn(items[index]))`` for every item, in the order they finish."""
        ...


class InlineExecutor:
    """Runs tasks one after the other in this process (no start-up cost)."""

    def map_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any]
    ) -> Iterator[tuple[int, Any]]:
        """The tasks one after the other, looking for a stop request between them."""
        for k, item in enumerate(items):
            check_stop()
            yield k, fn(item)


def _die_with_parent() -> None:
    """Pool worker initializer: a worker is killed when its parent dies, even by SIGKILL
    (Linux prctl); elsewhere it ends when its parent's pool shuts down."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() == 1:  # the parent died before prctl took effect
            os._exit(1)


class PoolExecutor:
    """A local process pool with one single-threaded worker per core."""

    def __init__(self, workers: int) -> None:
        self._pool = ProcessPoolExecutor(max_workers=workers, initializer=_die_with_parent)

    def map_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any]
    ) -> Iterator[tuple[int, Any]]:
        """All tasks submitted at once; results as they finish."""
        pending = {self._pool.submit(fn, item): k for k, item in enumerate(items)}
        while pending:
            done, _ = wait(pending, timeout=POLL, return_when=FIRST_COMPLETED)
            check_stop()
            for future in done:
                yield pending.pop(future), future.result()

    def close(self, *, abort: bool = False) -> None:
        """Shut the pool down; with ``abort`` at once, ending running workers."""
        if abort:
            # stop now: queued tasks are dropped and running workers are ended
            for process in list(getattr(self._pool, "_processes", {}).values()):
                process.terminate()
        self._pool.shutdown(wait=not abort, cancel_futures=abort)


class DaskExecutor:
    """Tasks on a Dask distributed cluster (``tcp://host:port``)."""

    def __init__(self, address: str) -> None:
        from distributed import Client  # Dask loads in a second: only when a cluster is used

        try:
            self._client = Client(address, timeout="10s")
        except OSError as error:
            raise UserError(
                "execution.scheduler", address, f"a reachable Dask scheduler ({error})"
            ) from None

    def map_unordered(
        self, fn: Callable[[Any], Any], items: Sequence[Any]
    ) -> Iterator[tuple[int, Any]]:
        """All tasks on the cluster; results as they finish."""
        from distributed import as_completed  # dask loads only for a cluster (seconds)

        futures = self._client.map(fn, list(items), pure=False)
        index = {future.key: k for k, future in enumerate(futures)}
        for future in as_completed(futures):
            yield index[future.key], future.result()

    def close(self, *, abort: bool = False) -> None:
        """Leave the cluster (its workers belong to it)."""
        self._client.close()


@contextlib.contextmanager
def executor_for(
    tasks: int, scheduler: str | None = None, workers: int | None = None
) -> Iterator[Executor]:
    """The executor for ``tasks`` independent tasks.

    A Dask cluster when ``scheduler`` is given; else a process pool of ``workers`` processes
    (default: the cores of this machine), or inline when there is one task or one worker,
    where starting processes would cost more than it saves. On an exception (Ctrl-C
    included) the pool is stopped at once rather than waiting for its queue.
    """
    if scheduler:
        executor: Any = DaskExecutor(check_scheduler("execution.scheduler", scheduler))
    else:
        count = min(workers or os.cpu_count() or 1, tasks)
        executor = PoolExecutor(count) if count > 1 else InlineExecutor()
    try:
        yield executor
    except BaseException:
        if hasattr(executor, "close"):
            executor.close(abort=True)
        raise
    else:
        if hasattr(executor, "close"):
            executor.close()
