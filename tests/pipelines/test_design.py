"""``softreach design``: a module's config keys optimised for a result under limits, with the
exact sensitivities of the rod's equilibrium (pipelines.design)."""

import json
import tomllib

import numpy as np
import pytest

from pipelines.cli import main
from pipelines.config import parse_config
from pipelines.design.optimise import search
from pipelines.design.spec import parse_limit, parse_result

EXAMPLE = ["--maximize", "ux@Fe=3,Fc=10", "--subject-to", "ux@Fe=1,Fc=0,load.angle=90 <= 0.02",
           "--vary", "robot.length=0.06:0.20,robot.chambers.offset=0.009:0.014"]


@pytest.fixture(scope="module")
def example(tmp_path_factory):
    out = tmp_path_factory.mktemp("design") / "out"
    assert main(["design", *EXAMPLE, "--out", str(out)]) == 0
    return out


def exact_and_differences(config, keys, x, text, relative):
    """The exact gradient of the result ``text`` at the design ``x`` of ``keys``, and its
    central differences of whole evaluations at a step of ``relative`` of each key."""
    from pipelines.design.evaluate import evaluate

    result = parse_result(text, "--maximize")
    exact = evaluate(config, keys, x, result)
    assert exact.converged and exact.value > 0
    columns = []
    for h, step in zip(relative * x, np.diag(relative * x), strict=True):
        up, down = (evaluate(config, keys, x + s * step, result, gradient=False).value
                    for s in (1, -1))
        columns.append((up - down) / (2 * h))
    return exact.gradient, np.array(columns)


def test_the_reach_limited_by_a_sideways_push_is_optimal_at_the_beam_theory_length():
    # the reach under a chamber force grows with the length (pure bending, kappa L < pi); a
    # small sideways tip force f deflects the cantilever by f L^3 / (3 EI) + f L / kGA (the
    # Timoshenko closed form: the design's model is the config's shooting solver, the
    # continuum rod to (h/L)^4; the large-deflection correction is (delta / L)^2 ~ 3e-5
    # here): with the limit that deflection at L = 0.15 m the optimum is that length, to that
    # correction (the discrete rod's 1 + 1/(2 n^2), 1.25e-3 at 20 elements, would show)
    ei, kga, n, f, length = 0.015, 40.0, 20, 0.01, 0.15
    limit = f * length**3 / (3 * ei) + f * length / kga
    config = parse_config({"robot": {"elements": n, "stiffness": {
        "bending": ei, "axial": 200.0, "shear": kga, "torsion": 0.01}}})
    found = search(config, ["robot.length"], np.array([[0.06, 0.2]]),
                   parse_result("ux@Fc=5", "--maximize"), maximize=True,
                   limits=[parse_limit(f"ux@Fe={f},load.angle=90 <= {limit!r}")])
    assert found.values[0] == pytest.approx(length, rel=1e-4)


def test_the_example_meets_its_limit_and_its_sensitivities_are_exact(example):
    found = json.loads((example / "design.json").read_text())
    limit = found["constraints"][0]
    assert limit["met"] and limit["value"] <= 0.02 * (1 + 1e-6)
    assert limit["value"] == pytest.approx(0.02, rel=1e-6), "the limit is active"
    # the 15 x 21 grid found 19.90 mm; benchmarks/design_grid.py: a 57 x 41 grid of
    # the same model's best feasible point, 20.49 mm
    assert found["objective"]["value"] > 0.0199
    assert found["gradient_check"]["max_relative_error"] < 1e-6
    assert found["stable"] and all(s["stable"] for s in found["starts"] if s["feasible"])


def test_design_toml_is_the_config_with_the_optimum_laid_over(example):
    found = json.loads((example / "design.json").read_text())
    config = parse_config(tomllib.loads((example / "design.toml").read_text()))
    assert config.robot.length == found["optimum"]["robot.length"]
    assert config.robot.chambers.offset == found["optimum"]["robot.chambers.offset"]


