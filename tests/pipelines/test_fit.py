"""Specification of the fit (pipelines.fit.workspace) on synthetic workspaces in the contract
schema."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import xarray as xr

from pipelines.errors import UserError
from pipelines.files.atomic import write_text
from pipelines.files.workspace import workspace_points
from pipelines.fit.checks import check_masks, extrapolation_mask, interpolation_mask
from pipelines.fit.files import coefficients_csv_text, fit_json_text, read_fit
from pipelines.fit.surrogate import surrogate_from_fit, term_names
from pipelines.fit.tables import STUDY_COEFFICIENTS, compare_with_study
from pipelines.fit.workspace import fit_workspace

FE = np.arange(0.0, 6.25, 0.5)  # the study's grid, N
FC = np.arange(0.0, 10.25, 0.5)
X_CUBIC = np.array(STUDY_COEFFICIENTS["x"])
Z_CUBIC = np.array(STUDY_COEFFICIENTS["z"])


def make_workspace(ux, uz, uy=None, converged=None) -> xr.Dataset:
    """A workspace.nc-schema dataset on the study's grid from functions of (Fe, Fc) [N] -> m."""
    E, C = np.meshgrid(FE, FC, indexing="ij")
    dims = ("Fe", "Fc")

    def var(values, long_name):
        return xr.Variable(dims, values, {"units": "m", "long_name": long_name})

    data = {
        "ux": var(ux(E, C), "tip displacement x"),
        "uz": var(uz(E, C), "tip displacement z"),
        "uy": var(np.zeros(E.shape) if uy is None else uy(E, C), "tip displacement y"),
        "x": var(ux(E, C), "tip x"),
        "converged": xr.Variable(
            dims, np.ones(E.shape, np.int8) if converged is None else converged
        ),
    }
    coords = {
        "Fe": ("Fe", FE, {"units": "N", "long_name": "tip load"}),
        "Fc": ("Fc", FC, {"units": "N", "long_name": "chamber force"}),
    }
    return xr.Dataset(data, coords=coords, attrs={"title": "synthetic"})


def eq14(c, E, C):
    """The study's Eq. (14), written out."""
    return (
        c[0] + c[1] * E + c[2] * C + c[3] * E**2 + c[4] * E * C + c[5] * C**2
        + c[6] * E**3 + c[7] * E**2 * C + c[8] * E * C**2 + c[9] * C**3
    )  # fmt: skip


def cubic_x(E, C):
    return eq14(X_CUBIC, E, C)


def cubic_z(E, C):
    return eq14(Z_CUBIC, E, C)


def smooth_x(E, C):
    """Smooth, not polynomial: an arc whose bending falls with the load (m)."""
    theta = 0.12 * C / (1.0 + 0.15 * E)
    return 0.11 * (1.0 - np.cos(theta)) / np.where(theta == 0, 1, theta) * (theta != 0)


def smooth_z(E, C):
    return -1e-3 * E + 2e-4 * np.sin(0.2 * C) ** 2 - 1e-5 * E**2 * C


def monomial_design(E, C, order):
    """Plain monomial design matrix (any column order: only its span matters here)."""
    return np.column_stack([E**i * C**j for i in range(order + 1) for j in range(order + 1 - i)])


def test_known_cubic_is_recovered_to_round_off():
    result = fit_workspace(make_workspace(cubic_x, cubic_z), order=3)
    for name, truth in (("ux", X_CUBIC), ("uz", Z_CUBIC)):
        out = result["outputs"][name]
        assert out["order"] == 3 and out["terms"] == term_names(3) and out["units"] == "m"
        # cond ~ 3 in the scaled basis; the monomial conversion amplifies round-off by
        # max|c_k Fe^i Fc^j| / |c_k| <~ 1e4 here: round-off stays below 1e-10 relative.
        np.testing.assert_allclose(out["coefficients"], truth, rtol=1e-10)
        assert out["rmse"] < 1e-15 and out["max_abs_error"] < 1e-15 and out["rank"] == 10
        assert out["cond"] < 10.0
        # Interpolating or extrapolating an exact cubic with a cubic is exact to round-off.
        assert out["interpolation"]["max_abs_error"] < 1e-14
        assert out["extrapolation"]["max_abs_error"] < 1e-13
    assert "uy" not in result["outputs"]
    assert result["inputs"] == ["Fe", "Fc"]
    assert result["scaling"] == {
        "Fe": {"center": 3.0, "half_range": 3.0},
        "Fc": {"center": 5.0, "half_range": 5.0},
    }


