"""The terms of a vehicle's model as Python source of float literals, for compiled fast paths."""

from __future__ import annotations

import math

from ..errors import ConfigurationError
from .description import Vehicle
from .model import restoring_arms

__all__ = ["linear_form", "damping_term", "kirchhoff_terms", "restoring_terms"]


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


def kirchhoff_terms(nu: tuple[str, ...], momentum: tuple[str, ...]) -> tuple[str, ...]:
    """The six components of ``C(nu) nu`` in Kirchhoff's form, ``[n2 x a; n1 x a + n2 x b]``,
    as expressions of the names of ``nu`` (6) and of the momentum ``(a; b) = M nu`` (6)
    (:func:`~ftc_component.vehicle.model.kirchhoff_coriolis_matrix`)."""
    u, v, w, p, q, r = nu
    a1, a2, a3, b1, b2, b3 = momentum
    return (
        f"{q} * {a3} - {r} * {a2}",
        f"{r} * {a1} - {p} * {a3}",
        f"{p} * {a2} - {q} * {a1}",
        f"{v} * {a3} - {w} * {a2} + {q} * {b3} - {r} * {b2}",
        f"{w} * {a1} - {u} * {a3} + {r} * {b1} - {p} * {b3}",
        f"{u} * {a2} - {v} * {a1} + {p} * {b2} - {q} * {b1}",
    )


def restoring_terms(vehicle: Vehicle) -> tuple[tuple[tuple[float, str], ...], ...]:
    """Fossen's ``g(eta)`` of ``vehicle`` as six :func:`linear_form` term lists, in the
    factors ``cf, sf, ct, st`` (the cosines and sines of roll and pitch) and the numbers
    of :func:`~ftc_component.vehicle.model.restoring_arms`."""
    net, ax, ay, az = restoring_arms(vehicle)
    return (
        ((net, "st"),),
        ((-net, "ct * sf"),),
        ((-net, "ct * cf"),),
        ((-ay, "ct * cf"), (az, "ct * sf")),
        ((az, "st"), (ax, "ct * cf")),
        ((-ax, "ct * sf"), (-ay, "st")),
    )
