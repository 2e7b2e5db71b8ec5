"""Field types shared by every section of the robot-file format (schema.py, study.py, the actuator kinds).

Numbers are strict so that quoted numbers ("1.5") and booleans are type errors instead of being
silently coerced; ints are still accepted. Non-finite values are refused by :class:`Frozen`'s
config. A *per joint* value is one number for every joint or a list of one per moving joint
(:func:`expand` turns either into a tuple).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Union

from pydantic import BaseModel, ConfigDict, Field, Strict, model_validator

Real = Annotated[float, Strict()]
Vec3 = tuple[Real, Real, Real]
Positive = Annotated[float, Strict(), Field(gt=0)]
NonNegative = Annotated[float, Strict(), Field(ge=0)]
Fraction = Annotated[float, Strict(), Field(ge=0, lt=1)]
UnitInterval = Annotated[float, Strict(), Field(gt=0, le=1)]
Share = Annotated[float, Strict(), Field(ge=0, le=1)]
PerJointReal = Union[Real, list[Real]]
PerJointPositive = Union[Positive, list[Positive]]
PerJointNonNegative = Union[NonNegative, list[NonNegative]]
PerJointFraction = Union[Fraction, list[Fraction]]


class Frozen(BaseModel):
    """Base of every model: immutable, no unknown keys, only finite numbers."""

    # allow_inf_nan=False: YAML's .nan/.inf would otherwise pass gt=0 checks (inf) or
    # propagate into generated C constants.
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False, allow_inf_nan=False)


class Range(Frozen):
    """An input range [min, max]; the command is saturated to it."""

    min: Real = Field(description="lower bound")
    max: Real = Field(description="upper bound")

    @model_validator(mode="after")
    def _ordered(self) -> "Range":
        if not self.min < self.max:
            raise ValueError(f"min {self.min} is not below max {self.max}")
        return self


def expand(value: float | Sequence[float], n: int) -> tuple[float, ...]:
    """A scalar or a per-joint list, as a tuple of n floats.

    The schema has already checked list lengths; the check here guards direct callers.
    """
    if isinstance(value, (int, float)):
        return (float(value),) * n
    if len(value) != n:
        raise ValueError(f"has {len(value)} values, expected {n} (one per joint)")
    return tuple(float(v) for v in value)
