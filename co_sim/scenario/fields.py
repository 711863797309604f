"""The validated field types scenario and vehicle files share (pydantic annotations)."""

from __future__ import annotations

from typing import Annotated

from pydantic import ConfigDict, Field

__all__ = ["STRICT", "PositiveFloat", "NonNegFloat", "FiniteFloat"]

# pydantic is used for validation because it gives, for free, what a scenario or
# vehicle file needs: unknown keys rejected (extra="forbid"), strict types (no "1"
# for 1), and an error location naming the offending key (e.g. ``faults.0.thruster``).
STRICT = ConfigDict(extra="forbid", strict=True, frozen=True)
"""The model configuration of every file table."""

PositiveFloat = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
