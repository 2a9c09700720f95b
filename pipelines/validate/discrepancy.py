"""The rod's model-form error as a field: a Gaussian process of the FEM's tip minus the rod's.

At the converged validation points the discrepancy ``d = FEM tip - rod tip`` (``ux`` and
``uz``, m) is fitted over the (Fe, Fc) box, scaled to the unit square, by a Gaussian process
(scikit-learn): a constant times a squared-exponential kernel with a length scale per input,
plus white noise (the FEM's own scatter: mesh, tolerance), hyperparameters by maximum
likelihood, the outputs standardised. Its predictive mean and standard deviation on the
sweep's grid give the FEM-corrected workspace, ``rod + d`` with the 95 % band ``+- 1.96 sd``.
The band is checked by leave-one-out over the points (each point predicted by the process of
the others, its kernel held at the full fit's): the share of points inside their band.
"""

from __future__ import annotations

import json
import warnings
from typing import Any

import numpy as np
import xarray as xr

__all__ = ["MIN_POINTS", "OUTPUTS", "Z95", "fit_discrepancy", "with_discrepancy"]

#: The tip displacements modelled (the half model's y is zero).
OUTPUTS = ("ux", "uz")
#: Points needed to fit the process (its 4 hyperparameters).
MIN_POINTS = 5
#: The 95 % two-sided normal quantile.
Z95 = 1.959963984540054


def _process():
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

    kernel = (ConstantKernel(1.0, (1e-3, 1e3))
              * RBF(length_scale=[0.5, 0.5], length_scale_bounds=(0.05, 20.0))
              + WhiteKernel(1e-4, (1e-10, 1e-1)))
    return GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=4,
                                    random_state=0)


def fit_discrepancy(inputs: np.ndarray, values: np.ndarray):
    """The fitted process of ``values`` (n,) [m] at ``inputs`` (n, 2) in the unit square."""
    with warnings.catch_warnings():  # a bound reached is reported by the kernel, not fatal
        warnings.simplefilter("ignore")
        return _process().fit(inputs, values)


def leave_one_out(model, inputs: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each point's predictive mean and sd [m] from the process of the others (the kernel of
    ``model``, not refitted)."""
    from sklearn.gaussian_process import GaussianProcessRegressor

    means, sds = np.empty(len(values)), np.empty(len(values))
    for k in range(len(values)):
        keep = np.arange(len(values)) != k
        alone = GaussianProcessRegressor(model.kernel_, normalize_y=True, optimizer=None)
        alone.fit(inputs[keep], values[keep])
        mean, sd = alone.predict(inputs[k:k + 1], return_std=True)
        means[k], sds[k] = mean[0], sd[0]
    return means, sds


def with_discrepancy(dataset: xr.Dataset, workspace: xr.Dataset) -> xr.Dataset:
    """``validation.nc``'s content with the discrepancy process (docs/CONTRACTS.md): on the
    grid (dims ``grid_Fe``, ``grid_Fc``) ``discrepancy_<u>`` and ``_sd``, the corrected
    workspace ``corrected_<u>`` with ``_low``/``_high``; per point the leave-one-out
    ``discrepancy_loo_<u>`` and ``_sd``; attr ``discrepancy`` (JSON). Unchanged but for a note
    with fewer than :data:`MIN_POINTS` converged points."""
    ok = (dataset["converged"].values == 1) & (dataset["load_fraction"].values == 1.0)
    if ok.sum() < MIN_POINTS:
        return dataset.assign_attrs(discrepancy=json.dumps(
            {"method": None, "note": f"{int(ok.sum())} converged points: the discrepancy "
             f"process needs {MIN_POINTS}"}))
    fe_grid, fc_grid = workspace["Fe"].values, workspace["Fc"].values
    low = np.array([fe_grid.min(), fc_grid.min()])
    span = np.array([np.ptp(fe_grid), np.ptp(fc_grid)])
    span[span == 0] = 1.0

    def scaled(fe, fc):
        return (np.column_stack([fe, fc]) - low) / span

    inputs = scaled(dataset["Fe"].values[ok], dataset["Fc"].values[ok])
    grid_e, grid_c = np.meshgrid(fe_grid, fc_grid, indexing="ij")
    everywhere = scaled(grid_e.ravel(), grid_c.ravel())
    out = dataset.assign_coords(grid_Fe=("grid_Fe", fe_grid, {"units": "N", "long_name":
                                         "Fe of the sweep's grid"}),
                                grid_Fc=("grid_Fc", fc_grid, {"units": "N", "long_name":
                                         "Fc of the sweep's grid"}))
    inside, kernels = [], {}
    dims = ("grid_Fe", "grid_Fc")
    for name in OUTPUTS:
        values = dataset[f"fem_{name}"].values[ok] - dataset[f"rod_{name}"].values[ok]
        model = fit_discrepancy(inputs, values)
        kernels[name] = str(model.kernel_)
        mean, sd = (a.reshape(grid_e.shape) for a in model.predict(everywhere, return_std=True))
        loo_mean, loo_sd = leave_one_out(model, inputs, values)
        inside.append(np.abs(values - loo_mean) <= Z95 * loo_sd)
        rod = workspace[name].transpose("Fe", "Fc").values
        unit = {"units": "m"}
        loo_full = np.full(dataset.sizes["point"], np.nan)
        loo_full[ok] = loo_mean
        loo_sd_full = np.full(dataset.sizes["point"], np.nan)
        loo_sd_full[ok] = loo_sd
        out = out.assign({
            f"discrepancy_{name}": (dims, mean, {**unit, "long_name": f"FEM minus rod {name}, "
                                    "the process's mean"}),
            f"discrepancy_{name}_sd": (dims, sd, {**unit, "long_name": f"FEM minus rod {name}, "
                                       "the process's predictive sd"}),
            f"corrected_{name}": (dims, rod + mean, {**unit, "long_name": f"FEM-corrected {name}: "
                                  "the rod's plus the discrepancy"}),
            f"corrected_{name}_low": (dims, rod + mean - Z95 * sd, {**unit, "long_name":
                                      f"lower end of the corrected {name}'s 95 % band"}),
            f"corrected_{name}_high": (dims, rod + mean + Z95 * sd, {**unit, "long_name":
                                       f"upper end of the corrected {name}'s 95 % band"}),
            f"discrepancy_loo_{name}": ("point", loo_full, {**unit, "long_name": f"FEM minus rod "
                                        f"{name} predicted without the point"}),
            f"discrepancy_loo_{name}_sd": ("point", loo_sd_full, {**unit, "long_name":
                                           "its predictive sd"}),
        })
    covered = np.concatenate(inside)
    summary: dict[str, Any] = {
        "method": "Gaussian process (scikit-learn): constant x squared-exponential kernel with "
                  "a length scale per input, plus white noise; inputs scaled to the sweep box",
        "outputs": list(OUTPUTS), "kernels": kernels,
        "loo": {"points": int(ok.sum()), "values": int(covered.size),
                "coverage": float(covered.mean()), "level": 0.95},
        "band_half_width_max": float(max(Z95 * out[f"discrepancy_{n}_sd"].values.max()
                                         for n in OUTPUTS)),
    }
    return out.assign_attrs(discrepancy=json.dumps(summary))
