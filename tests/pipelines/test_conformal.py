"""The surrogates' prediction intervals (pipelines.fit.conformal): split conformal on check
cases drawn in the box, else the jackknife+ of the grid."""

import numpy as np
import pytest

from pipelines.fit.conformal import box_weights, jackknife_plus, split_conformal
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
    assert block["method"] == "jackknife+" and block["level"] == 0.95
    # the half width of a 95 % interval of N(0, 1e-4) noise: 1.96e-4 m, to sampling error
    assert block["half_width_mean"] == pytest.approx(1.96e-4, rel=0.15)
    assert block["held_out"]["cases"] > 30 and block["held_out"]["coverage"] >= 0.85


def _smooth(fe, fc):
    """A deterministic field a cubic does not fit exactly (its misfit largest at the edges)."""
    return 1e-3 * fc + 2e-4 * np.exp(0.3 * fe) * np.sin(0.4 * fc)


def test_split_conformal_covers_new_cases_drawn_in_the_box_at_its_level():
    # the split-conformal guarantee: over draws of n calibration cases, a new case drawn the
    # same way is inside with probability in [0.95, 0.95 + 1/(n + 1)] = [0.95, 0.9536]; here
    # 40 draws of n = 273, each checked on 2000 new cases: the mean's sd is
    # sqrt(0.05 * 0.95 / 275 + 0.05 * 0.95 / 2000) / sqrt(40) = 0.22 %, so within 3 sd
    fe, fc = GRID
    fit = fit_polynomial(fe, fc, _smooth(fe, fc), 3, **_scalings(fe, fc)).surrogate
    rng = np.random.default_rng(5)
    shares = []
    for _ in range(40):
        cal = rng.uniform(0, 6, 273), rng.uniform(0, 10, 273)
        new = rng.uniform(0, 6, 2000), rng.uniform(0, 10, 2000)
        half = split_conformal(_smooth(*cal) - fit(*cal), 0.95)
        shares.append(np.mean(np.abs(_smooth(*new) - fit(*new)) <= half))
    assert 0.95 - 0.0066 <= np.mean(shares) <= 0.9536 + 0.0066


def test_the_grid_alone_overcovers_a_field_whose_misfit_is_largest_at_the_edges():
    # why check cases: the jackknife+ of the grid's own residuals covers more than it says
    # when the cases are no sample of the box (the edge cases carry the largest misfit): more
    # than 95 % by over 3 binomial sd of 4000 new cases (0.34 %)
    fe, fc = GRID
    new = np.random.default_rng(6).uniform(0, 6, 4000), np.random.default_rng(7).uniform(
        0, 10, 4000)
    low, high = jackknife_plus(fe, fc, _smooth(fe, fc), 3, new, level=0.95, **_scalings(fe, fc))
    truth = _smooth(*new)
    assert np.mean((low <= truth) & (truth <= high)) > 0.95 + 3 * 0.0034


def test_the_fit_uses_the_workspace_check_cases_when_it_has_them():
    import xarray as xr

    from pipelines.fit.workspace import fit_workspace

    fe, fc = np.linspace(0, 6, 13), np.linspace(0, 10, 21)
    e, c = np.meshgrid(fe, fc, indexing="ij")
    rng = np.random.default_rng(8)
    check = rng.uniform(0, 6, 400), rng.uniform(0, 10, 400)
    ws = xr.Dataset({"ux": (("Fe", "Fc"), _smooth(e, c)), "uz": (("Fe", "Fc"), -_smooth(c, e)),
                     "check_Fe": ("check", check[0]), "check_Fc": ("check", check[1]),
                     "check_ux": ("check", _smooth(*check)),
                     "check_uy": ("check", np.zeros(400)),
                     "check_uz": ("check", -_smooth(check[1], check[0]))},
                    coords={"Fe": fe, "Fc": fc})
    fit = fit_workspace(ws, order=3)
    block = fit["outputs"]["ux"]["conformal"]
    from pipelines.fit.surrogate import surrogate_from_fit

    residual = np.abs(_smooth(*check) - surrogate_from_fit(fit, "ux")(*check))
    # the rank of a 95 % interval of 400 cases: ceil(0.95 * 401) = 381
    assert block["method"] == "split"
    assert block["half_width"] == pytest.approx(np.sort(residual)[380], rel=1e-12)
    # two halves of 200 check each other: the rank ceil(0.95 * 201) = 191 of each
    inside = [np.abs(residual[b::2]) <= np.sort(residual[a::2])[190] for a, b in ((0, 1), (1, 0))]
    assert block["held_out"] == {"cases": 400, "coverage": np.concatenate(inside).mean(),
                                 "how": block["held_out"]["how"]}
