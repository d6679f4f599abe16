"""The field types shared by the scenario models: strict, finite numbers and the frozen base model.

Numbers are strict: a boolean or a quoted string where a number is expected is refused, and
every float must be finite. Integers accept an integral float (``2.0``), not ``2.5``.
"""

from __future__ import annotations

from typing import Annotated, Any

from annotated_types import Ge, Gt, Le
from pydantic import AllowInfNan, BaseModel, BeforeValidator, ConfigDict, Field

from .errors import short_repr

__all__ = [
    "Count",
    "Model",
    "NonNegativeInt",
    "NonNegativeNum",
    "NonNegativePair",
    "NonPositiveNum",
    "Num",
    "Pair",
    "PositiveNum",
    "UnitNum",
]


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, str):
        return f"a string ({short_repr(value)}; write numbers without quotes)"
    return f"{type(value).__name__} {short_repr(value)}"


def _number(value: Any) -> Any:
    """Refuse booleans and text before pydantic would turn them into numbers."""
    if isinstance(value, (bool, str, bytes, bytearray)):
        raise ValueError(f"expected a number, got {_kind(value)}")
    return value


def _name(value: Any) -> Any:
    if isinstance(value, str):
        if any(ord(ch) < 32 or ord(ch) == 127 for ch in value):
            raise ValueError("must not contain control characters (newlines, tabs, ...)")
        if value.strip(". /") == "":
            raise ValueError(f"must name something, got {short_repr(value)}")
    return value


#: A finite float; a YAML integer is accepted, a boolean or a string is not.
Num = Annotated[float, BeforeValidator(_number), AllowInfNan(False)]
PositiveNum = Annotated[Num, Gt(0)]
NonNegativeNum = Annotated[Num, Ge(0)]
NonPositiveNum = Annotated[Num, Le(0)]
#: A positive integer (a float with an integral value such as ``2.0`` is accepted); sizes are
#: indexed with int64, so one beyond it has no meaning.
Count = Annotated[int, BeforeValidator(_number), Gt(0), Le(2**63 - 1)]
Pair = Annotated[tuple[Num, Num], Field(description="[x, y]")]
NonNegativePair = tuple[NonNegativeNum, NonNegativeNum]
#: A number in [0, 1].
UnitNum = Annotated[Num, Ge(0), Le(1)]
#: An integer ≥ 0 (an integral float is accepted).
NonNegativeInt = Annotated[int, BeforeValidator(_number), Ge(0), Le(2**63 - 1)]


class Model(BaseModel):
    """Every scenario section: unknown keys are errors, values frozen and finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
