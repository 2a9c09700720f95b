"""The modelling assumptions that decide the results, each with the value this run used and
the results it decides: the smeared hoop fibres of the FEM, the end caps' axial pull, the
invented geometry and material, and the shear factor."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from reports.data import RunData, config_section
from reports.html import _finite as _number
from reports.html import mm, num


@dataclass(frozen=True)
class Assumption:
    """A modelling assumption that decides results, with its value and what it decides.

    Attributes
    ----------
    anchor : str
        Element id of its paragraph in the assumptions section.
    title : str
        Short name, e.g. "Smeared hoop fibres".
    value : str
        The value used, with units.
    text : str
        What is assumed and why it matters.
    decides : list of (str, str)
        ``(label, anchor)`` of the results it decides.
    """

    anchor: str
    title: str
    value: str
    text: str
    decides: list[tuple[str, str]] = field(default_factory=list)



def assumptions(data: RunData) -> list[Assumption]:
    """The modelling assumptions that decide the results, with the values this run used.

    Parameters
    ----------
    data : RunData
        The loaded run.

    Returns
    -------
    list of Assumption
        Smeared hoop fibres (with a FEM check), the end caps' pull, the invented geometry
        and the shear factor.
    """
    found = [_hoop_fibres(data), _end_caps(data), _geometry(data), _shear_factor(data)]
    return [a for a in found if a is not None]


def _shear_modulus(data: RunData) -> float | None:
    """The silicone's shear modulus μ = E/2(1+ν) [Pa] from the config, None without E or ν."""
    material = config_section(data.config, "robot", "material")
    youngs = _number(material.get("youngs_modulus"))
    poisson = _number(material.get("poisson_ratio"))
    return youngs / (2 * (1 + poisson)) if youngs and poisson is not None else None


def _hoop_fibres(data: RunData) -> Assumption | None:
    """The FEM's smeared hoop fibres and their modulus; None without a FEM check."""
    val = data.validation
    if val is None:
        return None
    shear_modulus = _shear_modulus(data)
    hoop = _number(val.attrs.get("hoop_modulus"))
    if hoop is None:
        hoop = _number(config_section(data.config, "fem").get("hoop_modulus"))
    pressure = val["pressure"].values.astype(float) if "pressure" in val else np.array([])
    p_max = float(np.nanmax(pressure)) if pressure.size else None
    text = (
        "The FEM's tube walls carry smeared, tension-only hoop fibres standing for the "
        "rings or fibre winding of a real module; without them the chambers balloon at "
        "these pressures"
    )
    if p_max is not None and shear_modulus:
        text += (
            f" (up to {num(p_max / 1e3, 3)} kPa = {num(p_max / shear_modulus, 2)} μ of the "
            f"silicone, μ = E/2(1+ν) = {num(shear_modulus / 1e3, 3)} kPa)"
        )
    text += (
        ". The FEM tip, and with it the rod-vs-FEM difference, depends on this modulus: "
        "calibrate it when measurements exist."
    )
    return Assumption(
        "assume-hoop",
        "Smeared hoop fibres",
        f"hoop modulus {num(hoop / 1e6, 3)} MPa" if hoop else "hoop modulus not recorded",
        text,
        [("FEM validation", "#validation"), ("3D renders", "#renders")],
    )


def _end_caps(data: RunData) -> Assumption:
    """The end caps' axial pull Fc·L/EA: left out by the study's pure moment, or included."""
    attrs = data.workspace.attrs
    actuation = str(attrs.get("actuation", ""))
    fc = data.workspace["Fc"].values.astype(float)
    length, ea = _number(attrs.get("length")), _number(attrs.get("axial_stiffness"))
    pull = f"{mm(fc.max() * length / ea, 2)} mm at Fc = {num(fc.max())} N" if length and ea else ""
    if actuation == "moment":
        text = (
            "The rod is bent by the pure moment M = Fc·a of the study's Eq. (13). In 3D the "
            "pressure on each chamber's end cap also pulls the module longer, by about "
            f"Fc·L/EA ({pull}); the rod leaves that out, and it is most of the rod-vs-FEM "
            "difference."
        )
    else:
        text = (
            f'The rod\'s actuation is "{actuation}": with "moment+axial" the end caps\' pull '
            f"Fc·L/EA ({pull}) is included as a rest stretch; the study's pure moment leaves "
            "it out."
        )
    return Assumption(
        "assume-cap",
        "End caps' axial pull",
        f'actuation = "{actuation or "not recorded"}"',
        text,
        [("FEM validation", "#validation"), ("the study side by side", "#study")],
    )


def _geometry(data: RunData) -> Assumption:
    """The invented geometry and material (the study gives none), as this run used them."""
    robot = config_section(data.config, "robot")
    material = config_section(data.config, "robot", "material")
    chambers = config_section(data.config, "robot", "chambers")
    youngs = _number(material.get("youngs_modulus"))
    poisson = _number(material.get("poisson_ratio"))
    pieces = []
    if _number(robot.get("length")) is not None:
        pieces.append(f"L = {mm(robot['length'], 4)} mm")
    if chambers:
        ri, ro = _number(chambers.get("inner_radius")), _number(chambers.get("outer_radius"))
        offset = _number(chambers.get("offset"))
        if ri and ro:
            pieces.append(f"tubes r_i / r_o = {mm(ri, 3)} / {mm(ro, 3)} mm")
        if offset:
            pieces.append(f"a = {mm(offset, 3)} mm")
    if youngs:
        pieces.append(f"E = {num(youngs / 1e6, 3)} MPa")
    if poisson is not None:
        pieces.append(f"ν = {num(poisson, 3)}")
    return Assumption(
        "assume-geometry",
        "Invented geometry and material",
        ", ".join(pieces) if pieces else "from [robot.stiffness]",
        "The study gives no geometry or material for its robot. These values are chosen to "
        "be consistent with its Tables 1–2; they set EI, EA and a/EI, and so every number "
        "on this page. A different module needs its own measured values.",
        [("the robot", "#robot"), ("the study side by side", "#study")],
    )


def _shear_factor(data: RunData) -> Assumption:
    """The shear stiffness k·G·A and its factor k: given, or Cowper's of a hollow circle."""
    attrs = data.workspace.attrs
    chambers = config_section(data.config, "robot", "chambers")
    shear_modulus = _shear_modulus(data)
    shear = _number(attrs.get("shear_stiffness"))
    factor = None
    if shear and shear_modulus and chambers:
        ri, ro = _number(chambers.get("inner_radius")), _number(chambers.get("outer_radius"))
        count = _number(chambers.get("count")) or (
            len(np.ravel(attrs.get("chamber_positions", []))) // 2 or None
        )
        if ri and ro and count:
            factor = shear / (shear_modulus * count * math.pi * (ro**2 - ri**2))
    given = isinstance(config_section(data.config, "robot", "stiffness").get("shear"), int | float)
    value = f"k·G·A = {num(shear, 3)} N" if shear else "not recorded"
    if factor is not None:
        value += f", k = {num(factor, 3)}"
    text = (
        "given in [robot.stiffness] shear"
        if given
        else "Cowper's shear factor k of a hollow circle (G = E/2(1+ν), A the tubes' area)"
    )
    return Assumption(
        "assume-shear",
        "Shear factor",
        value,
        f"The rod's shear stiffness is {text}. It decides how much the bent rod shears "
        "under the tip load, where the study's polynomials and our rod differ most; the "
        "study does not state its value.",
        [("the study side by side", "#study"), ("the robot", "#robot")],
    )
