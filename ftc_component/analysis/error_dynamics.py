"""Ideal error dynamics of each task axis (Eq. 13): poles, frequency, damping, step response."""

from __future__ import annotations

import math
from typing import Any

import control
import numpy as np

from ..parameters import AXIS_NAMES, N_DOF
from ._validation import validate_gains

__all__ = ["error_dynamics", "error_poles", "natural_frequency_damping", "step_response_info"]


def error_dynamics(kp: Any, kv: Any) -> list[control.StateSpace]:
    """Ideal closed loop of each task axis under Eq. 12 with an exact model.

    Each system has the state ``[x, x_dot]`` of one axis, the set-point ``x_d``
    (``x_dot_d = x_ddot_d = 0``) as input and ``x`` as output:
    ``A = [[0, 1], [-Kp, -Kv]]``, ``B = [0, Kp]^T``, ``C = [1, 0]``. Its
    homogeneous part is Eq. 13, ``e_ddot + Kv e_dot + Kp e = 0`` with
    ``e = x_d - x``; a unit step of the input is a unit set-point change, so
    :func:`control.step_info` gives the error's rise and settling times.

    Parameters
    ----------
    kp, kv : array_like
        Proportional (1/s^2) and derivative (1/s) gains, 6 values or one scalar.

    Returns
    -------
    list of control.StateSpace
        One continuous-time SISO system per axis of :data:`AXIS_NAMES`.
    """
    kp, kv = validate_gains(kp, kv)
    return [
        control.ss([[0.0, 1.0], [-p, -v]], [[0.0], [p]], [[1.0, 0.0]], [[0.0]], name=axis)
        for axis, p, v in zip(AXIS_NAMES, kp, kv, strict=True)
    ]


def error_poles(kp: Any, kv: Any) -> np.ndarray:
    """Poles (1/s) of Eq. 13 per axis, the roots of ``s^2 + Kv s + Kp``.

    Returns
    -------
    ndarray of complex, shape (6, 2)
        Per axis, sorted by real part then imaginary part.
    """
    return np.array([np.sort_complex(sys.poles()) for sys in error_dynamics(kp, kv)])


def natural_frequency_damping(kp: Any, kv: Any) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequency (rad/s) and damping ratio of Eq. 13 per axis.

    Computed with :func:`control.damp`; they equal ``sqrt(Kp)`` and
    ``Kv / (2 sqrt(Kp))``.

    Returns
    -------
    wn, zeta : ndarray, shape (6,)
    """
    wn = np.empty(N_DOF)
    zeta = np.empty(N_DOF)
    for i, sys in enumerate(error_dynamics(kp, kv)):
        w, z, _ = control.damp(sys, doprint=False)
        # Overdamped axes have two real poles: report the pair's sqrt(Kp) and
        # Kv / (2 sqrt(Kp)) from the characteristic polynomial they share.
        wn[i] = math.sqrt(float(np.prod(w)))
        zeta[i] = float(np.sum(w * z)) / (2.0 * wn[i])
    return wn, zeta


def step_response_info(kp: Any, kv: Any) -> list[dict[str, float]]:
    """Set-point step response of each axis, from :func:`control.step_info`.

    Returns
    -------
    list of dict
        Per axis: ``rise_time_s`` (10 % to 90 %), ``settling_time_s`` (2 %),
        ``overshoot_percent``, ``peak_time_s``.
    """
    out = []
    for sys in error_dynamics(kp, kv):
        info = control.step_info(sys)
        out.append(
            {
                "rise_time_s": float(info["RiseTime"]),
                "settling_time_s": float(info["SettlingTime"]),
                "overshoot_percent": float(info["Overshoot"]),
                "peak_time_s": float(info["PeakTime"]),
            }
        )
    return out
