"""Linear-regime checks of the nonlinear FEM against closed forms, each within 2 % (issue 4).

Loads are small (strains ~1e-4 to 1e-3) so that geometric and material nonlinearity stay far
below the tolerance; what remains is discretisation error plus the end effects that the closed
forms ignore (the fully clamped face stops the Poisson contraction at the root). Those end
effects scale with radius/length, so the bars are slender (L/R = 30). ν = 0.49 as in the default
robot; a ν = 0.4999 case shows that the Taylor–Hood P2/P1 formulation does not lock. A large
inflation of an incompressible closed tube is compared with its exact solution.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from femcheck.geometry import ClosedTube, SolidCylinder
from femcheck.material import neo_hookean
from femcheck.mesh import build_mesh
from femcheck.point import FEMProblem, solve_point

E, NU = 0.475e6, 0.49
BAR = SolidCylinder(radius=0.004, length=0.12)
TUBE = ClosedTube(inner_radius=0.004, outer_radius=0.0075, length=0.1, cap_thickness=0.004)


@pytest.fixture(scope="module")
def bar_mesh():
    return build_mesh(BAR, 0.003)


def timoshenko(P: float, nu: float) -> float:
    """Tip deflection PL³/(3EI) + PL/(κGA), κ = 6(1+ν)/(7+6ν) for a solid circle [m]."""
    R, L = BAR.radius, BAR.length
    area, inertia = math.pi * R**2, math.pi * R**4 / 4
    G = E / (2 * (1 + nu))
    kappa = 6 * (1 + nu) / (7 + 6 * nu)
    return P * L**3 / (3 * E * inertia) + P * L / (kappa * G * area)


def test_axial_stretch_matches_FL_over_EA(bar_mesh):
    F = 0.01
    res = solve_point(bar_mesh, BAR, neo_hookean(E, NU), tip_force=(0, 0, -F))
    assert res.converged
    exact = F * BAR.length / (E * math.pi * BAR.radius**2)
    assert -res.tip_displacement[2] == pytest.approx(exact, rel=0.02)


@pytest.mark.parametrize("nu", [NU, 0.4999])
def test_transverse_tip_load_matches_timoshenko(bar_mesh, nu):
    P = 2e-4
    res = solve_point(bar_mesh, BAR, neo_hookean(E, nu), tip_force=(P, 0, 0))
    assert res.converged
    assert res.tip_displacement[0] == pytest.approx(timoshenko(P, nu), rel=0.02)
    assert abs(res.tip_displacement[1]) < 1e-3 * res.tip_displacement[0]


def lame_radial(r: float, p: float, nu: float) -> float:
    """Radial displacement of a closed-end thick tube under internal pressure p [m].

    σ_r = A - B/r², σ_θ = A + B/r², σ_z = A (closed ends), A = p a²/(b²-a²), B = A b²:
    u = r/E [A (1 - 2ν) + B (1 + ν)/r²].
    """
    a, b = TUBE.inner_radius, TUBE.outer_radius
    A = p * a * a / (b * b - a * a)
    B = A * b * b
    return r / E * (A * (1 - 2 * nu) + B * (1 + nu) / r**2)


def test_closed_tube_under_internal_pressure_matches_lame():
    mesh = build_mesh(TUBE, 0.0025)
    problem = FEMProblem(mesh, TUBE, neo_hookean(E, NU))
    p = 100.0
    res = solve_point(problem=problem, chamber_pressures=(p,))
    assert res.converged
    X = mesh.p.T
    rho = np.hypot(X[:, 0], X[:, 1])
    middle = np.abs(X[:, 2] + TUBE.length / 2) < 0.1 * TUBE.length
    for r in (TUBE.inner_radius, TUBE.outer_radius):
        on = middle & (np.abs(rho - r) < 1e-9)
        assert on.sum() >= 10
        u_r = np.mean((res.displacement[on, 0] * X[on, 0] + res.displacement[on, 1] * X[on, 1])
                      / rho[on])
        assert u_r == pytest.approx(lame_radial(r, p, NU), rel=0.02)


# -- large inflation of a closed incompressible tube ------------------------------------------
INFLATED = ClosedTube(inner_radius=0.004, outer_radius=0.0075, length=0.06, cap_thickness=0.004)


def hoop_stretch(r: float, inner: float, axial: float) -> float:
    """λθ = r / R at deformed radius r of an incompressible tube: R² = A² + λz (r² - a²)."""
    return r / math.sqrt(INFLATED.inner_radius**2 + axial * (r * r - inner * inner))


def inflation_pressure(inner_stretch: float, axial: float, mu: float) -> float:
    """p = ∫_a^b (σθ - σr) dr / r with σθ - σr = μ (λθ² - λr²), λr = 1 / (λθ λz) [Pa]."""
    a = inner_stretch * INFLATED.inner_radius
    b = math.sqrt(a * a + (INFLATED.outer_radius**2 - INFLATED.inner_radius**2) / axial)

    def integrand(r):
        lt = hoop_stretch(r, a, axial)
        return (lt * lt - 1.0 / (lt * lt * axial * axial)) / r

    return mu * quad(integrand, a, b, epsabs=0, epsrel=1e-12)[0]


def closed_end_state(inner_stretch: float, mu: float) -> tuple[float, float]:
    """Axial stretch and pressure of the closed-end tube at inner stretch λa.

    The wall's axial force ∫ σzz 2π r dr, with σzz = σr + μ (λz² - λr²) and σr from the radial
    balance, must carry the pressure on the deformed cap, p π a².
    """

    def mismatch(axial):
        a = inner_stretch * INFLATED.inner_radius
        b = math.sqrt(a * a + (INFLATED.outer_radius**2 - INFLATED.inner_radius**2) / axial)
        p = inflation_pressure(inner_stretch, axial, mu)

        def sigma_zz(r):
            lt = hoop_stretch(r, a, axial)
            radial = -p + mu * quad(lambda s: (hoop_stretch(s, a, axial) ** 2 - 1.0 / (
                hoop_stretch(s, a, axial) ** 2 * axial**2)) / s, a, r, epsabs=0,
                                    epsrel=1e-12)[0]
            return radial + mu * (axial**2 - 1.0 / (lt * axial) ** 2)

        force = 2.0 * math.pi * quad(lambda r: sigma_zz(r) * r, a, b, epsabs=0, epsrel=1e-11)[0]
        return force - p * math.pi * a * a

    axial = brentq(mismatch, 0.8, 1.5, xtol=1e-13)
    return axial, inflation_pressure(inner_stretch, axial, mu)


def test_closed_tube_inflates_like_the_exact_incompressible_solution():
    """Inner and outer hoop stretch mid-length within 0.5 % (the issue's bound) at λa = 1.2 and
    1.5 (p = 0.223 μ and 0.396 μ, short of the 0.471 μ peak). A 60 mm tube at h = 3.5 mm leaves
    0.17-0.29 % of discretisation and cap (end) effects."""
    material = neo_hookean(E, 0.5)  # exactly incompressible: the mixed pressure is exact here
    mu = material.shear_modulus
    mesh = build_mesh(INFLATED, 0.0035, half=True)
    problem = FEMProblem(mesh, INFLATED, material)
    X = mesh.p.T
    rho = np.hypot(X[:, 0], X[:, 1])
    middle = np.abs(X[:, 2] + INFLATED.length / 2) < 0.1 * INFLATED.length
    previous = None
    for inner_stretch in (1.2, 1.5):
        axial, p = closed_end_state(inner_stretch, mu)
        res = solve_point(problem=problem, previous=previous, chamber_pressures=(p,))
        assert res.converged
        previous = res
        b = math.sqrt((inner_stretch * INFLATED.inner_radius) ** 2
                      + (INFLATED.outer_radius**2 - INFLATED.inner_radius**2) / axial)
        for radius, exact in ((INFLATED.inner_radius, inner_stretch),
                              (INFLATED.outer_radius, b / INFLATED.outer_radius)):
            on = middle & (np.abs(rho - radius) < 1e-9)
            assert on.sum() >= 5
            u_r = np.mean((res.displacement[on, 0] * X[on, 0]
                           + res.displacement[on, 1] * X[on, 1]) / rho[on])
            assert 1.0 + u_r / radius == pytest.approx(exact, rel=5e-3)
