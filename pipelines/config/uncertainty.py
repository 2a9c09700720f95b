"""``[uncertainty]``: the robot's uncertain inputs, and how many samples carry them to the
results.

The inputs are a calibration's (``from = "DIR/calibration.json"``: its parameters' covariance)
and any numeric config key by its dotted name with a distribution::

    [uncertainty]
    from = "runs/cal/calibration.json"
    samples = 256
    "robot.material.density" = { lognormal = [1100.0, 1.05] }   # median, geometric sd
    "robot.chambers.offset" = { uniform = [0.011, 0.0116] }      # m
    "robot.bending_gain" = { normal = [1.0, 0.02] }              # mean, sd

The samples are scrambled Sobol points (``seed``) through each input's inverse distribution
(:mod:`pipelines.uncertainty`).
"""

from __future__ import annotations

from typing import Annotated

from pydantic import ConfigDict, Field, model_validator

from pipelines.config.base import FiniteFloat, Float, Int, PositiveFloat, Strict
from pipelines.errors import UserError

__all__ = ["Distribution", "Uncertainty"]


class Distribution(Strict):
    """One uncertain input: ``normal = [mean, sd]``, ``uniform = [low, high]`` or
    ``lognormal = [median, factor]`` (the factor is ``exp(sd)`` of its logarithm: a 1.05 factor
    is about 5 % scatter); exactly one of them."""

    normal: tuple[FiniteFloat, PositiveFloat] | None = None
    uniform: tuple[FiniteFloat, FiniteFloat] | None = None
    lognormal: tuple[PositiveFloat, Annotated[Float, Field(gt=1.0, allow_inf_nan=False)]] | None = (
        None)

    @model_validator(mode="after")
    def _one(self) -> Distribution:
        given = [k for k in ("normal", "uniform", "lognormal") if getattr(self, k) is not None]
        if len(given) != 1:
            raise UserError("uncertainty", self.model_dump(exclude_none=True),
                            "one of normal = [mean, sd], uniform = [low, high], lognormal = "
                            "[median, factor > 1]")
        if self.uniform is not None and not self.uniform[0] < self.uniform[1]:
            raise UserError("uncertainty", list(self.uniform), "uniform = [low, high], low < high")
        return self


class Uncertainty(Strict):
    """``[uncertainty]`` (see the module notes): the calibration ``from`` (a path, from the
    working folder), ``samples`` (a power of two: Sobol points balance in 2^m), ``seed``,
    ``level`` (of the bands), and dotted config keys with their :class:`Distribution`."""

    model_config = ConfigDict(extra="allow", frozen=True, populate_by_name=True)
    __pydantic_extra__: dict[str, Distribution] = Field(init=False)

    source: str | None = Field(None, alias="from")
    samples: Annotated[Int, Field(ge=8, le=65536)] = 256
    seed: Annotated[Int, Field(ge=0)] = 0
    level: Annotated[Float, Field(gt=0.5, lt=1.0)] = 0.95

    @model_validator(mode="after")
    def _samples(self) -> Uncertainty:
        if self.samples & (self.samples - 1):
            raise UserError("uncertainty.samples", self.samples,
                            "a power of two, e.g. 256 (Sobol points balance in 2^m)")
        if self.source is None and not self.inputs():
            raise UserError("uncertainty", {}, "from = a calibration.json, or dotted config "
                            "keys with a distribution")
        return self

    def inputs(self) -> dict[str, Distribution]:
        """The given distributions by dotted config key, in the order written."""
        return dict(self.__pydantic_extra__ or {})

    def describe(self) -> dict[str, object]:
        """What is uncertain, as written (for result files)."""
        return {"from": self.source, "samples": self.samples, "seed": self.seed,
                "level": self.level,
                **{k: d.model_dump(exclude_none=True) for k, d in self.inputs().items()}}
