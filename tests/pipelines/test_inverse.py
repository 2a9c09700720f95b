"""Specification of the inverse problem (pipelines.inverse.tip_x): chamber force for a tip x at
a load."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
import xarray as xr

from pipelines.config import default_toml, parse_config
from pipelines.errors import UserError
from pipelines.fit.surrogate import PolynomialSurrogate, Scaling, fit_polynomial
from pipelines.fit.workspace import fit_workspace
from pipelines.inverse.tip_x import (
    Unreachable,
    invert_tip_x,
    invert_tip_x_batch,
    reachable_x_range,
)
from pipelines.model import chamber_pressure, rest_tip_x, rod_forward
from pipelines.sweep.solve import run_sweep

FE = np.arange(0.0, 6.25, 0.5)  # N
FC = np.arange(0.0, 10.25, 0.5)  # N
LENGTH = 0.11  # m


def arc_tip_x(Fe, Fc):
    """Synthetic smooth rod: a circular arc whose bend angle falls with the load (tip x, m)."""
    theta = 0.12 * np.asarray(Fc, dtype=float) / (1.0 + 0.15 * np.asarray(Fe, dtype=float))
    safe = np.where(theta == 0.0, 1.0, theta)
    return np.where(theta == 0.0, 0.0, LENGTH * (1.0 - np.cos(theta)) / safe)


@pytest.fixture(scope="module")
def arc_surrogate() -> PolynomialSurrogate:
    E, C = np.meshgrid(FE, FC, indexing="ij")
    return fit_polynomial(E, C, arc_tip_x(E, C), order=5).surrogate


def random_reachable_targets(forward, count: int, seed: int):
    rng = np.random.default_rng(seed)
    Fe = rng.uniform(FE[0], FE[-1], count)
    Fc = rng.uniform(0.05 * FC[-1], 0.95 * FC[-1], count)  # inside, so the surrogate reaches
    return Fe, Fc, np.array([forward(e, c) for e, c in zip(Fe, Fc, strict=True)])


def test_round_trip_on_a_smooth_forward_model(arc_surrogate):
    calls = []

    def forward(Fe, Fc):
        calls.append(Fc)
        return float(arc_tip_x(Fe, Fc))

    Fe, Fc_true, x = random_reachable_targets(forward, 20, seed=1)
    calls.clear()
    for fe, fc, target in zip(Fe, Fc_true, x, strict=True):
        result = invert_tip_x(fe, target, arc_surrogate, forward=forward, tolerance=1e-9)
        assert result.status == "ok" and result.refined
        assert abs(forward(fe, result.Fc) - target) <= 1e-9 < 1e-6  # the acceptance: 1e-6 m
        assert result.residual == pytest.approx(forward(fe, result.Fc) - target, abs=1e-15)
        assert result.Fc == pytest.approx(fc, abs=1e-6)
    # The surrogate's start is close (x error ~1e-6 m of 1e-2), so refinement is a few solves.
    assert len(calls) <= 20 * 6 + 20


def test_surrogate_estimate_without_the_rod(arc_surrogate):
    Fe, Fc_true, x = random_reachable_targets(lambda e, c: float(arc_tip_x(e, c)), 20, seed=2)
    E, C = np.meshgrid(FE, FC, indexing="ij")
    fit_error = np.abs(arc_surrogate(E, C) - arc_tip_x(E, C)).max()
    for fe, fc, target in zip(Fe, Fc_true, x, strict=True):
        result = invert_tip_x(fe, target, arc_surrogate)
        assert not result.refined and result.forward_calls == 0
        assert abs(result.residual) < 1e-14  # exact root of the surrogate
        # |dFc| <= |dx| / min slope; slope dx/dFc >= 1e-3 m/N on this workspace.
        assert abs(result.Fc - fc) <= 4 * fit_error / 1e-3


def test_unreachable_target_reports_the_range(arc_surrogate):
    E, C = np.meshgrid(FE, FC, indexing="ij")
    fit_error = np.abs(arc_surrogate(E, C) - arc_tip_x(E, C)).max()
    low, high = reachable_x_range(arc_surrogate, 3.0)  # x(Fc) rises monotonically here
    assert low == pytest.approx(0.0, abs=fit_error)
    assert high == pytest.approx(arc_tip_x(3.0, 10.0), abs=fit_error)
    with pytest.raises(Unreachable) as info:
        invert_tip_x(3.0, 0.5, arc_surrogate)
    assert info.value.x_range == (low, high) and info.value.Fc_range == (0.0, 10.0)
    assert "unreachable" in str(info.value) and f"{high:.6g}" in str(info.value)


def test_batch_marks_unreachable_targets_and_broadcasts(arc_surrogate):
    results = invert_tip_x_batch(2.0, [0.01, 0.5, 0.02], arc_surrogate, chamber_area=5e-5)
    assert [r.status for r in results] == ["ok", "unreachable", "ok"]
    assert math.isnan(results[1].Fc) and results[1].x_range[1] < 0.5
    assert results[0].pressure == pytest.approx(results[0].Fc / 5e-5, rel=1e-15)
    assert len(invert_tip_x_batch([1.0, 2.0], 0.01, arc_surrogate)) == 2


def test_non_monotone_surrogate_takes_the_lowest_force():
    # ux = 1e-2 Fc - 1e-3 Fc^2 on Fc in [0, 10] N: peak 0.025 m at Fc = 5 N.
    ux = PolynomialSurrogate.from_monomial(
        [0, 0, 1e-2, 0, 0, -1e-3], Scaling(3.0, 3.0), Scaling(5.0, 5.0)
    )
    assert reachable_x_range(ux, 1.0) == pytest.approx((0.0, 0.025), abs=1e-15)
    assert invert_tip_x(1.0, 0.016, ux).Fc == pytest.approx(2.0, rel=1e-12)  # not 8 N
    assert invert_tip_x(1.0, 0.025, ux).Fc == pytest.approx(5.0, rel=1e-6)  # at the fold


def test_the_rod_decides_reachability_near_the_edge():
    # The surrogate is 1 mm low everywhere: x_s = 4e-3 Fc - 1e-3, the rod x = 4e-3 Fc.
    biased = PolynomialSurrogate.from_monomial([-1e-3, 0, 4e-3], Scaling(3, 3), Scaling(5, 5))

    def rod(Fe, Fc):
        return 4e-3 * Fc

    # Beyond the surrogate's top (0.039 m) but within the rod's (0.04 m): solved on the rod.
    result = invert_tip_x(1.0, 0.0395, biased, forward=rod)
    assert result.status == "ok" and math.isnan(result.Fc_surrogate)
    assert result.Fc == pytest.approx(0.0395 / 4e-3, abs=1e-9 / 4e-3)
    assert result.x_range == pytest.approx((0.0, 0.04), abs=1e-15)
    # Within the surrogate's range but below the rod's (x >= 0): unreachable, rod's range.
    with pytest.raises(Unreachable) as info:
        invert_tip_x(1.0, -5e-4, biased, forward=rod)
    assert info.value.x_range == pytest.approx((0.0, 0.04), abs=1e-15)


def test_rest_offset_and_fit_json_input():
    E, C = np.meshgrid(FE, FC, indexing="ij")
    ds = xr.Dataset(
        {"ux": (("Fe", "Fc"), 4e-3 * C - 2e-4 * E * C), "uz": (("Fe", "Fc"), -1e-3 * E)},
        coords={"Fe": FE, "Fc": FC},
    )
    fit = fit_workspace(ds, order=2)
    result = invert_tip_x(2.0, 0.05 + 0.018, fit, x_rest=0.05)  # x = x_rest + ux
    assert result.Fc == pytest.approx(0.018 / (4e-3 - 4e-4), rel=1e-12)


def test_user_errors(arc_surrogate):
    with pytest.raises(UserError, match="--x"):
        invert_tip_x(3.0, float("nan"), arc_surrogate)
    with pytest.raises(UserError, match="--x"):
        invert_tip_x_batch(3.0, [0.01, np.nan], arc_surrogate)
    with pytest.raises(UserError, match="--Fe"):
        invert_tip_x(7.0, 0.01, arc_surrogate)  # outside the fitted 0..6 N
    with pytest.raises(UserError, match="chamber_area"):
        chamber_pressure(1.0, 0.0)


def test_pressure_of_a_circular_chamber():
    ri = 0.004  # m
    assert chamber_pressure(5.0, math.pi * ri**2) == pytest.approx(5.0 / (math.pi * 1.6e-5))


def small_config():
    """The default study on a coarser rod and grid (same physics; fast)."""
    data = tomllib.loads(default_toml())
    data["robot"]["elements"] = 20
    data["sweep"]["Fe"]["step"] = data["sweep"]["Fc"]["step"] = 1.0
    data["execution"] = {"workers": 1}
    return parse_config(data)


def test_round_trip_on_the_rod_solver():
    config = small_config()
    workspace = run_sweep(config, show_progress=False)
    assert workspace["converged"].all()
    fit = fit_workspace(workspace, order=4)
    forward = rod_forward(config)
    assert rest_tip_x(config) == 0.0  # hanging from the origin: x = ux

    rng = np.random.default_rng(7)
    for fe, fc in zip(rng.uniform(0, 6, 20), rng.uniform(0.5, 9.5, 20), strict=True):
        target = forward(fe, fc)
        result = invert_tip_x(fe, target, fit, forward=forward, tolerance=1e-9)
        assert result.status == "ok" and result.forward_calls <= 8
        assert abs(forward(fe, result.Fc) - target) <= 1e-6  # the acceptance
        assert abs(result.residual) <= 1e-9
        assert result.Fc == pytest.approx(fc, abs=1e-6)
    pressure = invert_tip_x(3.0, 0.01, fit, chamber_area=workspace.attrs["chamber_area"]).pressure
    assert pressure == pytest.approx(
        invert_tip_x(3.0, 0.01, fit).Fc / (np.pi * 0.004**2), rel=1e-12
    )  # p = Fc / (pi ri^2) with the default bore ri = 4 mm


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A run folder of the small config: workspace.nc (with its config) and fit.json."""
    from pipelines.stages import WORKSPACE, fit_stage, write_dataset

    config = small_config()
    run = tmp_path_factory.mktemp("run")
    write_dataset(run_sweep(config, show_progress=False), run / WORKSPACE)
    fit_stage(run / WORKSPACE, run, order=4, max_order=6)
    return config, run


