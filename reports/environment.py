"""Where and with what the report was built: dependency versions, git commit, date, machine.

The result files record only the softreach version of the stage that wrote them; the rest of
the software environment is read here, when the report is built, from the installed package
metadata (``importlib.metadata``), the git work tree the package was loaded from (when there
is one) and the operating system. The page says which of the two each number is.
"""

from __future__ import annotations

import datetime
import os
import platform
import re
import subprocess
import sys
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

PACKAGE = "softreach"
"""The distribution whose dependencies are listed."""

NATIVE = ("llvmlite", "mkl", "pandas", "cftime", "h5py", "scikit-fem", "pyelastica")
"""Packages that are not direct dependencies but decide numbers or speed when installed (the
numba compiler backend, PARDISO's MKL, xarray's table layer, the netCDF time library, ...)."""

GIT_TIMEOUT = 5.0
"""Seconds allowed for each ``git`` call."""


@dataclass(frozen=True)
class Environment:
    """The software and machine a report was built with.

    Attributes
    ----------
    packages : list of (str, str, str)
        ``(name, installed version or "not installed", requirement)`` of every dependency of
        softreach, then of :data:`NATIVE` packages that are installed (requirement "").
    python : str
        Python version and implementation.
    commit : str or None
        ``git rev-parse HEAD`` of the work tree softreach was imported from, with
        ``" (uncommitted changes)"`` appended when tracked files differ; None outside git.
    date : str
        When the report was built, ISO 8601 in UTC.
    machine : list of (str, str)
        Host name, operating system, processor, logical CPUs and memory.
    """

    packages: list[tuple[str, str, str]] = field(default_factory=list)
    python: str = ""
    commit: str | None = None
    date: str = ""
    machine: list[tuple[str, str]] = field(default_factory=list)


def _requirement_name(requirement: str) -> str:
    """Distribution name of a requirement string.

    Examples
    --------
    >>> _requirement_name("scikit-fem>=10.0"), _requirement_name('pytest>=8; extra == "test"')
    ('scikit-fem', 'pytest')
    """
    return re.split(r"[\s<>=!~;\[(]", requirement.strip(), maxsplit=1)[0]


def _version(name: str) -> str | None:
    """Installed version of distribution ``name``, or None."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def package_versions() -> list[tuple[str, str, str]]:
    """Versions of softreach, of each of its requirements and of the :data:`NATIVE` packages.

    Requirements of an optional extra are listed only when installed.

    Returns
    -------
    list of (str, str, str)
        ``(name, version, requirement)``; the version is ``"not installed"`` for a missing
        required package.
    """
    rows = [(PACKAGE, _version(PACKAGE) or "not installed", "")]
    try:
        requirements = metadata.requires(PACKAGE) or []
    except metadata.PackageNotFoundError:
        requirements = []
    seen = {PACKAGE}
    for requirement in requirements:
        name = _requirement_name(requirement)
        optional = "extra ==" in requirement
        installed = _version(name)
        if name.lower() in seen or (optional and installed is None):
            continue
        seen.add(name.lower())
        rows.append((name, installed or "not installed", requirement.split(";")[0].strip()))
    for name in NATIVE:
        installed = _version(name)
        if installed is not None and name.lower() not in seen:
            seen.add(name.lower())
            rows.append((name, installed, ""))
    return rows


def _git(root: Path, *args: str) -> str | None:
    """Output of ``git -C root ARGS``, or None when git is missing or fails."""
    try:
        done = subprocess.run(
            ["git", "-C", str(root), *args],
            capture_output=True,
            text=True,
            timeout=GIT_TIMEOUT,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def git_commit(root: Path | None = None) -> str | None:
    """Commit of the git work tree holding softreach's sources, or None.

    Parameters
    ----------
    root : Path, optional
        Work tree to ask; default: the folder above the ``reports`` package.

    Returns
    -------
    str or None
        The full commit hash, with ``" (uncommitted changes)"`` when tracked files differ from
        it; None when the sources are not in a git work tree or git is not installed.
    """
    root = Path(__file__).resolve().parents[1] if root is None else Path(root)
    if not (root / ".git").exists():
        return None
    commit = _git(root, "rev-parse", "HEAD")
    if not commit:
        return None
    dirty = _git(root, "status", "--porcelain", "--untracked-files=no")
    return commit + (" (uncommitted changes)" if dirty else "")


def _cpu_model() -> str:
    """Processor model from ``/proc/cpuinfo`` (Linux), else :func:`platform.processor`."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as info:
            for line in info:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_bytes() -> int | None:
    """Physical memory [bytes], or None where the system does not say."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return None


def machine_rows() -> list[tuple[str, str]]:
    """Host, operating system, processor, logical CPUs and memory of this machine.

    Returns
    -------
    list of (str, str)
        Label and value.
    """
    memory = _memory_bytes()
    return [
        ("host", platform.node() or "unknown"),
        ("operating system", platform.platform()),
        ("processor", f"{_cpu_model()} ({platform.machine()})"),
        ("logical CPUs", str(os.cpu_count() or "unknown")),
        ("memory", f"{memory / 2**30:.1f} GiB" if memory else "unknown"),
    ]


def current_environment() -> Environment:
    """Everything :class:`Environment` holds, read now.

    Returns
    -------
    Environment
        Package versions, Python, git commit, the current UTC time and the machine.
    """
    return Environment(
        packages=package_versions(),
        python=f"{platform.python_implementation()} {sys.version.split()[0]}",
        commit=git_commit(),
        date=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        machine=machine_rows(),
    )


def file_dates(run_dir: Path, names: tuple[str, ...]) -> list[tuple[str, str]]:
    """Modification time (UTC, ISO 8601) of each existing result file: when a stage wrote it.

    Parameters
    ----------
    run_dir : Path
        The run folder.
    names : tuple of str
        File names relative to ``run_dir``.

    Returns
    -------
    list of (str, str)
        ``(name, time)`` of the files that exist.
    """
    rows = []
    for name in names:
        path = run_dir / name
        if path.is_file():
            when = datetime.datetime.fromtimestamp(path.stat().st_mtime, datetime.UTC)
            rows.append((name, when.isoformat(timespec="seconds")))
    return rows
