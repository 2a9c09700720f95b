"""User-facing errors: one line, naming the key, the value and what is allowed."""

from __future__ import annotations


class UserError(Exception):
    """A mistake in the user's input. The CLI prints it as one line and exits with code 2.

    Parameters
    ----------
    key : str
        Dotted name of the offending input, e.g. ``robot.chambers.inner_radius`` or ``--order``.
    value : object
        The value the user gave.
    allowed : str
        What would have been accepted, in words.
    """

    def __init__(self, key: str, value: object, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key} = {value!r}: {allowed}")


class Interrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM) stopped a stage; ``kept`` says truthfully what work survives.

    The CLI prints ``kept`` and exits with code 130.
    """

    def __init__(self, kept: str) -> None:
        self.kept = kept
        super().__init__(kept)
