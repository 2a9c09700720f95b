"""``softreach design``: optimise config keys of the module for a result at a load case."""

from __future__ import annotations

import argparse

from pipelines.cli.options import add_config_argument, study_config
from pipelines.files.outdir import check_out_dir
from pipelines.files.runfolder import claim


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``design``."""
    p = sub.add_parser(
        "design", help="optimise config keys for a result at a load case, under limits")
    add_config_argument(p)
    goal = p.add_mutually_exclusive_group(required=True)
    goal.add_argument("--maximize", metavar="RESULT",
                      help="QUANTITY@KEY=V,... e.g. ux@Fe=3,Fc=10 (QUANTITY: x, y, z, ux, uy, "
                           "uz [m], stability_margin, volume [m^3] or pressure1..3 [Pa], the "
                           "chamber's pressure that puts one target at its value, e.g. "
                           "pressure1@Fe=1,ux=0.02; Fe, Fc in N; other keys for the case "
                           "alone, e.g. load.angle=90)")
    goal.add_argument("--minimize", metavar="RESULT", help="as --maximize")
    p.add_argument("--subject-to", action="append", default=[], metavar="'RESULT <= V'",
                   help="a limit, RESULT <= V or RESULT >= V in its SI unit (repeatable)")
    p.add_argument("--vary", action="append", required=True, metavar="KEY=LO:HI[,KEY=LO:HI]",
                   help="config keys of [robot] or [load] and their bounds (repeatable)")
    p.add_argument("--out", required=True, help="folder for design.json and design.toml")
    p.set_defaults(handler=design)


def design(args: argparse.Namespace) -> int:
    """Check the problem (one line and exit 2 for a bad one, nothing written), then solve it."""
    from pipelines.design.problem import parse_problem
    from pipelines.stages import design_stage

    problem = parse_problem(study_config(args, "design"), maximize=args.maximize,
                            minimize=args.minimize, subject_to=args.subject_to, vary=args.vary)
    out = check_out_dir(args.out)
    with claim(out):
        paths = design_stage(problem, out)
    for path in paths:
        print(f"wrote {path}")
    return 0
