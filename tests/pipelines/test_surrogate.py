"""Specification of pipelines.fit.surrogate: basis, exact monomial form, least squares, LOO."""

from __future__ import annotations

import numpy as np
import pytest

from pipelines.errors import UserError
from pipelines.fit.surrogate import (
    PolynomialSurrogate,
    Scaling,
    brute_force_loo_residuals,
    fit_polynomial,
    n_terms,
    surrogate_from_fit,
    term_exponents,
    term_names,
)

# The study's Table 1 (x) polynomial: a realistic cubic with coefficients over 4 decades.
TABLE_1 = np.array(
    [0.00053, -0.001239, 0.00431, 0.0005059, -0.0008825,
     -1.349e-5, -5.366e-5, 6.66e-5, 4.519e-6, -5.082e-7]
)  # fmt: skip
EPS = np.finfo(float).eps


def table_1_cubic(Fe, Fc):
    """Eq. (14) with Table 1, written out term by term (independent of the code's term order)."""
    c = TABLE_1
    return (
        c[0] + c[1] * Fe + c[2] * Fc + c[3] * Fe**2 + c[4] * Fe * Fc + c[5] * Fc**2
        + c[6] * Fe**3 + c[7] * Fe**2 * Fc + c[8] * Fe * Fc**2 + c[9] * Fc**3
    )  # fmt: skip


def power_sum(coefficients, exponents, Fe, Fc):
    """Sum of c * Fe^i * Fc^j over explicitly given exponents, in extended precision."""
    fe, fc = np.asarray(Fe, dtype=np.longdouble), np.asarray(Fc, dtype=np.longdouble)
    total = np.zeros(np.broadcast(fe, fc).shape, dtype=np.longdouble)
    for c, (i, j) in zip(coefficients, exponents, strict=True):
        total += np.longdouble(c) * fe**i * fc**j
    return total.astype(float)


@pytest.fixture
def study_grid() -> tuple[np.ndarray, np.ndarray]:
    """The study's grid: Fe 0..6 N, Fc 0..10 N, steps of 0.5 N (13 x 21 cases)."""
    return np.meshgrid(np.arange(0.0, 6.25, 0.5), np.arange(0.0, 10.25, 0.5), indexing="ij")


def test_term_order_is_eq14_continued_degree_by_degree():
    assert term_names(4) == [
        "1", "Fe", "Fc", "Fe^2", "Fe*Fc", "Fc^2", "Fe^3", "Fe^2*Fc", "Fe*Fc^2", "Fc^3",
        "Fe^4", "Fe^3*Fc", "Fe^2*Fc^2", "Fe*Fc^3", "Fc^4",
    ]  # fmt: skip
    for order in range(8):
        exps = term_exponents(order)
        assert len(exps) == n_terms(order) == len(set(exps))
        assert all(i + j <= order for i, j in exps)


def test_scaling_maps_the_data_range_onto_unit_interval():
    s = Scaling.from_values([2.0, 3.0, 10.0])
    assert (s.center, s.half_range) == (6.0, 4.0)
    assert s.scale(2.0) == -1.0 and s.scale(10.0) == 1.0
    assert Scaling.from_values([3.0, 3.0]).half_range == 1.0


def test_cubic_coefficients_recovered_to_round_off(study_grid):
    Fe, Fc = study_grid
    fit = fit_polynomial(Fe, Fc, table_1_cubic(Fe, Fc), order=3)
    # cond(X) ~ 3 in the scaled Legendre basis; the conversion to monomials amplifies round-off
    # by at most max|c_k Fe^i Fc^j| / |c_k| over the box (~1e3 here): far below 1e-10.
    np.testing.assert_allclose(fit.surrogate.monomial_coefficients(), TABLE_1, rtol=1e-10)
    assert fit.rank == 10 and fit.cond < 10.0
    assert fit.rmse < 1e3 * EPS * 0.04 and fit.r2 == pytest.approx(1.0, abs=1e-14)