def test_auto_picks_three_on_noiseless_cubic_and_keeps_cv_table():
    result = fit_workspace(make_workspace(cubic_x, cubic_z), order="auto", max_order=6)
    for name in ("ux", "uz"):
        out = result["outputs"][name]
        assert out["order"] == 3
        assert out["cv"]["method"] == "loo" and out["cv"]["orders"] == [1, 2, 3, 4, 5, 6]
        rmse = out["cv"]["rmse"]
        assert rmse[0] > rmse[1] > 1e-6 and max(rmse[2:]) < 1e-14  # misfit, then round-off


def test_cv_table_is_brute_force_leave_one_out():
    ds = make_workspace(smooth_x, smooth_z)
    result = fit_workspace(ds, order=2, max_order=3)
    E, C = np.meshgrid(FE, FC, indexing="ij")
    E, C, y = E.ravel(), C.ravel(), smooth_x(E, C).ravel()
    cv = result["outputs"]["ux"]["cv"]
    assert cv["orders"] == [1, 2, 3]
    for order, cv_rmse in zip(cv["orders"], cv["rmse"], strict=True):
        errors = []
        for k in range(y.size):
            keep = np.arange(y.size) != k
            a = monomial_design(E[keep], C[keep], order)
            coef = np.linalg.lstsq(a, y[keep], rcond=None)[0]
            errors.append(y[k] - monomial_design(E[k : k + 1], C[k : k + 1], order) @ coef)
        assert cv_rmse == pytest.approx(float(np.sqrt(np.mean(np.square(errors)))), rel=1e-8)


def test_interpolation_and_extrapolation_errors_follow_their_definition():
    ds = make_workspace(smooth_x, smooth_z)
    result = fit_workspace(ds, order=3, holdout_fraction=0.2, extrapolation_margin=0.1, seed=0)
    E, C = np.meshgrid(FE, FC, indexing="ij")
    E, C, y = E.ravel(), C.ravel(), smooth_x(E, C).ravel()

    held = interpolation_mask(E, C, fraction=0.2, seed=0)
    np.testing.assert_array_equal(check_masks(result, E, C)[0], held)
    interior = (E > 0) & (E < 6) & (C > 0) & (C < 10)
    assert held.sum() == round(0.2 * interior.sum()) and not np.any(held & ~interior)
    coef = np.linalg.lstsq(monomial_design(E[~held], C[~held], 3), y[~held], rcond=None)[0]
    error = monomial_design(E[held], C[held], 3) @ coef - y[held]
    interpolation = result["outputs"]["ux"]["interpolation"]
    assert interpolation["held_out"] == held.sum()
    assert interpolation["points"] == np.column_stack([E[held], C[held]]).tolist()
    assert interpolation["rmse"] == pytest.approx(np.sqrt(np.mean(error**2)), rel=1e-8)
    assert interpolation["max_abs_error"] == pytest.approx(np.abs(error).max(), rel=1e-8)

    inner = extrapolation_mask(E, C, 0.1)  # Fe in [0.6, 5.4] -> 1..5 N, Fc in [1, 9] N
    np.testing.assert_array_equal(inner, (E >= 1) & (E <= 5) & (C >= 1) & (C <= 9))
    coef = np.linalg.lstsq(monomial_design(E[inner], C[inner], 3), y[inner], rcond=None)[0]
    error = monomial_design(E[~inner], C[~inner], 3) @ coef - y[~inner]
    extrapolation = result["outputs"]["ux"]["extrapolation"]
    assert extrapolation["inner_box"] == {"Fe": [1.0, 5.0], "Fc": [1.0, 9.0]}
    assert extrapolation["rmse"] == pytest.approx(np.sqrt(np.mean(error**2)), rel=1e-8)
    assert extrapolation["max_abs_error"] == pytest.approx(np.abs(error).max(), rel=1e-8)
    # The study's observation, as a number: extrapolating is worse than interpolating.
    assert extrapolation["max_abs_error"] > interpolation["max_abs_error"]


