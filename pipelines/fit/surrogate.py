"""Polynomial surrogates of a tip quantity in (Fe, Fc): scaled Legendre basis, exact monomial form.

The surrogate of a tip quantity ``u`` [m] in the tip load ``Fe`` [N] and the chamber force
``Fc`` [N] is a polynomial of total degree ``order``. It is fitted in a numerically sound basis:
each input is scaled to ``s = (F - center) / half_range`` in [-1, 1] and the basis functions are
the tensor-product Legendre polynomials ``P_i(s_e) P_j(s_c)`` with ``i + j <= order``. Least
squares gives the coefficients; the condition number and rank of the design matrix are reported.
Leave-one-out cross-validation is closed form from the hat matrix (PRESS residuals
``r_k / (1 - h_kk)``). For reporting only, the polynomial is converted *exactly* (rational
arithmetic, one final rounding) to the study's monomial basis of Eq. (14), whose term order is
``1, Fe, Fc, Fe^2, Fe*Fc, Fc^2, Fe^3, Fe^2*Fc, Fe*Fc^2, Fc^3, Fe^4, Fe^3*Fc, ...``.

Public API (stable)
-------------------
``term_exponents(order) -> list[tuple[int, int]]``
    Exponents ``(i, j)`` of ``Fe^i Fc^j`` in Eq. (14) order.
``term_names(order) -> list[str]``
    Names of the same terms: ``"1", "Fe", "Fc", "Fe^2", "Fe*Fc", ...``.
``Scaling(center, half_range)``, ``Scaling.from_values(values)``
    Affine map of one input to [-1, 1].
``PolynomialSurrogate(order, scaling_Fe, scaling_Fc, legendre_coefficients)``
    ``surrogate(Fe, Fc)``, ``surrogate.derivative_Fc(Fe, Fc, n=1)``,
    ``surrogate.monomial_coefficients()``, ``PolynomialSurrogate.from_monomial(...)``.
``fit_polynomial(Fe, Fc, values, order, *, scaling_Fe=None, scaling_Fc=None) -> PolynomialFit``
    Least-squares fit with RMSE, max |error|, R^2, cond, rank, leverages and LOO residuals.
``brute_force_loo_residuals(Fe, Fc, values, order) -> ndarray``
    Leave-one-out by refitting ``n`` times (a check of the closed form).
``surrogate_from_fit(fit, output="ux") -> PolynomialSurrogate``
    Rebuild the surrogate of one output from a ``fit.json`` dict.

``PolynomialSurrogate`` is the one evaluator of a polynomial in the project: fitted ones, the
ones of ``fit.json`` (:func:`surrogate_from_fit`) and the study's own Tables 1-2
(:func:`PolynomialSurrogate.from_monomial`, see ``pipelines.fit.tables``) all go through it.

Examples
--------
>>> import numpy as np
>>> Fe, Fc = np.meshgrid(np.linspace(0.0, 6.0, 7), np.linspace(0.0, 10.0, 11), indexing="ij")
>>> ux = 1e-3 + 4e-3 * Fc - 5e-5 * Fe**3
>>> fit = fit_polynomial(Fe, Fc, ux, order=3)
>>> c = fit.surrogate.monomial_coefficients()
>>> {t: round(float(v), 12) for t, v in zip(term_names(3), c) if abs(v) > 1e-12}
{'1': 0.001, 'Fc': 0.004, 'Fe^3': -5e-05}
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from fractions import Fraction
from math import comb
from typing import Any

import numpy as np
from numpy.polynomial import legendre
from numpy.typing import ArrayLike, NDArray

from pipelines.errors import UserError

__all__ = [
    "PolynomialFit",
    "PolynomialSurrogate",
    "Scaling",
    "brute_force_loo_residuals",
    "fit_polynomial",
    "n_terms",
    "surrogate_from_fit",
    "term_exponents",
    "term_names",
]


def n_terms(order: int) -> int:
    """Number of terms of a total-degree polynomial in two variables.

    Examples
    --------
    >>> n_terms(3)
    10
    """
    return (order + 1) * (order + 2) // 2


def term_exponents(order: int) -> list[tuple[int, int]]:
    """Exponents ``(i, j)`` of the terms ``Fe^i Fc^j`` in the order of the study's Eq. (14).

    Degree by degree; within a degree ``d`` the power of Fe falls from ``d`` to 0.

    Examples
    --------
    >>> term_exponents(2)
    [(0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2)]
    """
    if order < 0:
        raise UserError("order", order, "a non-negative integer")
    return [(d - k, k) for d in range(order + 1) for k in range(d + 1)]


def _power_name(name: str, power: int) -> str:
    return "" if power == 0 else name if power == 1 else f"{name}^{power}"


def term_names(order: int, inputs: tuple[str, str] = ("Fe", "Fc")) -> list[str]:
    """Names of the monomial terms in Eq. (14) order, in the two ``inputs``.

    Examples
    --------
    >>> term_names(3)
    ['1', 'Fe', 'Fc', 'Fe^2', 'Fe*Fc', 'Fc^2', 'Fe^3', 'Fe^2*Fc', 'Fe*Fc^2', 'Fc^3']
    >>> term_names(1, ("Fc1", "Fc2"))
    ['1', 'Fc1', 'Fc2']
    """
    first, second = inputs
    names = []
    for i, j in term_exponents(order):
        parts = [p for p in (_power_name(first, i), _power_name(second, j)) if p]
        names.append("*".join(parts) if parts else "1")
    return names


@dataclass(frozen=True)
class Scaling:
    """Affine map ``s = (F - center) / half_range`` of one input force to [-1, 1].

    Parameters
    ----------
    center : float
        Middle of the input range [N].
    half_range : float
        Half the width of the input range [N]; positive.

    Examples
    --------
    >>> Scaling.from_values([0.0, 2.0, 10.0]).scale(10.0)
    1.0
    """

    center: float
    half_range: float

    @classmethod
    def from_values(cls, values: ArrayLike) -> Scaling:
        """Scaling that maps ``[min(values), max(values)]`` onto [-1, 1].

        A constant input gets ``half_range = 1`` (it cannot be scaled; the fit reports the
        resulting rank deficiency).
        """
        v = np.asarray(values, dtype=float)
        lo, hi = float(np.min(v)), float(np.max(v))
        half = 0.5 * (hi - lo)
        return cls(center=0.5 * (hi + lo), half_range=half if half > 0.0 else 1.0)

    def scale(self, values: ArrayLike) -> NDArray[np.float64] | float:
        """Scaled coordinate ``(values - center) / half_range`` [-]."""
        s = (np.asarray(values, dtype=float) - self.center) / self.half_range
        return float(s) if s.ndim == 0 else s

    @property
    def bounds(self) -> tuple[float, float]:
        """Input range ``(center - half_range, center + half_range)`` [N]."""
        return (self.center - self.half_range, self.center + self.half_range)


def _legendre_to_power_1d(order: int, scaling: Scaling) -> list[list[Fraction]]:
    """Exact matrix ``A[m][n]``: coefficient of ``F^m`` in ``P_n((F - c) / h)``."""
    c, h = Fraction(scaling.center), Fraction(scaling.half_range)
    # p[n][k]: coefficient of s^k in P_n(s), from (n+1) P_{n+1} = (2n+1) s P_n - n P_{n-1}.
    p = [[Fraction(1)] + [Fraction(0)] * order]
    if order >= 1:
        p.append([Fraction(0), Fraction(1)] + [Fraction(0)] * (order - 1))
    for n in range(1, order):
        nxt = [Fraction(0)] * (order + 1)
        for k in range(order + 1):
            if k >= 1:
                nxt[k] += Fraction(2 * n + 1, n + 1) * p[n][k - 1]
            nxt[k] -= Fraction(n, n + 1) * p[n - 1][k]
        p.append(nxt)
    # s^k = ((F - c) / h)^k = sum_m binom(k, m) F^m (-c)^(k - m) / h^k.
    a = [[Fraction(0)] * (order + 1) for _ in range(order + 1)]
    for n in range(order + 1):
        for k in range(n + 1):
            if p[n][k] == 0:
                continue
            for m in range(k + 1):
                a[m][n] += p[n][k] * comb(k, m) * (-c) ** (k - m) / h**k
    return a


def _invert_upper(a: list[list[Fraction]]) -> list[list[Fraction]]:
    """Exact inverse of an upper-triangular matrix with non-zero diagonal."""
    size = len(a)
    inv = [[Fraction(0)] * size for _ in range(size)]
    for col in range(size):
        for row in range(col, -1, -1):
            rhs = Fraction(1 if row == col else 0)
            rhs -= sum((a[row][k] * inv[k][col] for k in range(row + 1, col + 1)), Fraction(0))
            inv[row][col] = rhs / a[row][row]
    return inv


def _transform(
    coefficients: ArrayLike, order: int, t_e: list[list[Fraction]], t_c: list[list[Fraction]]
) -> NDArray[np.float64]:
    """Exactly ``out[a, b] = sum_ij t_e[a][i] t_c[b][j] coef[i, j]`` over total-degree terms."""
    exps = term_exponents(order)
    coef = [Fraction(float(v)) for v in np.asarray(coefficients, dtype=float)]
    out = []
    for a, b in exps:
        acc = Fraction(0)
        for (i, j), cij in zip(exps, coef, strict=True):
            if cij != 0 and i >= a and j >= b:
                acc += t_e[a][i] * t_c[b][j] * cij
        out.append(float(acc))
    return np.array(out)


def _order_from_length(length: int) -> int:
    order = 0
    while n_terms(order) < length:
        order += 1
    if n_terms(order) != length:
        raise UserError("coefficients", length, "a length (k+1)(k+2)/2 for a total order k")
    return order


def design_matrix(order: int, s_e: NDArray[np.float64],
                  s_c: NDArray[np.float64]) -> NDArray[np.float64]:
    """Design matrix of the tensor-product Legendre basis in Eq. (14) term order."""
    v_e = legendre.legvander(s_e, order)
    v_c = legendre.legvander(s_c, order)
    return np.stack([v_e[:, i] * v_c[:, j] for i, j in term_exponents(order)], axis=1)


@dataclass(frozen=True)
class PolynomialSurrogate:
    """A total-degree polynomial in (Fe, Fc) stored in the scaled Legendre basis.

    Parameters
    ----------
    order : int
        Total degree.
    scaling_Fe, scaling_Fc : Scaling
        Maps of the tip load and chamber force [N] to [-1, 1].
    legendre_coefficients : ndarray
        Coefficients of ``P_i(s_e) P_j(s_c)`` in ``term_exponents(order)`` order [m].

    Examples
    --------
    >>> sc_e, sc_c = Scaling(3.0, 3.0), Scaling(5.0, 5.0)
    >>> s = PolynomialSurrogate.from_monomial([0.0, 0.0, 2e-3], sc_e, sc_c)
    >>> float(s(1.0, 4.0)), float(s.derivative_Fc(1.0, 4.0))
    (0.008, 0.002)
    """

    order: int
    scaling_Fe: Scaling
    scaling_Fc: Scaling
    legendre_coefficients: NDArray[np.float64]

    def __call__(self, Fe: ArrayLike, Fc: ArrayLike) -> NDArray[np.float64]:
        """Surrogate value [m] at tip load ``Fe`` and chamber force ``Fc`` [N] (broadcast)."""
        return self.derivative_Fc(Fe, Fc, n=0)

    def derivative_Fc(self, Fe: ArrayLike, Fc: ArrayLike, n: int = 1) -> NDArray[np.float64]:
        """``n``-th partial derivative in the chamber force, d^n u / dFc^n [m N^-n]."""
        fe, fc = np.broadcast_arrays(np.asarray(Fe, dtype=float), np.asarray(Fc, dtype=float))
        s_e = np.atleast_1d(self.scaling_Fe.scale(fe)).ravel()
        s_c = np.atleast_1d(self.scaling_Fc.scale(fc)).ravel()
        v_e = legendre.legvander(s_e, self.order)
        # Column j of `dc` holds the Legendre coefficients of d^n P_j / ds^n.
        dc = legendre.legder(np.eye(self.order + 1), m=n, axis=0) if n else np.eye(self.order + 1)
        if dc.shape[0] == 0:
            return np.zeros(fe.shape)
        d_c = legendre.legvander(s_c, dc.shape[0] - 1) @ dc
        out = np.zeros(s_e.shape)
        exps = term_exponents(self.order)
        for (i, j), coef in zip(exps, self.legendre_coefficients, strict=True):
            out += coef * v_e[:, i] * d_c[:, j]
        return (out / self.scaling_Fc.half_range**n).reshape(fe.shape)

    def linear_share(self) -> float:
        """The share of the polynomial's variation over its box carried by its linear part.

        On the box of the scalings (each input over ``center +- half_range``), the L2 norm
        of the linear part over the L2 norm of the polynomial minus its mean,
        ``||P1 u|| / ||u - mean u||`` in [0, 1], where ``P1 u`` is the orthogonal projection
        onto the functions linear in the inputs with zero mean: 1 for a plane, 0 when the
        best plane is flat. Its square is the fraction of the variance over the box that the
        best linear fit explains. In the Legendre basis the norms are sums of squared
        coefficients weighted by ``1 / ((2i + 1)(2j + 1))``; NaN for a constant.

        Examples
        --------
        >>> box = Scaling(0.0, 1.0)
        >>> PolynomialSurrogate.from_monomial([0.0, 2.0, 0.0], box, box).linear_share()
        1.0
        >>> s = PolynomialSurrogate.from_monomial([0.0, 1.0, 0.0, 0.0, 0.0, 1.0], box, box)
        >>> round(s.linear_share(), 6)   # x + y^2: sqrt((1/3) / (1/3 + 4/45)) = sqrt(15/19)
        0.888523
        """
        weights = np.array([1.0 / ((2 * i + 1) * (2 * j + 1)) for i, j in
                            term_exponents(self.order)])
        energy = weights * self.legendre_coefficients**2
        degree = np.array([i + j for i, j in term_exponents(self.order)])
        total = float(energy[degree > 0].sum())
        return math.sqrt(float(energy[degree == 1].sum()) / total) if total > 0 else math.nan

    def monomial_coefficients(self) -> NDArray[np.float64]:
        """Coefficients in the study's monomial basis, Eq. (14) order, SI [m N^-(i+j)].

        The conversion is exact in rational arithmetic; each result is rounded once.
        """
        t_e = _legendre_to_power_1d(self.order, self.scaling_Fe)
        t_c = _legendre_to_power_1d(self.order, self.scaling_Fc)
        return _transform(self.legendre_coefficients, self.order, t_e, t_c)

    @classmethod
    def from_monomial(
        cls, coefficients: ArrayLike, scaling_Fe: Scaling, scaling_Fc: Scaling
    ) -> PolynomialSurrogate:
        """Build from Eq. (14)-ordered monomial coefficients (exact inverse conversion).

        Parameters
        ----------
        coefficients : array_like
            ``c_k`` of the terms ``term_names(order)`` [m N^-(i+j)]; the length
            ``(k+1)(k+2)/2`` fixes the order ``k``.
        scaling_Fe, scaling_Fc : Scaling
            Input maps of the Legendre form [N]; any positive half range represents the
            same polynomial (a range covering the evaluation points keeps round-off low).

        Returns
        -------
        PolynomialSurrogate

        Raises
        ------
        UserError
            If the number of coefficients is not ``(k+1)(k+2)/2`` for an order ``k``.

        Examples
        --------
        >>> s = PolynomialSurrogate.from_monomial([1.0, 2.0, 3.0], Scaling(0, 1), Scaling(0, 1))
        >>> float(s(1.0, 2.0))      # 1 + 2 Fe + 3 Fc
        9.0
        """
        c = np.asarray(coefficients, dtype=float)
        order = _order_from_length(c.size)
        t_e = _invert_upper(_legendre_to_power_1d(order, scaling_Fe))
        t_c = _invert_upper(_legendre_to_power_1d(order, scaling_Fc))
        return cls(order, scaling_Fe, scaling_Fc, _transform(c, order, t_e, t_c))


@dataclass(frozen=True)
class PolynomialFit:
    """Result of a least-squares fit (see :func:`fit_polynomial`).

    Attributes
    ----------
    surrogate : PolynomialSurrogate
        The fitted polynomial.
    residuals : ndarray
        ``data - fit`` at the fitting points [m].
    leverage : ndarray
        Diagonal of the hat matrix ``h_kk`` [-].
    rank : int
        Numerical rank of the design matrix.
    cond : float
        2-norm condition number of the design matrix (scaled Legendre basis) [-].
    r2 : float
        Coefficient of determination [-].
    """

    surrogate: PolynomialSurrogate
    residuals: NDArray[np.float64]
    leverage: NDArray[np.float64]
    rank: int
    cond: float
    r2: float

    @property
    def rmse(self) -> float:
        """Root-mean-square residual on the fitting points [m]."""
        return float(np.sqrt(np.mean(self.residuals**2)))

    @property
    def max_abs_error(self) -> float:
        """Largest |residual| on the fitting points [m]."""
        return float(np.max(np.abs(self.residuals)))

    @property
    def loo_residuals(self) -> NDArray[np.float64]:
        """Leave-one-out (PRESS) residuals ``r_k / (1 - h_kk)`` [m]; inf where ``h_kk = 1``."""
        one_minus_h = 1.0 - self.leverage
        with np.errstate(divide="ignore", invalid="ignore"):
            press = self.residuals / one_minus_h
        return np.where(one_minus_h > 1e-10, press, np.inf)

    @property
    def loo_rmse(self) -> float:
        """Root-mean-square leave-one-out residual [m] (inf if some point has leverage 1)."""
        return float(np.sqrt(np.mean(self.loo_residuals**2)))


def fit_polynomial(
    Fe: ArrayLike,
    Fc: ArrayLike,
    values: ArrayLike,
    order: int,
    *,
    scaling_Fe: Scaling | None = None,
    scaling_Fc: Scaling | None = None,
) -> PolynomialFit:
    """Least-squares fit of a total-degree polynomial in the scaled Legendre basis.

    Parameters
    ----------
    Fe, Fc : array_like
        Tip load and chamber force at the data points [N] (any shape, same size).
    values : array_like
        Fitted quantity at the data points [m].
    order : int
        Total degree of the polynomial.
    scaling_Fe, scaling_Fc : Scaling, optional
        Input scalings; default: the data range mapped onto [-1, 1].

    Returns
    -------
    PolynomialFit

    Raises
    ------
    UserError
        If there are fewer points than terms, or the inputs are not finite.

    Notes
    -----
    The coefficients come from ``numpy.linalg.lstsq`` (SVD based, minimum norm if rank
    deficient). The leverages come from the thin SVD ``X = U S V^T`` with the same rank cut:
    ``h_kk = sum_r U_kr^2``, so that LOO residuals are exactly ``r_k / (1 - h_kk)``.

    Examples
    --------
    >>> import numpy as np
    >>> Fe, Fc = np.meshgrid(np.linspace(0, 6, 5), np.linspace(0, 10, 5))
    >>> fit = fit_polynomial(Fe, Fc, 1e-3 * Fe * Fc, order=2)
    >>> fit.rank, fit.rmse < 1e-15
    (6, True)
    """
    fe = np.asarray(Fe, dtype=float).ravel()
    fc = np.asarray(Fc, dtype=float).ravel()
    y = np.asarray(values, dtype=float).ravel()
    if not (fe.size == fc.size == y.size):
        raise UserError("values", y.size, f"as many values as (Fe, Fc) points ({fe.size})")
    if not (np.all(np.isfinite(fe)) and np.all(np.isfinite(fc)) and np.all(np.isfinite(y))):
        raise UserError("values", "non-finite", "finite Fe, Fc and values (drop NaN cases first)")
    if not isinstance(order, int | np.integer) or order < 0:
        raise UserError("order", order, "a non-negative integer")
    order = int(order)
    if y.size < n_terms(order):
        raise UserError(
            "order",
            order,
            f"at most an order whose {n_terms(order)} terms fit in the {y.size} data points",
        )
    scaling_Fe = scaling_Fe or Scaling.from_values(fe)
    scaling_Fc = scaling_Fc or Scaling.from_values(fc)
    x = design_matrix(order, np.asarray(scaling_Fe.scale(fe)), np.asarray(scaling_Fc.scale(fc)))
    coef, _, rank, sv = np.linalg.lstsq(x, y, rcond=None)
    u, _, _ = np.linalg.svd(x, full_matrices=False)
    leverage = np.sum(u[:, :rank] ** 2, axis=1)
    residuals = y - x @ coef
    ss_res = float(residuals @ residuals)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0.0 else (1.0 if ss_res == 0.0 else 0.0)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0.0 else float("inf")
    surrogate = PolynomialSurrogate(order, scaling_Fe, scaling_Fc, coef)
    return PolynomialFit(surrogate, residuals, leverage, int(rank), cond, r2)


def brute_force_loo_residuals(
    Fe: ArrayLike, Fc: ArrayLike, values: ArrayLike, order: int
) -> NDArray[np.float64]:
    """Leave-one-out residuals by refitting without each point in turn [m].

    The scaling is that of the full data set, as in the closed form. Costs ``n`` fits: use it
    to check :attr:`PolynomialFit.loo_residuals`, not in production.

    Examples
    --------
    >>> import numpy as np
    >>> Fe, Fc = np.meshgrid(np.arange(4.0), np.arange(4.0))
    >>> bool(abs(brute_force_loo_residuals(Fe, Fc, Fe + Fc**2, order=2)).max() < 1e-12)
    True
    """
    fe = np.asarray(Fe, dtype=float).ravel()
    fc = np.asarray(Fc, dtype=float).ravel()
    y = np.asarray(values, dtype=float).ravel()
    sc_e, sc_c = Scaling.from_values(fe), Scaling.from_values(fc)
    out = np.empty(y.size)
    for k in range(y.size):
        keep = np.arange(y.size) != k
        fit = fit_polynomial(fe[keep], fc[keep], y[keep], order, scaling_Fe=sc_e, scaling_Fc=sc_c)
        out[k] = y[k] - float(fit.surrogate(fe[k], fc[k]))
    return out


def _number(value: object) -> float | None:
    """``value`` as a finite float, else None (bools are not numbers here)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value) if math.isfinite(value) else None


