"""The commands of a study's stages: ``run``, ``sweep``, ``validate``, ``fit``, ``report``,
``compare`` and ``config``.

Each command imports its stage when it runs (the stages load the solvers, xarray and the FEM),
so that parsing a command line and ``softreach config check`` stay fast.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from pipelines.cli.options import (
    add_config_argument,
    add_preset_argument,
    parse_order,
    parse_scheduler,
    study_config,
)
from pipelines.errors import UserError
from pipelines.files.names import REPORT_DIR, WORKSPACE
from pipelines.files.outdir import check_out_dir
from pipelines.files.runfolder import claim


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register the study's commands."""
    p = sub.add_parser("run", help="sweep -> validate -> fit -> report, cached per stage")
    add_config_argument(p)
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument("--quick", action="store_true", help="a fast, coarse run")
    p.add_argument("--no-fem", action="store_true",
                   help="skip the FEM check (as [fem] enabled = false): no validation.nc")
    p.add_argument("--skip", default="", metavar="STAGE[,STAGE]",
                   help="stages not to run: validate (as --no-fem), report")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    p.set_defaults(handler=run)

    p = sub.add_parser("sweep", help="solve the load/pressure grid with the rod model")
    add_config_argument(p)
    p.add_argument("--out", required=True, help="run folder for workspace.nc")
    p.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786")
    p.set_defaults(handler=sweep)

    p = sub.add_parser("validate", help="check rod points against the 3D FEM model")
    add_config_argument(p)
    p.add_argument(
        "--out", required=True, help="run folder (reads workspace.nc, writes validation.nc)"
    )
    p.set_defaults(handler=validate)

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
    p.set_defaults(handler=fit)

    p = sub.add_parser("report", help="write DIR/report/index.html from the result files")
    p.add_argument("dir", help="run folder")
    p.set_defaults(handler=report)

    p = sub.add_parser("compare", help="robots side by side: several runs, or one study's robots")
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folders (workspace.nc, fit.json)")
    p.add_argument("--out", required=True, help="folder for index.html and its figures")
    p.set_defaults(handler=compare)

    p = sub.add_parser("config", help="show the default config or check one")
    csub = p.add_subparsers(dest="action", required=True)
    show = csub.add_parser("show", help="print the embedded default config (TOML) or a preset")
    add_preset_argument(show)
    check = csub.add_parser("check", help="validate a config file")
    check.add_argument("file")
    add_preset_argument(check)
    p.set_defaults(handler=config)


def sweep(args: argparse.Namespace) -> int:
    """``softreach sweep``: the rod over the config's axes -> ``workspace.nc``."""
    from pipelines.stages import sweep_stage

    config = study_config(args, "sweep")
    scheduler = parse_scheduler(args.scheduler)
    out = check_out_dir(args.out)
    with claim(out):
        path = sweep_stage(config, out, scheduler=scheduler)
    print(f"wrote {path}")
    return 0


def config(args: argparse.Namespace) -> int:
    """``softreach config show`` / ``config check``."""
    from pipelines.config import default_toml, load_config, preset_toml
    from pipelines.fit.orders import check_fit_order

    if args.action == "show":
        print(default_toml() if args.preset is None else preset_toml(args.preset), end="")
        return 0
    check_fit_order(load_config(args.file, preset=args.preset))  # as `softreach run` will use it
    print(f"{args.file}: valid")
    return 0


def fit(args: argparse.Namespace) -> int:
    """``softreach fit``: surrogates of a workspace -> ``fit.json``, ``coefficients.csv``."""
    from pipelines.files.workspace import check_workspace_file
    from pipelines.stages import fit_stage

    order = parse_order(args.order)
    max_order = parse_order(args.max_order, "--max-order")
    inputs = tuple(name.strip() for name in args.inputs.split(","))
    if len(inputs) != 2:
        raise UserError("--inputs", args.inputs, "two axis names separated by a comma")
    workspace = check_workspace_file(args.workspace, "WORKSPACE")
    out = check_out_dir(args.out)
    with claim(out):
        path = fit_stage(workspace, out, order=order, max_order=max_order, inputs=inputs)
    print(f"wrote {path}")
    for line in order_lines(json.loads(path.read_text()), order):
        print(line)
    return 0


