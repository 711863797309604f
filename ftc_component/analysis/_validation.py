"""Argument checks shared by the linear-analysis modules (package-internal)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ConfigurationError
from ..parameters import N_DOF

__all__ = ["as_axis_vector", "validate_gains", "validate_positive", "validate_delay"]


def as_axis_vector(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as 6 positive finite floats, one per task axis (a scalar is broadcast).

    Raises
    ------
    ConfigurationError
        If ``value`` is not numeric, not of 6 values, or not finite and > 0.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        msg = f"{name} must be 6 numbers (one per task axis) or one number, got {value!r}"
        raise ConfigurationError(msg) from None
    if arr.shape == ():
        arr = np.full(N_DOF, float(arr))
    if arr.shape != (N_DOF,):
        msg = f"{name} must hold {N_DOF} values (one per task axis), got shape {arr.shape}"
        raise ConfigurationError(msg)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        msg = f"{name} must be finite and > 0 on every axis, got {arr.tolist()}"
        raise ConfigurationError(msg)
    return arr


def validate_gains(kp: Any, kv: Any) -> tuple[np.ndarray, np.ndarray]:
    """``Kp`` (1/s^2) and ``Kv`` (1/s) as 6 positive floats each (see :func:`as_axis_vector`)."""
    return as_axis_vector(kp, "Kp"), as_axis_vector(kv, "Kv")


def validate_positive(value: Any, name: str, unit: str) -> float:
    """``value`` as a finite float > 0; strings are refused even when they hold a number.

    Raises
    ------
    ConfigurationError
        Naming ``name`` and ``unit`` (e.g. ``"(s)"``) in its message.
    """
    try:
        number = math.nan if isinstance(value, (str, bytes)) else float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0.0):
        msg = f"{name} must be a finite number > 0 {unit}, got {value!r}"
        raise ConfigurationError(msg)
    return number


def validate_delay(delay_steps: Any) -> int:
    """A measurement delay as an integer number of control periods, >= 0.

    Raises
    ------
    ConfigurationError
        If ``delay_steps`` is not an integer (a bool or a float is refused) or is negative.
    """
    if isinstance(delay_steps, bool) or not isinstance(delay_steps, (int, np.integer)):
        msg = f"delay_steps must be an integer >= 0, got {delay_steps!r}"
        raise ConfigurationError(msg)
    if delay_steps < 0:
        msg = f"delay_steps must be >= 0, got {delay_steps!r}"
        raise ConfigurationError(msg)
    return int(delay_steps)
