"""Closed-form references: the tip-loaded inextensible cantilever (Bisshopp & Drucker 1945)."""

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipeinc, ellipk, ellipkinc


def cantilever_tip(load_parameter: float) -> tuple[float, float]:
    """Tip of a horizontally clamped elastica under a vertical dead tip load.

    ``load_parameter`` is P L^2 / EI. Returns (horizontal reach, vertical deflection) / L from
    the elliptic-integral solution: with k^2 = (1 + sin theta0) / 2 and sin phi1 = 1/(sqrt2 k),
    sqrt(PL^2/EI) = K(k) - F(phi1, k), x/L = sqrt(2 sin theta0 / alpha) and
    delta/L = 1 - 2 (E(k) - E(phi1, k)) / sqrt(alpha).
    """

    def mismatch(theta0: float) -> float:
        m = (1 + np.sin(theta0)) / 2
        return ellipk(m) - ellipkinc(np.arcsin(1 / np.sqrt(2 * m)), m) - np.sqrt(load_parameter)

    theta0 = brentq(mismatch, 1e-12, np.pi / 2 - 1e-12, xtol=1e-15)
    m = (1 + np.sin(theta0)) / 2
    phi1 = np.arcsin(1 / np.sqrt(2 * m))
    reach = np.sqrt(2 * np.sin(theta0) / load_parameter)
    deflection = 1 - 2 * (ellipe(m) - ellipeinc(phi1, m)) / np.sqrt(load_parameter)
    return float(reach), float(deflection)
