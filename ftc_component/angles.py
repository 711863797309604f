"""Angles: wrapping to (-pi, pi] and the radian-degree factor, for scalars and arrays."""

from __future__ import annotations

import math

__all__ = ["DEG_PER_RAD", "wrap_angle"]

DEG_PER_RAD = 180.0 / math.pi
"""Degrees per radian: ``angle_deg = angle_rad * DEG_PER_RAD``."""

_TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """``angle`` (rad) wrapped to (-pi, pi].

    Works on a float (plain float arithmetic, the controller's hot path) and
    elementwise on a numpy array (``%`` is the floored modulo in both).
    """
    return math.pi - (math.pi - angle) % _TWO_PI
