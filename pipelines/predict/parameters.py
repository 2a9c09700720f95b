"""The robot's parameters a calibration on rows fits, and how a vector of them sets the
config: the one parameterisation of the fit (:mod:`pipelines.calibrate.rows`) and of the
prediction intervals (:mod:`pipelines.predict.intervals`).

Each of these is fitted for the whole robot, or for module m alone as ``NAME.m``:

- ``bending``, ``axial``, ``shear``, ``torsion``: a factor on that stiffness (the module's
  effective section, derived or given; not of a tapered module); ``stiffness``: one factor on
  all four (a Young's modulus: on a tapered module's material); ``density``: a factor on the
  linear density (the weight; on a tapered module's material, and on a ``mass``);
- ``bending_gain``: a factor on the chamber moment's gain; ``axial_gain``: the chamber
  stretch's gain itself (with ``actuation = "moment+axial"``);
- ``length``: a factor on the module's reference length; a marker stays at its fraction of
  its module (it is fixed to the material);
- ``chamber_angle``: a turn of the module's chambers about its axis, degrees (from d1 toward
  d2; the chambers' own ``angles`` or their equal spacing, turned).

And for the robot's place in the data's frame:

- ``frame_offset``: the clamp, ``[robot] base_position`` (m, 3 values);
- ``frame_rotation``: a turn of the clamp's frame (``base_direction``, ``base_normal``) by a
  rotation vector (rad, 3 values, in the data's frame).

Theta holds the logarithms of the factors (0: the config's values), the angle and the gain
themselves, the offset and the rotation vector.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.spatial.transform import Rotation

from pipelines.config import Chambers, Config, overlay
from pipelines.errors import UserError
from pipelines.model import build_rod, chamber_angles, module_pieces

__all__ = ["FACTORS", "FRAME", "VALUES", "RobotParameters", "parse_robot_parameters"]

#: Stiffnesses that may be fitted one by one (``[robot.stiffness]`` keys).
STIFFNESSES = ("bending", "axial", "shear", "torsion")
#: Factors on a module's value (theta: the logarithm).
FACTORS = (*STIFFNESSES, "stiffness", "density", "bending_gain", "length")
#: Values themselves: the chamber stretch's gain, the chambers' turn (degrees).
VALUES = ("axial_gain", "chamber_angle")
#: The robot's place in the data's frame (3 values each: m, rad).
FRAME = ("frame_offset", "frame_rotation")

#: The first trust region of the fit in each kind of theta: 10 % of a factor, a gain of 0.1,
#: a degree, 1 mm, 0.01 rad.
SCALES = {"factor": 0.1, "axial_gain": 0.1, "chamber_angle": 1.0, "frame_offset": 1e-3,
          "frame_rotation": 1e-2}


@dataclass(frozen=True)
class _Parameter:
    """One fitted quantity: its name as given, its kind, its module (1-based; None: all)."""

    name: str
    base: str
    module: int | None

    @property
    def kind(self) -> Literal["factor", "value", "frame"]:
        return "factor" if self.base in FACTORS else "value" if self.base in VALUES else "frame"

    @property
    def logarithmic(self) -> bool:
        """Whether theta holds the logarithm of a factor."""
        return self.kind == "factor"

    @property
    def size(self) -> int:
        return 3 if self.kind == "frame" else 1

    @property
    def scale(self) -> float:
        """The first trust region's size in this parameter's theta."""
        return SCALES["factor"] if self.logarithmic else SCALES[self.base]

    def applies(self, module: int) -> bool:
        """Whether it sets module ``module`` (1-based)."""
        return self.module is None or self.module == module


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
    allowed = (f"comma-separated names from {[*FACTORS, *VALUES, *FRAME]}, one module's as "
               f"NAME.m (m = 1..{modules}; not the frame's), each once")
    if not names or len(set(names)) != len(names):
        raise UserError("--params", text, allowed)
    found = []
    for name in names:
        base, _, module = name.partition(".")
        if base not in (*FACTORS, *VALUES, *FRAME) or module and (
                base in FRAME or not module.isdigit() or not 1 <= int(module) <= modules):
            raise UserError("--params", name, allowed)
        found.append(_Parameter(name, base, int(module) if module else None))
    for k, p in enumerate(found):
        for q in found[:k]:
            same = {p.base, q.base} <= {"stiffness", *STIFFNESSES} and "stiffness" in (
                p.base, q.base) or p.base == q.base
            if same and (p.module is None or q.module is None or p.module == q.module):
                raise UserError("--params", p.name, f"one parameter per quantity and module "
                                f"({q.name} sets it too: a whole-robot one or per module, "
                                f"stiffness or single stiffnesses)")
    _check_effective(found, config)
    return found


def _check_effective(found: list[_Parameter], config: Config) -> None:
    """Refuse parameters the rows cannot see: a gain of a stretch the robot's law leaves out,
    a turn of chambers that no actuator drives."""
    robot = config.robot
    driven = {a.module for a in robot.actuators or [] if a.kind == "chamber"}
    tapered = {k for k, r in enumerate(module_pieces(config), start=1) if len(r) > 1}
    for p in found:
        if p.base in STIFFNESSES and (tapered if p.module is None else tapered & {p.module}):
            raise UserError("--params", p.name, "stiffness (a factor on the material's Young's "
                            "modulus) for a tapered module, whose pieces' stiffnesses differ")
        if p.base == "axial_gain" and robot.actuation != "moment+axial":
            raise UserError("--params", p.name, "axial_gain with [robot] actuation = "
                            "\"moment+axial\" (without it chambers do not stretch the robot)")
        if p.base == "chamber_angle" and not (driven if p.module is None else
                                               driven & {p.module}):
            raise UserError("--params", p.name, "chamber_angle of a module whose chambers an "
                            "actuator drives")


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
        rod = build_rod(config)
        pieces = module_pieces(config)
        # a tapered module's pieces differ: its factors go on its material, not a stiffness
        self.tapered = [len(r) > 1 for r in pieces]
        self.sections = [
            {"bending": float(m.section.bend_twist[0]), "torsion": float(m.section.bend_twist[2]),
             "shear": float(m.section.shear_stretch[0]), "axial": float(m.section.shear_stretch[2]),
             "linear_density": float(m.section.linear_density)}
            for m in (rod.modules[r[0]] for r in pieces)
        ]
        self.directors = rod.base_directors

    def _specs(self) -> list[dict[str, Any]]:
        """Each module's own keys as the config gives them (the robot's for a single one)."""
        robot = self.base["robot"]
        return robot["modules"] if self.config.robot.modules else [robot]

    def _module_value(self, key: str, module: int) -> float:
        """Module ``module``'s (1-based) effective value of a robot key (its own or the robot's)."""
        own = self._specs()[module - 1].get(key)
        return self.base["robot"][key] if own is None else own

    def start(self) -> np.ndarray:
        """Theta at the config's own values."""
        parts = []
        for p in self.parameters:
            if p.base == "frame_offset":
                parts.append(np.array(self.config.robot.base_position, dtype=float))
            elif p.base == "axial_gain":
                parts.append(np.array([self._module_value("axial_gain", p.module or 1)]))
            else:
                parts.append(np.zeros(p.size))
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

    def value(self, parameter: _Parameter, theta: np.ndarray) -> float | list[float]:
        """A parameter's reported value at its part of theta: the factor, the gain, the turn
        (degrees), or the three values (m, rad)."""
        if parameter.logarithmic:
            return float(math.exp(theta[0]))
        return float(theta[0]) if parameter.size == 1 else [float(v) for v in theta]

    def _factor(self, parts: dict[str, np.ndarray], bases: tuple[str, ...], module: int) -> float:
        """The product of the fitted factors among ``bases`` that set ``module``."""
        return math.exp(sum(float(parts[p.name][0]) for p in self.parameters
                            if p.base in bases and p.applies(module)))

    def overlay_at(self, theta: np.ndarray, *, digits: int = 17) -> dict[str, Any]:
        """The config keys that theta sets: every module's stiffness whole, and what else is
        fitted (to ``digits`` significant digits: 17 in the model, fewer where written)."""
        parts = self.split(theta)
        fitted = {p.base for p in self.parameters}

        def rounded(value: float) -> float:
            return float(f"{value:.{digits}g}")

        modules: list[dict[str, Any]] = [{} for _ in self.sections]
        for m, (own, section) in enumerate(zip(modules, self.sections, strict=True), start=1):
            weight = self._factor(parts, ("density",), m)
            if self.tapered[m - 1]:
                material = self._specs()[m - 1].get("material") or self.base["robot"]["material"]
                own["material"] = dict(material, youngs_modulus=rounded(
                    material["youngs_modulus"] * self._factor(parts, ("stiffness",), m)),
                    density=rounded(material["density"] * weight))
            else:
                stiffness = {name: value * self._factor(parts, (name, "stiffness"), m)
                             for name, value in section.items() if name != "linear_density"}
                stiffness["linear_density"] = section["linear_density"] * weight
                own["stiffness"] = {k: rounded(v) for k, v in stiffness.items()}
            if self._specs()[m - 1].get("mass") is not None:
                own["mass"] = rounded(self._specs()[m - 1]["mass"] * weight)
            if "bending_gain" in fitted:
                own["bending_gain"] = rounded(self._module_value("bending_gain", m)
                                              * self._factor(parts, ("bending_gain",), m))
            if "length" in fitted:
                own["length"] = rounded(self._specs()[m - 1]["length"]
                                        * self._factor(parts, ("length",), m))
            for p in self.parameters:
                if p.base == "axial_gain" and p.applies(m):
                    own["axial_gain"] = rounded(float(parts[p.name][0]))
            turn = sum(float(parts[p.name][0]) for p in self.parameters
                       if p.base == "chamber_angle" and p.applies(m))
            if "chamber_angle" in fitted:
                chambers = self._chambers(m)
                own["chambers"] = dict(chambers.model_dump(exclude_none=True),
                                       angles=[rounded(a + turn) for a in chamber_angles(chambers)])
        robot: dict[str, Any] = {}
        if self.config.robot.modules:
            robot["modules"] = [dict(spec, **own) for spec, own in
                                zip(self.base["robot"]["modules"], modules, strict=True)]
        else:
            robot.update(modules[0])
        if "length" in fitted and self.config.robot.markers:
            robot["markers"] = self._markers([own.get("length") for own in modules], rounded)
        if "frame_offset" in parts:
            robot["base_position"] = [rounded(float(v)) for v in parts["frame_offset"]]
        if "frame_rotation" in parts:
            turn = Rotation.from_rotvec(parts["frame_rotation"]).as_matrix()
            robot["base_direction"] = [rounded(float(v)) for v in turn @ self.directors[2]]
            robot["base_normal"] = [rounded(float(v)) for v in turn @ self.directors[0]]
        return {"robot": robot}

    def _chambers(self, module: int) -> Chambers:
        """Module ``module``'s (1-based) chambers: its own or the robot's."""
        robot = self.config.robot
        own = robot.modules[module - 1].chambers if robot.modules else None
        return own or robot.chambers

    def _markers(self, lengths: list[float], rounded) -> list[dict[str, Any]]:
        """The markers at the same fraction of their module (the one whose span holds their
        ``s``, the first at a joint) of the modules of new ``lengths``, m."""
        old = np.array([spec["length"] for spec in self._specs()], dtype=float)
        new = np.array(lengths, dtype=float)
        old_start = np.concatenate([[0.0], np.cumsum(old)[:-1]])
        new_start = np.concatenate([[0.0], np.cumsum(new)[:-1]])
        out = []
        for marker in self.base["robot"]["markers"]:
            k = min(int(np.searchsorted(np.cumsum(old), marker["s"], side="left")), len(old) - 1)
            s = new_start[k] + (marker["s"] - old_start[k]) * new[k] / old[k]
            # never beyond the robot the written lengths give (round-off at the tip)
            out.append(dict(marker, s=min(rounded(float(s)), sum(lengths))))
        return out

    def config_at(self, theta: np.ndarray) -> Config:
        return Config.model_validate(overlay(self.base, self.overlay_at(theta)))
