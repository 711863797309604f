"""Thruster model: saturation, lag, efficiency, fault modes, motor current (SPEC sec. 2)."""

from __future__ import annotations

import numpy as np

from .errors import ConfigurationError
from .parameters import (
    FAULT_HEALTHY,
    FAULT_JAMMED,
    FAULT_LOST_PROPELLER,
    N_THRUSTERS,
    OdinParameters,
)

__all__ = [
    "validate_fault_modes",
    "validate_efficiency",
    "saturate",
    "effort_derivative",
    "delivered_thrust",
    "motor_current",
]


def validate_fault_modes(fault: np.ndarray) -> np.ndarray:
    """Return ``fault`` as an int array of 8 modes in 0..2, or raise.

    Raises
    ------
    ConfigurationError
        If the shape is not (8,) or a mode is not 0, 1 or 2.
    """
    modes = np.asarray(fault)
    if modes.shape != (N_THRUSTERS,):
        msg = f"fault must hold {N_THRUSTERS} modes, got shape {modes.shape}"
        raise ConfigurationError(msg)
    bad = [i + 1 for i, f in enumerate(modes) if f not in (0, 1, 2)]
    if bad:
        msg = f"fault mode of thruster(s) {bad} is not 0, 1 or 2: {modes.tolist()}"
        raise ConfigurationError(msg)
    return modes.astype(np.int64)


def validate_efficiency(efficiency: np.ndarray) -> np.ndarray:
    """Return ``efficiency`` as 8 floats in [0, 1], or raise ``ConfigurationError``."""
    eff = np.asarray(efficiency, dtype=float)
    if eff.shape != (N_THRUSTERS,):
        msg = f"efficiency must hold {N_THRUSTERS} values, got shape {eff.shape}"
        raise ConfigurationError(msg)
    if not np.all(np.isfinite(eff)) or np.any(eff < 0.0) or np.any(eff > 1.0):
        msg = f"efficiency values must lie in [0, 1], got {eff.tolist()}"
        raise ConfigurationError(msg)
    return eff


def saturate(thrust_cmd: np.ndarray, thrust_max: float) -> np.ndarray:
    """Clip each commanded force (N) to ``[-thrust_max, thrust_max]``."""
    return np.clip(np.asarray(thrust_cmd, dtype=float), -thrust_max, thrust_max)


def effort_derivative(
    effort: np.ndarray, thrust_cmd: np.ndarray, params: OdinParameters
) -> np.ndarray:
    """First-order lag ``d(effort)/dt = (sat(cmd) - effort) / thrust_tau`` (N/s).

    Only meaningful for ``thrust_tau > 0``; the lag states are then part of the
    plant state.
    """
    return (saturate(thrust_cmd, params.thrust_max) - effort) / params.thrust_tau


def delivered_thrust(
    effort: np.ndarray, fault: np.ndarray, efficiency: np.ndarray
) -> np.ndarray:
    """Force (N) each thruster delivers: ``efficiency * effort`` when healthy, else 0."""
    healthy = np.asarray(fault) == FAULT_HEALTHY
    return np.where(healthy, np.asarray(efficiency) * np.asarray(effort), 0.0)


def motor_current(
    effort: np.ndarray, fault: np.ndarray, params: OdinParameters
) -> np.ndarray:
    """Motor current (A) of each thruster for its effort ``u`` (N).

    ``I_idle + k_I |u|`` when healthy or partially degraded, ``I_idle`` with a
    lost propeller (mode 1), ``I_stall`` when jammed (mode 2) and the effort is
    non-zero (``I_idle`` at zero effort).
    """
    effort = np.asarray(effort, dtype=float)
    fault = np.asarray(fault)
    working = params.I_idle + params.k_I * np.abs(effort)
    jammed = np.where(effort != 0.0, params.I_stall, params.I_idle)
    current = np.where(fault == FAULT_LOST_PROPELLER, params.I_idle, working)
    return np.where(fault == FAULT_JAMMED, jammed, current)
