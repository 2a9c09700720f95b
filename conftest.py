"""Doctests that run a dynamics simulation belong to the slow tier (see pyproject's markers):
the first call compiles the dynamics kernels, which takes minutes from a fresh clone."""

import pytest

SLOW_DOCTESTS = ("rodsim/dynamics.py",)


def pytest_collection_modifyitems(items):
    for item in items:
        if item.nodeid.startswith(SLOW_DOCTESTS) and "simulate" in item.name:
            item.add_marker(pytest.mark.slow)
