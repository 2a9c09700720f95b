"""``softreach simulate``: the robot's motion under loads applied at t = 0."""

from __future__ import annotations

import argparse

from pipelines.cli.options import add_config_argument, study_config
from pipelines.files.outdir import check_out_dir
from pipelines.files.runfolder import claim


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``simulate``."""
    p = sub.add_parser("simulate", help="the robot's motion under loads applied at t = 0")
    add_config_argument(p)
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
    p.set_defaults(handler=simulate)


def simulate(args: argparse.Namespace) -> int:
    """Check the case, then run the simulate stage."""
    # the stage's modules load with the command, not with the parser (fast start-up)
    from pipelines.simulate.trajectory import check_case
    from pipelines.stages import simulate_stage

    config = study_config(args, "simulate")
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
    if case.damping == 0.0:
        print("note: damping 0 (the default): the rod oscillates about its equilibrium for "
              "ever, so its last instant is not the static state; --damping 0.1 lets it settle")
    return 0
