"""A fibre winding on a closed tube against closed forms: the hoop winding holds the wall, the
helix angle decides whether the pressurised tube lengthens or shortens.

The tube is incompressible Neo-Hookean (ν = 0.5), clamped at its top face and closed by caps;
the winding is a membrane on its outer wall (``femcheck.winding``), thread modulus 30 GPa,
0.2 mm diameter, 1.5 mm pitch: per family k = E_f π d²/4 / (pitch sin α) = 6.3e5 N/m, ~1100
times the wall's μ t.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import fsolve

from femcheck.geometry import ClosedTube
from femcheck.mesh import build_mesh
from femcheck.point import module_materials, solve_point
from femcheck.winding import FibreWinding, fibre_stress

E = 0.475e6
MU = E / 3.0  # incompressible
TUBE = ClosedTube(inner_radius=0.004, outer_radius=0.0075, length=0.06, cap_thickness=0.004)
THREAD = {"pitch": 1.5e-3, "fibre_diameter": 2.0e-4, "fibre_modulus": 3.0e10}


def wound(angle_deg: float, toe_strain: float = 0.0):
    return module_materials(TUBE, E, 0.5, density=0.0, hoop_modulus=None,
                            winding={**THREAD, "angle": math.radians(angle_deg),
                                     "toe_strain": toe_strain})


@pytest.fixture(scope="module")
def tube_mesh():
    return build_mesh(TUBE, 0.0035, half=True)


def mid_stretches(mesh, result) -> tuple[float, float, float]:
    """Inner and outer hoop stretch and axial stretch at mid-length (vertex averages)."""
    X = mesh.p.T
    rho = np.hypot(X[:, 0], X[:, 1])
    z_mid = -TUBE.length / 2
    middle = np.abs(X[:, 2] - z_mid) < 0.1 * TUBE.length
    hoop = []
    for radius in (TUBE.inner_radius, TUBE.outer_radius):
        on = middle & (np.abs(rho - radius) < 1e-9)
        u_r = np.mean((result.displacement[on, 0] * X[on, 0]
                       + result.displacement[on, 1] * X[on, 1]) / rho[on])
        hoop.append(1.0 + u_r / radius)
    # axial stretch between the vertex layers nearest to z_mid +- 10 mm
    z = []
    for target in (z_mid + 0.01, z_mid - 0.01):
        layer = np.abs(X[:, 2] - X[np.argmin(np.abs(X[:, 2] - target)), 2]) < 1e-9
        z.append((X[layer, 2].mean(), (X[layer, 2] + result.displacement[layer, 2]).mean()))
    axial = (z[0][1] - z[1][1]) / (z[0][0] - z[1][0])
    return hoop[0], hoop[1], axial


def hoop_wound_state(p: float, k: float) -> tuple[float, float, float]:
    """Exact (inner hoop stretch, outer hoop stretch, axial stretch) of the closed tube under
    pressure p [Pa] with a hoop winding of stiffness k [N/m] (both families) at its outer
    radius B.

    Incompressible wall: a material radius R goes to r with r² = b² - (B² - R²) / λz. Radial
    balance: σr(a) = -p and σr(b) = -q, σr' = μ (λθ² - λr²) / r; the membrane's virtual work
    gives q b λz = k E λb with its Green strain E = (λb² - 1) / 2 (W = k E² / 2 per reference
    area). Axial balance (closed ends, hoop fibres carry no axial force): ∫ σzz 2π r dr = p π
    a², σzz = σr + μ (λz² - λr²).
    """
    A, B = TUBE.inner_radius, TUBE.outer_radius

    def equations(v):
        axial, outer = v
        b = outer * B
        a = math.sqrt(b * b - (B * B - A * A) / axial)

        def hoop(r):
            return r / math.sqrt(B * B - axial * (b * b - r * r))

        def dsr(r):
            return MU * (hoop(r) ** 2 - 1.0 / (hoop(r) * axial) ** 2) / r

        def sigma_r(r):
            return -p + quad(dsr, a, r, epsabs=0, epsrel=1e-12)[0]

        green = 0.5 * (outer * outer - 1.0)
        contact = k * max(green, 0.0) * outer / (b * axial)
        def sigma_zz(r):
            return sigma_r(r) + MU * (axial**2 - 1.0 / (hoop(r) * axial) ** 2)

        force = 2.0 * math.pi * quad(lambda r: sigma_zz(r) * r, a, b, epsabs=0,
                                     epsrel=1e-11)[0]
        return [(sigma_r(b) + contact) / p, (force - p * math.pi * a * a) / (p * A * A)]

    axial, outer = fsolve(equations, [1.1, 1.0001], xtol=1e-13)
    b = outer * B
    inner = math.sqrt(b * b - (B * B - A * A) / axial) / A
    return inner, float(outer), float(axial)


def test_a_hoop_winding_holds_the_wall_and_the_tube_lengthens(tube_mesh):
    """p = 0.4 μ (past the free tube's 0.396 μ at inner stretch 1.5): the outer wall stays at
    the winding radius to its fibres' strain, the bore dilates only as the tube lengthens.
    Inner hoop and axial stretch within 0.5 % (the bound of the free-inflation check, which
    leaves 0.2-0.3 % of discretisation and cap effects at this mesh); the outer wall's hoop
    strain within 25 % of its 2e-4 (a quarter of the thread's strain: the wall is a P2
    surface of 3.5 mm facets; the free tube's outer wall would move 1.2e-1)."""
    materials = wound(90.0)
    k = 2.0 * materials.winding.stiffness_per_width  # the two families coincide at 90 degrees
    p = 0.4 * MU
    inner, outer, axial = hoop_wound_state(p, k)
    result = solve_point(tube_mesh, TUBE, materials, chamber_pressures=(p,))
    assert result.converged, result.reason
    fem_inner, fem_outer, fem_axial = mid_stretches(tube_mesh, result)
    print(f"inner {fem_inner:.5f} / {inner:.5f}, outer {fem_outer:.6f} / {outer:.6f}, "
          f"axial {fem_axial:.5f} / {axial:.5f}, {result.newton_iterations} iterations")
    assert fem_inner == pytest.approx(inner, rel=5e-3)
    assert fem_axial == pytest.approx(axial, rel=5e-3)
    assert fem_outer - 1.0 == pytest.approx(outer - 1.0, rel=0.25)


@pytest.fixture(scope="module")
def axial_strain(tube_mesh):
    """Mid-length axial strain [-] at p = 0.02 μ by winding angle [deg] (toe 1e-3), solved on
    first use."""
    solved: dict[float, float] = {}

    def at(angle_deg: float) -> float:
        if angle_deg not in solved:
            result = solve_point(tube_mesh, TUBE, wound(angle_deg, 1e-3),
                                 chamber_pressures=(0.02 * MU,))
            assert result.converged, result.reason
            solved[angle_deg] = mid_stretches(tube_mesh, result)[2] - 1.0
        return solved[angle_deg]

    return at


NEUTRAL_DEG = math.degrees(math.atan(math.sqrt(2.0)))


@pytest.mark.parametrize(("angle_deg", "sign"), [(90.0, 1.0), (30.0, -1.0)])
def test_the_helix_angle_sets_the_sign_of_the_elongation(axial_strain, angle_deg, sign):
    """Inextensible fibres at ±α on radius b keep (λz cos α)² + (λb sin α)² = 1, so
    dλb = -cot²α dλz, and the bore volume (π b² L minus the constant wall volume) grows with
    (1 - 2 cot²α) dλz: above the neutral angle arctan √2 = 54.7° pressure lengthens the tube,
    below it shortens it (a McKibben muscle)."""
    assert sign * axial_strain(angle_deg) > 1e-4


def test_at_the_neutral_angle_the_tube_keeps_its_length(axial_strain):
    """At α = arctan √2 the pressure does no work on the fibre-constrained mode to first order:
    the tube's axial strain is set by the thread's compliance only, below 1 % of the hoop
    winding's (the wall's μ t is ~1/1100 of the thread's k)."""
    print(f"axial strain {axial_strain(NEUTRAL_DEG):.3e} at 54.7 deg, "
          f"{axial_strain(90.0):.3e} at 90 deg")
    assert abs(axial_strain(NEUTRAL_DEG)) < 1e-2 * axial_strain(90.0)


def test_the_thread_law_is_tension_only_with_a_continuous_tangent():
    """φ' = 0 when slack, E²/(2 e_t) in the toe, E - e_t/2 beyond; φ'' is continuous at 0 and
    e_t (central differences of φ' equal φ'')."""
    toe = 1e-3
    strain = np.array([-1e-2, 0.0, 0.25e-3, toe, 4e-3])
    stress, slope = fibre_stress(strain, toe)
    np.testing.assert_allclose(stress, [0.0, 0.0, 0.25e-3**2 / (2 * toe), toe / 2, 4e-3 - toe / 2],
                               rtol=1e-14, atol=0)
    step = 1e-9
    up, _ = fibre_stress(strain + step, toe)
    down, _ = fibre_stress(strain - step, toe)
    np.testing.assert_allclose((up - down) / (2 * step), slope, rtol=0, atol=1e-6)


def test_the_stiffness_follows_from_what_a_designer_measures():
    """k = E_f π d² / 4 / (pitch sin α): fibres 1 / (pitch sin α) per metre across them."""
    winding = FibreWinding(angle=math.radians(60.0), pitch=2e-3, fibre_diameter=3e-4,
                           fibre_modulus=5e10, toe_strain=0.0, centres=((0.0, 0.0),),
                           radius=0.01)
    expected = 5e10 * math.pi * (1.5e-4) ** 2 / (2e-3 * math.sin(math.radians(60.0)))
    assert winding.stiffness_per_width == pytest.approx(expected, rel=1e-14)
