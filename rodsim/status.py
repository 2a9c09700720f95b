"""The one status vocabulary of the rod solver: how a load case ended."""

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
        return _MESSAGES[self]

    @property
    def converged(self) -> bool:
        """Whether the case reached equilibrium within the tolerance."""
        return self is Status.CONVERGED


_MESSAGES = {
    Status.CONVERGED: "converged",
    Status.MAX_ITERATIONS: "Newton reached its iteration limit at the smallest load step",
    Status.LINE_SEARCH: "line search found no decrease at the smallest load step",
    Status.SINGULAR: "singular tangent (a fold or bifurcation point)",
    Status.NO_STRETCH: "tension beyond what the stretch law can balance",
    Status.NOT_FINITE: "non-finite residual",
}


def flag_attributes() -> dict[str, object]:
    """CF-convention ``flag_values`` / ``flag_meanings`` for a stored status variable."""
    return {
        "flag_values": [int(s) for s in Status],
        "flag_meanings": " ".join(s.name.lower() for s in Status),
    }
