"""``softreach inverse``: the chamber force(s) that put the tip where it is asked.

Two forms, on a config (``softreach inverse [CONFIG]``: its sweep and fit stages are run, or
found up to date, in a run folder of the user cache) or on a finished run (``--run DIR``, its
``fit.json``, config and tips); the stages are imported when the command runs:

- ``--x X``: the force of chamber 1 for tip x ``X`` [m] under ``--Fe`` (the study's 2D
  inverse: a surrogate's guess refined on the rod);
- ``--target X,Y,Z``: the three chamber forces for tip ``(X, Y, Z)`` [m]
  (:mod:`pipelines.inverse.tip_3d`, solved on the rod from the nearest grid tips; the least total
  force when several forces reach it).

Either prints the forces, the pressures (Pa and kPa), the tip the rod reaches and the
residual; ``--json`` prints one JSON object instead (SI units). An unreachable target exits
with code 1 and, for ``--target``, the nearest reachable point.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from pipelines.cli.options import add_config_argument, parse_order, refuse_row_parts
from pipelines.errors import UserError

#: Exit code of a target the robot cannot reach (the nearest reachable point is said).
EXIT_UNREACHABLE = 1


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``inverse``."""
    parser = sub.add_parser(
        "inverse", help="chamber force(s) and pressure(s) that put the tip at x, or at X,Y,Z"
    )
    add_config_argument(parser)
    parser.add_argument("--config", dest="config_option", help=argparse.SUPPRESS)
    parser.add_argument("--Fe", type=float, required=True, help="tip load, N")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--x", type=float, help="target tip x, m (finds chamber 1's force)")
    where.add_argument(
        "--target", metavar="X,Y,Z", help="target tip position, m (finds the three forces)"
    )
    parser.add_argument("--order", type=str, default="3", help="surrogate order (--x only)")
    parser.add_argument(
        "--run",
        metavar="DIR",
        help="finished run folder: use its fit.json, config and tips instead of sweeping",
    )
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.set_defaults(handler=inverse)


def _finite(value: float, key: str, what: str) -> float:
    if not math.isfinite(value):
        raise UserError(key, value, f"a finite {what}")
    return value


def _target(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise UserError("--target", text, "three finite numbers X,Y,Z in m, e.g. 0.01,0,-0.11")
    return values  # type: ignore[return-value]


def _config(args: argparse.Namespace):
    from pipelines.config import load_config

    if args.config is not None and args.config_option is not None:
        raise UserError("--config", args.config_option, "the config once (CONFIG or --config)")
    path = args.config if args.config is not None else args.config_option
    return refuse_row_parts(load_config(path, preset=args.preset), "inverse")


def inverse(args: argparse.Namespace) -> int:
    """Run the command; returns its exit code."""
    if args.run is not None:
        # a finished run answers for its own robot: a config or preset beside it would be
        # another robot's, and the answer would not be for the robot the user named
        given = [("CONFIG", args.config), ("--config", args.config_option),
                 ("--preset", args.preset)]
        for name, value in given:
            if value is not None:
                raise UserError("--run", args.run, f"a run folder or {name}, not both (the "
                                "run's own config decides its answers)")
    tip_load = _finite(args.Fe, "--Fe", "tip load in N")
    if args.target is not None:
        return _three_chambers(args, tip_load, _target(args.target))
    return _chamber_one(args, tip_load, _finite(args.x, "--x", "tip x coordinate in m"),
                        parse_order(args.order))


#: Tip coordinates are printed to this resolution, m: the rod's tips converge to about
#: 1e-12 m, so a straight robot's y of 1.2e-18 m is a 0 and is printed as one.
TIP_RESOLUTION_DIGITS = 12


def _position(values) -> str:
    """``(x, y, z) m`` of a tip, round-off below the solver's accuracy shown as 0."""
    shown = (round(float(v), TIP_RESOLUTION_DIGITS) + 0.0 for v in values)  # no "-0"
    return "(" + ", ".join(f"{v:.9g}" for v in shown) + ") m"


def _emit(args: argparse.Namespace, content: dict[str, Any], lines: list[str]) -> None:
    print(json.dumps(content, allow_nan=False) if args.json else "\n".join(lines))


#: How near the target a drawn robot's tip must come to count as reaching it (the inverse's
#: own tolerance), m.
INVERSE_TOLERANCE = 1e-9


def _three_chambers(args, tip_load: float, target: tuple[float, float, float]) -> int:
    import numpy as np

    from pipelines.inverse.run_files import run_config

    if args.run is not None:
        from pipelines.inverse.run_files import inverse_3d_for_run

        config = run_config(Path(args.run))
        result = inverse_3d_for_run(Path(args.run), tip_load, target)
    else:
        from pipelines.inverse.tip_3d import inverse_3d_for_config

        config = _config(args)
        result = inverse_3d_for_config(config, Fe=tip_load, target=target)
    forces = "  ".join(
        f"Fc{k} = {getattr(result, f'Fc{k}'):.9g} N ({getattr(result, f'pressure{k}') / 1e3:.6g}"
        " kPa)"
        for k in (1, 2, 3)
    )
    tip = _position((result.x, result.y, result.z))
    content = result.to_dict()
    if config.uncertainty is not None and result.status != "unreachable":
        from pipelines.uncertainty.inverse import forces_band_3d

        content["forces_interval"] = band = forces_band_3d(
            config, tip_load, np.asarray(target), np.array([result.Fc1, result.Fc2, result.Fc3]),
            tolerance=INVERSE_TOLERANCE)
        forces += ("\n" + f"{100 * band['level']:g} % intervals over the uncertain inputs "
                   + ", ".join(f"Fc{k} {band[f'Fc{k}_low']:.6g} .. {band[f'Fc{k}_high']:.6g} N"
                               for k in (1, 2, 3)) + f" ({band['reached']} of {band['samples']} "
                   "drawn robots reach the target)" if band["reached"] else
                   "\nno drawn robot reaches the target")
    if result.status == "unreachable":
        lines = [
            f"unreachable: ({', '.join(f'{v:.6g}' for v in target)}) m at Fe = {tip_load:.6g} N;"
            f" nearest reachable point {tip}, {result.residual:.3g} m away, at {forces}"
        ]
    else:
        lines = [
            forces,
            f"tip {tip}, residual {result.residual:.3g} m ({result.solutions} solution(s) "
            f"found, {result.rod_solves} rod solves)",
        ]
    _emit(args, content, lines)
    return EXIT_UNREACHABLE if result.status == "unreachable" else 0


def _chamber_one(args, tip_load: float, target_x: float, order: int | str) -> int:
    from pipelines.inverse.run_files import inverse_for_run, load_run_inputs
    from pipelines.inverse.tip_x import Unreachable
    from pipelines.model import protocol_tip

    if args.run is not None:
        run = Path(args.run)
    else:  # the sweep and the fit of this config, run (or found up to date) in the user cache
        from pipelines.stages import inverse_run_folder

        asked = _config(args)
        _check_target(asked, tip_load, order)
        run = inverse_run_folder(asked, order=order)
    inputs = load_run_inputs(run)
    config = inputs.config
    if list(config.sweep.axes()) != ["Fe", "Fc"]:
        raise UserError("--run", args.run, "a run over the axes Fe and Fc for --x "
                        "(--target finds three chamber forces)")
    try:
        result = inverse_for_run(run, tip_load, target_x, inputs=inputs).result
    except Unreachable as exc:
        content = {"status": "unreachable", "Fe": tip_load, "target_x": target_x,
                   "x_range": list(exc.x_range), "Fc_range": list(exc.Fc_range)}
        _emit(args, content, [str(exc)])
        return EXIT_UNREACHABLE
    case = protocol_tip(config, tip_load, result.Fc)
    if not case.converged[0]:
        raise RuntimeError(f"rod solver did not converge at Fe = {tip_load:g} N, "
                           f"Fc = {result.Fc:g} N ({case.message[0]})")
    tip = case.tip[0]
    content = {
        "status": result.status,
        "Fe": tip_load,
        "target_x": target_x,
        "Fc1": result.Fc,
        "pressure1": result.pressure,
        "x": float(tip[0]),
        "y": float(tip[1]),
        "z": float(tip[2]),
        "residual": result.residual,
        "rod_solves": result.forward_calls,
        # null where the surrogate's own range at this load does not reach the target
        "Fc1_surrogate": None if math.isnan(result.Fc_surrogate) else result.Fc_surrogate,
    }
    if config.uncertainty is not None:  # each drawn robot solved for the same target
        from pipelines.uncertainty.inverse import force_band

        swept = config.sweep.axes()["Fc"].grid()
        band = force_band(config, tip_load, target_x, result.Fc,
                          (float(swept.min()), float(swept.max())))
        content["Fc1_interval"] = band
    line = f"Fc = {result.Fc:.9g} N"
    if config.uncertainty is not None:
        band = content["Fc1_interval"]
        line += (f"  ({100 * band['level']:g} % interval over the uncertain inputs "
                 f"{band['Fc1_low']:.6g} .. {band['Fc1_high']:.6g} N, {band['reached']} of "
                 f"{band['samples']} drawn robots reach the target)" if band["reached"]
                 else "  (no drawn robot reaches the target within the swept Fc)")
    if result.pressure is not None:
        line += f"  (pressure {result.pressure:.9g} Pa = {result.pressure / 1e3:.6g} kPa)"
    lines = [
        line,
        f"tip {_position(tip)}; tip x residual = "
        f"{result.residual:.3g} m ({result.status}, {result.forward_calls} rod solves; "
        + ("the surrogate's range does not reach it)" if math.isnan(result.Fc_surrogate)
           else f"surrogate guess {result.Fc_surrogate:.6g} N)"),
    ]
    _emit(args, content, lines)
    return 0


def _check_target(config, tip_load: float, order: int | str) -> None:
    """Everything about a 2D inverse target on a config that can be checked before sweeping."""
    from pipelines.fit.orders import check_fit_order

    axes = list(config.sweep.axes())
    if axes != ["Fe", "Fc"]:
        raise UserError(
            "sweep", axes, "the axes Fe and Fc for --x (--target finds three chamber forces)"
        )
    check_fit_order(config, order, key="--order")
    fe = config.sweep.Fe
    low, high = float(fe.grid()[0]), float(fe.grid()[-1])
    if not low <= tip_load <= high:
        raise UserError("--Fe", tip_load, f"a load within the swept range [{low:g}, {high:g}] N")
