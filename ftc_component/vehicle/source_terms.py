"""The terms of a vehicle's model as Python source of float literals, for compiled fast paths."""

from __future__ import annotations

import math

from ..errors import ConfigurationError

__all__ = ["linear_form", "damping_term"]


def linear_form(terms) -> str:
    """``c1*x1 + c2*x2 + ...`` of the ``(coefficient, factor)`` pairs whose coefficient
    is not exactly 0, each coefficient written as its exact ``repr`` (``x`` alone for 1);
    ``0.0`` when none.

    The controller's fast step and the Python plant's field compile their model terms
    from these (only float reprs and the caller's fixed factor names enter the source).

    Raises
    ------
    ConfigurationError
        If a coefficient is not finite.
    """
    parts = []
    for coef, factor in terms:
        c = float(coef)
        if c == 0.0:
            continue
        if not math.isfinite(c):
            msg = f"the model has a non-finite coefficient {c!r} ({factor})"
            raise ConfigurationError(msg)
        parts.append(factor if c == 1.0 else f"{c!r} * {factor}")
    return " + ".join(parts) if parts else "0.0"


def damping_term(quad: float, lin: float, x: str) -> str:
    """``(quad |x| + lin) x`` with the coefficients that are exactly 0 left out (``""``: both).

    Raises
    ------
    ConfigurationError
        If a coefficient is not finite.
    """
    for c in (quad, lin):
        if not math.isfinite(c):
            msg = f"the model has a non-finite damping coefficient {c!r} ({x})"
            raise ConfigurationError(msg)
    if quad != 0.0 and lin != 0.0:
        return f"({quad!r} * abs({x}) + {lin!r}) * {x}"
    if quad != 0.0:
        return f"{quad!r} * abs({x}) * {x}"
    if lin != 0.0:
        return f"{lin!r} * {x}"
    return ""