def test_inverse_from_a_run_folder_uses_its_fit_and_does_not_sweep(small_run, monkeypatch, capsys):
    import pipelines.sweep.solve
    from pipelines.cli import main
    from pipelines.inverse.run_files import inverse_for_run

    config, run = small_run

    def no_sweep(*args, **kwargs):
        raise AssertionError("inverse --run must not sweep")

    monkeypatch.setattr(pipelines.sweep.solve, "run_sweep", no_sweep)
    monkeypatch.setattr("pipelines.fit.workspace.fit_workspace", no_sweep)
    forward = rod_forward(config)
    target = forward(2.5, 6.3)
    solved = inverse_for_run(run, 2.5, target)
    assert solved.result.status == "ok" and abs(solved.result.residual) <= 1e-9
    assert solved.result.Fc == pytest.approx(6.3, abs=1e-6)
    area = xr.open_dataset(run / "workspace.nc").attrs["chamber_area"]
    assert solved.result.pressure == pytest.approx(6.3 / area, rel=1e-6)
    # The surrogate's uz at the solution is the fit's uz near the rod's tip there.
    ws = xr.open_dataset(run / "workspace.nc")
    assert solved.uz_surrogate == pytest.approx(float(ws["uz"].interp(Fe=2.5, Fc=6.3)), abs=5e-4)
    assert main(["inverse", "--run", str(run), "--Fe", "2.5", "--x", repr(target)]) == 0
    out = capsys.readouterr().out
    assert float(out.split("Fc = ")[1].split()[0]) == pytest.approx(6.3, abs=1e-6)
    # the tip the rod reaches there, all three coordinates
    x, y, z = (float(v) for v in out.split("tip (")[1].split(")")[0].split(","))
    assert x == pytest.approx(target, abs=1e-9)
    assert z == pytest.approx(float(ws["z"].interp(Fe=2.5, Fc=6.3)), abs=5e-4)
    ws.close()


def test_inverse_from_a_run_folder_without_a_valid_fit_exits_2(small_run, tmp_path, capsys):
    import shutil

    from pipelines.cli import main

    _, run = small_run
    broken = tmp_path / "broken"
    broken.mkdir()
    shutil.copy(run / "workspace.nc", broken / "workspace.nc")
    assert main(["inverse", "--run", str(broken), "--Fe", "2", "--x", "0.01"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fit.json" in err[0]
    (broken / "fit.json").write_text('{"outputs": {"ux": {"coefficients": [1, 2]}}}')
    assert main(["inverse", "--run", str(broken), "--Fe", "2", "--x", "0.01"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("softreach inverse: error: fit.json")