def test_non_converged_cases_are_skipped_and_counted():
    converged = np.ones((FE.size, FC.size), np.int8)
    converged[3, 5] = converged[7, 12] = 0
    ds = make_workspace(cubic_x, cubic_z, converged=converged)
    ds["ux"][3, 5] = 1.0  # garbage where the solver failed
    ds["uz"][7, 12] = np.nan
    result = fit_workspace(ds, order=3)
    assert result["cases"] == {
        "total": FE.size * FC.size,
        "used": FE.size * FC.size - 2,
        "skipped_nonconverged": 2,
        "skipped_nonfinite": 0,
    }
    np.testing.assert_allclose(result["outputs"]["ux"]["coefficients"], X_CUBIC, rtol=1e-10)


def test_uy_is_fitted_only_when_it_varies():
    result = fit_workspace(make_workspace(cubic_x, cubic_z, uy=lambda E, C: 1e-3 * E * C), order=2)
    assert sorted(result["outputs"]) == ["ux", "uy", "uz"]
    np.testing.assert_allclose(
        result["outputs"]["uy"]["coefficients"], [0, 0, 0, 0, 1e-3, 0], atol=1e-16
    )
    tiny = make_workspace(cubic_x, cubic_z, uy=lambda E, C: 1e-20 * E)
    assert "uy" not in fit_workspace(tiny, order=2)["outputs"]


def test_user_errors():
    ds = make_workspace(cubic_x, cubic_z)
    with pytest.raises(UserError, match="uz"):
        fit_workspace(ds.drop_vars("uz"))
    with pytest.raises(UserError, match="--order"):
        fit_workspace(ds, order="cubic")
    with pytest.raises(UserError, match="--order"):
        fit_workspace(ds.isel(Fe=slice(0, 2), Fc=slice(0, 4)), order=3)  # 8 points, 10 terms
    with pytest.raises(UserError, match="rank"):
        fit_workspace(ds.isel(Fe=slice(0, 3)), order=3)  # 3 loads cannot fix an Fe^3 term
    with pytest.raises(UserError, match="--max-order"):
        fit_workspace(ds, max_order=0)
    assert fit_workspace(ds, order="3")["outputs"]["ux"]["order"] == 3
    stacked = xr.concat([ds, ds], dim="length")  # another swept quantity, not selected
    with pytest.raises(UserError, match="dims"):
        fit_workspace(stacked)


def test_measured_data_with_only_the_required_variables(tmp_path):
    ds = make_workspace(cubic_x, cubic_z)[["ux", "uz"]]
    path = tmp_path / "measured.nc"
    ds.to_netcdf(path)
    result = fit_workspace(path, order=3)
    assert result["source"] == str(path)
    np.testing.assert_allclose(result["outputs"]["uz"]["coefficients"], Z_CUBIC, rtol=1e-10)
    with pytest.raises(UserError, match="workspace"):
        fit_workspace(tmp_path / "missing.nc")


def test_the_fit_files_round_trip_and_lay_out_tables(tmp_path):
    result = fit_workspace(make_workspace(cubic_x, cubic_z), order="auto", max_order=4)
    json_path = write_text(tmp_path / "run" / "fit.json", fit_json_text(result))
    csv_path = write_text(tmp_path / "run" / "coefficients.csv", coefficients_csv_text(result))
    assert json.loads(json_path.read_text()) == result
    assert read_fit(json_path) == result
    rows = list(csv.reader(csv_path.open()))
    assert rows[0] == ["coefficient", "term", "units", "ux", "uz"]
    assert [r[0] for r in rows[1:]] == [f"c{k}" for k in range(10)]
    assert rows[3][1:3] == ["Fc", "m/N"] and rows[10][1:3] == ["Fc^3", "m/N^3"]
    np.testing.assert_allclose([float(r[3]) for r in rows[1:]], X_CUBIC, rtol=1e-10)
    assert not list((tmp_path / "run").glob("*.part"))


