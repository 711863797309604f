"""The validated field types scenario and vehicle files share (pydantic annotations)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Annotated

from pydantic import ConfigDict, Field, ValidationError

__all__ = [
    "STRICT",
    "PositiveFloat",
    "NonNegFloat",
    "FiniteFloat",
    "dotted_location",
    "format_validation_error",
]

# pydantic is used for validation because it gives, for free, what a scenario or
# vehicle file needs: unknown keys rejected (extra="forbid"), strict types (no "1"
# for 1), and an error location naming the offending key (e.g. ``faults.0.thruster``).
STRICT = ConfigDict(extra="forbid", strict=True, frozen=True)
"""The model configuration of every file table."""

PositiveFloat = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]


def dotted_location(loc: tuple) -> str:
    """An error's key as written in the file: ``faults.0.thruster``."""
    return ".".join(str(part) for part in loc) or "(top level)"


def format_validation_error(
    exc: ValidationError,
    what: str,
    origin: str,
    location: Callable[[tuple], str] = dotted_location,
) -> str:
    """One line naming every offending key: ``invalid <what> <origin>: key: reason; ...``."""
    lines = []
    for err in exc.errors():
        text = err["msg"]
        if err["type"] == "extra_forbidden":
            text = "unknown key"
        elif text.startswith("Value error, "):
            text = text[len("Value error, ") :]
        lines.append(f"{location(err['loc'])}: {text}")
    return f"invalid {what} {origin}: " + "; ".join(lines)
