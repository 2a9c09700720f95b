"""rodsim's public surface: the typed options and the result vocabularies, importable without
compiled code (a configuration imports them), and checked where they are used."""

import subprocess
import sys

import numpy as np
import pytest

from rodsim import Module, Rod, Section, SolverSettings

LIGHT = (
    "import sys\n"
    "from rodsim import Actuation, Constitutive, CriticalKind, Solution, SolverMethod, Status\n"
    "from rodsim.status import critical_flag_attributes, flag_attributes\n"
    "loaded = sorted(m for m in sys.modules if m.split('.')[0] == 'numba')\n"
    "assert not loaded, loaded\n"
)


def test_the_typed_options_and_vocabularies_import_without_numba():
    done = subprocess.run([sys.executable, "-c", LIGHT], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_an_unknown_solver_method_is_refused():
    with pytest.raises(ValueError, match="unknown solver method 'shootin'"):
        SolverSettings(method="shootin")


def test_the_rest_tip_is_the_last_node_of_the_straight_rod():
    section = Section.isotropic(bending=1.0, torsion=1.0, axial=1.0, shear=1.0, linear_density=1.0)
    rod = Rod((Module(0.05, 5, section), Module(0.03, 3, section)), base_position=[0.1, 0, 0])
    assert rod.rest_tip.shape == (3,)
    assert np.allclose(rod.rest_tip, [0.1, 0.0, -0.08], rtol=0, atol=1e-15)
    assert (rod.rest_tip == rod.reference_positions[-1]).all()
