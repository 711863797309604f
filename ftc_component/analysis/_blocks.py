"""The blocks of one task axis's loop: double integrator, PD gain, delay (package-internal)."""

from __future__ import annotations

import control
import numpy as np

__all__ = ["double_integrator", "unit_delay", "pd_gain"]


def double_integrator() -> control.StateSpace:
    """One axis of the exactly linearised plant, ``x_ddot = a``; outputs ``[x, x_dot]``."""
    return control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), np.zeros((2, 1)))


def unit_delay(steps: int, period: float) -> control.StateSpace:
    """A delay of ``steps`` samples (a shift register) as a discrete SISO system."""
    if steps == 0:
        return control.ss([], [], [], [[1.0]], dt=period)
    a = np.eye(steps, k=-1)
    b = np.zeros((steps, 1))
    b[0, 0] = 1.0
    c = np.zeros((1, steps))
    c[0, -1] = 1.0
    return control.ss(a, b, c, [[0.0]], dt=period)


def pd_gain(kp: float, kv: float, period: float | None) -> control.StateSpace:
    """The PD law on one axis, ``a = [Kp, Kv] [x, x_dot]`` (used in negative feedback)."""
    return control.ss([], [], [], [[kp, kv]], dt=period)
