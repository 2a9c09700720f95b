import numpy as np
import pytest

from rodsim import Module, Rod, Section, SolverSettings, frame_from_direction

#: The default module of the study (embedded default config), stated here as a test input.
DEFAULT_MODULE = dict(
    count=3,
    inner_radius=0.004,
    outer_radius=0.0075,
    offset=0.0113,
    youngs_modulus=4.75e5,
    poisson_ratio=0.49,
    density=1100.0,
)
#: The second-order discrete rod, for tests of that scheme itself.
DISCRETE = SolverSettings(method="discrete")
#: The shooting solver with the discrete tangent's inertia for every state (the reference the
#: conjugate-point certificate is checked against), for tests of the tangent's margin.
TANGENT = SolverSettings(certificate="tangent")
#: The default robot's bending (EI 0.01476 N m^2) with its out-of-plane modes made stiff:
#: pressurised far past the study, its planar over-curled state folds back near Fc = 55.8 N (a
#: limit point).
PLANAR_SECTION = Section(
    bend_twist=[100 * 0.01476, 0.01476, 1.0],
    shear_stretch=[37.5, 37.5, 180.2],
    linear_density=0.4,
    chamber_positions=[[-0.0113, 0.0]],
)
HORIZONTAL = frame_from_direction(np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))


def uniform_rod(
    elements: int,
    length: float = 1.0,
    bending: float = 1.0,
    axial: float = 1e12,
    shear: float = 1e12,
    density: float = 1.0,
    constitutive: str = "linear",
    horizontal: bool = False,
) -> Rod:
    """A one-module rod; inextensible and unshearable unless told otherwise."""
    section = Section.isotropic(
        bending=bending, torsion=bending, axial=axial, shear=shear, linear_density=density
    )
    frame = HORIZONTAL if horizontal else frame_from_direction(np.array([0.0, 0.0, -1.0]))
    return Rod(
        (Module(length, elements, section),), base_directors=frame, constitutive=constitutive
    )


@pytest.fixture
def make_rod():
    return uniform_rod
