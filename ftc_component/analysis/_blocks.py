"""The blocks of one task axis's loop: double integrator, PD/PID law, delay (package-internal)."""

from __future__ import annotations

import control
import numpy as np

__all__ = ["double_integrator", "unit_delay", "pd_gain", "pid_gain"]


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


def pid_gain(kp: float, kv: float, ki: float, period: float | None) -> control.StateSpace:
    """The law on one axis with its integral term, ``a = Kp x + Kv x_dot + Ki int(x)``.

    Used in negative feedback, as :func:`pd_gain`, whose system it is when
    ``ki == 0``. Continuous (``period`` None): ``Ki / s`` on ``x``. Sampled, the
    rectangle rule of :meth:`ftc_component.controller.TaskSpaceController._integrate`:
    ``z_k = z_{k-1} + h x_k`` and the command uses ``Ki z_k`` (the integral
    includes the current sample), i.e. ``Ki h q / (q - 1)``; its state is
    ``z_{k-1}``: ``A = 1``, ``B = [h, 0]``, ``C = Ki``, ``D = [Kp + Ki h, Kv]``.
    """
    if ki == 0.0:
        return pd_gain(kp, kv, period)
    if period is None:
        return control.ss([[0.0]], [[1.0, 0.0]], [[ki]], [[kp, kv]])
    return control.ss([[1.0]], [[period, 0.0]], [[ki]], [[kp + ki * period, kv]], dt=period)
