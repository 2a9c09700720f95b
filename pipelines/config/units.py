"""The units an actuator's data column may be in, and their one conversion to SI.

Examples
--------
>>> to_si(250.0, "mbar"), to_si(3.0, "N")
(25000.0, 3.0)
"""

from __future__ import annotations

import numpy as np

#: Pascals in one of each pressure unit (psi: one pound-force, 0.45359237 kg x 9.80665 m/s^2,
#: on a square inch, 0.0254^2 m^2).
PRESSURE_UNITS = {"Pa": 1.0, "kPa": 1e3, "mbar": 100.0, "bar": 1e5,
                  "psi": 0.45359237 * 9.80665 / 0.0254**2}
#: The unit of an actuator given as its chamber force.
FORCE_UNIT = "N"
ACTUATOR_UNITS = (*PRESSURE_UNITS, FORCE_UNIT)


def to_si(value: float | np.ndarray, unit: str) -> float | np.ndarray:
    """An actuator's value in ``unit`` as Pa (a pressure) or N (a chamber force)."""
    return value * PRESSURE_UNITS.get(unit, 1.0)


def is_pressure(unit: str) -> bool:
    """Whether an actuator in ``unit`` is a pressure (else a chamber force in N)."""
    return unit in PRESSURE_UNITS
