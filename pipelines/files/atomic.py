"""Atomic file writes: a result either exists whole or not at all.

A finished file gets the mode a plain ``open(path, "w")`` would have given it, ``0o666`` less
the process umask (``-rw-r--r--``, 0644, under the usual umask 022; a stricter umask such as
077 keeps results private), not the 0600 of the temporary file it was written as.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

#: Permission bits of a new file before the umask is applied (as ``open`` uses).
NEW_FILE_BITS = 0o666


def current_umask() -> int:
    """The process umask, read without changing it where the system allows.

    Linux states it in ``/proc/self/status``; elsewhere it is read by setting it and putting
    it back at once (``os.umask`` has no read-only form before Python 3.13).

    Returns
    -------
    int
        The umask bits, e.g. ``0o022``.

    Examples
    --------
    >>> previous = os.umask(0o027)
    >>> oct(current_umask())
    '0o27'
    >>> _ = os.umask(previous)
    """
    try:
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o077)
    os.umask(mask)
    return mask


def result_mode() -> int:
    """Permission bits of a finished result file: ``0o666`` less the umask.

    Returns
    -------
    int
        E.g. ``0o644`` under umask 022.

    Examples
    --------
    >>> previous = os.umask(0o022)
    >>> oct(result_mode())
    '0o644'
    >>> _ = os.umask(previous)
    """
    return NEW_FILE_BITS & ~current_umask()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only if the block succeeds.

    The file is given :func:`result_mode` before the rename, so the finished result is as
    readable as any file the user creates (the temporary one is private while it is written).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_path(out) as tmp:
    ...     _ = tmp.write_text("done")
    >>> out.read_text()
    'done'
    >>> (out.stat().st_mode & 0o777) == result_mode()
    True
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, result_mode())
        os.replace(tmp, target)
    finally:
        tmp.unlink(missing_ok=True)


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` so that the file appears only when complete.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = write_text(pathlib.Path(tempfile.mkdtemp()) / "a.json", "{}\\n")
    >>> out.read_text()
    '{}\\n'
    """
    target = Path(path)
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return target
