"""``softreach predict``: the robot at every row of a data file, its markers' positions.

Expectations: the constant-curvature arc of a rod bent by a chamber moment alone, the study's
own sweep at its grid points, one pressure given in three units, the rows in any order.
"""

import csv
import math
import re
from pathlib import Path

import numpy as np
import pytest

from pipelines.cli import main
from pipelines.config import parse_config
from pipelines.predict.rows import Rows
from pipelines.predict.solve import predict_rows
from pipelines.sweep.solve import run_sweep

from .conftest import command_in_process

REPO = Path(__file__).resolve().parents[2]
#: EI = 0.02 N m^2, chamber offset a = 11.3 mm, L = 0.108 m, no gravity, moment actuation.
BEND = 0.02
OFFSET = 0.0113
LENGTH = 0.108
ARC_ROBOT = {
    "robot": {
        "stiffness": {"bending": BEND, "axial": 300.0, "shear": 40.0, "torsion": 0.01},
        "actuators": [{"name": "F1", "module": 1, "chamber": 1, "unit": "N"}],
        "markers": [{"name": "side", "s": LENGTH / 2, "offset": [0.01, 0.0, 0.0]},
                    {"name": "end", "s": LENGTH}],
    }
}


def _arc(kappa: float, s: float) -> np.ndarray:
    """The centreline of a rod along -z bent toward +x at curvature kappa, at arc length s."""
    return np.array([(1.0 - math.cos(kappa * s)) / kappa, 0.0, -math.sin(kappa * s) / kappa])


def test_a_chamber_moment_alone_bends_the_markers_onto_a_circle():
    # M = bending_gain F a about d2 (chamber 1 on -x): a circle of curvature F a / EI, the
    # section frame turned by kappa s; d1 = (cos, 0, sin) of that angle in the x-z plane
    config = parse_config(ARC_ROBOT)
    force = 5.0
    kappa = force * OFFSET / BEND
    found = predict_rows(config, Rows(np.array([[0.0, force]]), ["F1"], [["5"]]))
    side = _arc(kappa, LENGTH / 2) + 0.01 * np.array(
        [math.cos(kappa * LENGTH / 2), 0.0, math.sin(kappa * LENGTH / 2)])
    # RK4 on the rotation of a constant curvature: (kappa h)^5 / 120 a step, 1e-11 m here
    assert found.positions[0, 0] == pytest.approx(side, abs=1e-9)
    assert found.positions[0, 1] == pytest.approx(_arc(kappa, LENGTH), abs=1e-9)
    assert found.converged[0] and found.stable[0]


def test_rows_of_the_study_grid_give_the_sweeps_tips():
    # the same loading protocol (chamber first, then Fe), other steps along it: the same state
    config = parse_config({"robot": {"actuators": [
        {"name": "Fc", "module": 1, "chamber": 1, "unit": "N"}]}})
    grid = run_sweep(config, show_progress=False)
    cases = [(0.0, 0.0), (3.0, 5.0), (6.0, 10.0), (1.5, 8.5)]
    found = predict_rows(config, Rows(np.array(cases), ["Fe", "Fc"], [[""] * 2] * 4))
    for k, (fe, fc) in enumerate(cases):
        tip = grid.sel(Fe=fe, Fc=fc)
        rest = np.array([0.0, 0.0, -LENGTH])
        swept = rest + np.array([tip.ux.item(), tip.uy.item(), tip.uz.item()])
        # both converged to the solver's tolerance, 1e-12 m on this robot's tips
        assert found.positions[k, 0] == pytest.approx(swept, abs=1e-10)


def _predicted(tmp_path, rows: str, unit: str, name: str = "p") -> list[dict[str, str]]:
    config = tmp_path / f"{name}.toml"
    config.write_text(
        f'[[robot.actuators]]\nname = "p"\nmodule = 1\nchamber = 1\nunit = "{unit}"\n'
        '[[robot.actuators]]\nname = "q"\nmodule = 1\nchamber = 2\nunit = "N"\n')
    data = tmp_path / f"{name}.csv"
    data.write_text(rows)
    out = tmp_path / f"out-{name}"
    assert main(["predict", str(config), str(data), "--out", str(out)]) == 0
    with (out / "predictions.csv").open() as handle:
        return list(csv.DictReader(handle))


