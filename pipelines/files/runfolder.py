"""A run folder in use: one run at a time, no stale temporary files, content digests.

Every command that writes into a run folder holds :func:`claim` for as long as it works: an
exclusive ``flock`` on ``DIR/.cache/lock`` (released by the kernel when the process ends, even
by SIGKILL, so a crashed run never blocks the next), with the holder's pid written inside. A
second command on the same folder exits with code 2 and says who holds it. With the lock held,
the temporary files of an earlier, killed run (``.*.part``) are removed.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from pipelines.errors import UserError
from pipelines.files.names import CACHE_DIR, REPORT_SCRATCH

#: The lock file in the run folder's cache folder.
LOCK = "lock"


@contextlib.contextmanager
def claim(run_dir: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the run folder ``run_dir`` (created if missing) for the duration of the block.

    Raises
    ------
    UserError
        Another process holds the folder (key ``--out``; the message names its pid).

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> with claim(folder) as held:
    ...     (held / ".cache" / "lock").read_text().strip() == str(os.getpid())
    True
    """
    folder = Path(run_dir)
    cache = folder / CACHE_DIR
    cache.mkdir(parents=True, exist_ok=True)
    handle = (cache / LOCK).open("a+")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "another process"
            raise UserError(
                "--out",
                str(folder),
                f"a run folder no other softreach command is using (pid {holder} holds "
                f"{cache / LOCK}; wait for it or use another folder)",
            ) from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        try:
            remove_stale_parts(folder)
            yield folder
        finally:
            _tidy(cache)
    finally:
        handle.close()  # closing releases the lock


def _tidy(cache: Path) -> None:
    """Leave no trace of a command that wrote nothing: a cache folder holding only the lock
    goes. The lock file is unlinked while still held, so a command that opens it now finds it
    locked and one that comes later creates a fresh one: never two holders."""
    if [p.name for p in cache.iterdir()] == [LOCK]:
        (cache / LOCK).unlink(missing_ok=True)
        cache.rmdir()


def remove_stale_parts(folder: Path) -> list[Path]:
    """Delete what an interrupted command left in ``folder``: the ``.*.part`` files of its
    writes (and below) and the report's scratch folders (:data:`REPORT_SCRATCH`); called by
    :func:`claim` with the folder held, so none of them is another command's work in progress.

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> (folder / f"{REPORT_SCRATCH}4242-00ff").mkdir()
    >>> _ = (folder / "workspace.nc").write_text("kept")
    >>> [p.name for p in remove_stale_parts(folder)], [p.name for p in folder.iterdir()]
    (['.report-4242-00ff'], ['workspace.nc'])
    """
    stale = [p for p in folder.rglob(".*.part") if p.is_file()]
    for path in stale:
        path.unlink(missing_ok=True)
    scratch = [p for p in folder.glob(f"{REPORT_SCRATCH}*") if p.is_dir()]
    for path in scratch:
        shutil.rmtree(path, ignore_errors=True)
    return stale + scratch


def digest(path: str | os.PathLike[str]) -> dict[str, int | str]:
    """Content digest of a file: ``{"sha256": hex, "size": bytes}``.

    Examples
    --------
    >>> import tempfile
    >>> path = Path(tempfile.mkdtemp()) / "a.txt"
    >>> _ = path.write_text("abc")
    >>> digest(path)["size"], digest(path)["sha256"][:12]
    (3, 'ba7816bf8f01')
    """
    sha = hashlib.sha256()
    with Path(path).open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            sha.update(block)
    return {"sha256": sha.hexdigest(), "size": Path(path).stat().st_size}