def surrogate_from_fit(fit: Mapping[str, Any], output: str = "ux") -> PolynomialSurrogate:
    """Rebuild the surrogate of one output from a ``fit.json`` dict.

    Parameters
    ----------
    fit : mapping
        ``fit.json`` content (schema in ``docs/CONTRACTS.md``): needs ``scaling`` (``center``
        and ``half_range`` [N] of ``Fe`` and ``Fc``) and ``outputs[output]["coefficients"]``
        (monomial, Eq. (14) order, SI [m N^-(i+j)]).
    output : str
        Name of the output, e.g. ``"ux"``.

    Returns
    -------
    PolynomialSurrogate
        The polynomial of ``output``; it evaluates in metres at loads in newtons.

    Raises
    ------
    UserError
        If ``output`` is not in the fit, or the scaling or the coefficients are malformed
        (missing, not finite numbers, a non-positive half range, a length that is no
        ``(k+1)(k+2)/2``, or one that disagrees with the stored ``order``).

    Examples
    --------
    >>> fit = {"scaling": {"Fe": {"center": 3.0, "half_range": 3.0},
    ...                    "Fc": {"center": 5.0, "half_range": 5.0}},
    ...        "outputs": {"ux": {"order": 1, "coefficients": [0.0, 0.0, 4e-3]}}}
    >>> float(surrogate_from_fit(fit)(1.0, 2.5))    # 4e-3 m/N * 2.5 N
    0.01
    """
    outputs = fit.get("outputs") if isinstance(fit, Mapping) else None
    if not isinstance(outputs, Mapping):
        raise UserError("fit.json outputs", None, "an object of fitted outputs (CONTRACTS.md)")
    if output not in outputs or not isinstance(outputs[output], Mapping):
        raise UserError("output", output, f"one of {sorted(outputs)}")
    scalings = []
    raw_scaling = fit.get("scaling")
    inputs = fit.get("inputs", ["Fe", "Fc"])
    if not (isinstance(inputs, list) and len(inputs) == 2 and all(isinstance(n, str)
                                                                  for n in inputs)):
        raise UserError("fit.json inputs", inputs, "the names of the two inputs")
    for name in inputs:
        entry = raw_scaling.get(name) if isinstance(raw_scaling, Mapping) else None
        center = _number(entry.get("center")) if isinstance(entry, Mapping) else None
        half = _number(entry.get("half_range")) if isinstance(entry, Mapping) else None
        if center is None or half is None or half <= 0.0:
            raise UserError(
                f"fit.json scaling.{name}", entry, "finite center and positive half_range"
            )
        scalings.append(Scaling(center, half))
    entry = outputs[output]
    raw = entry.get("coefficients")
    values = [_number(c) for c in raw] if isinstance(raw, list) else []
    if not values or any(v is None for v in values):
        raise UserError(f"fit.json outputs.{output}.coefficients", raw, "a list of finite numbers")
    order = _order_from_length(len(values))
    stored = entry.get("order", order)
    if stored != order:
        raise UserError(
            f"fit.json outputs.{output}.order", stored, f"{order} ({len(values)} coefficients)"
        )
    return PolynomialSurrogate.from_monomial(values, scalings[0], scalings[1])
