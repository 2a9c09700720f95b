"""What a calibration may fit: the parameters, the laws, the start values and the config keys
a calibration sets; and what can be checked before anything is solved."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipelines.calibrate.data import TipData
from pipelines.config import Config
from pipelines.errors import UserError
from pipelines.model import build_rod


@dataclass(frozen=True)
class Parameter:
    """A calibratable rod parameter: its units, the config key it sets, what it is."""

    units: str
    key: str
    description: str


#: The parameters ``--params`` may name. ``actuation_gain`` multiplies the chamber moment arm
#: ``[robot.chambers] offset`` (the study's ``a`` in ``M = Fc a``; the calibrated config
#: carries the effective arm, which cannot be smaller than the tubes allow, 2 ro / sqrt(3) for
#: three); with ``actuation = "moment+axial"`` the stretch ``Fc / EA`` is not scaled by it.
PARAMETERS: dict[str, Parameter] = {
    "bending": Parameter("N m^2", "robot.stiffness.bending", "bending stiffness EI"),
    "axial": Parameter("N", "robot.stiffness.axial", "axial stiffness EA"),
    "shear": Parameter("N", "robot.stiffness.shear", "shear stiffness kGA"),
    "torsion": Parameter("N m^2", "robot.stiffness.torsion", "torsional stiffness GJ"),
    "length": Parameter("m", "robot.length", "rod length L"),
    "actuation_gain": Parameter(
        "1", "robot.chambers.offset", "factor on the chamber moment arm a (M = Fc a)"
    ),
}
#: ``--params`` when none are given.
DEFAULT_PARAMETERS = ("bending", "axial", "shear", "actuation_gain")
#: The (constitutive, actuation) laws ``--compare-laws`` fits.
LAWS = (
    ("linear", "moment"),
    ("linear", "moment+axial"),
    ("pyelastica", "moment"),
    ("pyelastica", "moment+axial"),
)
#: Significant digits of the calibrated values written into the config (1e-7 relative moves
#: a tip by ~1e-9 m, far below any interval).
DIGITS = 7


def parse_parameters(text: str) -> tuple[str, ...]:
    """``--params`` as a tuple of parameter names.

    Examples
    --------
    >>> parse_parameters("bending, actuation_gain")
    ('bending', 'actuation_gain')
    >>> parse_parameters("bending,stifness")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: --params = 'stifness': comma-separated names from ['bending', ...
    """
    names = tuple(part.strip() for part in text.split(","))
    allowed = f"comma-separated names from {list(PARAMETERS)}, each once"
    if not text.strip() or len(set(names)) != len(names):
        raise UserError("--params", text, allowed)
    for name in names:
        if name not in PARAMETERS:
            raise UserError("--params", name, allowed)
    return names


def start_values(config: Config) -> dict[str, float]:
    """Every parameter of :data:`PARAMETERS` at ``config`` (SI; ``actuation_gain`` 1), and
    the section's ``linear_density`` [kg/m] (kept as it is).

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> {k: round(v, 6) for k, v in start_values(default_config()).items()}["bending"]
    0.014759
    """
    section = build_rod(config).modules[0].section
    return {
        "bending": float(section.bend_twist[0]),
        "axial": float(section.shear_stretch[2]),
        "shear": float(section.shear_stretch[0]),
        "torsion": float(section.bend_twist[2]),
        "length": float(config.robot.length),
        "actuation_gain": 1.0,
        "linear_density": float(section.linear_density),
    }


def check_calibration(config: Config, data: TipData, names: Sequence[str]) -> None:
    """Everything about a calibration that can be checked before solving anything.

    Raises
    ------
    UserError
        A robot of several modules; a non-isotropic section when a stiffness is fitted; fewer
        data points than parameters, or no more tip values than parameters.
    """
    if config.robot.modules:
        raise UserError(
            "CONFIG", "[[robot.modules]]", "a single-module robot (calibrate fits one section)"
        )
    section = build_rod(config).modules[0].section
    stiffness = {"bending", "axial", "shear", "torsion"} & set(names)
    isotropic = np.allclose(section.bend_twist[0], section.bend_twist[1], rtol=1e-9) and (
        np.allclose(section.shear_stretch[0], section.shear_stretch[1], rtol=1e-9)
    )
    if stiffness and not isotropic:
        raise UserError(
            "--params",
            ",".join(names),
            "no stiffness of a section that differs about its two bending axes ([robot."
            "stiffness] is isotropic; give it, or leave the stiffnesses out)",
        )
    p = len(names)
    if data.points < p or data.observations <= p:
        raise UserError(
            "DATA",
            f"{data.points} points ({data.observations} tip values)",
            f"at least {p} points and more than {p} tip values to fit {p} parameters "
            f"({', '.join(names)})",
        )


def calibrated_overlay(
    config: Config,
    law: tuple[str, str],
    values: dict[str, float],
    names: Sequence[str],
    *,
    start: dict[str, float] | None = None,
    digits: int | None = DIGITS,
) -> dict[str, Any]:
    """The config keys a calibration sets: the laws, ``[robot.stiffness]`` whole (the fitted
    values and the config's own for the rest), the length and the chamber offset if fitted;
    the values to ``digits`` significant digits (None: as they are, for the model during the
    fit, which must be smooth in them: rounded, a change of 1e-6 moves nothing or 1e-7).

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> config = default_config()
    >>> keys = calibrated_overlay(config, ("linear", "moment"), {"actuation_gain": 2.0},
    ...                           ["actuation_gain"])
    >>> keys["robot"]["chambers"], keys["robot"]["stiffness"]["bending"]
    ({'offset': 0.0226}, 0.01475891)
    """
    every = {**(start or start_values(config)), **values}

    def _rounded(value: float) -> float:
        return value if digits is None else float(f"{value:.{digits}g}")

    robot: dict[str, Any] = {"constitutive": law[0], "actuation": law[1]}
    if "length" in names:
        robot["length"] = _rounded(every["length"])
    robot["stiffness"] = {
        name: _rounded(every[name]) for name in ("bending", "axial", "shear", "torsion")
    } | {"linear_density": every["linear_density"]}
    if "actuation_gain" in names:
        offset = every["actuation_gain"] * config.robot.chambers.offset
        robot["chambers"] = {"offset": _rounded(offset)}
    return {"robot": robot}