def test_higher_order_fit_of_a_cubic_has_zero_higher_terms(study_grid):
    Fe, Fc = study_grid
    fit = fit_polynomial(Fe, Fc, table_1_cubic(Fe, Fc), order=5)
    coefficients = fit.surrogate.monomial_coefficients()
    np.testing.assert_allclose(coefficients[:10], TABLE_1, rtol=1e-8)
    # A degree-d term at its largest (Fc = 10 N) contributes below round-off of max|x|.
    sizes = [10.0 ** (i + j) for i, j in term_exponents(5)]
    assert max(np.abs(coefficients[10:]) * sizes[10:]) < 1e-12


def test_monomial_legendre_conversion_is_exact_both_ways():
    rng = np.random.default_rng(3)
    monomial = rng.standard_normal(n_terms(6)) * 10.0 ** -rng.integers(0, 6, n_terms(6))
    sc_e, sc_c = Scaling(3.0, 3.0), Scaling(5.0, 5.0)
    surrogate = PolynomialSurrogate.from_monomial(monomial, sc_e, sc_c)
    # Each direction is exact in rationals and rounds once, so the round trip only carries the
    # rounding of the Legendre coefficients L through the exact map T (columns: unit vectors):
    # |error| <= eps |T| |L|, plus the final rounding eps |c|.
    unit = np.eye(n_terms(6))
    t = np.column_stack(
        [PolynomialSurrogate(6, sc_e, sc_c, e).monomial_coefficients() for e in unit]
    )
    bound = EPS * (np.abs(t) @ np.abs(surrogate.legendre_coefficients) + np.abs(monomial))
    assert np.all(np.abs(surrogate.monomial_coefficients() - monomial) <= bound)
    Fe, Fc = rng.uniform(0, 6, 50), rng.uniform(0, 10, 50)
    scale = np.abs(monomial) @ [6.0**i * 10.0**j for i, j in term_exponents(6)]
    # Exponents of Eq. (14) continued, listed independently of term_exponents.
    exponents = [(d - k, k) for d in range(7) for k in range(d + 1)]
    np.testing.assert_allclose(
        surrogate(Fe, Fc), power_sum(monomial, exponents, Fe, Fc), rtol=0, atol=1e-14 * scale
    )


def test_derivatives_in_Fc_match_the_monomial_derivatives():
    surrogate = PolynomialSurrogate.from_monomial(TABLE_1, Scaling(3.0, 3.0), Scaling(5.0, 5.0))
    c = TABLE_1
    Fe, Fc = np.array([0.0, 1.5, 6.0]), np.array([10.0, 4.0, 0.0])
    first = c[2] + c[4] * Fe + 2 * c[5] * Fc + c[7] * Fe**2 + 2 * c[8] * Fe * Fc + 3 * c[9] * Fc**2
    second = 2 * c[5] + 2 * c[8] * Fe + 6 * c[9] * Fc
    np.testing.assert_allclose(surrogate.derivative_Fc(Fe, Fc), first, rtol=1e-12)
    np.testing.assert_allclose(surrogate.derivative_Fc(Fe, Fc, n=2), second, rtol=1e-12)
    np.testing.assert_allclose(surrogate.derivative_Fc(Fe, Fc, n=3), 6 * c[9], rtol=1e-12)
    assert np.all(surrogate.derivative_Fc(Fe, Fc, n=4) == 0.0)
    assert surrogate.derivative_Fc(Fe, Fc).shape == (3,) and np.ndim(surrogate(1.0, 2.0)) == 0


