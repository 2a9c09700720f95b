"""The ``softreach`` command line: one subcommand per stage, plus ``run`` for all of them.

Exit codes: 0 success; 1 an inverse target that the robot cannot reach; 2 a user mistake
(one line naming the key, the value and what is allowed; no file is written).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from pipelines.errors import Interrupted, UserError
from pipelines.runfolder import claim

EXIT_UNREACHABLE = 1
EXIT_USER_ERROR = 2


def _order(text: str, key: str = "--order") -> int | str:
    """``"auto"`` or a whole number >= 1 (``--order 0`` would fit a constant)."""
    if text.strip() == "auto" and key == "--order":
        return "auto"
    try:
        order = int(text)
    except ValueError:
        order = 0
    if order < 1:
        allowed = "a whole number >= 1 or 'auto'" if key == "--order" else "a whole number >= 1"
        raise UserError(key, text, allowed)
    return order


def _finite(value: float, key: str, what: str) -> float:
    if not math.isfinite(value):
        raise UserError(key, value, f"a finite {what}")
    return value


class _Parser(argparse.ArgumentParser):
    """Argument errors as one line, ``softreach CMD: error: ...`` (no usage block), exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USER_ERROR, f"{self.prog}: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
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
    p.add_argument("--max-order", default="6", help="largest order tried by 'auto'")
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


def _scheduler(address: str | None) -> str | None:
    from pipelines.config import check_scheduler

    return None if address is None else check_scheduler("--scheduler", address)


def _sweep(args: argparse.Namespace) -> int:
    from pipelines.config import load_config
    from pipelines.outdir import check_out_dir
    from pipelines.stages import sweep_stage

    config = load_config(args.config)
    scheduler = _scheduler(args.scheduler)
    out = check_out_dir(args.out)
    with claim(out):
        path = sweep_stage(config, out, scheduler=scheduler)
    print(f"wrote {path}")
    return 0


def _config(args: argparse.Namespace) -> int:
    from pipelines.config import check_fit_order, default_toml, load_config

    if args.action == "show":
        print(default_toml(), end="")
        return 0
    check_fit_order(load_config(args.file))  # as `softreach run` will use it
    print(f"{args.file}: valid")
    return 0


def _fit(args: argparse.Namespace) -> int:
    from pipelines.outdir import check_out_dir
    from pipelines.stages import fit_stage
    from pipelines.workspace_points import check_workspace_file

    order = _order(args.order)
    max_order = _order(args.max_order, "--max-order")
    workspace = check_workspace_file(args.workspace, "WORKSPACE")
    out = check_out_dir(args.out)
    with claim(out):
        path = fit_stage(workspace, out, order=order, max_order=max_order)
    print(f"wrote {path}")
    return 0


def _check_inverse_target(config, tip_load: float, target_x: float, order: int | str) -> None:
    """Everything about an inverse target on a config that can be checked before sweeping."""
    from pipelines.config import check_fit_order

    check_fit_order(config, order, key="--order")
    fe = config.sweep.Fe
    if fe.values:
        low, high = fe.values[0], fe.values[-1]
    else:
        low, high = fe.start, fe.start + fe.step * (fe.count() - 1)
    if not low <= tip_load <= high:
        raise UserError("--Fe", tip_load, f"a load within the swept range [{low:g}, {high:g}] N")
    _finite(target_x, "--x", "tip x coordinate in m")


def _inverse(args: argparse.Namespace) -> int:
    from pipelines.inverse import Unreachable

    order = _order(args.order)
    tip_load = _finite(args.Fe, "--Fe", "tip load in N")
    target_x = _finite(args.x, "--x", "tip x coordinate in m")
    uz = None
    try:
        if args.run is not None:
            from pipelines.inverse_run import inverse_for_run

            solved = inverse_for_run(Path(args.run), tip_load, target_x)
            result, uz = solved.result, solved.uz_surrogate
        else:
            from pipelines.config import load_config
            from pipelines.stages import inverse_for_config

            config = load_config(args.config)
            _check_inverse_target(config, tip_load, target_x, order)
            result = inverse_for_config(config, tip_load, target_x, order=order)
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
    from pipelines.outdir import check_out_dir
    from pipelines.stages import WORKSPACE, validate_stage

    config = load_config(args.config)
    if not args.out.strip() or not (Path(args.out) / WORKSPACE).is_file():
        raise UserError(
            "--out", args.out, f"a run folder with {WORKSPACE} (run `softreach sweep` first)"
        )
    out = check_out_dir(args.out)
    with claim(out):
        path = validate_stage(config, out)
    print(f"wrote {path}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from pipelines.outdir import check_out_dir
    from pipelines.stages import report_stage

    run_dir = check_out_dir(args.dir, key="DIR", create=False)
    with claim(run_dir):
        path = report_stage(run_dir)
    print(f"wrote {path}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from pipelines.config import check_fit_order, load_config
    from pipelines.outdir import check_out_dir
    from pipelines.run import quick_config, run_all

    config = load_config(args.config)
    check_fit_order(quick_config(config) if args.quick else config)
    scheduler = _scheduler(args.scheduler)
    out = check_out_dir(args.out)
    report = run_all(config, out, quick=args.quick, scheduler=scheduler)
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
