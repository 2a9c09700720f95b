"""``softreach predict``: the robot of a config at every row of a data file."""

from __future__ import annotations

import argparse
import sys

from pipelines.files.outdir import check_out_dir
from pipelines.files.runfolder import claim


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``predict``."""
    p = sub.add_parser("predict", help="the robot's markers at every row of a data file")
    p.add_argument("config", help="the robot (a config TOML, e.g. DIR/calibrated.toml)")
    p.add_argument("data", help="a CSV: a column per [[robot.actuators]] name, optional Fe (N)")
    p.add_argument("--out", required=True, help="folder for predictions.csv")
    p.set_defaults(handler=predict)


def predict(args: argparse.Namespace) -> int:
    """Read the config and the rows, then run the predict stage."""
    from pathlib import Path

    from pipelines.config import load_config
    from pipelines.errors import UserError
    from pipelines.predict.intervals import calibration_beside
    from pipelines.stages import predict_stage

    config = load_config(args.config)
    data = Path(args.data)
    if not data.is_file():
        raise UserError("DATA", args.data, "an existing CSV file")
    calibration = calibration_beside(Path(args.config), config)
    out = check_out_dir(args.out)
    with claim(out):
        path, flagged = predict_stage(config, data, out, calibration=calibration)
    if flagged:
        print(f"softreach predict: warning: at {flagged} rows the robot is multistable: taken "
              "in the data's order, each from the last, the rows reach another stable state "
              "there (column other_branch; the prediction is the one reached from the "
              "unloaded robot)", file=sys.stderr)
    if calibration is None:
        print("note: no prediction intervals: CONFIG is not a calibrated.toml beside the "
              "calibration.json of a calibration on rows")
    print(f"wrote {path}")
    return 0
