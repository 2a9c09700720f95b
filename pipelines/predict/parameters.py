"""The robot's parameters a calibration on rows fits, and how a vector of them sets the
config: the one parameterisation of the fit (:mod:`pipelines.calibrate.rows`) and of the
prediction intervals (:mod:`pipelines.predict.intervals`).

- ``bending``, ``axial``, ``shear``, ``torsion``: a factor on that stiffness of every module
  (its effective section, derived or given), or of module m alone as ``bending.m``;
- ``stiffness``: one factor on all four of every module (a Young's modulus of the whole robot);
- ``density``: a factor on every module's linear density (its weight);
- ``bending_gain``: a factor on ``[robot] bending_gain``;
- ``frame_offset``: where the clamp is in the data's frame, ``[robot] base_position`` (m).

Theta holds the logarithms of the factors (0: the config's values) and the offset itself.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pipelines.config import Config, overlay
from pipelines.errors import UserError
from pipelines.model import build_rod

__all__ = ["OTHERS", "STIFFNESSES", "RobotParameters", "parse_robot_parameters"]

#: Stiffnesses that may be fitted (``[robot.stiffness]`` keys).
STIFFNESSES = ("bending", "axial", "shear", "torsion")
#: The other parameters.
OTHERS = ("stiffness", "density", "bending_gain", "frame_offset")


@dataclass(frozen=True)
class _Parameter:
    """One fitted quantity: its name, how it enters theta, and the config keys it sets."""

    name: str
    logarithmic: bool
    size: int


def parse_robot_parameters(text: str, config: Config) -> list[_Parameter]:
    """``--params`` of a calibration on rows.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> [p.name for p in parse_robot_parameters("bending,frame_offset", default_config())]
    ['bending', 'frame_offset']
    """
    modules = len(config.robot.modules or [None])
    names = [part.strip() for part in text.split(",") if part.strip()]
    allowed = (f"comma-separated names from {[*STIFFNESSES, *OTHERS]}, a stiffness of one "
               f"module as NAME.m (m = 1..{modules}), each once")
    if not names or len(set(names)) != len(names):
        raise UserError("--params", text, allowed)
    found = []
    for name in names:
        base, _, module = name.partition(".")
        if base in OTHERS and not module:
            found.append(_Parameter(name, base != "frame_offset",
                                    3 if base == "frame_offset" else 1))
        elif base in STIFFNESSES and (not module or module.isdigit() and
                                      1 <= int(module) <= modules):
            if module and base in names:
                raise UserError("--params", name, f"{base} for every module or per module, "
                                "not both")
            if "stiffness" in names:
                raise UserError("--params", name, "stiffness (all four) or single "
                                "stiffnesses, not both")
            found.append(_Parameter(name, True, 1))
        else:
            raise UserError("--params", name, allowed)
    return found


class RobotParameters:
    """The parameters ``text`` (``--params``) of the robot of ``config``: theta to config.

    Examples
    --------
    >>> from pipelines.config import default_config
    >>> robot = RobotParameters(default_config(), "bending,frame_offset")
    >>> robot.size, robot.start().tolist()
    (4, [0.0, 0.0, 0.0, 0.0])
    >>> stiffer = robot.config_at(np.array([math.log(2.0), 0.0, 0.0, 0.0]))
    >>> round(stiffer.robot.stiffness.bending / 0.01475891, 6)
    2.0
    """

    def __init__(self, config: Config, text: str) -> None:
        self.config, self.text = config, text
        self.parameters = parse_robot_parameters(text, config)
        self.size = sum(p.size for p in self.parameters)
        self.base = json.loads(config.to_json())
        self.sections = [
            {"bending": float(m.section.bend_twist[0]), "torsion": float(m.section.bend_twist[2]),
             "shear": float(m.section.shear_stretch[0]), "axial": float(m.section.shear_stretch[2]),
             "linear_density": float(m.section.linear_density)}
            for m in build_rod(config).modules
        ]

    def start(self) -> np.ndarray:
        """Theta at the config's own values."""
        parts = [np.zeros(p.size) if p.logarithmic else np.array(self.config.robot.base_position)
                 for p in self.parameters]
        return np.concatenate(parts)

    def indices(self) -> list[slice]:
        """Each parameter's slice of theta."""
        out, k = [], 0
        for p in self.parameters:
            out.append(slice(k, k + p.size))
            k += p.size
        return out

    def split(self, theta: np.ndarray) -> dict[str, np.ndarray]:
        return {p.name: theta[index] for p, index in
                zip(self.parameters, self.indices(), strict=True)}

    def overlay_at(self, theta: np.ndarray, *, digits: int = 17) -> dict[str, Any]:
        """The config keys that theta sets: every module's stiffness whole, the gain, the
        clamp (to ``digits`` significant digits: 17 in the model, fewer where written)."""
        parts = self.split(theta)

        def rounded(value: float) -> float:
            return float(f"{value:.{digits}g}")

        robot: dict[str, Any] = {}
        stiffness = []
        for m, section in enumerate(self.sections, start=1):
            values = dict(section)
            for name in STIFFNESSES:
                for key in (name, f"{name}.{m}", "stiffness"):
                    if key in parts:
                        values[name] *= math.exp(float(parts[key][0]))
            if "density" in parts:
                values["linear_density"] *= math.exp(float(parts["density"][0]))
            stiffness.append({k: rounded(v) for k, v in values.items()})
        if self.config.robot.modules:
            robot["modules"] = [dict(module, stiffness=s) for module, s in
                                zip(self.base["robot"]["modules"], stiffness, strict=True)]
        else:
            robot["stiffness"] = stiffness[0]
        if "bending_gain" in parts:
            gain = self.config.robot.bending_gain * math.exp(float(parts["bending_gain"][0]))
            robot["bending_gain"] = rounded(gain)
        if "frame_offset" in parts:
            robot["base_position"] = [rounded(float(v)) for v in parts["frame_offset"]]
        return {"robot": robot}

    def config_at(self, theta: np.ndarray) -> Config:
        return Config.model_validate(overlay(self.base, self.overlay_at(theta)))