def test_one_pressure_in_mbar_kpa_and_pa_is_one_prediction(tmp_path):
    tips = {}
    for unit, scale in (("mbar", 1.0), ("kPa", 0.1), ("Pa", 100.0)):
        rows = "".join(f"{p * scale:g},{q},{fe}\n" for p, q, fe in [(400, 0, 0), (250, 2, 3)])
        table = _predicted(tmp_path, "p,q,Fe\n" + rows, unit, name=unit)
        tips[unit] = [[float(r[f"tip_{a}"]) for a in "xyz"] for r in table]
    assert tips["mbar"] == tips["kPa"] == tips["Pa"]
    assert tips["mbar"][0][0] > 0.0  # chamber 1 (on -x) bends the robot toward +x


def test_a_rows_prediction_does_not_depend_on_the_others_or_their_order(tmp_path):
    rows = [(400, 0, 0), (0, 3, 2), (250, 2, 3), (100, 0, 6)]
    forward = _predicted(tmp_path, "p,q,Fe\n" + "".join(f"{p},{q},{f}\n" for p, q, f in rows),
                         "mbar", name="forward")
    backward = _predicted(tmp_path, "p,q,Fe\n" + "".join(f"{p},{q},{f}\n" for p, q, f in
                                                           rows[::-1]), "mbar", name="backward")
    assert forward == backward[::-1]


def test_labels_are_kept_and_a_measured_column_stays_beside_its_prediction(tmp_path):
    table = _predicted(tmp_path, "hold,p,q,tip_x\na,0,0,0.001\nb,300,0,0.02\n", "mbar")
    assert [r["hold"] for r in table] == ["a", "b"]
    assert [r["tip_x_measured"] for r in table] == ["0.001", "0.02"]
    assert float(table[0]["tip_z"]) == -LENGTH and table[0]["stable"] == "1"


@pytest.mark.parametrize(
    ("rows", "said"),
    [
        ("p,Fe\n100,0\n", "DATA = '{data}': a column for every actuator; missing: q"),
        ("p,q\n100,nan\n", "DATA bad.csv line 2, column q = 'nan': a finite number"),
        ("p,q,Fe\n100,0,-1\n", "DATA bad.csv line 2, column Fe = '-1': a tip load >= 0 in N"),
        ("p,q\n", "DATA = '{data}': a CSV with at least one data row"),
    ],
    ids=["missing-column", "nan", "negative-load", "no-rows"],
)
def test_bad_data_is_one_line_and_writes_nothing(tmp_path, capsys, rows, said):
    config = tmp_path / "arm.toml"
    config.write_text(
        '[[robot.actuators]]\nname = "p"\nmodule = 1\nchamber = 1\nunit = "mbar"\n'
        '[[robot.actuators]]\nname = "q"\nmodule = 1\nchamber = 2\nunit = "N"\n')
    data = tmp_path / "bad.csv"
    data.write_text(rows)
    out = tmp_path / "out"
    code, stderr = command_in_process(capsys, "predict", str(config), str(data), "--out",
                                      str(out))
    assert code == 2 and stderr.count("\n") == 1
    assert said.format(data=data) in stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("robot", "said"),
    [
        ('[[robot.markers]]\nname = "far"\ns = 0.2\n',
         "robot.markers.0.s = 0.2: an arc length within the robot, 0..0.108 m"),
        ('[[robot.actuators]]\nname = "p"\nmodule = 2\nchamber = 1\nunit = "mbar"\n',
         "robot.actuators.0.module = 2: a module 1..1"),
        ('[[robot.actuators]]\nname = "p"\nmodule = 1\nchamber = 4\nunit = "mbar"\n',
         "robot.actuators.0.chamber = 4: a chamber 1..3 of module 1"),
        ('[[robot.actuators]]\nname = "p"\nmodule = 1\nchamber = 1\nunit = "atm"\n',
         "robot.actuators.0.unit = 'atm'"),
    ],
    ids=["marker-beyond-the-tip", "no-such-module", "no-such-chamber", "unknown-unit"],
)
def test_a_bad_actuator_or_marker_is_one_line(tmp_path, capsys, robot, said):
    config = tmp_path / "arm.toml"
    config.write_text(robot)
    data = tmp_path / "rows.csv"
    data.write_text("p\n1\n")
    code, stderr = command_in_process(capsys, "predict", str(config), str(data), "--out",
                                      str(tmp_path / "out"))
    assert code == 2 and stderr.count("\n") == 1, stderr
    assert said in stderr


@pytest.mark.parametrize("command", [["sweep"], ["run"], ["simulate", "--Fe", "1", "--Fc", "1"],
                                     ["inverse", "--Fe", "1", "--x", "0.01"]],
                         ids=lambda c: c[0])