@pytest.mark.parametrize("change, key", [
    (["--vary", "robot.lenght=0.06:0.2"], "--vary"),
    (["--vary", "robot.length=0.2:0.06"], "--vary"),
    (["--maximize", "volume@Fe=3"], "--maximize"),
    (["--subject-to", "ux@Fe=1,load.angle=90 <= -1"], "--subject-to"),
    (["--maximize", "pressure1@Fe=1"], "--maximize"),                      # no target
    (["--maximize", "pressure1@Fe=1,ux=0.02,uz=0.01"], "--maximize"),      # two targets
    (["--maximize", "pressure1@Fe=1,stability_margin=1"], "--maximize"),   # no coordinate
    (["--maximize", "pressure1@Fe=1,Fc=2,ux=0.02"], "--maximize"),         # its F is solved
    (["--subject-to", "pressure2@Fe=1 <= 1e5"], "--subject-to"),
])
def test_a_bad_specification_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, change,
                                                                     key):
    args = dict(zip(EXAMPLE[::2], EXAMPLE[1::2], strict=True))
    args.update(dict(zip(change[::2], change[1::2], strict=True)))
    out = tmp_path / "out"
    words = [w for pair in args.items() for w in pair]
    assert main(["design", *words, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]
    assert not out.exists()


def test_the_volumes_gradient_in_its_points_is_the_affine_maps_determinant_derivative():
    # the box [0, 2]^3 mapped by F -> A F encloses 8 det A, whose derivative in A is
    # 8 det(A) A^-T; through the points p_n = A g_n that is sum_n dV/dp_n g_n^T
    from pipelines.sweep.reach3d import boundary_triangles, volume_gradient

    grid = np.stack(np.meshgrid(*(np.linspace(0.0, 2.0, 4),) * 3, indexing="ij"), -1)
    grid = grid.reshape(-1, 3)
    a = np.array([[2.0, 0.5, 0.0], [0.1, 1.0, 0.3], [0.2, 0.0, 3.0]])
    grad = volume_gradient(grid @ a.T, boundary_triangles((4, 4, 4)))
    expected = 8.0 * np.linalg.det(a) * np.linalg.inv(a).T
    assert np.allclose(grad.T @ grid, expected, rtol=1e-12)


def test_the_reachable_volumes_sensitivities_are_its_central_differences():
    # a 3 x 3 x 3 chamber grid of a stretching module at 10 elements: the exact gradient
    # against central differences of whole grids (step 1e-4 of each key: truncation ~1e-8)
    config = parse_config({"robot": {"actuation": "moment+axial", "elements": 10}, "sweep": {
        "Fe": {"values": [2.0]}, **{f"Fc{k}": {"values": [0.0, 4.0, 8.0]} for k in (1, 2, 3)}}})
    keys, x = ["robot.length", "robot.material.youngs_modulus"], np.array([0.108, 4.75e5])
    exact, differences = exact_and_differences(config, keys, x, "volume@Fe=2", 1e-4)
    assert exact == pytest.approx(differences, rel=1e-6)


def test_a_pressure_of_a_chamber_the_module_lacks_is_one_line_exit_2(tmp_path, capsys):
    config = tmp_path / "two.toml"
    config.write_text("[robot]\nelements = 10\n[robot.chambers]\ncount = 2\n")
    out = tmp_path / "out"
    words = ["--minimize", "pressure3@Fe=1,ux=0.02", "--vary", "robot.length=0.08:0.14"]
    assert main(["design", str(config), *words, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--minimize" in err[0] and "pressure3" in err[0]
    assert not out.exists()


def test_the_pressure_a_small_target_needs_is_the_beam_theorys():
    # a pure moment M = F a bends the straight cantilever into an arc of angle theta = M L / EI,
    # ux = L (1 - cos theta) / theta = M L^2 / (2 EI) (1 - theta^2 / 12 + ...): the force that
    # reaches ux = u is beam theory's 2 EI u / (a L^2) times 1 + s^2 / 3 + O(s^4), s = u / L,
    # and so is the pressure, P = F / A. Its derivative in L: d/dL [L^-2 (1 + u^2 / (3 L^2))]
    # is -2 P / L times 1 + s^2 / 3 + O(s^4). The next term of the series is O(s^2) = 1e-4 of
    # that correction (allowed: ten times); the design's model, the config's shooting solver,
    # is the continuum arc to (theta / 20)^4; the root's tolerance (1e-12 of F_max = 10 N)
    # is 4e-11 of F here, 1e-6 of the correction. Measured: 0.9e-4 and 1.4e-4.
    from pipelines.design.evaluate import evaluate

    ei, length, u, n = 0.015, 0.1, 0.001, 10
    config = parse_config({"robot": {"length": length, "elements": n, "actuation": "moment",
                                     "stiffness": {"bending": ei, "axial": 200.0,
                                                   "shear": 40.0, "torsion": 0.01}}})
    a, area = config.robot.chambers.offset, np.pi * config.robot.chambers.inner_radius**2
    found = evaluate(config, ["robot.length"], np.array([length]),
                     parse_result(f"pressure1@Fe=0,ux={u}", "--minimize"))
    assert found.converged and found.stable
    beam, s2 = 2 * ei * u / (a * length**2 * area), (u / length) ** 2
    assert found.value / beam - 1 == pytest.approx(s2 / 3, rel=10 * s2)
    assert found.gradient[0] / (-2 * found.value / length) - 1 == pytest.approx(
        s2 / 3, rel=10 * s2)


@pytest.mark.parametrize("result", ["pressure1@Fe=1,ux=0.02",
                                    "pressure2@Fe=0.5,z=-0.105,load.angle=30"])
def test_a_pressures_sensitivities_are_its_central_differences(result):
    # the length, the bore (it changes the area P = F / A as well as EI) and the offset:
    # the exact gradient against central differences of whole root solves at a step h of
    # 1e-5 of each key, whose error is the truncation (h / p)^2 = 1e-10 times the result's
    # nonlinearity (~2 for ux; for z, a target 5 mm above the straight tip, P ~ (L - 0.105)^0.5
    # makes it (L / (L - 0.105))^2 / 8 ~ 60: below 100) and the root's tolerance over the
    # step, ROOT_XTOL F_max / (A h) in Pa per unit of the key
    from pipelines.design.pressure import ROOT_XTOL

    config = parse_config({"robot": {"elements": 10}})
    keys = ["robot.length", "robot.chambers.inner_radius", "robot.chambers.offset"]
    x = np.array([0.11, 0.004, 0.0113])
    exact, differences = exact_and_differences(config, keys, x, result, 1e-5)
    h = 1e-5 * x
    root = ROOT_XTOL * 10.0 / (np.pi * (x[1] - h) ** 2 * h)   # F_max: the Fc of [sweep]
    assert np.all(np.abs(differences - exact) <= 1e-10 * 100 * np.abs(exact) + root)


def test_the_least_pressure_for_a_reach_is_at_the_longest_module(tmp_path):
    # a longer module bends further at a chamber force (ux ~ F a L^2 / (2 EI)), so the
    # pressure that puts ux at 2 cm falls with the length: the optimum is the upper bound,
    # and the model's own pressure drive (1 Pa on the bore, pipelines.model.load_family) at
    # the found pressure puts ux there to the root's tolerance (dux/dF 1e-11 N, < 1e-12 m),
    # by the config's solver, as softreach run solves design.toml
    from pipelines.model import build_rod, load_family, solver_settings
    from rodsim import solve_path

    config = tmp_path / "small.toml"
    config.write_text("[robot]\nelements = 20\n")
    out = tmp_path / "out"
    assert main(["design", str(config), "--minimize", "pressure1@Fe=1,ux=0.02", "--vary",
                 "robot.length=0.08:0.14", "--out", str(out)]) == 0
    found = json.loads((out / "design.json").read_text())
    objective = found["objective"]
    assert found["optimum"]["robot.length"] == pytest.approx(0.14, rel=1e-9)
    assert objective["units"] == "Pa" and objective["sensitivities"]["robot.length"] < 0
    assert objective["value"] < objective["start_value"]
    assert found["gradient_check"]["max_relative_error"] < 1e-6 and found["stable"]
    designed = parse_config(tomllib.loads((out / "design.toml").read_text()))
    rod = build_rod(designed)
    family = load_family(designed, rod, chambers=((1, "pressure"),))
    pressure = objective["value"]
    end = solve_path(rod, family, np.array([[0.0, pressure], [1.0, pressure]]),
                     settings=solver_settings(designed))[-1]
    assert end.positions[-1][0] - rod.rest_tip[0] == pytest.approx(0.02, abs=1e-10)
