"""The model-form discrepancy process (pipelines.validate.discrepancy) on a known field.

A validation made by hand: the "FEM" is the rod plus a smooth field d(Fe, Fc) written here,
at a stride map of the sweep's grid; the process must give back d where it has no point, to
within its own band, and its leave-one-out band must hold the points.
"""

import json

import numpy as np
import pytest
import xarray as xr

from pipelines.validate.discrepancy import Z95, with_discrepancy

FE, FC = np.arange(0.0, 6.5, 0.5), np.arange(0.0, 10.5, 0.5)


def _field(fe, fc):
    """A discrepancy like the rod's against the FEM: growing with the pressure, m."""
    return 1e-3 * (fc / 10.0) ** 2 * (1.0 + 0.3 * fe / 6.0), -4e-4 * (fc / 10.0) * (fe / 6.0)


def _validation(points):
    e, c = np.meshgrid(FE, FC, indexing="ij")
    workspace = xr.Dataset({"ux": (("Fe", "Fc"), 2e-3 * c), "uz": (("Fe", "Fc"), -1e-3 * e)},
                           coords={"Fe": FE, "Fc": FC})
    fe, fc = points[:, 0], points[:, 1]
    dx, dz = _field(fe, fc)
    rod_ux, rod_uz = 2e-3 * fc, -1e-3 * fe
    dataset = xr.Dataset({
        "Fe": ("point", fe), "Fc": ("point", fc), "rod_ux": ("point", rod_ux),
        "rod_uz": ("point", rod_uz), "fem_ux": ("point", rod_ux + dx),
        "fem_uz": ("point", rod_uz + dz), "converged": ("point", np.ones(len(fe), np.int8)),
        "load_fraction": ("point", np.ones(len(fe)))})
    return dataset, workspace


def _stride(i, j):
    fe, fc = FE[::i], FC[::j]
    return np.array([[a, b] for a in fe for b in fc])


def test_the_process_gives_back_a_smooth_discrepancy_within_its_band():
    dataset, workspace = _validation(_stride(4, 5))  # 4 x 5 = 20 points, as the FEM map
    out = with_discrepancy(dataset, workspace)
    e, c = np.meshgrid(FE, FC, indexing="ij")
    for name, truth in zip(("ux", "uz"), _field(e, c), strict=True):
        error = np.abs(out[f"discrepancy_{name}"].values - truth)
        # a 95 % band holds a smooth field at (nearly) every grid node; a good fit is far
        # inside it: the error is below a tenth of the field's size everywhere
        assert np.mean(error <= Z95 * out[f"discrepancy_{name}_sd"].values) >= 0.95
        assert error.max() < 0.1 * np.abs(truth).max()
        corrected = out[f"corrected_{name}"].values - workspace[name].values
        assert corrected == pytest.approx(out[f"discrepancy_{name}"].values, abs=1e-17)
    summary = json.loads(out.attrs["discrepancy"])
    assert summary["loo"]["points"] == 20 and summary["loo"]["coverage"] >= 0.9


def test_too_few_points_leave_a_note_and_no_field():
    dataset, workspace = _validation(_stride(12, 20)[:4])
    out = with_discrepancy(dataset, workspace)
    assert "discrepancy_ux" not in out and "needs 5" in json.loads(out.attrs["discrepancy"])["note"]


def test_the_adaptive_choice_stops_once_the_band_is_within_its_tolerance():
    from types import SimpleNamespace

    from pipelines.validate.adaptive import AdaptiveChoice

    e, c = np.meshgrid(FE, FC, indexing="ij")
    points = np.column_stack([e.ravel(), c.ravel()])
    rods = [SimpleNamespace(displacement=np.array([2e-3 * b, 0.0, -1e-3 * a])) for a, b in points]
    solutions = [SimpleNamespace(converged=False, load_fraction=0.0, dofs=0, reason="",
                                 tip_displacement=np.full(3, np.nan)) for _ in points]
    corners = np.array([[0.0, 0.0], [6.0, 0.0], [0.0, 10.0], [6.0, 10.0], [3.0, 5.0]])
    tolerance = 1e-3 * 0.108 * 0.5  # m: half of a tenth of a per cent of L (the field is 1 mm)
    choice = AdaptiveChoice(points, rods, first=corners, max_points=40, tolerance=tolerance)
    for k in choice(solutions):  # the "FEM": the rod plus the known field
        dx, dz = _field(*points[k])
        solutions[k] = SimpleNamespace(converged=True, load_fraction=1.0, dofs=1, reason="",
                                       tip_displacement=rods[k].displacement + [dx, 0.0, dz])
    # first the corners and the centre (grid indices, Fe outer: 13 x 21)
    assert sorted(choice.order[:5]) == [0, 20, 6 * 21 + 10, 12 * 21, 12 * 21 + 20]
    assert choice.stopped == "band within the tolerance"
    assert choice.history[-1] <= tolerance < choice.history[0]
    assert len(set(choice.order)) == len(choice.order) < 40
