"""The base of every scenario section and the constrained number types the sections share.

A section is plain, frozen, strictly typed data (no string or bool where a number is expected, no
unknown field, no NaN or infinity): what a scenario file gives, validated once when it loads. Each
loop stage defines its own section beside its kernels (:mod:`marinesmc.stages`); the scenario schema
(:mod:`marinesmc.scenario.schema`) puts them together.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

#: a number > 0 (its unit is the field's)
PosFloat = Annotated[float, Field(gt=0)]
#: an integer >= 0 (a count: samples, steps)
NonNegInt = Annotated[int, Field(ge=0)]


class Section(BaseModel):
    """A scenario section: strict (no coercion), frozen, no unknown fields, finite numbers only."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True, strict=True, frozen=True)
