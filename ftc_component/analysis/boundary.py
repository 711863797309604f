"""Stability boundaries: bisection between a stable and an unstable value of a parameter."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["bisect_stability_boundary"]


def bisect_stability_boundary(
    is_stable: Callable[[float], bool], stable: float, unstable: float, rtol: float
) -> float:
    """The value where ``is_stable`` turns false, between ``stable`` and ``unstable``.

    Halves the bracket ``[stable, unstable]`` (``is_stable(stable)`` true,
    ``is_stable(unstable)`` false, ``0 < stable < unstable``) until its width is at
    most ``rtol`` times its upper end, and returns the bracket's midpoint.
    """
    lo, hi = stable, unstable
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if is_stable(mid):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
