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


class _Parser(argparse.ArgumentParser):
    """Argument errors as one line, ``softreach CMD: error: ...`` (no usage block), exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USER_ERROR, f"{self.prog}: error: {message}\n")


def _version_line() -> str:
    """``softreach 0.1.0 (Python 3.11.7)``: the installed version (package metadata)."""
    import platform

    from pipelines.version import __version__

    return f"softreach {__version__} (Python {platform.python_version()})"


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="softreach",
        description="Workspace of a pneumatic soft robot carrying a load: rod sweep, FEM "
        "validation, polynomial surrogates, inverse pressure, report.",
    )
    parser.add_argument(
        "--version", action="version", version=_version_line(), help="print the version and exit"
    )
    sub = parser.add_subparsers(dest="command", required=True)

    from pipelines.presets import add_preset_argument

    p = sub.add_parser("sweep", help="solve the load/pressure grid with the rod model")
    p.add_argument("config", nargs="?", help="TOML config (default: the embedded study)")
    add_preset_argument(p)
    p.add_argument("--out", required=True, help="run folder for workspace.nc")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")

    p = sub.add_parser("config", help="show the default config or check one")
    csub = p.add_subparsers(dest="action", required=True)
    show = csub.add_parser("show", help="print the embedded default config (TOML) or a preset")
    add_preset_argument(show)
    check = csub.add_parser("check", help="validate a config file")
    check.add_argument("file")
    add_preset_argument(check)

    p = sub.add_parser("fit", help="fit polynomial surrogates to a workspace")
    p.add_argument("workspace", help="workspace.nc (or any file in its schema)")
    p.add_argument("--order", type=str, default="3", help="total order, or 'auto' (LOO CV)")
    p.add_argument("--max-order", default="6", help="largest order tried by 'auto'")
    p.add_argument(
        "--inputs",
        default="Fe,Fc",
        help="the two axes fitted over, e.g. Fc1,Fc2 (default Fe,Fc); the other axes of the "
        "workspace each get their own fit",
    )
    p.add_argument("--out", required=True, help="folder for fit.json and coefficients.csv")

    p = sub.add_parser(
        "inverse", help="chamber force(s) and pressure(s) that put the tip at x, or at X,Y,Z"
    )
    from pipelines.inverse_command import add_arguments

    add_arguments(p)
    add_preset_argument(p)

    p = sub.add_parser("validate", help="check rod points against the 3D FEM model")
    p.add_argument("config", nargs="?", help="TOML config (default: the embedded study)")
    add_preset_argument(p)
    p.add_argument(
        "--out", required=True, help="run folder (reads workspace.nc, writes validation.nc)"
    )

    p = sub.add_parser("report", help="write DIR/report/index.html from the result files")
    p.add_argument("dir", help="run folder")

    p = sub.add_parser("compare", help="robots side by side: several runs, or one study's robots")
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folders (workspace.nc, fit.json)")
    p.add_argument("--out", required=True, help="folder for index.html and its figures")

    p = sub.add_parser("run", help="sweep -> validate -> fit -> report, cached per stage")
    p.add_argument("config", nargs="?", help="TOML config (default: the embedded study)")
    add_preset_argument(p)
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument("--quick", action="store_true", help="a fast, coarse run")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")

    p = sub.add_parser(
        "calibrate", help="fit rod parameters to tip data (intervals, identifiability)"
    )
    p.add_argument(
        "data",
        help="tip data: 'study' (Tables 1-2 on the [sweep] grid), a CSV (Fe, Fc, ux, uz[, uy]; "
        "or a coefficient table), a fit.json, a workspace.nc or a validation.nc",
    )
    p.add_argument("config", nargs="?", help="TOML config to start from (default: embedded)")
    add_preset_argument(p)
    p.add_argument(
        "--params",
        help="comma-separated, from bending, axial, shear, torsion, length, actuation_gain "
        "(default: bending,axial,shear,actuation_gain)",
    )
    p.add_argument(
        "--select",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="use the data at this value of a further swept quantity (repeatable)",
    )
    p.add_argument(
        "--compare-laws",
        action="store_true",
        help="fit every constitutive/actuation law and keep the best",
    )
    p.add_argument("--out", required=True, help="folder for calibration.json and calibrated.toml")

    p = sub.add_parser("simulate", help="the robot's motion under loads applied at t = 0")
    p.add_argument("config", nargs="?", help="TOML config (default: the embedded study)")
    add_preset_argument(p)
    p.add_argument("--Fe", type=float, required=True, help="tip load, N")
    p.add_argument("--Fc", type=float, required=True, help="chamber force, N")
    p.add_argument("--t-end", type=float, help="simulated time, s (default: [simulate] t_end)")
    p.add_argument(
        "--damping", type=float, help="damping ratio of the first mode (default: [simulate])"
    )
    p.add_argument(
        "--from-static",
        action="store_true",
        help="start at rest in the static shape under Fc; add Fe at t = 0",
    )
    p.add_argument("--out", required=True, help="folder for trajectory.nc and its figure")
    return parser


def _scheduler(address: str | None) -> str | None:
    from pipelines.config import check_scheduler

    return None if address is None else check_scheduler("--scheduler", address)


def _sweep(args: argparse.Namespace) -> int:
    from pipelines.config import load_config
    from pipelines.outdir import check_out_dir
    from pipelines.stages import sweep_stage

    config = load_config(args.config, preset=args.preset)
    scheduler = _scheduler(args.scheduler)
    out = check_out_dir(args.out)
    with claim(out):
        path = sweep_stage(config, out, scheduler=scheduler)
    print(f"wrote {path}")
    return 0


def _config(args: argparse.Namespace) -> int:
    from pipelines.config import check_fit_order, default_toml, load_config

    if args.action == "show":
        if args.preset is not None:
            from pipelines.presets import preset_toml

            print(preset_toml(args.preset), end="")
            return 0
        print(default_toml(), end="")
        return 0
    check_fit_order(load_config(args.file, preset=args.preset))  # as `softreach run` will use it
    print(f"{args.file}: valid")
    return 0


def _fit(args: argparse.Namespace) -> int:
    from pipelines.outdir import check_out_dir
    from pipelines.stages import fit_stage
    from pipelines.workspace_points import check_workspace_file

    order = _order(args.order)
    max_order = _order(args.max_order, "--max-order")
    inputs = tuple(name.strip() for name in args.inputs.split(","))
    if len(inputs) != 2:
        raise UserError("--inputs", args.inputs, "two axis names separated by a comma")
    workspace = check_workspace_file(args.workspace, "WORKSPACE")
    out = check_out_dir(args.out)
    with claim(out):
        path = fit_stage(workspace, out, order=order, max_order=max_order, inputs=inputs)
    print(f"wrote {path}")
    for line in _order_lines(path, order):
        print(line)
    return 0


def _order_lines(fit_json: Path, requested: int | str) -> list[str]:
    """Per output of the ``fit.json`` just written: the order it got and why.

    The reason is the request (``--order N`` fixes it; ``auto`` takes the lowest order whose
    leave-one-out RMSE is within round-off of the smallest) and the file's leave-one-out table
    (``cv``): the chosen order's error and, when another order does better, that order's.
    """
    import json

    fit = json.loads(fit_json.read_text())
    if isinstance(fit, dict) and isinstance(fit.get("fits"), list):  # one fit per group
        groups = fit["fits"]
        lines = []
        for name in groups[0]["outputs"]:
            orders = sorted({g["outputs"][name]["order"] for g in groups})
            why = "fixed by --order" if requested != "auto" else "--order auto, per group"
            lines.append(f"{name}: order {'/'.join(map(str, orders))} in the {len(groups)} "
                         f"groups over {', '.join(fit['groups']['dims'])} ({why})")
        return lines
    outputs = fit.get("outputs") if isinstance(fit, dict) else None
    if not isinstance(outputs, dict):
        return []
    lines = []
    for name, out in outputs.items():
        cv = out.get("cv") or {}
        table = {
            int(o): float(r)
            for o, r in zip(cv.get("orders", []), cv.get("rmse", []), strict=False)
            if isinstance(r, int | float) and math.isfinite(r)
        }
        scale, unit = (1e3, "mm") if out.get("units", "m") == "m" else (1.0, out.get("units", ""))
        order = out.get("order")
        if requested == "auto" and table:
            why = f"--order auto: smallest leave-one-out RMSE of orders {min(table)}-"
            why += f"{max(table)}, lowest order within round-off"
        else:
            why = f"fixed by --order {requested}"
        if order in table:
            why += f"; leave-one-out RMSE {table[order] * scale:.3g} {unit}"
            best = min(table, key=lambda k: (table[k], k))
            if best != order and table[best] < table[order]:
                why += f", order {best} would give {table[best] * scale:.3g} {unit}"
        lines.append(f"{name}: order {order} ({why})")
    return lines


def _inverse(args: argparse.Namespace) -> int:
    from pipelines.inverse_command import run_inverse

    return run_inverse(args, _order)


def _validate(args: argparse.Namespace) -> int:
    from pipelines.config import load_config
    from pipelines.outdir import check_out_dir
    from pipelines.stages import WORKSPACE, validate_stage

    config = load_config(args.config, preset=args.preset)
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


def _compare(args: argparse.Namespace) -> int:
    from pipelines.outdir import check_out_dir
    from pipelines.stages import WORKSPACE
    from reports.compare import build_comparison, load_members

    runs = [Path(run) for run in args.runs]
    for run in runs:
        if not (run / WORKSPACE).is_file():
            raise UserError("RUN", str(run), f"a run folder with {WORKSPACE}")
    load_members(runs)  # everything about the runs is checked before the out folder exists
    out = check_out_dir(args.out)
    with claim(out):
        path = build_comparison(runs, out)
    print(f"wrote {path}")
    return 0


def _run(args: argparse.Namespace) -> int:
    from pipelines.config import check_fit_order, load_config
    from pipelines.outdir import check_out_dir
    from pipelines.run import quick_config, run_all

    config = load_config(args.config, preset=args.preset)
    check_fit_order(quick_config(config) if args.quick else config)
    scheduler = _scheduler(args.scheduler)
    out = check_out_dir(args.out)
    report = run_all(config, out, quick=args.quick, scheduler=scheduler)
    print(f"report: {report.resolve()}")
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from pipelines.config import load_config
    from pipelines.outdir import check_out_dir
    from pipelines.simulate import check_case, simulate_stage

    config = load_config(args.config, preset=args.preset)
    case = check_case(
        config,
        tip_load=args.Fe,
        chamber_force=args.Fc,
        t_end=args.t_end,
        damping=args.damping,
        from_static=args.from_static,
    )
    out = check_out_dir(args.out)
    with claim(out):
        paths = simulate_stage(config, out, case)
    for path in paths:
        print(f"wrote {path}")
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from pipelines.calibrate import (
        DEFAULT_PARAMETERS,
        LAWS,
        calibrate,
        check_calibration,
        parse_parameters,
    )
    from pipelines.calibration_data import parse_select, read_tip_data
    from pipelines.calibration_files import config_data, summary_lines, write_calibration
    from pipelines.config import load_config
    from pipelines.outdir import check_out_dir

    config = load_config(args.config, preset=args.preset)
    names = parse_parameters(args.params or ",".join(DEFAULT_PARAMETERS))
    select = parse_select(args.select)
    data = read_tip_data(args.data, config, select=select)
    check_calibration(config, data, names)
    command = " ".join(
        ["softreach", "calibrate", args.data, *([args.config] if args.config else [])]
        + (["--preset", args.preset] if args.preset else [])
        + ["--params", ",".join(names)]
        + [f"--select {item}" for item in args.select]
        + (["--compare-laws"] if args.compare_laws else [])
        + ["--out", args.out]
    )
    out = check_out_dir(args.out)
    with claim(out):
        result = calibrate(data, config, names, laws=LAWS if args.compare_laws else None)
        paths = write_calibration(
            result, out, config_data=config_data(args.config, args.preset), command=command
        )
    for line in summary_lines(result):
        print(line)
    for warning in result.warnings:
        print(f"softreach calibrate: warning: {warning}", file=sys.stderr)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


COMMANDS = {
    "sweep": _sweep,
    "config": _config,
    "fit": _fit,
    "inverse": _inverse,
    "validate": _validate,
    "report": _report,
    "compare": _compare,
    "run": _run,
    "calibrate": _calibrate,
    "simulate": _simulate,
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
