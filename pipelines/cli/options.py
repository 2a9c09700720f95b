"""Options that several commands share: ``--preset``, ``--order``, ``--scheduler``."""

from __future__ import annotations

import argparse

from pipelines.errors import UserError
from pipelines.execution.scheduler import check_scheduler


def add_preset_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--preset NAME`` to a command that takes a config; pass ``args.preset`` to
    :func:`pipelines.config.load_config` (``load_config(path, preset=args.preset)``), which
    refuses an unknown name with a one-line :class:`UserError`.

    Examples
    --------
    >>> parser = argparse.ArgumentParser()
    >>> add_preset_argument(parser)
    >>> parser.parse_args(["--preset", "paper"]).preset
    'paper'
    """
    parser.add_argument(
        "--preset",
        metavar="NAME",
        help="a shipped preset laid over the default before CONFIG "
        "(`softreach config show --preset NAME` prints it; 'paper': the study's rod)",
    )


def add_config_argument(parser: argparse.ArgumentParser) -> None:
    """The optional CONFIG of a command, and ``--preset``."""
    parser.add_argument("config", nargs="?", help="TOML config (default: the embedded study)")
    add_preset_argument(parser)


def refuse_row_parts(config, command: str):
    """``config``, unless it names actuators or markers or moves the clamp where ``command``
    would ignore them: markers and the clamp elsewhere are used by ``softreach predict`` and
    a calibration on rows only; actuators by those and by a sweep (``sweep``, ``run``) that
    sweeps one of them (a sweep's chamber axes drive the same chamber of every actuated
    module, not one actuator). UserError naming the key.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> refuse_row_parts(default_config(), "sweep") is not None
    True
    """
    swept = command in ("sweep", "run") and config.sweep.actuator_axes()
    for key in ("markers",) if swept else ("actuators", "markers"):
        given = getattr(config.robot, key)
        if given:
            raise UserError(
                f"robot.{key}", [part.name for part in given],
                f"none for `softreach {command}`: [[robot.{key}]] are used by `softreach "
                "predict`, a calibration on their data and (actuators) a sweep of them, an "
                "actuator's name a [sweep] axis")
    if any(config.robot.base_position):
        raise UserError("robot.base_position", list(config.robot.base_position),
                        f"[0, 0, 0] for `softreach {command}` (the clamp elsewhere is for data "
                        "frames: predict and a calibration on rows)")
    return config


def study_config(args: argparse.Namespace, command: str):
    """The config of a command that studies the robot's statics or motion (``CONFIG`` over
    ``--preset``), refused by :func:`refuse_row_parts` if it names what the command would
    ignore."""
    from pipelines.config import load_config  # pydantic loads with the command, not the parser

    return refuse_row_parts(load_config(args.config, preset=args.preset), command)


def parse_order(text: str, key: str = "--order") -> int | str:
    """``"auto"`` (for ``--order`` only) or a whole number >= 1 (``--order 0`` would fit a
    constant).

    Examples
    --------
    >>> parse_order("3"), parse_order(" auto ")
    (3, 'auto')
    >>> parse_order("auto", "--max-order")
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: --max-order = 'auto': a whole number >= 1
    """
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


def parse_scheduler(address: str | None) -> str | None:
    """``--scheduler``: a Dask scheduler address, or None."""
    return None if address is None else check_scheduler("--scheduler", address)
