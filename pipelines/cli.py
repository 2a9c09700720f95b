"""The ``softreach`` command line: one subcommand per stage, plus ``run`` for all of them.

Exit codes: 0 success; 1 an inverse target that the robot cannot reach; 2 a user mistake
(one line naming the key, the value and what is allowed; no file is written).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from pipelines.errors import Interrupted, UserError

EXIT_UNREACHABLE = 1
EXIT_USER_ERROR = 2


def _order(text: str) -> int | str:
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise UserError("--order", text, "a whole number >= 1 or 'auto'") from None


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="softreach",
        description="Workspace of a pneumatic soft robot carrying a load: rod sweep, FEM "
        "validation, polynomial surrogates, inverse pressure, report.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("sweep", help="solve the load/pressure grid with the rod model")
    p.add_argument("config", nargs="?", help="TOML config (default: the embedded study)")
    p.add_argument("--out", required=True, help="run folder for workspace.nc")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")

    p = sub.add_parser("config", help="show the default config or check one")
    csub = p.add_subparsers(dest="action", required=True)
    csub.add_parser("show", help="print the embedded default config (TOML)")
    check = csub.add_parser("check", help="validate a config file")
    check.add_argument("file")

    p = sub.add_parser("fit", help="fit polynomial surrogates to a workspace")
    p.add_argument("workspace", help="workspace.nc (or any file in its schema)")
    p.add_argument("--order", type=str, default="3", help="total order, or 'auto' (LOO CV)")
    p.add_argument("--max-order", type=int, default=6, help="largest order tried by 'auto'")
    p.add_argument("--out", required=True, help="folder for fit.json and coefficients.csv")

    p = sub.add_parser("inverse", help="chamber force (pressure) that puts the tip at x under Fe")
    p.add_argument("--Fe", type=float, required=True, help="tip load, N")
    p.add_argument("--x", type=float, required=True, help="target tip x, m")
    p.add_argument("--config", help="TOML config (default: the embedded study)")
    p.add_argument("--order", type=str, default="3", help="surrogate order for the first guess")
    p.add_argument(
        "--run",
        metavar="DIR",
        help="finished run folder: use its fit.json and config instead of sweeping and fitting",
    )

    p = sub.add_parser("validate", help="check rod points against the 3D FEM model")
    p.add_argument("config", nargs="?", help="TOML config (default: the embedded study)")
    p.add_argument(
        "--out", required=True, help="run folder (reads workspace.nc, writes validation.nc)"
    )

    p = sub.add_parser("report", help="write DIR/report/index.html from the result files")
    p.add_argument("dir", help="run folder")

    p = sub.add_parser("run", help="sweep -> validate -> fit -> report, cached per stage")
    p.add_argument("config", nargs="?", help="TOML config (default: the embedded study)")
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument("--quick", action="store_true", help="a fast, coarse run")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    return parser


def _sweep(args: argparse.Namespace) -> int:
    from pipelines.config import load_config
    from pipelines.stages import sweep_stage

    config = load_config(args.config)
    path = sweep_stage(config, Path(args.out), scheduler=args.scheduler)
    print(f"wrote {path}")
    return 0


def _config(args: argparse.Namespace) -> int:
    from pipelines.config import default_toml, load_config

    if args.action == "show":
        print(default_toml(), end="")
        return 0
    load_config(args.file)
    print(f"{args.file}: valid")
    return 0


def _fit(args: argparse.Namespace) -> int:
    from pipelines.stages import fit_stage

    path = fit_stage(
        Path(args.workspace), Path(args.out), order=_order(args.order), max_order=args.max_order
    )
    print(f"wrote {path}")
    return 0


def _inverse(args: argparse.Namespace) -> int:
    from pipelines.inverse import Unreachable

    uz = None
    try:
        if args.run is not None:
            from pipelines.inverse_run import inverse_for_run

            solved = inverse_for_run(Path(args.run), args.Fe, args.x)
            result, uz = solved.result, solved.uz_surrogate
        else:
            from pipelines.config import load_config
            from pipelines.stages import inverse_for_config

            config = load_config(args.config)
            result = inverse_for_config(config, args.Fe, args.x, _order(args.order))
    except Unreachable as exc:
        print(str(exc))
        return EXIT_UNREACHABLE
    line = f"Fc = {result.Fc:.9g} N"
    if result.pressure is not None:
        line += f"  (pressure {result.pressure:.9g} Pa = {result.pressure / 1e3:.6g} kPa)"
    print(line)
    print(
        f"tip x residual = {result.residual:.3g} m ({result.status}, "
        f"{result.forward_calls} rod solves; surrogate guess {result.Fc_surrogate:.6g} N)"
    )
    if uz is not None:
        print(f"tip uz = {uz:.6g} m (fit.json surrogate at this Fe, Fc)")
    return 0


def _validate(args: argparse.Namespace) -> int:
    from pipelines.config import load_config
    from pipelines.stages import validate_stage

    config = load_config(args.config)
    path = validate_stage(config, Path(args.out))
    print(f"wrote {path}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from pipelines.stages import report_stage

    path = report_stage(Path(args.dir))
    print(f"wrote {path}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from pipelines.config import load_config
    from pipelines.run import run_all

    config = load_config(args.config)
    report = run_all(config, Path(args.out), quick=args.quick, scheduler=args.scheduler)
    print(f"report: {report.resolve()}")
    return 0


COMMANDS = {
    "sweep": _sweep,
    "config": _config,
    "fit": _fit,
    "inverse": _inverse,
    "validate": _validate,
    "report": _report,
    "run": _run,
}


def _user_errors() -> tuple[type[Exception], ...]:
    """The error types that are the user's mistake: :class:`UserError`, and the report's
    :class:`reports.ReportError` once reports is loaded (importing it just to catch its error
    would cost every command a second of matplotlib)."""
    loaded = sys.modules.get("reports.errors")
    return (UserError,) if loaded is None else (UserError, loaded.ReportError)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``softreach`` console script; returns the exit code."""
    args = _parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except Exception as error:
        if not isinstance(error, _user_errors()):
            raise
        print(f"softreach {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt as interrupt:
        kept = interrupt.kept if isinstance(interrupt, Interrupted) else "no result was written"
        print(f"softreach {args.command}: interrupted; {kept}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
