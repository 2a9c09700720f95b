"""Build the soft-tentacle example from the SoRoMoX repository (tud-phi/soromox, MIT licence):
the 22 static holds of its system identification as ``holds.csv`` and its robot as
``tentacle.toml``.

    python examples/soromox_tentacle/prepare.py PATH/TO/soromox

PATH is a checkout of https://github.com/tud-phi/soromox (read at commit 4f03054); its files
used are ``paper_results/secVa_system_identification/data/m*_u*.csv``. They are processed as
its ``code/identify_soft_tentacle_parameters.py`` does:

- a hold is the mean of its whole file (columns 2-16: five markers' x, y, z in m);
- the five points are assigned to the base and the markers 1-4 by the authors' table per file
  (:data:`SLOTS`);
- the robot's origin is the base marker plus (-0.03, -0.013, 0) m, and the axes are mapped as
  (x, z, -y) of the motion-capture frame;
- motor 1 and 2 values ``v`` are tendon tensions ``v / 0.0325`` N (the authors' ``radius``);
- the holds are in the authors' order: the first 8 identify their parameters, the other 14
  are held out.

The robot (the authors' model): two links, 0.305 m tapering in radius from 15.41 to 6.42 mm
and 0.055 m from 6.42 to 4.80 mm, hanging along -z under gravity; E = 5.05e5 Pa, nu = 0.45,
rho = 1500 kg/m^3 (their start values, calibrated here); two tendons at 30 and 150 degrees of
their body frame (here -60 and 60 degrees from d1 = +x toward d2 = -y), at 11.4 mm from the
axis at the clamp converging to 2.4025 mm at their anchor, the end of link 1; markers at
s = 0.1291, 0.2195, 0.2800 m, 25, -21 and 20 mm off the axis along +x (d1), and 8 mm beyond
the tip. Each link is cut into modules of its own section (the harmonic mean of the section's
stiffness along it, the mean area for the weight): the taper as steps.
"""

from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = Path("paper_results/secVa_system_identification/data")
#: The authors' holds in order: file, motor 1 and motor 2 values.
HOLDS = [
    ("m1_u01", 0.1, 0.0), ("m1_u015", 0.15, 0.0), ("m1_u02", 0.2, 0.0), ("m1_u025", 0.25, 0.0),
    ("m2_u01", 0.0, 0.1), ("m2_u015", 0.0, 0.15), ("m2_u02", 0.0, 0.2), ("m2_u025", 0.0, 0.25),
    ("m1_u005", 0.05, 0.0), ("m1_u012", 0.12, 0.0), ("m1_u018", 0.18, 0.0),
    ("m2_u005", 0.0, 0.05), ("m2_u012", 0.0, 0.12), ("m2_u018", 0.0, 0.18),
    ("m12_u001", 0.1, 0.1), ("m12_u002", 0.2, 0.2), ("m12_u001002", 0.1, 0.2),
    ("m12_u0015002", 0.15, 0.2), ("m12_u002001", 0.2, 0.1), ("m12_u0020015", 0.2, 0.15),
    ("m12_u00100005", 0.1, 0.05), ("m12_u00050010", 0.05, 0.1),
]
#: Per file, the slots (0-4, the file's marker columns) of the base and of markers 1-4.
SLOTS = {
    "m1_u01": (4, 0, 3, 1, 2), "m1_u015": (3, 2, 4, 1, 0), "m1_u02": (3, 2, 4, 1, 0),
    "m1_u025": (4, 3, 0, 2, 1), "m2_u01": (2, 0, 4, 3, 1), "m2_u015": (3, 2, 4, 1, 0),
    "m2_u02": (3, 2, 4, 1, 0), "m2_u025": (2, 1, 3, 0, 4), "m1_u005": (3, 1, 2, 4, 0),
    "m1_u012": (3, 2, 4, 1, 0), "m1_u018": (2, 1, 3, 0, 4), "m2_u005": (2, 1, 3, 0, 4),
    "m2_u012": (2, 1, 3, 4, 0), "m2_u018": (1, 0, 2, 3, 4), "m12_u001": (2, 4, 3, 0, 1),
    "m12_u002": (3, 2, 4, 1, 0), "m12_u001002": (3, 2, 1, 0, 4),
    "m12_u0015002": (4, 1, 3, 2, 0), "m12_u002001": (4, 2, 3, 1, 0),
    "m12_u0020015": (3, 1, 2, 0, 4), "m12_u00100005": (3, 2, 4, 1, 0),
    "m12_u00050010": (3, 2, 4, 1, 0),
}
ORIGIN_OFFSET = np.array([-0.03, -0.013, 0.0])  # m, from the base marker, motion-capture frame
TO_ROBOT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # (x, z, -y)
PULLEY = 0.0325  # m: tension = motor value / PULLEY
LINKS = ((0.305, 0.01541, 0.00642, 10), (0.055, 0.00642, 0.00480, 2))  # m, m, m, modules
E, NU, RHO = 5.05e5, 0.45, 1500.0  # Pa, 1, kg/m^3: the authors' start values
MARKERS = (("m1", 0.1291, (0.025, 0.0, 0.0)), ("m2", 0.2195, (-0.021, 0.0, 0.0)),
           ("m3", 0.2800, (0.020, 0.0, 0.0)), ("m4", 0.36, (0.0, 0.0, 0.008)))
