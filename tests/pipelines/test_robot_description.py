"""A robot as a designer describes it: drawn sections, a taper, a module's mass, connectors.

Each expectation is beam theory or a closed form written out here: the tapered cantilever's
tip deflection by quadrature of its compliance, a uniform cantilever under its own weight,
the circular arc of a pressurised module between straight ones.
"""

import math

import numpy as np
import pytest
from scipy import integrate

from pipelines.config import parse_config
from pipelines.errors import UserError
from pipelines.predict.parameters import RobotParameters
from pipelines.predict.rows import Rows
from pipelines.predict.solve import predict_rows

SILICONE = {"youngs_modulus": 1e6, "poisson_ratio": 0.3, "density": 1000.0}


def _tip(robot: dict, values: list[float], **sections) -> np.ndarray:
    """The tip's centre (m) of ``robot`` at one data row (Fe, then its actuators)."""
    config = parse_config({"robot": robot, **sections})
    return predict_rows(config, Rows(np.array([values]), [], [[]])).positions[0, 0]


def _tapered_tip(pieces: int) -> float:
    """Tip deflection (m) of a solid cone 0.2 m long, radius 6 mm to 3 mm, horizontal,
    under 1e-4 N at its tip."""
    robot = {"modules": [{"length": 0.2, "elements": 64, "shape": {
        "outer_radius": 0.006, "outer_radius_end": 0.003, "chambers": "none",
        "pieces": pieces}}], "material": SILICONE, "base_direction": [1.0, 0.0, 0.0]}
    return -_tip(robot, [1e-4], solver={"shooting_steps": 400})[2]


def test_a_tapered_cantilever_bends_as_its_compliance_integral_to_second_order_in_the_pieces():
    # Timoshenko beam, small load: w = P int (L - s)^2 / EI(s) + 1 / (k G A(s)) ds with
    # EI = E pi R^4 / 4, A = pi R^2, R linear in s, k = 6 (1 + nu) / (7 + 6 nu) (solid disc)
    length, e, nu, load = 0.2, 1e6, 0.3, 1e-4

    def radius(s):
        return 0.006 - 0.003 * s / length

    shear = 6 * (1 + nu) / (7 + 6 * nu) * e / (2 * (1 + nu))
    bend = integrate.quad(lambda s: (length - s) ** 2 / (e * math.pi * radius(s) ** 4 / 4),
                          0, length, epsrel=1e-13)[0]
    slip = integrate.quad(lambda s: 1 / (shear * math.pi * radius(s) ** 2), 0, length,
                          epsrel=1e-13)[0]
    exact = load * (bend + slip)
    errors = [abs(_tapered_tip(n) - exact) / exact for n in (4, 8, 16)]
    # the midpoint sections of uniform pieces: error C / pieces^2 (the 64 elements' and the
    # large-deflection terms are below 1e-5 of it here)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders == pytest.approx([2.0, 2.0], abs=0.1)
    assert errors[-1] < 3e-3


def test_a_modules_mass_is_its_weight_along_it():
    # a horizontal cantilever of given EI under its own weight w = M g / L: tip deflection
    # w L^4 / (8 EI) + w L^2 / (2 kGA), to first order in the load
    bending, shear, mass, length = 0.02, 50.0, 0.001, 0.1
    robot = {"modules": [{"length": length, "elements": 40, "mass": mass, "stiffness": {
        "bending": bending, "axial": 1e4, "shear": shear, "torsion": 0.01}}],
        "base_direction": [1.0, 0.0, 0.0], "gravity": [0.0, 0.0, -9.81]}
    w = mass * 9.81 / length
    expected = w * length**4 / (8 * bending) + w * length**2 / (2 * shear)
    # the deflection is 7e-4 of the length: the large-deflection terms are ~(7e-4)^2 of it
    assert -_tip(robot, [0.0])[2] == pytest.approx(expected, rel=2e-6)


CONNECTED = {"modules": [{"length": 0.05, "elements": 10},
                         {"length": 0.02, "elements": 4, "shape": {
                             "outer_radius": 0.01, "chambers": "none"},
                          "material": {"youngs_modulus": 3.5e9, "poisson_ratio": 0.36,
                                       "density": 1240.0}},
                         {"length": 0.05, "elements": 10}],
             "actuators": [{"name": "F3", "module": 3, "chamber": 1, "unit": "N"}]}


