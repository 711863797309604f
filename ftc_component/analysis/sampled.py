"""Sampled-data bounds: each axis's loop under a zero-order hold, with or without delay."""

from __future__ import annotations

import functools
import math
from typing import Any

import control
import numpy as np

from ..errors import ConfigurationError
from ._blocks import double_integrator, pid_gain, unit_delay
from ._validation import (
    validate_delay,
    validate_gains,
    validate_integral_gains,
    validate_nonnegative,
    validate_positive,
    validate_routh,
)
from .boundary import bisect_stability_boundary

__all__ = ["sampled_closed_loop", "sampled_spectral_radius", "max_stable_period"]

_PERIOD_RTOL = 1e-9
_PERIOD_SCAN_GROWTH = 1.25


def sampled_closed_loop(
    kp: float, kv: float, period: float, delay_steps: int = 0, ki: float = 0.0
) -> control.StateSpace:
    """Discrete closed loop of one task axis at control period ``period``.

    The plant is the double integrator ``x_ddot = a`` (what the exact-model
    linearisation leaves of each axis) behind a zero-order hold,
    discretised with :func:`control.c2d`; the controller samples ``x`` and
    ``x_dot`` and commands ``a = -Kp x - Kv x_dot`` (Eq. 12 about a constant
    set-point) after ``delay_steps`` whole periods. With ``ki > 0`` the
    command also has ``Ki z_k``, the integral of the error ``e = -x`` by the
    rectangle rule the controller implements, ``z_k = z_{k-1} + h e_k``
    (:meth:`~ftc_component.controller.TaskSpaceController._integrate`): one
    more state, and the characteristic polynomial
    ``q^d (q - 1)^3 + (h^2 / 2) (q + 1) (Kp (q - 1) + Ki h q) + Kv h (q - 1)^2``
    (``d = delay_steps``).

    Parameters
    ----------
    kp, kv : float
        Gains of the axis (1/s^2, 1/s).
    period : float
        Control period h (s).
    delay_steps : int, optional
        Steps of command delay (0: the command computed from the sample at
        ``t_k`` is applied over ``[t_k, t_k + h)``; 1: over
        ``[t_{k+1}, t_{k+2})``, as ``co_sim.run.master.simulate`` with
        ``command_delay_steps=1``).
    ki : float, optional
        Integral gain (1/s^3, >= 0); 0, the paper's law, by default.

    Returns
    -------
    control.StateSpace
        Discrete-time autonomous loop (input: an additive acceleration
        command, output ``[x, x_dot]``), ``2 + delay_steps`` states, one more
        with ``ki > 0``.
    """
    kp = validate_positive(kp, "Kp", "(1/s^2)")
    kv = validate_positive(kv, "Kv", "(1/s)")
    ki = validate_nonnegative(ki, "Ki", "(1/s^3)")
    period = validate_positive(period, "control period", "(s)")
    delay_steps = validate_delay(delay_steps)
    plant = control.c2d(double_integrator(), period, method="zoh")
    controller = control.series(pid_gain(kp, kv, ki, period), unit_delay(delay_steps, period))
    return control.feedback(plant, controller, sign=-1)


@functools.lru_cache(maxsize=4096)
def _spectral_radius(kp: float, kv: float, period: float, delay_steps: int, ki: float) -> float:
    poles = sampled_closed_loop(kp, kv, period, delay_steps, ki).poles()
    return float(np.max(np.abs(poles)))


def sampled_spectral_radius(
    kp: float, kv: float, period: float, delay_steps: int = 0, ki: float = 0.0
) -> float:
    """Largest pole modulus of :func:`sampled_closed_loop`; the loop is stable below 1."""
    ki = validate_nonnegative(ki, "Ki", "(1/s^3)")
    return _spectral_radius(float(kp), float(kv), float(period), validate_delay(delay_steps), ki)


@functools.lru_cache(maxsize=256)
def _max_stable_period_axis(kp: float, kv: float, delay_steps: int, ki: float) -> float:
    # Scan upward from a period far inside the stable region (the loop tends to
    # the continuous one as h -> 0) until the spectral radius reaches 1, then
    # bisect between the last stable and the first unstable period.
    h = 1e-3 / max(math.sqrt(kp), kv)
    if _spectral_radius(kp, kv, h, delay_steps, ki) >= 1.0:
        msg = f"sampled loop (Kp={kp}, Kv={kv}, Ki={ki}) is unstable even at h = {h:.3g} s"
        raise ConfigurationError(msg)
    lo = h
    hi = h * _PERIOD_SCAN_GROWTH
    while _spectral_radius(kp, kv, hi, delay_steps, ki) < 1.0:
        lo, hi = hi, hi * _PERIOD_SCAN_GROWTH
        if hi > 1e6:
            return math.inf
    return bisect_stability_boundary(
        lambda period: _spectral_radius(kp, kv, period, delay_steps, ki) < 1.0,
        lo,
        hi,
        _PERIOD_RTOL,
    )


def max_stable_period(kp: Any, kv: Any, delay_steps: int = 0, ki: Any = None) -> np.ndarray:
    """Largest control period (s) per axis for which the sampled loop is stable.

    The first period, growing from 0, at which the spectral radius of
    :func:`sampled_closed_loop` reaches 1, found by a geometric scan
    (factor 1.25) and bisection to a relative tolerance of 1e-9. Without delay
    and integral this is ``min(2 / Kv, 2 Kv / Kp)`` (Jury's test on the loop's
    quadratic), 0.5 s for ``Kp = Kv = 4`` (SPEC sec. 6).

    Parameters
    ----------
    kp, kv : array_like
        Gains (1/s^2, 1/s), 6 values or one scalar.
    delay_steps : int, optional
        Steps of command delay.
    ki : array_like, optional
        Integral gains (1/s^3), 6 values or one scalar; 0 by default.

    Returns
    -------
    ndarray, shape (6,)

    Raises
    ------
    ConfigurationError
        On bad gains, or ``Ki >= Kp Kv`` on some axis (the continuous loop is
        unstable, so no period is).
    """
    kp, kv = validate_gains(kp, kv)
    ki = validate_integral_gains(ki)
    validate_routh(kp, kv, ki)
    delay_steps = validate_delay(delay_steps)
    gains = zip(kp, kv, ki, strict=True)
    return np.array(
        [_max_stable_period_axis(float(p), float(v), delay_steps, float(i)) for p, v, i in gains]
    )