TENDONS = (("T1", -60.0), ("T2", 60.0))  # degrees from d1 (+x) toward d2 (-y)
TENDON_OFFSET = (0.0114, 0.0114 - 0.0295 * 0.305)  # m, at the clamp and at the anchor


def hold_points(path: Path, slots: tuple[int, ...]) -> np.ndarray:
    """Markers 1-4 of one hold in the robot's frame (4, 3), m."""
    with path.open() as handle:
        rows = np.array([[float(v) for v in row[2:17]] for row in csv.reader(handle) if row])
    points = rows.mean(axis=0).reshape(5, 3)
    base = points[slots[0]]
    return np.array([TO_ROBOT @ (points[k] - (base + ORIGIN_OFFSET)) for k in slots[1:]])


def in_series(values: np.ndarray, s: np.ndarray) -> float:
    """The stiffness of sections of stiffness ``values`` at ``s`` in series (trapezoid rule on
    the compliance)."""
    compliance = float(np.sum(np.diff(s) * (1.0 / values[1:] + 1.0 / values[:-1])) / 2.0)
    return float((s[-1] - s[0]) / compliance)


def module_sections() -> list[dict]:
    """The modules: each link cut into equal modules, each of its own round section."""
    shear_modulus = E / (2.0 * (1.0 + NU))
    cowper = 6.0 * (1.0 + NU) / (7.0 + 6.0 * NU)  # a solid circle's shear factor
    modules = []
    for length, start, end, count in LINKS:
        for k in range(count):
            s = np.linspace(k / count, (k + 1) / count, 201)
            radius = start + (end - start) * s

            area, inertia = math.pi * radius**2, math.pi * radius**4 / 4.0
            modules.append({
                "length": length / count, "elements": 8,
                "stiffness": {"bending": E * in_series(inertia, s),
                              "torsion": shear_modulus * in_series(2.0 * inertia, s),
                              "axial": E * in_series(area, s),
                              "shear": cowper * shear_modulus * in_series(area, s),
                              "linear_density": RHO * float(np.mean(area))},
            })
    return modules


def config_text() -> str:
    """``tentacle.toml``."""
    lines = ['title = "SoRoMoX soft tentacle (tud-phi/soromox, MIT): 22 static holds"', "",
             "[robot]", 'actuation = "moment+axial"', "gravity = [0.0, 0.0, -9.81]", ""]
    for module in module_sections():
        stiffness = module["stiffness"]
        lines += ["[[robot.modules]]", f"length = {module['length']!r}",
                  f"elements = {module['elements']}",
                  "stiffness = { " + ", ".join(f"{k} = {v!r}" for k, v in stiffness.items())
                  + " }", ""]
    anchor = LINKS[0][3]
    for name, angle in TENDONS:
        lines += ["[[robot.actuators]]", f'name = "{name}"', 'kind = "tendon"', 'unit = "N"',
                  f"module = {anchor}", f"angle = {angle!r}",
                  f"offset = [{TENDON_OFFSET[0]!r}, {TENDON_OFFSET[1]!r}]", ""]
    for name, s, offset in MARKERS:
        lines += ["[[robot.markers]]", f'name = "{name}"', f"s = {s!r}",
                  f"offset = {list(offset)!r}", ""]
    return "\n".join(lines)


def main(repository: Path) -> None:
    header = ["hold", "file", "motor1", "motor2", "T1", "T2",
              *(f"m{j}_{a}" for j in range(1, 5) for a in "xyz")]
    with (HERE / "holds.csv").open("w", newline="") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(header)
        for index, (name, first, second) in enumerate(HOLDS):
            points = hold_points(repository / DATA / f"{name}.csv", SLOTS[name])
            writer.writerow([index, name, first, second, repr(first / PULLEY),
                             repr(second / PULLEY), *(repr(float(v)) for v in points.ravel())])
    (HERE / "tentacle.toml").write_text(config_text())


if __name__ == "__main__":
    main(Path(sys.argv[1]))
