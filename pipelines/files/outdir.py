"""The output folder of a command, checked before any work is done (a mistake costs no compute).

``check_out_dir(path)`` refuses an empty path, an existing file, and a folder that cannot be
created or written, with a :class:`pipelines.errors.UserError` under ``--out``.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from pipelines.errors import UserError

__all__ = ["check_out_dir"]


def _missing_parents(folder: Path) -> list[Path]:
    """``folder`` and its ancestors that do not exist yet, the deepest first."""
    missing = []
    for candidate in (folder, *folder.parents):
        if candidate.exists():
            break
        missing.append(candidate)
    return missing


def check_out_dir(path: str | os.PathLike[str], key: str = "--out", create: bool = True) -> Path:
    """The output folder ``path``, created if needed, once a file could be written in it.

    The check creates the folder (when ``create``) and a temporary file in it, then removes the
    file; if the file cannot be written, the folders it created are removed again, so a
    refused folder leaves nothing behind.

    Parameters
    ----------
    path : path
        The folder the command writes into.
    key : str
        The option named in the error.
    create : bool
        Whether a missing folder is created; if not, it must exist.

    Returns
    -------
    Path
        The folder.

    Raises
    ------
    UserError
        If ``path`` is empty, is (or lies below) an existing regular file, or cannot be created
        or written.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> folder = check_out_dir(pathlib.Path(tempfile.mkdtemp()) / "run")
    >>> folder.is_dir(), list(folder.iterdir())
    (True, [])
    >>> check_out_dir("")
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: --out = '': a folder path (not empty)
    """
    text = os.fspath(path)
    if not str(text).strip():
        raise UserError(key, str(text), "a folder path (not empty)")
    folder = Path(text)
    if folder.exists() and not folder.is_dir():
        raise UserError(key, str(folder), "a folder (this is an existing file)")
    missing = _missing_parents(folder)
    blocker = missing[-1].parent if missing else folder
    if missing and not blocker.is_dir():
        raise UserError(key, str(folder), f"a folder path ({blocker} is a file)")
    if missing and not create:
        raise UserError(key, str(folder), "an existing folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if missing:
            _CREATED.append(missing[-1])
        fd, probe = tempfile.mkstemp(prefix=".softreach-write-check.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as error:
        for created in missing:  # deepest first
            try:
                created.rmdir()
            except OSError:
                break
        reason = error.strerror or type(error).__name__
        raise UserError(
            key, str(folder), f"a folder that can be created and written ({reason})"
        ) from None
    return folder


#: The topmost folder each :func:`check_out_dir` of this process created, for
#: :func:`remove_unused_folders`.
_CREATED: list[Path] = []


def remove_unused_folders() -> list[Path]:
    """Remove the folders :func:`check_out_dir` created in this process that hold no file but
    a run folder's lock (``.cache/lock``): a command that ends in a user error (exit 2), or is
    stopped before it kept anything, leaves nothing behind. A folder with any result in it
    stays (never lost work). Returns the folders removed.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> root = pathlib.Path(tempfile.mkdtemp())
    >>> empty, used = check_out_dir(root / "a" / "b"), check_out_dir(root / "c")
    >>> _ = (used / "fit.json").write_text("{}")
    >>> [p.name for p in remove_unused_folders() if p.parent == root]
    ['a']
    >>> sorted(p.name for p in root.iterdir())
    ['c']
    """
    removed = []
    while _CREATED:
        top = _CREATED.pop()
        if not top.is_dir():
            continue
        spare = all(p.is_dir() or (p.name == "lock" and p.parent.name == ".cache")
                    for p in top.rglob("*"))
        if spare:
            shutil.rmtree(top, ignore_errors=True)
            removed.append(top)
    return removed
