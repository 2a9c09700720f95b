"""The rod solver's vocabularies of stored integers: how a load case ended (:class:`Status`),
which test certified its stability (:class:`StabilityTest`) and which critical point was
crossed on the way to it (:class:`CriticalKind`)."""

from __future__ import annotations

import enum


class Status(enum.IntEnum):
    """Outcome of one static solve; the integer is what result files store.

    Examples
    --------
    >>> Status.CONVERGED.message
    'converged'
    >>> Status(3).name, Status(3).message
    ('SINGULAR', 'singular tangent (a fold or bifurcation point)')
    """

    CONVERGED = 0
    MAX_ITERATIONS = 1
    LINE_SEARCH = 2
    SINGULAR = 3
    NO_STRETCH = 4
    NOT_FINITE = 5

    @property
    def message(self) -> str:
        """What the status means, in words."""
        return _STATUS_MESSAGES[self]

    @property
    def converged(self) -> bool:
        """Whether the case reached equilibrium within the tolerance."""
        return self is Status.CONVERGED


class StabilityTest(enum.IntEnum):
    """The test that decided a state's stability; the integer is what result files store.

    Examples
    --------
    >>> StabilityTest(1).name
    'CONJUGATE_POINTS'
    >>> StabilityTest(1).message
    'no conjugate point along the rod (Jacobi fields of the shooting solution)'
    """

    NONE = 0
    CONJUGATE_POINTS = 1
    DISCRETE_TANGENT = 2
    TANGENT_FALLBACK = 3

    @property
    def message(self) -> str:
        """What the test was, in words."""
        return _TEST_MESSAGES[self]


class CriticalKind(enum.IntEnum):
    """The critical point crossed on the way from one case of a path to the next; the integer
    is what result files store.

    Examples
    --------
    >>> CriticalKind(2).name, CriticalKind(2).message
    ('LIMIT_POINT', 'limit point (the branch folds back; the rod snaps)')
    """

    NONE = 0
    BIFURCATION = 1
    LIMIT_POINT = 2

    @property
    def message(self) -> str:
        """What the kind means, in words."""
        return _KIND_MESSAGES[self]


# one table per enum: members of two IntEnums with equal values are equal dict keys
_STATUS_MESSAGES = {
    Status.CONVERGED: "converged",
    Status.MAX_ITERATIONS: "Newton reached its iteration limit at the smallest load step",
    Status.LINE_SEARCH: "line search found no decrease at the smallest load step",
    Status.SINGULAR: "singular tangent (a fold or bifurcation point)",
    Status.NO_STRETCH: "tension beyond what the stretch law can balance",
    Status.NOT_FINITE: "non-finite residual",
}
_TEST_MESSAGES = {
    StabilityTest.NONE: "not tested (not converged, or stability not checked)",
    StabilityTest.CONJUGATE_POINTS: (
        "no conjugate point along the rod (Jacobi fields of the shooting solution)"
    ),
    StabilityTest.DISCRETE_TANGENT: "inertia of the discrete tangent stiffness",
    StabilityTest.TANGENT_FALLBACK: (
        "inertia of the discrete tangent stiffness: the conjugate-point test was near zero, "
        "found a conjugate point or did not resolve the rod"
    ),
}
_KIND_MESSAGES = {
    CriticalKind.NONE: "no critical point",
    CriticalKind.BIFURCATION: "bifurcation (stability lost on a branch that goes on)",
    CriticalKind.LIMIT_POINT: "limit point (the branch folds back; the rod snaps)",
}


def _flags(codes: type[enum.IntEnum]) -> dict[str, object]:
    return {
        "flag_values": [int(code) for code in codes],
        "flag_meanings": " ".join(code.name.lower() for code in codes),
    }


def flag_attributes() -> dict[str, object]:
    """CF-convention ``flag_values`` / ``flag_meanings`` for a stored :class:`Status` variable.

    Examples
    --------
    >>> flag_attributes()["flag_values"]
    [0, 1, 2, 3, 4, 5]
    """
    return _flags(Status)


def stability_test_flag_attributes() -> dict[str, object]:
    """CF-convention ``flag_values`` / ``flag_meanings`` for a stored :class:`StabilityTest`
    variable.

    Examples
    --------
    >>> stability_test_flag_attributes()["flag_meanings"]
    'none conjugate_points discrete_tangent tangent_fallback'
    """
    return _flags(StabilityTest)


def critical_flag_attributes() -> dict[str, object]:
    """CF-convention ``flag_values`` / ``flag_meanings`` for a stored :class:`CriticalKind`
    variable.

    Examples
    --------
    >>> critical_flag_attributes()
    {'flag_values': [0, 1, 2], 'flag_meanings': 'none bifurcation limit_point'}
    """
    return _flags(CriticalKind)