def order_lines(fit_content: object, requested: int | str) -> list[str]:
    """Per output of a ``fit.json``'s content: the order it got and why.

    The reason is the request (``--order N`` fixes it; ``auto`` takes the lowest order whose
    leave-one-out RMSE is within round-off of the smallest) and the file's leave-one-out table
    (``cv``): the chosen order's error and, when another order does better, that order's.

    Examples
    --------
    >>> fit = {"outputs": {"ux": {"order": 2, "units": "m",
    ...                           "cv": {"orders": [1, 2], "rmse": [2e-3, 1e-4]}}}}
    >>> order_lines(fit, 2)
    ['ux: order 2 (fixed by --order 2; leave-one-out RMSE 0.1 mm)']
    """
    if not isinstance(fit_content, dict):
        return []
    if isinstance(fit_content.get("fits"), list):  # one fit per group
        return _group_order_lines(fit_content, requested)
    outputs = fit_content.get("outputs")
    if not isinstance(outputs, dict):
        return []
    return [f"{name}: order {out.get('order')} ({_order_reason(out, requested)})"
            for name, out in outputs.items()]


def _group_order_lines(fit_content: dict, requested: int | str) -> list[str]:
    groups = fit_content["fits"]
    lines = []
    for name in groups[0]["outputs"]:
        orders = sorted({g["outputs"][name]["order"] for g in groups})
        why = "fixed by --order" if requested != "auto" else "--order auto, per group"
        lines.append(f"{name}: order {'/'.join(map(str, orders))} in the {len(groups)} "
                     f"groups over {', '.join(fit_content['groups']['dims'])} ({why})")
    return lines


def _order_reason(out: dict, requested: int | str) -> str:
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
    return why


def validate(args: argparse.Namespace) -> int:
    """``softreach validate``: the FEM at the configured points -> ``validation.nc``."""
    from pipelines.stages import validate_stage

    config = study_config(args, "validate")
    if not args.out.strip() or not (Path(args.out) / WORKSPACE).is_file():
        raise UserError(
            "--out", args.out, f"a run folder with {WORKSPACE} (run `softreach sweep` first)"
        )
    out = check_out_dir(args.out)
    with claim(out):
        path = validate_stage(config, out)
    print(f"wrote {path}")
    return 0


def report(args: argparse.Namespace) -> int:
    """``softreach report``: the report of a run folder."""
    from pipelines.stages import report_stage

    run_dir = check_out_dir(args.dir, key="DIR", create=False)
    with claim(run_dir):
        path = report_stage(run_dir)
    print(f"wrote {path}")
    return 0


def compare(args: argparse.Namespace) -> int:
    """``softreach compare``: robots side by side."""
    from reports.compare import build_comparison, load_members

    runs = [Path(run) for run in args.runs]
    seen: dict[Path, Path] = {}
    for run in runs:
        if not (run / WORKSPACE).is_file():
            raise UserError("RUN", str(run), f"a run folder with {WORKSPACE}")
        if run.resolve() in seen:  # a run beside itself compares nothing
            raise UserError("RUN", str(run), f"a run folder not given before (it is "
                            f"{seen[run.resolve()]} again)")
        seen[run.resolve()] = run
    load_members(runs)  # everything about the runs is checked before the out folder exists
    out = check_out_dir(args.out)
    with claim(out):
        path = build_comparison(runs, out)
    print(f"wrote {path}")
    return 0


def run(args: argparse.Namespace) -> int:
    """``softreach run``: every stage, each cached."""
    from pipelines.fit.orders import check_fit_order
    from pipelines.run import quick_config, run_all

    config = study_config(args, "run")
    skip = _skipped_stages(args.skip)
    if args.no_fem or "validate" in skip:
        # the same as the config's own switch, so the stages' keys agree with it
        config = config.model_copy(update={"fem": config.fem.model_copy(update={"enabled": False})})
    check_fit_order(quick_config(config) if args.quick else config)
    scheduler = parse_scheduler(args.scheduler)
    out = check_out_dir(args.out)
    index = run_all(config, out, quick=args.quick, scheduler=scheduler,
                    report="report" not in skip)
    if index is not None:
        print(f"report: {index.resolve()}")
    elif (out / REPORT_DIR).is_dir():
        print(f"note: {REPORT_DIR}/ was not rebuilt (--skip report): it shows the results it "
              f"was built from; `softreach report {args.out}` brings it up to date")
    return 0


#: The stages ``run --skip`` leaves out: the sweep and the fit are what the others read.
SKIPPABLE = ("validate", "report")


def _skipped_stages(text: str) -> set[str]:
    """The stages of ``--skip STAGE[,STAGE]``; UserError naming an unknown one."""
    names = {name.strip() for name in text.split(",") if name.strip()}
    unknown = sorted(names - set(SKIPPABLE))
    if unknown:
        raise UserError("--skip", text, f"stages among {', '.join(SKIPPABLE)} (the sweep and "
                        "the fit are what the others read)")
    return names