def test_a_connector_is_a_module_counted_from_the_clamp_and_stays_straight():
    # chamber 1 of module 3 (the connector is module 2) at 2 N: module 3 alone takes the rest
    # curvature F a / EI toward +x (chamber 1 on -d1); modules 1 and 2 stay straight on -z
    from pipelines.model import build_rod

    section = build_rod(parse_config({"robot": CONNECTED})).modules[2].section
    kappa = 2.0 * 0.0113 / float(section.bend_twist[1])
    arc = 0.05
    expected = [(1 - math.cos(kappa * arc)) / kappa, 0.0, -0.07 - math.sin(kappa * arc) / kappa]
    assert _tip(CONNECTED, [0.0, 2.0]) == pytest.approx(expected, abs=1e-10)


def test_a_sweep_of_fc_drives_the_modules_with_chambers_not_the_connector():
    from pipelines.model import build_rod, load_family

    config = parse_config({"robot": {k: v for k, v in CONNECTED.items() if k != "actuators"}})
    unit = load_family(config, build_rod(config)).units[1]
    assert [f.tolist() for f in unit.chamber_forces] == [[1.0], [0.0], [1.0]]


def test_a_pressure_on_a_drawn_section_acts_on_its_chambers_area_and_place():
    # a disc of radius 10 mm with three round chambers of 2.5 mm at 6 mm: at 20 kPa chamber 1
    # pulls p pi rc^2 at a = 6 mm; EI about d2 = E (pi R^4 / 4 - sum (pi rc^4 / 4 + pi rc^2
    # x_i^2)), x = -a, a / 2, a / 2: sum x_i^2 = 3 a^2 / 2
    big, rc, a, p = 0.01, 0.0025, 0.006, 2e4
    shape = {"outer_radius": big, "chambers": "round", "count": 3, "chamber_radius": rc,
             "chamber_offset": a}
    robot = {"modules": [{"length": 0.1, "elements": 20, "shape": shape}], "material": SILICONE,
             "actuators": [{"name": "p1", "module": 1, "chamber": 1, "unit": "Pa"}]}
    inertia = math.pi * big**4 / 4 - 3 * math.pi * rc**4 / 4 - math.pi * rc**2 * 1.5 * a**2
    kappa = p * math.pi * rc**2 * a / (1e6 * inertia)
    expected = [(1 - math.cos(kappa * 0.1)) / kappa, 0.0, -math.sin(kappa * 0.1) / kappa]
    assert _tip(robot, [0.0, p]) == pytest.approx(expected, abs=1e-10)


TAPERED = {"modules": [{"length": 0.1, "elements": 20, "shape": {
    "outer_radius": 0.01, "outer_radius_end": 0.008, "chambers": "sector", "count": 3,
    "outer_wall": 0.0015, "inner_wall": 0.002, "septum": 0.0015}}], "material": SILICONE,
    "actuators": [{"name": "p1", "module": 1, "chamber": 1, "unit": "kPa"}]}


def test_a_tapered_modules_stiffness_is_fitted_on_its_material():
    robot = RobotParameters(parse_config({"robot": TAPERED}), "stiffness,density")
    doubled = robot.config_at(np.array([math.log(2.0), math.log(0.5)]))
    material = doubled.robot.modules[0].material
    assert (material.youngs_modulus, material.density) == pytest.approx((2e6, 500.0))
    assert doubled.robot.modules[0].stiffness is None  # the taper's pieces stay derived
    with pytest.raises(UserError, match="for a tapered module"):
        RobotParameters(parse_config({"robot": TAPERED}), "bending")


@pytest.mark.parametrize(
    ("change", "said"),
    [({"modules": [{"length": 0.1, "elements": 20, "shape": {
        "outer_radius": 0.01, "chambers": "round", "count": 3, "chamber_radius": 0.004,
        "chamber_offset": 0.007}}]}, "robot.modules.0.shape = "),
     ({"modules": [{"length": 0.1, "elements": 20, "shape": {
         **TAPERED["modules"][0]["shape"], "outer_radius_end": 0.0034}}]},
      "room for its chambers at outer radius 0.0034 m"),
     ({"modules": [{"length": 0.1, "elements": 20, "shape": {
         **TAPERED["modules"][0]["shape"], "pieces": 11}}]}, "robot.modules.0.shape.pieces = 11"),
     ({"stiffness": {"bending": 1.0, "axial": 1.0, "shear": 1.0, "torsion": 1.0}},
      "shape.outer_radius_end = 0.008: none beside effective"),
     ({"actuators": [{"name": "p", "module": 2, "chamber": 1, "unit": "N"}],
       "modules": CONNECTED["modules"]}, "a module with chambers (module 2 has none)")],
    ids=["through-the-wall", "taper-closes-chambers", "pieces", "taper-and-stiffness",
         "actuator-on-connector"],
)
def test_a_robot_that_cannot_be_built_is_refused_naming_the_key(change, said):
    with pytest.raises(UserError, match=None) as refused:
        parse_config({"robot": {**TAPERED, **change}})
    assert said in str(refused.value) and "\n" not in str(refused.value)
