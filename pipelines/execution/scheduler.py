"""A Dask scheduler's address, checked: a module of its own, light enough for the command line
and the config to import without loading the executors."""

from __future__ import annotations

from pipelines.errors import UserError

#: Address schemes of a Dask scheduler.
SCHEDULER_SCHEMES = ("tcp://", "tls://", "inproc://")


def check_scheduler(key: str, address: str) -> str:
    """``address`` if it looks like a Dask scheduler address, else UserError under ``key``.

    Examples
    --------
    >>> check_scheduler("--scheduler", "tcp://host:8786")
    'tcp://host:8786'
    >>> check_scheduler("--scheduler", "host:8786")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: --scheduler = 'host:8786': a Dask scheduler address like ...
    """
    scheme = next((s for s in SCHEDULER_SCHEMES if address.startswith(s)), None)
    if scheme is None or len(address) == len(scheme):
        raise UserError(key, address, "a Dask scheduler address like tcp://host:8786")
    return address