def test_a_command_that_would_ignore_the_actuators_refuses_them(tmp_path, capsys, command):
    # the sweep's chamber axes drive the same chamber of every actuated module: a config's
    # actuators would be dropped without a word
    out = ["--out", str(tmp_path / "out")] if command[0] != "inverse" else []
    code, stderr = command_in_process(capsys, command[0],
                                      str(REPO / "examples" / "two_segment_arm.toml"),
                                      *command[1:], *out)
    assert code == 2 and stderr.count("\n") == 1, stderr
    assert "robot.actuators = ['p1', 'p2', 'p4']: none for `softreach" in stderr
    assert not (tmp_path / "out").exists()


def test_the_shipped_arm_example_predicts_every_row(tmp_path):
    out = tmp_path / "arm"
    assert main(["predict", str(REPO / "examples" / "two_segment_arm.toml"),
                 str(REPO / "examples" / "two_segment_arm.csv"), "--out", str(out)]) == 0
    with (out / "predictions.csv").open() as handle:
        table = list(csv.DictReader(handle))
    assert [r["hold"] for r in table] == ["rest", "first", "both", "all"]
    assert all(r["converged"] == "1" and r["stable"] == "1" for r in table)
    # at rest, hanging: the joint marker on the axis below the clamp, stretched by its weight
    assert float(table[0]["mid_x"]) == 0.0 and float(table[0]["mid_z"]) < -0.1


def _tip(config_data: dict, row: list[float]) -> np.ndarray:
    found = predict_rows(parse_config(config_data), Rows(np.array([row]), [], [[]]))
    return found.positions[0, -1]


def test_chamber_1_placed_at_0_degrees_bends_the_robot_the_other_way():
    # the default layout puts chamber 1 on -d1 (180 degrees): at 0 degrees the arc mirrors
    placed = {"robot": {**ARC_ROBOT["robot"],
                        "chambers": {"angles": [0.0, 120.0, 240.0]}}}
    default, mirrored = _tip(ARC_ROBOT, [0.0, 5.0]), _tip(placed, [0.0, 5.0])
    assert mirrored == pytest.approx(default * np.array([-1.0, 1.0, 1.0]), abs=1e-12)


def test_a_chamber_given_by_area_turns_pressure_into_force_with_that_area():
    area = 2.0e-4  # m^2
    by_area = {"robot": {**ARC_ROBOT["robot"], "chambers": {"area": area},
                         "actuators": [{"name": "p", "module": 1, "chamber": 1, "unit": "kPa"}]}}
    assert _tip(by_area, [0.0, 25e3]) == pytest.approx(_tip(ARC_ROBOT, [0.0, 25e3 * area]),
                                                       abs=1e-15)


def test_a_modules_own_bending_gain_scales_its_chamber_moment():
    two = [{"length": 0.05, "elements": 10}, {"length": 0.05, "elements": 10}]
    arm = {"robot": {"stiffness": ARC_ROBOT["robot"]["stiffness"], "modules": two,
                     "actuators": [{"name": "F", "module": 2, "chamber": 1, "unit": "N"}]}}
    doubled = {"robot": {**arm["robot"], "modules": [two[0], {**two[1], "bending_gain": 2.0}]}}
    assert _tip(doubled, [0.0, 3.0]) == pytest.approx(_tip(arm, [0.0, 6.0]), abs=1e-15)


@pytest.mark.parametrize(
    ("chambers", "said"),
    [({"angles": [0.0, 90.0]}, "robot.chambers.angles = [0.0, 90.0]: 3 distinct angles"),
     ({"angles": [0.0, 360.0, 90.0]}, "3 distinct angles in degrees"),
     ({"area": 1e-4, "angles": None}, "robot.stiffness = None: effective values beside")],
    ids=["too-few", "the-same-twice", "no-stiffness"],
)
def test_chambers_by_angle_or_area_are_checked(chambers, said):
    from pipelines.errors import UserError

    with pytest.raises(UserError, match=re.escape(said)):
        from pipelines.model import build_rod

        build_rod(parse_config({"robot": {"chambers": chambers}}))


def test_the_fem_check_refuses_chambers_it_cannot_build():
    from pipelines.errors import UserError
    from pipelines.validate.module import check_supported

    config = parse_config({"robot": {**ARC_ROBOT["robot"], "chambers": {"area": 1e-4},
                                     "actuators": None, "markers": None}})
    with pytest.raises(UserError, match=r"robot.chambers.area = 0.0001: none for validate"):
        check_supported(config)


def _tendon_robot(modules: list[dict], tendon: dict) -> dict:
    return {"robot": {"stiffness": ARC_ROBOT["robot"]["stiffness"], "modules": modules,
                      "actuators": [{"name": "T", "kind": "tendon", "unit": "N", **tendon}]}}