def test_surrogate_from_fit_reproduces_the_data():
    result = fit_workspace(make_workspace(smooth_x, smooth_z), order=5)
    surrogate = surrogate_from_fit(json.loads(json.dumps(result)), "ux")
    E, C = np.meshgrid(FE, FC, indexing="ij")
    error = surrogate(E, C) - smooth_x(E, C)
    assert np.abs(error).max() == pytest.approx(result["outputs"]["ux"]["max_abs_error"], rel=1e-6)


def test_study_polynomial_against_data_generated_from_it():
    # Data from Table 1/2 with the tip at rest at the origin (c0 = 0): the study's own
    # polynomial is then off by exactly its c0 everywhere, 0.53 mm in x.
    ds = make_workspace(
        lambda E, C: cubic_x(E, C) - X_CUBIC[0], lambda E, C: cubic_z(E, C) - Z_CUBIC[0]
    )
    comparison = compare_with_study(ds)
    assert comparison["x"]["error_at_origin"] == pytest.approx(0.00053, rel=1e-12)
    assert comparison["x"]["rmse"] == pytest.approx(0.00053, rel=1e-9)
    assert comparison["z"]["max_abs_error"] == pytest.approx(0.0003464, rel=1e-9)
    assert workspace_points(ds).tip_x.size == FE.size * FC.size


def test_checks_that_cannot_determine_the_order_report_null():
    ds = make_workspace(smooth_x, smooth_z).isel(Fe=slice(0, None, 4))  # Fe = 0, 2, 4, 6 N
    out = fit_workspace(ds, order=3, extrapolation_margin=0.2)["outputs"]["ux"]
    # The inner box keeps Fe = 2, 4 N only: two loads cannot fix Fe^2 or Fe^3 terms.
    assert out["extrapolation"]["inner_box"]["Fe"] == [2.0, 4.0]
    assert out["extrapolation"]["rmse"] is None and out["extrapolation"]["max_abs_error"] is None
    assert out["interpolation"]["held_out"] > 0 and out["interpolation"]["rmse"] is not None


def test_read_fit_refuses_missing_and_malformed_files(tmp_path):
    with pytest.raises(UserError, match="fit.json"):
        read_fit(tmp_path / "fit.json")
    (tmp_path / "fit.json").write_text("[1, 2]")
    with pytest.raises(UserError, match="JSON object"):
        read_fit(tmp_path / "fit.json")
    (tmp_path / "fit.json").write_text('{"outputs": {"uz": {}}}')
    with pytest.raises(UserError, match="output"):
        read_fit(tmp_path / "fit.json")


def test_study_comparison_against_a_hand_computed_case():
    # One point Fe = 2 N, Fc = 4 N with the tip at x = 0.01 m and uz = 0: the errors are the
    # study's polynomials there minus the data, computed by hand from Tables 1-2.
    ds = xr.Dataset(
        {"ux": ("Fe", [0.01]), "uz": ("Fe", [0.0]), "Fc": ("Fe", [4.0])}, coords={"Fe": [2.0]}
    )
    x = 0.00053 - 0.001239 * 2 + 0.00431 * 4 + 0.0005059 * 4 - 0.0008825 * 8 - 1.349e-5 * 16
    x += -5.366e-5 * 8 + 6.66e-5 * 16 + 4.519e-6 * 32 - 5.082e-7 * 64
    z = -0.0003464 - 0.0007543 * 2 + 0.0002173 * 4 + 0.0001893 * 4 - 0.0002307 * 8
    z += 9.324e-5 * 16 - 2.785e-5 * 8 + 3.801e-5 * 16 - 1.54e-5 * 32 - 3.171e-8 * 64
    comparison = compare_with_study(ds)
    assert comparison["x"]["max_abs_error"] == pytest.approx(abs(x - 0.01), rel=1e-12)
    assert comparison["z"]["rmse"] == pytest.approx(abs(z), rel=1e-12)
    assert comparison["x"]["error_at_origin"] is None
