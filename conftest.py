"""Doctests that run a dynamics simulation belong to the slow tier (see pyproject's markers):
the first call compiles the dynamics kernels, which takes minutes from a fresh clone.

Every test runs with a user cache of the session's own (``$XDG_CACHE_HOME``): commands that
keep files there (``softreach inverse CONFIG``'s run folder, a mesh cache) never touch the
user's."""

import pytest

SLOW_DOCTESTS = ("rodsim/dynamics.py",)
#: The functions of those modules whose examples run a simulation.
SIMULATING = ("simulate", "integrate")


def pytest_collection_modifyitems(items):
    for item in items:
        if item.nodeid.startswith(SLOW_DOCTESTS) and any(n in item.name for n in SIMULATING):
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session", autouse=True)
def _session_user_cache(tmp_path_factory):
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("xdg-cache")))
        yield
