"""The ``softreach`` argument parser: one sub-command per stage, errors in one line."""

from __future__ import annotations

import argparse
import platform
from typing import NoReturn

from pipelines.cli import calibrate, design, inverse, predict, simulate, study
from pipelines.version import __version__

#: Exit code of a user's mistake (one line naming the key, the value and what is allowed).
EXIT_USER_ERROR = 2


class Parser(argparse.ArgumentParser):
    """Argument errors as one line, ``softreach CMD: error: ...`` (no usage block), exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USER_ERROR, f"{self.prog}: error: {message}\n")


def version_line() -> str:
    """``softreach 0.1.0 (Python 3.11.7)``: the installed version (package metadata)."""
    return f"softreach {__version__} (Python {platform.python_version()})"


def build_parser() -> argparse.ArgumentParser:
    """The whole command line; each sub-command's ``handler`` runs it.

    Examples
    --------
    >>> args = build_parser().parse_args(["sweep", "--out", "runs/a"])
    >>> args.command, args.handler.__name__, args.config
    ('sweep', 'sweep', None)
    """
    parser = Parser(
        prog="softreach",
        description="Workspace of a pneumatic soft robot carrying a load: rod sweep, FEM "
        "validation, polynomial surrogates, inverse pressure, report.",
    )
    parser.add_argument(
        "--version", action="version", version=version_line(), help="print the version and exit"
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for family in (study, inverse, calibrate, predict, simulate, design):
        family.add_commands(sub)
    return parser
