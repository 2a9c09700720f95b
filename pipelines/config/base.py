"""The building blocks of every config section: strict scalars and the strict model base.

Strict scalars: a TOML string ("yes", "3") is refused where a number or a boolean is expected,
a float (2.0) where a whole number is, and a boolean where a number is. An int is accepted
where a float is (``length = 1`` is one metre): pydantic's strict float takes ints (but not
bools) and returns a float.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field
from pydantic import Strict as StrictType

from pipelines.errors import UserError

Float = Annotated[float, StrictType()]
Int = Annotated[int, StrictType()]
Bool = Annotated[bool, StrictType()]
PositiveFloat = Annotated[Float, Field(gt=0, allow_inf_nan=False)]
NonNegativeFloat = Annotated[Float, Field(ge=0, allow_inf_nan=False)]
FiniteFloat = Annotated[Float, Field(allow_inf_nan=False)]
PoissonRatio = Annotated[Float, Field(gt=-1.0, lt=0.5)]
Vector = tuple[FiniteFloat, FiniteFloat, FiniteFloat]

#: How far from 1 the length of a direction may be (a unit vector written with ~10 digits).
UNIT_TOLERANCE = 1e-9


class Strict(BaseModel):
    """Base of every section: unknown keys are errors (a typo must not pass silently)."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def check_unit(key: str, vector: tuple[float, float, float]) -> None:
    """UserError under ``key`` unless ``vector`` has length 1 within :data:`UNIT_TOLERANCE`.

    Examples
    --------
    >>> check_unit("load.direction", (0.6, 0.0, -0.8))
    >>> check_unit("load.direction", (0.0, 0.0, -2.0))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pipelines.errors.UserError: load.direction = [0.0, 0.0, -2.0]: a unit vector (... length 2)
    """
    length = math.hypot(*vector)  # no overflow warning for huge components
    if not abs(length - 1.0) <= UNIT_TOLERANCE:
        raise UserError(
            key,
            list(vector),
            f"a unit vector (length 1 within {UNIT_TOLERANCE:g}; "
            f"this one has length {length:.12g})",
        )
