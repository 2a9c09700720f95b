"""``softreach calibrate``: the rod's parameters fitted to tip data, with their uncertainty."""

from __future__ import annotations

import argparse
import sys

from pipelines.cli.options import add_config_argument, refuse_row_parts
from pipelines.files.outdir import check_out_dir
from pipelines.files.runfolder import claim


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``calibrate``."""
    p = sub.add_parser(
        "calibrate", help="fit rod parameters to tip data (intervals, identifiability)"
    )
    p.add_argument(
        "data",
        help="tip data: 'study' (Tables 1-2 on the [sweep] grid), a CSV (Fe, Fc, ux, uz[, uy]; "
        "or a coefficient table), a fit.json, a workspace.nc or a validation.nc",
    )
    add_config_argument(p)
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
    p.add_argument(
        "--holdout", metavar="COLUMN=LO:HI",
        help="data with [[robot.actuators]]: leave out and predict the rows whose COLUMN lies "
        "in LO..HI",
    )
    p.add_argument("--out", required=True, help="folder for calibration.json and calibrated.toml")
    p.set_defaults(handler=calibrate)


#: ``--params`` of a calibration on rows when none are given.
ROW_DEFAULT_PARAMETERS = "bending,bending_gain,frame_offset"


def _calibrate_rows(args: argparse.Namespace, config) -> int:
    """A calibration on the rows of a robot's own data ([[robot.actuators]] in CONFIG)."""
    from pathlib import Path

    from pipelines.calibrate.rows import parse_holdout
    from pipelines.config import user_mapping
    from pipelines.errors import UserError
    from pipelines.stages import calibrate_rows_stage

    for given, option in ((args.select, "--select"), (args.compare_laws, "--compare-laws")):
        if given:
            raise UserError(option, given, "none with data rows of [[robot.actuators]] (a "
                            "calibration on rows fits the config's law)")
    data = Path(args.data)
    if data.suffix.lower() != ".csv" or not data.is_file():
        raise UserError("DATA", args.data, "an existing .csv of rows: a column per actuator, "
                        "optionally Fe, and the measured <marker>_x, _y, _z (m)")
    params = args.params or ROW_DEFAULT_PARAMETERS
    holdout = parse_holdout(args.holdout)
    command = " ".join(["softreach", "calibrate", args.data, args.config, "--params", params]
                       + ([f"--holdout {args.holdout}"] if args.holdout else [])
                       + ["--out", args.out])
    out = check_out_dir(args.out)
    with claim(out):
        paths, result = calibrate_rows_stage(
            config, data, params, out, holdout=holdout,
            config_data=user_mapping(args.config, args.preset), command=command)
    if result is not None:
        for name, value in result.values.items():
            print(f"calibrated {name} = {value} (95 % {result.intervals[name]})")
        print(f"residual rms {result.residual_rms * 1e3:.4g} mm over {result.rows} rows, "
              f"{result.evaluations} solves of the rows, {result.wall_time:.1f} s")
        if not result.converged:
            print(f"softreach calibrate: warning: the fit did not converge ({result.message}); "
                  "the values are where it stopped", file=sys.stderr)
        for source in ("calibrated", "uncalibrated", "linear_map") if result.holdout else ():
            said = ", ".join(f"{m} {e['rms'] * 1e3:.3g} mm" if e["rms"] is not None
                             else f"{m} none (no row converged)"
                             for m, e in result.holdout[source].items())
            print(f"held-out rows, {source.replace('_', ' ')}: {said}")
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def calibrate(args: argparse.Namespace) -> int:
    """Check the data and the parameters, then run the calibrate stage."""
    # the stage's modules load with the command, not with the parser (fast start-up)
    from pipelines.calibrate.data import parse_select, read_tip_data
    from pipelines.calibrate.files import summary_lines
    from pipelines.calibrate.parameters import (
        DEFAULT_PARAMETERS,
        LAWS,
        check_calibration,
        parse_parameters,
    )
    from pipelines.config import load_config, user_mapping
    from pipelines.stages import calibrate_stage

    config = load_config(args.config, preset=args.preset)
    if config.robot.actuators:
        return _calibrate_rows(args, config)
    if args.holdout is not None:
        from pipelines.errors import UserError

        raise UserError("--holdout", args.holdout, "none without [[robot.actuators]] in "
                        "CONFIG (rows of a robot's own data)")
    config = refuse_row_parts(config, "calibrate")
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
        paths, result = calibrate_stage(
            data, config, names, out, laws=LAWS if args.compare_laws else None,
            config_data=user_mapping(args.config, args.preset), command=command,
        )
    if result is not None:
        for line in summary_lines(result):
            print(line)
        for warning in result.warnings:
            print(f"softreach calibrate: warning: {warning}", file=sys.stderr)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0