def test_a_tendon_along_the_axis_bends_the_robot_toward_itself_on_a_circle():
    # a tendon at r on +d1 anchored at the tip: the internal moment T r everywhere, no force
    # at the tip; with the moment law the arc of curvature T r / EI, toward +x (d1)
    robot = _tendon_robot([{"length": LENGTH, "elements": 50}],
                          {"module": 1, "angle": 0.0, "offset": [0.01]})
    kappa = 5.0 * 0.01 / BEND
    assert _tip(robot, [0.0, 5.0]) == pytest.approx(_arc(kappa, LENGTH), abs=1e-9)


def test_a_converging_tendon_bends_each_module_by_its_own_offset_and_stops_at_its_anchor():
    # offset 12 mm at the clamp, 4 mm at the end of module 2 (of 3): module k's curvature is
    # T r(s_k) / EI at its middle s_k; module 3 is carried straight
    lengths = (0.04, 0.04, 0.03)
    modules = [{"length": length, "elements": 40} for length in lengths]
    robot = _tendon_robot(modules, {"module": 2, "angle": 0.0, "offset": [0.012, 0.004]})
    tension, anchor = 4.0, lengths[0] + lengths[1]
    angle, point = 0.0, np.zeros(3)
    for k, length in enumerate(lengths):
        middle = sum(lengths[:k]) + length / 2
        kappa = tension * (0.012 - 0.008 * middle / anchor) / BEND if k < 2 else 0.0
        turn = angle + kappa * length
        if kappa:
            point = point + np.array([math.cos(angle) - math.cos(turn), 0.0,
                                      -(math.sin(turn) - math.sin(angle))]) / kappa
        else:
            point = point + length * np.array([math.sin(angle), 0.0, -math.cos(angle)])
        angle = turn
    assert _tip(robot, [0.0, tension]) == pytest.approx(point, abs=1e-9)


@pytest.mark.parametrize(
    "tendon",
    [{"module": 1, "angle": 0.0, "offset": [0.01], "chamber": 1},
     {"module": 1, "offset": [0.01]},
     {"module": 1, "angle": 0.0, "offset": [0.01, 0.005, 0.001]}],
    ids=["with-a-chamber", "no-angle", "three-offsets"],
)
def test_a_tendon_without_its_routing_is_refused(tendon):
    from pipelines.errors import UserError

    with pytest.raises(UserError, match="a tendon with angle"):
        parse_config(_tendon_robot([{"length": LENGTH, "elements": 10}], tendon))


def test_a_row_where_the_rows_order_reaches_another_stable_state_is_flagged(tmp_path, capsys):
    # a column of two chambers on d1 (EI about d2 2/3 of the other: it buckles in the x-z
    # plane) hanging from its clamp, pushed up at its tip by 0.6 N, twice its Euler load
    # pi^2 EI / (4 L^2) = 0.305 N: it stands buckled to +x or to -x. Chamber 1 (on +d1) at
    # 20 kPa tips it to -x; lowering the pressure to 0 and below, a robot driven through the
    # rows stays there, while each row from the unloaded robot stands it the other way: those
    # rows have two stable states
    data = tmp_path / "column.csv"
    data.write_text("Fe,p\n0.6,20\n0.6,0\n0.6,-5\n0.2,0\n")
    config = tmp_path / "column.toml"
    config.write_text("""[robot]
[[robot.modules]]
length = 0.2
elements = 30
shape = {outer_radius = 0.01, chambers = "round", count = 2, chamber_radius = 0.004, \
chamber_offset = 0.005, angles = [0.0, 180.0]}
[robot.material]
youngs_modulus = 1e6
poisson_ratio = 0.45
density = 1000.0
[[robot.actuators]]
name = "p"
module = 1
chamber = 1
unit = "kPa"
[load]
direction = [0.0, 0.0, 1.0]
""")
    code, stderr = command_in_process(capsys, "predict", str(config), str(data), "--out",
                                      str(tmp_path / "out"))
    assert code == 0 and "at 2 rows the robot is multistable" in stderr
    with (tmp_path / "out" / "predictions.csv").open() as handle:
        table = list(csv.DictReader(handle))
    # below the Euler load (0.2 N) the straight column is the only state
    assert [r["other_branch"] for r in table] == ["0", "1", "1", "0"]
    assert float(table[0]["tip_x"]) < -0.1 and float(table[1]["tip_x"]) > 0.1
    assert all(r["stable"] == "1" for r in table)
