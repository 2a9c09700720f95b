"""The surrogates' jackknife+ intervals (pipelines.fit.conformal)."""

import numpy as np
import pytest

from pipelines.fit.conformal import box_weights, jackknife_plus
from pipelines.fit.surrogate import Scaling, fit_polynomial

GRID = [a.ravel() for a in np.meshgrid(np.linspace(0, 6, 13), np.linspace(0, 10, 21),
                                       indexing="ij")]


def _scalings(fe, fc):
    return dict(scaling_Fe=Scaling.from_values(fe), scaling_Fc=Scaling.from_values(fc))


def test_the_leave_one_out_updates_are_the_refits_without_each_case():
    # a cubic's interval from the full fit's exact updates equals the one built from 273
    # explicit refits, each without one case (the textbook jackknife+)
    fe, fc = GRID
    y = 1e-3 * fc - 2e-5 * fe**2 * fc + 3e-6 * fc**3 + 1e-4 * np.sin(fe * fc)
    scalings = _scalings(fe, fc)
    at = (np.array([0.3, 2.9, 5.7]), np.array([9.1, 4.4, 0.2]))
    low, high = jackknife_plus(fe, fc, y, 3, at, level=0.9, **scalings)
    shifted = []
    for i in range(y.size):
        keep = np.arange(y.size) != i
        refit = fit_polynomial(fe[keep], fc[keep], y[keep], 3, **scalings).surrogate
        residual = y[i] - refit(fe[i], fc[i])
        shifted.append((refit(*at) - abs(residual), refit(*at) + abs(residual)))
    lower, upper = np.array(shifted).transpose(1, 2, 0)  # (2, points, cases)
    weights = box_weights(fe, fc)
    for k in range(3):
        # the weighted quantile by hand: sort, accumulate the shares with one more mean case
        order = np.argsort(upper[k])
        share = np.cumsum(weights[order]) / (1 + weights.mean())
        assert high[k] == pytest.approx(upper[k][order][np.argmax(share >= 0.9)], abs=1e-15)
        order = np.argsort(-lower[k])
        share = np.cumsum(weights[order]) / (1 + weights.mean())
        assert low[k] == pytest.approx(lower[k][order][np.argmax(share >= 0.9)], abs=1e-15)


def test_noise_about_a_plane_is_covered_at_the_level():
    # y = plane + N(0, s) on the grid; new cases drawn uniformly in the box with fresh noise.
    # A training set's coverage scatters by ~sqrt(0.05 * 0.95 / 273) = 1.3 %, 2000 new cases
    # by 0.5 %: over 5 training sets the mean is 95 % +- 0.6 % (1 sd), here within 3 sd
    fe, fc = GRID
    shares = []
    for seed in range(5):
        rng = np.random.default_rng(seed)
        y = 1e-3 * fc + 5e-4 * fe + 1e-4 * rng.standard_normal(fe.size)
        new = rng.uniform(0, 6, 2000), rng.uniform(0, 10, 2000)
        truth = 1e-3 * new[1] + 5e-4 * new[0] + 1e-4 * rng.standard_normal(2000)
        low, high = jackknife_plus(fe, fc, y, 1, new, level=0.95, **_scalings(fe, fc))
        shares.append(np.mean((low <= truth) & (truth <= high)))
    assert np.mean(shares) == pytest.approx(0.95, abs=0.018)


def test_the_fit_reports_its_intervals_and_their_held_out_coverage():
    import xarray as xr

    from pipelines.fit.workspace import fit_workspace

    fe, fc = (np.linspace(0, 6, 13), np.linspace(0, 10, 21))
    e, c = np.meshgrid(fe, fc, indexing="ij")
    rng = np.random.default_rng(2)
    ws = xr.Dataset({"ux": (("Fe", "Fc"), 1e-3 * c + 1e-4 * rng.standard_normal(e.shape)),
                     "uz": (("Fe", "Fc"), -1e-3 * e + 1e-4 * rng.standard_normal(e.shape))},
                    coords={"Fe": fe, "Fc": fc})
    block = fit_workspace(ws, order=1)["outputs"]["ux"]["conformal"]
    assert block["level"] == 0.95
    # the half width of a 95 % interval of N(0, 1e-4) noise: 1.96e-4 m, to sampling error
    assert block["half_width_mean"] == pytest.approx(1.96e-4, rel=0.15)
    assert block["held_out"]["cases"] > 30 and block["held_out"]["coverage"] >= 0.85