@pytest.mark.parametrize("order", [1, 2, 4, 6])
def test_closed_form_loo_equals_brute_force(study_grid, order):
    Fe, Fc = study_grid
    rng = np.random.default_rng(order)
    y = np.sin(Fe / 3.0) * np.cos(Fc / 4.0) * 1e-2 + 1e-4 * rng.standard_normal(Fe.shape)
    fit = fit_polynomial(Fe, Fc, y, order)
    brute = brute_force_loo_residuals(Fe, Fc, y, order)
    # Both are backward-stable least-squares results of conditioned problems (cond < 10):
    # they agree to a modest multiple of eps relative to the residual size.
    np.testing.assert_allclose(fit.loo_residuals, brute, rtol=0, atol=1e-10 * np.abs(brute).max())
    assert fit.loo_rmse == pytest.approx(np.sqrt(np.mean(brute**2)), rel=1e-10)
    assert fit.leverage.sum() == pytest.approx(n_terms(order), rel=1e-12)  # trace(H) = rank


def test_points_with_leverage_one_have_infinite_loo():
    Fe = np.array([0.0, 1.0, 2.0, 0.0, 1.0, 0.0])  # a triangle of 6 points: unisolvent for
    Fc = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 2.0])  # the 6 terms of order 2, so H = I
    fit = fit_polynomial(Fe, Fc, Fe * Fc, order=2)
    assert fit.rank == 6
    assert fit.loo_rmse == np.inf


def test_rank_deficient_grid_is_reported():
    Fe, Fc = np.full(11, 2.0), np.linspace(0.0, 10.0, 11)  # one load only: Fe terms collapse
    fit = fit_polynomial(Fe, Fc, 1e-3 * Fc**2, order=2)
    assert fit.rank == 3 and fit.cond == np.inf
    assert fit.rmse < 1e-15


def test_too_few_points_for_the_order_is_a_user_error():
    Fe, Fc = np.meshgrid([0.0, 1.0, 2.0], [0.0, 1.0, 2.0])
    with pytest.raises(UserError, match="order"):
        fit_polynomial(Fe, Fc, Fe + Fc, order=3)  # 10 terms, 9 points
    with pytest.raises(UserError):
        fit_polynomial(Fe, Fc, np.full(Fe.shape, np.nan), order=1)


def test_surrogate_evaluates_the_study_cubic_written_out(study_grid):
    Fe, Fc = study_grid
    for sc_e, sc_c in ((Scaling(3.0, 3.0), Scaling(5.0, 5.0)), (Scaling(0.0, 1.0), Scaling(0, 1))):
        surrogate = PolynomialSurrogate.from_monomial(TABLE_1, sc_e, sc_c)
        # |x| <= ~0.04 m on the grid; the exact conversion leaves only evaluation round-off.
        np.testing.assert_allclose(surrogate(Fe, Fc), table_1_cubic(Fe, Fc), rtol=0, atol=1e-15)


def _fit_dict(coefficients, order=None):
    out = {"coefficients": list(coefficients)}
    if order is not None:
        out["order"] = order
    scaling = {"Fe": {"center": 3.0, "half_range": 3.0}, "Fc": {"center": 5.0, "half_range": 5.0}}
    return {"scaling": scaling, "outputs": {"ux": out}}


def test_surrogate_from_fit_is_the_polynomial_of_the_coefficients(study_grid):
    Fe, Fc = study_grid
    surrogate = surrogate_from_fit(_fit_dict(TABLE_1, order=3), "ux")
    assert surrogate.order == 3
    np.testing.assert_allclose(surrogate(Fe, Fc), table_1_cubic(Fe, Fc), rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "fit",
    [
        {},
        _fit_dict([1.0, 2.0]),  # no order has 2 terms
        _fit_dict([1.0, 2.0, 3.0], order=2),  # 3 coefficients are order 1
        _fit_dict([1.0, None, 3.0]),
        {**_fit_dict([1.0, 2.0, 3.0]), "scaling": {"Fe": {"center": 0.0, "half_range": 0.0}}},
    ],
)
def test_malformed_fit_dict_is_a_user_error(fit):
    with pytest.raises(UserError):
        surrogate_from_fit(fit, "ux")


def test_unknown_output_is_a_user_error():
    with pytest.raises(UserError, match="output"):
        surrogate_from_fit(_fit_dict(TABLE_1), "uy")
