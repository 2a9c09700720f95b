"""Run the FEM tests on the portable solver: ``SOFTREACH_FEM_SOLVER=superlu pytest tests/femcheck``.

With that variable every ``linear_solver = "auto"`` in this process (femcheck's default and the
config's) takes SuperLU, as on a machine without MKL; tests that ask for PARDISO by name still
get it. The resume test then writes ``linear_solver = "superlu"`` into the config of its
``softreach validate`` subprocess.
"""

from __future__ import annotations

import os

import pytest

import femcheck.solver


@pytest.fixture(autouse=True, scope="session")
def portable_solver_when_asked():
    """SuperLU for every "auto" solver when ``SOFTREACH_FEM_SOLVER=superlu``."""
    if os.environ.get("SOFTREACH_FEM_SOLVER") != "superlu":
        yield
        return
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(femcheck.solver, "pardiso_available", lambda: False)
        yield
