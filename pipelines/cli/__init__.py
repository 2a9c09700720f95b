"""The ``softreach`` command line: one sub-command per stage, plus ``run`` for all of them.

:mod:`pipelines.cli.parser` builds the parser from the command families (:mod:`.study`: run,
sweep, validate, fit, report, compare, config; :mod:`.inverse`; :mod:`.calibrate`;
:mod:`.simulate`), each of which imports its stage only when it runs.

Exit codes: 0 success; 1 an inverse target that the robot cannot reach; 2 a user mistake
(one line naming the key, the value and what is allowed; no file is written); 130 Ctrl-C or
SIGTERM (what was kept is said).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Sequence

from pipelines.cli.parser import EXIT_USER_ERROR, build_parser
from pipelines.errors import Interrupted, UserError
from pipelines.files.outdir import remove_unused_folders

#: Exit code of a command stopped by Ctrl-C or SIGTERM.
EXIT_INTERRUPTED = 130


def _user_errors() -> tuple[type[Exception], ...]:
    """The error types that are the user's mistake: :class:`UserError`, and the report's
    :class:`reports.ReportError` once reports is loaded (importing it just to catch its error
    would cost every command a second of matplotlib)."""
    loaded = sys.modules.get("reports.errors")
    return (UserError,) if loaded is None else (UserError, loaded.ReportError)


def _terminate(signum: int, frame: object) -> None:
    """SIGTERM as Ctrl-C: the command ends saying what it kept, not killed mid-sentence."""
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``softreach`` console script; returns the exit code."""
    args = build_parser().parse_args(argv)
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if main_thread else None
    try:
        return args.handler(args)
    except Exception as error:
        if not isinstance(error, _user_errors()):
            raise
        print(f"softreach {args.command}: error: {error}", file=sys.stderr)
        remove_unused_folders()  # an --out this command created for nothing
        return EXIT_USER_ERROR
    except KeyboardInterrupt as interrupt:
        kept = interrupt.kept if isinstance(interrupt, Interrupted) else "no result was written"
        print(f"softreach {args.command}: interrupted; {kept}", file=sys.stderr)
        remove_unused_folders()  # an --out that the stop left empty
        return EXIT_INTERRUPTED
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)


def console() -> None:
    """The ``softreach`` console script: :func:`main`, its code as the exit status. A stopped
    command ends at once: the interpreter's teardown (about 0.4 s once numba and the FEM are
    loaded) is skipped, everything it kept being written and closed already."""
    code = main()
    if code == EXIT_INTERRUPTED:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


__all__ = ["EXIT_INTERRUPTED", "EXIT_USER_ERROR", "console", "main"]
